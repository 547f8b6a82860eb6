//! The simulation loop of DESIGN.md: sensors → controller → torque held for one period → plant.
//! One code path for both plants. Numerical trouble stops the run and keeps what was recorded.

use crate::control::{build_controller, ControlInput, Controller};
use crate::dynamics::Dynamics;
use crate::engine::WorldObject;
use crate::kinematics::ee_position;
use crate::plant::{AnalyticPlant, Plant, RapierPlant, SpringWall, Tolerances};
use crate::record::{RrdRecorder, Sample, Summary, Trace, ViewerObject};
use crate::reference::{RefSample, Reference};
use crate::robot::{load_urdf, LoadOptions, Model, Shape};
use crate::scene::{ModelChoice, ObjectConfig, PlantKind, Scene, SceneError, Space};
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use std::path::PathBuf;
use std::sync::Arc;

/// Joint speeds beyond this (rad/s or m/s) mean the simulation has blown up.
pub const BLOW_UP_SPEED: f64 = 1e4;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scene or its files are wrong (exit code 2).
    #[error("{0}")]
    BadInput(String),
    /// Something else failed (exit code 1).
    #[error("{0}")]
    Failed(String),
}

impl From<SceneError> for RunError {
    fn from(e: SceneError) -> Self {
        RunError::BadInput(e.to_string())
    }
}

/// Where the optional rerun recording goes.
#[derive(Debug, Clone, Default)]
pub struct RrdOptions {
    pub path: Option<PathBuf>,
    pub spawn: bool,
}

/// A finished (or stopped) run.
pub struct RunOutput {
    pub trace: Trace,
    pub summary: Summary,
    /// The robot the run used.
    pub model: Arc<Model>,
}

/// A scene made ready to run: the robot, its base, the reference.
pub struct Prepared {
    pub model: Arc<Model>,
    pub base: Isometry3<f64>,
}

/// World pose of the robot's root link (`robot.base`, `robot.base_rpy`).
pub fn base_pose(scene: &Scene) -> Isometry3<f64> {
    let [x, y, z] = scene.robot.base;
    let [r, p, yw] = scene.robot.base_rpy;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yw),
    )
}

/// Loads the scene's robot and checks the scene against it.
pub fn prepare(scene: &Scene) -> Result<Prepared, RunError> {
    prepare_loaded(scene, load_robot(scene)?)
}

/// The scene's robot as the URDF describes it (`robot.urdf`, with `robot.ee` as the tool), before
/// [`prepare_loaded`] places it in the scene.
pub fn load_robot(scene: &Scene) -> Result<Model, RunError> {
    let options = LoadOptions {
        ee: scene.robot.ee.clone(),
        ..LoadOptions::default()
    };
    load_urdf(&scene.robot.urdf, &options)
        .map_err(|e| RunError::BadInput(format!("{}: robot.urdf: {e}", scene.path.display())))
}

/// [`prepare`] with the robot already loaded by [`load_robot`] (a batch loads each robot once for
/// all its runs: [`crate::batch::RobotCache`]).
pub fn prepare_loaded(scene: &Scene, model: Model) -> Result<Prepared, RunError> {
    scene.validate_against_dof(model.dof())?;
    let base = base_pose(scene);
    // Gravity is fixed in the world: a tilted base sees it rotated.
    let mut model = model;
    model.gravity =
        base.rotation.inverse() * Vector3::new(0.0, 0.0, -crate::robot::STANDARD_GRAVITY);
    Ok(Prepared {
        model: Arc::new(model),
        base,
    })
}

/// The scene's objects as the engine builds them.
pub fn engine_objects(scene: &Scene) -> Vec<WorldObject> {
    const DEFAULT_FRICTION: f64 = 0.5;
    scene
        .objects
        .iter()
        .map(|o| match o {
            ObjectConfig::Table(t) => WorldObject::Table {
                top_center: Vector3::from(t.top_center),
                size: Vector3::from(t.size),
                friction: t.friction.unwrap_or(DEFAULT_FRICTION),
            },
            ObjectConfig::Cube(c) => WorldObject::Cube {
                center: Vector3::from(c.center),
                size: c.size,
                mass: c.mass,
                friction: c.friction.unwrap_or(DEFAULT_FRICTION),
            },
            ObjectConfig::Wall(w) => WorldObject::Wall {
                point: Vector3::from(w.point),
                normal: Unit::new_normalize(Vector3::from(w.normal)),
                size: w.size,
                stiffness: w.stiffness,
                damping: w.damping.unwrap_or(0.0),
                friction: w.friction.unwrap_or(DEFAULT_FRICTION),
            },
        })
        .collect()
}

