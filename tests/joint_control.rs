//! Issue 4, "What must hold": joint-space laws against predictions from theory, on both plants.
//!
//! Every test runs a shipped scene (with `--set`-style overrides) through `armlab::run::RunBuilder`
//! and compares what the run recorded with a number the test derives independently: the
//! closed-form solution of ë + K_d ė + K_p e = 0, or an equilibrium solved here from the true and
//! the internal model. Each check has an `_analytic` and a `_rapier` test.

mod common;

use armlab::dynamics::regressor::{inertial_parameters, regressor_slotine_li};
use armlab::dynamics::{Data, Dynamics, GenericDynamics};
use armlab::multibody::Model;
use armlab::record::{Summary, Trace};
use armlab::scene::{PlantKind, Scene};
use common::{crate_path, robot};
use nalgebra::{DMatrix, DVector};
use std::sync::Arc;

fn scene(name: &str, overrides: &[&str]) -> Scene {
    let sets: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scene::load(&crate_path(&format!("scenes/{name}.toml")), &sets)
        .unwrap_or_else(|e| panic!("{e}"))
}

fn run(name: &str, kind: PlantKind, overrides: &[&str]) -> (Trace, Summary) {
    let s = scene(name, overrides);
    let out = common::kept_run(&s, kind).unwrap_or_else(|e| panic!("{name} {overrides:?}: {e}"));
    assert_eq!(
        out.summary.status, "completed",
        "{name} {overrides:?} on {kind:?}: {:?}",
        out.summary.stop_reason
    );
    (out.trace, out.summary)
}

/// Seed 000's design: t_s = 0.3 s, 10 % overshoot.
fn seed_000_gains() -> (f64, f64, f64) {
    let po: f64 = 0.10;
    let zeta = -po.ln() / (std::f64::consts::PI.powi(2) + po.ln().powi(2)).sqrt();
    let wn = 4.0 / (zeta * 0.3);
    (zeta, wn, wn * wn)
}

// ---------------------------------------------------------------------------------------------
// Exact model: the error is the double integrator's.

/// e(t) of ë + 2ζω ė + ω² e = 0 from e(0) = e0, ė(0) = 0 (underdamped).
fn second_order(t: f64, e0: f64, zeta: f64, wn: f64) -> f64 {
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    e0 * (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin())
}

/// The exact solution of the same loop sampled with a zero-order hold: over each period the
/// plant accelerates at the held q̈ = u_k = K_p e_k + K_d ė_k (ë = −u_k on a hold), so per joint
/// (e, ė)_{k+1} = (e + dt ė − dt²/2 u, ė − dt u)_k.
fn sampled_second_order(steps: usize, dt: f64, e0: f64, kp: f64, kd: f64) -> Vec<f64> {
    let (mut e, mut ed) = (e0, 0.0);
    let mut out = Vec::with_capacity(steps + 1);
    for _ in 0..=steps {
        out.push(e);
        let u = kp * e + kd * ed;
        e += dt * ed - 0.5 * dt * dt * u;
        ed -= dt * u;
    }
    out
}

/// planar2_hold with the exact model: both joints start 1° off with ė(0) = 0. Returns the
/// largest deviation of e(t) over the run from the continuous closed form and from the sampled
/// one.
fn exact_computed_torque_deviation(kind: PlantKind, dt: f64, duration: f64) -> (f64, f64) {
    let (zeta, wn, kp) = seed_000_gains();
    let kd = 2.0 * zeta * wn;
    let dt_set = format!("plant.dt={dt}");
    let duration_set = format!("plant.duration={duration}");
    let (trace, _) = run(
        "planar2_hold",
        kind,
        &["controller.kind=computed_torque", &dt_set, &duration_set],
    );
    let e0 = 1f64.to_radians();
    let sampled = sampled_second_order(trace.samples.len(), dt, e0, kp, kd);
    let (mut continuous, mut discrete) = (0.0f64, 0.0f64);
    for (k, s) in trace.samples.iter().enumerate() {
        for i in 0..2 {
            continuous = continuous.max((s.error(i) - second_order(s.t, e0, zeta, wn)).abs());
            discrete = discrete.max((s.error(i) - sampled[k]).abs());
        }
    }
    (continuous, discrete)
}

