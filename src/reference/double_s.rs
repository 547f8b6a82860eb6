//! Seven-segment jerk-limited point-to-point motion ("double S", Biagini & Melchiorri,
//! *Trajectory Planning for Automatic Machines and Robots*, sec. 3.4) with zero velocity and
//! acceleration at both ends.
//!
//! Multi-axis motions are synchronised on a straight line: one scalar profile s(t) from 0 to 1
//! drives every axis, q(t) = q0 + (q1 − q0) s(t). Its limits are the tightest of the axes'
//! limits scaled to the unit path (v = min_k v_max,k / |Δ_k|, and likewise for a and j), so every
//! axis respects its own v_max, a_max and j_max, all axes start and stop together, and the path is
//! a straight segment in the reference's space (joint or Cartesian).

use nalgebra::DVector;

use super::{RefSample, Reference};

/// The scalar double-S profile from 0 to `h` > 0, starting at t = 0.
///
/// With zero boundary velocities the acceleration and deceleration phases mirror each other:
/// jerk ±j for `tj`, constant acceleration for `ta − 2 tj`, then cruise at the peak velocity for
/// `tv`. Three cases: v_max reached (tv > 0); v_max not reached but a_max reached (tv = 0,
/// ta ≥ 2 tj); neither (tv = 0, ta = 2 tj, only jerk segments).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoubleSProfile {
    h: f64,
    jerk: f64,
    /// Duration of each jerk segment.
    pub tj: f64,
    /// Duration of the acceleration phase (= of the deceleration phase).
    pub ta: f64,
    /// Duration of the constant-velocity phase.
    pub tv: f64,
    /// Peak acceleration reached (<= a_max).
    pub a_peak: f64,
    /// Peak velocity reached (<= v_max).
    pub v_peak: f64,
}

impl DoubleSProfile {
    /// The time-optimal profile for displacement `h` > 0 under limits `v`, `a`, `j` > 0.
    pub fn new(h: f64, v: f64, a: f64, j: f64) -> Self {
        let (tj, ta, tv) = Self::durations(h, v, a, j);
        let a_peak = j * tj;
        DoubleSProfile {
            h,
            jerk: j,
            tj,
            ta,
            tv,
            a_peak,
            v_peak: a_peak * (ta - tj),
        }
    }

    fn durations(h: f64, v: f64, a: f64, j: f64) -> (f64, f64, f64) {
        // Assume v_max is reached; the acceleration phase reaches a_max iff v j >= a².
        let (tj, ta) = if v * j >= a * a {
            (a / j, a / j + v / a)
        } else {
            let tj = (v / j).sqrt();
            (tj, 2.0 * tj)
        };
        // Each of the two ramps covers v ta / 2.
        let tv = h / v - ta;
        if tv >= 0.0 {
            return (tj, ta, tv);
        }
        // v_max not reached; try a_max reached: h = a (ta − tj) ta with tj = a / j.
        let tj = a / j;
        let ta = 0.5 * (tj + (tj * tj + 4.0 * h / a).sqrt());
        if ta >= 2.0 * tj {
            return (tj, ta, 0.0);
        }
        // Only jerk segments: each ramp covers j tj³, so h = 2 j tj³.
        let tj = (h / (2.0 * j)).cbrt();
        (tj, 2.0 * tj, 0.0)
    }

    /// Total duration.
    pub fn duration(&self) -> f64 {
        2.0 * self.ta + self.tv
    }

    /// Displacement.
    pub fn distance(&self) -> f64 {
        self.h
    }

    /// (position, velocity, acceleration) at time t; 0 before the start, h after the end.
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let total = self.duration();
        if t <= 0.0 {
            (0.0, 0.0, 0.0)
        } else if t >= total {
            (self.h, 0.0, 0.0)
        } else if t < self.ta {
            self.ramp(t)
        } else if t < self.ta + self.tv {
            let p = self.v_peak * (0.5 * self.ta + (t - self.ta));
            (p, self.v_peak, 0.0)
        } else {
            // The deceleration phase mirrors the acceleration phase in time and position.
            let (p, v, a) = self.ramp(total - t);
            (self.h - p, v, -a)
        }
    }

    /// The acceleration phase, 0 <= t <= ta.
    fn ramp(&self, t: f64) -> (f64, f64, f64) {
        let (j, tj, ta) = (self.jerk, self.tj, self.ta);
        if t < tj {
            (j * t * t * t / 6.0, 0.5 * j * t * t, j * t)
        } else if t < ta - tj {
            let a = self.a_peak;
            (
                a / 6.0 * (3.0 * t * t - 3.0 * tj * t + tj * tj),
                a * (t - 0.5 * tj),
                a,
            )
        } else {
            let r = ta - t;
            let v = self.v_peak;
            (
                0.5 * v * ta - v * r + j * r * r * r / 6.0,
                v - 0.5 * j * r * r,
                j * r,
            )
        }
    }
}

/// A synchronised straight-line double-S motion from `start` to `target`.
#[derive(Debug, Clone)]
pub struct DoubleS {
    start: DVector<f64>,
    delta: DVector<f64>,
    /// Unit-path profile; `None` when start = target.
    profile: Option<DoubleSProfile>,
}

impl DoubleS {
    /// Per-axis limits `v_max`, `a_max`, `j_max` (> 0, same length as `start`).
    pub fn new(
        start: DVector<f64>,
        target: DVector<f64>,
        v_max: &DVector<f64>,
        a_max: &DVector<f64>,
        j_max: &DVector<f64>,
    ) -> Self {
        let delta = &target - &start;
        let mut limits = [f64::INFINITY; 3];
        for k in 0..delta.len() {
            let d = delta[k].abs();
            if d > 0.0 {
                limits[0] = limits[0].min(v_max[k] / d);
                limits[1] = limits[1].min(a_max[k] / d);
                limits[2] = limits[2].min(j_max[k] / d);
            }
        }
        let profile = limits[0]
            .is_finite()
            .then(|| DoubleSProfile::new(1.0, limits[0], limits[1], limits[2]));
        DoubleS {
            start,
            delta,
            profile,
        }
    }

    /// The unit-path profile (`None` for a motion of zero length).
    pub fn profile(&self) -> Option<&DoubleSProfile> {
        self.profile.as_ref()
    }
}

impl Reference for DoubleS {
    fn dim(&self) -> usize {
        self.start.len()
    }

    fn sample_into(&self, t: f64, out: &mut RefSample) {
        let (s, sd, sdd) = self.profile.map_or((0.0, 0.0, 0.0), |p| p.eval(t));
        for k in 0..self.start.len() {
            out.pos[k] = self.start[k] + self.delta[k] * s;
            out.vel[k] = self.delta[k] * sd;
            out.acc[k] = self.delta[k] * sdd;
        }
    }

    fn end_time(&self) -> Option<f64> {
        Some(self.profile.map_or(0.0, |p| p.duration()))
    }
}
