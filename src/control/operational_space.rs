//! Operational-space motion control of the ee (seed 001, assignments 9 and 10), and the pieces
//! the interaction laws (src/control/interaction.rs) share with it.
//!
//! The task is in WORLD axes: by default the ee position ((x, y, z) for the 3-DoF robots, the two
//! world axes of the motion plane for planar2), or the 6-D pose or chosen twist rows
//! (`controller.task`, [`TaskChoice`]). With the base at world pose (p_b, R_b), the ee is at
//! x = p_b + R_b p(q) and ẋ = J q̇ with J = S R_b J(q) (S the task's world rows). An angular row's
//! error is the rotation vector log(R_d Rᵀ) ([`EeTask::error_into`]). Gains are diagonal, one
//! value per task row.
//!
//! - [`OsPdGravity`] (`os_pd_gravity`, and `compliance` against an environment):
//!   τ = g̃(q) + Jᵀ (K_P x̃ − K_D J q̇) (+ N τ₀ with a null-space posture).
//! - [`OsInverseDynamics`] (`os_inverse_dynamics`): τ = M̃(q) y + ñ(q, q̇),
//!   y = J⁻¹ (ẍ_d + K_D (ẋ_d − ẋ) + K_P x̃ − J̇ q̇), ñ = C̃ q̇ + g̃ + F̃_v q̇; on a task with fewer
//!   rows than joints the same acceleration through Khatib's Λ ([`ResolvedTorque`]).
//!
//! Below the singularity threshold (σ_min(J) < `sigma_min`, default [`SINGULAR_SIGMA_MIN`]) a
//! law stops the run with [`ControlError::Singular`] under the `stop` policy, or keeps acting with
//! damped least squares under `damp` (docs/interaction_control.md).
//!
//! The task kinematics (x, J, J̇ q̇, σ_min) come from the task layer ([`crate::task`]); every law
//! writes its per-step vectors into buffers sized at construction, so a step allocates nothing.

use super::nullspace::{NullSpace, NullSpacePosture};
use super::task_config::{SingularityConfig, SingularityPolicy, TaskChoice};
use super::task_law::TaskLaw;
use super::{ControlError, ControlInput, Controller};
use crate::dynamics::projection::TaskProjection;
use crate::dynamics::Dynamics;
use crate::multibody::Model;
use crate::reference::RefSample;
use crate::task::orientation::rotation_error;
use crate::task::{position_task_rows, SquareSolver, Task, TaskState, POSE_ROWS};
use nalgebra::{DMatrix, DVector, Isometry3, UnitQuaternion, Vector3};
use std::sync::Arc;

/// The laws' singularity threshold on σ_min(J), m/rad or m/m: defined, with its reasons and
/// beside the other users' thresholds, in [`crate::task`].
pub use crate::task::SIGMA_MIN_LAWS as SINGULAR_SIGMA_MIN;

/// Why the ee task cannot be set up for a robot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TaskError {
    /// The task has more rows than the robot has joints.
    #[error("robot '{robot}': the ee {what} task has {task} rows but the robot has {dof} joints; the operational-space laws need at least as many joints as task rows (a position task, or fewer rows, for this arm)")]
    NotSquare {
        /// Name of the robot.
        robot: String,
        /// `position` or `pose`.
        what: &'static str,
        /// Number of task rows.
        task: usize,
        /// Number of joints.
        dof: usize,
    },
    /// The task could not be set up.
    #[error(transparent)]
    Task(#[from] crate::task::TaskError),
}

/// The ee task of one robot placed at `base` in the world, as the laws use it: a [`Task`] in
/// world axes with at most as many rows as joints (square: the J⁻¹ path; fewer rows:
/// Khatib's redundant path), the orientation the angular rows hold, the singularity threshold
/// and policy.
#[derive(Debug, Clone)]
pub struct EeTask {
    task: Task,
    /// The orientation the angular rows hold without a reference orientation path (world):
    /// `controller.orientation`, or the tool's at q0.
    orientation: UnitQuaternion<f64>,
    /// R_d of the present step: the reference's orientation sample where it has one
    /// ([`Self::follow`]), else `orientation`.
    target: UnitQuaternion<f64>,
    policy: SingularityPolicy,
}

