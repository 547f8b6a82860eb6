//! Cubic segments through waypoints with zero velocity at every waypoint: MATLAB's
//! `cubicpolytraj` with its default (zero) velocity boundary conditions, as seed 001 uses it.
//! Position and velocity are continuous; the acceleration jumps at interior waypoints.

use nalgebra::DVector;

use super::{sample_blended, RefSample, Reference};

/// Passes through `points[i]` at `times[i]` at rest; holds the first point before the first time
/// and the last after the last.
#[derive(Debug, Clone)]
pub struct Cubic {
    points: Vec<DVector<f64>>,
    times: Vec<f64>,
}

impl Cubic {
    /// `points` and `times` have the same count (at least 2), `times` strictly increasing, every
    /// point the same length (checked by scene validation).
    pub fn new(points: Vec<DVector<f64>>, times: Vec<f64>) -> Self {
        Cubic { points, times }
    }
}

/// b(s) = 3s² − 2s³: b(0) = 0, b(1) = 1, b'(0) = b'(1) = 0.
pub(crate) fn blend(s: f64) -> (f64, f64, f64) {
    (s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s), 6.0 - 12.0 * s)
}

impl Reference for Cubic {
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
