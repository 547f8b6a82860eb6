//! The rapier world of docs/design.md: a URDF arm as a reduced-coordinate multibody on a fixed base,
//! actuated by joint torques, with tables, cubes and (rigid or spring-mounted) walls, and contact
//! sensing on the robot.
//!
//! - [`world`]: [`RapierWorld`], the stepping, the state and the sensors.
//! - [`robot_body`]: the model's bodies, joints and mass properties as a rapier multibody.
//! - [`shapes`]: URDF collision geometry → parry shapes (meshes via [`mesh`]).
//! - [`objects`]: [`WorldObject`] and its validation and construction.
//! - [`contacts`]: contact impulses → forces on the robot.
//! - [`probe`]: scara3 pressed on the wall, a cube and plates, to measure the contact.
//! - [`settings`]: [`SolverSettings`], the solver and contact parameters (`[plant.contact]`).
//! - [`convert`]: nalgebra ↔ glam, the only place the two meet.
//!
//! Choices (rapier3d-f64 0.36):
//! - Actuation: joint torque τᵢ as equal and opposite body torques +τ a / −τ a on child / parent
//!   (prismatic: forces ±τ a, both at the child's COM); rapier maps body wrenches to generalized
//!   forces with the body Jacobians, so the pair is exactly τ e_i. rapier 0.36 has no direct
//!   generalized-force input on multibody DoFs. Forces and torques are reset every step.
//! - Joints: multibody joints with frames placement·R (parent) and R (child), R the minimal
//!   rotation taking rapier's x axis onto the URDF axis. Damping = URDF damping on every DoF
//!   (rapier's default 0.1 on angular DoFs is overwritten). Finite position limits are enforced
//!   as multibody joint limits, except revolute ranges of a full turn or more (±2π, ±π), which
//!   rapier cannot tell from no limit.
//! - Collisions: robot colliders (density 0, friction 1 combined by `Multiply`, so an object's
//!   friction is the robot–object coefficient) are in group 1 and filter group 2 only: no
//!   link–link or link–base contacts. Objects are in group 2 and touch both groups.
//!   Geometry of links merged into the base sits on the fixed base body and is not part of the
//!   robot's contact force, which is the sum over the moving links. A world without objects gets
//!   no robot colliders: there is nothing they could touch.
//! - Solver: [`SolverSettings`] (4 substeps, 1 PGS iteration, contact softness 1 kHz / ζ = 10,
//!   docs/contact.md), Coulomb friction per contact point, contact recycling off, gravity
//!   (0, 0, −9.81).
//! - Meshes: STL and OBJ collision meshes become convex hulls; other formats are skipped and
//!   reported by [`RapierWorld::warnings`].

pub mod contacts;
pub mod convert;
pub mod mesh;
pub mod objects;
pub mod probe;
pub mod robot_body;
pub mod settings;
pub mod shapes;
mod step_scope;
pub mod world;

pub use contacts::ContactPoint;
pub use objects::WorldObject;
pub use settings::{Softness, SolverSettings, DEFAULT_SETTINGS, RAPIER_DEFAULTS};
pub use step_scope::{inside_engine_step, EngineStepScope};
pub use world::RapierWorld;

/// Why a rapier world could not be built. Messages are one line naming the element and the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EngineError {
    /// A world object with an invalid field (index into the `objects` slice).
    #[error("object {index} ({kind}): {field}: {reason}")]
    BadObject {
        /// Index of the object in the `objects` slice.
        index: usize,
        /// Kind of the object (`table`, `cube`, `wall`).
        kind: &'static str,
        /// The field that is wrong.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A bad world parameter (time step, base pose).
    #[error("{field}: {reason}")]
    BadParameter {
        /// The parameter (`dt`, `base`, a solver setting).
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The robot model cannot be built as a multibody.
    #[error("robot '{robot}': {element}: {reason}")]
    BadRobot {
        /// Name of the robot.
        robot: String,
        /// The element, e.g. `joint 'elbow'`.
        element: String,
        /// Why rapier cannot take it.
        reason: String,
    },
}
