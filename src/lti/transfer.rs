//! Transfer functions G(s) = N(s)/D(s): composition, poles, damping, DC gain and the exact step
//! response.

use super::poly::Poly;
use nalgebra::{Complex, DMatrix, DVector};

/// Damping ratio below which a pole counts as on the imaginary axis (see
/// [`TransferFunction::unstable_pole`]): far above the ~1e-16 rounding of the companion
/// eigenvalues, far below any damping a controller is designed for.
pub const MARGINAL_DAMPING: f64 = 1e-9;

/// Why a transfer-function operation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LtiError {
    /// The denominator is the zero polynomial.
    #[error("the denominator of a transfer function cannot be the zero polynomial")]
    ZeroDenominator,
    /// The numerator's degree exceeds the denominator's.
    #[error("transfer function is improper (numerator degree {num} > denominator degree {den}): it has no step response")]
    Improper {
        /// Degree of the numerator.
        num: usize,
        /// Degree of the denominator.
        den: usize,
    },
    /// DC gain asked of a function with a pole at s = 0.
    #[error("transfer function has a pole at s = 0: its DC gain is infinite")]
    PoleAtOrigin,
    /// A steady state asked of a loop with a pole in the closed right half-plane.
    #[error(
        "closed loop is not asymptotically stable (pole {re} + {im}i): it has no steady state"
    )]
    Unstable {
        /// Real part of the offending pole, 1/s.
        re: f64,
        /// Imaginary part of the offending pole, rad/s.
        im: f64,
    },
    /// A step-response time that is negative or not finite (s).
    #[error("step-response time must be finite and >= 0, got {0}")]
    BadTime(f64),
}

/// One pole with its natural frequency ω_n = |p| and damping ratio ζ = −Re p / |p|. A complex pair
/// σ ± jω_d gives two modes with the same ω_n and ζ; a real pole has ζ = 1 (stable) or −1
/// (unstable); a pole at the origin has ω_n = 0 and ζ = NaN (undefined).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// The pole p, 1/s.
    pub pole: Complex<f64>,
    /// ω_n = |p|, rad/s.
    pub natural_frequency: f64,
    /// ζ = −Re p / |p| (NaN for a pole at the origin).
    pub damping_ratio: f64,
}

impl Mode {
    fn of(pole: Complex<f64>) -> Self {
        let wn = pole.norm();
        Self {
            pole,
            natural_frequency: wn,
            damping_ratio: if wn > 0.0 { -pole.re / wn } else { f64::NAN },
        }
    }
}

/// G(s) = num(s) / den(s), kept as given (no cancellation of common factors: the closed loops here
/// have none, and cancelling would hide a pole the caller wrote).
#[derive(Debug, Clone, PartialEq)]
pub struct TransferFunction {
    num: Poly,
    den: Poly,
}

impl TransferFunction {
    /// num(s)/den(s); fails with [`LtiError::ZeroDenominator`] if `den` is zero.
    pub fn new(num: Poly, den: Poly) -> Result<Self, LtiError> {
        if den.is_zero() {
            return Err(LtiError::ZeroDenominator);
        }
        Ok(Self { num, den })
    }

    /// A static gain k.
    pub fn gain(k: f64) -> Self {
        Self {
            num: Poly::constant(k),
            den: Poly::constant(1.0),
        }
    }

    /// The numerator polynomial.
    pub fn num(&self) -> &Poly {
        &self.num
    }

    /// The denominator polynomial.
    pub fn den(&self) -> &Poly {
        &self.den
    }

    /// Series connection self · other.
    pub fn series(&self, other: &Self) -> Self {
        Self {
            num: self.num.mul(&other.num),
            den: self.den.mul(&other.den),
        }
    }

    /// Parallel connection self + other.
    pub fn parallel(&self, other: &Self) -> Self {
        Self {
            num: self.num.mul(&other.den).add(&other.num.mul(&self.den)),
            den: self.den.mul(&other.den),
        }
    }

