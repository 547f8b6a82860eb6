//! The passivity observer and controller (`control::passivity`, `[controller.passivity]`) on
//! runs: the hold laws against their scenes are never flagged, on both plants; a law made
//! non-passive on purpose is flagged (negative joint damping, and the force loop with two periods
//! of force-sensor delay above its critical gain), and with the passivity controller on it stays
//! within the energy envelope the observer guarantees.
//!
//! The envelope: with g̃ = g (exact internal model) and the plant's friction dissipative, the
//! robot's kinetic energy plus the environment's spring energy H obeys Ḣ ≤ τ_cᵀ q̇, so
//! H(t) ≤ H(0) + E_c(0) − E_obs(t); a controller that keeps E_obs ≥ −ε keeps
//! H(t) ≤ H(0) + E_c(0) + ε.

mod common;

use armlab::control::passivity::PassivityConfig;
use armlab::control::{ControlError, ControlInput, Controller};
use armlab::dynamics::{Dynamics, GenericDynamics};
use armlab::lti::sampled::SpringMass;
use armlab::lti::sampled_force::SampledForceP;
use armlab::record::Trace;
use armlab::run::{Finished, RunBuilder};
use armlab::scene::{PlantKind, Scene};
use common::{load_scene, run_completed};
use nalgebra::{DMatrix, DVector};
use serde_json::Value;

const OBSERVE: &str = "controller.passivity.observe=true";
const ENABLED: &str = "controller.passivity.enabled=true";

fn passivity(out: &Finished) -> &Value {
    out.summary
        .extra
        .get("passivity")
        .unwrap_or_else(|| panic!("no extra.passivity in {:?}", out.summary.extra))
}

fn column(trace: &Trace, name: &str) -> Vec<f64> {
    let i = trace.samples[0]
        .extras
        .iter()
        .position(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    trace.samples.iter().map(|s| s.extras[i].1).collect()
}

fn number(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number in {v}"))
}

/// ½ Σ kp e², the joint spring of a hold reference.
fn joint_spring(kp: f64, q: &[f64], target: &[f64]) -> f64 {
    q.iter()
        .zip(target)
        .map(|(q, r)| 0.5 * kp * (r - q).powi(2))
        .sum()
}

#[test]
fn hold_laws_against_their_scenes_are_never_flagged_on_either_plant() {
    for name in ["scara3_pd_gravity", "scara3_compliance_equal"] {
        for plant in [PlantKind::Analytic, PlantKind::Rapier] {
            let scene = load_scene(name, &[OBSERVE.to_string()]);
            let out = run_completed(&scene, plant);
            let p = passivity(&out);
            assert_eq!(p["flagged"], Value::Bool(false), "{name} on {plant:?}: {p}");
            assert_eq!(p["flagged_at"], Value::Null);
            let eps = number(p, "epsilon");
            let energy = column(&out.trace, "passivity_energy");
            let lowest = energy.iter().cloned().fold(f64::INFINITY, f64::min);
            assert!(
                lowest >= -eps,
                "{name} on {plant:?}: E_obs down to {lowest}"
            );
            assert_eq!(lowest, number(p, "energy_min"));
            // The passivity controller has nothing to do on a passive law.
            let damping = column(&out.trace, "passivity_damping");
            assert!(damping.iter().all(|&a| a == 0.0));
        }
    }
}

#[test]
fn the_observed_energy_is_the_sampled_springs_storage_plus_its_damping() {
    // scara3_pd_gravity: τ_c = K_P e − K_D q̇ held over each period, so that exactly
    // E_obs(k) = ½ K_P |e_k|² − ½ K_P Σ_j |Δq_j|² + K_D Σ_j q̇_jᵀ Δq_j: the spring's storage, minus
    // the zero-order hold's leak, plus what the damping took out, from the trace's q and q̇.
    let scene = load_scene("scara3_pd_gravity", &[OBSERVE.to_string()]);
    let out = run_completed(&scene, PlantKind::Analytic);
    let (kp, kd) = (50.0, 5.0);
    let target = [std::f64::consts::PI, std::f64::consts::FRAC_PI_2, 0.1];
    let e0 = joint_spring(kp, &[0.0; 3], &target);
    let p = passivity(&out);
    assert!((number(p, "initial_energy") - e0).abs() <= 1e-12 * e0);
    let energy = column(&out.trace, "passivity_energy");
    let (mut leak, mut damped) = (0.0, 0.0);
    for (k, s) in out.trace.samples.iter().enumerate() {
        let expected = joint_spring(kp, &s.q, &target) - leak + damped;
        assert!(
            (energy[k] - expected).abs() <= 1e-9 * e0,
            "t = {}: E_obs {} against {expected}",
            s.t,
            energy[k]
        );
        if let Some(next) = out.trace.samples.get(k + 1) {
            for i in 0..3 {
                let dq = next.q[i] - s.q[i];
                leak += 0.5 * kp * dq * dq;
                damped += kd * s.qd[i] * dq;
            }
        }
    }
    // K_D = 5 ≫ K_P T / 2 = 0.025: the damping outweighs the leak.
    assert!(damped > 100.0 * leak);
    // The same with the controller on: not one instant of damping, the same trace.
    let on = load_scene("scara3_pd_gravity", &[ENABLED.to_string()]);
    let with = run_completed(&on, PlantKind::Analytic);
    assert_eq!(with.trace.samples.len(), out.trace.samples.len());
    for (a, b) in with.trace.samples.iter().zip(&out.trace.samples) {
        assert_eq!(a.q, b.q);
        assert_eq!(a.tau, b.tau);
    }
    assert_eq!(passivity(&with)["dissipated"].as_f64(), Some(0.0));
}

#[test]
fn a_scene_without_the_table_records_no_passivity() {
    let scene = load_scene(
        "scara3_compliance_equal",
        &["plant.duration=0.05".to_string()],
    );
    let out = run_completed(&scene, PlantKind::Analytic);
    assert!(!out.summary.extra.contains_key("passivity"));
    assert!(out.trace.samples[0]
        .extras
        .iter()
        .all(|(n, _)| !n.starts_with("passivity_")));
    let off = load_scene(
        "scara3_compliance_equal",
        &[
            "plant.duration=0.05".to_string(),
            "controller.passivity.observe=false".to_string(),
        ],
    );
    let out = run_completed(&off, PlantKind::Analytic);
    assert!(!out.summary.extra.contains_key("passivity"));
}

/// A joint law made non-passive on purpose: τ = g̃(q) + K_P (q_ref − q) + B q̇ with B > 0, the
/// negative damping the scene validation refuses as `kd < 0`.
struct NegativeDamping {
    kp: f64,
    b: f64,
    model: GenericDynamics,
    g: DVector<f64>,
    spring: f64,
}

impl Controller for NegativeDamping {
    fn name(&self) -> &'static str {
        "negative_damping"
    }

    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        let s = input.sensors;
        self.model.gravity(s.q, &mut self.g);
        self.spring = 0.0;
        for (i, t) in tau.iter_mut().enumerate() {
            let e = input.reference.pos[i] - s.q[i];
            *t = self.g[i] + self.kp * e + self.b * s.qd[i];
            self.spring += 0.5 * self.kp * e * e;
        }
        Ok(())
    }

    fn port_gravity(&mut self, _q: &[f64], gravity: &mut DVector<f64>) -> bool {
        gravity.copy_from(&self.g);
        true
    }

    fn stored_energy(&mut self, _q: &[f64]) -> Option<f64> {
        Some(self.spring)
    }
}

