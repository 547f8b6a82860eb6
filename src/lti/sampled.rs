//! Sampled loops: a mass on a spring driven through a zero-order hold by a PD law computed at
//! period T from samples `delay` periods old, as armlab's run does with `plant.control_period`
//! (and sensor delays): the exact discretisation of the plant over one period, the closed loop's
//! transition matrix, its spectral radius and the critical proportional gain.
//!
//! The plant is m ẍ + c ẋ + k x = u along one axis (for scara3's quill pressing a spring plate:
//! m the quill's task mass, k and c the plate's stiffness and damping). The law is
//! u_j = −K_P x_{j−d} − K_D ẋ_{j−d} during period j (the measured position and velocity of d
//! periods before, held for the period). Deviations from the equilibrium obey the same equations,
//! so a reference and gravity compensation drop out of the stability question.
//!
//! ```
//! use armlab::lti::sampled::{critical_kp, SampledPd, SpringMass};
//!
//! let quill = SpringMass { mass: 0.1, damping: 0.0, stiffness: 1e4 };
//! // 1 ms control, K_D = 2 N s/m, the law acting on the newest sample.
//! let kc = critical_kp(&quill, 2.0, 1e-3, 0).unwrap();
//! assert!(SampledPd { kp: 0.99 * kc, kd: 2.0, period: 1e-3, delay: 0 }.is_stable(&quill));
//! assert!(!SampledPd { kp: 1.01 * kc, kd: 2.0, period: 1e-3, delay: 0 }.is_stable(&quill));
//! ```

use nalgebra::{DMatrix, Matrix2, Matrix3, Vector2};

/// m ẍ + c ẋ + k x = u: kg (or kg m² for a rotation), N s/m, N/m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringMass {
    /// Moving mass, kg.
    pub mass: f64,
    /// Viscous damping c, N s/m.
    pub damping: f64,
    /// Spring stiffness k, N/m.
    pub stiffness: f64,
}

impl SpringMass {
    /// The exact zero-order-hold discretisation over `period` T: s_{j+1} = Φ s_j + Γ u_j with
    /// s = (x, ẋ), from the exponential of the augmented matrix [[A, B], [0, 0]] T.
    pub fn discretise(&self, period: f64) -> (Matrix2<f64>, Vector2<f64>) {
        let m = self.mass;
        #[rustfmt::skip]
        let augmented = Matrix3::new(
            0.0, 1.0, 0.0,
            -self.stiffness / m, -self.damping / m, 1.0 / m,
            0.0, 0.0, 0.0,
        ) * period;
        let e = augmented.exp();
        let phi = Matrix2::new(e[(0, 0)], e[(0, 1)], e[(1, 0)], e[(1, 1)]);
        (phi, Vector2::new(e[(0, 2)], e[(1, 2)]))
    }
}

/// A PD law sampled at `period` T (s) from measurements `delay` periods old, its output held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledPd {
    /// Proportional gain K_P, N/m.
    pub kp: f64,
    /// Derivative gain K_D, N s/m.
    pub kd: f64,
    /// Control period T, s.
    pub period: f64,
    /// Measurement delay d, whole control periods.
    pub delay: usize,
}

impl SampledPd {
    /// The closed loop's transition matrix over one period, of size 2 + d: the state is
    /// (x_j, ẋ_j, u_j, …, u_{j+d−1}), the plant's state and the d outputs already computed and
    /// waiting to be applied.
    pub fn closed_loop(&self, plant: &SpringMass) -> DMatrix<f64> {
        let (phi, gamma) = plant.discretise(self.period);
        let d = self.delay;
        let n = 2 + d;
        let mut a = DMatrix::zeros(n, n);
        for r in 0..2 {
            for c in 0..2 {
                a[(r, c)] = phi[(r, c)];
            }
        }
        if d == 0 {
            for r in 0..2 {
                a[(r, 0)] -= gamma[r] * self.kp;
                a[(r, 1)] -= gamma[r] * self.kd;
            }
            return a;
        }
        // The output applied now was computed d periods ago; the queue moves up by one.
        a[(0, 2)] = gamma[0];
        a[(1, 2)] = gamma[1];
        for i in 0..d - 1 {
            a[(2 + i, 3 + i)] = 1.0;
        }
        a[(n - 1, 0)] = -self.kp;
        a[(n - 1, 1)] = -self.kd;
        a
    }

    /// The largest modulus of the closed loop's eigenvalues: below 1, the loop is stable.
    pub fn spectral_radius(&self, plant: &SpringMass) -> f64 {
        self.closed_loop(plant)
            .complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max)
    }

    /// True when every eigenvalue of the closed loop lies strictly inside the unit circle.
    pub fn is_stable(&self, plant: &SpringMass) -> bool {
        self.spectral_radius(plant) < 1.0
    }
}

/// Why no critical gain could be found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SampledError {
    /// The loop is unstable already at K_P = 0 with this K_D (the derivative gain alone is too
    /// large for the period).
    #[error(
        "the sampled loop is unstable for every K_P >= 0 with K_D = {kd} N s/m at T = {period} s"
    )]
    UnstableAtZero {
        /// Derivative gain, N s/m.
        kd: f64,
        /// Control period, s.
        period: f64,
    },
    /// No instability up to an absurd gain (a plant or period without a limit).
    #[error("the sampled loop stays stable up to K_P = {kp:e} N/m")]
    NoLimit {
        /// The largest gain tried, N/m.
        kp: f64,
    },
}