impl EeTask {
    /// The ee position task of `model` (the controller's kinematic model) with its root at
    /// `base`, the laws' default threshold and the `stop` policy.
    pub fn new(model: Arc<Model>, base: Isometry3<f64>) -> Result<Self, TaskError> {
        Self::with_choice(
            model,
            base,
            &TaskChoice::Position,
            &SingularityConfig::default(),
        )
    }

    /// The task `choice` asks for; the orientation target starts as the identity
    /// ([`Self::with_orientation`] sets it).
    pub fn with_choice(
        model: Arc<Model>,
        base: Isometry3<f64>,
        choice: &TaskChoice,
        singularity: &SingularityConfig,
    ) -> Result<Self, TaskError> {
        let n = model.dof();
        let (base_rows, what) = match choice {
            TaskChoice::Position => (position_task_rows(&model), "position"),
            TaskChoice::Pose => (POSE_ROWS.to_vec(), "pose"),
            TaskChoice::Rows(r) => (r.clone(), "axis-selection"),
        };
        if base_rows.len() > n {
            return Err(TaskError::NotSquare {
                robot: model.name.clone(),
                what,
                task: base_rows.len(),
                dof: n,
            });
        }
        // Rows written by the scene are world rows: select them from the full twist in world
        // axes. The position task's rows are the base frame's and land on world axes.
        let task = match choice {
            TaskChoice::Rows(rows) => Task::in_world(model, rows, base, singularity.sigma_min)?,
            _ => Task::new(model, &base_rows, Some(base), singularity.sigma_min)?,
        };
        // The laws only compare σ_min with the threshold, or read it below (a message, the
        // damping): the Cholesky test spares the Jacobi sweeps at every step above it.
        let task = task.testing_sigma();
        Ok(Self {
            task,
            orientation: UnitQuaternion::identity(),
            target: UnitQuaternion::identity(),
            policy: singularity.policy,
        })
    }

    /// The same task holding orientation `r_d` (world) on its angular rows.
    pub fn with_orientation(mut self, r_d: UnitQuaternion<f64>) -> Self {
        self.orientation = r_d;
        self.target = r_d;
        self
    }

    /// The orientation held without a reference orientation path.
    pub fn orientation(&self) -> &UnitQuaternion<f64> {
        &self.orientation
    }

    /// R_d of the present step (see [`Self::follow`]).
    pub fn target_orientation(&self) -> &UnitQuaternion<f64> {
        &self.target
    }

    /// Takes R_d of this step from the reference: its orientation sample (a reference with
    /// `reference.orientation`(`s`)), else the fixed orientation.
    pub fn follow(&mut self, reference: &RefSample) {
        self.target = reference
            .orientation
            .map_or(self.orientation, |o| o.rotation);
    }

    /// World rows of the task (0-2: x, y, z linear; 3-5: angular), increasing.
    pub fn rows(&self) -> &[usize] {
        self.task.rows()
    }

    /// m, the number of task rows.
    pub fn dim(&self) -> usize {
        self.task.dim()
    }

    /// The kinematic model the task is evaluated on.
    pub fn model(&self) -> &Arc<Model> {
        self.task.model()
    }

    /// As many rows as joints: the J⁻¹ path.
    pub fn is_square(&self) -> bool {
        self.task.is_square()
    }

    /// Only linear rows (a position task).
    pub fn is_position(&self) -> bool {
        self.task.is_position()
    }

    /// The σ_min(J) threshold of the singularity policy, m/rad.
    pub fn sigma_threshold(&self) -> f64 {
        self.task.sigma_threshold()
    }

    /// What the law does below the threshold.
    pub fn policy(&self) -> SingularityPolicy {
        self.policy
    }

