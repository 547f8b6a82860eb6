//! Dormand–Prince 5(4) with adaptive step size and error control (the method of MATLAB's ode45,
//! which the seeds use). Integrates y' = f(t, y) from t0 to t1 exactly, landing on t1.

/// Integration tolerances and limits.
#[derive(Debug, Clone, Copy)]
pub struct Tolerances {
    /// Relative tolerance on each state component's local error.
    pub rtol: f64,
    /// Absolute tolerance on each state component's local error (the state's units).
    pub atol: f64,
    /// Smallest step before giving up (the ODE is then too stiff or singular).
    pub h_min: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 1e-12,
            h_min: 1e-14,
        }
    }
}

/// Why an integration stopped.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum OdeError {
    /// The adaptive step shrank below `h_min`.
    #[error("step size fell below {h_min:e} s at t = {t} s (stiff or singular dynamics)")]
    StepTooSmall {
        /// Time reached, s.
        t: f64,
        /// The smallest step allowed, s.
        h_min: f64,
    },
    /// A state component became NaN or infinite.
    #[error("the state became non-finite at t = {t} s")]
    NonFinite {
        /// Time reached, s.
        t: f64,
    },
    /// One call took more than [`MAX_STEPS`] steps (accepted and rejected): the dynamics are so
    /// stiff for the span asked that it would not end in any useful time.
    #[error("more than {MAX_STEPS} integration steps for one span, at t = {t} s (stiff dynamics)")]
    TooManySteps {
        /// Time reached, s.
        t: f64,
    },
    /// The right-hand side failed.
    #[error("the dynamics could not be evaluated at t = {t} s: {reason}")]
    Rhs {
        /// Time of the failed evaluation, s.
        t: f64,
        /// Why it failed.
        reason: String,
    },
}

/// The most steps, accepted and rejected, that one [`DormandPrince::integrate`] call takes: a
/// span of stiff dynamics (a wrong internal model scaled by 1e6 against a spring plate) must
/// end as an error rather than run for hours inside one simulation step. A physics step of the
/// shipped scenes takes a few to a few hundred.
pub const MAX_STEPS: u64 = 1_000_000;

// Dormand–Prince coefficients (Hairer, Nørsett & Wanner, Table 5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error coefficients: 5th-order minus embedded 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Reusable stage storage so that stepping does no allocation.
#[derive(Debug, Clone)]
pub struct DormandPrince {
    k: [Vec<f64>; 7],
    y_stage: Vec<f64>,
    y_new: Vec<f64>,
    /// Where the last call ended, if it ended well: its t1 and state, at which `k[0]` holds the
    /// derivative (the last accepted step's seventh stage), for [`DormandPrince::integrate_continuing`].
    end_t: Option<f64>,
    end_y: Vec<f64>,
    /// Step size carried over between calls.
    pub h: f64,
    /// Accepted steps so far (for benchmarks and reports).
    pub accepted: u64,
    /// Rejected steps so far (for benchmarks and reports).
    pub rejected: u64,
    /// Right-hand side evaluations so far (for benchmarks; a step that fails counts its six stages).
    pub evaluations: u64,
    /// How many leading state components the error control judges: the rest are quadratures
    /// (integrals of the leading components' functions, e.g. an energy flow) carried along by
    /// the same stages but kept out of the step-size choice, so that adding them changes no bit
    /// of the leading components.
    controlled: usize,
}

impl DormandPrince {
    /// Stage storage for a state of `n` components; the first call starts with a step of at most
    /// 1 ms.
    pub fn new(n: usize) -> Self {
        Self {
            k: std::array::from_fn(|_| vec![0.0; n]),
            y_stage: vec![0.0; n],
            y_new: vec![0.0; n],
            end_t: None,
            end_y: vec![0.0; n],
            h: 0.0,
            accepted: 0,
            rejected: 0,
            evaluations: 0,
            controlled: n,
        }
    }

    /// Stage storage for `controlled` error-controlled components followed by `free` ones that
    /// ride along without a say in the step size (see the `controlled` field).
    pub fn with_free_tail(controlled: usize, free: usize) -> Self {
        let mut dp = Self::new(controlled + free);
        dp.controlled = controlled;
        dp
    }

