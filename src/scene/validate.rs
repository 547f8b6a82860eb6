//! Checks of a deserialised scene: finiteness, signs, ranges and the lengths that are knowable
//! without the robot (load time), and the per-joint lengths once the robot's DoF is known.
//! Every failure is an [`Issue`]: the key path and what was expected.

use toml::Value;

use crate::config::join;
use crate::config::{
    all, gains, issue, length, non_empty, non_negative, per_axis_length, positive, within_world,
    Check, Issue, PerAxis,
};
use crate::reference::check_reference_dim;

use super::schema::{
    ActuatorsConfig, ChannelConfig, ControllerConfig, EffortLimit, ForceSource, ObjectConfig,
    ObserverConfig, PlantConfig, ReferenceConfig, RobotConfig, SensorsConfig, Space, TaskChoice,
    VelocitySource, MAX_SENSOR_DELAY,
};
use super::Law;

/// `nan`, `inf`, `-inf` as TOML writes them.
fn toml_float(x: f64) -> String {
    if x.is_nan() {
        "nan".to_string()
    } else if x > 0.0 {
        "inf".to_string()
    } else {
        "-inf".to_string()
    }
}

/// Every float anywhere in the document is finite (TOML allows `nan` and `inf` literals).
pub(crate) fn check_finite(value: &Value, path: &str) -> Check {
    match value {
        Value::Float(x) if !x.is_finite() => Err(issue(
            path,
            format!("expected a finite number, got {}", toml_float(*x)),
        )),
        Value::Array(items) => items
            .iter()
            .enumerate()
            .try_for_each(|(i, v)| check_finite(v, &join(path, &i.to_string()))),
        Value::Table(table) => table
            .iter()
            .try_for_each(|(k, v)| check_finite(v, &join(path, k))),
        _ => Ok(()),
    }
}

pub(crate) fn check_robot(robot: &RobotConfig) -> Check {
    non_empty("robot.q0", robot.q0.len())?;
    if robot.qd0.len() != robot.q0.len() {
        return Err(issue(
            "robot.qd0",
            format!(
                "expected {} values (as many as robot.q0), got {}",
                robot.q0.len(),
                robot.qd0.len()
            ),
        ));
    }
    within_world("robot.base", &robot.base)?;
    if let Some(ee) = &robot.ee {
        if ee.trim().is_empty() {
            return Err(issue(
                "robot.ee",
                "expected a link name, got an empty string",
            ));
        }
    }
    check_actuators(&robot.actuators)?;
    if let Some(why) = crate::files::not_an_input(&robot.urdf) {
        return Err(issue(
            "robot.urdf",
            format!(
                "expected an existing URDF file (relative to the scene file), {} {why}",
                robot.urdf.display()
            ),
        ));
    }
    Ok(())
}

/// `[robot.actuators]` without the robot: limits > 0, armature >= 0 (their lengths are checked
/// against the robot in [`check_dof`]).
fn check_actuators(actuators: &ActuatorsConfig) -> Check {
    if let EffortLimit::PerJoint(limits) = &actuators.effort_limit {
        non_empty("robot.actuators.effort_limit", limits.len())?;
        all("robot.actuators.effort_limit", limits, positive)?;
    }
    if let Some(armature) = &actuators.armature {
        non_empty("robot.actuators.armature", armature.len())?;
        all("robot.actuators.armature", armature, non_negative)?;
    }
    Ok(())
}

/// `[controller.model] armature = true` needs the armature it adds.
pub(crate) fn check_model_armature(controller: &ControllerConfig, robot: &RobotConfig) -> Check {
    if controller.model.armature && robot.actuators.armature.is_none() {
        return Err(issue(
            "controller.model.armature",
            "expected robot.actuators.armature to be given (the armature the model adds), got none",
        ));
    }
    Ok(())
}

