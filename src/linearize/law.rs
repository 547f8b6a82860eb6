//! The law's linearisation: central differences of its [`Controller::compute`] over what it reads
//! — the sensed q, q̇ and contact force — and over its internal states
//! ([`Controller::state`]), each evaluation starting from the same states
//! ([`Controller::set_state`]).
//!
//! Step: h = [`LAW_STEP`] · max(1, |x|) per input. The central difference's error is
//! h²/6 · |∂³τ/∂x³| (truncation, ≤ 1.7e-13 · max(1, |x|)² of the law's third derivative) plus
//! about ε |τ| / h ≈ 2.2e-10 |τ| / max(1, |x|) (rounding, ε = 2.2e-16); for the laws' linear
//! parts (gains on errors, filters, integrators) the truncation term is zero.

use nalgebra::{DMatrix, Vector3};

use crate::control::{ControlInput, Controller};
use crate::plant::Sensors;
use crate::reference::RefSample;

/// The law's central-difference step, relative to max(1, |x|): h = `LAW_STEP` · max(1, |x|)
/// per input. The error of a derivative is h²/6 · |∂³τ/∂x³| (truncation: ≤ 1.7e-13 · max(1,
/// |x|)² of the law's third derivative, zero for its linear parts) plus about ε |τ| / h ≈
/// 2.2e-10 |τ| / max(1, |x|) (rounding, ε = 2.2e-16).
pub const LAW_STEP: f64 = 1e-6;

/// Makes the scene's law anew.
pub(super) type LawFactory<'a> = Box<dyn Fn() -> Result<Box<dyn Controller>, String> + 'a>;

/// A law at its reference, with the buffers of its evaluation.
pub(super) struct LawModel<'a> {
    pub law: Box<dyn Controller>,
    /// When set, every evaluation starts from a law made anew, so that the law's discrete modes
    /// (the force loop's "touched", "approach") are those of its first step at that state and
    /// not what earlier evaluations left: [`LawModel::eval`] is then a function of (u, z) alone.
    pub fresh: Option<LawFactory<'a>>,
    pub reference: RefSample,
    /// The time the law is evaluated at (the operating point's).
    pub t: f64,
    pub n: usize,
    pub m: usize,
}

/// Why the law could not be evaluated.
pub(super) enum LawFailure {
    /// The law refused (its own error text).
    Refused(String),
    /// A non-finite torque or state.
    NonFinite,
}

/// ∂(τ, z')/∂(u, z) with u = (q_s, q̇_s, f_s): `tau` is n × (2n + 3 + m), `state` m × (2n + 3 + m).
pub(super) struct LawJacobians {
    pub tau: DMatrix<f64>,
    pub state: DMatrix<f64>,
}

