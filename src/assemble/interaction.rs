//! From a scene to an operational-space or interaction controller: its gains per task
//! axis, its internal model, its contact surface, and the checks that turn a scene the law
//! cannot run into a bad-input error before anything is simulated (a reference that is not the
//! ee position, an unreachable target, a singular start, a force law with nothing to press on).

use super::internal_model::internal_dynamics as internal_model;
use super::{base_pose, effort_limits};
use crate::analytic::{closed_form_ik, singularities};
use crate::config::NoConfig;
use crate::config::PerAxis;
use crate::control::force_filter::ForceFilter;
use crate::control::interaction::{
    Admittance, ContactSurface, ForceControl, Impedance, NormalForceLoop, NormalForcePi,
    ParallelForcePosition,
};
use crate::control::nullspace::{NullSpace, NullSpacePosture};
use crate::control::operational_space::{
    EeTask, OsInverseDynamics, OsPdGravity, SINGULAR_SIGMA_MIN,
};
use crate::control::task_config::{SingularityConfig, SingularityPolicy, TaskChoice};
use crate::control::task_law::TaskLaw;
use crate::control::Controller;
use crate::kinematics::ik::{dls_ik, DlsOptions, IkError};
use crate::multibody::Model;
use crate::scene::{GravityMode, ObjectConfig, ReferenceKind, Scene, SceneError};
use crate::task::orientation::{from_rpy, from_wxyz};
use nalgebra::{DVector, Isometry3, Point3, Unit, UnitQuaternion, Vector3};
use std::sync::Arc;

/// What every operational-space law starts from: the scene's task (in the internal model's
/// kinematics, with its orientation target), the null-space posture and the force filter, after
/// the checks every such law shares (a start that is not singular, a reachable target).
struct OsSetup {
    task: EeTask,
    posture: Option<NullSpacePosture>,
    filter: ForceFilter,
}

fn os_setup(scene: &Scene, model: &Arc<Model>) -> Result<OsSetup, SceneError> {
    let kind = scene.controller.kind.as_str();
    let base = base_pose(scene);
    let c = &scene.controller;
    let choice = c.task.clone().unwrap_or_default();
    let singularity = c.singularity.clone().unwrap_or_default();
    let task_key = if c.task.is_some() {
        "controller.task"
    } else {
        "controller.kind"
    };
    let physical = EeTask::with_choice(model.clone(), base, &choice, &singularity)
        .map_err(|e| scene.error(task_key, e.to_string()))?;
    let orientation = orientation_target(scene, model)?;
    check_start(scene, model, physical.clone(), kind)?;
    // Reachability is a question about the ee position: the position task, whatever the law's.
    let position = if physical.is_position() {
        physical.clone()
    } else {
        EeTask::with_choice(model.clone(), base, &TaskChoice::Position, &singularity)
            .map_err(|e| scene.error(task_key, e.to_string()))?
    };
    check_reachable(scene, model, base, position)?;

    // The law's kinematics are its internal model's: a length error moves where it thinks the ee is.
    let kin_model = if c.model.length_scale == 1.0 {
        model.clone()
    } else {
        Arc::new(model.scaled(1.0, c.model.length_scale))
    };
    let task = EeTask::with_choice(kin_model, base, &choice, &singularity)
        .map_err(|e| scene.error("controller.model", e.to_string()))?
        .with_orientation(orientation);
    Ok(OsSetup {
        posture: posture(scene, model)?,
        filter: ForceFilter::new(c.force_filter_hz),
        task,
    })
}

impl OsSetup {
    /// The force laws' C_F on the scene's one surface.
    fn force_loop(&self, scene: &Scene, kind: &str) -> Result<NormalForceLoop, SceneError> {
        let force = NormalForceLoop::new(
            &self.task,
            contact_surface(scene, &self.task, kind)?,
            force_pi(scene)?,
        );
        let force = match scene.controller.approach_speed {
            Some(v_a) => force.with_approach_speed(v_a),
            None => force,
        };
        Ok(match scene.controller.contact_threshold {
            Some(threshold) => force.with_contact_threshold(threshold),
            None => force,
        })
    }