/// The scene's objects as the viewer draws them (initial poses).
pub fn viewer_objects(scene: &Scene) -> Vec<ViewerObject> {
    const PLATE_THICKNESS: f64 = 0.02;
    scene
        .objects
        .iter()
        .enumerate()
        .map(|(i, o)| match o {
            ObjectConfig::Table(t) => ViewerObject {
                name: format!("table{i}"),
                shape: Shape::Box {
                    size: Vector3::from(t.size),
                },
                pose: Isometry3::translation(
                    t.top_center[0],
                    t.top_center[1],
                    t.top_center[2] - t.size[2] / 2.0,
                ),
                rgba: [0.6, 0.45, 0.3, 1.0],
            },
            ObjectConfig::Cube(c) => ViewerObject {
                name: format!("cube{i}"),
                shape: Shape::Box {
                    size: Vector3::repeat(c.size),
                },
                pose: Isometry3::translation(c.center[0], c.center[1], c.center[2]),
                rgba: [0.8, 0.2, 0.2, 1.0],
            },
            ObjectConfig::Wall(w) => {
                let normal = Unit::new_normalize(Vector3::from(w.normal));
                let rot = crate::plant::analytic::plate_rotation(&normal);
                // The drawn plate lies behind its contact surface.
                let centre = Vector3::from(w.point) - normal.into_inner() * PLATE_THICKNESS / 2.0;
                ViewerObject {
                    name: format!("wall{i}"),
                    shape: Shape::Box {
                        size: Vector3::new(w.size[0], w.size[1], PLATE_THICKNESS),
                    },
                    pose: Isometry3::from_parts(centre.into(), rot),
                    rgba: if w.stiffness.is_some() {
                        [0.3, 0.7, 0.3, 0.8]
                    } else {
                        [0.5, 0.5, 0.55, 0.8]
                    },
                }
            }
        })
        .collect()
}

/// Builds the scene's plant of the given kind.
pub fn build_plant(
    scene: &Scene,
    prepared: &Prepared,
    kind: PlantKind,
) -> Result<Box<dyn Plant>, RunError> {
    let q0 = &scene.robot.q0;
    let qd0 = &scene.robot.qd0;
    let dt = scene.plant.dt;
    match kind {
        PlantKind::Rapier => {
            let plant = RapierPlant::new(
                &prepared.model,
                prepared.base,
                &engine_objects(scene),
                dt,
                q0,
                qd0,
            )
            .map_err(|e| RunError::BadInput(format!("{}: objects: {e}", scene.path.display())))?;
            Ok(Box::new(plant))
        }
        PlantKind::Analytic => {
            let mut walls = Vec::new();
            for (i, o) in scene.objects.iter().enumerate() {
                match o {
                    ObjectConfig::Wall(w) if w.stiffness.is_some() => walls.push(SpringWall {
                        object: i,
                        point: Vector3::from(w.point),
                        normal: Unit::new_normalize(Vector3::from(w.normal)),
                        stiffness: w.stiffness.unwrap_or(0.0),
                        damping: w.damping.unwrap_or(0.0),
                    }),
                    other => {
                        return Err(RunError::BadInput(format!(
                            "{}: objects.{i}: a {} has no analytic model (only a wall with `stiffness` does); run it with plant.kind = \"rapier\"",
                            scene.path.display(),
                            match other {
                                ObjectConfig::Wall(_) => "rigid wall",
                                ObjectConfig::Table(_) => "table",
                                ObjectConfig::Cube(_) => "cube",
                            }
                        )))
                    }
                }
            }
            let dynamics = plant_dynamics(scene, &prepared.model)?;
            let tolerances = Tolerances {
                rtol: scene.plant.rtol,
                atol: scene.plant.atol,
                ..Tolerances::default()
            };
            let plant = AnalyticPlant::new(
                prepared.model.clone(),
                dynamics,
                prepared.base,
                walls,
                scene.objects.len(),
                dt,
                tolerances,
                q0,
                qd0,
            )
            .map_err(|e| RunError::Failed(e.to_string()))?;
            Ok(Box::new(plant))
        }
    }
}

