//! Controllers: plain structs that turn sensors and a reference into joint torques. None of them
//! knows which plant it drives, so each is unit-testable without an engine.

pub mod adaptive;
pub mod design;
pub mod joint_space;
pub mod model_state;
pub mod open_loop;
pub mod slotine_li;
#[cfg(test)]
pub(crate) mod test_support;

pub use model_state::{ModelNeeds, ModelState};
pub use open_loop::{ConstantTorque, TorqueSchedule, ZeroTorque};
// Operational-space and interaction control.
pub mod force_filter;
pub mod interaction;
pub mod nullspace;
pub mod observer;
pub mod operational_space;
pub mod passivity;
pub mod task_config;
pub mod task_law;

use crate::plant::Sensors;
use crate::reference::RefSample;

/// What a controller sees at one control instant.
#[derive(Debug, Clone, Copy)]
pub struct ControlInput<'a> {
    /// Simulated time of this control instant, s (equal to `sensors.t`).
    pub t: f64,
    /// Control period (s), for integrators and filters.
    pub dt: f64,
    /// What the plant measures at `t`: joint positions and velocities, contact force.
    pub sensors: &'a Sensors<'a>,
    /// Joint-space reference (q_ref, q̇_ref, q̈_ref) or, for operational-space laws, the ee
    /// reference (x_d, ẋ_d, ẍ_d) in the world frame.
    pub reference: &'a RefSample,
    /// The scene's internal model (`[controller.model]`) at this state, computed once by the run
    /// when the law asks for it ([`Controller::model_needs`]); `None` otherwise.
    pub model: Option<&'a ModelState>,
}

/// Why a controller could not give a torque; the run stops with this as its reason.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum ControlError {
    /// The Jacobian is (near) singular: the law would need unbounded torques.
    #[error("singular Jacobian at t = {t} s (smallest singular value {sigma_min:e}): {what}")]
    Singular {
        /// Simulated time, s.
        t: f64,
        /// Smallest singular value of the Jacobian (m/rad for a position task).
        sigma_min: f64,
        /// Which law stopped and which matrix could not be inverted or formed.
        what: String,
    },
    /// The law computed a NaN or infinite torque.
    #[error("controller produced a non-finite torque at t = {t} s")]
    NonFinite {
        /// Simulated time, s.
        t: f64,
    },
    /// The reference has another number of coordinates than the robot has joints.
    #[error("{law}: the reference has {got} coordinates, the robot {joints} joints (a Cartesian reference must be mapped to joints first)")]
    ReferenceSize {
        /// The law's `controller.kind`.
        law: String,
        /// Coordinates in the reference's position q_ref.
        got: usize,
        /// Movable joints of the robot.
        joints: usize,
    },
    /// The sensors report another number of joints than the law was built for.
    #[error("{law}: the sensors report {got} joints, the law was built for {joints}")]
    SensorSize {
        /// The law's `controller.kind`.
        law: String,
        /// Joints in the sensor reading.
        got: usize,
        /// Joints the law was built for.
        joints: usize,
    },
    /// The torque slice asked for has another length than the robot has joints.
    #[error("{law}: {got} torques asked for, {joints} joints")]
    TorqueSize {
        /// The law's `controller.kind`.
        law: String,
        /// Length of the torque slice passed in.
        got: usize,
        /// Movable joints of the robot.
        joints: usize,
    },
    /// A Cartesian reference with neither 3 values nor one per task axis.
    #[error("the Cartesian reference has {got} values, the ee task {task} (world axes {axes:?})")]
    TaskReferenceSize {
        /// Values in the reference vector (its position, velocity or acceleration).
        got: usize,
        /// Dimension of the ee task (number of controlled world axes).
        task: usize,
        /// The controlled world axes (0 = x, 1 = y, 2 = z).
        axes: Vec<usize>,
    },
    /// An adaptive law's estimate left the region where the law is defined.
    #[error("{law}: the estimated inertia matrix is not positive definite at t = {t} s (estimates {estimates:?})")]
    NotPositiveDefinite {
        /// The law's `controller.kind`.
        law: &'static str,
        /// Simulated time, s.
        t: f64,
        /// The law's parameter estimates at `t` (for `adaptive_mass`, link masses in kg).
        estimates: Vec<f64>,
    },
    /// A law was built without the workspace its parameterisation needs (a construction bug).
    #[error("{law}: missing workspace")]
    MissingWorkspace {
        /// The law's `controller.kind`.
        law: &'static str,
    },
    /// A law's own reason not to give a torque (a law written outside armlab says why).
    #[error("{law}: {reason}")]
    Law {
        /// The law's name.
        law: String,
        /// The law's explanation.
        reason: String,
    },
}