    /// Negative feedback: self / (1 + self · h) = N_g D_h / (D_g D_h + N_g N_h).
    pub fn feedback(&self, h: &Self) -> Result<Self, LtiError> {
        Self::new(
            self.num.mul(&h.den),
            self.den.mul(&h.den).add(&self.num.mul(&h.num)),
        )
    }

    /// Unity negative feedback: self / (1 + self).
    pub fn unity_feedback(&self) -> Result<Self, LtiError> {
        self.feedback(&Self::gain(1.0))
    }

    /// G(s) at a complex s.
    pub fn eval(&self, s: Complex<f64>) -> Complex<f64> {
        self.num.eval(s) / self.den.eval(s)
    }

    /// Roots of the denominator.
    pub fn poles(&self) -> Vec<Complex<f64>> {
        self.den.roots()
    }

    /// Roots of the numerator.
    pub fn zeros(&self) -> Vec<Complex<f64>> {
        self.num.roots()
    }

    /// Every pole with its ω_n and ζ, sorted by real part, most negative first.
    pub fn modes(&self) -> Vec<Mode> {
        let mut modes: Vec<Mode> = self.poles().into_iter().map(Mode::of).collect();
        modes.sort_by(|a, b| {
            a.pole
                .re
                .total_cmp(&b.pole.re)
                .then(a.pole.im.total_cmp(&b.pole.im))
        });
        modes
    }

    /// The first pole that is not safely in the left half plane, if any. Poles computed for an
    /// undamped loop land on either side of the imaginary axis by rounding, so a pole with
    /// ζ < [`MARGINAL_DAMPING`] counts as marginal, i.e. not asymptotically stable.
    pub fn unstable_pole(&self) -> Option<Complex<f64>> {
        self.poles()
            .into_iter()
            .find(|p| p.re >= -MARGINAL_DAMPING * p.norm())
    }

    /// All poles strictly in the left half plane.
    pub fn is_stable(&self) -> bool {
        self.unstable_pole().is_none()
    }

    /// G(0) = N(0)/D(0).
    pub fn dc_gain(&self) -> Result<f64, LtiError> {
        let d0 = self.den.coeff(0);
        if d0 == 0.0 {
            return Err(LtiError::PoleAtOrigin);
        }
        Ok(self.num.coeff(0) / d0)
    }

    /// Steady-state error r − y to a unit step when `self` is the closed loop from r to y:
    /// 1 − T(0) by the final-value theorem, which needs T stable.
    pub fn step_error(&self) -> Result<f64, LtiError> {
        self.final_value().map(|y| 1.0 - y)
    }

    /// lim y(t) for a unit step input (final-value theorem; needs G stable).
    pub fn final_value(&self) -> Result<f64, LtiError> {
        if let Some(p) = self.unstable_pole() {
            return Err(LtiError::Unstable { re: p.re, im: p.im });
        }
        self.dc_gain()
    }

    /// Step response at one time t ≥ 0 (zero initial state, unit step at t = 0), exact up to
    /// rounding: see [`StepResponse`].
    pub fn step(&self, t: f64) -> Result<f64, LtiError> {
        StepResponse::new(self)?.at(t)
    }

    /// Step response at t = 0, dt, 2 dt, …, (n − 1) dt, by the exact discrete propagation
    /// x_{k+1} = Φ x_k + Γ (Φ = e^{A dt}, Γ = ∫₀^dt e^{Aτ} B dτ): no integration error, only
    /// rounding that grows about linearly with k.
    pub fn step_response(&self, dt: f64, n: usize) -> Result<Vec<f64>, LtiError> {
        let sr = StepResponse::new(self)?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(LtiError::BadTime(dt));
        }
        let (phi, gamma) = sr.propagator(dt);
        let mut x = DVector::<f64>::zeros(sr.order());
        let mut y = Vec::with_capacity(n);
        for _ in 0..n {
            y.push(sr.output(&x));
            x = &phi * &x + &gamma;
        }
        Ok(y)
    }
}

