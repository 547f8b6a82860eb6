//! The operational-space model of the ee position (seed 001, assignment 5):
//! Λ(x) ẍ + μ(x, ẋ) + p(x) (+ friction) = F, τ = J_Aᵀ F, with
//! Λ = B_A = (J_A M⁻¹ J_Aᵀ)⁻¹, μ = C_A ẋ = Λ (J_A M⁻¹ c − J̇_A q̇), p = g_A = Λ J_A M⁻¹ g and the
//! joint friction seen at the ee, Λ J_A M⁻¹ F_v q̇.
//!
//! The task is the ee POSITION along the world axes it can move in: (x, y, z) for the 3-DoF robots,
//! (x, z) for planar2 (rows 0 and 2 of the geometric Jacobian). For a position the analytical and
//! geometric Jacobians coincide (ṗ is the twist's linear part), and J̇_A q̇ is the linear part of
//! [`frame_jacobian_dot_times_qd`]. The task Jacobian must be square: then Λ J_A M⁻¹ = J_A⁻ᵀ and
//! the formulas above equal the seed's B_A = J_A⁻ᵀ M J_A⁻¹, C_A ẋ = J_A⁻ᵀ c − B_A J̇_A q̇,
//! g_A = J_A⁻ᵀ g; the (J M⁻¹ Jᵀ)⁻¹ form is used because it needs only SPD solves.

use super::{Data, Dynamics};
use crate::kinematics::analytical::{position_jacobian, position_task_rows, task_position};
use crate::kinematics::frame_jacobian_dot_times_qd;
use crate::kinematics::singularity::sigma_min;
use crate::robot::Model;
use nalgebra::{DMatrix, DVector};
use std::sync::Arc;

/// Default smallest singular value of J_A (m/rad or m/m) below which the model is refused: at
/// 1e-3 Λ already exceeds M by ~1e6, the most a controller can sensibly use.
pub const DEFAULT_SIGMA_MIN: f64 = 1e-3;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OpSpaceError {
    #[error("task Jacobian is singular: smallest singular value {sigma_min:.3e} is below the threshold {threshold:.3e}")]
    Singular { sigma_min: f64, threshold: f64 },
    #[error("robot '{robot}': the ee position task has {task} directions but the robot has {dof} joints; the operational-space model needs a square task Jacobian")]
    NotSquare {
        robot: String,
        task: usize,
        dof: usize,
    },
    #[error("dynamics model has {dynamics} joints, kinematic model '{robot}' has {model}")]
    DofMismatch {
        robot: String,
        model: usize,
        dynamics: usize,
    },
    #[error("q and qd must have {expected} finite values each")]
    BadState { expected: usize },
    #[error("joint-space inertia matrix is not positive definite at this configuration")]
    MassMatrixNotPd,
}

/// The operational-space terms at one state. Vectors are in the task's world axes (`rows`).
#[derive(Debug, Clone)]
pub struct OpSpaceTerms {
    /// World axes of the task (0 = x, 1 = y, 2 = z).
    pub rows: Vec<usize>,
    /// ee position x along `rows`.
    pub x: DVector<f64>,
    /// ẋ = J_A q̇.
    pub xd: DVector<f64>,
    /// J_A (m × n).
    pub jacobian: DMatrix<f64>,
    /// J̇_A q̇.
    pub jdot_qd: DVector<f64>,
    /// Λ = B_A.
    pub lambda: DMatrix<f64>,
    /// μ = C_A ẋ.
    pub mu: DVector<f64>,
    /// p = g_A.
    pub p: DVector<f64>,
    /// Joint viscous friction at the ee, Λ J_A M⁻¹ F_v q̇.
    pub friction: DVector<f64>,
}

impl OpSpaceTerms {
    /// τ = J_Aᵀ (Λ ẍ + μ + p + friction): the joint torque that produces ee acceleration ẍ.
    pub fn joint_torque(&self, xdd: &DVector<f64>) -> DVector<f64> {
        let f = &self.lambda * xdd + &self.mu + &self.p + &self.friction;
        self.jacobian.transpose() * f
    }
}

/// Workspace for the operational-space model of one robot.
#[derive(Debug, Clone)]
pub struct OperationalSpace {
    model: Arc<Model>,
    data: Data,
    rows: Vec<usize>,
    sigma_threshold: f64,
    mass: DMatrix<f64>,
    c: DVector<f64>,
    g: DVector<f64>,
}

