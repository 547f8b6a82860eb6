//! A free rigid body (6 degrees of freedom) as a block of an ODE state: its pose (centre of mass
//! position and unit orientation quaternion) and its twist (linear and angular velocity, both in
//! the world frame), with the Newton–Euler derivative under gravity and an applied world wrench.
//!
//! The state block is [`STATE_LEN`] numbers, `[x, y, z, qw, qx, qy, qz, vx, vy, vz, ωx, ωy, ωz]`
//! (offsets [`POSITION`], [`QUATERNION`], [`LINEAR_VELOCITY`], [`ANGULAR_VELOCITY`]), so that a
//! plant can place one block per body after its joint state and integrate everything with one
//! [`super::ode::DormandPrince`]. The equations, with R the rotation of the quaternion q, I_b the
//! body-frame inertia about the centre and I_w = R I_b Rᵀ:
//!
//! - ẋ = v,
//! - q̇ = ½ (0, ω) ⊗ q (ω in the world frame, so it multiplies from the left),
//! - m v̇ = m g + f,
//! - I_w ω̇ = τ − ω × I_w ω (Euler's equations in the world frame; τ about the centre).
//!
//! q̇ is orthogonal to q, so the quaternion's norm is constant in exact arithmetic; the integrator
//! lets it drift by its local error, and [`renormalize`] puts it back on the unit sphere between
//! integration spans. The rotation in the derivative is that of q / |q|, so a drifted norm never
//! scales the inertia.
//!
//! Everything here works on slices and fixed-size nalgebra values: no allocation.

use nalgebra::{Isometry3, Matrix3, Quaternion, Translation3, UnitQuaternion, Vector3};

/// Numbers in one body's state block.
pub const STATE_LEN: usize = 13;
/// Offset of the centre's world position (3 numbers, m).
pub const POSITION: usize = 0;
/// Offset of the orientation quaternion, w first (4 numbers).
pub const QUATERNION: usize = 3;
/// Offset of the centre's world linear velocity (3 numbers, m/s).
pub const LINEAR_VELOCITY: usize = 7;
/// Offset of the world angular velocity (3 numbers, rad/s).
pub const ANGULAR_VELOCITY: usize = 10;

/// Why a body's mass properties cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FreeBodyError {
    /// The mass is not finite and positive.
    #[error("a free body's mass must be finite and positive, got {0}")]
    Mass(f64),
    /// The inertia is not a finite, symmetric, positive-definite matrix.
    #[error("a free body's inertia must be finite, symmetric and positive definite")]
    Inertia,
}

/// The mass properties of a free rigid body, with the inverse inertia computed once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeBody {
    mass: f64,
    inertia: Matrix3<f64>,
    inertia_inv: Matrix3<f64>,
}

impl FreeBody {
    /// A body of `mass` (kg) with `inertia` (kg m², body frame, about the centre of mass).
    pub fn new(mass: f64, inertia: Matrix3<f64>) -> Result<Self, FreeBodyError> {
        if !(mass.is_finite() && mass > 0.0) {
            return Err(FreeBodyError::Mass(mass));
        }
        let scale = inertia.abs().max();
        let symmetric = (inertia - inertia.transpose()).abs().max() <= 1e-12 * scale;
        if !inertia.iter().all(|v| v.is_finite()) || !symmetric || scale <= 0.0 {
            return Err(FreeBodyError::Inertia);
        }
        // Positive definite iff the Cholesky factorisation exists.
        if inertia.cholesky().is_none() {
            return Err(FreeBodyError::Inertia);
        }
        let inertia_inv = inertia.try_inverse().ok_or(FreeBodyError::Inertia)?;
        Ok(Self {
            mass,
            inertia,
            inertia_inv,
        })
    }

    /// A homogeneous cube of `mass` (kg) and edge `edge` (m): I = m a²/6 on the diagonal.
    pub fn cube(mass: f64, edge: f64) -> Result<Self, FreeBodyError> {
        if !(edge.is_finite() && edge > 0.0) {
            return Err(FreeBodyError::Inertia);
        }
        Self::new(
            mass,
            Matrix3::from_diagonal_element(mass * edge * edge / 6.0),
        )
    }

    /// The mass, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// The body-frame inertia about the centre, kg m².
    pub fn inertia(&self) -> &Matrix3<f64> {
        &self.inertia
    }

    /// The world-frame inertia about the centre, I_w = R I_b Rᵀ, at the orientation of `y`.
    pub fn world_inertia(&self, y: &[f64]) -> Matrix3<f64> {
        let r = orientation(y).to_rotation_matrix();
        r.matrix() * self.inertia * r.matrix().transpose()
    }

