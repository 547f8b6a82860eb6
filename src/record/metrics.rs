//! Performance figures of a run: pure functions over the recorded signals, and the online
//! accumulator a run feeds sample by sample.
//!
//! Per channel (a joint, or a Cartesian axis), with y the output, r the reference and
//! e = r − y the tracking error, all sampled at times t:
//!
//! - **step** s = r(t_end) − y(t_0): from the initial value to the final reference.
//! - **steady-state error**: mean of e over the samples in the last 10 % of the run's time span.
//! - **RMS error**: √(mean e²) over every sample (the samples are uniform in time, so this is the
//!   time RMS).
//! - **overshoot**: max over the run of (y − r(t_end)) / s, the excursion past the final
//!   reference in the direction of the step as a fraction of the step; 0 if y never passes it.
//! - **settling time** (2 %): the last time |e| leaves the band 0.02 |s|, measured from t_0 and
//!   interpolated linearly between the two samples that straddle the band edge; 0 if |e| is inside
//!   the band from the start; `None` if |e| is still outside at the end of the run.
//! - **zero step**: when |s| is at round-off level (≤ 1e-12 · max(1, |y_0|, |r_end|)), there is
//!   no step to relate to: overshoot is 0 and settling time is `None` ("not applicable"). The
//!   step is reported alongside so `None` can be told apart from "did not settle".
//!
//! Non-finite samples propagate into the means as NaN (written as JSON null), so a run that blew
//! up cannot look good.
//!
//! A run computes these online ([`OnlineMetrics`]): a few scalars per joint, never the samples,
//! measured against the run's plan (the reference at the planned final step, the planned last
//! 10 % as the steady-state window). A run that reaches its end gets exactly (bit for bit) what
//! the formulas above give over its whole record. A run that stops early is measured against the
//! run it was meant to be: its step, overshoot and settling band use the planned final reference,
//! its steady-state error averages the samples it recorded inside the planned window (NaN, null
//! in JSON, if it stopped before that window opened), and RMS, settling time and peak torque
//! cover what it recorded. [`Metrics::from_trace`] measures a trace against its own last sample.

use super::Trace;
use serde::Serialize;

/// Half-width of the settling band as a fraction of the step.
pub const SETTLING_BAND: f64 = 0.02;
/// Fraction of the run, at its end, over which the steady-state error is averaged.
pub const STEADY_STATE_FRACTION: f64 = 0.1;

/// Mean of `e` over the samples whose time lies in the last [`STEADY_STATE_FRACTION`] of the span
/// of `t` (at least the last sample). NaN for an empty signal.
pub fn steady_state_error(t: &[f64], e: &[f64]) -> f64 {
    let (Some(&t0), Some(&t1)) = (t.first(), t.last()) else {
        return f64::NAN;
    };
    let cut = window_start(t0, t1);
    let tail: Vec<f64> = t
        .iter()
        .zip(e)
        .filter(|(&ti, _)| ti >= cut)
        .map(|(_, &ei)| ei)
        .collect();
    mean(&tail)
}

/// Start of the steady-state window of a run spanning `t0` to `t1`: the last
/// [`STEADY_STATE_FRACTION`] of the span, with a hair of slack so that a sample sitting exactly
/// on the boundary is counted despite round-off in k·dt.
pub fn window_start(t0: f64, t1: f64) -> f64 {
    let span = t1 - t0;
    t1 - STEADY_STATE_FRACTION * span - 1e-9 * span.abs()
}

/// Root mean square of `e`; NaN for an empty signal.
pub fn rms(e: &[f64]) -> f64 {
    if e.is_empty() {
        return f64::NAN;
    }
    (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
}

/// Largest |x|; NaN if any sample is NaN, 0 for an empty signal.
pub fn peak_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0_f64, |m, v| {
        if v.is_nan() || m.is_nan() {
            f64::NAN
        } else {
            m.max(v.abs())
        }
    })
}

/// Whether a step from `y0` to `r_end` is too small to be a step (round-off level).
pub fn is_zero_step(y0: f64, r_end: f64) -> bool {
    (r_end - y0).abs() <= 1e-12 * 1f64.max(y0.abs()).max(r_end.abs())
}