#[test]
fn exact_computed_torque_is_a_double_integrator_analytic() {
    // The zero-order hold delays the loop by about dt/2: at the scene's 1 ms that is a deviation
    // from the continuous solution of ~0.1 dt rad. The sampled closed form accounts for the
    // hold, leaving the variation of M(q) and c within each period, also first order in dt but
    // 20 times smaller (5.6e-6 rad at 1 ms): below 1e-6 rad at dt = 0.1 ms.
    let (continuous, sampled) = exact_computed_torque_deviation(PlantKind::Analytic, 1e-4, 1.5);
    eprintln!("exact CT, dt = 0.1 ms: max |e - e_continuous| = {continuous:.3e} rad, max |e - e_sampled| = {sampled:.3e} rad");
    assert!(sampled < 1e-6, "{sampled}");
    // The continuous closed form to 1e-6 rad: the hold's error is first order in dt, so it holds
    // at dt = 5 µs, and halving dt halves it. 0.6 s = 2 t_s covers the transient where the
    // deviation peaks (afterwards both solutions decay together).
    let (coarse, _) = exact_computed_torque_deviation(PlantKind::Analytic, 1e-5, 0.6);
    let (fine, _) = exact_computed_torque_deviation(PlantKind::Analytic, 5e-6, 0.6);
    eprintln!("exact CT: max |e - e_continuous| = {coarse:.3e} rad (dt = 10 µs), {fine:.3e} rad (dt = 5 µs)");
    assert!(fine < 1e-6, "{fine}");
    assert!(
        (coarse / fine - 2.0).abs() < 0.2,
        "first order in dt: {coarse} / {fine}"
    );
}

#[test]
fn exact_computed_torque_is_a_double_integrator_rapier() {
    // rapier converges to the analytic plant at first order in dt (verification ladder step 4),
    // so its deviation is that of the zero-order hold (1e-4 rad at 1 ms, see the analytic test)
    // plus the engine's own O(dt) error of similar size: 2 % of e0 = 3.5e-4 rad bounds both.
    let (continuous, sampled) = exact_computed_torque_deviation(PlantKind::Rapier, 1e-3, 1.5);
    eprintln!("exact CT on rapier, dt = 1 ms: max |e - e_continuous| = {continuous:.3e} rad, max |e - e_sampled| = {sampled:.3e} rad");
    assert!(continuous < 0.02 * 1f64.to_radians(), "{continuous}");
}

// ---------------------------------------------------------------------------------------------
// Model error: equilibria solved from theory.

/// The error e at which `law` holds planar2 still at q = q_d − e, with the true model and the
/// internal one scaled by (s_m, s_l): computed torque B̃(q) K_p e = g(q) − g̃(q); inertia_pd
/// B̃(q) K_p e = g(q). Newton's method with a finite-difference Jacobian from e = 0.
fn planar2_equilibrium(law: &str, s_m: f64, s_l: f64, q_d: [f64; 2], kp: f64) -> [f64; 2] {
    let model = robot("planar2");
    let mut truth = GenericDynamics::new(model.clone());
    let mut internal = GenericDynamics::new(Arc::new(model.scaled(s_m, s_l)));
    let mut residual = |e: &[f64; 2]| -> DVector<f64> {
        let q = [q_d[0] - e[0], q_d[1] - e[1]];
        let mut b = DMatrix::zeros(2, 2);
        let mut g = DVector::zeros(2);
        let mut g_model = DVector::zeros(2);
        internal.mass_matrix(&q, &mut b);
        truth.gravity(&q, &mut g);
        internal.gravity(&q, &mut g_model);
        let rhs = if law == "computed_torque" {
            g - g_model
        } else {
            g
        };
        b * DVector::from_column_slice(e) * kp - rhs
    };
    let mut e = [0.0, 0.0];
    for _ in 0..20 {
        let r = residual(&e);
        let h = 1e-8;
        let mut jac = DMatrix::zeros(2, 2);
        for k in 0..2 {
            let mut ek = e;
            ek[k] += h;
            jac.set_column(k, &((residual(&ek) - &r) / h));
        }
        let step = jac.lu().solve(&r).expect("regular Jacobian");
        e = [e[0] - step[0], e[1] - step[1]];
    }
    assert!(residual(&e).norm() < 1e-9);
    e
}

