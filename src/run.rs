//! Running a scene: [`RunBuilder`] builds a [`Run`] from the parts [`crate::assemble`] makes (or
//! the caller's own law, or none: the caller's torques), and the run's loop steps it (sensors →
//! controller → torque held for one period → plant, one code path for both plants). Numerical
//! trouble stops the run and keeps what was recorded.

mod actuators;
mod builder;
mod energy;
mod ft_sensor;
pub mod memory;
mod momentum;
mod observation;
mod passivity;
mod sensors;
mod simulation;

pub use actuators::TAU_CMD_PREFIX;
pub use builder::RunBuilder;
pub use energy::ENERGY_NAMES;
pub use ft_sensor::{sensor_body, FT_NAMES};
pub use observation::Observation;
pub use passivity::PASSIVITY_NAMES;
pub use sensors::{Gaussian, F_SENSED_NAMES, QD_SENSED_PREFIX, Q_SENSED_PREFIX};
pub use simulation::{prepare_recorder, Finished, Run, StepOutcome, ORIENTATION_ERROR};

use crate::assemble::BuildError;
use crate::scene::SceneError;
use std::path::PathBuf;

// The builders live in the assembly layer; these names stay here for the batch runners.
pub use crate::assemble::{
    base_pose, build_plant, engine_objects, load_robot, maps_reference_to_joints, prepare,
    prepare_loaded, viewer_objects, Prepared,
};

/// Joint speeds beyond this (rad/s or m/s) mean the simulation has blown up.
pub const BLOW_UP_SPEED: f64 = 1e4;

/// Why a run could not be built or stepped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scene, its files or the caller's arguments are wrong (exit code 2): which file, which
    /// key, what was expected.
    #[error(transparent)]
    BadInput(#[from] SceneError),
    /// Something else failed (exit code 1).
    #[error("{0}")]
    Failed(String),
}

impl RunError {
    /// Bad input about `key` (a key path, or the argument a caller got wrong: `tau`), no file.
    pub fn bad_input(key: impl Into<String>, message: impl Into<String>) -> Self {
        RunError::BadInput(SceneError::at(key, message))
    }
}

impl From<BuildError> for RunError {
    fn from(e: BuildError) -> Self {
        match e {
            BuildError::BadInput(m) => RunError::BadInput(m),
            BuildError::Failed(m) => RunError::Failed(m),
        }
    }
}

/// Where the optional rerun recording goes.
#[derive(Debug, Clone, Default)]
pub struct RrdOptions {
    /// Write the recording to this `.rrd` file (`--rrd`); `None`: no file.
    pub path: Option<PathBuf>,
    /// Stream the recording to a newly spawned rerun viewer (`--spawn`; needs `rerun` on PATH).
    pub spawn: bool,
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
