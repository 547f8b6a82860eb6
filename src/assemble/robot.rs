//! The robot of a scene: loaded from its URDF (once per batch, `crate::batch::RobotCache`), placed at
//! `robot.base` with gravity rotated into its base frame, and checked against the scene.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use super::BuildError;
use crate::kinematics::ee_position;
use crate::multibody::Data;
use crate::multibody::Model;
use crate::robot::{load_urdf, LoadOptions};
use crate::scene::{EffortLimit, Scene};

/// A scene's robot made ready to run: the model and where its base stands.
pub struct Prepared {
    /// The robot, its gravity expressed in its base frame.
    pub model: Arc<Model>,
    /// Pose of the robot's base (root link) in the world.
    pub base: Isometry3<f64>,
}

impl Prepared {
    /// The ee position in the world at configuration q.
    pub fn ee_world(&self, data: &mut Data, q: &[f64]) -> Vector3<f64> {
        ee_world(&self.model, &self.base, data, q)
    }
}

/// The ee position in the world of `model` placed at `base`, at configuration q (no allocation:
/// the run loop calls it every step).
pub fn ee_world(model: &Model, base: &Isometry3<f64>, data: &mut Data, q: &[f64]) -> Vector3<f64> {
    (base * Point3::from(ee_position(model, data, q))).coords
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
        ..LoadOptions::default()
    };
    load_urdf(&scene.robot.urdf, &options)
        .map_err(|e| BuildError::BadInput(scene.error("robot.urdf", e.to_string())))
}

/// [`prepare`] with the robot already loaded by [`load_robot`] (a batch loads each robot once for
/// all its runs: [`crate::batch::RobotCache`]).
pub fn prepare_loaded(scene: &Scene, model: Model) -> Result<Prepared, BuildError> {
    scene.validate_against_dof(model.dof())?;
    let base = base_pose(scene);
    // Gravity is fixed in the world: a tilted base sees it rotated.
    let mut model = model;
    model.gravity =
        base.rotation.inverse() * Vector3::new(0.0, 0.0, -crate::multibody::STANDARD_GRAVITY);
    Ok(Prepared {
        model: Arc::new(model),
        base,
    })
}

/// The effort limit per joint that `limit` (`robot.actuators.effort_limit`) gives `model`'s
/// joints (N m or N; the URDF's `effort` for "urdf"), or `None` when the torque is applied as
/// asked. The actuator stage saturates at these, and the force laws are told them.
pub fn effort_limits(limit: &EffortLimit, model: &Model) -> Option<Vec<f64>> {
    match limit {
        EffortLimit::None => None,
        EffortLimit::Urdf => Some(model.joints.iter().map(|j| j.effort).collect()),
        EffortLimit::PerJoint(limits) => Some(limits.clone()),
    }
}
