//! Seed 001's own symbolic model of the SCARA, typed in from the seed as plain functions of q, q̇
//! and the link parameters, so that the report can compare armlab's model code (src/analytic,
//! src/dynamics) against the seed's formulas evaluated independently of it.
//!
//! The seed (§3.1, §4.1, §2.5, §6.1), in its own coordinates (q3 = d3 points up; tool height
//! L0 − L3/2 + q3):
//!   B11 = K1 + (m2 + 2 m3) ℓ1 ℓ2 c2,  B12 = K2 + (½ m2 + m3) ℓ1 ℓ2 c2,  B22 = K3,  B33 = m3,
//!   K1 = m1 (k ℓ1² + ¼ R1²) + m2 (ℓ1² + k ℓ2² + ¼ R2²) + m3 (ℓ1² + ℓ2² + ⅙ L3²),
//!   K2 = K3 = m2 (k ℓ2² + ¼ R2²) + m3 (ℓ2² + ⅙ L3²),
//!   C = [[−h q̇2, −h (q̇1 + q̇2), 0], [·, 0, 0], [0, 0, 0]], h = ½ ℓ1 ℓ2 (m2 + 2 m3) s2,
//!   g = (0, 0, g3),
//!   J_A (position rows) = [[−ℓ1 s1 − ℓ2 s12, −ℓ2 s12, 0], [ℓ1 c1 + ℓ2 c12, ℓ2 c12, 0], [0, 0, 1]],
//!   B_A = J_A⁻ᵀ B J_A⁻¹,  C_A ẋ = J_A⁻ᵀ C q̇ − B_A J̇_A q̇,  g_A = J_A⁻ᵀ g,
//! with J̇_A q̇ = (−ℓ1 c1 q̇1² − ℓ2 c12 q̇12², −ℓ1 s1 q̇1² − ℓ2 s12 q̇12², 0) (q̇12 = q̇1 + q̇2), the
//! derivative of the seed's J_A (the seed writes no J̇_A).
//!
//! As written the seed has k = 7/12 (each link's inertia counted twice), no second row of C and
//! g3 = −g m3 (its printed G = +0.981 N is the sign its own kinematics gives). Corrected:
//! k = 1/3, C21 = h q̇1, g3 = +m3 g (docs/seed_errors_dynamics.md).

use nalgebra::{Matrix3, Vector3};

/// The link parameters the seed's formulas take (the seed gives none; armlab's are
/// [`SCARA3`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaraParams {
    /// ℓ1, joint 1 to joint 2, m.
    pub l1: f64,
    /// ℓ2, joint 2 to the quill axis, m.
    pub l2: f64,
    /// R1, link 1's radius (a solid cylinder), m.
    pub r1: f64,
    /// R2, link 2's radius, m.
    pub r2: f64,
    /// L3, the side of the quill's square section, m.
    pub side3: f64,
    /// m1, kg.
    pub m1: f64,
    /// m2, kg.
    pub m2: f64,
    /// m3 (the quill), kg.
    pub m3: f64,
    /// Gravity, m/s².
    pub g: f64,
}

/// urdf/scara3.urdf's shapes as the seed's symbols: cylinders of 0.5 m × 0.03 m (1 kg) and
/// 0.4 m × 0.025 m (0.8 kg), a 0.04 m square quill of 0.1 kg.
pub const SCARA3: ScaraParams = ScaraParams {
    l1: 0.5,
    l2: 0.4,
    r1: 0.03,
    r2: 0.025,
    side3: 0.04,
    m1: 1.0,
    m2: 0.8,
    m3: 0.1,
    g: 9.81,
};

/// Which version of the seed's formulas.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reading {
    /// As printed: 7/12 ℓ², no second row of C, g3 = −g m3.
    AsWritten,
    /// With the three slips corrected: 1/3 ℓ², C21 = h q̇1, g3 = +m3 g.
    Corrected,
}

/// T = diag(1, 1, −1): armlab's q3 points down where the seed's points up, so joint 3's
/// coordinate and force change sign (B ↦ T B T, c ↦ T c, g ↦ T g).
fn flip3() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0))
}

impl ScaraParams {
    fn k(&self, reading: Reading) -> (f64, f64) {
        let k = match reading {
            Reading::AsWritten => 7.0 / 12.0,
            Reading::Corrected => 1.0 / 3.0,
        };
        let (l1, l2) = (self.l1, self.l2);
        let quill = self.side3 * self.side3 / 6.0;
        let k1 = self.m1 * (k * l1 * l1 + 0.25 * self.r1 * self.r1)
            + self.m2 * (l1 * l1 + k * l2 * l2 + 0.25 * self.r2 * self.r2)
            + self.m3 * (l1 * l1 + l2 * l2 + quill);
        let k2 = self.m2 * (k * l2 * l2 + 0.25 * self.r2 * self.r2) + self.m3 * (l2 * l2 + quill);
        (k1, k2)
    }

    /// h = ½ ℓ1 ℓ2 (m2 + 2 m3) sin q2.
    fn h(&self, q2: f64) -> f64 {
        0.5 * self.l1 * self.l2 * (self.m2 + 2.0 * self.m3) * q2.sin()
    }