/// The controllable canonical realisation ẋ = A x + B u, y = C x + D u of a proper G, used for
/// the step response. With u = 1 from t = 0 and x(0) = 0, x(t) = ∫₀ᵗ e^{Aτ} B dτ, which is the top
/// right block of exp([[A, B], [0, 0]] t) (Van Loan). This is exact for any pole pattern —
/// repeated poles, poles at the origin — where partial fractions would need special cases.
pub struct StepResponse {
    a: DMatrix<f64>,
    b: DVector<f64>,
    c: DVector<f64>,
    d: f64,
}

impl StepResponse {
    /// The realisation of `g`; fails if `g` is improper or its denominator is zero.
    pub fn new(g: &TransferFunction) -> Result<Self, LtiError> {
        let den_deg = g.den.degree().ok_or(LtiError::ZeroDenominator)?;
        let num_deg = g.num.degree().unwrap_or(0);
        if num_deg > den_deg {
            return Err(LtiError::Improper {
                num: num_deg,
                den: den_deg,
            });
        }
        let n = den_deg;
        let lead = g.den.leading();
        let den: Vec<f64> = (0..=n).map(|k| g.den.coeff(k) / lead).collect();
        let num: Vec<f64> = (0..=n).map(|k| g.num.coeff(k) / lead).collect();
        // Direct feedthrough d = b_n; the strictly proper rest is (N − d D)/D.
        let d = num[n];
        let mut a = DMatrix::<f64>::zeros(n, n);
        for i in 0..n.saturating_sub(1) {
            a[(i, i + 1)] = 1.0;
        }
        for k in 0..n {
            a[(n - 1, k)] = -den[k];
        }
        let mut b = DVector::<f64>::zeros(n);
        if n > 0 {
            b[n - 1] = 1.0;
        }
        let c = DVector::from_iterator(n, (0..n).map(|k| num[k] - d * den[k]));
        Ok(Self { a, b, c, d })
    }

    /// State dimension (the denominator degree).
    pub fn order(&self) -> usize {
        self.b.len()
    }

    fn output(&self, x: &DVector<f64>) -> f64 {
        self.c.dot(x) + self.d
    }