/// The relative resolution of [`critical_kp`]'s bisection.
pub const CRITICAL_GAIN_RESOLUTION: f64 = 1e-10;

/// The proportional gain at which the sampled loop's spectral radius reaches 1 (the loop is
/// stable below it and unstable above), for the given K_D, period and delay, by doubling and then
/// bisection to a relative [`CRITICAL_GAIN_RESOLUTION`].
pub fn critical_kp(
    plant: &SpringMass,
    kd: f64,
    period: f64,
    delay: usize,
) -> Result<f64, SampledError> {
    let stable = |kp: f64| {
        SampledPd {
            kp,
            kd,
            period,
            delay,
        }
        .is_stable(plant)
    };
    if !stable(0.0) {
        return Err(SampledError::UnstableAtZero { kd, period });
    }
    stability_limit(plant.stiffness.max(1.0), 1e15, stable)
        .ok_or(SampledError::NoLimit { kp: 1e15 })
}

/// The gain at which `stable` turns false, for a loop stable at 0: doubling from `start` until
/// it does (`None` past `max`), then bisection to a relative [`CRITICAL_GAIN_RESOLUTION`].
pub(crate) fn stability_limit(start: f64, max: f64, stable: impl Fn(f64) -> bool) -> Option<f64> {
    let (mut lo, mut hi) = (0.0, start);
    while stable(hi) {
        lo = hi;
        hi *= 2.0;
        if hi > max {
            return None;
        }
    }
    while hi - lo > CRITICAL_GAIN_RESOLUTION * hi {
        let mid = 0.5 * (lo + hi);
        if stable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    const QUILL: SpringMass = SpringMass {
        mass: 0.1,
        damping: 0.0,
        stiffness: 1e4,
    };

    #[test]
    fn the_discretisation_is_the_exact_flow_of_the_free_oscillator() {
        // Undamped, no input: Φ rotates (x, ẋ/ω) by ωT.
        let (phi, gamma) = QUILL.discretise(1e-3);
        let w = (QUILL.stiffness / QUILL.mass).sqrt();
        let (c, s) = ((w * 1e-3).cos(), (w * 1e-3).sin());
        assert!((phi - Matrix2::new(c, s / w, -w * s, c)).amax() < 1e-12);
        // A constant force u gives the static deflection u/k once the oscillation is averaged:
        // Γ = ((1 − cos ωT)/k, sin(ωT)/(m ω)).
        let expected = Vector2::new((1.0 - c) / QUILL.stiffness, s / (QUILL.mass * w));
        assert!((gamma - expected).amax() < 1e-15);
    }

    #[test]
    fn a_fast_sampled_pd_tends_to_the_continuous_loop() {
        // Continuous m ẍ + K_D ẋ + (k + K_P) x = 0 is stable for every K_P: the critical gain
        // grows without bound as T → 0 (here at least × 10 per decade of T).
        let coarse = critical_kp(&QUILL, 2.0, 1e-3, 0).unwrap();
        let fine = critical_kp(&QUILL, 2.0, 1e-4, 0).unwrap();
        assert!(fine > 10.0 * coarse, "{coarse} {fine}");
    }

    #[test]
    fn a_period_of_delay_lowers_the_critical_gain() {
        let now = critical_kp(&QUILL, 2.0, 1e-3, 0).unwrap();
        let late = critical_kp(&QUILL, 2.0, 1e-3, 1).unwrap();
        let later = critical_kp(&QUILL, 2.0, 1e-3, 2).unwrap();
        assert!(late < now && later < late, "{now} {late} {later}");
    }

    #[test]
    fn the_plate_case_of_the_docs() {
        // docs/interaction_control.md: K = 1e4 N/m, c = 20 N s/m, K_D = 10, T = 2 ms (an
        // independent evaluation with numpy gave 32 536 and 10 343 N/m).
        let plate = SpringMass {
            damping: 20.0,
            ..QUILL
        };
        let now = critical_kp(&plate, 10.0, 2e-3, 0).unwrap();
        let late = critical_kp(&plate, 10.0, 2e-3, 1).unwrap();
        assert!((now - 32536.1).abs() < 0.5, "{now}");
        assert!((late - 10342.6).abs() < 0.5, "{late}");
    }

    #[test]
    fn the_spectral_radius_crosses_one_at_the_critical_gain() {
        let kc = critical_kp(&QUILL, 2.0, 1e-3, 1).unwrap();
        let at = |kp: f64| {
            SampledPd {
                kp,
                kd: 2.0,
                period: 1e-3,
                delay: 1,
            }
            .spectral_radius(&QUILL)
        };
        assert!((at(kc) - 1.0).abs() < 1e-8, "{}", at(kc));
        assert!(at(0.9 * kc) < 1.0 && at(1.1 * kc) > 1.0);
    }

    #[test]
    fn a_derivative_gain_too_large_for_the_period_is_unstable_at_zero() {
        // Sampled damping alone diverges when K_D T / m is large (beyond about 2).
        assert!(matches!(
            critical_kp(&QUILL, 1e3, 1e-3, 0),
            Err(SampledError::UnstableAtZero { .. })
        ));
    }
}