    /// B(q), the seed's coordinates.
    pub fn b(&self, q: &[f64; 3], reading: Reading) -> Matrix3<f64> {
        let (k1, k2) = self.k(reading);
        let c2 = q[1].cos();
        let b11 = k1 + (self.m2 + 2.0 * self.m3) * self.l1 * self.l2 * c2;
        let b12 = k2 + (0.5 * self.m2 + self.m3) * self.l1 * self.l2 * c2;
        Matrix3::new(b11, b12, 0.0, b12, k2, 0.0, 0.0, 0.0, self.m3)
    }

    /// C(q, q̇) q̇, the seed's coordinates.
    pub fn c_qd(&self, q: &[f64; 3], qd: &[f64; 3], reading: Reading) -> Vector3<f64> {
        let h = self.h(q[1]);
        let c21 = match reading {
            Reading::AsWritten => 0.0,
            Reading::Corrected => h * qd[0],
        };
        let c = Matrix3::new(
            -h * qd[1],
            -h * (qd[0] + qd[1]),
            0.0,
            c21,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        );
        c * Vector3::new(qd[0], qd[1], qd[2])
    }

    /// g(q), the seed's coordinates.
    pub fn gravity(&self, reading: Reading) -> Vector3<f64> {
        let g3 = match reading {
            Reading::AsWritten => -self.g * self.m3,
            Reading::Corrected => self.g * self.m3,
        };
        Vector3::new(0.0, 0.0, g3)
    }

    /// J_A, its position rows (the only square choice for this 3-DoF arm).
    pub fn jacobian(&self, q: &[f64; 3]) -> Matrix3<f64> {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let (l1, l2) = (self.l1, self.l2);
        Matrix3::new(
            -l1 * s1 - l2 * s12,
            -l2 * s12,
            0.0,
            l1 * c1 + l2 * c12,
            l2 * c12,
            0.0,
            0.0,
            0.0,
            1.0,
        )
    }

    /// J̇_A q̇.
    pub fn jdot_qd(&self, q: &[f64; 3], qd: &[f64; 3]) -> Vector3<f64> {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let (w1, w12) = (qd[0], qd[0] + qd[1]);
        Vector3::new(
            -self.l1 * c1 * w1 * w1 - self.l2 * c12 * w12 * w12,
            -self.l1 * s1 * w1 * w1 - self.l2 * s12 * w12 * w12,
            0.0,
        )
    }

    /// (B, C q̇, g) in armlab's joint coordinates (q3 down), from armlab's q, q̇.
    pub fn joint_space(
        &self,
        q: &[f64; 3],
        qd: &[f64; 3],
        reading: Reading,
    ) -> (Matrix3<f64>, Vector3<f64>, Vector3<f64>) {
        let (qs, qds) = ([q[0], q[1], -q[2]], [qd[0], qd[1], -qd[2]]);
        let t = flip3();
        (
            t * self.b(&qs, reading) * t,
            t * self.c_qd(&qs, &qds, reading),
            t * self.gravity(reading),
        )
    }

    /// (B_A, C_A ẋ, g_A) at armlab's q, q̇ (world axes x, y, z: the same in both coordinate
    /// choices), or None where J_A is singular.
    pub fn operational_space(
        &self,
        q: &[f64; 3],
        qd: &[f64; 3],
        reading: Reading,
    ) -> Option<(Matrix3<f64>, Vector3<f64>, Vector3<f64>)> {
        let (qs, qds) = ([q[0], q[1], -q[2]], [qd[0], qd[1], -qd[2]]);
        let j_inv = self.jacobian(&qs).try_inverse()?;
        let j_inv_t = j_inv.transpose();
        let b_a = j_inv_t * self.b(&qs, reading) * j_inv;
        let mu = j_inv_t * self.c_qd(&qs, &qds, reading) - b_a * self.jdot_qd(&qs, &qds);
        let g_a = j_inv_t * self.gravity(reading);
        Some((b_a, mu, g_a))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_documented_values_at_the_seeds_state() {
        // docs/seed_errors_dynamics.md: with armlab's parameters the seed's formula as written
        // gives B11 = 0.46188, B12 = B22 = 0.090818; corrected, armlab's M11 = 0.367377 and
        // M12 = M22 = 0.058818, c = (−0.003, 0.001, 0), g = (0, 0, −0.981).
        let (q, qd) = (
            [
                std::f64::consts::FRAC_PI_2,
                std::f64::consts::FRAC_PI_2,
                0.05,
            ],
            [0.1; 3],
        );
        let (b, _, _) = SCARA3.joint_space(&q, &qd, Reading::AsWritten);
        assert!((b[(0, 0)] - 0.46188).abs() < 1e-5 && (b[(1, 1)] - 0.090818).abs() < 1e-6);
        let (b, c, g) = SCARA3.joint_space(&q, &qd, Reading::Corrected);
        assert!((b[(0, 0)] - 0.367377).abs() < 1e-6 && (b[(0, 1)] - 0.058818).abs() < 1e-6);
        assert!((c - Vector3::new(-0.003, 0.001, 0.0)).norm() < 1e-15);
        assert!((g[2] + 0.981).abs() < 1e-15);
    }
}
