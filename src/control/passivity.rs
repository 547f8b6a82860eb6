//! The passivity observer and passivity controller of Hannaford and Ryu (IEEE T-RO 2002) at the
//! port between a law and the robot it drives.
//!
//! The port is the law's torque beyond its gravity compensation, τ_c = τ − g̃(q) (g̃ as the law
//! computes it: its internal model's gravity, at q or at q_ref, or zero for a law without one),
//! against the joint velocity q̇. The observed energy is what the law has stored at t = 0 minus
//! what it has put into the robot since:
//!
//! E_obs(t_k) = E_c(0) − Σ_{j<k} τ_c,jᵀ (q_{j+1} − q_j),
//!
//! with τ_c,j the torque held over control period j. Under the zero-order hold the torque is
//! constant over each period, so each term is exactly ∫ τ_cᵀ q̇ dt over it: the sum is the port's
//! energy, not an approximation of its integral. E_c(0) is the law's virtual storage at t = 0
//! (½ eᵀ K_P e of its spring, see [`super::Controller::stored_energy`]); a passive law keeps
//! E_obs ≥ 0 (its storage plus what it dissipated), so E_obs < −ε flags a law that produces
//! energy. Meaningful on hold references: a moving reference feeds energy in by design.
//!
//! ε = [`EPSILON_RELATIVE`] · (|E_c(0)| + Σ |τ_c,jᵀ (q_{j+1} − q_j)|) + [`EPSILON_ABSOLUTE`]: the
//! rounding of the sum grows with the gross energy that passed the port in either direction
//! (each term carries a relative error of a few ulps, about 1e-16, so 1e-6 leaves a margin of
//! ten orders of magnitude over a run of 1e5 steps), and the absolute part covers a run that
//! starts and stays at rest.
//!
//! The passivity controller (`enabled = true`) adds the joint damping −α q̇ to the law's torque in
//! the same control step, with Hannaford–Ryu's α = −E / (T q̇ᵀq̇) when E < 0, else 0. E is their
//! sum including the current sample's power: the observed energy minus the port's energy over
//! the coming period if the law's torque were applied as it is, E_obs − T τ_cᵀ q̇. The injected
//! torque is part of τ_c, so what it dissipates enters E_obs through the next term of the sum.
//! `max_damping` caps α (N m s/rad, N s/m): a damper sampled with period T is itself unstable
//! above α = 2 m / T on an inertia m, so an uncapped α may overshoot when q̇ is small.

use crate::config::{issue, positive, Check};
use serde::Deserialize;

/// The relative part of ε, per joule of gross port energy.
pub const EPSILON_RELATIVE: f64 = 1e-6;
/// The absolute part of ε, J.
pub const EPSILON_ABSOLUTE: f64 = 1e-9;

/// `[controller.passivity]`: the observer is on whenever the table is present.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassivityConfig {
    /// Run the observer (default true; `false` turns the table off, for a sweep).
    #[serde(default = "yes")]
    pub observe: bool,
    /// Run the passivity controller too (default false).
    #[serde(default)]
    pub enabled: bool,
    /// The largest damping α the controller injects, N m s/rad (N s/m on a prismatic joint),
    /// > 0; unbounded when omitted.
    pub max_damping: Option<f64>,
}

fn yes() -> bool {
    true
}

impl Default for PassivityConfig {
    fn default() -> Self {
        Self {
            observe: true,
            enabled: false,
            max_damping: None,
        }
    }
}

impl PassivityConfig {
    /// Fails on a `max_damping` that is not > 0, or a controller without its observer.
    pub fn check(&self, at: &str) -> Check {
        if let Some(cap) = self.max_damping {
            positive(&format!("{at}.max_damping"), cap)?;
        }
        if self.enabled && !self.observe {
            return Err(issue(
                format!("{at}.enabled"),
                "expected observe = true with enabled = true (the controller acts on the observer's energy), got observe = false",
            ));
        }
        Ok(())
    }
}

/// See the module documentation. Allocates only in [`PassivityObserver::new`].
#[derive(Debug, Clone)]
pub struct PassivityObserver {
    /// T, the control period, s.
    period: f64,
    controller: bool,
    max_damping: f64,
    /// Whether E_c(0) has been taken (at the first [`Self::inject`]).
    started: bool,
    initial: f64,
    energy: f64,
    gross: f64,
    dissipated: f64,
    energy_min: f64,
    flagged_at: Option<f64>,
    /// q at the start of the current period (None before the first [`Self::observe`]).
    prev_q: Vec<f64>,
    has_prev: bool,
    /// g̃ of the current period's law torque.
    gravity: Vec<f64>,
    /// τ_c = τ − g̃ held over the current period.
    port: Vec<f64>,
    /// The controller's torque −α q̇ in the current period.
    injected: Vec<f64>,
    damping: f64,
}