    /// Advances `y` from `t0` to `t1`. `f(t, y, dy)` writes the derivative and may fail.
    pub fn integrate<F>(
        &mut self,
        f: &mut F,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tol: &Tolerances,
    ) -> Result<(), OdeError>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), String>,
    {
        self.advance(f, t0, t1, y, tol, false)
    }

    /// [`DormandPrince::integrate`] for an autonomous `f` (one that ignores t) that is the same
    /// function as at the previous call: a plant whose held input did not change. When this call
    /// starts where the last one ended well (the same t0 and, bit for bit, the same y), the
    /// derivative there is the last accepted step's seventh stage, already held (first same as
    /// last across calls): the call saves that evaluation and gives bit for bit what `integrate`
    /// gives. Otherwise it is `integrate`.
    pub fn integrate_continuing<F>(
        &mut self,
        f: &mut F,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tol: &Tolerances,
    ) -> Result<(), OdeError>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), String>,
    {
        self.advance(f, t0, t1, y, tol, true)
    }

    fn advance<F>(
        &mut self,
        f: &mut F,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tol: &Tolerances,
        continuing: bool,
    ) -> Result<(), OdeError>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), String>,
    {
        let n = y.len();
        let span = t1 - t0;
        if span <= 0.0 {
            return Ok(());
        }
        if self.h <= 0.0 {
            self.h = span.min(1e-3);
        }
        let mut t = t0;
        let rhs = |f: &mut F, t: f64, y: &[f64], dy: &mut [f64]| {
            f(t, y, dy).map_err(|reason| OdeError::Rhs { t, reason })
        };
        let held = continuing
            && self.end_t == Some(t0)
            && self.end_y.len() == n
            && y.iter()
                .zip(&self.end_y)
                .all(|(a, b)| a.to_bits() == b.to_bits());
        // Until this call ends well, k[0] belongs to no known state.
        self.end_t = None;
        if !held {
            rhs(f, t, y, &mut self.k[0])?;
            self.evaluations += 1;
        }
        let mut steps: u64 = 0;
        while t < t1 {
            steps += 1;
            if steps > MAX_STEPS {
                return Err(OdeError::TooManySteps { t });
            }
            let last = t + self.h >= t1 - 1e-15 * t1.abs().max(1.0);
            let h = if last { t1 - t } else { self.h };
            let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
            let ys = &mut self.y_stage;
            for i in 0..n {
                ys[i] = y[i] + h * A21 * k1[i];
            }
            self.evaluations += 6;
            rhs(f, t + C2 * h, ys, k2)?;
            for i in 0..n {
                ys[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
            }
            rhs(f, t + C3 * h, ys, k3)?;
            for i in 0..n {
                ys[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
            }
            rhs(f, t + C4 * h, ys, k4)?;
            for i in 0..n {
                ys[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
            }
            rhs(f, t + C5 * h, ys, k5)?;
            for i in 0..n {
                ys[i] = y[i]
                    + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
            }
            rhs(f, t + h, ys, k6)?;
            let yn = &mut self.y_new;
            for i in 0..n {
                yn[i] = y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
            }
            rhs(f, t + h, yn, k7)?;
            let mut err: f64 = 0.0;
            for i in 0..self.controlled.min(n) {
                let e = h
                    * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
                let scale = tol.atol + tol.rtol * y[i].abs().max(yn[i].abs());
                err = err.max((e / scale).abs());
            }
            if !err.is_finite() {
                return Err(OdeError::NonFinite { t });
            }
            if err <= 1.0 {
                t = if last { t1 } else { t + h };
                y.copy_from_slice(yn);
                // First same as last: k7 is the derivative at the new point.
                let (first, rest) = self.k.split_at_mut(1);
                first[0].copy_from_slice(&rest[5]);
                self.accepted += 1;
            } else {
                self.rejected += 1;
            }
            // Standard controller with safety factor 0.9 and growth limits.
            let factor = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            let h_next = h * factor;
            if err <= 1.0 && last {
                // A step clipped to land on t1 says nothing about growth: keep the carried step
                // unless the error asks for a smaller one.
                if factor < 1.0 {
                    self.h = h_next;
                }
            } else {
                self.h = h_next;
            }
            if self.h < tol.h_min {
                return Err(OdeError::StepTooSmall {
                    t,
                    h_min: tol.h_min,
                });
            }
        }
        self.end_y.copy_from_slice(y);
        self.end_t = Some(t1);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_oscillator_matches_closed_form() {
        // y'' = −y from (1, 0): y = cos t. Over 10 s the global error stays near the tolerance.
        let mut dp = DormandPrince::new(2);
        let mut y = [1.0, 0.0];
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -y[0];
            Ok(())
        };
        let tol = Tolerances::default();
        for k in 0..1000 {
            dp.integrate(&mut f, k as f64 * 0.01, (k + 1) as f64 * 0.01, &mut y, &tol)
                .unwrap();
        }
        assert!((y[0] - 10f64.cos()).abs() < 1e-8, "{}", y[0] - 10f64.cos());
        assert!((y[1] + 10f64.sin()).abs() < 1e-8);
    }

    #[test]
    fn a_free_tail_changes_no_bit_of_the_controlled_state() {
        // The oscillator alone, then with its energy integral ∫ y₁² dt carried as a free state.
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -y[0];
            if dy.len() > 2 {
                // Large values, so that an error control that saw them would pick other steps.
                dy[2] = 1e9 * y[1] * y[1];
            }
            Ok(())
        };
        let tol = Tolerances::default();
        let mut plain = DormandPrince::new(2);
        let mut tail = DormandPrince::with_free_tail(2, 1);
        let (mut a, mut b) = ([1.0, 0.0], [1.0, 0.0, 0.0]);
        for k in 0..100 {
            let (t0, t1) = (k as f64 * 0.01, (k + 1) as f64 * 0.01);
            plain.integrate(&mut f, t0, t1, &mut a, &tol).unwrap();
            tail.integrate(&mut f, t0, t1, &mut b, &tol).unwrap();
        }
        assert_eq!(a[0].to_bits(), b[0].to_bits());
        assert_eq!(a[1].to_bits(), b[1].to_bits());
        assert_eq!(plain.accepted, tail.accepted);
        // ∫₀¹ sin² t dt = 1/2 − sin 2 / 4.
        let exact = 1e9 * (0.5 - 2f64.sin() / 4.0);
        assert!((b[2] - exact).abs() < 1e-9 * exact, "{} vs {exact}", b[2]);
    }

    /// The damped oscillator y'' = −y − 0.1 y' with a held input u: autonomous, like a plant's
    /// right-hand side with its torque held.
    fn held(u: f64) -> impl FnMut(f64, &[f64], &mut [f64]) -> Result<(), String> {
        move |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -y[0] - 0.1 * y[1] + u;
            Ok(())
        }
    }

    #[test]
    fn continuing_saves_the_first_evaluation_and_changes_no_bit() {
        let tol = Tolerances::default();
        let (mut plain, mut cont) = (DormandPrince::new(2), DormandPrince::new(2));
        let (mut a, mut b) = ([1.0, 0.0], [1.0, 0.0]);
        let calls = 200;
        for k in 0..calls {
            let (t0, t1) = (k as f64 * 1e-2, (k + 1) as f64 * 1e-2);
            plain
                .integrate(&mut held(0.5), t0, t1, &mut a, &tol)
                .unwrap();
            cont.integrate_continuing(&mut held(0.5), t0, t1, &mut b, &tol)
                .unwrap();
        }
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
        assert_eq!(
            (plain.accepted, plain.rejected),
            (cont.accepted, cont.rejected)
        );
        // Only the first call evaluates at its start.
        assert_eq!(plain.evaluations - cont.evaluations, calls - 1);
    }

    #[test]
    fn continuing_from_a_changed_state_evaluates_afresh() {
        // A state moved between calls (a reset, or another y) must not reuse the held stage.
        let tol = Tolerances::default();
        let (mut plain, mut cont) = (DormandPrince::new(2), DormandPrince::new(2));
        let (mut a, mut b) = ([1.0, 0.0], [1.0, 0.0]);
        plain
            .integrate(&mut held(0.0), 0.0, 0.1, &mut a, &tol)
            .unwrap();
        cont.integrate(&mut held(0.0), 0.0, 0.1, &mut b, &tol)
            .unwrap();
        a[1] += 0.25;
        b[1] += 0.25;
        plain
            .integrate(&mut held(0.0), 0.1, 0.2, &mut a, &tol)
            .unwrap();
        cont.integrate_continuing(&mut held(0.0), 0.1, 0.2, &mut b, &tol)
            .unwrap();
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
        assert_eq!(plain.evaluations, cont.evaluations);
        // And a call that starts elsewhere in time, too.
        plain
            .integrate(&mut held(0.0), 0.3, 0.4, &mut a, &tol)
            .unwrap();
        cont.integrate_continuing(&mut held(0.0), 0.3, 0.4, &mut b, &tol)
            .unwrap();
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
        assert_eq!(plain.evaluations, cont.evaluations);
    }

    #[test]
    fn a_failed_call_leaves_nothing_to_continue_from() {
        let tol = Tolerances::default();
        let mut dp = DormandPrince::new(2);
        let mut y = [1.0, 0.0];
        dp.integrate(&mut held(0.0), 0.0, 0.1, &mut y, &tol)
            .unwrap();
        let mut fails = |_t: f64, _y: &[f64], _dy: &mut [f64]| Err("singular".to_string());
        assert!(dp
            .integrate_continuing(&mut fails, 0.1, 0.2, &mut y, &tol)
            .is_err());
        let before = dp.evaluations;
        dp.integrate_continuing(&mut held(0.0), 0.1, 0.2, &mut y, &tol)
            .unwrap();
        // It evaluated at its start: the failed call's stages were not kept.
        assert_eq!((dp.evaluations - before) % 6, 1);
    }

    #[test]
    fn reports_rhs_failure() {
        let mut dp = DormandPrince::new(1);
        let mut y = [0.0];
        let mut f = |_t: f64, _y: &[f64], _dy: &mut [f64]| Err("singular".to_string());
        let r = dp.integrate(&mut f, 0.0, 1.0, &mut y, &Tolerances::default());
        assert!(matches!(r, Err(OdeError::Rhs { .. })));
    }

    #[test]
    fn a_span_too_stiff_for_its_length_ends_as_an_error() {
        // y' = −1e9 y over 1000 s: the explicit method's stability bound keeps h near 3e-9 s,
        // some 3e11 steps; the call gives up after MAX_STEPS instead.
        let mut dp = DormandPrince::new(1);
        let mut y = [1.0];
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = -1e9 * y[0];
            Ok(())
        };
        let r = dp.integrate(&mut f, 0.0, 1000.0, &mut y, &Tolerances::default());
        assert!(matches!(r, Err(OdeError::TooManySteps { .. })), "{r:?}");
    }
}
