//! [`Task`]: the ee task of one robot, and [`TaskState`], the workspace each update writes.

use super::axes::{position_task_rows, world_rows, POSE_ROWS};
use super::sigma::SigmaMin;
use crate::kinematics::{
    forward_kinematics, frame_jacobian_at, frame_jacobian_dot_times_qd_at, frame_pose,
};
use crate::multibody::Data;
use crate::multibody::Model;
use nalgebra::{DMatrix, DVector, Isometry3, Point3, Rotation3, UnitQuaternion, Vector3, Vector6};
use std::sync::Arc;

/// Why a task cannot be set up for a robot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TaskError {
    /// The base is rotated so that a planar robot's plane of motion is not spanned by world axes.
    #[error("robot '{robot}': with this base orientation the arm's plane of motion is not spanned by world axes; the planar operational-space task needs the base rotated by multiples of 90° about the plane's normal")]
    TiltedPlane {
        /// Name of the robot.
        robot: String,
    },
    /// The rows asked for are not increasing indices into the 6-D ee twist.
    #[error("robot '{robot}': task rows {rows:?} are not increasing rows of the ee twist (0-2 linear, 3-5 angular)")]
    InvalidRows {
        /// Name of the robot.
        robot: String,
        /// The rows asked for.
        rows: Vec<usize>,
    },
}

/// σ_min(J) below the threshold the task was built with (or not a number).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("task Jacobian is singular: smallest singular value {sigma_min:.3e} is below the threshold {threshold:.3e}")]
pub struct Singular {
    /// Smallest singular value of the task Jacobian (NaN if it could not be computed).
    pub sigma_min: f64,
    /// The threshold the task was built with.
    pub threshold: f64,
}

/// The task's kinematics at one (q, q̇), in the task's axes (the world when the task has a base
/// pose, else the robot's base frame). Vectors along the task rows have m entries, J is m × n.
#[derive(Debug, Clone)]
pub struct TaskState {
    /// ee position.
    pub x_world: Vector3<f64>,
    /// ee orientation.
    pub rotation: UnitQuaternion<f64>,
    /// ee twist (v, ω) = J₆ q̇, all six rows.
    pub twist: Vector6<f64>,
    /// J̇₆ q̇: the ee's classical linear and its angular acceleration at q̈ = 0, all six rows.
    pub bias: Vector6<f64>,
    /// Along the task rows: the position for a linear row, the rotation vector of `rotation` for
    /// an angular row (a coordinate for the record; orientation errors use
    /// [`Task::pose_error_into`]).
    pub x: DVector<f64>,
    /// ẋ = J q̇.
    pub xd: DVector<f64>,
    /// J: the task rows of the geometric Jacobian.
    pub jacobian: DMatrix<f64>,
    /// J̇ q̇.
    pub jdot_qd: DVector<f64>,
    /// σ_min(J) (0 for an empty task, NaN for a non-finite J); when `sigma_exact` is false, the
    /// task's threshold, a lower bound the update proved σ_min to exceed (see
    /// [`Task::testing_sigma`]): compared with the threshold it decides as the exact value does.
    pub sigma_min: f64,
    /// Whether `sigma_min` is σ_min(J) itself rather than the proven bound.
    pub sigma_exact: bool,
}

impl TaskState {
    fn new(m: usize, n: usize) -> Self {
        Self {
            x_world: Vector3::zeros(),
            rotation: UnitQuaternion::identity(),
            twist: Vector6::zeros(),
            bias: Vector6::zeros(),
            x: DVector::zeros(m),
            xd: DVector::zeros(m),
            jacobian: DMatrix::zeros(m, n),
            jdot_qd: DVector::zeros(m),
            sigma_min: f64::NAN,
            sigma_exact: true,
        }
    }

    /// σ_min(J) itself: `sigma_min` when exact, else computed now (allocating once, for a
    /// message or a setup check rather than a control step).
    pub fn sigma_min_value(&self) -> f64 {
        if self.sigma_exact {
            self.sigma_min
        } else {
            SigmaMin::default().compute(&self.jacobian)
        }
    }

