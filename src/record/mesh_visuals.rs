//! What the viewer draws for a URDF shape: rerun primitives for boxes, cylinders, spheres and
//! capsules, and `Mesh3D` triangles for mesh files in any format [`crate::robot::mesh`] reads
//! (COLLADA, STL, OBJ), coloured from the URDF material, else the mesh file's own material.

use crate::multibody::Shape;
use crate::robot::mesh::load_mesh;
use re_sdk::AsComponents;
use re_sdk_types::{archetypes, components};

/// Colour of geometry that neither the URDF nor its mesh file colours.
pub const DEFAULT_RGBA: [f64; 4] = [0.7, 0.7, 0.7, 1.0];

/// How to draw a robot: as is, or as a translucent ghost of one colour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    /// URDF or mesh colours.
    Solid,
    /// Every part in this RGBA (alpha < 1 for a ghost).
    Ghost([f64; 4]),
}

/// One archetype to log at the shape's entity (`part = None`) or at a child of it named `part`
/// (mesh files with several parts, one `Mesh3D` each).
pub struct Visual {
    /// Name of the child entity for one part of a multi-part mesh; `None` logs at the shape's
    /// entity.
    pub part: Option<String>,
    /// The rerun archetype to log.
    pub archetype: Box<dyn AsComponents>,
}

/// A rerun colour from RGBA in [0, 1] (clamped, rounded to 8 bits).
pub fn color(rgba: [f64; 4]) -> components::Color {
    let c = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    components::Color::from_unmultiplied_rgba(c(rgba[0]), c(rgba[1]), c(rgba[2]), c(rgba[3]))
}

/// The archetypes that draw `shape` in its own frame, or why it cannot be drawn (a mesh file
/// that cannot be read). `rgba` is the URDF material's colour, if it has one.
pub fn shape_visuals(
    shape: &Shape,
    rgba: Option<[f64; 4]>,
    style: Style,
) -> Result<Vec<Visual>, String> {
    let pick = |own: Option<[f64; 4]>| match style {
        Style::Ghost(ghost) => ghost,
        Style::Solid => rgba.or(own).unwrap_or(DEFAULT_RGBA),
    };
    let c = color(pick(None));
    let solid = components::FillMode::Solid;
    let one = |archetype: Box<dyn AsComponents>| {
        Ok(vec![Visual {
            part: None,
            archetype,
        }])
    };
    match shape {
        Shape::Box { size } => one(Box::new(
            archetypes::Boxes3D::from_half_sizes([[
                (size.x / 2.0) as f32,
                (size.y / 2.0) as f32,
                (size.z / 2.0) as f32,
            ]])
            .with_colors([c])
            .with_fill_mode(solid),
        )),
        // rerun cylinders are centred and along z, like URDF's.
        Shape::Cylinder { radius, length } => one(Box::new(
            archetypes::Cylinders3D::from_lengths_and_radii([*length as f32], [*radius as f32])
                .with_colors([c])
                .with_fill_mode(solid),
        )),
        Shape::Sphere { radius } => one(Box::new(
            archetypes::Ellipsoids3D::from_radii([*radius as f32])
                .with_colors([c])
                .with_fill_mode(solid),
        )),
        // rerun capsules run from the origin to +z·length; ours are centred on the origin.
        Shape::Capsule { radius, length } => one(Box::new(
            archetypes::Capsules3D::from_lengths_and_radii([*length as f32], [*radius as f32])
                .with_translations([[0.0, 0.0, -0.5 * *length as f32]])
                .with_colors([c])
                .with_fill_mode(solid),
        )),
        Shape::Mesh { path, scale } => {
            let parts = load_mesh(path, scale)?;
            let several = parts.len() > 1;
            Ok(parts
                .into_iter()
                .enumerate()
                .map(|(k, p)| {
                    let own = p.rgba.map(|c| c.map(f64::from));
                    let mut mesh = archetypes::Mesh3D::new(p.positions)
                        .with_triangle_indices(p.triangles)
                        .with_albedo_factor(color(pick(own)).0);
                    if !p.normals.is_empty() {
                        mesh = mesh.with_vertex_normals(p.normals);
                    }
                    Visual {
                        part: several.then(|| format!("part{k}")),
                        archetype: Box::new(mesh),
                    }
                })
                .collect())
        }
    }
}