    /// The inverse-dynamics skeleton of the task: the internal model, the posture and, for a law
    /// that uses the sensed force, the filter.
    fn skeleton(
        &self,
        scene: &Scene,
        model: &Arc<Model>,
        force: bool,
    ) -> Result<TaskLaw, SceneError> {
        let law = TaskLaw::new(self.task.clone(), internal_model(scene, model)?)
            .with_posture(self.posture.clone());
        // A force law is told the drive's limits: its integral is held while they clip it.
        Ok(if force {
            law.with_filter(self.filter.clone())
                .with_effort_limits(effort_limits(&scene.robot.actuators.effort_limit, model))
        } else {
            law
        })
    }

    /// Gains per task axis of `key` ([`task_gains`]).
    fn axes(
        &self,
        scene: &Scene,
        key: &str,
        values: &Option<PerAxis>,
    ) -> Result<DVector<f64>, SceneError> {
        task_gains(scene, &self.task, key, values)
    }
}

/// `os_pd_gravity` and `compliance` (the same law under two names): `kp`, `kd`, `gravity`
/// ("model", the default, or "none").
fn pd_gravity(
    scene: &Scene,
    model: &Arc<Model>,
    name: &'static str,
) -> Result<Box<dyn Controller>, SceneError> {
    let c = &scene.controller;
    let os = os_setup(scene, model)?;
    let dynamics = match c.gravity {
        None | Some(GravityMode::Model) => Some(internal_model(scene, model)?),
        Some(GravityMode::None) => None,
        Some(GravityMode::Desired) => {
            return Err(scene.error(
                "controller.gravity",
                format!("expected \"model\" or \"none\" for kind \"{name}\" (\"desired\" is a joint-space option)"),
            ))
        }
    };
    let nullspace = match &os.posture {
        Some(p) => Some(NullSpace::new(
            internal_model(scene, model)?,
            os.task.dim(),
            p.clone(),
        )),
        None => None,
    };
    Ok(Box::new(
        OsPdGravity::new(
            name,
            os.task.clone(),
            dynamics,
            os.axes(scene, "controller.kp", &c.kp)?,
            os.axes(scene, "controller.kd", &c.kd)?,
        )
        .with_nullspace(nullspace),
    ))
}

/// Builds `os_pd_gravity`.
pub fn os_pd_gravity(
    scene: &Scene,
    model: &Arc<Model>,
    _: Option<&NoConfig>,
) -> Result<Box<dyn Controller>, SceneError> {
    pd_gravity(scene, model, "os_pd_gravity")
}

/// Builds `compliance`.
pub fn compliance(
    scene: &Scene,
    model: &Arc<Model>,
    _: Option<&NoConfig>,
) -> Result<Box<dyn Controller>, SceneError> {
    pd_gravity(scene, model, "compliance")
}

/// Builds `os_inverse_dynamics`: `kp`, `kd`.
pub fn os_inverse_dynamics(
    scene: &Scene,
    model: &Arc<Model>,
    _: Option<&NoConfig>,
) -> Result<Box<dyn Controller>, SceneError> {
    let c = &scene.controller;
    let os = os_setup(scene, model)?;
    Ok(Box::new(OsInverseDynamics::new(
        os.skeleton(scene, model, false)?,
        os.axes(scene, "controller.kp", &c.kp)?,
        os.axes(scene, "controller.kd", &c.kd)?,
    )))
}