    /// `out` = Jᵀ f (n entries) for a task-row vector f: the joint torque of a task force. The
    /// sums run over the task rows in order, as nalgebra's `J.transpose() * f` does.
    pub fn transpose_mul_into(&self, f: &DVector<f64>, out: &mut DVector<f64>) {
        let j = &self.jacobian;
        for c in 0..j.ncols() {
            let mut sum = 0.0;
            for r in 0..j.nrows() {
                let term = j[(r, c)] * f[r];
                sum = if r == 0 { term } else { term + sum };
            }
            out[c] = sum;
        }
    }
}

/// The ee task of one robot: which twist rows, in which axes, and the singularity threshold its
/// user asked for (module docs, "Singularity thresholds").
#[derive(Debug, Clone)]
pub struct Task {
    model: Arc<Model>,
    /// World pose of the robot's base; None: the task is in the base frame.
    base: Option<(Isometry3<f64>, Rotation3<f64>)>,
    /// Rows of the twist (0-2 linear, 3-5 angular), increasing, in the task's axes.
    rows: Vec<usize>,
    sigma_threshold: f64,
    data: Data,
    /// Geometric Jacobian in the base frame, then (with a base pose) in the task's axes.
    jac_base: DMatrix<f64>,
    jac: DMatrix<f64>,
    sigma: SigmaMin,
    state: TaskState,
    /// What an update computes beyond the pose, the twist and J: σ_min(J) and J̇ q̇ (both by
    /// default; a reader of the tool's motion only skips them).
    with_sigma: bool,
    with_bias: bool,
    /// Whether an update first tests σ_min(J) against the threshold by a Cholesky factor and
    /// computes the value only when the test cannot prove it above ([`Self::testing_sigma`]).
    sigma_by_test: bool,
}

impl Task {
    /// The task of `model`'s ee with the twist rows `base_rows` of its base frame (increasing);
    /// with `base` (the robot's world pose) the task is in world axes, its rows the world axes
    /// the base rows land on. `sigma_threshold`: σ_min below which [`Self::update_checked`]
    /// refuses a state.
    pub fn new(
        model: Arc<Model>,
        base_rows: &[usize],
        base: Option<Isometry3<f64>>,
        sigma_threshold: f64,
    ) -> Result<Self, TaskError> {
        if base_rows.windows(2).any(|w| w[0] >= w[1]) || base_rows.iter().any(|&r| r > 5) {
            return Err(TaskError::InvalidRows {
                robot: model.name.clone(),
                rows: base_rows.to_vec(),
            });
        }
        let base = base.map(|b| (b, b.rotation.to_rotation_matrix()));
        let rows = match &base {
            None => base_rows.to_vec(),
            Some((_, r)) => world_rows(base_rows, r).ok_or_else(|| TaskError::TiltedPlane {
                robot: model.name.clone(),
            })?,
        };
        let (m, n) = (rows.len(), model.dof());
        Ok(Self {
            data: Data::new(&model),
            jac_base: DMatrix::zeros(6, n),
            jac: DMatrix::zeros(6, n),
            sigma: SigmaMin::new(m, n),
            state: TaskState::new(m, n),
            model,
            base,
            rows,
            sigma_threshold,
            with_sigma: true,
            with_bias: true,
            sigma_by_test: false,
        })
    }

    /// The same task computing only what its user reads: without `sigma`, σ_min is NaN and
    /// [`Self::update_checked`] refuses every state; without `bias`, J̇ q̇ is zero.
    pub fn computing(mut self, sigma: bool, bias: bool) -> Self {
        self.with_sigma = sigma;
        self.with_bias = bias;
        self
    }

    /// The same task deciding the singularity threshold by a Cholesky factor of J Jᵀ − σ² I
    /// (positive definite exactly when σ_min(J) > σ), with the one-sided Jacobi value of σ_min
    /// only when that test cannot prove σ_min above the threshold: a user that only compares
    /// σ_min with the threshold, or reads its value below it (a message, a damping factor),
    /// gets the same answers for a fraction of the cost. Above the threshold the state's
    /// `sigma_min` is then the threshold itself, `sigma_exact` false; [`Self::sigma_min_exact`]
    /// computes the value on demand.
    pub fn testing_sigma(mut self) -> Self {
        self.sigma_by_test = true;
        self
    }

