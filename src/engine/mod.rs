//! The rapier world of DESIGN.md: a URDF arm as a reduced-coordinate multibody on a fixed base,
//! actuated by joint torques, with tables, cubes and (rigid or spring-mounted) walls, and contact
//! sensing on the robot.
//!
//! - [`world`]: [`RapierWorld`], the stepping, the state and the sensors.
//! - [`robot_body`]: the model's bodies, joints and mass properties as a rapier multibody.
//! - [`shapes`]: URDF collision geometry → parry shapes (meshes via [`mesh`]).
//! - [`objects`]: [`WorldObject`] and its validation and construction.
//! - [`contacts`]: contact impulses → forces on the robot.
//! - [`convert`]: nalgebra ↔ glam, the only place the two meet.

pub mod contacts;
pub mod convert;
pub mod mesh;
pub mod objects;
pub mod robot_body;
pub mod shapes;
pub mod world;

pub use contacts::ContactPoint;
pub use objects::WorldObject;
pub use world::{RapierWorld, SolverSettings};

/// Why a rapier world could not be built. Messages are one line naming the element and the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EngineError {
    /// A world object with an invalid field (index into the `objects` slice).
    #[error("object {index} ({kind}): {field}: {reason}")]
    BadObject {
        index: usize,
        kind: &'static str,
        field: &'static str,
        reason: String,
    },
    /// A bad world parameter (time step, base pose).
    #[error("{field}: {reason}")]
    BadParameter { field: &'static str, reason: String },
    /// The robot model cannot be built as a multibody.
    #[error("robot '{robot}': {element}: {reason}")]
    BadRobot {
        robot: String,
        element: String,
        reason: String,
    },
}