/// The kinetic energy ½ q̇ᵀ M(q) q̇ of every sample, J.
fn kinetic(model: &mut GenericDynamics, trace: &Trace) -> Vec<f64> {
    let n = trace.samples[0].q.len();
    let mut m = DMatrix::zeros(n, n);
    trace
        .samples
        .iter()
        .map(|s| {
            model.mass_matrix(&s.q, &mut m);
            let qd = DVector::from_column_slice(&s.qd);
            0.5 * qd.dot(&(&m * &qd))
        })
        .collect()
}

fn negative_damping_run(scene: &Scene) -> Finished {
    let model = armlab::testing::robot("scara3");
    let law = NegativeDamping {
        kp: 50.0,
        b: 2.0,
        model: GenericDynamics::new(model.clone()),
        g: DVector::zeros(3),
        spring: 0.0,
    };
    RunBuilder::new(scene)
        .plant(PlantKind::Analytic)
        .controller(Box::new(law))
        .trace(true)
        .build()
        .unwrap()
        .finish()
        .unwrap()
}

#[test]
fn negative_damping_is_flagged_and_the_controller_keeps_it_within_its_storage() {
    // scara3_pd_gravity's hold started near its target (E_c(0) = ½ K_P |e0|² = 0.1275 J), with
    // the plant's model as the law's, so g̃ = g and the envelope holds: T(t) ≤ E_c(0) − E_obs(t).
    let q0 = "robot.q0=[3.1915926535897933, 1.5207963267948966, 0.11]";
    let sets = |extra: &str| {
        vec![
            extra.to_string(),
            q0.to_string(),
            "plant.duration=4.0".to_string(),
        ]
    };
    let model = armlab::testing::robot("scara3");
    let mut dynamics = GenericDynamics::new(model);

    let off = negative_damping_run(&load_scene("scara3_pd_gravity", &sets(OBSERVE)));
    let p = passivity(&off);
    assert_eq!(p["flagged"], Value::Bool(true), "{p}");
    let e0 = number(p, "initial_energy");
    assert!((e0 - 0.5 * 50.0 * (0.05f64.powi(2) * 2.0 + 0.01f64.powi(2))).abs() < 1e-12);
    let t_off = kinetic(&mut dynamics, &off.trace);
    let peak_off = t_off.iter().cloned().fold(0.0, f64::max);

    let on = negative_damping_run(&load_scene("scara3_pd_gravity", &sets(ENABLED)));
    let p = passivity(&on);
    let energy = column(&on.trace, "passivity_energy");
    let t_on = kinetic(&mut dynamics, &on.trace);
    let lowest = number(p, "energy_min");
    let peak_on = t_on.iter().cloned().fold(0.0, f64::max);
    let worst = on
        .trace
        .samples
        .iter()
        .zip(&t_on)
        .zip(&energy)
        .map(|((_, t), e)| t - (e0 - e))
        .fold(f64::MIN, f64::max);
    println!(
        "E_c(0) {e0} J; without: flagged at {} s, T peaks at {peak_off} J; with: E_obs min {lowest} J, T peaks at {peak_on} J, T − (E_c(0) − E_obs) at most {worst} J, dissipated {}",
        passivity(&off)["flagged_at"],
        p["dissipated"]
    );
    assert!(
        peak_off > 10.0 * e0,
        "without the controller T peaks at {peak_off} J"
    );
    assert!(
        lowest > -1e-2 * e0,
        "E_obs down to {lowest} J with the controller"
    );
    // The envelope, with 1e-6 of E_c(0) for the gravity held over a period (g̃(q_k) against the
    // g(q(t)) it cancels).
    assert!(worst <= 1e-6 * e0, "{worst} J");
    assert!(peak_on <= e0 - lowest + 1e-6 * e0, "{peak_on} J");
    assert!(number(p, "dissipated") > 0.0);
}

