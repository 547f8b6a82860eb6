//! URDF collision geometry → parry shapes, each with the pose that maps the URDF's shape frame to
//! parry's (URDF cylinders are along z, parry's along y), and the robot's whole collision set
//! ([`robot_collision_shapes`]): the one source of the shapes the rapier world attaches to the arm
//! and the analytic plant's contact geometry collides.

use super::mesh;
use super::EngineError;
use crate::multibody::{GeometryRole, Model, Shape};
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

/// One collision shape of the robot, as the rapier world attaches it.
#[derive(Clone)]
pub struct RobotShape {
    /// The model body it rides on; `None` for geometry of links merged into the fixed base.
    pub body: Option<usize>,
    /// The parry shape.
    pub shape: SharedShape,
    /// Pose of the parry shape in the body frame (the URDF root's frame for `body = None`).
    pub pose: Isometry3<f64>,
}

impl std::fmt::Debug for RobotShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobotShape")
            .field("body", &self.body)
            .field("shape", &self.shape.shape_type())
            .field("pose", &self.pose)
            .finish()
    }
}

/// Every collision shape of `model` in geometry order, with the warnings of the ones skipped (a
/// mesh format the engine does not read), one line each. A missing, unreadable or unusable mesh
/// of a format it reads, a geometry on a frame that does not exist or one out of the world's
/// extent is an error: dropped, the link would pass through the world.
pub fn robot_collision_shapes(
    model: &Model,
) -> Result<(Vec<RobotShape>, Vec<String>), EngineError> {
    let bad = |element: String, reason: String| EngineError::BadRobot {
        robot: model.name.clone(),
        element,
        reason,
    };
    let mut shapes = Vec::new();
    let mut warnings = Vec::new();
    for (gi, g) in model.geometries.iter().enumerate() {
        if g.role != GeometryRole::Collision {
            continue;
        }
        let Some(frame) = model.frames.get(g.frame) else {
            return Err(bad(
                format!("geometry {gi}"),
                format!("frame {} does not exist", g.frame),
            ));
        };
        // The engine needs the collision meshes it can read: a missing or unreadable one is an
        // error here (for `model`, which uses none, the loader only notes it). A format it does
        // not read is skipped below with a warning, there or not.
        if let Shape::Mesh { path, .. } = &g.shape {
            if mesh::is_supported(path) && !path.is_file() {
                return Err(bad(
                    format!("link '{}'", frame.name),
                    format!(
                        "collision mesh {} does not exist (the engine needs it)",
                        path.display()
                    ),
                ));
            }
        }
        let extent =
            shape_extent(&g.shape).max((frame.placement * g.origin).translation.vector.amax());
        if extent.is_nan() || extent > crate::config::MAX_WORLD_EXTENT {
            return Err(bad(
                format!("link '{}'", frame.name),
                format!(
                    "collision geometry reaches {extent:e} m, expected sizes and offsets within {:e} m",
                    crate::config::MAX_WORLD_EXTENT
                ),
            ));
        }
        let (shape, shape_pose) = match collider_shape(&g.shape) {
            Ok(s) => s,
            // A mesh of a format the engine reads that cannot be built (corrupt, truncated, too
            // large, degenerate) is an error: dropped, the link would pass through the world.
            Err(reason) if matches!(&g.shape, Shape::Mesh { path, .. } if mesh::is_supported(path)) =>
            {
                return Err(bad(
                    format!("link '{}'", frame.name),
                    format!("collision mesh cannot be used (the engine needs it): {reason}"),
                ));
            }
            Err(reason) => {
                warnings.push(format!(
                    "robot '{}': link '{}': collision geometry skipped: {reason}",
                    model.name, frame.name
                ));
                continue;
            }
        };
        shapes.push(RobotShape {
            body: frame.body,
            shape,
            pose: frame.placement * g.origin * shape_pose,
        });
    }
    Ok((shapes, warnings))
}

/// The largest size parameter of a shape, m (a mesh's scale: its vertices are checked when read).
fn shape_extent(shape: &Shape) -> f64 {
    match shape {
        Shape::Box { size } => size.amax(),
        Shape::Cylinder { radius, length } | Shape::Capsule { radius, length } => {
            radius.abs().max(length.abs())
        }
        Shape::Sphere { radius } => radius.abs(),
        Shape::Mesh { .. } => 0.0,
    }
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