/// Builds `impedance`: `md`, `kd`, `kp`, `force_filter_hz`.
pub fn impedance(
    scene: &Scene,
    model: &Arc<Model>,
    _: Option<&NoConfig>,
) -> Result<Box<dyn Controller>, SceneError> {
    let c = &scene.controller;
    let os = os_setup(scene, model)?;
    Ok(Box::new(Impedance::new(
        os.skeleton(scene, model, true)?,
        os.axes(scene, "controller.md", &c.md)?,
        os.axes(scene, "controller.kd", &c.kd)?,
        os.axes(scene, "controller.kp", &c.kp)?,
    )))
}

/// Builds `admittance`: `md`, `kd`, `kp`, `inner_kp`, `inner_kd`, `force_filter_hz`.
pub fn admittance(
    scene: &Scene,
    model: &Arc<Model>,
    _: Option<&NoConfig>,
) -> Result<Box<dyn Controller>, SceneError> {
    let c = &scene.controller;
    let os = os_setup(scene, model)?;
    let frame = (
        os.axes(scene, "controller.md", &c.md)?,
        os.axes(scene, "controller.kd", &c.kd)?,
        os.axes(scene, "controller.kp", &c.kp)?,
    );
    let inner = (
        os.axes(scene, "controller.inner_kp", &c.inner_kp)?,
        os.axes(scene, "controller.inner_kd", &c.inner_kd)?,
    );
    Ok(Box::new(Admittance::new(
        os.skeleton(scene, model, true)?,
        frame,
        inner,
    )))
}

/// Builds `force`: `kf`, `ki_f`, `fd`, `inner_kp`, `inner_kd`, `force_filter_hz`.
pub fn force(
    scene: &Scene,
    model: &Arc<Model>,
    _: Option<&NoConfig>,
) -> Result<Box<dyn Controller>, SceneError> {
    let c = &scene.controller;
    let os = os_setup(scene, model)?;
    Ok(Box::new(ForceControl::new(
        os.skeleton(scene, model, true)?,
        os.force_loop(scene, "force")?,
        os.axes(scene, "controller.inner_kp", &c.inner_kp)?,
        os.axes(scene, "controller.inner_kd", &c.inner_kd)?,
    )))
}

/// Builds `parallel_force_position`: `kp`, `kd`, `kf`, `ki_f`, `fd`, `force_filter_hz`.
pub fn parallel_force_position(
    scene: &Scene,
    model: &Arc<Model>,
    _: Option<&NoConfig>,
) -> Result<Box<dyn Controller>, SceneError> {
    let c = &scene.controller;
    let os = os_setup(scene, model)?;
    Ok(Box::new(ParallelForcePosition::new(
        os.skeleton(scene, model, true)?,
        os.force_loop(scene, "parallel_force_position")?,
        os.axes(scene, "controller.kp", &c.kp)?,
        os.axes(scene, "controller.kd", &c.kd)?,
    )))
}

/// R_d, the orientation the angular rows hold: `controller.orientation` ([w, x, y, z]),
/// `controller.orientation_rpy`, or else the tool's orientation at `robot.q0` (world). A
/// reference orientation path starts from it.
pub fn orientation_target(
    scene: &Scene,
    model: &Arc<Model>,
) -> Result<UnitQuaternion<f64>, SceneError> {
    let c = &scene.controller;
    if let Some(q) = c.orientation {
        return from_wxyz(q).map_err(|e| scene.error("controller.orientation", e.to_string()));
    }
    if let Some(rpy) = c.orientation_rpy {
        return from_rpy(rpy).map_err(|e| scene.error("controller.orientation_rpy", e.to_string()));
    }
    // The rotation is the tool frame's whatever the task's rows: the position task fits any arm.
    let mut tool = EeTask::with_choice(
        model.clone(),
        base_pose(scene),
        &TaskChoice::Position,
        &SingularityConfig::default(),
    )
    .map_err(|e| scene.error("robot.ee_link", e.to_string()))?;
    Ok(tool.eval(&scene.robot.q0, &scene.robot.qd0).rotation)
}

