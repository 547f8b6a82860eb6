//! Seed 000's linearisation: the step-response figures of merit a second-order system
//! ω_n²/(s² + 2ζω_n s + ω_n²) is predicted to have, and the same figures measured on a sampled
//! response, so the two can be set side by side.

/// Predicted figures of an underdamped (0 < ζ < 1) second-order step response, with the seed's
/// formulas (§5 (4)): t_p = π/ω_d, t_r = (π − φ)/ω_d with φ = atan(√(1 − ζ²)/ζ) (the first time
/// the response reaches its final value, 0–100 % rise), t_s = 4/(ζ ω_n) (the 2 % envelope rule)
/// and the overshoot e^{−ζπ/√(1 − ζ²)}, a fraction of the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SecondOrderPrediction {
    /// Damping ratio ζ.
    pub zeta: f64,
    /// Natural frequency ω_n, rad/s.
    pub omega_n: f64,
    /// Peak time t_p, s.
    pub peak_time: f64,
    /// Rise time t_r (0–100 %), s.
    pub rise_time: f64,
    /// Settling time t_s (2 % envelope rule), s.
    pub settling_time: f64,
    /// Overshoot, a fraction of the step.
    pub overshoot: f64,
}

impl SecondOrderPrediction {
    /// `None` unless 0 < ζ < 1 and ω_n > 0 (no peak and no overshoot otherwise).
    pub fn new(zeta: f64, omega_n: f64) -> Option<Self> {
        if !(zeta > 0.0 && zeta < 1.0 && omega_n > 0.0 && omega_n.is_finite()) {
            return None;
        }
        let root = (1.0 - zeta * zeta).sqrt();
        let wd = omega_n * root;
        let phi = (root / zeta).atan();
        Some(Self {
            zeta,
            omega_n,
            peak_time: std::f64::consts::PI / wd,
            rise_time: (std::f64::consts::PI - phi) / wd,
            settling_time: 4.0 / (zeta * omega_n),
            overshoot: (-zeta * std::f64::consts::PI / root).exp(),
        })
    }
}

/// Figures measured on a sampled step response y(t_k), relative to its final value y_f and start
/// y_0 (so an error decaying from 1° to 0 is measured as well as a step from 0 to 1). Times are
/// sample instants: each is within one sample period of the continuous one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepMetrics {
    /// Time of the largest excursion beyond y_f (`None` without overshoot).
    pub peak_time: Option<f64>,
    /// First time the response reaches y_f (`None` if it never does).
    pub rise_time: Option<f64>,
    /// First time after which |y − y_f| stays within `band` · |y_f − y_0| (`None` if the last sample
    /// is outside the band).
    pub settling_time: Option<f64>,
    /// Largest excursion beyond y_f as a fraction of |y_f − y_0| (0 without overshoot).
    pub overshoot: f64,
}

