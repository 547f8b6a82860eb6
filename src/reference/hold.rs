//! A constant reference.

use nalgebra::DVector;

use super::{RefSample, Reference};

/// Stays at `point` with zero velocity and acceleration.
#[derive(Debug, Clone)]
pub struct Hold {
    point: DVector<f64>,
}

impl Hold {
    /// A reference that stays at `point`.
    pub fn new(point: DVector<f64>) -> Self {
        Hold { point }
    }
}

impl Reference for Hold {
    fn dim(&self) -> usize {
        self.point.len()
    }

    fn sample_into(&self, _t: f64, out: &mut RefSample) {
        out.pos.copy_from(&self.point);
        out.vel.fill(0.0);
        out.acc.fill(0.0);
    }

    fn end_time(&self) -> Option<f64> {
        Some(0.0)
    }
}
