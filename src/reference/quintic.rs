//! Quintic segments through waypoints with zero velocity and acceleration at every waypoint
//! (MATLAB's `quinticpolytraj` defaults): position, velocity and acceleration are continuous.

use nalgebra::DVector;

use super::{sample_blended, RefSample, Reference};

/// Passes through `points[i]` at `times[i]` at rest with zero acceleration; holds the first point
/// before the first time and the last after the last.
#[derive(Debug, Clone)]
pub struct Quintic {
    points: Vec<DVector<f64>>,
    times: Vec<f64>,
}

impl Quintic {
    /// Same preconditions as [`super::Cubic::new`].
    pub fn new(points: Vec<DVector<f64>>, times: Vec<f64>) -> Self {
        Quintic { points, times }
    }
}

/// b(s) = 10s³ − 15s⁴ + 6s⁵: b(0) = 0, b(1) = 1, b' and b'' zero at both ends.
pub(crate) fn blend(s: f64) -> (f64, f64, f64) {
    let s2 = s * s;
    (
        s2 * s * (10.0 - 15.0 * s + 6.0 * s2),
        30.0 * s2 * (1.0 - 2.0 * s + s2),
        60.0 * s * (1.0 - 3.0 * s + 2.0 * s2),
    )
}

impl Reference for Quintic {
    fn dim(&self) -> usize {
        self.points[0].len()
    }

    fn sample_into(&self, t: f64, out: &mut RefSample) {
        sample_blended(&self.points, &self.times, t, blend, out);
    }

    fn end_time(&self) -> Option<f64> {
        self.times.last().copied()
    }
}
