//! Vertices of mesh files, for convex-hull collision shapes: every format the robot layer reads
//! (COLLADA, STL, OBJ; see [`crate::robot::mesh`]). Anything else is reported so the caller can
//! skip the shape.

pub use crate::robot::mesh::load_vertices;