impl StepMetrics {
    /// Measures `y` sampled at `t` (same length, at least two samples, t increasing) against
    /// `final_value`, with a settling band of `band` (0.02 for the 2 % rule). `None` if the inputs
    /// do not allow a measurement (lengths differ, fewer than two samples, or y_f = y_0).
    pub fn measure(t: &[f64], y: &[f64], final_value: f64, band: f64) -> Option<Self> {
        if t.len() != y.len() || t.len() < 2 {
            return None;
        }
        let span = final_value - y[0];
        if span == 0.0 || !span.is_finite() {
            return None;
        }
        // Progress from 0 at the start to 1 at the final value, whatever the step's sign.
        let progress = |v: f64| (v - y[0]) / span;
        let rise_time = y.iter().position(|&v| progress(v) >= 1.0).map(|k| t[k]);
        let (k_peak, peak) = y.iter().enumerate().map(|(k, &v)| (k, progress(v))).fold(
            (0, f64::NEG_INFINITY),
            |best, cur| if cur.1 > best.1 { cur } else { best },
        );
        let overshoot = (peak - 1.0).max(0.0);
        let peak_time = (overshoot > 0.0).then(|| t[k_peak]);
        let outside = |v: f64| (progress(v) - 1.0).abs() > band;
        let settling_time = match y.iter().rposition(|&v| outside(v)) {
            None => Some(t[0]),
            Some(k) if k + 1 < y.len() => Some(t[k + 1]),
            Some(_) => None,
        };
        Some(Self {
            peak_time,
            rise_time,
            settling_time,
            overshoot,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::{Poly, TransferFunction};

    #[test]
    fn prediction_matches_the_closed_forms() {
        // ζ = 0.5, ω_n = 2: ω_d = √3, φ = 60°, t_p = π/√3, t_r = (2π/3)/√3, t_s = 4,
        // overshoot e^{−π/√3} = 0.16303.
        let p = SecondOrderPrediction::new(0.5, 2.0).unwrap();
        let wd = 3f64.sqrt();
        assert!((p.peak_time - std::f64::consts::PI / wd).abs() < 1e-15);
        assert!((p.rise_time - 2.0 * std::f64::consts::PI / 3.0 / wd).abs() < 1e-15);
        assert!((p.settling_time - 4.0).abs() < 1e-15);
        assert!((p.overshoot - (-std::f64::consts::PI / wd).exp()).abs() < 1e-15);
        assert!(SecondOrderPrediction::new(1.0, 2.0).is_none());
        assert!(SecondOrderPrediction::new(0.5, 0.0).is_none());
    }

    #[test]
    fn measured_figures_agree_with_the_prediction_on_an_exact_response() {
        // 4/(s² + 2 s + 4) sampled every 0.1 ms by the exact step response: t_p and t_r are
        // exact properties of this system, so they agree to one sample; the true 2 % settling
        // time lies under the envelope bound −ln(0.02 √(1 − ζ²))/(ζ ω_n) = 4.056 s and is
        // what the 4/(ζ ω_n) = 4 s rule approximates.
        let g = TransferFunction::new(Poly::constant(4.0), Poly::new(&[4.0, 2.0, 1.0])).unwrap();
        let dt = 1e-4;
        let n = 80_001;
        let y = g.step_response(dt, n).unwrap();
        let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let m = StepMetrics::measure(&t, &y, 1.0, 0.02).unwrap();
        let p = SecondOrderPrediction::new(0.5, 2.0).unwrap();
        assert!((m.peak_time.unwrap() - p.peak_time).abs() <= dt);
        assert!((m.rise_time.unwrap() - p.rise_time).abs() <= dt);
        // The sampled peak is within (dt)² · |ÿ|/2 ≈ 2e-8 of the true one.
        assert!((m.overshoot - p.overshoot).abs() < 1e-7);
        let envelope = -(0.02 * 0.75f64.sqrt()).ln() / 1.0;
        let ts = m.settling_time.unwrap();
        assert!(ts <= envelope + dt && ts > 0.5 * p.settling_time, "{ts}");
    }

    #[test]
    fn a_decaying_error_is_measured_like_a_step() {
        // e(t) = e^{−t} from 1 to 0: no overshoot, never reaches 0 in finite time, settles into
        // 2 % at t = ln 50 = 3.912 s.
        let dt = 1e-3;
        let t: Vec<f64> = (0..10_001).map(|k| k as f64 * dt).collect();
        let y: Vec<f64> = t.iter().map(|t| (-t).exp()).collect();
        let m = StepMetrics::measure(&t, &y, 0.0, 0.02).unwrap();
        assert_eq!(m.overshoot, 0.0);
        assert_eq!(m.peak_time, None);
        assert_eq!(m.rise_time, None);
        assert!((m.settling_time.unwrap() - 50f64.ln()).abs() <= dt);
        assert!(StepMetrics::measure(&t[..1], &y[..1], 0.0, 0.02).is_none());
    }
}