/// scara3_force_sampled with two periods of force-sensor delay, started 0.05 mm below the
/// one-period equilibrium (the law stores ½ eᵀ Λ̃ K_Pi e ≈ 2.5e-4 J there).
fn delayed_force(extra: &str) -> Scene {
    load_scene(
        "scara3_force_sampled",
        &[
            "sensors.force.delay=2".to_string(),
            "robot.q0=[0.0, 1.2, 0.5049796]".to_string(),
            "plant.duration=3.0".to_string(),
            extra.to_string(),
        ],
    )
}

#[test]
fn the_force_loop_with_two_periods_of_delay_is_flagged_and_the_controller_bounds_its_force() {
    // The theory first: K_F = 0.07 m/N is stable with one period of delay and not with two.
    let plate = SpringMass {
        mass: 0.1,
        damping: 0.0,
        stiffness: 1000.0,
    };
    let at = |delay| SampledForceP {
        inner_kp: 400.0,
        inner_kd: 40.0,
        kf: 0.0,
        period: 1e-3,
        delay,
    };
    let (kc1, kc2) = (
        at(1).critical_kf(&plate).unwrap(),
        at(2).critical_kf(&plate).unwrap(),
    );
    assert!(
        kc2 < 0.07 && 0.07 < kc1,
        "critical K_F {kc1} (d = 1), {kc2} (d = 2)"
    );

    let off = run_completed(&delayed_force(OBSERVE), PlantKind::Analytic);
    let p = passivity(&off);
    assert_eq!(p["flagged"], Value::Bool(true), "{p}");
    let fz = |out: &Finished| -> Vec<f64> { out.trace.samples.iter().map(|s| s.force.z).collect() };
    let f_off = fz(&off);
    let peak_off = f_off.iter().cloned().fold(0.0, f64::max);
    // It grows into a limit cycle that loses the contact (0 to about 2 fd).
    assert!(peak_off > 9.0, "{peak_off} N");

    let on = run_completed(&delayed_force(ENABLED), PlantKind::Analytic);
    let p = passivity(&on);
    let (e0, eps) = (number(p, "initial_energy"), number(p, "epsilon"));
    let lowest = number(p, "energy_min");
    let f_on = fz(&on);
    // The plate's spring energy ½ f² / K ≤ ½ f0² / K + E_c(0) − E_obs.
    let f0 = f_on[0];
    let bound = (f0 * f0 + 2.0 * plate.stiffness * (e0 - lowest.min(0.0) + eps)).sqrt();
    let peak_on = f_on.iter().cloned().fold(0.0, f64::max);
    println!(
        "critical K_F {kc1} (d = 1), {kc2} (d = 2); without: flagged at {} s, f_z peaks at {peak_off} N; with: E_c(0) {e0} J, E_obs min {lowest} J, f_z peaks at {peak_on} N within {bound} N, dissipated {}",
        passivity(&off)["flagged_at"],
        p["dissipated"]
    );
    assert!(peak_on <= bound, "{peak_on} N above the envelope {bound} N");
    assert!(bound < 5.1, "{bound} N");
    // And it does not grow: the last second's swing is no wider than the first's.
    let swing = |f: &[f64]| {
        f.iter().cloned().fold(f64::MIN, f64::max) - f.iter().cloned().fold(f64::MAX, f64::min)
    };
    let n = f_on.len();
    assert!(swing(&f_on[n - 1000..]) <= swing(&f_on[..1000]) * 1.1);
    assert!(swing(&f_off[n - 1000..]) > 10.0 * swing(&f_on[n - 1000..]));
}

#[test]
fn the_default_config_observes_only() {
    let c = PassivityConfig::default();
    assert!(c.observe && !c.enabled && c.max_damping.is_none());
}
