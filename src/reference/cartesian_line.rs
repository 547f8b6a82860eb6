//! A straight ee line at constant velocity, then a hold (seed 000's end effector moving straight
//! up at 0.8 m/s). The velocity steps at the start and at the end, as in the seed; the
//! acceleration reported is the zero of the constant-velocity segments.

use nalgebra::DVector;

use super::{RefSample, Reference};

/// A straight line at constant velocity from `start`, then a hold at its end.
#[derive(Debug, Clone)]
pub struct CartesianLine {
    start: DVector<f64>,
    velocity: DVector<f64>,
    duration: f64,
}

impl CartesianLine {
    /// start + velocity·t for 0 <= t <= duration (s), then start + velocity·duration at rest;
    /// the start before t = 0.
    pub fn new(start: DVector<f64>, velocity: DVector<f64>, duration: f64) -> Self {
        CartesianLine {
            start,
            velocity,
            duration,
        }
    }
}

impl Reference for CartesianLine {
    fn dim(&self) -> usize {
        self.start.len()
    }

    fn sample_into(&self, t: f64, out: &mut RefSample) {
        let moving = t >= 0.0 && t < self.duration;
        let tau = t.clamp(0.0, self.duration);
        for k in 0..self.start.len() {
            out.pos[k] = self.start[k] + self.velocity[k] * tau;
            out.vel[k] = if moving { self.velocity[k] } else { 0.0 };
            out.acc[k] = 0.0;
        }
    }

    fn end_time(&self) -> Option<f64> {
        Some(self.duration)
    }
}
