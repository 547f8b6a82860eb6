//! URDF collision geometry → parry shapes, each with the pose that maps the URDF's shape frame to
//! parry's (URDF cylinders are along z, parry's along y).

use super::mesh;
use crate::multibody::Shape;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rapier3d_f64::geometry::SharedShape;
use std::f64::consts::FRAC_PI_2;

/// The parry shape of a URDF shape and the pose of the parry shape in the URDF shape frame.
/// `Err` is a reason to skip the shape (an unreadable or unsupported mesh), not a fatal error.
pub fn collider_shape(shape: &Shape) -> Result<(SharedShape, Isometry3<f64>), String> {
    let identity = Isometry3::identity();
    Ok(match shape {
        Shape::Box { size } => (
            SharedShape::cuboid(size.x / 2.0, size.y / 2.0, size.z / 2.0),
            identity,
        ),
        Shape::Cylinder { radius, length } => (
            SharedShape::cylinder(length / 2.0, *radius),
            // +90° about x takes parry's y axis onto the URDF's z axis.
            Isometry3::from_parts(
                Default::default(),
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2),
            ),
        ),
        Shape::Capsule { radius, length } => {
            (SharedShape::capsule_z(length / 2.0, *radius), identity)
        }
        Shape::Sphere { radius } => (SharedShape::ball(*radius), identity),
        Shape::Mesh { path, scale } => {
            let points: Vec<_> = mesh::load_vertices(path, scale)?
                .iter()
                .map(super::convert::vec_to_glam)
                .collect();
            let hull = SharedShape::convex_hull(&points)
                .ok_or_else(|| format!("{}: degenerate convex hull", path.display()))?;
            (hull, identity)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::convert::{iso_to_pose, vec_from_glam};

    #[test]
    fn cylinder_axis_becomes_urdf_z() {
        let (shape, pose) = collider_shape(&Shape::Cylinder {
            radius: 0.1,
            length: 2.0,
        })
        .unwrap();
        let aabb = shape.compute_aabb(&iso_to_pose(&pose));
        let half = vec_from_glam(aabb.half_extents());
        // The AABB of a rotated primitive is exact up to rounding of the rotation.
        assert!(
            (half - Vector3::new(0.1, 0.1, 1.0)).norm() < 1e-12,
            "{half}"
        );
    }
}
