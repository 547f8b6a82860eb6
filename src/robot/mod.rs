//! Robots: the immutable kinematic tree built from URDF, and parameter scaling.

pub mod mesh;
pub mod urdf;

// The model types live in the multibody core (import them from there); these re-exports keep
// the loader's older callers and users' code building.
pub use crate::multibody::{
    Body, Frame, Geometry, GeometryRole, Inertia, Joint, JointKind, Model, Shape, STANDARD_GRAVITY,
};
pub use urdf::{
    ee_is_fallback, load_urdf, load_urdf_with_notes, parse_urdf, parse_urdf_with_notes,
    LoadOptions, Loaded, ModelError,
};