fn planar2_steady_state(kind: PlantKind, law: &str, s_m: f64, s_l: f64) -> [f64; 2] {
    let k = format!("controller.kind={law}");
    let m = format!("controller.model.mass_scale={s_m}");
    let l = format!("controller.model.length_scale={s_l}");
    let (_, summary) = run("planar2_hold", kind, &[&k, &m, &l]);
    let e = &summary.metrics.steady_state_error;
    [e[0], e[1]]
}

fn model_error_equilibria(kind: PlantKind) {
    let (_, _, kp) = seed_000_gains();
    let q_d = [30f64.to_radians(), -60f64.to_radians()];
    for law in ["computed_torque", "inertia_pd"] {
        for (s_m, s_l) in [(1.1, 1.0), (1.3, 1.0), (0.8, 1.0), (1.0, 1.1), (1.2, 0.9)] {
            let want = planar2_equilibrium(law, s_m, s_l, q_d, kp);
            let got = planar2_steady_state(kind, law, s_m, s_l);
            eprintln!(
                "{kind:?} {law} s_m = {s_m}, s_l = {s_l}: e_ss = ({:.5}°, {:.5}°), theory ({:.5}°, {:.5}°)",
                got[0].to_degrees(),
                got[1].to_degrees(),
                want[0].to_degrees(),
                want[1].to_degrees()
            );
            // The 1 %: after 3 s = 10 t_s the transient is e^{-10·4} of e0, so the
            // steady-state mean is the equilibrium up to the plant's own static accuracy.
            for i in 0..2 {
                assert!(
                    (got[i] - want[i]).abs() <= 0.01 * want[i].abs(),
                    "{kind:?} {law} ({s_m}, {s_l}) joint {i}: {} vs {}",
                    got[i],
                    want[i]
                );
            }
        }
    }
    // docs/design.md's independent Python check, to its printed digits.
    let ct = planar2_equilibrium("computed_torque", 1.1, 1.0, q_d, kp);
    assert!(
        (ct[0].to_degrees() + 0.0853).abs() < 5e-5 && (ct[1].to_degrees() - 0.0187).abs() < 5e-5
    );
    let pd = planar2_equilibrium("inertia_pd", 1.1, 1.0, q_d, kp);
    assert!((pd[0].to_degrees() - 0.866).abs() < 5e-4 && (pd[1].to_degrees() + 0.223).abs() < 5e-4);
}

#[test]
fn model_error_equilibria_analytic() {
    model_error_equilibria(PlantKind::Analytic);
}

#[test]
fn model_error_equilibria_rapier() {
    model_error_equilibria(PlantKind::Rapier);
}

/// Seed 001 assignment 6 on scara3: only the quill feels gravity, g = (0, 0, g3), g3 = −m3 g.
fn scara3_gravity_cases(kind: PlantKind) {
    let g3: f64 = -0.1 * 9.81;
    let kp: f64 = 50.0;
    for (name, want) in [
        // With g̃ = g: no error at all.
        ("scara3_pd_gravity", 0.0),
        // Without g: K_P e3 = g3 (the quill sags past its target, e3 < 0).
        ("scara3_pd_gravity_none", g3 / kp),
        // g̃ = 1.5 g: K_P e3 = g3 − 1.5 g3.
        ("scara3_pd_gravity_wrong", -0.5 * g3 / kp),
    ] {
        let (_, s) = run(name, kind, &[]);
        let e = &s.metrics.steady_state_error;
        eprintln!("{kind:?} {name}: e_ss = {e:?}, theory e3 = {want}");
        // 1 % of the sag g3/K_P, 0.2 mm; the revolute joints settle to it too (K_P = 50,
        // K_D = 5 on link inertias ~0.1 kg m² decay within 3 s to far below it).
        let tol = 0.01 * (g3 / kp).abs();
        assert!((e[2] - want).abs() < tol, "{name}: e3 = {} vs {want}", e[2]);
        assert!(e[0].abs() < tol && e[1].abs() < tol, "{name}: {e:?}");
    }
    // The wrong internal model of assignment 7: B̃33 K_P3 e3 = g3 − g̃3 with B̃33 = m̃3 = 1.2 m3
    // (the quill's row of B is decoupled from the revolute joints on this arm).
    let (_, s) = run("scara3_inverse_dynamics_wrong_model", kind, &[]);
    let want = (g3 - 1.2 * g3) / (1.2 * 0.1 * 100.0);
    let e3 = s.metrics.steady_state_error[2];
    eprintln!("{kind:?} scara3_inverse_dynamics_wrong_model: e3 = {e3}, theory {want}");
    assert!((e3 - want).abs() < 0.01 * want.abs(), "{e3} vs {want}");
}