    /// Writes the derivative of the state block `y` into `dy` (both [`STATE_LEN`] long, or
    /// longer: only the first [`STATE_LEN`] numbers are read and written) under `gravity`
    /// (m/s², world) and the world wrench `force` (N, through the centre) and `torque` (N m,
    /// about the centre).
    pub fn derivative(
        &self,
        y: &[f64],
        gravity: &Vector3<f64>,
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        dy: &mut [f64],
    ) {
        let v = linear_velocity(y);
        let w = angular_velocity(y);
        let q = Quaternion::new(
            y[QUATERNION],
            y[QUATERNION + 1],
            y[QUATERNION + 2],
            y[QUATERNION + 3],
        );
        // ½ (0, ω) ⊗ q on the quaternion as stored (its norm is preserved, whatever it is).
        let qd = Quaternion::new(0.0, w.x, w.y, w.z) * q * 0.5;
        let r = UnitQuaternion::from_quaternion(q).to_rotation_matrix();
        let r = r.matrix();
        let i_w = r * self.inertia * r.transpose();
        let i_w_inv = r * self.inertia_inv * r.transpose();
        let a = gravity + force / self.mass;
        let alpha = i_w_inv * (torque - w.cross(&(i_w * w)));
        write_block(&v, &qd, &a, &alpha, dy);
    }

    /// Kinetic energy ½ m v² + ½ ωᵀ I_w ω of the state block `y`, J.
    pub fn kinetic_energy(&self, y: &[f64]) -> f64 {
        let v = linear_velocity(y);
        let w = angular_velocity(y);
        0.5 * self.mass * v.norm_squared() + 0.5 * w.dot(&(self.world_inertia(y) * w))
    }

    /// Angular momentum about the centre, world frame, I_w ω, kg m²/s.
    pub fn angular_momentum(&self, y: &[f64]) -> Vector3<f64> {
        self.world_inertia(y) * angular_velocity(y)
    }
}

/// Writes a body at `pose` moving with `velocity` and `angular_velocity` (world frame) into the
/// state block `y` (its first [`STATE_LEN`] numbers).
pub fn pack(
    pose: &Isometry3<f64>,
    velocity: &Vector3<f64>,
    angular_velocity: &Vector3<f64>,
    y: &mut [f64],
) {
    write_block(
        &pose.translation.vector,
        pose.rotation.quaternion(),
        velocity,
        angular_velocity,
        y,
    );
}

/// Writes the four parts of a state block (or of its derivative) in the block's order.
#[inline]
fn write_block(
    position: &Vector3<f64>,
    quaternion: &Quaternion<f64>,
    linear: &Vector3<f64>,
    angular: &Vector3<f64>,
    y: &mut [f64],
) {
    y[POSITION..POSITION + 3].copy_from_slice(position.as_slice());
    y[QUATERNION] = quaternion.w;
    y[QUATERNION + 1] = quaternion.i;
    y[QUATERNION + 2] = quaternion.j;
    y[QUATERNION + 3] = quaternion.k;
    y[LINEAR_VELOCITY..LINEAR_VELOCITY + 3].copy_from_slice(linear.as_slice());
    y[ANGULAR_VELOCITY..ANGULAR_VELOCITY + 3].copy_from_slice(angular.as_slice());
}

/// The centre's world position in the state block `y`, m.
pub fn position(y: &[f64]) -> Vector3<f64> {
    Vector3::new(y[POSITION], y[POSITION + 1], y[POSITION + 2])
}

/// The orientation of the state block `y` (its quaternion normalised).
pub fn orientation(y: &[f64]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(
        y[QUATERNION],
        y[QUATERNION + 1],
        y[QUATERNION + 2],
        y[QUATERNION + 3],
    ))
}

/// The world pose of the state block `y`.
pub fn pose(y: &[f64]) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(position(y)), orientation(y))
}

/// The centre's world linear velocity in the state block `y`, m/s.
pub fn linear_velocity(y: &[f64]) -> Vector3<f64> {
    Vector3::new(
        y[LINEAR_VELOCITY],
        y[LINEAR_VELOCITY + 1],
        y[LINEAR_VELOCITY + 2],
    )
}

/// The world angular velocity in the state block `y`, rad/s.
pub fn angular_velocity(y: &[f64]) -> Vector3<f64> {
    Vector3::new(
        y[ANGULAR_VELOCITY],
        y[ANGULAR_VELOCITY + 1],
        y[ANGULAR_VELOCITY + 2],
    )
}

/// The world velocity of the body's material point at world position `p`: v + ω × (p − x).
pub fn point_velocity(y: &[f64], p: &Vector3<f64>) -> Vector3<f64> {
    linear_velocity(y) + angular_velocity(y).cross(&(p - position(y)))
}