impl LawModel<'_> {
    pub fn new(law: Box<dyn Controller>, reference: RefSample, n: usize) -> Self {
        let m = law.state_len();
        Self {
            law,
            fresh: None,
            reference,
            t: 0.0,
            n,
            m,
        }
    }

    /// The law's states now.
    pub fn state(&self) -> Vec<f64> {
        let mut z = vec![0.0; self.m];
        self.law.state(&mut z);
        z
    }

    /// One compute from states `z` with inputs `u` = (q, q̇, f) over a period `dt`: τ and z'.
    pub fn eval(
        &mut self,
        u: &[f64],
        z: &[f64],
        dt: f64,
        tau: &mut [f64],
        z_next: &mut [f64],
    ) -> Result<(), LawFailure> {
        if let Some(make) = &self.fresh {
            self.law = make().map_err(LawFailure::Refused)?;
        }
        self.compute(u, z, dt, tau, z_next)
    }

    /// One compute of the present law from states `z` (no fresh law).
    fn compute(
        &mut self,
        u: &[f64],
        z: &[f64],
        dt: f64,
        tau: &mut [f64],
        z_next: &mut [f64],
    ) -> Result<(), LawFailure> {
        let n = self.n;
        self.law.set_state(z);
        let sensors = Sensors {
            t: self.t,
            q: &u[..n],
            qd: &u[n..2 * n],
            force: Vector3::new(u[2 * n], u[2 * n + 1], u[2 * n + 2]),
        };
        let input = ControlInput {
            t: self.t,
            dt,
            sensors: &sensors,
            reference: &self.reference,
            model: None,
        };
        self.law
            .compute(&input, tau)
            .map_err(|e| LawFailure::Refused(e.to_string()))?;
        self.law.state(z_next);
        if tau.iter().chain(z_next.iter()).all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(LawFailure::NonFinite)
        }
    }

    /// The Jacobians at (u0, z0) for a period `dt`, by central differences; the law's states are
    /// left at z0.
    pub fn jacobians(
        &mut self,
        u0: &[f64],
        z0: &[f64],
        dt: f64,
    ) -> Result<LawJacobians, LawFailure> {
        let (n, m) = (self.n, self.m);
        let cols = 2 * n + 3 + m;
        let mut jt = DMatrix::zeros(n, cols);
        let mut jz = DMatrix::zeros(m, cols);
        let (mut tp, mut tm) = (vec![0.0; n], vec![0.0; n]);
        let (mut zp, mut zm) = (vec![0.0; m], vec![0.0; m]);
        let mut x0 = u0.to_vec();
        x0.extend_from_slice(z0);
        for j in 0..cols {
            let h = LAW_STEP * x0[j].abs().max(1.0);
            let mut xp = x0.clone();
            let mut xm = x0.clone();
            xp[j] += h;
            xm[j] -= h;
            self.eval(&xp[..cols - m], &xp[cols - m..], dt, &mut tp, &mut zp)?;
            self.eval(&xm[..cols - m], &xm[cols - m..], dt, &mut tm, &mut zm)?;
            for i in 0..n {
                jt[(i, j)] = (tp[i] - tm[i]) / (2.0 * h);
            }
            for i in 0..m {
                jz[(i, j)] = (zp[i] - zm[i]) / (2.0 * h);
            }
        }
        self.law.set_state(z0);
        Ok(LawJacobians { tau: jt, state: jz })
    }

    /// True when two computes from the same states and inputs (moved off u0 in every input, so
    /// that an integrator or filter the law hides would move) give different torques: the law
    /// keeps a memory its [`Controller::state`] does not expose.
    pub fn hides_state(&mut self, u0: &[f64], z0: &[f64], dt: f64) -> Result<bool, LawFailure> {
        let n = self.n;
        let u: Vec<f64> = u0
            .iter()
            .enumerate()
            .map(|(i, v)| v + 1e-4 * v.abs().max(1.0) * if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let (mut first, mut second) = (vec![0.0; n], vec![0.0; n]);
        let mut z_next = vec![0.0; self.m];
        self.eval(&u, z0, dt, &mut first, &mut z_next)?;
        self.compute(&u, z0, dt, &mut second, &mut z_next)?;
        self.law.set_state(z0);
        Ok(first
            .iter()
            .zip(&second)
            .any(|(a, b)| (a - b).abs() > 1e-12 * a.abs().max(b.abs()).max(1.0)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::joint_space::{GravityMode, Pd, Pid};
    use crate::dynamics::derivatives::{rnea_derivatives, DerivativeWorkspace};
    use crate::dynamics::{Data, GenericDynamics};
    use crate::testing::robot;

    fn hold(q: &[f64]) -> RefSample {
        let mut r = RefSample::zeros(q.len());
        r.pos.copy_from_slice(q);
        r
    }

    #[test]
    fn pd_with_gravity_has_the_gains_and_the_gravity_hessian() {
        // τ = K_P (q_d − q) − K_D q̇ + g(q): ∂τ/∂q = −K_P + ∂g/∂q, ∂τ/∂q̇ = −K_D, ∂τ/∂f = 0.
        let arm = robot("planar2");
        let law = Pd::new(
            vec![50.0, 30.0],
            vec![5.0, 3.0],
            GravityMode::Model,
            Box::new(GenericDynamics::new(arm.clone())),
        );
        let q = [0.5, -1.0];
        let mut model = LawModel::new(Box::new(law), hold(&[0.4, -0.9]), 2);
        let u = [q[0], q[1], 0.0, 0.0, 0.0, 0.0, 0.0];
        let j = model.jacobians(&u, &[], 1e-3).ok().unwrap();
        let mut data = Data::new(&arm);
        let mut ws = DerivativeWorkspace::new(&arm);
        rnea_derivatives(&arm, &mut data, &mut ws, &q, &[0.0; 2], &[0.0; 2]);
        let mut worst: f64 = 0.0;
        for i in 0..2 {
            for c in 0..7 {
                let exact = match c {
                    0 | 1 => ws.drnea_dq[(i, c)] - if i == c { [50.0, 30.0][i] } else { 0.0 },
                    2 | 3 if i == c - 2 => -[5.0, 3.0][i],
                    _ => 0.0,
                };
                worst = worst.max((j.tau[(i, c)] - exact).abs());
            }
        }
        assert!(worst < 1e-7, "{worst:e}");
    }

    #[test]
    fn the_pid_integral_is_a_state_and_a_hidden_one_is_found() {
        let arm = robot("planar2");
        let pd = || {
            Pd::new(
                vec![50.0, 30.0],
                vec![5.0, 3.0],
                GravityMode::None,
                Box::new(GenericDynamics::new(arm.clone())),
            )
        };
        let pid = Pid::new(pd(), vec![10.0, 0.0], vec![f64::INFINITY; 2]);
        let mut model = LawModel::new(Box::new(pid), hold(&[0.4, -0.9]), 2);
        assert_eq!(model.m, 2);
        let u = [0.5, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let z = [0.01, 0.02];
        assert!(!model.hides_state(&u, &z, 1e-3).ok().unwrap());
        let j = model.jacobians(&u, &z, 1e-3).ok().unwrap();
        // z' = z + (q_d − q) dt: ∂z'/∂q = −dt, ∂z'/∂z = 1; ∂τ/∂z = K_I.
        assert!((j.state[(0, 0)] + 1e-3).abs() < 1e-12);
        assert!((j.state[(0, 7)] - 1.0).abs() < 1e-12);
        assert!((j.tau[(0, 7)] - 10.0).abs() < 1e-8);
        assert_eq!(j.tau[(1, 8)], 0.0);
        // The same law that does not expose its integral is caught.
        struct Hiding(Pid);
        impl Controller for Hiding {
            fn name(&self) -> &'static str {
                "hiding"
            }
            fn compute(
                &mut self,
                input: &ControlInput,
                tau: &mut [f64],
            ) -> Result<(), crate::control::ControlError> {
                self.0.compute(input, tau)
            }
        }
        let hiding = Hiding(Pid::new(pd(), vec![10.0, 0.0], vec![f64::INFINITY; 2]));
        let mut model = LawModel::new(Box::new(hiding), hold(&[0.4, -0.9]), 2);
        assert!(model.hides_state(&u, &[], 1e-3).ok().unwrap());
    }
}
