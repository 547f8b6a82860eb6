//! Plants: what the controller drives. Both step at the control period with the torque held
//! (zero-order hold) and report the same sensors, so the runner has one code path.

pub mod analytic;
pub mod contact;
pub mod free_body;
pub mod ode;
pub mod rapier;

pub use analytic::{AnalyticPlant, SpringWall};
pub use ode::{DormandPrince, OdeError, Tolerances};
pub use rapier::RapierPlant;

use crate::multibody::Model;
use nalgebra::{Isometry3, Vector3};
use std::sync::Arc;

/// What the controller can measure after a step, borrowed from the plant (no copy per step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensors<'a> {
    /// Time of the state, s.
    pub t: f64,
    /// Joint positions, rad or m.
    pub q: &'a [f64],
    /// Joint velocities, rad/s or m/s.
    pub qd: &'a [f64],
    /// Contact force the environment exerts on the robot, world frame, N (zero without contact).
    pub force: Vector3<f64>,
}

/// What the plant itself knows of the energy that entered and left the robot since t = 0, for
/// the energy audit (`run::energy`): the two flows the run cannot compute from the sampled state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyFlows {
    /// W_e: the work of the contacts on the robot, ∫ τ_extᵀ q̇ dt, J.
    pub contact_work: f64,
    /// D: the energy the joint friction dissipated, ∫ (F_v q̇² − τ_coulombᵀ q̇) dt ≥ 0, J.
    pub friction_loss: f64,
}

/// A contact for the viewer: world point and the force on the robot there.
pub use crate::engine::ContactPoint;

/// Why a plant could not be built or stepped.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    /// The analytic plant's integrator failed.
    #[error("analytic plant: {0}")]
    Integration(#[from] OdeError),
    /// The plant cannot be built as asked (bad parameters, mismatched sizes, bad objects).
    #[error("{0}")]
    Setup(String),
    /// The robot itself cannot be simulated (e.g. a collision mesh file is missing).
    #[error("{0}")]
    Robot(String),
}

/// A simulated robot in its world.
pub trait Plant: Send {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// "rapier" or "analytic".
    fn kind(&self) -> &'static str;
    /// The current sensors, borrowed from the plant's own state.
    fn sensors(&self) -> Sensors<'_>;
    /// Advances one control period with `tau` held.
    fn step(&mut self, tau: &[f64]) -> Result<(), PlantError>;
    /// World pose of every model frame (link), for the viewer, written into `out` (cleared
    /// first; no allocation once `out` has the capacity).
    fn frame_poses_into(&mut self, out: &mut Vec<Isometry3<f64>>);
    /// World pose of every object, in scene order, into `out` (cleared first).
    fn object_poses_into(&self, out: &mut Vec<Isometry3<f64>>);
    /// Current contacts, for the viewer, into `out` (cleared first).
    fn contacts_into(&self, out: &mut Vec<ContactPoint>);
    /// The force each scene object exerts on the robot now (world frame, N), into `out`, one
    /// slot per object in scene order (zero for an object not touched).
    fn object_forces_into(&self, out: &mut [Vector3<f64>]);
    /// [`Plant::frame_poses_into`] into a new vector (set-up and tests, not the loop).
    fn frame_poses(&mut self) -> Vec<Isometry3<f64>> {
        let mut out = Vec::new();
        self.frame_poses_into(&mut out);
        out
    }
    /// [`Plant::object_poses_into`] into a new vector.
    fn object_poses(&self) -> Vec<Isometry3<f64>> {
        let mut out = Vec::new();
        self.object_poses_into(&mut out);
        out
    }
    /// [`Plant::contacts_into`] into a new vector.
    fn contacts(&self) -> Vec<ContactPoint> {
        let mut out = Vec::new();
        self.contacts_into(&mut out);
        out
    }
    /// Compression of a spring-mounted plate along its normal (m), if object `i` is one.
    fn plate_displacement(&self, i: usize) -> Option<f64>;
    /// q̈ at the current state under the torque held over the step that ended here (the state's
    /// left limit, which a sensor sampled now sees), into `out` (one per joint); zero before the
    /// first step. For the wrist force/torque sensor's inertial terms.
    fn acceleration_into(&mut self, out: &mut [f64]);
    /// Starts tracking [`EnergyFlows`] from the current state on (before the first step);
    /// `model` and `base` are the robot and its placement, for a plant that needs them to
    /// estimate the flows. Returns false for a plant that cannot (the default).
    fn track_energy(&mut self, model: &Arc<Model>, base: &Isometry3<f64>) -> bool {
        let _ = (model, base);
        false
    }
    /// The flows since t = 0, once [`Plant::track_energy`] has been asked for and accepted.
    fn energy_flows(&self) -> Option<EnergyFlows> {
        None
    }
}