    /// σ_min(J) of the last update's J, computed now if the update only proved it above the
    /// threshold (the state then holds the value); NaN if the task does not compute σ_min.
    pub fn sigma_min_exact(&mut self) -> f64 {
        let s = &mut self.state;
        if self.with_sigma && !s.sigma_exact {
            s.sigma_min = self.sigma.compute(&s.jacobian);
            s.sigma_exact = true;
        }
        s.sigma_min
    }

    /// The task with the twist rows `world_rows` of the WORLD axes (increasing), for a robot at
    /// world pose `base`: rows a scene writes, taken from the full world twist whatever the base
    /// rotation.
    pub fn in_world(
        model: Arc<Model>,
        world_rows: &[usize],
        base: Isometry3<f64>,
        sigma_threshold: f64,
    ) -> Result<Self, TaskError> {
        let mut task = Self::new(model, world_rows, None, sigma_threshold)?;
        task.base = Some((base, base.rotation.to_rotation_matrix()));
        Ok(task)
    }

    /// The ee position along the axes it can move in ([`position_task_rows`]).
    pub fn position(
        model: Arc<Model>,
        base: Option<Isometry3<f64>>,
        sigma_threshold: f64,
    ) -> Result<Self, TaskError> {
        let rows = position_task_rows(&model);
        Self::new(model, &rows, base, sigma_threshold)
    }

    /// The ee pose: position and orientation, six rows.
    pub fn pose(
        model: Arc<Model>,
        base: Option<Isometry3<f64>>,
        sigma_threshold: f64,
    ) -> Result<Self, TaskError> {
        Self::new(model, &POSE_ROWS, base, sigma_threshold)
    }

    /// The kinematic model the task is evaluated on.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Rows of the twist in the task's axes (0-2: x, y, z linear; 3-5: angular), increasing.
    pub fn rows(&self) -> &[usize] {
        &self.rows
    }

    /// m, the number of task rows.
    pub fn dim(&self) -> usize {
        self.rows.len()
    }

    /// As many task rows as joints (what J⁻¹ needs).
    pub fn is_square(&self) -> bool {
        self.rows.len() == self.model.dof()
    }

    /// Only linear rows.
    pub fn is_position(&self) -> bool {
        self.rows.iter().all(|&r| r < 3)
    }

    /// The σ_min(J) below which [`Task::update_checked`] reports [`Singular`].
    pub fn sigma_threshold(&self) -> f64 {
        self.sigma_threshold
    }

    /// The same task with another singularity threshold.
    pub fn with_sigma_threshold(mut self, threshold: f64) -> Self {
        self.sigma_threshold = threshold;
        self
    }

    /// The state the last update wrote.
    pub fn state(&self) -> &TaskState {
        &self.state
    }