    /// "position" or "pose", for messages.
    pub fn what(&self) -> &'static str {
        if self.is_position() {
            "position"
        } else {
            "pose"
        }
    }

    /// The task components of a world vector (allocates: for set-up, not for the loop);
    /// angular rows get 0.
    pub fn select(&self, v: &Vector3<f64>) -> DVector<f64> {
        let mut out = DVector::zeros(self.dim());
        self.task.select_linear_into(v, &mut out);
        out
    }

    /// The task components of a world vector, into `out` (0 on angular rows).
    pub fn select_into(&self, v: &Vector3<f64>, out: &mut DVector<f64>) {
        self.task.select_linear_into(v, out);
    }

    /// A reference vector (3 world components, or already one per task axis) along the task
    /// axes, into `out`.
    pub fn reference_into(
        &self,
        v: &DVector<f64>,
        out: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        match v.len() {
            3 => self.select_into(&Vector3::new(v[0], v[1], v[2]), out),
            m if m == self.dim() => out.copy_from(v),
            m => {
                return Err(ControlError::TaskReferenceSize {
                    got: m,
                    task: self.dim(),
                    axes: self.rows().to_vec(),
                })
            }
        }
        Ok(())
    }

    /// The desired position, velocity and acceleration along the task axes, from the reference,
    /// and R_d of this step ([`Self::follow`]). Angular rows: position 0 (the error is measured
    /// from R_d itself), and ω_d, α_d of the reference's orientation path (0 without one).
    pub fn desired_into(
        &mut self,
        input: &ControlInput,
        out: &mut Desired,
    ) -> Result<(), ControlError> {
        let r = input.reference;
        self.follow(r);
        self.reference_into(&r.pos, &mut out.pos)?;
        self.reference_into(&r.vel, &mut out.vel)?;
        self.reference_into(&r.acc, &mut out.acc)?;
        if let Some(o) = &r.orientation {
            for (i, &row) in self.task.rows().iter().enumerate() {
                if row >= 3 {
                    out.vel[i] = o.angular_velocity[row - 3];
                    out.acc[i] = o.angular_acceleration[row - 3];
                }
            }
        }
        Ok(())
    }

    /// log(R_d Rᵀ) at the last state (world axes), 0 for a task without angular rows.
    fn angular_error(&self) -> Vector3<f64> {
        if self.is_position() {
            Vector3::zeros()
        } else {
            rotation_error(self.target_orientation(), &self.task.state().rotation)
        }
    }

    /// The task error towards `target` at the last state, into `out`: target − x on a linear
    /// row; on an angular row target + log(R_d Rᵀ), `target` being a small rotation vector
    /// offset of the goal from R_d (0 for R_d itself; first order, docs/interaction_control.md).
    pub fn error_into(&self, target: &DVector<f64>, out: &mut DVector<f64>) {
        let s = self.task.state();
        let e_rot = self.angular_error();
        for (i, &r) in self.task.rows().iter().enumerate() {
            out[i] = if r < 3 {
                target[i] - s.x[i]
            } else {
                target[i] + e_rot[r - 3]
            };
        }
    }

    /// The present ee in the coordinates of [`Self::error_into`]: x on a linear row, the
    /// orientation's offset from R_d (−log(R_d Rᵀ)) on an angular row.
    pub fn coordinates_into(&self, out: &mut DVector<f64>) {
        let s = self.task.state();
        let e_rot = self.angular_error();
        for (i, &r) in self.task.rows().iter().enumerate() {
            out[i] = if r < 3 { s.x[i] } else { -e_rot[r - 3] };
        }
    }

    /// x, ẋ, J, J̇ q̇ at (q, q̇), with σ_min(J); no singularity check (see [`Self::checked`]).
    pub fn eval(&mut self, q: &[f64], qd: &[f64]) -> &TaskState {
        self.task.update(q, qd)
    }

    /// The state the last [`Self::eval`] or [`Self::checked`] wrote.
    pub fn state(&self) -> &TaskState {
        self.task.state()
    }

    /// ε² − σ_min² below the threshold ε under the `damp` policy, else 0: the damped least
    /// squares factor of the last state ([`ResolvedTorque`] scales it to the task's metric).
    pub fn damping_factor(&self) -> f64 {
        let (eps, sigma) = (self.sigma_threshold(), self.state().sigma_min);
        match self.policy {
            SingularityPolicy::Damp if sigma < eps => eps * eps - sigma * sigma,
            _ => 0.0,
        }
    }

    /// [`Self::eval`], refusing a (near) singular J with [`ControlError::Singular`] under the
    /// `stop` policy (a non-finite J under either); the state is then in [`Self::state`].
    pub fn checked(
        &mut self,
        law: &str,
        t: f64,
        q: &[f64],
        qd: &[f64],
    ) -> Result<(), ControlError> {
        let threshold = self.sigma_threshold();
        let what = self.what();
        let result = match self.policy {
            SingularityPolicy::Stop => self.task.update_checked(q, qd).map(|_| ()),
            SingularityPolicy::Damp => {
                let sigma = self.task.update(q, qd).sigma_min;
                if sigma.is_nan() {
                    Err(crate::task::Singular {
                        sigma_min: sigma,
                        threshold,
                    })
                } else {
                    Ok(())
                }
            }
        };
        result.map_err(|e| ControlError::Singular {
            t,
            sigma_min: e.sigma_min,
            what: format!(
                "{law} stops: the ee {what} Jacobian is below the threshold {threshold} m/rad at q = {q:?}"
            ),
        })
    }
}

