//! `[robot.actuators]` and joint friction against their models: the effort limit applies exactly
//! the limit (and `tau_cmd*` shows the request), the regularised Coulomb friction of the analytic
//! plant creeps at v_s τ / F_c below F_c and accelerates at (τ − F_c) / I above it (rapier's dry
//! friction sticks and slides likewise), armature is M's diagonal plus a (against CRBA and RNEA
//! to 1e-12, and on rapier), and the velocity reflex stops the run keeping what it recorded.

mod common;

use armlab::assemble::{analytic_plant, prepare};
use armlab::dynamics::{crba, rnea, Data};
use armlab::plant::analytic::STICTION_VELOCITY;
use armlab::run::RunBuilder;
use armlab::scene::{PlantKind, Scene};
use common::{crate_path, kept_run, run_completed};
use nalgebra::DVector;
use std::path::{Path, PathBuf};

/// planar2 under a constant torque, gravity on, with `actuators` as the `[robot.actuators]` body.
fn planar2_scene(tau: &str, actuators: &str, plant: &str) -> Scene {
    let text = format!(
        r#"[robot]
urdf = "{}"
q0 = [0.3, -0.5]

[robot.actuators]
{actuators}

[plant]
kind = "{plant}"
dt = 0.001
duration = 0.1

[controller]
kind = "torque"

[controller.torque]
tau = {tau}
"#,
        crate_path("urdf/planar2.urdf").display()
    );
    Scene::from_str(&text, &crate_path("scenes/actuators.toml"), &[]).unwrap()
}

/// The column `name` of a trace's extras, one value per sample.
fn extra(trace: &armlab::record::Trace, name: &str) -> Vec<f64> {
    let i = trace.extra_names().iter().position(|n| *n == name).unwrap();
    trace.samples.iter().map(|s| s.extras[i].1).collect()
}

#[test]
fn a_law_asking_more_than_the_limit_gets_exactly_the_limit() {
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let scene = planar2_scene("[5.0, -3.0]", "effort_limit = [2.0, 4.0]", "analytic");
        let out = run_completed(&scene, plant);
        let samples = &out.trace.samples;
        let rows = samples.len() - 1;
        // Every row but the last (no torque after it) applies the limit on joint 0, the request
        // on joint 1 (under its limit), and records the request beside it.
        for s in &samples[..rows] {
            assert_eq!(s.tau, [2.0, -3.0]);
        }
        assert!(extra(&out.trace, "tau_cmd0")[..rows]
            .iter()
            .all(|v| *v == 5.0));
        assert!(extra(&out.trace, "tau_cmd1")[..rows]
            .iter()
            .all(|v| *v == -3.0));
        let actuators = &out.summary.extra["actuators"];
        assert_eq!(
            actuators["saturated_instants"],
            serde_json::json!([rows, 0]),
            "{plant:?}"
        );
        assert_eq!(actuators["effort_limit"], serde_json::json!([2.0, 4.0]));
    }
}

