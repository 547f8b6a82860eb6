//! The joint posture task of a redundant arm, run in the null space of the ee task:
//! τ_N = N τ₀, τ₀ = K_p (q_p(t) − q) − K_d q̇, with N = I − Jᵀ J̄ᵀ (Khatib's torque projector,
//! [`crate::dynamics::projection`]). J M⁻¹ N = 0, so τ_N changes no task acceleration; the
//! posture moves only through the arm's self-motion. q_p(t) moves from q0 to the target posture
//! along a quintic in `move_time` (a step if 0), so a posture change starts and ends at rest.

use nalgebra::{DMatrix, DVector};

/// The posture task: gains, start and target posture, and its buffers.
#[derive(Debug, Clone)]
pub struct NullSpacePosture {
    kp: DVector<f64>,
    kd: DVector<f64>,
    q_start: DVector<f64>,
    q_target: DVector<f64>,
    move_time: f64,
    tau0: DVector<f64>,
    out: DVector<f64>,
}

impl NullSpacePosture {
    /// A posture task with gains K_p (N m/rad) and K_d (N m s/rad) per joint, moving its target
    /// from `q_start` to `q_target` along a quintic in `move_time` s (a step if 0).
    pub fn new(
        kp: DVector<f64>,
        kd: DVector<f64>,
        q_start: DVector<f64>,
        q_target: DVector<f64>,
        move_time: f64,
    ) -> Self {
        let n = kp.len();
        Self {
            kp,
            kd,
            q_start,
            q_target,
            move_time,
            tau0: DVector::zeros(n),
            out: DVector::zeros(n),
        }
    }

    /// The posture target at time t (quintic blend 10s³ − 15s⁴ + 6s⁵).
    pub fn posture_at(&self, t: f64, i: usize) -> f64 {
        let s = if self.move_time > 0.0 {
            (t / self.move_time).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let blend = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
        self.q_start[i] + blend * (self.q_target[i] - self.q_start[i])
    }

    /// Adds N τ₀ to `tau`; no allocation.
    pub fn add_into(
        &mut self,
        null: &DMatrix<f64>,
        t: f64,
        q: &[f64],
        qd: &[f64],
        tau: &mut DVector<f64>,
    ) {
        for i in 0..self.tau0.len() {
            self.tau0[i] = self.kp[i] * (self.posture_at(t, i) - q[i]) - self.kd[i] * qd[i];
        }
        null.mul_to(&self.tau0, &mut self.out);
        *tau += &self.out;
    }

    /// Adds the task's gains and target posture to a law's summary facts.
    pub fn info(&self, m: &mut serde_json::Map<String, serde_json::Value>) {
        m.insert("nullspace_kp".into(), self.kp.as_slice().to_vec().into());
        m.insert("nullspace_kd".into(), self.kd.as_slice().to_vec().into());
        m.insert(
            "nullspace_q_posture".into(),
            self.q_target.as_slice().to_vec().into(),
        );
    }
}

/// The posture task of a law without inverse dynamics (`os_pd_gravity`, `compliance`): its own
/// internal model for M, the projection and the posture.
pub struct NullSpace {
    dynamics: Box<dyn crate::dynamics::Dynamics>,
    mass: DMatrix<f64>,
    projection: crate::dynamics::projection::TaskProjection,
    /// The posture task run through the projector.
    pub posture: NullSpacePosture,
}

impl NullSpace {
    /// A posture task for an `m`-row ee task, projected with the internal model `dynamics`.
    pub fn new(
        dynamics: Box<dyn crate::dynamics::Dynamics>,
        m: usize,
        posture: NullSpacePosture,
    ) -> Self {
        let n = dynamics.dof();
        Self {
            dynamics,
            mass: DMatrix::zeros(n, n),
            projection: crate::dynamics::projection::TaskProjection::new(m, n),
            posture,
        }
    }

    /// Adds N τ₀ for the task Jacobian `j` at (q, q̇) to `tau`; `damping` is the
    /// [`crate::control::operational_space::EeTask::damping_factor`].
    #[allow(clippy::too_many_arguments)]
    pub fn add_into(
        &mut self,
        j: &DMatrix<f64>,
        damping: f64,
        t: f64,
        q: &[f64],
        qd: &[f64],
        tau: &mut DVector<f64>,
    ) -> Result<(), crate::dynamics::projection::NotPositiveDefinite> {
        self.dynamics.mass_matrix(q, &mut self.mass);
        let delta = damping * self.mass.nrows() as f64 / self.mass.trace();
        self.projection.update(&self.mass, j, delta)?;
        self.posture.add_into(&self.projection.null, t, q, qd, tau);
        Ok(())
    }
}