/// x_d, ẋ_d, ẍ_d along the task axes: a law's buffer for the reference.
#[derive(Debug, Clone)]
pub struct Desired {
    /// x_d per task row: m for linear rows, 0 for angular rows (their error is measured from R_d).
    pub pos: DVector<f64>,
    /// ẋ_d per task row: m/s for linear rows, ω_d (rad/s, world axes) for angular rows.
    pub vel: DVector<f64>,
    /// ẍ_d per task row: m/s² for linear rows, α_d (rad/s², world axes) for angular rows.
    pub acc: DVector<f64>,
}

impl Desired {
    /// Zeroed buffers for a task of `m` rows.
    pub fn new(m: usize) -> Self {
        Self {
            pos: DVector::zeros(m),
            vel: DVector::zeros(m),
            acc: DVector::zeros(m),
        }
    }
}

/// τ = M̃ y + ñ with y = J⁻¹ (a − J̇ q̇): the joint torque that gives the ee the task acceleration
/// `a` under the internal model (the inverse-dynamics realisation every law but the PD shares),
/// with its buffers. A square task above its singularity threshold takes exactly that J⁻¹ path
/// (the seeds' numbers); a task with fewer rows than joints, or one damped near a singularity,
/// takes Khatib's: τ = Jᵀ Λ (a − J̇ q̇) + ñ + N τ₀, which gives the same task acceleration
/// (J M⁻¹ Jᵀ Λ = I) and leaves the self-motion to the null-space posture τ₀ (or to nothing).
#[derive(Debug, Clone)]
pub struct ResolvedTorque {
    solver: SquareSolver,
    y: DVector<f64>,
    out: DVector<f64>,
    jt_f: DVector<f64>,
    projection: TaskProjection,
    mass: DMatrix<f64>,
    force: DVector<f64>,
    bias: DVector<f64>,
    zeros: Vec<f64>,
    posture: Option<NullSpacePosture>,
}

impl ResolvedTorque {
    /// For a task of `m` rows on `n` joints.
    pub fn new(m: usize, n: usize) -> Self {
        Self {
            solver: SquareSolver::new(m),
            y: DVector::zeros(m),
            out: DVector::zeros(n),
            jt_f: DVector::zeros(n),
            projection: TaskProjection::new(m, n),
            mass: DMatrix::zeros(n, n),
            force: DVector::zeros(m),
            bias: DVector::zeros(n),
            zeros: vec![0.0; n],
            posture: None,
        }
    }

    /// For `task`.
    pub fn for_task(task: &EeTask) -> Self {
        Self::new(task.dim(), task.model().dof())
    }

    /// With a joint posture run in the task's null space.
    pub fn with_posture(mut self, posture: Option<NullSpacePosture>) -> Self {
        self.posture = posture;
        self
    }

    /// The null-space posture task, if any.
    pub fn posture(&self) -> Option<&NullSpacePosture> {
        self.posture.as_ref()
    }

    /// Λ̃ = (J M̃⁻¹ Jᵀ)⁻¹, the task inertia of the internal model at `q` and the task's current
    /// Jacobian, in the buffers of the damped path; `None` where it cannot be formed.
    pub fn task_inertia(
        &mut self,
        dynamics: &mut dyn Dynamics,
        task: &EeTask,
        q: &[f64],
    ) -> Option<&DMatrix<f64>> {
        dynamics.mass_matrix(q, &mut self.mass);
        self.projection
            .update(&self.mass, &task.state().jacobian, 0.0)
            .ok()?;
        Some(&self.projection.lambda)
    }

