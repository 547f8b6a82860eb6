//! Orientation for pose tasks: the error a task-space spring pulls along (the rotation vector,
//! the log map of SO(3)), the two ways a scene writes an orientation (a unit quaternion scalar
//! first, or roll-pitch-yaw), and slerp for orientation paths. Never Euler-angle differences:
//! they are not a metric and are singular at pitch ±90°.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Why a written orientation is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OrientationError {
    /// A quaternion whose norm is too far from 1, or with a non-finite entry.
    #[error("expected a unit quaternion [w, x, y, z] with finite entries, got norm {norm}")]
    NotUnit {
        /// Norm of the quaternion as written.
        norm: f64,
    },
    /// A roll, pitch or yaw that is not finite.
    #[error("expected finite roll, pitch, yaw in radians")]
    NotFinite,
}

/// How far a written quaternion may be from unit length: 1e-6 admits values printed to 7
/// digits; the quaternion is then normalised.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

/// The rotation of a quaternion written scalar first, `[w, x, y, z]`.
pub fn from_wxyz(q: [f64; 4]) -> Result<UnitQuaternion<f64>, OrientationError> {
    let raw = Quaternion::new(q[0], q[1], q[2], q[3]);
    let norm = raw.norm();
    if !norm.is_finite() || (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(OrientationError::NotUnit { norm });
    }
    Ok(UnitQuaternion::from_quaternion(raw))
}

/// The rotation of roll-pitch-yaw angles (URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)), rad.
pub fn from_rpy(rpy: [f64; 3]) -> Result<UnitQuaternion<f64>, OrientationError> {
    if rpy.iter().any(|a| !a.is_finite()) {
        return Err(OrientationError::NotFinite);
    }
    Ok(UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]))
}

/// `[w, x, y, z]` of a rotation, w ≥ 0 (for people and JSON).
pub fn to_wxyz(r: &UnitQuaternion<f64>) -> [f64; 4] {
    let q = r.quaternion();
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    [s * q.w, s * q.i, s * q.j, s * q.k]
}

/// The orientation error e = log(R_d Rᵀ) as a rotation vector in the frame both are written in
/// (world axes for the laws): the axis-angle that turns R into R_d, |e| ≤ π. For small errors
/// ė = −ω (ω the angular velocity of R), which is why a spring K e with damping −D ω is a
/// consistent task-space PD on the angular rows of the geometric Jacobian.
pub fn rotation_error(r_d: &UnitQuaternion<f64>, r: &UnitQuaternion<f64>) -> Vector3<f64> {
    (r_d * r.inverse()).scaled_axis()
}

/// Spherical linear interpolation from `a` (s = 0) to `b` (s = 1) along the shorter arc; s is
/// clamped to [0, 1]. Constant angular velocity about one world axis for a linear s(t).
pub fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, s: f64) -> UnitQuaternion<f64> {
    let s = s.clamp(0.0, 1.0);
    // try_slerp fails only for antipodal inputs (a rotation of exactly π): then any great circle
    // is shortest, and the rotation vector's own path is taken.
    a.try_slerp(b, s, 1e-12).unwrap_or_else(|| {
        a * UnitQuaternion::from_scaled_axis((a.inverse() * b).scaled_axis() * s)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn written_orientations_and_the_log_map() {
        // A quarter turn about z written both ways.
        let half = FRAC_PI_2 / 2.0;
        let q = from_wxyz([half.cos(), 0.0, 0.0, half.sin()]).unwrap();
        let r = from_rpy([0.0, 0.0, FRAC_PI_2]).unwrap();
        assert!(q.angle_to(&r) < 1e-15);
        assert!(from_wxyz([1.0, 0.1, 0.0, 0.0]).is_err());
        assert!(from_rpy([f64::NAN, 0.0, 0.0]).is_err());
        // log(R_d Rᵀ) of a small turn about x is that turn.
        let small = UnitQuaternion::from_scaled_axis(Vector3::new(1e-3, 0.0, 0.0));
        let e = rotation_error(&(small * r), &r);
        assert!((e - Vector3::new(1e-3, 0.0, 0.0)).norm() < 1e-15);
        // ė = −ω: rotate R by ω dt, the error from a fixed R_d shrinks by ω dt (first order).
        let w = Vector3::new(0.3, -0.2, 0.5);
        let dt = 1e-7;
        let rd = UnitQuaternion::from_scaled_axis(Vector3::new(0.01, 0.02, -0.01)) * r;
        let r2 = UnitQuaternion::from_scaled_axis(w * dt) * r;
        let de = (rotation_error(&rd, &r2) - rotation_error(&rd, &r)) / dt;
        // Second order in the error size (0.025 rad): |de + ω| ≤ ~|e||ω|/2.
        assert!((de + w).norm() < 0.02 * w.norm(), "{de} vs {}", -w);
    }

    #[test]
    fn slerp_has_constant_rate_about_one_axis() {
        let a = from_rpy([0.1, -0.2, 0.3]).unwrap();
        let b = from_rpy([-0.4, 0.5, 1.2]).unwrap();
        let total = a.angle_to(&b);
        for k in 0..=10 {
            let s = k as f64 / 10.0;
            let m = slerp(&a, &b, s);
            assert!((a.angle_to(&m) - s * total).abs() < 1e-12);
            assert!((m.angle_to(&b) - (1.0 - s) * total).abs() < 1e-12);
        }
        // s is clamped: s = 2 is the end point.
        assert!(slerp(&a, &b, 2.0).angle_to(&b) < 1e-12);
        assert!(to_wxyz(&b)[0] >= 0.0);
    }
}