#[test]
fn scara3_gravity_cases_analytic() {
    scara3_gravity_cases(PlantKind::Analytic);
}

#[test]
fn scara3_gravity_cases_rapier() {
    scara3_gravity_cases(PlantKind::Rapier);
}

/// `pid` on the unloaded quill of scara3_pd_gravity_none: the integral takes over the weight,
/// K_i ∫e3 → g3 with e → 0; clamped at |K_i ∫e| ≤ 0.5 N it cannot, and the rest sags:
/// K_P e3 − 0.5 = g3.
fn pid_takes_the_load(kind: PlantKind) {
    let g3: f64 = -0.1 * 9.81;
    let base = [
        "controller.kind=pid",
        "controller.pid.ki=100",
        "plant.duration=8",
    ];
    let (trace, s) = run("scara3_pd_gravity_none", kind, &base);
    let integral = |t: &Trace| {
        let last = t.samples.last().unwrap();
        last.extras
            .iter()
            .find(|(n, _)| n == "integral_e2")
            .unwrap()
            .1
    };
    // The slow closed-loop pole is near K_i/K_P = 2 s⁻¹: after 8 s the transient is e^{-14}
    // of the 2 cm sag, far below the 1 % asked.
    assert!(s.metrics.steady_state_error[2].abs() < 0.01 * (g3 / 50.0).abs());
    assert!(
        (100.0 * integral(&trace) - g3).abs() < 0.01 * g3.abs(),
        "{}",
        integral(&trace)
    );
    let mut clamped = base.to_vec();
    clamped.push("controller.pid.anti_windup=0.5");
    let (trace, s) = run("scara3_pd_gravity_none", kind, &clamped);
    let want = (g3 + 0.5) / 50.0;
    let e3 = s.metrics.steady_state_error[2];
    eprintln!("{kind:?} pid: clamped e3 = {e3}, theory {want}");
    assert!((e3 - want).abs() < 0.01 * want.abs(), "{e3} vs {want}");
    assert!((100.0 * integral(&trace) + 0.5).abs() < 1e-12);
}

#[test]
fn pid_takes_the_load_analytic() {
    pid_takes_the_load(PlantKind::Analytic);
}

#[test]
fn pid_takes_the_load_rapier() {
    pid_takes_the_load(PlantKind::Rapier);
}

// ---------------------------------------------------------------------------------------------
// Adaptation.