/// Overshoot of `y` past `r_end` as a fraction of the step from `y0`; 0 for a zero step.
pub fn overshoot(y: &[f64], y0: f64, r_end: f64) -> f64 {
    if is_zero_step(y0, r_end) {
        return 0.0;
    }
    let step = r_end - y0;
    y.iter()
        .map(|&yi| (yi - r_end) / step)
        .fold(0.0_f64, |m, v| if v.is_nan() { f64::NAN } else { m.max(v) })
}

/// Settling time of the error `e` (sampled at `t`) into the band `band` around 0, measured from
/// `t[0]`: see the module docs. `None` if `e` is outside the band at the last sample or the
/// signal is empty.
pub fn settling_time_into_band(t: &[f64], e: &[f64], band: f64) -> Option<f64> {
    let t0 = *t.first()?;
    let outside = |x: f64| x.abs() > band || x.is_nan();
    let Some(k) = e.iter().rposition(|&x| outside(x)) else {
        return Some(0.0);
    };
    if k + 1 >= e.len() {
        return None;
    }
    // |e| goes from above the band at k to inside at k + 1: interpolate the crossing.
    let (a, b) = (e[k].abs(), e[k + 1].abs());
    let frac = if a.is_finite() && a > b {
        (a - band) / (a - b)
    } else {
        1.0
    };
    Some(t[k] + frac.clamp(0.0, 1.0) * (t[k + 1] - t[k]) - t0)
}

/// The 2 % settling time of a channel with error `e` after a step `step`; `None` for a zero step
/// (see the module docs) or if it never settles.
pub fn settling_time(t: &[f64], e: &[f64], y0: f64, r_end: f64) -> Option<f64> {
    if is_zero_step(y0, r_end) {
        return None;
    }
    settling_time_into_band(t, e, SETTLING_BAND * (r_end - y0).abs())
}

fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    x.iter().sum::<f64>() / x.len() as f64
}

/// Every figure of one channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChannelMetrics {
    /// s = r(t_end) − y(t_0), the step the overshoot and settling time refer to.
    pub step: f64,
    /// Mean of e over the last 10 % of the run's time span.
    pub steady_state_error: f64,
    /// √(mean e²) over every sample.
    pub rms_error: f64,
    /// Largest excursion past r(t_end) in the step's direction, a fraction of the step (0 if none).
    pub overshoot: f64,
    /// 2 % settling time from the first sample, s; `None` for a zero step or if it never settles.
    pub settling_time: Option<f64>,
}

impl ChannelMetrics {
    /// Figures of output `y` against reference `r`, both sampled at `t`: the samples fed to the
    /// same accumulator a run uses, measured against the last sample.
    pub fn of(t: &[f64], y: &[f64], r: &[f64]) -> Self {
        let (Some(&t0), Some(&t1), Some(&r_end)) = (t.first(), t.last(), r.last()) else {
            return ChannelAccumulator::new(f64::NAN).finish();
        };
        let cut = window_start(t0, t1);
        let mut c = ChannelAccumulator::new(r_end);
        for ((&ti, &yi), &ri) in t.iter().zip(y).zip(r) {
            c.push(ti, yi, ri, ti >= cut);
        }
        c.finish()
    }
}

/// The run's figures, one entry per joint (e = q_ref − q), plus peak torques and the final contact
/// force. Serialized as-is into the summary's `metrics`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// r(t_end) − q(t_0) per joint, the step that overshoot and settling time refer to.
    pub step: Vec<f64>,
    /// Mean of e over the last 10 % of the run's time span, per joint (rad or m).
    pub steady_state_error: Vec<f64>,
    /// √(mean e²) over every sample, per joint (rad or m).
    pub rms_error: Vec<f64>,
    /// Overshoot per joint, a fraction of the step (0 if the joint never passes the final
    /// reference).
    pub overshoot: Vec<f64>,
    /// s from the first sample; `None` (null): zero step or not settled by the end of the run.
    pub settling_time: Vec<Option<f64>>,
    /// max |τ_i| over the run, N m or N.
    pub peak_tau: Vec<f64>,
    /// Contact force on the robot at the last sample, world frame, N (NaN if no samples).
    pub final_force: [f64; 3],
}

