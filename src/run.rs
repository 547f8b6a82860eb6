//! Running a scene: building its plant, controller and reference, then the loop of
//! [`simulation`] (sensors → controller → torque held for one period → plant, one code path for
//! both plants). Numerical trouble stops the run and keeps what was recorded.

mod simulation;

pub use simulation::{
    run_prepared, run_scene, run_with, simulate, Finished, Outputs, Run, RunOutput, StepOutcome,
};

use crate::dynamics::Dynamics;
use crate::engine::WorldObject;
use crate::kinematics::ee_position;
use crate::plant::{AnalyticPlant, Plant, RapierPlant, SpringWall, Tolerances};
use crate::record::ViewerObject;
use crate::reference::Reference;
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

/// The ee position in the world at configuration q (no allocation).
fn ee_world(
    model: &Model,
    base: &Isometry3<f64>,
    data: &mut crate::dynamics::Data,
    q: &[f64],
) -> Vector3<f64> {
    (base * nalgebra::Point3::from(ee_position(model, data, q))).coords
}

/// The reference's start: q0 in joint space, the initial ee position in Cartesian space.
fn reference_start(scene: &Scene, prepared: &Prepared) -> Vec<f64> {
    match scene.reference.space {
        Space::Joint => scene.robot.q0.clone(),
        Space::Cartesian => {
            let mut data = crate::dynamics::Data::new(&prepared.model);
            ee_world(&prepared.model, &prepared.base, &mut data, &scene.robot.q0)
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
