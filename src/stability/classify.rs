//! The engine's outcome of one cell: does the contact force's oscillation die out or grow?
//!
//! The signal is |f(t)|, the magnitude of the contact force on the robot at the recorded
//! samples. Over a window, its *oscillation* is the peak-to-peak of its deviation from the
//! window's least-squares parabola in t (so a slow drift, such as a force integrator still
//! converging, or a settled offset, is not an oscillation). With D the run's duration, W₁ = [D/4,
//! D/2] (after the initial transient) and W₂ = [3D/4, D] (the last quarter), p₁ and p₂ their
//! oscillations and r = p₂ / p₁ the envelope ratio, a cell is
//!
//! - **unstable** when the run stopped (a blow-up, a state out of range), when the contact is
//!   lost (|f| = 0) at a sample of W₂ (the deviation left the contact the loop was linearised
//!   about), or when p₂ > F_floor and r > [`RATIO_THRESHOLD`] (the oscillation did not at least
//!   halve over half the run: growing, or a limit cycle);
//! - **stable** otherwise: p₂ ≤ [`FORCE_FLOOR`] (nothing left to see) or r ≤ the threshold.
//!
//! A linear mode that diverges without oscillating over a whole window would be missed; the
//! sampled loops mapped here lose stability through complex or negative-real poles, whose
//! force oscillates.

use crate::record::{RunStatus, Trace};

/// r above this, with p₂ above the floor, is unstable.
pub const RATIO_THRESHOLD: f64 = 0.5;

/// The oscillation (N) under which the last quarter counts as settled whatever the ratio.
pub const FORCE_FLOOR: f64 = 1e-3;

/// What the engine did in one cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Stable by the rule above.
    pub stable: bool,
    /// r = p₂ / p₁ (infinite when p₁ = 0 < p₂, NaN when the run stopped before W₂ or both are 0).
    pub envelope_ratio: f64,
    /// p₂, N.
    pub last_oscillation: f64,
    /// The run stopped before its duration (then it is unstable).
    pub stopped: bool,
    /// The contact force was zero at a sample of the last quarter (then it is unstable).
    pub contact_lost: bool,
}

/// The peak-to-peak of the deviation of (t, y) from its least-squares parabola (0 for fewer than
/// 4 points).
pub fn detrended_peak_to_peak(points: &[(f64, f64)]) -> f64 {
    if points.len() < 4 {
        return 0.0;
    }
    // Centred and scaled time keeps the normal equations well conditioned.
    let (t0, t1) = (points[0].0, points[points.len() - 1].0);
    let (mid, half) = ((t0 + t1) / 2.0, ((t1 - t0) / 2.0).max(f64::MIN_POSITIVE));
    let mut ata = nalgebra::Matrix3::<f64>::zeros();
    let mut aty = nalgebra::Vector3::<f64>::zeros();
    for &(t, y) in points {
        let s = (t - mid) / half;
        let row = nalgebra::Vector3::new(1.0, s, s * s);
        ata += row * row.transpose();
        aty += row * y;
    }
    let coef = ata
        .cholesky()
        .map(|c| c.solve(&aty))
        .unwrap_or_else(nalgebra::Vector3::zeros);
    let (lo, hi) = points
        .iter()
        .map(|&(t, y)| {
            let s = (t - mid) / half;
            y - coef[0] - coef[1] * s - coef[2] * s * s
        })
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
            (lo.min(r), hi.max(r))
        });
    hi - lo
}

/// Classifies (t, |f|) samples of a run of `duration` that stopped or not.
pub fn classify_force(samples: &[(f64, f64)], duration: f64, stopped: bool) -> Outcome {
    let window = |a: f64, b: f64| -> Vec<(f64, f64)> {
        samples
            .iter()
            .copied()
            .filter(|(t, _)| *t >= a * duration && *t <= b * duration)
            .collect()
    };
    let p1 = detrended_peak_to_peak(&window(0.25, 0.5));
    let last = window(0.75, 1.0);
    let p2 = detrended_peak_to_peak(&last);
    let contact_lost = last.iter().any(|(_, f)| *f == 0.0);
    let envelope_ratio = if p2 == 0.0 && p1 == 0.0 {
        f64::NAN
    } else {
        p2 / p1
    };
    let settled = p2 <= FORCE_FLOOR || envelope_ratio <= RATIO_THRESHOLD;
    Outcome {
        stable: !stopped && !contact_lost && settled,
        envelope_ratio: if stopped && p2 == 0.0 {
            f64::NAN
        } else {
            envelope_ratio
        },
        last_oscillation: p2,
        stopped,
        contact_lost,
    }
}

/// Classifies a recorded run of `duration` by its contact force.
pub fn classify(trace: &Trace, duration: f64) -> Outcome {
    let samples: Vec<(f64, f64)> = trace
        .samples
        .iter()
        .map(|s| (s.t, s.force.norm()))
        .collect();
    let stopped = matches!(trace.status, RunStatus::Stopped { .. });
    classify_force(&samples, duration, stopped)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ringing(rate: f64, offset_slope: f64) -> Vec<(f64, f64)> {
        (0..=2000)
            .map(|i| {
                let t = i as f64 * 1e-3;
                (
                    t,
                    5.0 + offset_slope * t + (rate * t).exp() * (60.0 * t).sin(),
                )
            })
            .collect()
    }

    #[test]
    fn a_decaying_ring_is_stable_and_a_growing_one_is_not() {
        let decaying = classify_force(&ringing(-3.0, 0.0), 2.0, false);
        assert!(decaying.stable, "{decaying:?}");
        // e^{-3 · 1 s}: the envelope ratio between windows half the run apart.
        assert!((decaying.envelope_ratio - (-3.0f64).exp()).abs() < 0.02);
        let growing = classify_force(&ringing(1.0, 0.0), 2.0, false);
        assert!(
            !growing.stable && growing.envelope_ratio > 2.0,
            "{growing:?}"
        );
        // A limit cycle (constant amplitude) is not stable.
        assert!(!classify_force(&ringing(0.0, 0.0), 2.0, false).stable);
    }

    #[test]
    fn a_drift_is_not_an_oscillation_and_a_stop_is_unstable() {
        let drift: Vec<(f64, f64)> = (0..=2000)
            .map(|i| (i as f64 * 1e-3, 5.0 - 2.0 * (-0.1 * i as f64 * 1e-3).exp()))
            .collect();
        let o = classify_force(&drift, 2.0, false);
        assert!(o.stable && o.last_oscillation < FORCE_FLOOR, "{o:?}");
        let stopped = classify_force(&ringing(-3.0, 0.0)[..600], 2.0, true);
        assert!(!stopped.stable && stopped.stopped && stopped.envelope_ratio.is_nan());
        let parabola: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, 1.0 + (i * i) as f64)).collect();
        assert!(detrended_peak_to_peak(&parabola) < 1e-9);
        let mut lost = ringing(-3.0, 0.0);
        lost[1900].1 = 0.0;
        let o = classify_force(&lost, 2.0, false);
        assert!(!o.stable && o.contact_lost, "{o:?}");
    }
}