impl Metrics {
    /// The joint-space figures of `trace`, measured against its own last sample (its final
    /// reference and time): [`OnlineMetrics`] fed the whole trace.
    pub fn from_trace(trace: &Trace) -> Self {
        let n = trace.dof();
        let (t_end, r_end) = match trace.samples.last() {
            Some(s) => (
                s.t,
                (0..n)
                    .map(|i| s.q_ref.get(i).copied().unwrap_or(f64::NAN))
                    .collect(),
            ),
            None => (f64::NAN, vec![f64::NAN; n]),
        };
        let mut online = OnlineMetrics::new(t_end, &r_end);
        for s in &trace.samples {
            online.push(s);
        }
        online.finish()
    }
}

/// The figures of one channel, accumulated sample by sample in a few scalars (no samples kept).
///
/// Everything is measured against the planned end of the run, given up front: the final
/// reference `r_end` (the step and the settling band depend on it) and the final time (the
/// steady-state window is the last [`STEADY_STATE_FRACTION`] of the planned span). For a run that
/// reaches its end these are its last sample's values, and every figure equals the one
/// [`ChannelMetrics::of`] computes from the whole signal, bit for bit (same operations in the same
/// order). A run that stops early is measured against the run it was meant to be: its step and
/// settling band use the planned final reference, its steady-state error averages the samples
/// it recorded inside the planned window (NaN, written as null, if it stopped before the window
/// opened), and RMS, overshoot, settling time and peak torque cover the samples it recorded.
#[derive(Debug, Clone)]
struct ChannelAccumulator {
    r_end: f64,
    /// y and t of the first sample.
    first: Option<(f64, f64)>,
    band: f64,
    sum_sq: f64,
    count: usize,
    tail_sum: f64,
    tail_count: usize,
    /// Extremes of y since the last NaN y (the overshoot is monotone in y), and whether the
    /// latest y was NaN / any y was NaN: the fold of [`overshoot`] restarts after a NaN.
    y_max: f64,
    y_min: f64,
    y_seen: bool,
    last_y_nan: bool,
    any_y_nan: bool,
    /// (t, e) of the latest sample outside the settling band, and of the sample after it.
    last_outside: Option<(f64, f64)>,
    after_outside: Option<(f64, f64)>,
}

/// The `0.0` that `Iterator::sum` starts from, so that running sums match it bit for bit.
fn sum_start() -> f64 {
    std::iter::empty::<f64>().sum()
}

impl ChannelAccumulator {
    fn new(r_end: f64) -> Self {
        Self {
            r_end,
            first: None,
            band: f64::NAN,
            sum_sq: sum_start(),
            count: 0,
            tail_sum: sum_start(),
            tail_count: 0,
            y_max: f64::NAN,
            y_min: f64::NAN,
            y_seen: false,
            last_y_nan: false,
            any_y_nan: false,
            last_outside: None,
            after_outside: None,
        }
    }

    fn push(&mut self, t: f64, y: f64, r: f64, in_tail: bool) {
        let (y0, _) = *self.first.get_or_insert((y, t));
        if self.count == 0 {
            self.band = SETTLING_BAND * (self.r_end - y0).abs();
        }
        let e = r - y;
        self.sum_sq += e * e;
        self.count += 1;
        if in_tail {
            self.tail_sum += e;
            self.tail_count += 1;
        }
        if y.is_nan() {
            self.last_y_nan = true;
            self.any_y_nan = true;
            self.y_seen = false;
        } else {
            self.last_y_nan = false;
            if self.y_seen {
                self.y_max = self.y_max.max(y);
                self.y_min = self.y_min.min(y);
            } else {
                (self.y_max, self.y_min, self.y_seen) = (y, y, true);
            }
        }
        if e.abs() > self.band || e.is_nan() {
            self.last_outside = Some((t, e));
            self.after_outside = None;
        } else if self.last_outside.is_some() && self.after_outside.is_none() {
            self.after_outside = Some((t, e));
        }
    }

    fn overshoot(&self, y0: f64) -> f64 {
        let r_end = self.r_end;
        if is_zero_step(y0, r_end) {
            return 0.0;
        }
        let step = r_end - y0;
        // With a non-finite final reference or step every term of the fold is NaN.
        if !r_end.is_finite() || !step.is_finite() || self.last_y_nan || !self.y_seen {
            return f64::NAN;
        }
        // (y − r_end) / step is monotone in y: its largest value is at y_max or at y_min.
        let extreme = if step > 0.0 { self.y_max } else { self.y_min };
        let v = (extreme - r_end) / step;
        if self.any_y_nan {
            v
        } else {
            0.0_f64.max(v)
        }
    }

