//! The operational-space model of an ee task (seed 001, assignment 5):
//! Λ(x) ẍ + μ(x, ẋ) + p(x) (+ friction) = F, τ = J_Aᵀ F, with
//! Λ = B_A = (J_A M⁻¹ J_Aᵀ)⁻¹, μ = C_A ẋ = Λ (J_A M⁻¹ c − J̇_A q̇), p = g_A = Λ J_A M⁻¹ g and the
//! joint friction seen at the ee, Λ J_A M⁻¹ F_v q̇.
//!
//! The task is the ee POSITION along the axes it can move in ([`OperationalSpace::new`]: (x, y, z)
//! for the 3-DoF robots, (x, z) for planar2), the 6-D POSE ([`OperationalSpace::pose`], angular
//! rows in ω, i.e. the geometric Jacobian) or any rows ([`OperationalSpace::with_rows`]), in the
//! base frame. For a position the analytical and geometric Jacobians coincide (ṗ is the twist's
//! linear part), and J̇_A q̇ is the linear part of the ee's J̇ q̇ (both from the task layer,
//! [`crate::task`]). For a square J, Λ J_A M⁻¹ = J_A⁻ᵀ and the formulas above equal the seed's
//! B_A = J_A⁻ᵀ M J_A⁻¹, C_A ẋ = J_A⁻ᵀ c − B_A J̇_A q̇, g_A = J_A⁻ᵀ g; with fewer rows than joints
//! they are Khatib's (the (J M⁻¹ Jᵀ)⁻¹ form needs only SPD solves either way); more rows than
//! joints is refused.

use super::Dynamics;
use crate::multibody::Model;
use crate::task::{position_task_rows, Task, SIGMA_MIN_MODEL};
use nalgebra::{DMatrix, DVector};
use std::sync::Arc;

/// Why the operational-space model cannot be set up or evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OpSpaceError {
    /// σ_min of the task Jacobian is below the task's threshold, or J M⁻¹ Jᵀ is not positive
    /// definite.
    #[error("task Jacobian is singular: smallest singular value {sigma_min:.3e} is below the threshold {threshold:.3e}")]
    Singular {
        /// Smallest singular value of the task Jacobian.
        sigma_min: f64,
        /// The task's singularity threshold.
        threshold: f64,
    },
    /// The task has more rows than the robot has joints.
    #[error("robot '{robot}': the ee task has {task} rows but the robot has {dof} joints; the operational-space model needs at least as many joints as task rows")]
    NotSquare {
        /// Name of the robot.
        robot: String,
        /// Number of task rows.
        task: usize,
        /// Number of joints.
        dof: usize,
    },
    /// The dynamic and kinematic models have different numbers of joints.
    #[error("dynamics model has {dynamics} joints, kinematic model '{robot}' has {model}")]
    DofMismatch {
        /// Name of the kinematic model's robot.
        robot: String,
        /// Joints of the kinematic model.
        model: usize,
        /// Joints of the dynamic model.
        dynamics: usize,
    },
    /// q or q̇ has the wrong length or a non-finite value.
    #[error("q and qd must have {expected} finite values each")]
    BadState {
        /// Number of joints, the length each must have.
        expected: usize,
    },
    /// M(q) has no Cholesky factor.
    #[error("joint-space inertia matrix is not positive definite at this configuration")]
    MassMatrixNotPd,
    /// The task could not be set up.
    #[error(transparent)]
    Task(#[from] crate::task::TaskError),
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
    /// The ee position task in the base frame, with the model's singularity threshold.
    task: Task,
    mass: DMatrix<f64>,
    c: DVector<f64>,
    g: DVector<f64>,
}

impl OperationalSpace {
    /// For the ee position task of `model`; errors if it has more rows than the robot has
    /// joints. States with σ_min(J_A) below [`SIGMA_MIN_MODEL`] are refused (see
    /// [`Self::with_sigma_threshold`]).
    pub fn new(model: Arc<Model>) -> Result<Self, OpSpaceError> {
        let rows = position_task_rows(&model);
        Self::with_rows(model, &rows)
    }

    /// For the ee pose task (6 rows: linear, then angular velocity, base frame).
    pub fn pose(model: Arc<Model>) -> Result<Self, OpSpaceError> {
        Self::with_rows(model, &crate::task::POSE_ROWS)
    }

    /// For the task of the twist rows `rows` (base frame, increasing). With fewer rows than
    /// joints Λ, μ and p are Khatib's (the J M⁻¹ Jᵀ form needs no square J); angular rows use
    /// the angular velocity ω (geometric Jacobian), not Euler-angle rates.
    pub fn with_rows(model: Arc<Model>, rows: &[usize]) -> Result<Self, OpSpaceError> {
        let n = model.dof();
        if rows.len() > n {
            return Err(OpSpaceError::NotSquare {
                robot: model.name.clone(),
                task: rows.len(),
                dof: n,
            });
        }
        let task = Task::new(model.clone(), rows, None, SIGMA_MIN_MODEL)?;
        Ok(Self {
            model,
            task,
            mass: DMatrix::zeros(n, n),
            c: DVector::zeros(n),
            g: DVector::zeros(n),
        })
    }

    /// The smallest singular value of J_A accepted by [`Self::compute`].
    pub fn with_sigma_threshold(mut self, threshold: f64) -> Self {
        self.task = self.task.with_sigma_threshold(threshold);
        self
    }

    /// Rows of the ee twist the task controls (0-2 linear, 3-5 angular).
    pub fn rows(&self) -> &[usize] {
        self.task.rows()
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
        let (threshold, rows) = (self.task.sigma_threshold(), self.task.rows().to_vec());
        let state = self
            .task
            .update_checked(q, qd)
            .map_err(|e| OpSpaceError::Singular {
                sigma_min: e.sigma_min,
                threshold: e.threshold,
            })?;
        let (j, jdot_qd, s_min) = (&state.jacobian, &state.jdot_qd, state.sigma_min);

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
        let a = j * &minv_jt;
        let a = (&a + a.transpose()) * 0.5;
        // Λ = A⁻¹, A SPD since J is full rank and M SPD.
        let Some(a_chol) = a.cholesky() else {
            return Err(OpSpaceError::Singular {
                sigma_min: s_min,
                threshold,
            });
        };
        let lambda = a_chol.inverse();
        let lambda = (&lambda + lambda.transpose()) * 0.5;
        let mu = &lambda * (j * minv_c - jdot_qd);
        let p = &lambda * (j * minv_g);
        let friction = &lambda * (j * minv_f);
        Ok(OpSpaceTerms {
            rows,
            x: state.x.clone(),
            xd: state.xd.clone(),
            jacobian: j.clone(),
            jdot_qd: jdot_qd.clone(),
            lambda,
            mu,
            p,
            friction,
        })
    }
}
