//! The generalised-momentum observer (De Luca and Mattone 2003): an estimate of the external
//! joint torque τ_ext from the applied torques, the measured q, q̇ and the internal model alone,
//! as a Panda estimates contact without a force sensor.
//!
//! With p = M(q) q̇ the momentum, the dynamics M q̈ + C q̇ + g + F_v q̇ = τ + τ_ext give
//! ṗ = τ + Cᵀ q̇ − g − F_v q̇ + τ_ext (Ṁ = C + Cᵀ). The residual r obeys ṙ = K_O (τ_ext − r): a
//! first-order low-pass of the external torque with time constant 1/K_O, needing no q̈.
//!
//! Sampled at the control period T it is implemented as that filter's exact discretisation,
//! r_{k+1} = α r_k + (1 − α) â_k with α = e^{−K_O T} and
//! â_k = (p_{k+1} − p_k)/T − τ_k − ½ (h_k + h_{k+1}), h = Cᵀ q̇ − g − F_v q̇ (τ_k held over the
//! period, h by the trapezoid rule): at rest the residual converges to τ_ext exactly, and a step of
//! τ_ext gives the continuous first-order step response at the sampling instants.
//!
//! The Cartesian estimate is f̂ = (Jᵀ)⁺ r = (J Jᵀ)⁻¹ J r on a task Jacobian J with rows ≤ dof:
//! the force on the robot, in the task's axes, that explains r.
//!
//! ```
//! use armlab::control::observer::MomentumObserver;
//! use armlab::dynamics::GenericDynamics;
//!
//! use armlab::dynamics::Dynamics;
//!
//! let model = armlab::testing::robot("planar2");
//! let mut observer =
//!     MomentumObserver::new(Box::new(GenericDynamics::new(model.clone())), 50.0, 1e-3).unwrap();
//! // Held at rest by τ = g − τ_ext against a constant external torque: r converges to it.
//! let q = [0.3, -0.6];
//! let mut g = nalgebra::DVector::zeros(2);
//! GenericDynamics::new(model).gravity(&q, &mut g);
//! let tau_ext = [1.5, -0.5];
//! let tau = [g[0] - tau_ext[0], g[1] - tau_ext[1]];
//! for _ in 0..1000 {
//!     observer.update(&q, &[0.0, 0.0], &tau);
//! }
//! assert!((observer.residual()[0] - 1.5).abs() < 1e-9);
//! ```

use crate::dynamics::forward::cholesky_solve_in_place;
use crate::dynamics::Dynamics;
use nalgebra::{DMatrix, DVector};

/// Why an observer cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObserverError {
    /// The gain K_O must be a finite number > 0 (1/s).
    #[error("observer gain: expected a finite number > 0 (1/s), got {0}")]
    Gain(f64),
    /// The period must be a finite number > 0 (s).
    #[error("observer period: expected a finite number > 0 (s), got {0}")]
    Period(f64),
}

/// The momentum observer's state and workspaces (allocated once; [`MomentumObserver::update`]
/// allocates nothing).
pub struct MomentumObserver {
    dynamics: Box<dyn Dynamics>,
    gain: f64,
    period: f64,
    alpha: f64,
    /// The residual r, the estimate of τ_ext (N m or N per joint).
    r: DVector<f64>,
    /// p and h at the previous update (meaningless before the first: `started`).
    p_prev: DVector<f64>,
    h_prev: DVector<f64>,
    started: bool,
    p: DVector<f64>,
    h: DVector<f64>,
    mass: DMatrix<f64>,
    coriolis: DMatrix<f64>,
    gravity: DVector<f64>,
    /// f̂'s workspaces: J Jᵀ (factored in place) and J r.
    jjt: DMatrix<f64>,
    jr: DVector<f64>,
}

impl MomentumObserver {
    /// An observer of gain `gain` = K_O (1/s) over the internal model `dynamics`, updated every
    /// `period` T (s).
    pub fn new(dynamics: Box<dyn Dynamics>, gain: f64, period: f64) -> Result<Self, ObserverError> {
        if !(gain.is_finite() && gain > 0.0) {
            return Err(ObserverError::Gain(gain));
        }
        if !(period.is_finite() && period > 0.0) {
            return Err(ObserverError::Period(period));
        }
        let n = dynamics.dof();
        Ok(Self {
            dynamics,
            gain,
            period,
            alpha: (-gain * period).exp(),
            r: DVector::zeros(n),
            p_prev: DVector::zeros(n),
            h_prev: DVector::zeros(n),
            started: false,
            p: DVector::zeros(n),
            h: DVector::zeros(n),
            mass: DMatrix::zeros(n, n),
            coriolis: DMatrix::zeros(n, n),
            gravity: DVector::zeros(n),
            jjt: DMatrix::zeros(6, 6),
            jr: DVector::zeros(6),
        })
    }

    /// The gain K_O, 1/s.
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// One sampling instant: `q`, `qd` measured now and `tau_applied` the torque the plant applied
    /// over the period that ends now (after any saturation). The first call only records the
    /// state (r stays 0). Returns the residual r.
    pub fn update(&mut self, q: &[f64], qd: &[f64], tau_applied: &[f64]) -> &DVector<f64> {
        let n = self.r.len();
        self.dynamics.mass_matrix(q, &mut self.mass);
        self.dynamics.coriolis_matrix(q, qd, &mut self.coriolis);
        self.dynamics.gravity(q, &mut self.gravity);
        let friction = self.dynamics.friction();
        for i in 0..n {
            let (mut p, mut ctq) = (0.0, 0.0);
            for (j, v) in qd.iter().enumerate() {
                p += self.mass[(i, j)] * v;
                ctq += self.coriolis[(j, i)] * v;
            }
            self.p[i] = p;
            self.h[i] = ctq - self.gravity[i] - friction[i] * qd[i];
        }
        if self.started {
            for (i, tau) in tau_applied.iter().enumerate() {
                let a = (self.p[i] - self.p_prev[i]) / self.period
                    - tau
                    - 0.5 * (self.h_prev[i] + self.h[i]);
                self.r[i] = self.alpha * self.r[i] + (1.0 - self.alpha) * a;
            }
        }
        self.started = true;
        self.p_prev.copy_from(&self.p);
        self.h_prev.copy_from(&self.h);
        &self.r
    }

    /// The residual r: the estimate of the external joint torque τ_ext.
    pub fn residual(&self) -> &DVector<f64> {
        &self.r
    }

    /// f̂ = (J Jᵀ)⁻¹ J r into `out` (one value per row of `jacobian`, at most 6 rows and at most
    /// dof): the task-space force on the robot that explains the residual. False when J Jᵀ is
    /// singular (`out` is then left as it was).
    pub fn force_estimate(&mut self, jacobian: &DMatrix<f64>, out: &mut DVector<f64>) -> bool {
        let m = jacobian.nrows();
        if self.jjt.nrows() != m {
            // A task of another size than the last: the one resize, before a run's first step.
            self.jjt = DMatrix::zeros(m, m);
            self.jr = DVector::zeros(m);
        }
        let n = jacobian.ncols();
        for a in 0..m {
            for b in 0..m {
                self.jjt[(a, b)] = (0..n).map(|k| jacobian[(a, k)] * jacobian[(b, k)]).sum();
            }
            self.jr[a] = (0..n).map(|k| jacobian[(a, k)] * self.r[k]).sum();
        }
        if !cholesky_solve_in_place(&mut self.jjt, &mut self.jr) {
            return false;
        }
        out.copy_from(&self.jr);
        true
    }
}