    /// (e^{A t}, ∫₀ᵗ e^{Aτ} B dτ) from one exponential of the augmented matrix.
    fn propagator(&self, t: f64) -> (DMatrix<f64>, DVector<f64>) {
        let n = self.order();
        let mut m = DMatrix::<f64>::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&(&self.a * t));
        m.view_mut((0, n), (n, 1)).copy_from(&(&self.b * t));
        let e = m.exp();
        (
            e.view((0, 0), (n, n)).into_owned(),
            e.view((0, n), (n, 1)).column(0).into_owned(),
        )
    }

    /// y(t) for a unit step at t = 0.
    pub fn at(&self, t: f64) -> Result<f64, LtiError> {
        if !(t.is_finite() && t >= 0.0) {
            return Err(LtiError::BadTime(t));
        }
        if self.order() == 0 {
            return Ok(self.d);
        }
        let (_, x) = self.propagator(t);
        Ok(self.output(&x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Tolerances. The step response is one Padé(13) matrix exponential with scaling and squaring,
    // accurate to a few ulps times the norm of the (small, well-scaled) matrices here: 1e-12 on
    // unit-sized responses leaves a margin of about 1e3. Simple poles from the companion matrix
    // come out to about 1e-15 relative; a double pole is perturbed by about sqrt(eps) · |p|
    // ≈ 4e-8 (the root itself is that ill-conditioned), hence 1e-6 there.
    const STEP_TOL: f64 = 1e-12;
    const SIMPLE_POLE_TOL: f64 = 1e-12;
    const DOUBLE_POLE_TOL: f64 = 1e-6;

    fn tf(num_desc: &[f64], den_desc: &[f64]) -> TransferFunction {
        TransferFunction::new(
            Poly::from_descending(num_desc),
            Poly::from_descending(den_desc),
        )
        .unwrap()
    }

    fn assert_step(g: &TransferFunction, exact: impl Fn(f64) -> f64) {
        let dt = 0.01;
        let sampled = g.step_response(dt, 801).unwrap();
        for (k, y) in sampled.iter().enumerate() {
            let t = k as f64 * dt;
            // The propagated samples accumulate rounding over 800 steps: 1e-12 still holds.
            assert!(
                (y - exact(t)).abs() < STEP_TOL,
                "t = {t}: {y} vs {}",
                exact(t)
            );
        }
        for t in [0.0, 0.37, 1.0, 2.5, 7.9] {
            let y = g.step(t).unwrap();
            assert!(
                (y - exact(t)).abs() < STEP_TOL,
                "t = {t}: {y} vs {}",
                exact(t)
            );
        }
    }

    #[test]
    fn first_order_lag() {
        // 1/(0.5 s + 1): pole −2, y = 1 − e^{−2t}.
        let g = tf(&[1.0], &[0.5, 1.0]);
        let p = g.poles();
        assert_eq!(p.len(), 1);
        assert!((p[0] - Complex::new(-2.0, 0.0)).norm() < SIMPLE_POLE_TOL);
        let m = g.modes()[0];
        assert!((m.natural_frequency - 2.0).abs() < SIMPLE_POLE_TOL);
        assert!((m.damping_ratio - 1.0).abs() < SIMPLE_POLE_TOL);
        assert_eq!(g.dc_gain().unwrap(), 1.0);
        assert!(g.step_error().unwrap().abs() < 1e-15);
        assert_step(&g, |t| 1.0 - (-2.0 * t).exp());
    }

    #[test]
    fn underdamped_second_order() {
        // ω_n = 2, ζ = 0.5: 4/(s² + 2 s + 4), poles −1 ± j√3,
        // y = 1 − e^{−t} (cos √3 t + sin √3 t / √3).
        let g = tf(&[4.0], &[1.0, 2.0, 4.0]);
        let wd = 3f64.sqrt();
        let modes = g.modes();
        assert_eq!(modes.len(), 2);
        assert!((modes[0].pole - Complex::new(-1.0, -wd)).norm() < SIMPLE_POLE_TOL);
        assert!((modes[1].pole - Complex::new(-1.0, wd)).norm() < SIMPLE_POLE_TOL);
        for m in modes {
            assert!((m.natural_frequency - 2.0).abs() < SIMPLE_POLE_TOL);
            assert!((m.damping_ratio - 0.5).abs() < SIMPLE_POLE_TOL);
        }
        assert_step(&g, |t| {
            1.0 - (-t).exp() * ((wd * t).cos() + (wd * t).sin() / wd)
        });
    }

    #[test]
    fn critically_damped_second_order() {
        // 9/(s + 3)²: double pole −3, y = 1 − e^{−3t} (1 + 3t). Partial fractions would need the
        // repeated-pole case; the matrix exponential does not.
        let g = tf(&[9.0], &[1.0, 6.0, 9.0]);
        for m in g.modes() {
            assert!((m.pole - Complex::new(-3.0, 0.0)).norm() < DOUBLE_POLE_TOL);
            assert!((m.natural_frequency - 3.0).abs() < DOUBLE_POLE_TOL);
            assert!((m.damping_ratio - 1.0).abs() < DOUBLE_POLE_TOL);
        }
        assert_step(&g, |t| 1.0 - (-3.0 * t).exp() * (1.0 + 3.0 * t));
    }

    #[test]
    fn third_order_pid_loop() {
        // Plant 1/(s² + s), PID C = (5 s² + 11 s + 6)/s. Closed loop by hand:
        // T = (5 s² + 11 s + 6)/(s³ + 6 s² + 11 s + 6) = (5 s + 6)(s + 1)/((s + 1)(s + 2)(s + 3)),
        // Y = T/s has residues 1 at 0, 0 at −1, N(−2)/((−2)(−1)(1)) = 2 at −2 and
        // N(−3)/((−3)(−2)(−1)) = −3 at −3: y = 1 + 2 e^{−2t} − 3 e^{−3t} (y'(0) = 5 = K_d, the
        // derivative kick).
        let plant = tf(&[1.0], &[1.0, 1.0, 0.0]);
        let pid = tf(&[5.0, 11.0, 6.0], &[1.0, 0.0]);
        let t = pid.series(&plant).unity_feedback().unwrap();
        let den = t.den().scale(1.0 / t.den().leading());
        for (k, want) in [6.0, 11.0, 6.0, 1.0].iter().enumerate() {
            assert!((den.coeff(k) - want).abs() < 1e-15, "s^{k}");
        }
        let mut re: Vec<f64> = t.poles().iter().map(|p| p.re).collect();
        re.sort_by(f64::total_cmp);
        for (got, want) in re.iter().zip([-3.0, -2.0, -1.0]) {
            assert!(
                (got - want).abs() < SIMPLE_POLE_TOL * 10.0,
                "{got} vs {want}"
            );
        }
        assert!(t
            .poles()
            .iter()
            .all(|p| p.im.abs() < SIMPLE_POLE_TOL * 10.0));
        // Type-1 open loop (integrator): no steady-state step error.
        assert!(t.step_error().unwrap().abs() < 1e-15);
        assert_step(&t, |t| {
            1.0 + 2.0 * (-2.0 * t).exp() - 3.0 * (-3.0 * t).exp()
        });
    }

    #[test]
    fn integrator_ramps_and_has_no_dc_gain() {
        // 1/s: the step response is t; the pole at the origin makes the DC gain infinite.
        let g = tf(&[1.0], &[1.0, 0.0]);
        assert_step(&g, |t| t);
        assert_eq!(g.dc_gain(), Err(LtiError::PoleAtOrigin));
        assert!(matches!(g.final_value(), Err(LtiError::Unstable { .. })));
    }

    #[test]
    fn composition_matches_the_algebra() {
        let a = tf(&[1.0], &[1.0, 1.0]);
        let b = tf(&[2.0], &[1.0, 3.0]);
        let s = Complex::new(0.3, 0.7);
        let (ga, gb) = (a.eval(s), b.eval(s));
        assert!((a.series(&b).eval(s) - ga * gb).norm() < 1e-15);
        assert!((a.parallel(&b).eval(s) - (ga + gb)).norm() < 1e-15);
        assert!((a.feedback(&b).unwrap().eval(s) - ga / (1.0 + ga * gb)).norm() < 1e-15);
    }

    #[test]
    fn improper_and_degenerate_inputs_are_refused() {
        let pd = tf(&[2.0, 1.0], &[1.0]);
        assert_eq!(pd.step(1.0), Err(LtiError::Improper { num: 1, den: 0 }));
        assert_eq!(
            TransferFunction::new(Poly::constant(1.0), Poly::new(&[0.0, 0.0])),
            Err(LtiError::ZeroDenominator)
        );
        let g = tf(&[1.0], &[1.0, 1.0]);
        assert_eq!(g.step(-1.0), Err(LtiError::BadTime(-1.0)));
        assert!(matches!(g.step_response(f64::NAN, 3), Err(LtiError::BadTime(t)) if t.is_nan()));
    }

    #[test]
    fn static_gain_and_feedthrough() {
        // (s + 2)/(s + 1) = 1 + 1/(s + 1): y = 2 − e^{−t}, y(0) = 1 from the feedthrough.
        let g = tf(&[1.0, 2.0], &[1.0, 1.0]);
        assert_step(&g, |t| 2.0 - (-t).exp());
        assert_step(&TransferFunction::gain(3.0), |_| 3.0);
    }
}