/// The channels of `[sensors]` with their key paths.
fn sensor_channels(sensors: &SensorsConfig) -> [(&'static str, &Option<ChannelConfig>); 3] {
    [
        ("sensors.q", &sensors.q),
        ("sensors.qd", &sensors.qd),
        ("sensors.force", &sensors.force),
    ]
}

/// `[sensors]` without the robot: noise and resolution >= 0, a whole delay within
/// [`MAX_SENSOR_DELAY`], `source` on `qd` only (and alone there when differentiated), the force
/// channel's lists of 3 (the joint channels' lengths are checked in [`check_dof`]).
/// `[observer] gain` is a finite number > 0; `controller.force_source = "observer"` needs
/// `[observer]`, and `"ft"` a `[sensors.ft]` table.
pub(crate) fn check_observer(
    controller: &ControllerConfig,
    observer: Option<&ObserverConfig>,
    sensors: &SensorsConfig,
) -> Check {
    if let Some(o) = observer {
        if !(o.gain.is_finite() && o.gain > 0.0) {
            return Err(issue(
                "observer.gain",
                format!("expected a finite number > 0 (1/s), got {}", o.gain),
            ));
        }
    }
    match controller.force_source {
        Some(ForceSource::Observer) if observer.is_none() => Err(issue(
            "controller.force_source",
            "expected an [observer] table (its gain) for force_source = \"observer\", got none",
        )),
        Some(ForceSource::Ft) if sensors.ft.is_none() => Err(issue(
            "controller.force_source",
            "expected a [sensors.ft] table (the sensor's link) for force_source = \"ft\", got none",
        )),
        _ => Ok(()),
    }
}

pub(crate) fn check_sensors(sensors: &SensorsConfig) -> Check {
    let ft = sensors.ft.as_ref().map(|f| f.channel());
    let channels = sensor_channels(sensors);
    let all_channels = channels
        .iter()
        .copied()
        .chain(std::iter::once(("sensors.ft", &ft)));
    for (at, channel) in all_channels {
        let Some(channel) = channel else { continue };
        let key = |name: &str| join(at, name);
        if let Some(noise) = &channel.noise_std {
            non_empty(&key("noise_std"), noise.values().len())?;
            all(&key("noise_std"), noise.values(), non_negative)?;
        }
        if let Some(bias) = &channel.bias {
            non_empty(&key("bias"), bias.values().len())?;
        }
        if let Some(resolution) = &channel.resolution {
            non_empty(&key("resolution"), resolution.values().len())?;
            all(&key("resolution"), resolution.values(), non_negative)?;
        }
        if let Some(delay) = channel.delay {
            if !(0.0..=MAX_SENSOR_DELAY).contains(&delay) || delay.fract() != 0.0 {
                return Err(issue(
                    key("delay"),
                    format!(
                        "expected a whole number of control periods from 0 to {MAX_SENSOR_DELAY}, got {delay}"
                    ),
                ));
            }
        }
        match channel.source {
            Some(_) if at != "sensors.qd" => {
                return Err(issue(
                    key("source"),
                    "unknown key (source is a key of [sensors.qd] only)",
                ))
            }
            Some(VelocitySource::Differentiated) => {
                let modelled = [
                    ("noise_std", channel.noise_std.is_some()),
                    ("bias", channel.bias.is_some()),
                    ("resolution", channel.resolution.is_some()),
                    ("delay", channel.delay.is_some()),
                ];
                if let Some((name, _)) = modelled.iter().find(|(_, given)| *given) {
                    return Err(issue(
                        key(name),
                        "expected no model with source = \"differentiated\" (the velocity is the difference of the sensed q: give the model in [sensors.q]), got one",
                    ));
                }
            }
            _ => {}
        }
        let axes = match at {
            "sensors.force" => Some((3, "x, y, z")),
            "sensors.ft" => Some((6, "fx, fy, fz, tx, ty, tz")),
            _ => None,
        };
        if let Some((n, names)) = axes {
            for (name, values) in [
                ("noise_std", &channel.noise_std),
                ("bias", &channel.bias),
                ("resolution", &channel.resolution),
            ] {
                per_axis_length(&key(name), values, n, names)?;
            }
        }
    }
    Ok(())
}

pub(crate) fn check_plant(plant: &PlantConfig) -> Check {
    positive("plant.dt", plant.dt)?;
    positive("plant.duration", plant.duration)?;
    if plant.dt > plant.duration {
        return Err(issue(
            "plant.dt",
            format!(
                "expected a step no longer than plant.duration = {}, got {}",
                plant.duration, plant.dt
            ),
        ));
    }
    // A run of more steps than this is a typo (dt = 1e-12 s asks for 3e12 steps): refused before
    // anything sized by the step count is allocated, instead of an allocation failure that
    // aborts the process (and a whole sweep with it).
    let steps = (plant.duration / plant.dt).round();
    if steps > MAX_STEPS {
        return Err(issue(
            "plant.dt",
            format!(
                "expected at most {MAX_STEPS:e} steps (plant.duration / plant.dt), got {steps:e}: dt = {} s for {} s",
                plant.dt, plant.duration
            ),
        ));
    }
    if let Some(period) = plant.control_period {
        positive("plant.control_period", period)?;
        let k = (period / plant.dt).round();
        if k < 1.0 || (k * plant.dt - period).abs() > 1e-9 * period {
            return Err(issue(
                "plant.control_period",
                format!(
                    "expected a whole multiple (k >= 1) of plant.dt = {} s, got {period} s",
                    plant.dt
                ),
            ));
        }
        if period > plant.duration {
            return Err(issue(
                "plant.control_period",
                format!(
                    "expected a period no longer than plant.duration = {} s, got {period} s",
                    plant.duration
                ),
            ));
        }
    }
    positive("plant.rtol", plant.rtol)?;
    positive("plant.atol", plant.atol)?;
    check_contact(&plant.contact)
}

/// Upper bounds keep a typo (1e9 substeps) from freezing a run; they are far beyond any useful
/// setting (docs/contact.md).
const MAX_SUBSTEPS: usize = 1000;
const MAX_PGS_ITERATIONS: usize = 1000;

fn check_contact(contact: &super::schema::ContactConfig) -> Check {
    for (name, softness) in [
        ("contact_softness", &contact.contact_softness),
        ("static_contact_softness", &contact.static_contact_softness),
    ] {
        let Some(s) = softness else { continue };
        if let Some(f) = s.natural_frequency {
            positive(&format!("plant.contact.{name}.natural_frequency"), f)?;
        }
        if let Some(z) = s.damping_ratio {
            non_negative(&format!("plant.contact.{name}.damping_ratio"), z)?;
        }
    }
    if let Some(v) = contact.allowed_linear_error {
        non_negative("plant.contact.allowed_linear_error", v)?;
    }
    if let Some(v) = contact.prediction_distance {
        non_negative("plant.contact.prediction_distance", v)?;
    }
    for (key, value, max) in [
        (
            "plant.contact.num_solver_iterations",
            contact.num_solver_iterations,
            MAX_SUBSTEPS,
        ),
        (
            "plant.contact.num_internal_pgs_iterations",
            contact.num_internal_pgs_iterations,
            MAX_PGS_ITERATIONS,
        ),
    ] {
        if let Some(n) = value {
            if n == 0 || n > max {
                return Err(issue(
                    key,
                    format!("expected an integer from 1 to {max}, got {n}"),
                ));
            }
        }
    }
    Ok(())
}

/// The most steps a run may have: 1e8 is over a day of simulated time at 1 ms, and what the
/// per-step tables a run may keep (a Cartesian reference mapped to joints: about 72 bytes a step
/// per joint) can hold in a few GB.
pub const MAX_STEPS: f64 = 1e8;

/// The fastest initial speed of an object, m/s: faster is a typo (the shipped scenes launch a
/// cube at under 1 m/s, and a body this fast crosses the largest world in 10 s).
pub const MAX_OBJECT_SPEED: f64 = 1e3;

/// The fastest initial spin of an object, rad/s (some 1600 turns a second).
pub const MAX_OBJECT_SPIN: f64 = 1e4;

/// Every entry of the vector at `key` is finite and within ±`bound` (in `unit`); the entry's
/// index is appended to the key.
fn within(key: &str, values: &[f64; 3], bound: f64, unit: &str) -> Check {
    match values
        .iter()
        .position(|v| !v.is_finite() || v.abs() > bound)
    {
        None => Ok(()),
        Some(i) => Err(issue(
            join(key, &i.to_string()),
            format!(
                "expected a finite number within ±{bound:e} {unit}, got {}",
                values[i]
            ),
        )),
    }
}

/// Sizes and masses > 0, friction >= 0, a usable wall normal and spring, a finite cube velocity,
/// the analytic contact's keys in range. The wall normal is normalised here (it is given as a
/// direction, any length).
pub(crate) fn check_object(object: &mut ObjectConfig, index: usize) -> Check {
    let at = |key: &str| format!("objects.{index}.{key}");
    let (stiffness, dissipation, stiction) = match object {
        ObjectConfig::Table(t) => (t.contact_stiffness, t.dissipation, t.stiction_velocity),
        ObjectConfig::Cube(c) => (c.contact_stiffness, c.dissipation, c.stiction_velocity),
        ObjectConfig::Wall(w) => (w.contact_stiffness, w.dissipation, w.stiction_velocity),
    };
    if let Some(k) = stiffness {
        positive(&at("contact_stiffness"), k)?;
    }
    if let Some(d) = dissipation {
        non_negative(&at("dissipation"), d)?;
    }
    if let Some(v_s) = stiction {
        positive(&at("stiction_velocity"), v_s)?;
    }
    if let ObjectConfig::Wall(w) = object {
        // A plate on a spring dissipates through its own damper; its surface's stiffness
        // (`contact_stiffness`) is in series with the spring.
        if w.stiffness.is_some() && w.dissipation.is_some() {
            return Err(issue(
                at("dissipation"),
                "expected it on a rigid wall only (without `stiffness`), got a spring-mounted wall (its damping is `damping`)",
            ));
        }
    }
    match object {
        ObjectConfig::Table(table) => {
            all(&at("size"), &table.size, positive)?;
            within_world(&at("size"), &table.size)?;
            within_world(&at("top_center"), &table.top_center)?;
            if let Some(mu) = table.friction {
                non_negative(&at("friction"), mu)?;
            }
        }
        ObjectConfig::Cube(cube) => {
            positive(&at("size"), cube.size)?;
            within_world(&at("size"), &[cube.size])?;
            within_world(&at("center"), &cube.center)?;
            within(&at("velocity"), &cube.velocity, MAX_OBJECT_SPEED, "m/s")?;
            within(
                &at("angular_velocity"),
                &cube.angular_velocity,
                MAX_OBJECT_SPIN,
                "rad/s",
            )?;
            positive(&at("mass"), cube.mass)?;
            if let Some(mu) = cube.friction {
                non_negative(&at("friction"), mu)?;
            }
        }
        ObjectConfig::Wall(wall) => {
            all(&at("size"), &wall.size, positive)?;
            within_world(&at("size"), &wall.size)?;
            within_world(&at("point"), &wall.point)?;
            let norm = wall.normal.iter().map(|x| x * x).sum::<f64>().sqrt();
            // Anything this short is a typo, not a direction.
            if norm <= 1e-12 {
                return Err(issue(
                    at("normal"),
                    "expected a non-zero direction, got a zero vector",
                ));
            }
            wall.normal.iter_mut().for_each(|x| *x /= norm);
            if let Some(k) = wall.stiffness {
                positive(&at("stiffness"), k)?;
            }
            if let Some(c) = wall.damping {
                if wall.stiffness.is_none() {
                    return Err(issue(
                        at("damping"),
                        "only a spring-mounted wall (with stiffness) has damping",
                    ));
                }
                non_negative(&at("damping"), c)?;
            }
            if let Some(mu) = wall.friction {
                non_negative(&at("friction"), mu)?;
            }
        }
    }
    Ok(())
}

/// `[controller]`: the shared keys' signs and ranges and every law sub-table present (whether or
/// not its law runs). Which keys the selected law takes is checked while deserialising.
pub(crate) fn check_controller(c: &ControllerConfig, law: &Law) -> Check {
    for (key, values) in [
        ("controller.kp", &c.kp),
        ("controller.kd", &c.kd),
        ("controller.md", &c.md),
        ("controller.kf", &c.kf),
        ("controller.ki_f", &c.ki_f),
        ("controller.inner_kp", &c.inner_kp),
        ("controller.inner_kd", &c.inner_kd),
    ] {
        gains(key, values)?;
    }
    if let Some(md) = &c.md {
        all("controller.md", md.values(), positive)?;
    }
    if let Some(hz) = c.force_filter_hz {
        positive("controller.force_filter_hz", hz)?;
    }
    if let Some(v_a) = c.approach_speed {
        positive("controller.approach_speed", v_a)?;
    }
    if let Some(threshold) = c.contact_threshold {
        non_negative("controller.contact_threshold", threshold)?;
    }
    positive("controller.model.mass_scale", c.model.mass_scale)?;
    positive("controller.model.length_scale", c.model.length_scale)?;
    if let Some(design) = &c.design {
        design.check("controller.design")?;
        for (key, present) in [
            ("controller.kp", c.kp.is_some()),
            ("controller.kd", c.kd.is_some()),
        ] {
            if present {
                return Err(issue(
                    key,
                    "give either gains or [controller.design], not both",
                ));
            }
        }
    }
    for (name, table) in &c.tables {
        table
            .law
            .check_table(&table.value, &format!("controller.{name}"))?;
    }
    if let Some(task) = &c.task {
        task.check("controller.task")?;
    }
    if let Some(ns) = &c.nullspace {
        ns.check("controller.nullspace")?;
    }
    if let Some(sing) = &c.singularity {
        sing.check("controller.singularity")?;
    }
    if let Some(passivity) = &c.passivity {
        passivity.check("controller.passivity")?;
    }
    if c.orientation.is_some() && c.orientation_rpy.is_some() {
        return Err(issue(
            "controller.orientation_rpy",
            "give either orientation ([w, x, y, z]) or orientation_rpy, not both",
        ));
    }
    if let Some(q) = c.orientation {
        crate::task::orientation::from_wxyz(q)
            .map_err(|e| issue("controller.orientation", e.to_string()))?;
    }
    if let Some(rpy) = c.orientation_rpy {
        crate::task::orientation::from_rpy(rpy)
            .map_err(|e| issue("controller.orientation_rpy", e.to_string()))?;
    }
    // A required table (the torque law's) that is missing is checked as an empty one.
    if law.requires_table() && !c.tables.contains_key(law.name()) {
        let empty = Value::Table(Default::default());
        law.check_table(&empty, &format!("controller.{}", law.name()))?;
    }
    Ok(())
}

/// The length every Cartesian list of the scene agrees on (2 or 3), if any list is given.
fn cartesian_dim(lists: &[(&str, Option<usize>)]) -> Result<Option<usize>, Issue> {
    let mut found: Option<(&str, usize)> = None;
    for (key, len) in lists {
        let Some(len) = *len else { continue };
        if len != 2 && len != 3 {
            return Err(issue(
                *key,
                format!("expected 3 values (x, y, z; or 2 for a planar arm), got {len}"),
            ));
        }
        match found {
            Some((first, n)) if n != len => {
                return Err(issue(
                    *key,
                    format!("expected {n} values like {first}, got {len}"),
                ))
            }
            None => found = Some((key, len)),
            _ => {}
        }
    }
    Ok(found.map(|(_, n)| n))
}

/// A reference orientation path is followed by the angular rows of an operational-space law's
/// task; every other controller would silently drop it.
pub(crate) fn check_reference_orientation(
    controller: &ControllerConfig,
    law: &Law,
    reference: &ReferenceConfig,
) -> Check {
    let Some(key) = reference.orientation_key() else {
        return Ok(());
    };
    if !law.reference_spaces().cartesian {
        return Err(issue(
            key,
            format!(
                "controller.kind \"{}\" does not follow a tool orientation; an operational-space law with controller.task = \"pose\" does",
                controller.kind
            ),
        ));
    }
    let task = controller.task.clone().unwrap_or_default();
    if law.takes("task") && !task.has_orientation() {
        return Err(issue(
            key,
            "the controller's task has no angular rows; set controller.task = \"pose\" (or rows 3-5) to follow the orientation path",
        ));
    }
    Ok(())
}

/// Per-joint lengths once the robot's DoF is known (see `Scene::validate_against_dof`).
pub(crate) fn check_dof(
    robot: &RobotConfig,
    controller: &ControllerConfig,
    law: &Law,
    reference: &ReferenceConfig,
    sensors: &SensorsConfig,
    dof: usize,
) -> Check {
    let per_joint = "one per joint";
    length("robot.q0", robot.q0.len(), dof, per_joint)?;
    for (at, channel) in &sensor_channels(sensors)[..2] {
        let Some(channel) = channel else { continue };
        for (name, values) in [
            ("noise_std", &channel.noise_std),
            ("bias", &channel.bias),
            ("resolution", &channel.resolution),
        ] {
            per_axis_length(&join(at, name), values, dof, per_joint)?;
        }
    }
    length("robot.qd0", robot.qd0.len(), dof, per_joint)?;
    if let EffortLimit::PerJoint(limits) = &robot.actuators.effort_limit {
        length("robot.actuators.effort_limit", limits.len(), dof, per_joint)?;
    }
    if let Some(armature) = &robot.actuators.armature {
        length("robot.actuators.armature", armature.len(), dof, per_joint)?;
    }
    // Every law sub-table present is per joint where it says so, whichever law runs.
    for (name, table) in &controller.tables {
        table
            .law
            .check_table_dof(&table.value, &format!("controller.{name}"), dof)?;
    }
    let axis_lists = [
        ("controller.kp", &controller.kp),
        ("controller.kd", &controller.kd),
        ("controller.md", &controller.md),
        ("controller.inner_kp", &controller.inner_kp),
        ("controller.inner_kd", &controller.inner_kd),
    ];
    let mut cartesian: Vec<(&str, Option<usize>)> = Vec::new();
    let task_rows = match &controller.task {
        Some(TaskChoice::Pose) => Some(6),
        Some(TaskChoice::Rows(r)) => Some(r.len()),
        _ => None,
    };
    if let Some(ns) = &controller.nullspace {
        per_axis_length(
            "controller.nullspace.kp",
            &Some(ns.kp.clone()),
            dof,
            per_joint,
        )?;
        per_axis_length(
            "controller.nullspace.kd",
            &Some(ns.kd.clone()),
            dof,
            per_joint,
        )?;
        if let Some(q) = &ns.q_posture {
            length("controller.nullspace.q_posture", q.len(), dof, per_joint)?;
        }
    }
    if let (true, Some(m)) = (law.gains_per_task_axis(), task_rows) {
        // Gains of a pose or axis-selection task: one per task row (or one for all).
        for (key, values) in axis_lists {
            per_axis_length(
                key,
                values,
                m,
                "one per task row (x, y, z, then rotation about x, y, z)",
            )?;
        }
    } else if law.gains_per_task_axis() {
        cartesian.extend(
            axis_lists
                .iter()
                .map(|(key, values)| (*key, values.as_ref().and_then(PerAxis::list_len))),
        );
    } else {
        for (key, values) in axis_lists {
            per_axis_length(key, values, dof, per_joint)?;
        }
    }
    match reference.space {
        Space::Joint => check_reference_dim(reference, dof, per_joint)?,
        Space::Cartesian => {
            let lists = [
                ("reference.target", reference.target.as_ref().map(Vec::len)),
                ("reference.center", reference.center.as_ref().map(Vec::len)),
                (
                    "reference.velocity",
                    reference.velocity.as_ref().map(Vec::len),
                ),
                (
                    "reference.waypoints.0",
                    reference
                        .waypoints
                        .as_ref()
                        .and_then(|w| w.first())
                        .map(Vec::len),
                ),
                (
                    "reference.amplitude",
                    reference.amplitude.as_ref().and_then(PerAxis::list_len),
                ),
            ];
            cartesian.extend(lists);
            if let Some(n) = cartesian_dim(&cartesian)? {
                check_reference_dim(reference, n, "one per Cartesian axis")?;
            }
        }
    }
    cartesian_dim(&cartesian)?;
    Ok(())
}
