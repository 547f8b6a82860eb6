//! ZYZ Euler angles and the analytical Jacobian (seed 001, assignment 1): ẋ_A = (ṗ, φ̇) = J_A q̇
//! with J_A = diag(I, T(φ)⁻¹) J, where ω = T(φ) φ̇ for φ = (φ, ϑ, ψ), R = Rz(φ) Ry(ϑ) Rz(ψ).
//! For a position task the analytical and geometric Jacobians coincide (ṗ is the linear part of
//! the twist): the task layer ([`crate::task`]) computes that one.

use crate::kinematics::{forward_kinematics, frame_jacobian_at, frame_pose};
use crate::multibody::Data;
use crate::multibody::Model;
use nalgebra::{DMatrix, Matrix3, Rotation3, Vector3};

/// Below this sin ϑ the ZYZ angles are treated as singular (ϑ = 0 or π): φ and ψ are no longer
/// separately defined. 1e-10 rad is far above the ~1e-16 noise of a rotation matrix entry and far
/// below any configuration a controller would command on purpose.
pub const ZYZ_SINGULAR_EPS: f64 = 1e-10;

/// ZYZ Euler angles (rad), ϑ ∈ [0, π].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZyzAngles {
    /// φ, first rotation about z, rad.
    pub phi: f64,
    /// ϑ, rotation about the new y, rad, in [0, π].
    pub theta: f64,
    /// ψ, last rotation about the new z, rad.
    pub psi: f64,
}

/// Which singular case a rotation fell into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ZyzSingularity {
    /// ϑ = 0: only φ + ψ is defined; φ = 0 is chosen.
    ThetaZero,
    /// ϑ = π: only ψ − φ is defined; φ = 0 is chosen.
    ThetaPi,
}

/// Errors of the analytical Jacobian.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum AnalyticalError {
    /// Near ϑ = 0 or π the representation matrix T(φ) is singular.
    #[error("ZYZ Euler angles are singular at theta = {theta} rad (sin theta = {sin_theta:e}): T(phi) cannot be inverted")]
    EulerSingular {
        /// ϑ, rad.
        theta: f64,
        /// sin ϑ.
        sin_theta: f64,
    },
    /// The geometric Jacobian passed in is not 6 × n.
    #[error("geometric Jacobian must be 6 x n, got {rows} x {cols}")]
    BadShape {
        /// Rows of the matrix passed in.
        rows: usize,
        /// Columns of the matrix passed in.
        cols: usize,
    },
}

impl ZyzAngles {
    /// ZYZ angles of `r`, with the singular case reported (and φ = 0 chosen there).
    pub fn from_rotation(r: &Rotation3<f64>) -> (Self, Option<ZyzSingularity>) {
        let m = r.matrix();
        let s = m[(0, 2)].hypot(m[(1, 2)]);
        if s > ZYZ_SINGULAR_EPS {
            let angles = Self {
                phi: m[(1, 2)].atan2(m[(0, 2)]),
                theta: s.atan2(m[(2, 2)]),
                psi: m[(2, 1)].atan2(-m[(2, 0)]),
            };
            (angles, None)
        } else if m[(2, 2)] > 0.0 {
            // R = Rz(φ + ψ).
            let angles = Self {
                phi: 0.0,
                theta: 0.0,
                psi: m[(1, 0)].atan2(m[(0, 0)]),
            };
            (angles, Some(ZyzSingularity::ThetaZero))
        } else {
            // R = Rz(φ) diag(−1, 1, −1) Rz(ψ): r21 = sin(ψ − φ), r22 = cos(ψ − φ).
            let angles = Self {
                phi: 0.0,
                theta: std::f64::consts::PI,
                psi: m[(1, 0)].atan2(m[(1, 1)]),
            };
            (angles, Some(ZyzSingularity::ThetaPi))
        }
    }

    /// R = Rz(φ) Ry(ϑ) Rz(ψ).
    pub fn to_rotation(&self) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::z_axis(), self.phi)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), self.theta)
            * Rotation3::from_axis_angle(&Vector3::z_axis(), self.psi)
    }

    /// T(φ) with ω = T(φ) (φ̇, ϑ̇, ψ̇) (world axes): columns z, Rz(φ) y, R z.
    pub fn rate_matrix(&self) -> Matrix3<f64> {
        let (sp, cp) = self.phi.sin_cos();
        let (st, ct) = self.theta.sin_cos();
        Matrix3::new(0.0, -sp, cp * st, 0.0, cp, sp * st, 1.0, 0.0, ct)
    }

    /// T(φ)⁻¹ (det T = −sin ϑ), or the singularity error.
    pub fn rate_matrix_inverse(&self) -> Result<Matrix3<f64>, AnalyticalError> {
        let st = self.theta.sin();
        if st.abs() <= ZYZ_SINGULAR_EPS {
            return Err(AnalyticalError::EulerSingular {
                theta: self.theta,
                sin_theta: st,
            });
        }
        let (sp, cp) = self.phi.sin_cos();
        let ct = self.theta.cos();
        // Closed form: (φ̇, ϑ̇, ψ̇) = T⁻¹ ω.
        Ok(Matrix3::new(
            -cp * ct / st,
            -sp * ct / st,
            1.0,
            -sp,
            cp,
            0.0,
            cp / st,
            sp / st,
            0.0,
        ))
    }
}

/// J_A = diag(I₃, T(φ)⁻¹) J for a 6×n geometric Jacobian J (linear rows first) at ZYZ angles φ.
pub fn analytical_jacobian(
    geometric: &DMatrix<f64>,
    angles: &ZyzAngles,
) -> Result<DMatrix<f64>, AnalyticalError> {
    if geometric.nrows() != 6 {
        return Err(AnalyticalError::BadShape {
            rows: geometric.nrows(),
            cols: geometric.ncols(),
        });
    }
    let t_inv = angles.rate_matrix_inverse()?;
    let mut out = geometric.clone();
    let angular = t_inv * geometric.rows(3, 3);
    out.rows_mut(3, 3).copy_from(&angular);
    Ok(out)
}

/// The ee's ZYZ angles and analytical Jacobian at `q`.
pub fn ee_analytical_jacobian(
    model: &Model,
    data: &mut Data,
    q: &[f64],
) -> Result<(ZyzAngles, DMatrix<f64>), AnalyticalError> {
    forward_kinematics(model, data, q);
    let pose = frame_pose(model, data, model.ee_frame);
    let (angles, _) = ZyzAngles::from_rotation(&pose.rotation.to_rotation_matrix());
    let mut j = DMatrix::zeros(6, model.dof());
    frame_jacobian_at(model, data, model.ee_frame, &mut j);
    Ok((angles, analytical_jacobian(&j, &angles)?))
}