/// The joint posture of `[controller.nullspace]`, from `robot.q0` to `q_posture` (q0 when
/// omitted); None without the table.
fn posture(scene: &Scene, model: &Model) -> Result<Option<NullSpacePosture>, SceneError> {
    let Some(ns) = &scene.controller.nullspace else {
        return Ok(None);
    };
    let n = model.dof();
    let per_joint = |key: &str, v: &PerAxis| {
        v.resolve(n).map(DVector::from_vec).ok_or_else(|| {
            scene.error(
                key,
                format!("expected {n} values (one per joint) or one number"),
            )
        })
    };
    let kp = per_joint("controller.nullspace.kp", &ns.kp)?;
    let kd = per_joint("controller.nullspace.kd", &ns.kd)?;
    let q0 = DVector::from_column_slice(&scene.robot.q0);
    let target = ns
        .q_posture
        .as_ref()
        .map_or_else(|| q0.clone(), |q| DVector::from_column_slice(q));
    if target.len() != n {
        return Err(scene.error(
            "controller.nullspace.q_posture",
            format!("expected {n} values (one per joint), got {}", target.len()),
        ));
    }
    Ok(Some(NullSpacePosture::new(
        kp,
        kd,
        q0,
        target,
        ns.move_time,
    )))
}

/// Gains per task axis: a scalar, one value per task axis, or x, y, z (the task's axes taken).
fn task_gains(
    scene: &Scene,
    task: &EeTask,
    key: &str,
    values: &Option<PerAxis>,
) -> Result<DVector<f64>, SceneError> {
    let Some(values) = values else {
        return Err(scene.error(key, "missing required key"));
    };
    let m = task.dim();
    match values {
        PerAxis::Scalar(x) => Ok(DVector::from_element(m, *x)),
        PerAxis::List(v) if v.len() == m => Ok(DVector::from_column_slice(v)),
        PerAxis::List(v) if v.len() == 3 => Ok(task.select(&Vector3::new(v[0], v[1], v[2]))),
        PerAxis::List(v) => Err(scene.error(
            key,
            format!(
                "expected {m} values (one per ee task axis, world axes {:?}) or 3 (x, y, z), got {}",
                task.rows(),
                v.len()
            ),
        )),
    }
}

/// One gain along the surface normal: a number or a one-element list.
fn normal_gain(scene: &Scene, key: &str, values: &Option<PerAxis>) -> Result<f64, SceneError> {
    match values {
        None => Ok(0.0),
        Some(PerAxis::Scalar(x)) => Ok(*x),
        Some(PerAxis::List(v)) if v.len() == 1 => Ok(v[0]),
        Some(PerAxis::List(v)) => Err(scene.error(
            key,
            format!(
                "expected one number (the gain along the wall normal), got {} values",
                v.len()
            ),
        )),
    }
}

fn force_pi(scene: &Scene) -> Result<NormalForcePi, SceneError> {
    let c = &scene.controller;
    if c.kf.is_none() {
        return Err(scene.error("controller.kf", "missing required key"));
    }
    let kf = normal_gain(scene, "controller.kf", &c.kf)?;
    let ki = normal_gain(scene, "controller.ki_f", &c.ki_f)?;
    let fd =
        c.fd.ok_or_else(|| scene.error("controller.fd", "missing required key"))?;
    if fd < 0.0 {
        return Err(scene.error(
            "controller.fd",
            format!("expected a force >= 0 N (the magnitude the tool presses on the wall with), got {fd}"),
        ));
    }
    Ok(NormalForcePi::new(kf, ki, fd))
}