impl OperationalSpace {
    /// For the ee position task of `model`; errors unless the task Jacobian is square.
    pub fn new(model: Arc<Model>) -> Result<Self, OpSpaceError> {
        let rows = position_task_rows(&model);
        let n = model.dof();
        if rows.len() != n {
            return Err(OpSpaceError::NotSquare {
                robot: model.name.clone(),
                task: rows.len(),
                dof: n,
            });
        }
        Ok(Self {
            data: Data::new(&model),
            model,
            rows,
            sigma_threshold: DEFAULT_SIGMA_MIN,
            mass: DMatrix::zeros(n, n),
            c: DVector::zeros(n),
            g: DVector::zeros(n),
        })
    }

    /// The smallest singular value of J_A accepted by [`Self::compute`].
    pub fn with_sigma_threshold(mut self, threshold: f64) -> Self {
        self.sigma_threshold = threshold;
        self
    }

    pub fn rows(&self) -> &[usize] {
        &self.rows
    }

    /// Λ, μ, p (and friction) at (q, q̇), using `dynamics` for M, c, g and F_v.
    pub fn compute(
        &mut self,
        dynamics: &mut dyn Dynamics,
        q: &[f64],
        qd: &[f64],
    ) -> Result<OpSpaceTerms, OpSpaceError> {
        let n = self.model.dof();
        if dynamics.dof() != n {
            return Err(OpSpaceError::DofMismatch {
                robot: self.model.name.clone(),
                model: n,
                dynamics: dynamics.dof(),
            });
        }
        let finite = |v: &[f64]| v.len() == n && v.iter().all(|x| x.is_finite());
        if !finite(q) || !finite(qd) {
            return Err(OpSpaceError::BadState { expected: n });
        }
        let model = &*self.model;
        let j = position_jacobian(model, &mut self.data, q, &self.rows);
        let s_min = sigma_min(&j);
        if s_min.is_nan() || s_min < self.sigma_threshold {
            return Err(OpSpaceError::Singular {
                sigma_min: s_min,
                threshold: self.sigma_threshold,
            });
        }
        let jdq6 = frame_jacobian_dot_times_qd(model, &mut self.data, q, qd, model.ee_frame);
        let jdot_qd = DVector::from_iterator(self.rows.len(), self.rows.iter().map(|&r| jdq6[r]));
        let x = DVector::from_vec(task_position(model, &mut self.data, q, &self.rows));
        let qd_v = DVector::from_column_slice(qd);
        let xd = &j * &qd_v;

        dynamics.mass_matrix(q, &mut self.mass);
        dynamics.coriolis_vector(q, qd, &mut self.c);
        dynamics.gravity(q, &mut self.g);
        let friction_q =
            DVector::from_iterator(n, dynamics.friction().iter().zip(qd).map(|(f, v)| f * v));

        // M⁻¹ [Jᵀ | c | g | F q̇] by one Cholesky factorisation.
        let Some(chol) = self.mass.clone().cholesky() else {
            return Err(OpSpaceError::MassMatrixNotPd);
        };
        let minv_jt = chol.solve(&j.transpose());
        let minv_c = chol.solve(&self.c);
        let minv_g = chol.solve(&self.g);
        let minv_f = chol.solve(&friction_q);
        let a = &j * &minv_jt;
        let a = (&a + a.transpose()) * 0.5;
        // Λ = A⁻¹, A SPD since J is full rank and M SPD.
        let Some(a_chol) = a.cholesky() else {
            return Err(OpSpaceError::Singular {
                sigma_min: s_min,
                threshold: self.sigma_threshold,
            });
        };
        let lambda = a_chol.inverse();
        let lambda = (&lambda + lambda.transpose()) * 0.5;
        let mu = &lambda * (&j * minv_c - &jdot_qd);
        let p = &lambda * (&j * minv_g);
        let friction = &lambda * (&j * minv_f);
        Ok(OpSpaceTerms {
            rows: self.rows.clone(),
            x,
            xd,
            jacobian: j,
            jdot_qd,
            lambda,
            mu,
            p,
            friction,
        })
    }
}