/// A control law.
pub trait Controller: Send {
    /// The scene's `controller.kind`.
    fn name(&self) -> &'static str;
    /// Writes the joint torques for this instant into `tau` (length = dof).
    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError>;
    /// Names of the internal signals recorded every step (parameter estimates, filter states,
    /// ...), asked for once before the run: they fix the record's columns.
    fn signal_names(&self) -> Vec<String> {
        Vec::new()
    }
    /// The current values of [`Controller::signal_names`], in that order, written into `out`
    /// (one slot per name) every step without allocating.
    fn signals(&self, _out: &mut [f64]) {}
    /// The low-pass filtered contact force the law uses, when it filters (recorded beside the raw one).
    fn filtered_force(&self) -> Option<nalgebra::Vector3<f64>> {
        None
    }
    /// What of the internal model the run should evaluate for this law before each
    /// [`Controller::compute`] (into [`ControlInput::model`]); asked once before the run. The
    /// built-in laws keep their own models and ask for nothing.
    fn model_needs(&self) -> ModelNeeds {
        ModelNeeds::NONE
    }
    /// The law's side of the passivity observer's port ([`passivity`]), at the state of the
    /// latest [`Controller::compute`] (the sensed `q` it was given): writes the law's gravity
    /// compensation g̃ as it computed it (zeros for a law without one) into `gravity`. `false`:
    /// the law has no port, and a run with `[controller.passivity]` stops at its first instant
    /// saying so.
    fn port_gravity(&mut self, _q: &[f64], _gravity: &mut nalgebra::DVector<f64>) -> bool {
        false
    }
    /// The energy the law's virtual springs store at the state of the latest
    /// [`Controller::compute`] (½ eᵀ K_P e), J: the passivity observer's E_c(0), asked once, after
    /// the first compute. `None` for a law without a port.
    fn stored_energy(&mut self, _q: &[f64]) -> Option<f64> {
        None
    }
    /// Facts for the run summary (derived gains, final estimates, ...).
    fn info(&self) -> serde_json::Map<String, serde_json::Value> {
        serde_json::Map::new()
    }
    /// The number of internal states the law carries from one control instant to the next
    /// (filter, integrator, virtual dynamics), which [`Controller::state`] reads and
    /// [`Controller::set_state`] writes: what the linearised closed loop (`crate::linearize`)
    /// differentiates besides the sensors. 0 for a law without memory. A law that keeps a memory
    /// it does not expose here is refused by the linearisation (it checks by repeating a step).
    fn state_len(&self) -> usize {
        0
    }
    /// Names of the internal states, one per [`Controller::state_len`] (the linearisation's
    /// state names).
    fn state_names(&self) -> Vec<String> {
        (0..self.state_len())
            .map(|i| format!("{}_state{i}", self.name()))
            .collect()
    }
    /// The internal states now (after the latest [`Controller::compute`]), written into `out`
    /// (one slot per state).
    fn state(&self, _out: &mut [f64]) {}
    /// Sets the internal states to `s` (one value per state), as if the latest
    /// [`Controller::compute`] had left them there.
    fn set_state(&mut self, _s: &[f64]) {}
}
