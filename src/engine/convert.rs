//! nalgebra (armlab) ↔ glam (rapier 0.36) conversions, written out so that they do not depend on
//! which conversion features happen to be unified in the dependency graph.

use nalgebra::{Isometry3, Matrix3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Matrix, Pose, Rotation, Vector};

/// nalgebra vector → rapier (glam) vector.
pub fn vec_to_glam(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// rapier (glam) vector → nalgebra vector.
pub fn vec_from_glam(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// nalgebra unit quaternion → rapier rotation.
pub fn rot_to_glam(r: &UnitQuaternion<f64>) -> Rotation {
    let q = r.quaternion();
    Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}

/// rapier rotation → nalgebra unit quaternion.
pub fn rot_from_glam(r: Rotation) -> UnitQuaternion<f64> {
    // glam keeps its quaternions normalized; renormalizing only guards against drift.
    UnitQuaternion::from_quaternion(Quaternion::new(r.w, r.x, r.y, r.z))
}

/// nalgebra isometry → rapier pose.
pub fn iso_to_pose(iso: &Isometry3<f64>) -> Pose {
    Pose::from_parts(
        vec_to_glam(&iso.translation.vector),
        rot_to_glam(&iso.rotation),
    )
}

/// rapier pose → nalgebra isometry.
pub fn iso_from_pose(pose: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(vec_from_glam(pose.translation)),
        rot_from_glam(pose.rotation),
    )
}

/// nalgebra 3 × 3 matrix → rapier (glam) matrix.
pub fn mat_to_glam(m: &Matrix3<f64>) -> Matrix {
    Matrix::from_cols(
        Vector::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        Vector::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        Vector::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_round_trip_and_action_agree() {
        let iso = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 0.5, -0.6));
        let pose = iso_to_pose(&iso);
        let p = Vector3::new(1.0, 2.0, 3.0);
        let a = iso * nalgebra::Point3::from(p);
        let b = vec_from_glam(pose * vec_to_glam(&p));
        // Both are the same rigid motion in double precision: agreement to rounding.
        assert!((a.coords - b).norm() < 1e-14);
        let back = iso_from_pose(&pose);
        assert!((back.to_homogeneous() - iso.to_homogeneous()).norm() < 1e-14);
    }

    #[test]
    fn matrix_layout_is_preserved() {
        let m = Matrix3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0);
        let g = mat_to_glam(&m);
        let v = vec_from_glam(g * Vector::new(1.0, 10.0, 100.0));
        assert_eq!(v, m * Vector3::new(1.0, 10.0, 100.0));
    }
}