    /// Writes τ into `tau`. `compensate`: a task force, on the robot, to cancel (τ −= Jᵀ f), or
    /// None.
    pub fn compute(
        &mut self,
        dynamics: &mut dyn Dynamics,
        task: &EeTask,
        input: &ControlInput,
        a: &DVector<f64>,
        compensate: Option<&DVector<f64>>,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        let (q, qd, t) = (&input.sensors.q, &input.sensors.qd, input.t);
        let state = task.state();
        let damping = task.damping_factor();
        self.y.copy_from(a);
        self.y -= &state.jdot_qd;
        if task.is_square() && damping == 0.0 {
            self.solver.factor(&state.jacobian);
            if !self.solver.solve_in_place(&mut self.y) {
                return Err(ControlError::Singular {
                    t,
                    sigma_min: state.sigma_min_value(),
                    what: "the ee position Jacobian cannot be inverted".into(),
                });
            }
            self.out.fill(0.0);
            dynamics.inverse_dynamics(q, qd, self.y.as_slice(), &mut self.out);
        } else {
            dynamics.mass_matrix(q, &mut self.mass);
            // DLS damping in the metric of J M⁻¹ Jᵀ ≈ J Jᵀ / m̄, m̄ = tr(M)/n.
            let n = self.mass.nrows();
            let delta = damping * n as f64 / self.mass.trace();
            if let Err(e) = self.projection.update(&self.mass, &state.jacobian, delta) {
                return Err(ControlError::Singular {
                    t,
                    sigma_min: state.sigma_min_value(),
                    what: format!("the operational-space inertia cannot be formed: {e}"),
                });
            }
            self.projection.lambda.mul_to(&self.y, &mut self.force);
            state.transpose_mul_into(&self.force, &mut self.out);
            self.bias.fill(0.0);
            dynamics.inverse_dynamics(q, qd, &self.zeros, &mut self.bias);
            self.out += &self.bias;
            if let Some(p) = self.posture.as_mut() {
                p.add_into(&self.projection.null, t, q, qd, &mut self.out);
            }
        }
        if let Some(f) = compensate {
            state.transpose_mul_into(f, &mut self.jt_f);
            self.out -= &self.jt_f;
        }
        tau.copy_from_slice(self.out.as_slice());
        Ok(())
    }
}

/// Facts every operational-space law's summary gains when its task is not the square position task
/// (so the seed scenes' summaries are unchanged): the task rows' kind, R_d, the policy and the
/// posture.
pub(super) fn task_info(
    map: &mut serde_json::Map<String, serde_json::Value>,
    task: &EeTask,
    posture: Option<&NullSpacePosture>,
) {
    if task.is_position() && task.is_square() && posture.is_none() {
        return;
    }
    map.insert("task".into(), task.what().into());
    if !task.is_position() {
        let q = crate::task::orientation::to_wxyz(task.orientation());
        map.insert("orientation_wxyz".into(), q.to_vec().into());
    }
    map.insert("sigma_min_threshold".into(), task.sigma_threshold().into());
    let policy = match task.policy() {
        SingularityPolicy::Stop => "stop",
        SingularityPolicy::Damp => "damp",
    };
    map.insert("singularity_policy".into(), policy.into());
    if let Some(p) = posture {
        p.info(map);
    }
}

/// ½ Σ kᵢ eᵢ²: the energy of a diagonal spring of stiffness `k` stretched by `e`, J.
pub fn spring_energy(k: &DVector<f64>, e: &DVector<f64>) -> f64 {
    k.iter().zip(e.iter()).map(|(k, e)| 0.5 * k * e * e).sum()
}

pub(super) fn gains_info(
    map: &mut serde_json::Map<String, serde_json::Value>,
    key: &str,
    v: &DVector<f64>,
) {
    map.insert(key.into(), serde_json::Value::from(v.as_slice().to_vec()));
}

/// `os_pd_gravity` / `compliance`: τ = g̃(q) + Jᵀ (K_P x̃ − K_D J q̇) (+ N τ₀ on a redundant arm
/// with a posture task).
pub struct OsPdGravity {
    name: &'static str,
    task: EeTask,
    /// None: no gravity compensation (`controller.gravity = "none"`).
    dynamics: Option<Box<dyn Dynamics>>,
    kp: DVector<f64>,
    kd: DVector<f64>,
    nullspace: Option<NullSpace>,
    g: DVector<f64>,
    x_d: DVector<f64>,
    error: DVector<f64>,
    force: DVector<f64>,
    out: DVector<f64>,
}