impl PassivityObserver {
    /// An observer of `n` joints updated every `period` s; with the controller when
    /// `config.enabled`.
    pub fn new(n: usize, period: f64, config: &PassivityConfig) -> Self {
        Self {
            period,
            controller: config.enabled,
            max_damping: config.max_damping.unwrap_or(f64::INFINITY),
            started: false,
            initial: 0.0,
            energy: 0.0,
            gross: 0.0,
            dissipated: 0.0,
            energy_min: f64::INFINITY,
            flagged_at: None,
            prev_q: vec![0.0; n],
            has_prev: false,
            gravity: vec![0.0; n],
            port: vec![0.0; n],
            injected: vec![0.0; n],
            damping: 0.0,
        }
    }

    /// At a control instant (and at the run's last sample) t with the joints at `q`: closes the
    /// period that ends here, E_obs −= τ_cᵀ (q − q_prev), and flags E_obs < −ε.
    pub fn observe(&mut self, t: f64, q: &[f64]) {
        if self.has_prev && self.started {
            let mut work = 0.0;
            let mut damped = 0.0;
            for (i, (q, prev)) in q.iter().zip(&self.prev_q).enumerate() {
                let dq = q - prev;
                work += self.port[i] * dq;
                damped -= self.injected[i] * dq;
            }
            self.energy -= work;
            self.gross += work.abs();
            self.dissipated += damped;
            self.note(t);
        }
        self.prev_q.copy_from_slice(q);
        self.has_prev = true;
    }

    fn note(&mut self, t: f64) {
        self.energy_min = self.energy_min.min(self.energy);
        if self.flagged_at.is_none() && self.energy < -self.epsilon() {
            self.flagged_at = Some(t);
        }
    }

    /// After the law's `compute` at this instant: takes E_c(0) = `stored` at the first call, then,
    /// with the controller on, adds −α q̇ to `tau` (the law's torque, its gravity term `gravity`
    /// included) and returns α (0 when off or not needed).
    pub fn inject(&mut self, stored: f64, gravity: &[f64], qd: &[f64], tau: &mut [f64]) -> f64 {
        if !self.started {
            self.started = true;
            self.initial = stored;
            self.energy = stored;
            self.note(0.0);
        }
        self.gravity.copy_from_slice(gravity);
        self.damping = 0.0;
        self.injected.fill(0.0);
        if self.controller {
            let (mut power, mut speed2) = (0.0, 0.0);
            for i in 0..tau.len() {
                power += (tau[i] - gravity[i]) * qd[i];
                speed2 += qd[i] * qd[i];
            }
            let expected = self.energy - self.period * power;
            if expected < 0.0 && speed2 > 0.0 {
                self.damping = (-expected / (self.period * speed2)).min(self.max_damping);
                for i in 0..tau.len() {
                    self.injected[i] = -self.damping * qd[i];
                    tau[i] += self.injected[i];
                }
            }
        }
        self.damping
    }

    /// The torque the plant applies from this instant on (after the actuators): τ_c = τ − g̃ for
    /// the period that starts here.
    pub fn hold(&mut self, applied: &[f64]) {
        for ((port, tau), g) in self.port.iter_mut().zip(applied).zip(&self.gravity) {
            *port = tau - g;
        }
    }

    /// E_obs at the latest instant, J.
    pub fn energy(&self) -> f64 {
        self.energy
    }

    /// α injected at the latest instant.
    pub fn damping(&self) -> f64 {
        self.damping
    }

    /// E_c(0), J.
    pub fn initial(&self) -> f64 {
        self.initial
    }

    /// ε at the latest instant, J.
    pub fn epsilon(&self) -> f64 {
        EPSILON_RELATIVE * (self.initial.abs() + self.gross) + EPSILON_ABSOLUTE
    }

    /// The first time E_obs fell below −ε, s.
    pub fn flagged_at(&self) -> Option<f64> {
        self.flagged_at
    }

    /// The smallest E_obs seen, J.
    pub fn energy_min(&self) -> f64 {
        self.energy_min
    }

    /// The energy the controller's damping took out, J: Σ α_j q̇_jᵀ (q_{j+1} − q_j).
    pub fn dissipated(&self) -> f64 {
        self.dissipated
    }

    /// The summary's `passivity` object.
    pub fn summary(&self) -> serde_json::Value {
        let finite = |v: f64| v.is_finite().then_some(v);
        let mut m = serde_json::Map::new();
        m.insert("flagged".into(), self.flagged_at.is_some().into());
        m.insert("flagged_at".into(), self.flagged_at.into());
        m.insert("energy_min".into(), finite(self.energy_min).into());
        m.insert("energy_final".into(), finite(self.energy).into());
        m.insert("initial_energy".into(), self.initial.into());
        m.insert("epsilon".into(), self.epsilon().into());
        m.insert("controller".into(), self.controller.into());
        if self.controller {
            m.insert("dissipated".into(), self.dissipated.into());
            m.insert("max_damping".into(), finite(self.max_damping).into());
        }
        serde_json::Value::Object(m)
    }
}