    /// Writes the task's kinematics at (q, q̇) into the state ([`Self::state`]); no allocation.
    pub fn update(&mut self, q: &[f64], qd: &[f64]) -> &TaskState {
        let model = &*self.model;
        let n = model.dof();
        forward_kinematics(model, &mut self.data, q);
        frame_jacobian_at(model, &self.data, model.ee_frame, &mut self.jac_base);
        let local = frame_pose(model, &self.data, model.ee_frame);
        let bias_base = if self.with_bias {
            frame_jacobian_dot_times_qd_at(model, &self.data, qd, model.ee_frame)
        } else {
            Vector6::zeros()
        };
        let s = &mut self.state;
        match &self.base {
            None => {
                s.x_world = local.translation.vector;
                s.rotation = local.rotation;
                self.jac.copy_from(&self.jac_base);
                s.bias = bias_base;
            }
            Some((pose, r)) => {
                s.x_world = (pose * Point3::from(local.translation.vector)).coords;
                s.rotation = pose.rotation * local.rotation;
                for c in 0..n {
                    for group in [0, 3] {
                        let col = r * self.jac_base.fixed_view::<3, 1>(group, c);
                        self.jac.fixed_view_mut::<3, 1>(group, c).copy_from(&col);
                    }
                }
                for group in [0, 3] {
                    let v = r * bias_base.fixed_rows::<3>(group);
                    s.bias.fixed_rows_mut::<3>(group).copy_from(&v);
                }
            }
        }
        // v = Σ J₆[:, c] q̇_c, summed over the joints in order (as nalgebra's J * q̇).
        s.twist = Vector6::zeros();
        for (c, &rate) in qd.iter().enumerate().take(n) {
            let term = self.jac.fixed_view::<6, 1>(0, c) * rate;
            s.twist = if c == 0 { term } else { term + s.twist };
        }
        let rotvec = if self.rows.iter().any(|&r| r >= 3) {
            s.rotation.scaled_axis()
        } else {
            Vector3::zeros()
        };
        for (i, &r) in self.rows.iter().enumerate() {
            s.x[i] = if r < 3 { s.x_world[r] } else { rotvec[r - 3] };
            s.xd[i] = s.twist[r];
            s.jdot_qd[i] = s.bias[r];
            for c in 0..n {
                s.jacobian[(i, c)] = self.jac[(r, c)];
            }
        }
        let proven = self.with_sigma
            && self.sigma_by_test
            && SigmaMin::exceeds(&s.jacobian, self.sigma_threshold);
        s.sigma_exact = !proven;
        s.sigma_min = if proven {
            self.sigma_threshold
        } else if self.with_sigma {
            self.sigma.compute(&s.jacobian)
        } else {
            f64::NAN
        };
        &self.state
    }

    /// [`Self::update`], refusing a state with σ_min(J) below the threshold (or NaN).
    pub fn update_checked(&mut self, q: &[f64], qd: &[f64]) -> Result<&TaskState, Singular> {
        let threshold = self.sigma_threshold;
        let state = self.update(q, qd);
        if state.sigma_min.is_nan() || state.sigma_min < threshold {
            return Err(Singular {
                sigma_min: state.sigma_min,
                threshold,
            });
        }
        Ok(state)
    }

    /// `out[i] = v[rows[i]]`: the task rows of a 6-D vector in the task's axes.
    pub fn select_into(&self, v: &Vector6<f64>, out: &mut DVector<f64>) {
        for (i, &r) in self.rows.iter().enumerate() {
            out[i] = v[r];
        }
    }

    /// The task rows of a 3-D linear vector (a position, a force): its component on each
    /// linear row, 0 on an angular row.
    pub fn select_linear_into(&self, v: &Vector3<f64>, out: &mut DVector<f64>) {
        for (i, &r) in self.rows.iter().enumerate() {
            out[i] = if r < 3 { v[r] } else { 0.0 };
        }
    }

    /// The pose error of the last state towards (p_d, R_d) along the task rows: p_d − p for a
    /// linear row, the rotation vector log(R_d Rᵀ) (task axes, the axis-angle turning R into R_d)
    /// for an angular row. It is what a task-space spring pulls along: for small errors
    /// d/dt log(R_d Rᵀ) = −ω, matching J's angular rows.
    pub fn pose_error_into(
        &self,
        p_d: &Vector3<f64>,
        r_d: &UnitQuaternion<f64>,
        out: &mut DVector<f64>,
    ) {
        let s = &self.state;
        let e_rot = if self.is_position() {
            Vector3::zeros()
        } else {
            super::orientation::rotation_error(r_d, &s.rotation)
        };
        for (i, &r) in self.rows.iter().enumerate() {
            out[i] = if r < 3 {
                p_d[r] - s.x_world[r]
            } else {
                e_rot[r - 3]
            };
        }
    }
}

/// det J of the ee position task at `q` in the base frame (x, z for planar2), None unless that
/// task Jacobian is square: the numerical check of the closed-form singular sets.
pub fn det_jv(model: &Arc<Model>, q: &[f64]) -> Option<f64> {
    let mut task = Task::position(model.clone(), None, 0.0).ok()?;
    if !task.is_square() {
        return None;
    }
    let rest = vec![0.0; model.dof()];
    Some(task.update(q, &rest).jacobian.determinant())
}