impl OsPdGravity {
    /// `name` is the scene kind ("os_pd_gravity" or "compliance"); gains per task axis.
    pub fn new(
        name: &'static str,
        task: EeTask,
        dynamics: Option<Box<dyn Dynamics>>,
        kp: DVector<f64>,
        kd: DVector<f64>,
    ) -> Self {
        let (m, n) = (task.dim(), task.model().dof());
        Self {
            name,
            task,
            dynamics,
            kp,
            kd,
            nullspace: None,
            g: DVector::zeros(n),
            x_d: DVector::zeros(m),
            error: DVector::zeros(m),
            force: DVector::zeros(m),
            out: DVector::zeros(n),
        }
    }

    /// With a joint posture run in the task's null space.
    pub fn with_nullspace(mut self, nullspace: Option<NullSpace>) -> Self {
        self.nullspace = nullspace;
        self
    }
}

impl Controller for OsPdGravity {
    fn name(&self) -> &'static str {
        self.name
    }

    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        let s = input.sensors;
        self.task.checked(self.name, input.t, s.q, s.qd)?;
        self.task.follow(input.reference);
        let state = self.task.state();
        self.task
            .reference_into(&input.reference.pos, &mut self.x_d)?;
        self.task.error_into(&self.x_d, &mut self.error);
        for i in 0..self.force.len() {
            self.force[i] = self.kp[i] * self.error[i] - self.kd[i] * state.xd[i];
        }
        state.transpose_mul_into(&self.force, &mut self.out);
        if let Some(d) = self.dynamics.as_deref_mut() {
            d.gravity(s.q, &mut self.g);
            self.out += &self.g;
        }
        if let Some(ns) = self.nullspace.as_mut() {
            let damping = self.task.damping_factor();
            ns.add_into(&state.jacobian, damping, input.t, s.q, s.qd, &mut self.out)
                .map_err(|e| ControlError::Singular {
                    t: input.t,
                    sigma_min: state.sigma_min_value(),
                    what: format!("{} stops: {e}", self.name),
                })?;
        }
        tau.copy_from_slice(self.out.as_slice());
        Ok(())
    }

    fn port_gravity(&mut self, _q: &[f64], gravity: &mut DVector<f64>) -> bool {
        // Zero without gravity compensation: `g` is then never written.
        gravity.copy_from(&self.g);
        true
    }

    /// The task spring ½ Σ K_P x̃² (the null-space posture's spring is not counted).
    fn stored_energy(&mut self, _q: &[f64]) -> Option<f64> {
        Some(spring_energy(&self.kp, &self.error))
    }

    fn info(&self) -> serde_json::Map<String, serde_json::Value> {
        let mut m = serde_json::Map::new();
        m.insert(
            "law".into(),
            "tau = g(q) + J^T (K_P (x_d - x) - K_D J qd)".into(),
        );
        m.insert(
            "task_axes".into(),
            serde_json::Value::from(self.task.rows().to_vec()),
        );
        gains_info(&mut m, "kp", &self.kp);
        gains_info(&mut m, "kd", &self.kd);
        m.insert(
            "gravity_compensation".into(),
            self.dynamics.is_some().into(),
        );
        task_info(
            &mut m,
            &self.task,
            self.nullspace.as_ref().map(|n| &n.posture),
        );
        m
    }
}

/// `os_inverse_dynamics`: τ = M̃ y + ñ, y = J⁻¹ (ẍ_d + K_D (ẋ_d − ẋ) + K_P x̃ − J̇ q̇).
pub struct OsInverseDynamics {
    law: TaskLaw,
    kp: DVector<f64>,
    kd: DVector<f64>,
}

impl OsInverseDynamics {
    /// On the skeleton `law`, with K_P, K_D per task axis.
    pub fn new(law: TaskLaw, kp: DVector<f64>, kd: DVector<f64>) -> Self {
        Self { law, kp, kd }
    }
}

