//! Gains from a time-domain spec (`[controller.design]`), for the inertia-weighted laws whose
//! error dynamics is a set of decoupled second-order systems ë + K_d ė + K_p e = 0 (seed 000).
//!
//! ζ = −ln PO / √(π² + ln² PO) (PO the fractional overshoot of a step), ω_n = 4 / (ζ t_s) (the
//! 2 % envelope rule t_s ≈ 4/(ζ ω_n)), K_p = ω_n², K_d = 2 ζ ω_n. Seed 000 prints ζ = 0.6523 for
//! 10 % overshoot; the formula gives 0.5912 (docs/seed_errors_dynamics.md).

use std::f64::consts::PI;

use serde::Deserialize;

/// `[controller.design]`: gains from a time-domain spec.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignConfig {
    /// 2 % settling time, s (> 0).
    pub settling_time: f64,
    /// Fractional overshoot, 0 < overshoot < 1 (0.10 = 10 %).
    pub overshoot: f64,
}

impl DesignConfig {
    /// The spec's ranges; `at` is the table's key path.
    pub fn check(&self, at: &str) -> crate::config::Check {
        crate::config::positive(&format!("{at}.settling_time"), self.settling_time)?;
        if !(self.overshoot > 0.0 && self.overshoot < 1.0) {
            return Err(crate::config::issue(
                format!("{at}.overshoot"),
                format!(
                    "expected a fraction 0 < overshoot < 1 (0.1 = 10 %), got {}",
                    self.overshoot
                ),
            ));
        }
        Ok(())
    }
}

/// The gains a spec gives, and the spec's damping and natural frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SecondOrderDesign {
    /// The spec's 2 % settling time, s.
    pub settling_time: f64,
    /// The spec's overshoot, a fraction of the step.
    pub overshoot: f64,
    /// Damping ratio ζ that gives the overshoot.
    pub zeta: f64,
    /// rad/s.
    pub omega_n: f64,
    /// ω_n², 1/s².
    pub kp: f64,
    /// 2 ζ ω_n, 1/s.
    pub kd: f64,
}

/// Why a spec has no gains.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// `settling_time` is not finite and positive (s).
    #[error("settling_time must be finite and > 0, got {0}")]
    SettlingTime(f64),
    /// `overshoot` is not strictly between 0 and 1.
    #[error("overshoot must be a fraction strictly between 0 and 1 (0.10 = 10 %), got {0}")]
    Overshoot(f64),
}

/// Damping ratio of a second-order system whose step response overshoots by `overshoot`
/// (fraction of the step).
pub fn damping_from_overshoot(overshoot: f64) -> Result<f64, DesignError> {
    if !(overshoot > 0.0 && overshoot < 1.0) {
        return Err(DesignError::Overshoot(overshoot));
    }
    let l = overshoot.ln();
    Ok(-l / (PI * PI + l * l).sqrt())
}

/// K_p, K_d for a 2 % settling time `settling_time` (s) and fractional `overshoot`.
pub fn design_gains(settling_time: f64, overshoot: f64) -> Result<SecondOrderDesign, DesignError> {
    if !(settling_time.is_finite() && settling_time > 0.0) {
        return Err(DesignError::SettlingTime(settling_time));
    }
    let zeta = damping_from_overshoot(overshoot)?;
    let omega_n = 4.0 / (zeta * settling_time);
    Ok(SecondOrderDesign {
        settling_time,
        overshoot,
        zeta,
        omega_n,
        kp: omega_n * omega_n,
        kd: 2.0 * zeta * omega_n,
    })
}

impl SecondOrderDesign {
    /// The design as summary facts.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "settling_time": self.settling_time,
            "overshoot": self.overshoot,
            "zeta": self.zeta,
            "omega_n": self.omega_n,
            "kp": self.kp,
            "kd": self.kd,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_000_spec() {
        // t_s = 0.3 s, 10 % overshoot. ζ = 0.59115503 by hand (ln 0.1 = −2.302585, π² = 9.869604,
        // 2.302585 / √(9.869604 + 5.301898) = 0.591155); K_d = 2ζω_n = 8/t_s exactly.
        let d = design_gains(0.3, 0.10).unwrap();
        assert!((d.zeta - 0.591_155_03).abs() < 1e-8, "{}", d.zeta);
        assert!((d.kd - 8.0 / 0.3).abs() < 1e-12);
        assert!((d.omega_n - 22.554_715).abs() < 1e-5, "{}", d.omega_n);
        assert!((d.kp - d.omega_n * d.omega_n).abs() < 1e-12);
        // The seed's printed ζ = 0.6523 is not the 10 % value.
        assert!((d.zeta - 0.6523).abs() > 0.05);
    }

    #[test]
    fn overshoot_round_trip() {
        // PO = exp(−ζπ/√(1−ζ²)) inverts the formula to rounding.
        for po in [0.01, 0.05, 0.1, 0.2, 0.5, 0.9] {
            let z = damping_from_overshoot(po).unwrap();
            let back = (-z * PI / (1.0 - z * z).sqrt()).exp();
            assert!((back - po).abs() < 1e-12, "{po}: {back}");
        }
    }

    #[test]
    fn bad_specs_are_errors() {
        for po in [0.0, 1.0, -0.1, 1.5, f64::NAN] {
            assert!(damping_from_overshoot(po).is_err(), "{po}");
        }
        for ts in [0.0, -1.0, f64::INFINITY, f64::NAN] {
            assert!(
                matches!(design_gains(ts, 0.1), Err(DesignError::SettlingTime(_))),
                "{ts}"
            );
        }
    }
}
