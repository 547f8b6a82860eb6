//! Robots: the immutable kinematic tree built from URDF, and parameter scaling.

pub mod model;
pub mod urdf;

pub use model::{
    Body, Frame, Geometry, GeometryRole, Inertia, Joint, JointKind, Model, Shape, STANDARD_GRAVITY,
};
pub use urdf::{
    ee_is_fallback, load_urdf, load_urdf_with_notes, parse_urdf, parse_urdf_with_notes,
    LoadOptions, Loaded, ModelError,
};