#[test]
fn urdf_limits_and_a_control_period_count_control_instants() {
    // planar2's URDF effort is 1000 N m: 1500 saturates, and with k = 4 only every fourth step
    // is a control instant.
    let mut scene = planar2_scene("[1500.0, 10.0]", r#"effort_limit = "urdf""#, "analytic");
    scene.plant.control_period = Some(0.004);
    scene.plant.duration = 0.02;
    let out = run_completed(&scene, PlantKind::Analytic);
    assert!(out.trace.samples[..20]
        .iter()
        .all(|s| s.tau == [1000.0, 10.0]));
    assert_eq!(
        out.summary.extra["actuators"]["saturated_instants"],
        serde_json::json!([5, 0])
    );
    // Without the key nothing changes: no tau_cmd columns, no actuators summary.
    let plain = run_completed(
        &planar2_scene("[1500.0, 10.0]", "", "analytic"),
        PlantKind::Analytic,
    );
    assert!(!plain.trace.extra_names().contains(&"tau_cmd0"));
    assert!(!plain.summary.extra.contains_key("actuators"));
    assert_eq!(plain.trace.samples[0].tau, [1500.0, 10.0]);
}

/// pendulum1 with its joint axis vertical (no gravity torque about it), no viscous damping, the
/// given Coulomb friction and velocity limit, written to a temporary URDF.
fn horizontal_pendulum(dir: &Path, friction: f64, velocity: f64) -> PathBuf {
    let text = std::fs::read_to_string(crate_path("urdf/pendulum1.urdf")).unwrap();
    let text = text
        .replace(
            r#"<dynamics damping="0.1" friction="0"/>"#,
            &format!(r#"<dynamics damping="0" friction="{friction}"/>"#),
        )
        .replace(
            r#"effort="1000" velocity="100""#,
            &format!(r#"effort="1000" velocity="{velocity}""#),
        );
    let path = dir.join("pendulum_flat.urdf");
    std::fs::write(&path, text).unwrap();
    path
}

/// The horizontal pendulum (I = 0.3 kg m² about its axis) under a constant torque.
fn pendulum_scene(urdf: &Path, tau: f64, qd0: f64, extra: &str) -> Scene {
    let text = format!(
        r#"[robot]
urdf = "{}"
q0 = [0.0]
qd0 = [{qd0}]
base_rpy = [1.5707963267948966, 0.0, 0.0]
{extra}

[plant]
kind = "analytic"
dt = 0.001
duration = 0.5

[controller]
kind = "torque"

[controller.torque]
tau = [{tau}]
"#,
        urdf.display()
    );
    Scene::from_str(&text, &crate_path("scenes/pendulum_flat.toml"), &[]).unwrap()
}

const INERTIA: f64 = 0.3;
const F_C: f64 = 1.0;

fn final_speed(scene: &Scene, plant: PlantKind) -> f64 {
    common::last(&run_completed(scene, plant).trace).qd[0]
}

#[test]
fn analytic_coulomb_friction_creeps_below_and_accelerates_above() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = horizontal_pendulum(dir.path(), F_C, 100.0);
    // Below F_c the joint creeps where the regularised friction balances τ: q̇ = v_s τ / F_c
    // (reached with time constant I v_s / F_c = 3 ms, long before t = 0.5 s).
    let tau = 0.5;
    let creep = final_speed(&pendulum_scene(&urdf, tau, 0.0, ""), PlantKind::Analytic);
    let expected = STICTION_VELOCITY * tau / F_C;
    assert!(
        ((creep - expected) / expected).abs() < 0.01,
        "creep {creep} vs {expected}"
    );
    // Above it, sliding (q̇ > v_s from the start): q̇(t) = q̇0 + (τ − F_c) t / I.
    let (tau, qd0, t) = (2.0, 0.5, 0.5);
    let slide = final_speed(&pendulum_scene(&urdf, tau, qd0, ""), PlantKind::Analytic);
    let expected = qd0 + (tau - F_C) * t / INERTIA;
    assert!(
        ((slide - expected) / expected).abs() < 0.01,
        "slide {slide} vs {expected}"
    );
    // From rest too: the regularised band is crossed in a few milliseconds.
    let from_rest = final_speed(&pendulum_scene(&urdf, tau, 0.0, ""), PlantKind::Analytic);
    let expected = (tau - F_C) * t / INERTIA;
    assert!(
        ((from_rest - expected) / expected).abs() < 0.01,
        "from rest {from_rest} vs {expected}"
    );
    eprintln!("analytic: creep {creep:.6e} rad/s, slide {slide:.9}, from rest {from_rest:.9}");
}

#[test]
fn rapier_dry_friction_sticks_below_and_slides_above() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = horizontal_pendulum(dir.path(), F_C, 100.0);
    let stuck = final_speed(&pendulum_scene(&urdf, 0.5, 0.0, ""), PlantKind::Rapier);
    assert!(stuck.abs() < 1e-6, "stuck {stuck}");
    let slide = final_speed(&pendulum_scene(&urdf, 2.0, 0.0, ""), PlantKind::Rapier);
    let expected = (2.0 - F_C) * 0.5 / INERTIA;
    assert!(
        ((slide - expected) / expected).abs() < 0.01,
        "slide {slide} vs {expected}"
    );
    eprintln!("rapier: stuck {stuck:.3e} rad/s, slide {slide:.9} vs {expected:.9}");
}

#[test]
fn armature_on_the_analytic_plant_is_crba_plus_its_diagonal() {
    // planar2 (closed form) and the UR5 (generic), at a state off every symmetry.
    for (urdf, armature) in [
        ("urdf/planar2.urdf", "[0.2, 0.05]"),
        ("urdf/ur5.urdf", "[0.3, 0.3, 0.2, 0.1, 0.1, 0.05]"),
    ] {
        let path = crate_path(urdf);
        let model = armlab::robot::load_urdf(&path, &Default::default()).unwrap();
        let n = model.dof();
        let q: Vec<f64> = (0..n).map(|i| 0.4 - 0.3 * i as f64).collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.2 * i as f64 - 0.5).collect();
        let tau: Vec<f64> = (0..n).map(|i| 2.0 - 0.7 * i as f64).collect();
        let fmt = |v: &[f64]| format!("{v:?}");
        let text = format!(
            "[robot]\nurdf = \"{}\"\nq0 = {}\nqd0 = {}\n[robot.actuators]\narmature = {armature}\n[plant]\nkind = \"analytic\"\ndt = 0.001\nduration = 0.01\n",
            path.display(),
            fmt(&q),
            fmt(&qd)
        );
        let scene = Scene::from_str(&text, &crate_path("scenes/armature.toml"), &[]).unwrap();
        let prepared = prepare(&scene).unwrap();
        let mut plant = analytic_plant(&scene, &prepared).unwrap();
        let qdd = plant.acceleration(&tau).unwrap();

        let a = scene.robot.actuators.armature.clone().unwrap();
        let mut data = Data::new(&model);
        crba(&model, &mut data, &q);
        let mut m = data.mass_matrix.clone();
        for i in 0..n {
            m[(i, i)] += a[i];
        }
        rnea(&model, &mut data, &q, &qd, &vec![0.0; n]);
        let rhs = DVector::from_fn(n, |i, _| {
            tau[i] - data.tau[i] - model.joints[i].damping * qd[i]
        });
        let expected = m.lu().solve(&rhs).unwrap();
        let worst = qdd
            .iter()
            .zip(expected.iter())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{urdf}: {qdd:?} vs {expected}");
    }
}