/// The surface a force law presses on: the scene's one wall, or else its one cube's top face.
fn contact_surface(scene: &Scene, task: &EeTask, kind: &str) -> Result<ContactSurface, SceneError> {
    let walls: Vec<(usize, &crate::scene::WallObject)> = scene
        .objects
        .iter()
        .enumerate()
        .filter_map(|(i, o)| match o {
            ObjectConfig::Wall(w) => Some((i, w)),
            _ => None,
        })
        .collect();
    let cubes: Vec<&crate::scene::CubeObject> = scene
        .objects
        .iter()
        .filter_map(|o| match o {
            ObjectConfig::Cube(c) => Some(c),
            _ => None,
        })
        .collect();
    let (key, surface) = match (walls.as_slice(), cubes.as_slice()) {
        ([(i, w)], _) => (
            format!("objects.{i}.normal"),
            ContactSurface {
                point: Vector3::from(w.point),
                normal: Unit::new_normalize(Vector3::from(w.normal)),
            },
        ),
        ([], [cube]) => (
            "objects".to_string(),
            ContactSurface {
                point: Vector3::from(cube.center) + Vector3::z() * (cube.size / 2.0),
                normal: Vector3::z_axis(),
            },
        ),
        ([], []) => {
            return Err(scene.error(
                "objects",
                format!("the \"{kind}\" controller needs a surface to press on: add a [[objects]] entry with kind = \"wall\" (or a cube, pressed on its top face)"),
            ))
        }
        ([], _) => {
            return Err(scene.error(
                "objects",
                format!("the \"{kind}\" controller presses on one surface, but the scene has {} cubes and no wall; add the wall to press on", cubes.len()),
            ))
        }
        (_, _) => {
            return Err(scene.error(
                "objects",
                format!("the \"{kind}\" controller presses on one wall, but the scene has {}", walls.len()),
            ))
        }
    };
    // The force is controlled along n, which must be a direction the ee can move in.
    let in_task = task.select(&surface.normal).norm();
    if in_task < 1.0 - 1e-9 {
        return Err(scene.error(
            key,
            format!(
                "the surface normal {:?} leaves the ee task's world axes {:?}",
                surface.normal.as_slice(),
                task.rows()
            ),
        ));
    }
    Ok(surface)
}

/// A (near) singular start would stop the run at its first step: refuse it up front.
fn check_start(
    scene: &Scene,
    model: &Model,
    mut task: EeTask,
    kind: &str,
) -> Result<(), SceneError> {
    let (threshold, what) = (task.sigma_threshold(), task.what());
    if task.policy() == SingularityPolicy::Damp {
        // The damped laws act through singularities: nothing to refuse.
        return Ok(());
    }
    let state = task.eval(&scene.robot.q0, &scene.robot.qd0);
    if state.sigma_min >= threshold {
        return Ok(());
    }
    let hint = singularities(model)
        .ok()
        .and_then(|conds| {
            conds
                .into_iter()
                .min_by(|a, b| {
                    a.residual(&scene.robot.q0)
                        .abs()
                        .total_cmp(&b.residual(&scene.robot.q0).abs())
                })
                .map(|c| format!(" ({} is singular where {})", model.name, c.equation))
        })
        .unwrap_or_default();
    Err(scene.error(
        "robot.q0",
        format!(
            "the start is singular for the \"{kind}\" law: the ee {what} Jacobian's smallest singular value is {:.3e}, below {threshold} m/rad{hint}",
            state.sigma_min
        ),
    ))
}