/// The analytic plant's true model: closed form where one exists (or asked for), else generic.
fn plant_dynamics(scene: &Scene, model: &Arc<Model>) -> Result<Box<dyn Dynamics>, RunError> {
    let tilted =
        (model.gravity - Vector3::new(0.0, 0.0, -crate::robot::STANDARD_GRAVITY)).norm() > 1e-12;
    let generic =
        || Box::new(crate::dynamics::GenericDynamics::new(model.clone())) as Box<dyn Dynamics>;
    match scene.plant.model {
        Some(ModelChoice::Generic) => Ok(generic()),
        Some(ModelChoice::ClosedForm) => {
            if tilted {
                return Err(RunError::BadInput(format!(
                    "{}: plant.model: the closed-form models assume gravity along the base's −z; a tilted robot.base_rpy needs plant.model = \"generic\"",
                    scene.path.display()
                )));
            }
            crate::analytic::closed_form(model).map_err(|e| {
                RunError::BadInput(format!("{}: plant.model: {e}", scene.path.display()))
            })
        }
        None if tilted => Ok(generic()),
        None => Ok(crate::analytic::closed_form(model).unwrap_or_else(|_| generic())),
    }
}

/// The ee position in the world at configuration q.
fn ee_world(prepared: &Prepared, data: &mut crate::dynamics::Data, q: &[f64]) -> Vector3<f64> {
    (prepared.base * nalgebra::Point3::from(ee_position(&prepared.model, data, q))).coords
}

/// The reference's start: q0 in joint space, the initial ee position in Cartesian space.
fn reference_start(scene: &Scene, prepared: &Prepared) -> Vec<f64> {
    match scene.reference.space {
        Space::Joint => scene.robot.q0.clone(),
        Space::Cartesian => {
            let mut data = crate::dynamics::Data::new(&prepared.model);
            ee_world(prepared, &mut data, &scene.robot.q0)
                .as_slice()
                .to_vec()
        }
    }
}

/// True when a joint-space law gets a Cartesian reference, which is then mapped to joints
/// through IK ([`crate::reference::JointMap`]).
pub fn maps_reference_to_joints(scene: &Scene) -> bool {
    use crate::scene::ControllerKind;
    scene.reference.space == Space::Cartesian
        && !scene.controller.kind.is_operational_space()
        && !matches!(
            scene.controller.kind,
            ControllerKind::None | ControllerKind::Torque
        )
}

/// The reference the controller sees: mapped to joints where [`maps_reference_to_joints`].
fn joint_reference(
    scene: &Scene,
    prepared: &Prepared,
    reference: Box<dyn Reference>,
) -> Result<Box<dyn Reference>, RunError> {
    if !maps_reference_to_joints(scene) {
        return Ok(reference);
    }
    let map = crate::reference::JointMap::new(
        reference,
        prepared.model.clone(),
        prepared.base,
        &scene.robot.q0,
        scene.plant.dt,
        scene.plant.duration,
    )
    .map_err(|e| RunError::BadInput(format!("{}: reference: {e}", scene.path.display())))?;
    Ok(Box::new(map))
}

/// Why a state means the run must stop, if it does.
fn numerical_trouble(q: &[f64], qd: &[f64]) -> Option<String> {
    if q.iter().chain(qd).any(|v| !v.is_finite()) {
        return Some("the state became NaN or infinite".into());
    }
    if let Some(v) = qd.iter().map(|v| v.abs()).reduce(f64::max) {
        if v > BLOW_UP_SPEED {
            return Some(format!(
                "blow-up: a joint speed reached {v:.3e} (limit {BLOW_UP_SPEED:e})"
            ));
        }
    }
    None
}

/// Runs a scene on the plant of `kind`.
pub fn run_scene(scene: &Scene, kind: PlantKind, rrd: &RrdOptions) -> Result<RunOutput, RunError> {
    run_prepared(scene, prepare(scene)?, kind, rrd)
}

/// [`run_scene`] once the scene is prepared.
pub fn run_prepared(
    scene: &Scene,
    prepared: Prepared,
    kind: PlantKind,
    rrd: &RrdOptions,
) -> Result<RunOutput, RunError> {
    let mut plant = build_plant(scene, &prepared, kind)?;
    let mut controller = build_controller(scene, &prepared.model)?;
    let reference = scene.build_reference(&reference_start(scene, &prepared))?;
    let reference = joint_reference(scene, &prepared, reference)?;
    let mut recorder = match (&rrd.path, rrd.spawn) {
        (None, false) => None,
        (path, spawn) => {
            let mut r =
                RrdRecorder::open(&format!("armlab_{}", scene.name), path.as_deref(), spawn)
                    .map_err(|e| RunError::Failed(e.to_string()))?;
            r.log_robot_geometry(&prepared.model)
                .map_err(|e| RunError::Failed(e.to_string()))?;
            r.log_objects(&viewer_objects(scene))
                .map_err(|e| RunError::Failed(e.to_string()))?;
            Some(r)
        }
    };
    let trace = simulate(
        scene,
        &prepared,
        plant.as_mut(),
        controller.as_mut(),
        reference.as_ref(),
        recorder.as_mut(),
    )?;
    if let Some(r) = recorder {
        r.finish().map_err(|e| RunError::Failed(e.to_string()))?;
    }
    let mut summary = Summary::from_trace(&trace);
    summary.extra.insert(
        "controller".into(),
        serde_json::Value::Object(controller.info()),
    );
    Ok(RunOutput {
        trace,
        summary,
        model: prepared.model,
    })
}