fn adaptive_beats_computed_torque(kind: PlantKind) {
    for s_m in [0.7, 0.8, 0.9, 1.1, 1.2, 1.3] {
        let ct = planar2_steady_state(kind, "computed_torque", s_m, 1.0);
        let m = format!("controller.model.mass_scale={s_m}");
        let (trace, summary) = run("planar2_hold", kind, &["controller.kind=adaptive_mass", &m]);
        let ad = &summary.metrics.steady_state_error;
        eprintln!(
            "{kind:?} mass x {s_m}: computed torque ({:.5}°, {:.5}°), adaptive ({:.6}°, {:.6}°), estimates {:?}",
            ct[0].to_degrees(),
            ct[1].to_degrees(),
            ad[0].to_degrees(),
            ad[1].to_degrees(),
            summary.final_state.extras
        );
        for i in 0..2 {
            assert!(
                ad[i].abs() < 0.05 * ct[i].abs(),
                "mass x {s_m}, joint {i}: {} vs {}",
                ad[i],
                ct[i]
            );
        }
        // The estimates are recorded every step and end near the true 1 kg (the hold excites
        // g, whose two columns are independent at θ = (30°, −60°)): within 1 % of the truth,
        // from an initial error of 10–30 %.
        let last = trace.samples.last().unwrap();
        for (name, v) in &last.extras {
            assert!(name.starts_with("m_hat."), "{name}");
            assert!((v - 1.0).abs() < 0.01, "mass x {s_m}: {name} = {v}");
        }
        let info = &summary.extra["controller"]["final_estimates"];
        assert!(
            info["link1"].is_number() && info["link2"].is_number(),
            "{info}"
        );
    }
}

#[test]
fn adaptive_beats_computed_torque_analytic() {
    adaptive_beats_computed_torque(PlantKind::Analytic);
}

#[test]
fn adaptive_beats_computed_torque_rapier() {
    adaptive_beats_computed_torque(PlantKind::Rapier);
}

