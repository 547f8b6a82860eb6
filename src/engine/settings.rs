//! [`SolverSettings`]: the world-wide rapier solver and contact parameters a scene may set
//! (`[plant.contact]`), with the defaults chosen from the measurements in docs/contact.md.

use super::EngineError;
use rapier3d_f64::dynamics::{IntegrationParameters, SpringCoefficients};

/// A contact's softness as rapier defines it: the natural frequency (Hz) and damping ratio of the
/// spring-damper that pulls a penetration back out. rapier scales it by the contact's effective
/// mass m, so the contact stiffness is about m (2π f)² while f dt_sub is small.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Softness {
    /// Natural frequency f, Hz.
    pub natural_frequency: f64,
    /// Damping ratio ζ.
    pub damping_ratio: f64,
}

impl Softness {
    fn to_rapier(self) -> SpringCoefficients<f64> {
        SpringCoefficients::new(self.natural_frequency, self.damping_ratio)
    }
}

/// Solver settings of a [`super::RapierWorld`]. The defaults are docs/contact.md's choice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// rapier's `num_solver_iterations`: the number of substeps per step. Each substep
    /// re-linearizes the multibody (mass matrix and bias forces), so it also sets the free-motion
    /// accuracy.
    pub substeps: usize,
    /// PGS iterations per substep (`num_internal_pgs_iterations`).
    pub pgs_iterations: usize,
    /// Contacts between two moving bodies (the tool on a spring plate or on a cube).
    pub contact_softness: Softness,
    /// Contacts against a fixed body (the rigid wall, the table under a cube).
    pub static_contact_softness: Softness,
    /// rapier's geometric slop (m): the stand-off its CCD keeps; penetrations are still corrected
    /// to zero.
    pub allowed_linear_error: f64,
    /// Distance (m) below which rapier already creates (speculative) contacts.
    pub prediction_distance: f64,
}

/// rapier 0.36's own defaults (30 Hz / 60 Hz, ζ = 10, 4 substeps), kept for the measurements
/// that compare against them.
pub const RAPIER_DEFAULTS: SolverSettings = SolverSettings {
    substeps: 4,
    pgs_iterations: 1,
    contact_softness: Softness {
        natural_frequency: 30.0,
        damping_ratio: 10.0,
    },
    static_contact_softness: Softness {
        natural_frequency: 60.0,
        damping_ratio: 10.0,
    },
    allowed_linear_error: 0.005,
    prediction_distance: 0.02,
};

/// armlab's defaults (docs/contact.md, "Defaults").
pub const DEFAULT_SETTINGS: SolverSettings = SolverSettings {
    substeps: 4,
    pgs_iterations: 1,
    contact_softness: Softness {
        natural_frequency: 1000.0,
        damping_ratio: 10.0,
    },
    static_contact_softness: Softness {
        natural_frequency: 1000.0,
        damping_ratio: 10.0,
    },
    allowed_linear_error: 0.005,
    prediction_distance: 0.02,
};

impl Default for SolverSettings {
    fn default() -> Self {
        DEFAULT_SETTINGS
    }
}

impl SolverSettings {
    /// Every field in range, else the field's name and what was expected.
    pub fn validate(&self) -> Result<(), EngineError> {
        let bad = |field: &'static str, reason: String| EngineError::BadParameter { field, reason };
        if self.substeps == 0 {
            return Err(bad("num_solver_iterations", "expected >= 1, got 0".into()));
        }
        if self.pgs_iterations == 0 {
            return Err(bad(
                "num_internal_pgs_iterations",
                "expected >= 1, got 0".into(),
            ));
        }
        for (name, s) in [
            ("contact_softness", self.contact_softness),
            ("static_contact_softness", self.static_contact_softness),
        ] {
            if !(s.natural_frequency.is_finite() && s.natural_frequency > 0.0) {
                return Err(bad(
                    name,
                    format!(
                        "natural frequency: expected a finite value > 0 Hz, got {}",
                        s.natural_frequency
                    ),
                ));
            }
            if !(s.damping_ratio.is_finite() && s.damping_ratio >= 0.0) {
                return Err(bad(
                    name,
                    format!(
                        "damping ratio: expected a finite value >= 0, got {}",
                        s.damping_ratio
                    ),
                ));
            }
        }
        for (name, v) in [
            ("allowed_linear_error", self.allowed_linear_error),
            ("prediction_distance", self.prediction_distance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(
                    name,
                    format!("expected a finite value >= 0 m, got {v}"),
                ));
            }
        }
        Ok(())
    }

    /// Writes the settings into rapier's parameters (`length_unit` stays 1: SI metres).
    pub fn apply(&self, p: &mut IntegrationParameters) {
        p.num_solver_iterations = self.substeps;
        p.num_internal_pgs_iterations = self.pgs_iterations;
        p.contact_softness = self.contact_softness.to_rapier();
        p.static_contact_softness = self.static_contact_softness.to_rapier();
        p.normalized_allowed_linear_error = self.allowed_linear_error;
        p.normalized_prediction_distance = self.prediction_distance;
    }
}
