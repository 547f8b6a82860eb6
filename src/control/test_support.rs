//! Shared fixtures for the controllers' unit tests.

use crate::plant::Sensors;
use nalgebra::Vector3;

pub use crate::testing::{model, robot};

/// Sensors at rest contact-free: the state (q, q̇) at t = 0.
pub fn sensors<'a>(q: &'a [f64], qd: &'a [f64]) -> Sensors<'a> {
    Sensors {
        t: 0.0,
        q,
        qd,
        force: Vector3::zeros(),
    }
}
