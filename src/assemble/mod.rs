//! The assembly layer: builds what a run needs from a scene — the robot placed in the world, the
//! plant, the controller with its internal model, the reference — the role Drake's
//! DiagramBuilder plays. It sits above `scene`, `control`, `reference`, `plant` and `dynamics`,
//! none of which imports it; `run` (the loop) and the commands sit above it.

mod controller;
mod interaction;
mod internal_model;
mod joint_laws;
pub mod model;
mod plant;
mod reference;
mod registry;
mod robot;
mod viewer;

pub use controller::build_controller;
pub use internal_model::{dynamics_from, internal_dynamics, internal_robot};
pub use model::{dynamics_for, ModelError};
pub use plant::{
    analytic_contacts, analytic_objects, analytic_plant, analytic_walls, build_plant,
    engine_objects, plant_dynamics, viewer_objects,
};
pub use reference::{
    build_controller_reference, build_reference, joint_reference, maps_reference_to_joints,
    reference_start, scene_reference,
};
pub use robot::{
    base_pose, ee_world, effort_limits, load_robot, prepare, prepare_loaded, Prepared,
};
pub use viewer::{force_arrows, scene_markdown};

use crate::scene::SceneError;

/// Why a scene cannot be assembled: bad input (exit code 2) or another failure (exit code 1).
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// The scene or a file it names is wrong: which file, which key, what was expected.
    #[error(transparent)]
    BadInput(#[from] SceneError),
    /// Something else failed (the engine refused the world, a model could not be built).
    #[error("{0}")]
    Failed(String),
}