    fn settling_time(&self, y0: f64, t0: f64) -> Option<f64> {
        if is_zero_step(y0, self.r_end) {
            return None;
        }
        let Some((tk, ek)) = self.last_outside else {
            return Some(0.0);
        };
        let (tk1, ek1) = self.after_outside?;
        let (a, b) = (ek.abs(), ek1.abs());
        let frac = if a.is_finite() && a > b {
            (a - self.band) / (a - b)
        } else {
            1.0
        };
        Some(tk + frac.clamp(0.0, 1.0) * (tk1 - tk) - t0)
    }

    fn finish(&self) -> ChannelMetrics {
        let Some((y0, t0)) = self.first else {
            return ChannelMetrics {
                step: f64::NAN,
                steady_state_error: f64::NAN,
                rms_error: f64::NAN,
                overshoot: 0.0,
                settling_time: None,
            };
        };
        let mean_of = |sum: f64, count: usize| {
            if count == 0 {
                f64::NAN
            } else {
                sum / count as f64
            }
        };
        ChannelMetrics {
            step: self.r_end - y0,
            steady_state_error: mean_of(self.tail_sum, self.tail_count),
            rms_error: mean_of(self.sum_sq, self.count).sqrt(),
            overshoot: self.overshoot(y0),
            settling_time: self.settling_time(y0, t0),
        }
    }
}

/// [`Metrics`] computed while the run goes: a few scalars per joint, never the samples (see
/// `ChannelAccumulator` for what a run that stops early reports).
#[derive(Debug, Clone)]
pub struct OnlineMetrics {
    t_end: f64,
    /// Start of the steady-state window, fixed by the first sample's time.
    cut: Option<f64>,
    channels: Vec<ChannelAccumulator>,
    peak_tau: Vec<f64>,
    samples: usize,
    final_force: [f64; 3],
}

impl OnlineMetrics {
    /// Metrics of a run planned to end at `t_end` with joint reference `r_end` (one per joint).
    pub fn new(t_end: f64, r_end: &[f64]) -> Self {
        Self {
            t_end,
            cut: None,
            channels: r_end.iter().map(|&r| ChannelAccumulator::new(r)).collect(),
            peak_tau: vec![0.0; r_end.len()],
            samples: 0,
            final_force: [f64::NAN; 3],
        }
    }

    /// Adds one sample (in time order). Allocates nothing.
    pub fn push(&mut self, s: &super::Sample) {
        let t_end = self.t_end;
        let cut = *self.cut.get_or_insert_with(|| window_start(s.t, t_end));
        let in_tail = s.t >= cut;
        let pick = |v: &Vec<f64>, i: usize| v.get(i).copied().unwrap_or(f64::NAN);
        for (i, (c, peak)) in self.channels.iter_mut().zip(&mut self.peak_tau).enumerate() {
            c.push(s.t, pick(&s.q, i), pick(&s.q_ref, i), in_tail);
            let v = pick(&s.tau, i);
            // The fold of [`peak_abs`]: NaN sticks.
            *peak = if v.is_nan() || peak.is_nan() {
                f64::NAN
            } else {
                peak.max(v.abs())
            };
        }
        self.samples += 1;
        self.final_force = [s.force.x, s.force.y, s.force.z];
    }