/// The loop itself, on any plant and controller.
pub fn simulate(
    scene: &Scene,
    prepared: &Prepared,
    plant: &mut dyn Plant,
    controller: &mut dyn Controller,
    reference: &dyn Reference,
    mut recorder: Option<&mut RrdRecorder>,
) -> Result<Trace, RunError> {
    let model = &prepared.model;
    let n = model.dof();
    let dt = scene.plant.dt;
    let steps = (scene.plant.duration / dt).round() as usize;
    let mut trace = Trace::new(model.name.clone(), plant.kind(), model.joint_names());
    // One sample per step: reserve them all so the trace never reallocates (and copies) mid-run.
    trace.samples.reserve_exact(steps + 1);
    let mut data = crate::dynamics::Data::new(model);
    let mut r = RefSample::zeros(reference.dim());
    let mut tau = vec![0.0; n];
    for k in 0..=steps {
        // Time from the step count, not by accumulation, so that runs are reproducible.
        let t = k as f64 * dt;
        let mut sensors = plant.sensors();
        sensors.t = t;
        reference.sample_into(t, &mut r);
        let stop = numerical_trouble(&sensors.q, &sensors.qd);
        let computed = if stop.is_none() && k < steps {
            let input = ControlInput {
                t,
                dt,
                sensors: &sensors,
                reference: &r,
            };
            controller.compute(&input, &mut tau)
        } else {
            Ok(())
        };
        let stop = stop
            .or_else(|| computed.err().map(|e| e.to_string()))
            .or_else(|| {
                tau.iter()
                    .any(|v| !v.is_finite())
                    .then(|| format!("controller produced a non-finite torque at t = {t} s"))
            });
        // The last row shows the final state; no torque is applied after it.
        if k == steps || stop.is_some() {
            tau.fill(0.0);
        }
        let ee = if sensors.q.iter().all(|v| v.is_finite()) {
            ee_world(prepared, &mut data, &sensors.q)
        } else {
            Vector3::repeat(f64::NAN)
        };
        // A Cartesian reference has no joint target: its columns are NaN and the ee reference is
        // recorded as extras instead (unless it was mapped to joints for a joint-space law).
        let cartesian =
            scene.reference.space == Space::Cartesian && !maps_reference_to_joints(scene);
        let q_ref = if cartesian {
            vec![f64::NAN; n]
        } else {
            r.pos.as_slice().to_vec()
        };
        let mut extras = controller.signals();
        if cartesian {
            for (axis, v) in ["x_ref", "y_ref", "z_ref"].iter().zip(r.pos.iter()) {
                extras.push((axis.to_string(), *v));
            }
        }
        // The sensor vectors are not needed after this step: they move into the sample.
        let sample = Sample {
            t,
            q: sensors.q,
            qd: sensors.qd,
            q_ref,
            tau: tau.clone(),
            ee,
            force: sensors.force,
            force_filtered: controller.filtered_force(),
            extras,
        };
        if let Some(rec) = recorder.as_deref_mut() {
            if stop.is_none() {
                rec.log_step(
                    t,
                    &plant.frame_poses(),
                    &plant.object_poses(),
                    &sample,
                    &contacts_of(plant),
                )
                .map_err(|e| RunError::Failed(e.to_string()))?;
            }
        }
        trace
            .push(sample)
            .map_err(|e| RunError::Failed(e.to_string()))?;
        if let Some(reason) = stop {
            trace.stop(t, reason);
            return Ok(trace);
        }
        if k == steps {
            break;
        }
        if let Err(e) = plant.step(&tau) {
            trace.stop(t + dt, e.to_string());
            return Ok(trace);
        }
    }
    Ok(trace)
}

fn contacts_of(plant: &dyn Plant) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    plant
        .contacts()
        .into_iter()
        .map(|c| (c.point, c.force))
        .collect()
}