/// Adds a force `f` applied at world point `p` to the wrench (`force`, `torque` about the centre
/// of the state block `y`).
pub fn add_point_force(
    y: &[f64],
    p: &Vector3<f64>,
    f: &Vector3<f64>,
    force: &mut Vector3<f64>,
    torque: &mut Vector3<f64>,
) {
    *force += f;
    *torque += (p - position(y)).cross(f);
}

/// Puts the quaternion of the state block `y` back on the unit sphere (after an integration
/// span, where the integrator's local error has moved its norm off 1). A zero quaternion, which
/// no integration from a unit one reaches, is left as it is.
pub fn renormalize(y: &mut [f64]) {
    let q = &mut y[QUATERNION..QUATERNION + 4];
    let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    if norm > 0.0 {
        q.iter_mut().for_each(|c| *c /= norm);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::ode::{DormandPrince, Tolerances};

    fn quaternion_norm(y: &[f64]) -> f64 {
        y[QUATERNION..QUATERNION + 4]
            .iter()
            .map(|c| c * c)
            .sum::<f64>()
            .sqrt()
    }

    /// Integrates one body under gravity `g` and no wrench for `n` spans of `dt`, renormalising
    /// after each, calling `each` after every span.
    fn integrate(
        body: &FreeBody,
        g: Vector3<f64>,
        y: &mut [f64; STATE_LEN],
        dt: f64,
        n: usize,
        tol: &Tolerances,
        mut each: impl FnMut(f64, &[f64]),
    ) {
        let mut dp = DormandPrince::new(STATE_LEN);
        let zero = Vector3::zeros();
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| {
            body.derivative(y, &g, &zero, &zero, dy);
            Ok(())
        };
        for k in 0..n {
            let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
            dp.integrate(&mut f, t0, t1, y, tol).unwrap();
            renormalize(y);
            each(t1, y);
        }
    }

    #[test]
    fn the_cube_inertia_is_m_a_squared_over_six() {
        let c = FreeBody::cube(2.0, 0.1).unwrap();
        let i = 2.0 * 0.1 * 0.1 / 6.0;
        assert_eq!(*c.inertia(), Matrix3::from_diagonal_element(i));
        assert_eq!(c.mass(), 2.0);
    }

    #[test]
    fn bad_mass_properties_are_refused() {
        assert_eq!(
            FreeBody::cube(0.0, 0.1).unwrap_err(),
            FreeBodyError::Mass(0.0)
        );
        assert!(FreeBody::cube(f64::NAN, 0.1).is_err());
        assert!(FreeBody::cube(1.0, -0.1).is_err());
        assert!(FreeBody::new(1.0, Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0))).is_err());
        let mut skew = Matrix3::identity();
        skew[(0, 1)] = 0.5;
        assert!(FreeBody::new(1.0, skew).is_err());
    }

    #[test]
    fn ballistic_flight_is_exact() {
        // A spinning cube thrown under gravity: its centre follows x0 + v0 t + ½ g t², which
        // the fifth-order method integrates without truncation error.
        let body = FreeBody::cube(0.5, 0.05).unwrap();
        let g = Vector3::new(0.0, 0.0, -9.81);
        let (x0, v0) = (Vector3::new(0.1, -0.2, 1.0), Vector3::new(0.7, 0.3, 2.0));
        let w0 = Vector3::new(1.0, -2.0, 3.0);
        let mut y = [0.0; STATE_LEN];
        pack(
            &Isometry3::from_parts(Translation3::from(x0), UnitQuaternion::identity()),
            &v0,
            &w0,
            &mut y,
        );
        let mut worst: f64 = 0.0;
        integrate(
            &body,
            g,
            &mut y,
            0.01,
            100,
            &Tolerances::default(),
            |t, y| {
                let x = x0 + v0 * t + g * (0.5 * t * t);
                let v = v0 + g * t;
                worst = worst
                    .max((position(y) - x).norm())
                    .max((linear_velocity(y) - v).norm());
                // A cube's inertia is isotropic: ω stays what it was.
                worst = worst.max((angular_velocity(y) - w0).norm());
            },
        );
        assert!(worst < 1e-12, "worst deviation {worst:e}");
        // The orientation is the constant rotation exp(ω t) about the fixed axis.
        let expected = UnitQuaternion::from_scaled_axis(w0 * 1.0);
        assert!(orientation(&y).angle_to(&expected) < 1e-9);
    }

    #[test]
    fn torque_free_spin_conserves_energy_and_angular_momentum() {
        // A non-symmetric body spinning near its intermediate axis tumbles (the Dzhanibekov
        // effect), the hardest torque-free motion for an integrator: ω and the orientation
        // change a lot, the energy and the world angular momentum not at all.
        let inertia = Matrix3::from_diagonal(&Vector3::new(0.01, 0.02, 0.03));
        let body = FreeBody::new(1.3, inertia).unwrap();
        let rot = UnitQuaternion::from_euler_angles(0.3, -0.5, 1.1);
        let mut y = [0.0; STATE_LEN];
        pack(
            &Isometry3::from_parts(Translation3::identity(), rot),
            &Vector3::zeros(),
            &(rot * Vector3::new(0.05, 6.0, 0.05)),
            &mut y,
        );
        let (e0, l0) = (body.kinetic_energy(&y), body.angular_momentum(&y));
        let tol = Tolerances::default();
        let (mut de, mut dl, mut dq): (f64, f64, f64) = (0.0, 0.0, 0.0);
        let mut w_min_y = f64::INFINITY;
        let mut dp = DormandPrince::new(STATE_LEN);
        let zero = Vector3::zeros();
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| {
            body.derivative(y, &zero, &zero, &zero, dy);
            Ok(())
        };
        for k in 0..2000 {
            let (t0, t1) = (k as f64 * 5e-3, (k + 1) as f64 * 5e-3);
            dp.integrate(&mut f, t0, t1, &mut y, &tol).unwrap();
            dq = dq.max((quaternion_norm(&y) - 1.0).abs());
            renormalize(&mut y);
            de = de.max((body.kinetic_energy(&y) - e0).abs() / e0);
            dl = dl.max((body.angular_momentum(&y) - l0).norm() / l0.norm());
            let w_body = orientation(&y).inverse() * angular_velocity(&y);
            w_min_y = w_min_y.min(w_body.y);
        }
        // It did tumble: the body-frame spin about the intermediate axis reversed.
        assert!(w_min_y < -5.0, "no flip: ω_y ≥ {w_min_y}");
        assert!(de < 1e-8, "energy drift {de:e}");
        assert!(dl < 1e-8, "angular momentum drift {dl:e}");
        assert!(dq < 1e-9, "quaternion norm drift {dq:e}");
        assert!((quaternion_norm(&y) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn a_wrench_gives_newton_and_euler() {
        // At rest, a force at a point off the centre accelerates the centre by f/m and spins
        // the body by I⁻¹ (r × f); at rest the gyroscopic term vanishes.
        let body =
            FreeBody::new(2.0, Matrix3::from_diagonal(&Vector3::new(0.1, 0.2, 0.4))).unwrap();
        let mut y = [0.0; STATE_LEN];
        let x = Vector3::new(1.0, 2.0, 3.0);
        pack(
            &Isometry3::from_parts(Translation3::from(x), UnitQuaternion::identity()),
            &Vector3::zeros(),
            &Vector3::zeros(),
            &mut y,
        );
        let (mut force, mut torque) = (Vector3::zeros(), Vector3::zeros());
        let p = x + Vector3::new(0.0, 0.0, 0.5);
        let f = Vector3::new(4.0, 0.0, 0.0);
        add_point_force(&y, &p, &f, &mut force, &mut torque);
        assert_eq!(torque, Vector3::new(0.0, 2.0, 0.0));
        let mut dy = [0.0; STATE_LEN];
        body.derivative(&y, &Vector3::zeros(), &force, &torque, &mut dy);
        assert_eq!(&dy[LINEAR_VELOCITY..LINEAR_VELOCITY + 3], &[2.0, 0.0, 0.0]);
        assert!((dy[ANGULAR_VELOCITY + 1] - 10.0).abs() < 1e-12);
        assert_eq!(dy[ANGULAR_VELOCITY], 0.0);
        assert_eq!(dy[ANGULAR_VELOCITY + 2], 0.0);
    }

    #[test]
    fn point_velocity_adds_the_spin() {
        let mut y = [0.0; STATE_LEN];
        pack(
            &Isometry3::identity(),
            &Vector3::new(1.0, 0.0, 0.0),
            &Vector3::new(0.0, 0.0, 2.0),
            &mut y,
        );
        let v = point_velocity(&y, &Vector3::new(0.5, 0.0, 0.0));
        assert!((v - Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-15);
    }

    #[test]
    fn pack_and_pose_round_trip() {
        let at = Isometry3::from_parts(
            Translation3::new(0.1, 0.2, 0.3),
            UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
        );
        let mut y = [0.0; STATE_LEN];
        pack(&at, &Vector3::x(), &Vector3::y(), &mut y);
        assert_eq!(pose(&y), at);
        assert_eq!(linear_velocity(&y), Vector3::x());
        assert_eq!(angular_velocity(&y), Vector3::y());
    }
}
