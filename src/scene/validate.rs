//! Checks of a deserialised scene: finiteness, signs, ranges and the lengths that are knowable
//! without the robot (load time), and the per-joint lengths once the robot's DoF is known.
//! Every failure is an [`Issue`]: the key path and what was expected.

use toml::Value;

use super::de::join;
use super::schema::{
    ControllerConfig, ControllerKind, ObjectConfig, PerAxis, PlantConfig, ReferenceConfig,
    ReferenceKind, RobotConfig, Space,
};

/// A failed check: key path and message (the file is added by the caller).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Issue {
    pub key: String,
    pub message: String,
}

pub(crate) type Check = Result<(), Issue>;

pub(crate) fn issue(key: impl Into<String>, message: impl Into<String>) -> Issue {
    Issue {
        key: key.into(),
        message: message.into(),
    }
}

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

fn positive(key: &str, x: f64) -> Check {
    if x > 0.0 {
        Ok(())
    } else {
        Err(issue(key, format!("expected a number > 0, got {x}")))
    }
}

fn non_negative(key: &str, x: f64) -> Check {
    if x >= 0.0 {
        Ok(())
    } else {
        Err(issue(key, format!("expected a number >= 0, got {x}")))
    }
}

fn all(key: &str, values: &[f64], each: fn(&str, f64) -> Check) -> Check {
    values
        .iter()
        .enumerate()
        .try_for_each(|(i, x)| each(&join(key, &i.to_string()), *x))
}

