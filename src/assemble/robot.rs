//! The robot of a scene: loaded from its URDF (once per batch with [`RobotCache`]), placed at
//! `robot.base` with gravity rotated into its base frame, and checked against the scene.

use std::path::PathBuf;
use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use super::BuildError;
use crate::dynamics::Data;
use crate::kinematics::ee_position;
use crate::robot::{load_urdf, LoadOptions, Model};
use crate::scene::Scene;

/// A scene made ready to run: the robot, its base, the reference.
pub struct Prepared {
    pub model: Arc<Model>,
    pub base: Isometry3<f64>,
}

impl Prepared {
    /// The ee position in the world at configuration q.
    pub fn ee_world(&self, data: &mut Data, q: &[f64]) -> Vector3<f64> {
        (self.base * Point3::from(ee_position(&self.model, data, q))).coords
    }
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
pub fn prepare(scene: &Scene) -> Result<Prepared, BuildError> {
    prepare_loaded(scene, load_robot(scene)?)
}

/// The scene's robot as the URDF describes it (`robot.urdf`, with `robot.ee` as the tool), before
/// [`prepare_loaded`] places it in the scene.
pub fn load_robot(scene: &Scene) -> Result<Model, BuildError> {
    let options = LoadOptions {
        ee: scene.robot.ee.clone(),
    };
    load_urdf(&scene.robot.urdf, &options)
        .map_err(|e| BuildError::BadInput(format!("{}: robot.urdf: {e}", scene.path.display())))
}

/// The robots a batch of runs (a sweep, a report) uses, each parsed from its URDF once rather
/// than once per run (the parse costs about a tenth of a short analytic run). Keyed by what
/// [`load_robot`] reads; shared by the worker threads.
#[derive(Default)]
pub struct RobotCache {
    loaded: std::sync::Mutex<Vec<RobotEntry>>,
}

/// (`robot.urdf`, `robot.ee`) and the model loaded from them.
type RobotEntry = ((PathBuf, Option<String>), Arc<Model>);

impl RobotCache {
    /// The scene's robot as [`load_robot`] gives it, from the cache when another run loaded it.
    pub fn get(&self, scene: &Scene) -> Result<Model, BuildError> {
        let key = (scene.robot.urdf.clone(), scene.robot.ee.clone());
        let cached = |loaded: &[RobotEntry]| {
            loaded
                .iter()
                .find(|(k, _)| *k == key)
                .map(|(_, m)| m.clone())
        };
        if let Some(m) = cached(&self.lock()) {
            return Ok((*m).clone());
        }
        // Parsed outside the lock so that the other workers do not wait; two workers that miss
        // at once both parse, and the first to finish is kept (the results are equal).
        let model = Arc::new(load_robot(scene)?);
        let mut loaded = self.lock();
        let model = cached(&loaded).unwrap_or_else(|| {
            loaded.push((key, model.clone()));
            model
        });
        Ok((*model).clone())
    }

    /// Each update under the lock is one push, so a poisoned lock still guards consistent data.
    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<RobotEntry>> {
        self.loaded.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// [`prepare`] with the robot already loaded by [`load_robot`] (a sweep loads each robot once for
/// all its runs).
pub fn prepare_loaded(scene: &Scene, model: Model) -> Result<Prepared, BuildError> {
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
