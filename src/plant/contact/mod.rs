//! The analytic plant's contact model: declared-stiffness compliant contact between the robot's
//! collision shapes and the scene's static objects (docs/contact.md, *The analytic plant's
//! contact*).
//!
//! - [`law`]: the normal force (Hunt–Crossley, or a spring plate's spring-damper) and the
//!   regularised Coulomb friction at one point, with the keys' defaults;
//! - [`geometry`]: the shapes, parry's manifolds and the generalised force Σ J_pᵀ f.

pub mod geometry;
pub mod law;

pub use geometry::{ContactModel, ContactObject, ContactSample, FreeCube, ObjectGeometry};
pub use law::{
    friction_force, plate_compression, ContactLaw, NormalLaw, DEFAULT_CONTACT_STIFFNESS,
    DEFAULT_DISSIPATION, DEFAULT_STICTION_VELOCITY,
};