fn non_empty(key: &str, len: usize) -> Check {
    if len == 0 {
        Err(issue(
            key,
            "expected at least one value, got an empty array",
        ))
    } else {
        Ok(())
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
    if let Some(ee) = &robot.ee {
        if ee.trim().is_empty() {
            return Err(issue(
                "robot.ee",
                "expected a link name, got an empty string",
            ));
        }
    }
    if !robot.urdf.is_file() {
        return Err(issue(
            "robot.urdf",
            format!(
                "expected an existing URDF file (relative to the scene file), {} not found",
                robot.urdf.display()
            ),
        ));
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
    positive("plant.rtol", plant.rtol)?;
    positive("plant.atol", plant.atol)
}

/// Sizes and masses > 0, friction >= 0, a usable wall normal and spring. The wall normal is
/// normalised here (it is given as a direction, any length).
pub(crate) fn check_object(object: &mut ObjectConfig, index: usize) -> Check {
    let at = |key: &str| format!("objects.{index}.{key}");
    match object {
        ObjectConfig::Table(table) => {
            all(&at("size"), &table.size, positive)?;
            if let Some(mu) = table.friction {
                non_negative(&at("friction"), mu)?;
            }
        }
        ObjectConfig::Cube(cube) => {
            positive(&at("size"), cube.size)?;
            positive(&at("mass"), cube.mass)?;
            if let Some(mu) = cube.friction {
                non_negative(&at("friction"), mu)?;
            }
        }
        ObjectConfig::Wall(wall) => {
            all(&at("size"), &wall.size, positive)?;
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

fn gains(key: &str, values: &Option<PerAxis>) -> Check {
    if let Some(values) = values {
        non_empty(key, values.values().len())?;
        all(key, values.values(), non_negative)?;
    }
    Ok(())
}

fn strictly_increasing(key: &str, times: impl Iterator<Item = f64>, what: &str) -> Check {
    let mut previous: Option<f64> = None;
    for (i, t) in times.enumerate() {
        let at = format!("{key}.{i}");
        non_negative(&at, t)?;
        if let Some(p) = previous {
            if t <= p {
                return Err(issue(
                    at,
                    format!("expected {what} strictly increasing, got {t} after {p}"),
                ));
            }
        }
        previous = Some(t);
    }
    Ok(())
}

pub(crate) fn check_controller(c: &ControllerConfig) -> Check {
    let torque = c.kind == ControllerKind::Torque;
    match (&c.tau, &c.schedule) {
        (Some(_), Some(_)) => {
            return Err(issue(
                "controller.schedule",
                "give either tau (constant) or schedule (piecewise constant), not both",
            ))
        }
        (None, None) if torque => {
            return Err(issue(
                "controller.tau",
                "kind \"torque\" needs tau = [..] or schedule = [[t, τ0, ..], ..]",
            ))
        }
        _ => {}
    }
    for (key, present) in [
        ("controller.tau", c.tau.is_some()),
        ("controller.schedule", c.schedule.is_some()),
    ] {
        if present && !torque {
            return Err(issue(
                key,
                format!("only used by kind \"torque\", not \"{}\"", c.kind),
            ));
        }
    }
    if let Some(tau) = &c.tau {
        non_empty("controller.tau", tau.len())?;
    }
    if let Some(rows) = &c.schedule {
        non_empty("controller.schedule", rows.len())?;
        let width = rows[0].len();
        for (i, row) in rows.iter().enumerate() {
            let at = format!("controller.schedule.{i}");
            if row.len() < 2 {
                return Err(issue(
                    at,
                    format!("expected [t, τ0, τ1, ..], got {} values", row.len()),
                ));
            }
            if row.len() != width {
                return Err(issue(
                    at,
                    format!(
                        "expected {width} values like controller.schedule.0, got {}",
                        row.len()
                    ),
                ));
            }
        }
        strictly_increasing(
            "controller.schedule",
            rows.iter().map(|row| row[0]),
            "schedule times",
        )
        .map_err(|e| issue(format!("{}.0", e.key), e.message))?;
    }
    for (key, values) in [
        ("controller.kp", &c.kp),
        ("controller.kd", &c.kd),
        ("controller.ki", &c.ki),
        ("controller.gamma", &c.gamma),
        ("controller.lambda", &c.lambda),
        ("controller.k_theta_inv", &c.k_theta_inv),
        ("controller.md", &c.md),
        ("controller.kf", &c.kf),
        ("controller.ki_f", &c.ki_f),
        ("controller.inner_kp", &c.inner_kp),
        ("controller.inner_kd", &c.inner_kd),
        ("controller.anti_windup", &c.anti_windup),
    ] {
        gains(key, values)?;
    }
    if let Some(md) = &c.md {
        all("controller.md", md.values(), positive)?;
    }
    if let Some(theta0) = &c.theta0 {
        non_empty("controller.theta0", theta0.len())?;
    }
    if let Some(hz) = c.force_filter_hz {
        positive("controller.force_filter_hz", hz)?;
    }
    positive("controller.model.mass_scale", c.model.mass_scale)?;
    positive("controller.model.length_scale", c.model.length_scale)?;
    if let Some(design) = &c.design {
        positive("controller.design.settling_time", design.settling_time)?;
        if !(design.overshoot > 0.0 && design.overshoot < 1.0) {
            return Err(issue(
                "controller.design.overshoot",
                format!(
                    "expected a fraction 0 < overshoot < 1 (0.1 = 10 %), got {}",
                    design.overshoot
                ),
            ));
        }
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
    Ok(())
}

/// Which optional reference keys a kind uses; `true` = required.
fn reference_keys(kind: ReferenceKind) -> &'static [(&'static str, bool)] {
    match kind {
        ReferenceKind::Hold => &[("target", false)],
        ReferenceKind::Cubic | ReferenceKind::Quintic => &[("waypoints", true), ("times", true)],
        ReferenceKind::DoubleS => &[
            ("target", true),
            ("v_max", true),
            ("a_max", true),
            ("j_max", true),
        ],
        ReferenceKind::Sine => &[("amplitude", true), ("omega", true), ("center", false)],
        ReferenceKind::CartesianLine => &[("velocity", true), ("duration", true)],
    }
}

/// Structure of a reference that does not depend on its dimension: the keys its kind needs (and
/// no others), counts, time order, signs. Shared by scene loading and
/// [`crate::reference::from_scene`].
pub(crate) fn check_reference(r: &ReferenceConfig) -> Check {
    let present = [
        ("target", r.target.is_some()),
        ("waypoints", r.waypoints.is_some()),
        ("times", r.times.is_some()),
        ("amplitude", r.amplitude.is_some()),
        ("omega", r.omega.is_some()),
        ("center", r.center.is_some()),
        ("velocity", r.velocity.is_some()),
        ("duration", r.duration.is_some()),
        ("v_max", r.v_max.is_some()),
        ("a_max", r.a_max.is_some()),
        ("j_max", r.j_max.is_some()),
    ];
    let uses = reference_keys(r.kind);
    for (key, is_present) in present {
        let used = uses.iter().find(|(k, _)| *k == key);
        match used {
            None if is_present => {
                return Err(issue(
                    format!("reference.{key}"),
                    format!("not used by reference kind \"{}\"", r.kind),
                ))
            }
            Some((_, true)) if !is_present => {
                return Err(issue(
                    format!("reference.{key}"),
                    format!("missing required key for reference kind \"{}\"", r.kind),
                ))
            }
            _ => {}
        }
    }
    if r.kind == ReferenceKind::CartesianLine && r.space != Space::Cartesian {
        return Err(issue(
            "reference.space",
            "expected \"cartesian\": a cartesian_line is an ee path",
        ));
    }
    for (key, list) in [
        ("reference.target", &r.target),
        ("reference.center", &r.center),
        ("reference.velocity", &r.velocity),
    ] {
        if let Some(list) = list {
            non_empty(key, list.len())?;
        }
    }
    for (key, values) in [
        ("reference.amplitude", &r.amplitude),
        ("reference.omega", &r.omega),
    ] {
        if let Some(values) = values {
            non_empty(key, values.values().len())?;
        }
    }
    if let (Some(points), Some(times)) = (&r.waypoints, &r.times) {
        if points.len() < 2 {
            return Err(issue(
                "reference.waypoints",
                format!("expected at least 2 waypoints, got {}", points.len()),
            ));
        }
        if times.len() != points.len() {
            return Err(issue(
                "reference.times",
                format!(
                    "expected {} times (one per waypoint), got {}",
                    points.len(),
                    times.len()
                ),
            ));
        }
        let width = points[0].len();
        non_empty("reference.waypoints.0", width)?;
        for (i, p) in points.iter().enumerate() {
            if p.len() != width {
                return Err(issue(
                    format!("reference.waypoints.{i}"),
                    format!(
                        "expected {width} values like reference.waypoints.0, got {}",
                        p.len()
                    ),
                ));
            }
        }
        strictly_increasing("reference.times", times.iter().copied(), "times")?;
    }
    if let Some(duration) = r.duration {
        positive("reference.duration", duration)?;
    }
    for (key, values) in [
        ("reference.v_max", &r.v_max),
        ("reference.a_max", &r.a_max),
        ("reference.j_max", &r.j_max),
    ] {
        if let Some(values) = values {
            non_empty(key, values.values().len())?;
            all(key, values.values(), positive)?;
        }
    }
    Ok(())
}

/// A list that must have `n` entries.
pub(crate) fn length(key: &str, len: usize, n: usize, what: &str) -> Check {
    if len == n {
        Ok(())
    } else {
        Err(issue(
            key,
            format!("expected {n} values ({what}), got {len}"),
        ))
    }
}

fn per_axis_length(key: &str, values: &Option<PerAxis>, n: usize, what: &str) -> Check {
    match values.as_ref().and_then(PerAxis::list_len) {
        Some(len) => length(key, len, n, what),
        None => Ok(()),
    }
}

/// The dimension-dependent lengths of the reference, for a reference of dimension `dim`.
pub(crate) fn check_reference_dim(r: &ReferenceConfig, dim: usize, what: &str) -> Check {
    for (key, list) in [
        ("reference.target", &r.target),
        ("reference.center", &r.center),
        ("reference.velocity", &r.velocity),
    ] {
        if let Some(list) = list {
            length(key, list.len(), dim, what)?;
        }
    }
    if let Some(points) = &r.waypoints {
        for (i, p) in points.iter().enumerate() {
            length(&format!("reference.waypoints.{i}"), p.len(), dim, what)?;
        }
    }
    for (key, values) in [
        ("reference.amplitude", &r.amplitude),
        ("reference.omega", &r.omega),
        ("reference.v_max", &r.v_max),
        ("reference.a_max", &r.a_max),
        ("reference.j_max", &r.j_max),
    ] {
        per_axis_length(key, values, dim, what)?;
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

/// Per-joint lengths once the robot's DoF is known (see `Scene::validate_against_dof`).
pub(crate) fn check_dof(
    robot: &RobotConfig,
    controller: &ControllerConfig,
    reference: &ReferenceConfig,
    dof: usize,
) -> Check {
    let per_joint = "one per joint";
    length("robot.q0", robot.q0.len(), dof, per_joint)?;
    length("robot.qd0", robot.qd0.len(), dof, per_joint)?;
    if let Some(tau) = &controller.tau {
        length("controller.tau", tau.len(), dof, per_joint)?;
    }
    if let Some(rows) = &controller.schedule {
        for (i, row) in rows.iter().enumerate() {
            length(
                &format!("controller.schedule.{i}"),
                row.len(),
                dof + 1,
                "t and one torque per joint",
            )?;
        }
    }
    let axis_lists = [
        ("controller.kp", &controller.kp),
        ("controller.kd", &controller.kd),
        ("controller.md", &controller.md),
        ("controller.inner_kp", &controller.inner_kp),
        ("controller.inner_kd", &controller.inner_kd),
    ];
    let mut cartesian: Vec<(&str, Option<usize>)> = Vec::new();
    if controller.kind.is_operational_space() {
        cartesian.extend(
            axis_lists
                .iter()
                .map(|(key, values)| (*key, values.as_ref().and_then(PerAxis::list_len))),
        );
    } else {
        for (key, values) in axis_lists {
            per_axis_length(key, values, dof, per_joint)?;
        }
        per_axis_length("controller.ki", &controller.ki, dof, per_joint)?;
        per_axis_length("controller.lambda", &controller.lambda, dof, per_joint)?;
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
