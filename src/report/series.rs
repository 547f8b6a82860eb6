//! Curves read off a trace for the report's figures, thinned to what a PNG can show.

use crate::record::Trace;
use nalgebra::Vector3;

/// At most this many points per curve: a 560-pixel panel cannot show more.
const MAX_POINTS: usize = 1500;

/// Degrees per radian, to scale angle curves.
pub const DEG: f64 = 180.0 / std::f64::consts::PI;

/// `(t, f(sample))` for the trace, thinned evenly (the last sample always kept).
pub fn curve(trace: &Trace, f: impl Fn(&crate::record::Sample) -> f64) -> Vec<(f64, f64)> {
    let n = trace.samples.len();
    let stride = n.div_ceil(MAX_POINTS).max(1);
    let mut out: Vec<(f64, f64)> = trace
        .samples
        .iter()
        .step_by(stride)
        .map(|s| (s.t, f(s)))
        .collect();
    if let Some(last) = trace.samples.last() {
        if !(n - 1).is_multiple_of(stride) {
            out.push((last.t, f(last)));
        }
    }
    out
}

/// Joint i's position times `scale` (DEG for a revolute joint a person reads).
pub fn q(trace: &Trace, i: usize, scale: f64) -> Vec<(f64, f64)> {
    curve(trace, |s| s.q[i] * scale)
}

/// `(t, q_ref_i · scale)` for the trace, thinned like [`curve`].
pub fn q_ref(trace: &Trace, i: usize, scale: f64) -> Vec<(f64, f64)> {
    curve(trace, |s| s.q_ref[i] * scale)
}

/// Tracking error e = q_ref − q of joint i, times `scale`.
pub fn error(trace: &Trace, i: usize, scale: f64) -> Vec<(f64, f64)> {
    curve(trace, |s| s.error(i) * scale)
}

/// `(t, τ_i)` for the trace (N m or N), thinned like [`curve`].
pub fn tau(trace: &Trace, i: usize) -> Vec<(f64, f64)> {
    curve(trace, |s| s.tau[i])
}

/// ee coordinate `axis` (0 = x, 1 = y, 2 = z), m.
pub fn ee(trace: &Trace, axis: usize) -> Vec<(f64, f64)> {
    curve(trace, |s| s.ee[axis])
}

/// f_w = n · f, the force the tool presses a surface of outward normal n with, N.
pub fn normal_force(trace: &Trace, n: &Vector3<f64>) -> Vec<(f64, f64)> {
    curve(trace, |s| n.dot(&s.force))
}

/// A recorded extra (parameter estimate, filter state...), if the trace has it.
pub fn extra(trace: &Trace, name: &str) -> Option<Vec<(f64, f64)>> {
    let index = trace
        .samples
        .first()?
        .extras
        .iter()
        .position(|(k, _)| k == name)?;
    Some(curve(trace, |s| {
        s.extras.get(index).map_or(f64::NAN, |(_, v)| *v)
    }))
}

/// The names of the extras starting with `prefix`.
pub fn extra_names(trace: &Trace, prefix: &str) -> Vec<String> {
    trace.samples.first().map_or_else(Vec::new, |s| {
        s.extras
            .iter()
            .filter(|(k, _)| k.starts_with(prefix))
            .map(|(k, _)| k.clone())
            .collect()
    })
}

/// Mean of `f` over the samples with t ≥ t_end − window.
pub fn tail_mean(trace: &Trace, window: f64, f: impl Fn(&crate::record::Sample) -> f64) -> f64 {
    let Some(last) = trace.samples.last() else {
        return f64::NAN;
    };
    let from = last.t - window;
    let (sum, count) = trace
        .samples
        .iter()
        .filter(|s| s.t >= from - 1e-12)
        .fold((0.0, 0usize), |(a, k), s| (a + f(s), k + 1));
    sum / count as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::Sample;

    fn trace(n: usize) -> Trace {
        let mut t = Trace::new("r", "analytic", vec!["j".into()]);
        for k in 0..n {
            let mut s = Sample::zeros(k as f64, 1);
            s.q[0] = k as f64;
            t.push(s).unwrap();
        }
        t
    }

    #[test]
    fn long_traces_are_thinned_but_keep_both_ends() {
        let c = q(&trace(10_001), 0, 1.0);
        assert!(c.len() <= MAX_POINTS + 1);
        assert_eq!(c.first(), Some(&(0.0, 0.0)));
        assert_eq!(c.last(), Some(&(10_000.0, 10_000.0)));
        assert_eq!(q(&trace(5), 0, 1.0).len(), 5);
    }

    #[test]
    fn tail_mean_averages_the_last_window() {
        assert_eq!(tail_mean(&trace(11), 2.0, |s| s.q[0]), 9.0);
    }
}