#[test]
fn armature_slows_both_plants_alike() {
    // The horizontal pendulum without friction: q̈ = τ / (I + a) on both plants.
    let dir = tempfile::tempdir().unwrap();
    let urdf = horizontal_pendulum(dir.path(), 0.0, 100.0);
    let a = 0.2;
    let scene = pendulum_scene(
        &urdf,
        1.0,
        0.0,
        &format!("[robot.actuators]\narmature = [{a}]"),
    );
    let expected = 1.0 * 0.5 / (INERTIA + a);
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let v = final_speed(&scene, plant);
        assert!(
            ((v - expected) / expected).abs() < 1e-6,
            "{plant:?}: {v} vs {expected}"
        );
    }
}

#[test]
fn the_internal_model_adds_the_armature_when_asked() {
    let base = "[robot]\nurdf = \"URDF\"\nq0 = [0.3, -0.5]\n[robot.actuators]\narmature = [0.2, 0.05]\n[plant]\nkind = \"analytic\"\ndt = 0.001\nduration = 0.01\nMODEL";
    let text = |model: &str| {
        base.replace(
            "URDF",
            &crate_path("urdf/planar2.urdf").display().to_string(),
        )
        .replace("MODEL", model)
    };
    let mass = |model: &str| {
        let scene =
            Scene::from_str(&text(model), &crate_path("scenes/armature.toml"), &[]).unwrap();
        let mut run = RunBuilder::new(&scene).external().build().unwrap();
        run.model_state().unwrap().mass_matrix().clone()
    };
    let plain = mass("");
    let with = mass("[controller.model]\narmature = true\n");
    let diff = with - plain;
    assert!((diff[(0, 0)] - 0.2).abs() < 1e-15 && (diff[(1, 1)] - 0.05).abs() < 1e-15);
    assert!(diff[(0, 1)] == 0.0 && diff[(1, 0)] == 0.0);
}

#[test]
fn the_velocity_reflex_stops_the_run_and_keeps_its_rows() {
    // 3 rad/s is reached at t = 0.9 s under τ = 1 N m on I = 0.3 kg m².
    let dir = tempfile::tempdir().unwrap();
    let urdf = horizontal_pendulum(dir.path(), 0.0, 3.0);
    let mut scene = pendulum_scene(
        &urdf,
        1.0,
        0.0,
        "[robot.actuators]\nvelocity_limit = \"stop\"",
    );
    scene.plant.duration = 2.0;
    let out = kept_run(&scene, PlantKind::Analytic).unwrap();
    assert_eq!(out.summary.status, "stopped");
    let at = out.summary.stopped_at.unwrap();
    assert!((at - 0.9).abs() < 2e-3, "stopped at {at}");
    let reason = out.summary.stop_reason.unwrap();
    assert!(
        reason.contains("joint1") && reason.contains("velocity"),
        "{reason}"
    );
    assert_eq!(out.trace.samples.len(), (at / 0.001).round() as usize + 1);
    // The default leaves the run alone.
    scene.robot.actuators.velocity_limit = Default::default();
    assert_eq!(
        kept_run(&scene, PlantKind::Analytic)
            .unwrap()
            .summary
            .status,
        "completed"
    );
}