fn slotine_li_pendulum(kind: PlantKind) {
    let truth = [0.3, 0.1, 2.943];
    let (trace, summary) = run("pendulum1_slotine_li", kind, &[]);
    let rms = summary.metrics.rms_error[0];
    // The same law with adaptation switched off (K_θ⁻¹ = 0, θ̂ frozen at θ̂(0)).
    let (_, frozen) = run(
        "pendulum1_slotine_li",
        kind,
        &["controller.slotine_li.k_theta_inv=0"],
    );
    let rms_frozen = frozen.metrics.rms_error[0];
    let last = trace.samples.last().unwrap();
    let estimate: Vec<f64> = ["theta_hat.I", "theta_hat.F", "theta_hat.G"]
        .iter()
        .map(|k| last.extras.iter().find(|(n, _)| n == k).unwrap().1)
        .collect();
    let first = &trace.samples[0].extras;
    let initial: Vec<f64> = first.iter().map(|(_, v)| *v).collect();
    let distance = |v: &[f64]| -> f64 {
        v.iter()
            .zip(truth)
            .map(|(x, t)| ((x - t) / t).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    eprintln!(
        "{kind:?} slotine_li: RMS {rms:.3e} rad (frozen estimates: {rms_frozen:.3e}), θ̂ {initial:?} -> {estimate:?}, relative distance to truth {:.3e} -> {:.3e}",
        distance(&initial),
        distance(&estimate)
    );
    // The seed shows the tracking as a plot of a 1 rad sine with no number; anything the plot
    // could show is above 1e-3 rad (0.06°). Adaptation must also beat its own frozen start.
    assert!(rms < 1e-3, "{rms}");
    assert!(rms < rms_frozen, "{rms} vs frozen {rms_frozen}");
    assert!(distance(&estimate) < 0.5 * distance(&initial));
}

#[test]
fn slotine_li_pendulum_analytic() {
    slotine_li_pendulum(PlantKind::Analytic);
}

#[test]
fn slotine_li_pendulum_rapier() {
    slotine_li_pendulum(PlantKind::Rapier);
}

/// The Slotine–Li regressor reproduces M q̈_r + C q̇_r + g + F q̇_r with θ the URDF's parameters,
/// for every robot (C is the generic Coriolis matrix; checked independently in tests/regressor).
#[test]
fn slotine_li_regressor_reproduces_the_model() {
    for model in common::family_robots() {
        let n = model.dof();
        let theta = inertial_parameters(&model);
        let mut data = Data::new(&model);
        let mut gd = GenericDynamics::new(model.clone());
        let mut rng = common::Rng::new(7);
        for _ in 0..20 {
            let mut v = || {
                (0..n)
                    .map(|_| 2.0 * rng.next_f64() - 1.0)
                    .collect::<Vec<f64>>()
            };
            let (q, qd, qdr, qddr) = (v(), v(), v(), v());
            let y = regressor_slotine_li(&model, &mut data, &q, &qd, &qdr, &qddr);
            let (mut m, mut c, mut g) = (
                DMatrix::zeros(n, n),
                DMatrix::zeros(n, n),
                DVector::zeros(n),
            );
            gd.mass_matrix(&q, &mut m);
            gd.coriolis_matrix(&q, &qd, &mut c);
            gd.gravity(&q, &mut g);
            let f = DVector::from_fn(n, |i, _| gd.friction()[i] * qdr[i]);
            let want = m * DVector::from_vec(qddr) + c * DVector::from_vec(qdr) + g + f;
            let got = y * &theta;
            // Sums of O(10) N m terms in two different orders: 1e-12 relative to the scale.
            assert!(
                (got - &want).amax() < 1e-12 * (1.0 + want.amax()),
                "{}",
                model.name
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Trajectories as the runs see them.

fn planar2_line_tracks(kind: PlantKind) {
    // The mapped joint reference puts the ee on the line; computed torque follows it, so the
    // recorded ee is on the line up to the tracking error (the velocity steps from 0 to 0.8 m/s
    // at t = 0, which the loop absorbs within ~t_s = 0.3 s).
    let s = scene("planar2_line", &[]);
    let out = common::kept_run(&s, kind).unwrap();
    let model: &Model = &out.model;
    let mut data = Data::new(model);
    let start = [3f64.sqrt(), 0.0, 0.0];
    let mut worst_ref = 0.0f64;
    let mut worst_late = 0.0f64;
    for smp in &out.trace.samples {
        let t_line = smp.t.min(1.0);
        let on_line = nalgebra::Vector3::new(start[0], 0.0, 0.8 * t_line);
        let ref_ee = armlab::kinematics::ee_position(model, &mut data, &smp.q_ref);
        worst_ref = worst_ref.max((ref_ee - on_line).norm());
        if smp.t > 1.5 {
            worst_late = worst_late.max((smp.ee - on_line).norm());
        }
        assert!(
            smp.q_ref[1] < 0.0,
            "left the starting elbow branch at t = {}",
            smp.t
        );
    }
    eprintln!("{kind:?} planar2_line: |FK(q_ref) − line| ≤ {worst_ref:.2e} m, |ee − line| after 1.5 s ≤ {worst_late:.2e} m");
    // IK round trip: rounding only.
    assert!(worst_ref < 1e-12, "{worst_ref}");
    // Half a second after the line stops the error has decayed by e^{-ζω_n 0.5} ≈ 1e-3 of its
    // peak (~1 cm): below 0.1 mm.
    assert!(worst_late < 1e-4, "{worst_late}");
}

#[test]
fn planar2_line_tracks_analytic() {
    planar2_line_tracks(PlantKind::Analytic);
}

#[test]
fn planar2_line_tracks_rapier() {
    planar2_line_tracks(PlantKind::Rapier);
}

#[test]
fn cubic_reference_reaches_its_waypoints() {
    // scara3_inverse_dynamics: q_ref passes (π/2, π/4, 0.1) at 1.5 s and (π, π/2, 0.2) at 3 s at
    // rest (cubicpolytraj with zero velocity at every waypoint); the recorded q_ref is sampled
    // at k·dt, which hits both times exactly.
    let (trace, _) = run("scara3_inverse_dynamics", PlantKind::Analytic, &[]);
    let at = |t: f64| {
        trace
            .samples
            .iter()
            .find(|s| (s.t - t).abs() < 1e-9)
            .unwrap()
    };
    let pi = std::f64::consts::PI;
    for (t, want) in [
        (0.0, [0.0, 0.0, 0.0]),
        (1.5, [pi / 2.0, pi / 4.0, 0.1]),
        (3.0, [pi, pi / 2.0, 0.2]),
    ] {
        let s = at(t);
        for (got, want) in s.q_ref.iter().zip(want) {
            assert!((got - want).abs() < 1e-12, "t = {t}: {:?}", s.q_ref);
        }
    }
    // Zero velocity at a waypoint: the position is flat there (difference over one step
    // O(dt²) = 1e-6 × the segment's q̈ ~ 1 rad/s²).
    let (a, b) = (at(1.499), at(1.501));
    for i in 0..3 {
        assert!(
            (b.q_ref[i] - a.q_ref[i]).abs() < 1e-5,
            "{:?} {:?}",
            a.q_ref,
            b.q_ref
        );
    }
}

#[test]
fn high_gains_buy_speed_with_torque() {
    // Seed 001 assignment 7.1.3: from the same initial error, the high-gain variant settles
    // faster (smaller RMS error) and pays with larger torque peaks.
    let q0 = "robot.q0=[0.05, 0.05, 0.02]";
    let (_, nominal) = run("scara3_inverse_dynamics", PlantKind::Analytic, &[q0]);
    let (_, high) = run(
        "scara3_inverse_dynamics_high_gains",
        PlantKind::Analytic,
        &[],
    );
    eprintln!(
        "rms nominal {:?}, high gains {:?}; peak tau nominal {:?}, high gains {:?}",
        nominal.metrics.rms_error,
        high.metrics.rms_error,
        nominal.metrics.peak_tau,
        high.metrics.peak_tau
    );
    // Joints 1 and 3 get higher K_P and a higher ω_n; joint 2 keeps K_P = 1000 with less
    // damping (K_D 100 → 40), which also settles it faster (ζ 1.58 → 0.63).
    for i in 0..3 {
        assert!(
            high.metrics.rms_error[i] < nominal.metrics.rms_error[i],
            "joint {i}"
        );
    }
    for i in [0, 2] {
        assert!(
            high.metrics.peak_tau[i] > nominal.metrics.peak_tau[i],
            "joint {i}"
        );
    }
}

#[test]
fn derived_gains_are_in_the_summary() {
    let (zeta, wn, kp) = seed_000_gains();
    let (_, s) = run(
        "planar2_hold",
        PlantKind::Analytic,
        &["plant.duration=0.01"],
    );
    let c = &s.extra["controller"];
    let d = &c["design"];
    assert!((d["zeta"].as_f64().unwrap() - zeta).abs() < 1e-12);
    assert!((d["omega_n"].as_f64().unwrap() - wn).abs() < 1e-12);
    assert!((c["kp"][0].as_f64().unwrap() - kp).abs() < 1e-9);
    assert!((c["kd"][1].as_f64().unwrap() - 8.0 / 0.3).abs() < 1e-12);
}

#[test]
fn bad_controller_input_names_the_key() {
    let cases: [(&str, &[&str], &str); 4] = [
        ("planar2_hold", &["controller.kind=pd"], "controller.design"),
        (
            "planar2_hold",
            &[
                "controller.kind=adaptive_mass",
                "controller.adaptive_mass.gamma=[1,2,3]",
            ],
            "controller.adaptive_mass.gamma",
        ),
        (
            "planar2_hold",
            &[
                "controller.kind=adaptive_mass",
                "controller.adaptive_mass.psi=100",
            ],
            "controller.adaptive_mass.psi",
        ),
        (
            "pendulum1_slotine_li",
            &["controller.slotine_li.theta0=[1,2]"],
            "controller.slotine_li.theta0",
        ),
    ];
    for (name, sets, key) in cases {
        // A key the law does not take is refused on load (issue 10), the rest when the run starts.
        let sets_owned: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let err = match Scene::load(&crate_path(&format!("scenes/{name}.toml")), &sets_owned) {
            Err(e) => e.to_string(),
            Ok(s) => common::kept_run(&s, PlantKind::Analytic)
                .err()
                .unwrap()
                .to_string(),
        };
        assert!(
            err.contains(key) && err.contains(&format!("{name}.toml")),
            "{err}"
        );
        assert!(!err.contains('\n'));
    }
    // An unreachable line is refused before the run, naming the reference.
    let s = scene(
        "planar2_line",
        &["reference.duration=2.0", "plant.duration=2.0"],
    );
    let err = common::kept_run(&s, PlantKind::Analytic)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("reference") && err.contains("t = 1.2"),
        "{err}"
    );
}