/// The straight ee segments the reference asks for, each with the key that names its end:
/// start → target (`hold`, `double_s`), waypoint to waypoint (`cubic`, `quintic`, whose splines
/// stay near the chords), start → start + v T (`cartesian_line`). A `sine` is not checked.
fn reference_segments(
    scene: &Scene,
    start: &Vector3<f64>,
    rows: &[usize],
) -> Vec<(String, Vector3<f64>, Vector3<f64>)> {
    let r = &scene.reference;
    // A point of the task's length (planar: x, z) keeps the start's other coordinates.
    let world = |v: &[f64]| -> Vector3<f64> {
        if v.len() == 3 {
            return Vector3::new(v[0], v[1], v[2]);
        }
        let mut p = *start;
        for (value, &axis) in v.iter().zip(rows) {
            p[axis] = *value;
        }
        p
    };
    let mut segments = Vec::new();
    if let Some(target) = &r.target {
        segments.push(("reference.target".to_string(), *start, world(target)));
    }
    if let Some(waypoints) = &r.waypoints {
        let mut from = waypoints.first().map_or(*start, |w| world(w));
        for (i, w) in waypoints.iter().enumerate() {
            let to = world(w);
            segments.push((format!("reference.waypoints.{i}"), from, to));
            from = to;
        }
    }
    if r.kind == ReferenceKind::CartesianLine {
        if let (Some(v), Some(d)) = (&r.velocity, r.duration) {
            let v = world(v)
                - if v.len() == 3 {
                    Vector3::zeros()
                } else {
                    *start
                };
            segments.push(("reference.velocity".to_string(), *start, start + v * d));
        }
    }
    segments
}

/// Points checked per reference segment: 1 cm apart on a 1 m move, far finer than any
/// unreachable region of armlab's robots (scara3's inner hole has a 0.1 m radius).
const PATH_SAMPLES: usize = 100;

/// Why the real robot cannot put its ee at world point `p` without a (near) singular
/// configuration, if it cannot.
fn unreachable_reason(
    scene: &Scene,
    model: &Model,
    base: &Isometry3<f64>,
    task: &mut EeTask,
    p: &Vector3<f64>,
) -> Option<String> {
    let local = base.inverse_transform_point(&Point3::from(*p)).coords;
    let solutions = match closed_form_ik(model, &local) {
        Err(IkError::NoClosedForm { .. }) => {
            dls_ik(model, &local, &scene.robot.q0, &DlsOptions::default()).map(|q| vec![q])
        }
        other => other,
    };
    let solutions = match solutions {
        Ok(s) => s,
        Err(e) => return Some(format!("out of the robot's reach: {e}")),
    };
    let zero = vec![0.0; model.dof()];
    let best = solutions
        .iter()
        .map(|q| task.eval(q, &zero).sigma_min_value())
        .fold(0.0f64, f64::max);
    (best < SINGULAR_SIGMA_MIN).then(|| {
        format!(
            "reachable only at a singular configuration (smallest singular value of the ee position Jacobian {best:.3e} < {SINGULAR_SIGMA_MIN} m/rad)"
        )
    })
}

/// The reference's path must stay inside the real robot's reach, away from singularities: an
/// operational-space law would otherwise stop mid-run (or never arrive).
fn check_reachable(
    scene: &Scene,
    model: &Model,
    base: Isometry3<f64>,
    mut task: EeTask,
) -> Result<(), SceneError> {
    let start = task.eval(&scene.robot.q0, &scene.robot.qd0).x_world;
    let fmt = |p: &Vector3<f64>| format!("({}, {}, {})", p.x, p.y, p.z);
    for (key, from, to) in reference_segments(scene, &start, task.rows()) {
        if let Some(reason) = unreachable_reason(scene, model, &base, &mut task, &to) {
            return Err(scene.error(
                key,
                format!("the ee point {} m (world) is {reason}", fmt(&to)),
            ));
        }
        for k in 1..PATH_SAMPLES {
            let p = from + (to - from) * (k as f64 / PATH_SAMPLES as f64);
            if let Some(reason) = unreachable_reason(scene, model, &base, &mut task, &p) {
                let p = Vector3::new(
                    (p.x * 1e4).round() / 1e4,
                    (p.y * 1e4).round() / 1e4,
                    (p.z * 1e4).round() / 1e4,
                );
                return Err(scene.error(
                    key,
                    format!(
                        "the straight ee path from {} to {} m (world) passes through {}, which is {reason}",
                        fmt(&from),
                        fmt(&to),
                        fmt(&p)
                    ),
                ));
            }
        }
    }
    Ok(())
}