    /// The figures so far.
    pub fn finish(&self) -> Metrics {
        let n = self.channels.len();
        let mut m = Metrics {
            step: Vec::with_capacity(n),
            steady_state_error: Vec::with_capacity(n),
            rms_error: Vec::with_capacity(n),
            overshoot: Vec::with_capacity(n),
            settling_time: Vec::with_capacity(n),
            peak_tau: Vec::with_capacity(n),
            final_force: self.final_force,
        };
        for (c, peak) in self.channels.iter().zip(&self.peak_tau) {
            let c = c.finish();
            m.step.push(c.step);
            m.steady_state_error.push(c.steady_state_error);
            m.rms_error.push(c.rms_error);
            m.overshoot.push(c.overshoot);
            m.settling_time.push(c.settling_time);
            m.peak_tau
                .push(if self.samples == 0 { f64::NAN } else { *peak });
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::{Sample, Trace};
    use std::f64::consts::PI;

    fn times(dt: f64, t_end: f64) -> Vec<f64> {
        let n = (t_end / dt).round() as usize;
        (0..=n).map(|k| k as f64 * dt).collect()
    }

    /// Unit step response of ω_n² / (s² + 2ζω_n s + ω_n²) (underdamped).
    fn second_order_step(t: f64, zeta: f64, wn: f64) -> f64 {
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let phi = zeta.acos();
        1.0 - (-zeta * wn * t).exp() / (1.0 - zeta * zeta).sqrt() * (wd * t + phi).sin()
    }

    #[test]
    fn second_order_overshoot_and_settling() {
        // Seed 000's spec, 10 % overshoot: ζ = −ln 0.1 / √(π² + ln² 0.1) = 0.5912.
        let po: f64 = 0.10;
        let zeta = -po.ln() / (PI * PI + po.ln().powi(2)).sqrt();
        let wn = 4.0 / (zeta * 0.3); // t_s = 0.3 s by the 4/(ζω_n) rule
        let dt = 1e-4;
        let t = times(dt, 1.5);
        // A step from 0.2 to 1.2 rad: the formulas are about the step, not absolute values.
        let y: Vec<f64> = t
            .iter()
            .map(|&ti| 0.2 + second_order_step(ti, zeta, wn))
            .collect();
        let r = vec![1.2; t.len()];
        let m = ChannelMetrics::of(&t, &y, &r);
        assert!((m.step - 1.0).abs() < 1e-12);
        // Sampled peak vs true peak: the response is flat at the peak, so the sampling error is
        // about ½ ω_n² dt² ≈ 2.5e-6 of the step; 1e-5 leaves margin.
        let expected = (-zeta * PI / (1.0 - zeta * zeta).sqrt()).exp();
        assert!((expected - po).abs() < 1e-12);
        assert!((m.overshoot - expected).abs() < 1e-5, "{}", m.overshoot);
        // The decay envelope e^{−ζω_n t}/√(1−ζ²) bounds |e| and reaches 2 % at t_env; the response
        // itself leaves the band for the last time within half a damped period before that.
        let ts = m.settling_time.unwrap();
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let t_env = -(SETTLING_BAND * (1.0 - zeta * zeta).sqrt()).ln() / (zeta * wn);
        assert!(ts <= t_env + dt && ts >= t_env - PI / wd, "{ts} vs {t_env}");
        // ... and the textbook 4/(ζω_n) = 0.3 s is within 15 % of it.
        assert!((ts - 0.3).abs() < 0.15 * 0.3, "{ts}");
        // After 1.5 s = 5 t_s the error is e^{−20}-small: steady state is zero to 1e-8.
        assert!(m.steady_state_error.abs() < 1e-8);
    }

    #[test]
    fn first_order_settling_is_t_ln50() {
        // y = 1 − e^{−t/T}: |e| = e^{−t/T} = 0.02 exactly at T ln 50. Linear interpolation of an
        // exponential over one step is off by about dt²/(8T) = 2.5e-7 s; no overshoot at all.
        let tc = 0.5;
        let dt = 1e-3;
        let t = times(dt, 4.0);
        let y: Vec<f64> = t.iter().map(|&ti| 1.0 - (-ti / tc).exp()).collect();
        let r = vec![1.0; t.len()];
        let m = ChannelMetrics::of(&t, &y, &r);
        let ts = m.settling_time.unwrap();
        assert!((ts - tc * 50f64.ln()).abs() < 1e-6, "{ts}");
        assert_eq!(m.overshoot, 0.0);
    }

    #[test]
    fn downward_step_and_time_offset() {
        // A step down, with the run starting at t = 2 s: overshoot and settling are sign- and
        // origin-independent. y = 1 → 0 via 1 − (first-order rise), and y undershoots by design
        // below 0 by 0.05 at one sample (5 % overshoot of a step of −1).
        let dt = 1e-3;
        let t: Vec<f64> = times(dt, 3.0).into_iter().map(|x| x + 2.0).collect();
        let mut y: Vec<f64> = t.iter().map(|&ti| (-(ti - 2.0) / 0.2).exp()).collect();
        y[1500] = -0.05;
        let r = vec![0.0; t.len()];
        let m = ChannelMetrics::of(&t, &y, &r);
        assert!((m.step + 1.0).abs() < 1e-12);
        assert!((m.overshoot - 0.05).abs() < 1e-12);
        // The spike at t = 1.5 s (relative) leaves the band last; the interpolated crossing
        // lies within the following sample interval.
        let ts = m.settling_time.unwrap();
        assert!(ts > 1.5 && ts <= 1.5 + dt, "{ts}");
    }

    #[test]
    fn zero_step_and_never_settling() {
        let t = times(0.01, 1.0);
        let n = t.len();
        // Zero step: a hold that starts on its reference. No overshoot, no settling time.
        let m = ChannelMetrics::of(&t, &vec![0.51; n], &vec![0.51; n]);
        assert_eq!(m.step, 0.0);
        assert_eq!(m.overshoot, 0.0);
        assert_eq!(m.settling_time, None);
        // A ramp from 0.5 that is still far from its target 2.0 at the end: not settled.
        let y: Vec<f64> = t.iter().map(|&ti| 0.5 + 0.01 * ti).collect();
        let m = ChannelMetrics::of(&t, &y, &vec![2.0; n]);
        assert_eq!(m.settling_time, None);
        assert_eq!(m.overshoot, 0.0);
        // Inside the band from the first sample on: settled at once.
        let e = vec![1e-6; n];
        assert_eq!(settling_time_into_band(&t, &e, 1e-3), Some(0.0));
        // NaN counts as outside the band: a run ending in NaN has not settled.
        let mut e = vec![0.0; n];
        e[n - 1] = f64::NAN;
        assert_eq!(settling_time_into_band(&t, &e, 1e-3), None);
    }

    #[test]
    fn steady_state_and_rms_on_known_signals() {
        // e(t) = t on [0, 1] at dt = 1 ms: the last 10 % holds t = 0.900 … 1.000, mean 0.95
        // (exact up to the summation's round-off).
        let t = times(1e-3, 1.0);
        let e = t.clone();
        assert!((steady_state_error(&t, &e) - 0.95).abs() < 1e-12);
        // A sine of amplitude A over whole periods, sampled without the endpoint: RMS = A/√2
        // exactly up to round-off.
        let a = 0.3;
        let n = 1000;
        let s: Vec<f64> = (0..n)
            .map(|k| a * (2.0 * PI * 5.0 * k as f64 / n as f64).sin())
            .collect();
        assert!((rms(&s) - a / 2f64.sqrt()).abs() < 1e-12);
        assert!(rms(&[]).is_nan());
        assert!(steady_state_error(&[], &[]).is_nan());
        assert_eq!(peak_abs(&[1.0, -3.0, 2.0]), 3.0);
        assert!(peak_abs(&[1.0, f64::NAN]).is_nan());
    }

    #[test]
    fn metrics_from_trace_per_joint() {
        let mut trace = Trace::new("r", "analytic", vec!["j0".into(), "j1".into()]);
        for k in 0..=100 {
            let t = k as f64 * 0.01;
            let mut s = Sample::zeros(t, 2);
            s.q = vec![1.0 - (-t / 0.1).exp(), 0.5];
            s.q_ref = vec![1.0, 0.5];
            s.tau = vec![-2.0 * (1.0 - t), 0.25 * t];
            s.force.z = 3.0 * t;
            trace.push(s).unwrap();
        }
        let m = Metrics::from_trace(&trace);
        assert_eq!(m.peak_tau, vec![2.0, 0.25]);
        assert_eq!(m.final_force, [0.0, 0.0, 3.0]);
        assert!((m.step[0] - 1.0).abs() < 1e-12);
        assert_eq!(m.step[1], 0.0);
        assert_eq!(m.settling_time[1], None);
        // 2 % settling of a first-order lag with T = 0.1 s: 0.1 ln 50 = 0.391 s; at dt = 10 ms the
        // interpolation error is about dt²/(8T) = 1.3e-4 s.
        assert!((m.settling_time[0].unwrap() - 0.1 * 50f64.ln()).abs() < 5e-4);
        let empty = Metrics::from_trace(&Trace::new("r", "rapier", vec!["j0".into()]));
        assert!(empty.rms_error[0].is_nan() && empty.final_force[0].is_nan());
    }
}