impl Controller for OsInverseDynamics {
    fn name(&self) -> &'static str {
        "os_inverse_dynamics"
    }

    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        self.law.start(self.name(), input)?;
        let TaskLaw {
            task,
            desired: d,
            error,
            a,
            ..
        } = &mut self.law;
        let state = task.state();
        task.error_into(&d.pos, error);
        for i in 0..a.len() {
            a[i] = d.acc[i] + self.kd[i] * (d.vel[i] - state.xd[i]) + self.kp[i] * error[i];
        }
        self.law.resolve(input, false, tau)
    }

    fn info(&self) -> serde_json::Map<String, serde_json::Value> {
        self.law.info(
            "tau = M y + n, y = J^-1 (xdd_d + K_D (xd_d - xd) + K_P (x_d - x) - Jdot qd)",
            &[("kp", &self.kp), ("kd", &self.kd)],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_support::{robot, sensors};
    use crate::dynamics::opspace::OperationalSpace;
    use crate::dynamics::GenericDynamics;

    use crate::reference::RefSample;

    #[test]
    fn task_axes_and_world_jacobian() {
        let scara = robot("scara3");
        let base = Isometry3::translation(0.1, -0.2, 0.05);
        let mut task = EeTask::new(scara.clone(), base).unwrap();
        assert_eq!(task.rows(), &[0, 1, 2]);
        let (q, qd) = ([0.3, 1.1, 0.2], [0.4, -0.7, 0.1]);
        let s = task.eval(&q, &qd).clone();
        let mut data = crate::multibody::Data::new(&scara);
        let p = crate::kinematics::ee_position(&scara, &mut data, &q);
        // Same FK, shifted by the base: rounding only.
        assert!((s.x_world - (p + Vector3::new(0.1, -0.2, 0.05))).norm() < 1e-15);
        // J q̇ against a central difference of x along q̇ (h = 1e-6: error ~h² plus 1e-10 rounding).
        let h = 1e-6;
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
        let xp = task.eval(&qp, &qd).x.clone();
        let fd = (xp - &task.eval(&qm, &qd).x) / (2.0 * h);
        assert!((&fd - &s.xd).norm() < 1e-8, "{fd} vs {}", s.xd);

        let planar = robot("planar2");
        let task = EeTask::new(planar.clone(), Isometry3::identity()).unwrap();
        assert_eq!(task.rows(), &[0, 2]);
        // Tilting planar2's plane out of the world axes is refused.
        let tilted = Isometry3::rotation(Vector3::new(0.0, 0.0, 0.3));
        assert!(matches!(
            EeTask::new(planar, tilted),
            Err(TaskError::Task(crate::task::TaskError::TiltedPlane { .. }))
        ));
        assert!(matches!(
            EeTask::new(robot("pendulum1"), Isometry3::identity()),
            Err(TaskError::NotSquare { .. })
        ));
    }

    #[test]
    fn pd_gravity_at_target_and_rest_is_pure_gravity() {
        let m = robot("scara3");
        let task = EeTask::new(m.clone(), Isometry3::identity()).unwrap();
        let dynamics = Box::new(GenericDynamics::new(m.clone()));
        let kp = DVector::from_vec(vec![100.0, 200.0, 300.0]);
        let kd = DVector::from_vec(vec![10.0, 20.0, 30.0]);
        let mut c = OsPdGravity::new("os_pd_gravity", task, Some(dynamics), kp, kd);
        let q = [0.2, 1.0, 0.3];
        let mut probe = EeTask::new(m.clone(), Isometry3::identity()).unwrap();
        let x = probe.eval(&q, &[0.0; 3]).x.clone();
        let reference = RefSample::at_rest(&x);
        let s = sensors(&q, &[0.0; 3]);
        let mut tau = [0.0; 3];
        let input = ControlInput {
            t: 0.0,
            dt: 1e-3,
            sensors: &s,
            reference: &reference,
            model: None,
        };
        c.compute(&input, &mut tau).unwrap();
        // At the target and at rest only g̃ remains: scara3's g = (0, 0, −m3 g) = −0.981 N.
        assert!(tau[0].abs() < 1e-12 && tau[1].abs() < 1e-12, "{tau:?}");
        assert!((tau[2] + 0.981).abs() < 1e-12, "{tau:?}");

        // 1 cm below the target in z: the quill (−z axis) is pushed up by K_P,z · 0.01 = 3 N.
        let mut above = x.clone();
        above[2] += 0.01;
        let reference = RefSample::at_rest(&above);
        let input = ControlInput {
            t: 0.0,
            dt: 1e-3,
            sensors: &s,
            reference: &reference,
            model: None,
        };
        c.compute(&input, &mut tau).unwrap();
        assert!((tau[2] - (-0.981 - 3.0)).abs() < 1e-9, "{tau:?}");
    }

    #[test]
    fn inverse_dynamics_equals_the_operational_space_model() {
        // τ = M y + n with y = J⁻¹(a − J̇q̇) must equal Jᵀ(Λ a + μ + p) of the operational-space
        // model (identity base, so world and base axes agree), for planar2 and scara3.
        for (name, q, qd) in [
            ("scara3", vec![0.3, 1.2, 0.25], vec![0.5, -0.3, 0.2]),
            ("planar2", vec![0.4, -0.9], vec![0.7, 0.2]),
        ] {
            let m = robot(name);
            let task = EeTask::new(m.clone(), Isometry3::identity()).unwrap();
            let dim = task.dim();
            let kp = DVector::from_element(dim, 50.0);
            let kd = DVector::from_element(dim, 7.0);
            let mut c = OsInverseDynamics::new(
                TaskLaw::new(task, Box::new(GenericDynamics::new(m.clone()))),
                kp.clone(),
                kd.clone(),
            );
            let mut probe = EeTask::new(m.clone(), Isometry3::identity()).unwrap();
            let st = probe.eval(&q, &qd);
            let x_d = &st.x + DVector::from_element(dim, 0.01);
            let v_d = DVector::from_element(dim, 0.1);
            let a_d = DVector::from_element(dim, -0.5);
            let reference = RefSample {
                pos: x_d.clone(),
                vel: v_d.clone(),
                acc: a_d.clone(),
                orientation: None,
            };
            let s = sensors(&q, &qd);
            let mut tau = vec![0.0; m.dof()];
            let input = ControlInput {
                t: 0.0,
                dt: 1e-3,
                sensors: &s,
                reference: &reference,
                model: None,
            };
            c.compute(&input, &mut tau).unwrap();

            let a = a_d + kd.component_mul(&(v_d - &st.xd)) + kp.component_mul(&(x_d - &st.x));
            let mut os = OperationalSpace::new(m.clone()).unwrap();
            let mut dynamics = GenericDynamics::new(m.clone());
            let terms = os.compute(&mut dynamics, &q, &qd).unwrap();
            let want = terms.joint_torque(&a);
            // Two algebraically equal routes through SPD solves of O(1) matrices: 1e-10.
            let err = (DVector::from_vec(tau.clone()) - &want).amax();
            assert!(err < 1e-10, "{name}: {tau:?} vs {want}");
        }
    }

    #[test]
    fn singular_configuration_stops_with_an_error() {
        let m = robot("scara3");
        let task = EeTask::new(m.clone(), Isometry3::identity()).unwrap();
        let mut c = OsInverseDynamics::new(
            TaskLaw::new(task, Box::new(GenericDynamics::new(m.clone()))),
            DVector::from_element(3, 100.0),
            DVector::from_element(3, 20.0),
        );
        // q2 = 0: arm stretched out, det J_v = −l1 l2 sin q2 = 0.
        let s = sensors(&[0.0, 0.0, 0.3], &[0.0; 3]);
        let reference = RefSample::at_rest(&DVector::from_vec(vec![0.8, 0.1, 0.4]));
        let mut tau = [7.0; 3];
        let input = ControlInput {
            t: 0.25,
            dt: 1e-3,
            sensors: &s,
            reference: &reference,
            model: None,
        };
        match c.compute(&input, &mut tau) {
            Err(ControlError::Singular { t, sigma_min, .. }) => {
                assert_eq!(t, 0.25);
                assert!(sigma_min < 1e-12);
            }
            other => panic!("expected Singular, got {other:?}"),
        }
        // Near singular (sin q2 = 0.1 → σ_min ≈ 0.02): refused as well.
        let s = sensors(&[0.0, 0.1, 0.3], &[0.0; 3]);
        let input = ControlInput {
            t: 0.0,
            dt: 1e-3,
            sensors: &s,
            reference: &reference,
            model: None,
        };
        assert!(matches!(
            c.compute(&input, &mut tau),
            Err(ControlError::Singular { .. })
        ));
    }
}
