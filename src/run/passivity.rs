//! The run's passivity observer and controller (`[controller.passivity]`), as
//! `control::passivity` computes them, between the law and the actuators: at each control
//! instant (and at the last sample) the period that ends is closed on the sensed q; after the
//! law's compute its torque gets the controller's damping; after the actuators the applied
//! torque is held as the port's for the coming period. Columns `passivity_energy` (E_obs, J) and
//! `passivity_damping` (α); the summary's `extra.passivity`.

use crate::control::passivity::{PassivityConfig, PassivityObserver};
use crate::control::Controller;
use nalgebra::DVector;

/// The trace columns: E_obs (J) and the injected damping α.
pub const PASSIVITY_NAMES: [&str; 2] = ["passivity_energy", "passivity_damping"];

/// The observer and the law's gravity term of the current instant.
pub(super) struct PassivityStage {
    observer: PassivityObserver,
    gravity: DVector<f64>,
    started: bool,
}

impl PassivityStage {
    /// For `n` joints, updated every control `period` (s).
    pub(super) fn new(n: usize, period: f64, config: &PassivityConfig) -> Self {
        Self {
            observer: PassivityObserver::new(n, period, config),
            gravity: DVector::zeros(n),
            started: false,
        }
    }

    /// At a control instant or the last sample: closes the period ending at the sensed `q`.
    pub(super) fn observe(&mut self, t: f64, q: &[f64]) {
        self.observer.observe(t, q);
    }

    /// After `law`'s compute at the sensed (q, q̇): its port, and the controller's damping added
    /// to `tau`. Why the run must stop, for a law without a port.
    pub(super) fn control(
        &mut self,
        law: &mut dyn Controller,
        q: &[f64],
        qd: &[f64],
        tau: &mut [f64],
    ) -> Option<String> {
        let name = law.name();
        let no_port = || {
            format!(
                "{name}: the law has no passivity port (its gravity term and stored energy), which [controller.passivity] needs"
            )
        };
        let mut stored = 0.0;
        if !self.started {
            match law.stored_energy(q) {
                Some(e) => stored = e,
                None => return Some(no_port()),
            }
            self.started = true;
        }
        if !law.port_gravity(q, &mut self.gravity) {
            return Some(no_port());
        }
        self.observer
            .inject(stored, self.gravity.as_slice(), qd, tau);
        None
    }

    /// The torque the plant applies from this instant on.
    pub(super) fn hold(&mut self, tau: &[f64]) {
        self.observer.hold(tau);
    }

    /// Writes the columns into `extras` (from its first slot); returns how many it wrote.
    pub(super) fn fill(&self, extras: &mut [(String, f64)]) -> usize {
        extras[0].1 = self.observer.energy();
        extras[1].1 = self.observer.damping();
        PASSIVITY_NAMES.len()
    }

    /// The summary's `passivity` object.
    pub(super) fn summary(&self) -> serde_json::Value {
        self.observer.summary()
    }
}
