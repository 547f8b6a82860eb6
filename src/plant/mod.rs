//! Plants: what the controller drives. Both step at the control period with the torque held
//! (zero-order hold) and report the same sensors, so the runner has one code path.

pub mod analytic;
pub mod ode;
pub mod rapier;

pub use analytic::{AnalyticPlant, SpringWall};
pub use ode::{DormandPrince, OdeError, Tolerances};
pub use rapier::RapierPlant;

use nalgebra::{Isometry3, Vector3};

/// What the controller can measure after a step.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensors {
    pub t: f64,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    /// Contact force the environment exerts on the robot, world frame, N (zero without contact).
    pub force: Vector3<f64>,
}

/// A contact for the viewer: world point and the force on the robot there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPoint {
    pub point: Vector3<f64>,
    pub force: Vector3<f64>,
}

#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    #[error("analytic plant: {0}")]
    Integration(#[from] OdeError),
    #[error("{0}")]
    Setup(String),
}

/// A simulated robot in its world.
pub trait Plant: Send {
    fn dof(&self) -> usize;
    /// "rapier" or "analytic".
    fn kind(&self) -> &'static str;
    fn sensors(&self) -> Sensors;
    /// Advances one control period with `tau` held.
    fn step(&mut self, tau: &[f64]) -> Result<(), PlantError>;
    /// World pose of every model frame (link), for the viewer and the ee.
    fn frame_poses(&self) -> Vec<Isometry3<f64>>;
    /// World pose of every object, in scene order.
    fn object_poses(&self) -> Vec<Isometry3<f64>>;
    /// Current contacts, for the viewer.
    fn contacts(&self) -> Vec<ContactPoint>;
    /// Compression of a spring-mounted plate along its normal (m), if object `i` is one.
    fn plate_displacement(&self, i: usize) -> Option<f64>;
}
