//! center + amplitude ∘ sin(omega t), per axis (seed 001's q̄ + Δ sin ωt).

use nalgebra::DVector;

use super::{RefSample, Reference};

/// `center + amplitude ∘ sin(omega t)` per axis, for all t.
#[derive(Debug, Clone)]
pub struct Sine {
    center: DVector<f64>,
    amplitude: DVector<f64>,
    omega: DVector<f64>,
}

impl Sine {
    /// All three vectors have the same length; `omega` in rad/s.
    pub fn new(center: DVector<f64>, amplitude: DVector<f64>, omega: DVector<f64>) -> Self {
        Sine {
            center,
            amplitude,
            omega,
        }
    }
}

impl Reference for Sine {
    fn dim(&self) -> usize {
        self.center.len()
    }

    fn sample_into(&self, t: f64, out: &mut RefSample) {
        for k in 0..self.center.len() {
            let (a, w) = (self.amplitude[k], self.omega[k]);
            let (sin, cos) = (w * t).sin_cos();
            out.pos[k] = self.center[k] + a * sin;
            out.vel[k] = a * w * cos;
            out.acc[k] = -a * w * w * sin;
        }
    }

    fn end_time(&self) -> Option<f64> {
        None
    }
}
