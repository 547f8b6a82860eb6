//! The multibody core every other layer stands on: the immutable kinematic tree of a robot
//! ([`Model`]: joints, bodies, frames, geometry and the fixed chain topology), the mutable
//! workspace the algorithms write into ([`Data`]), and the spatial algebra they share, as
//! Pinocchio separates `Model` from `Data`. It depends on nothing else in armlab: kinematics,
//! dynamics, the task layer and the URDF loader all depend on it.

pub mod data;
pub mod model;
pub mod spatial;

pub use data::Data;
pub use model::{
    Body, Frame, Geometry, GeometryRole, Inertia, Joint, JointKind, Model, Shape, STANDARD_GRAVITY,
};
