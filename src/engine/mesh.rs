//! Vertices of mesh files, for convex-hull collision shapes: every format the robot layer reads
//! (COLLADA, STL, OBJ; see [`crate::robot::mesh`]). Anything else is reported so the caller can
//! skip the shape.

pub use crate::robot::mesh::load_vertices;

/// True for the formats [`load_vertices`] reads (by extension, any case).
pub fn is_supported(path: &std::path::Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| {
        crate::robot::mesh::MESH_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str())
    })
}