#[cfg(test)]
mod tests {
    //! A 1-DoF mass under a sampled law, integrated exactly: under a torque held for T a free
    //! mass moves by v T + τ T² / (2 m), so the port's energy is exactly the mass's kinetic energy
    //! gained, and E_obs = E_c(0) − ΔT_kin.
    use super::*;

    const M: f64 = 2.0;
    const T: f64 = 1e-3;

    /// Runs a spring-damper law τ = −k q − b q̇ on the free mass from q0 at rest for `steps`
    /// periods; returns the observer and the final (q, v).
    fn run(
        k: f64,
        b: f64,
        q0: f64,
        steps: usize,
        config: &PassivityConfig,
    ) -> (PassivityObserver, f64, f64) {
        let mut o = PassivityObserver::new(1, T, config);
        let (mut q, mut v) = (q0, 0.0);
        for step in 0..steps {
            let t = step as f64 * T;
            o.observe(t, &[q]);
            let mut tau = [-k * q - b * v];
            o.inject(0.5 * k * q0 * q0, &[0.0], &[v], &mut tau);
            o.hold(&tau);
            let a = tau[0] / M;
            q += v * T + 0.5 * a * T * T;
            v += a * T;
        }
        o.observe(steps as f64 * T, &[q]);
        (o, q, v)
    }

    #[test]
    fn observed_energy_is_the_storage_minus_the_kinetic_energy_given() {
        let (o, _, v) = run(100.0, 5.0, 0.1, 2000, &PassivityConfig::default());
        let expected = 0.5 * 100.0 * 0.01 - 0.5 * M * v * v;
        assert!(
            (o.energy() - expected).abs() < 1e-12,
            "{} vs {expected}",
            o.energy()
        );
        assert_eq!(o.initial(), 0.5);
    }

    #[test]
    fn a_damped_spring_is_not_flagged_and_keeps_its_storage_plus_dissipation() {
        // The discrete law's own storage: what remains of ½ k q² + ½ m v² never exceeds E_obs.
        let (o, q, v) = run(100.0, 5.0, 0.1, 5000, &PassivityConfig::default());
        assert_eq!(o.flagged_at(), None);
        assert!(o.energy_min() > 0.0);
        assert!(o.energy() >= 0.5 * 100.0 * q * q - 1e-9);
        assert!(v.abs() < 1e-3);
    }

    #[test]
    fn negative_damping_is_flagged() {
        let (o, _, _) = run(100.0, -1.0, 0.1, 5000, &PassivityConfig::default());
        let at = o.flagged_at().expect("flagged");
        assert!(at > 0.0 && at < 5.0 * T * 1000.0);
        assert!(o.energy_min() < -o.epsilon());
    }

    #[test]
    fn the_controller_keeps_negative_damping_bounded() {
        let on = PassivityConfig {
            enabled: true,
            ..PassivityConfig::default()
        };
        let (off, _, v_off) = run(100.0, -1.0, 0.1, 10_000, &PassivityConfig::default());
        let (o, _, v) = run(100.0, -1.0, 0.1, 10_000, &on);
        // Without it the oscillation grows as e^{t |b| / (2 m)}, its energy by e^{2.5} over 10 s.
        assert!(off.energy() < -1.0, "{}", off.energy());
        assert!(0.5 * M * v_off * v_off > 0.5);
        // With it the kinetic energy the mass got, E_c(0) − E_obs, stays within E_c(0) = 0.5 J
        // (up to the one-period lag of the prediction).
        assert!(o.energy_min() > -1e-3, "{}", o.energy_min());
        assert!(0.5 * M * v * v <= 0.5 - o.energy_min() + 1e-12);
        assert!(o.dissipated() > 0.0);
    }

    #[test]
    fn the_cap_limits_the_injected_damping() {
        let capped = PassivityConfig {
            enabled: true,
            max_damping: Some(0.5),
            ..PassivityConfig::default()
        };
        let mut o = PassivityObserver::new(1, T, &capped);
        o.observe(0.0, &[0.0]);
        let mut tau = [0.0];
        o.inject(-1.0, &[0.0], &[1.0], &mut tau);
        assert_eq!(o.damping(), 0.5);
        assert_eq!(tau[0], -0.5);
    }

    #[test]
    fn config_checks() {
        let bad = PassivityConfig {
            max_damping: Some(0.0),
            ..PassivityConfig::default()
        };
        assert!(bad.check("controller.passivity").is_err());
        let blind = PassivityConfig {
            observe: false,
            enabled: true,
            max_damping: None,
        };
        let e = blind.check("controller.passivity").unwrap_err();
        assert_eq!(e.key, "controller.passivity.enabled");
    }
}
