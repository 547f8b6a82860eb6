//! Issue 12: Cartesian references interpolate the tool orientation by slerp, on the position's
//! own timing, and the pose laws follow R_d(t) with ω_d, α_d fed forward on the angular rows
//! (src/reference/orientation_path.rs, docs/interaction_control.md).
//!
//! The oracle for tracking is what the law would do without the feed-forward: a PD on the
//! rotation vector lags a turn at rate ω by about (K_D/K_P)|ω|. panda_pose_slerp's first segment
//! turns 0.67 rad in 1.5 s on a quintic (peak rate 1.875 · 0.67 / 1.5 = 0.84 rad/s), so a lag of
//! 40/400 · 0.84 ≈ 0.08 rad; with the feed-forward the exact-model loop is left with the 1 ms
//! control period's hold and the log map's second-order terms.

mod common;
use armlab::run::Finished as RunOutput;
use armlab::scene::PlantKind;
use armlab::task::orientation::{from_rpy, rotation_error, slerp};
use armlab::task::Task;
use common::{armlab, assert_bad_input, crate_path, load_scene_at, robot, run_completed};
use nalgebra::Isometry3;
use std::path::{Path, PathBuf};

/// Tracking bound while the path turns, rad: measured 2.7e-5 (analytic) and 4.2e-5 (rapier) for
/// os_inverse_dynamics, 800× below the 0.08 rad lag without the feed-forward.
const TURN_TRACKING: f64 = 1e-4;
/// Position tracking along the same path, m: measured 5.6e-6 and 7.3e-6.
const LINE_TRACKING: f64 = 5e-5;
/// At rest after the path: the loop's exponential decay over a second (measured ≤ 2.4e-9 rad).
const AT_REST: f64 = 1e-6;

fn extra(s: &armlab::record::Sample, name: &str) -> f64 {
    s.extras
        .iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no {name} column"))
        .1
}

/// (largest orientation error, largest position error, last orientation error) of a run.
fn tracking(out: &RunOutput) -> (f64, f64, f64) {
    let samples = &out.trace.samples;
    let orientation = samples
        .iter()
        .map(|s| extra(s, "orientation_error"))
        .fold(0.0f64, f64::max);
    let position = samples
        .iter()
        .map(|s| {
            let r = nalgebra::Vector3::new(extra(s, "x_ref"), extra(s, "y_ref"), extra(s, "z_ref"));
            (s.ee - r).norm()
        })
        .fold(0.0f64, f64::max);
    let last = extra(samples.last().expect("samples"), "orientation_error");
    (orientation, position, last)
}

#[test]
fn the_panda_follows_a_slerped_pose_path_on_both_plants() {
    let sc = load_scene_at(&crate_path("scenes/panda_pose_slerp.toml"), &[]);
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let out = run_completed(&sc, plant);
        let (orientation, position, last) = tracking(&out);
        println!(
            "panda_pose_slerp on {plant:?}: orientation error ≤ {orientation:.2e} rad, position error ≤ {position:.2e} m, at rest {last:.2e} rad"
        );
        assert!(
            orientation <= TURN_TRACKING,
            "{plant:?}: {orientation:e} rad"
        );
        assert!(position <= LINE_TRACKING, "{plant:?}: {position:e} m");
        assert!(last <= AT_REST, "{plant:?}: at rest {last:e} rad");
        // The column is the tool's angle from R_d(t), computed here from q on its own: at the
        // interior waypoint (t = 1.5 s) R_d is the written orientation.
        let mid = out
            .trace
            .samples
            .iter()
            .find(|s| (s.t - 1.5).abs() < 1e-9)
            .expect("a sample at 1.5 s");
        let mut tool = Task::pose(robot("panda"), Some(Isometry3::identity()), 0.0).unwrap();
        let r = tool.update(&mid.q, &mid.qd).rotation;
        let written = from_rpy(sc.reference.orientations_rpy.as_ref().unwrap()[1]).unwrap();
        let e = rotation_error(&written, &r).norm();
        assert!(
            (e - extra(mid, "orientation_error")).abs() < 1e-6,
            "{plant:?}: tool {e:e} rad from the waypoint, column {}",
            extra(mid, "orientation_error")
        );
        assert!(e <= TURN_TRACKING, "{plant:?}: {e:e} rad from the waypoint");
    }
}

#[test]
fn impedance_and_admittance_feed_the_turn_forward_too() {
    let path = crate_path("scenes/panda_pose_slerp.toml");
    let md = "controller.md=[1.0, 1.0, 1.0, 0.05, 0.05, 0.05]".to_string();
    for (law, extra_keys) in [
        ("impedance", vec![]),
        (
            "admittance",
            vec![
                "controller.inner_kp=2500.0".to_string(),
                "controller.inner_kd=100.0".to_string(),
            ],
        ),
    ] {
        let mut overrides = vec![format!("controller.kind={law}"), md.clone()];
        overrides.extend(extra_keys);
        let out = run_completed(&load_scene_at(&path, &overrides), PlantKind::Analytic);
        let (orientation, position, last) = tracking(&out);
        println!("{law}: orientation error ≤ {orientation:.2e} rad, position ≤ {position:.2e} m");
        // In free space the compliant frame of admittance is R_d(t) itself and impedance is
        // inverse dynamics with K_P/M_d: both track at least as well as os_inverse_dynamics.
        assert!(orientation <= TURN_TRACKING, "{law}: {orientation:e} rad");
        assert!(position <= LINE_TRACKING, "{law}: {position:e} m");
        assert!(last <= AT_REST, "{law}: at rest {last:e} rad");
    }
}

/// A scene file in a temporary directory, from `panda_pose_slerp` with its `[reference]` table
/// replaced.
fn with_reference(dir: &Path, name: &str, reference: &str) -> PathBuf {
    let text = std::fs::read_to_string(crate_path("scenes/panda_pose_slerp.toml")).unwrap();
    let head = &text[..text.find("[reference]").expect("a reference table")];
    let path = dir.join(format!("{name}.toml"));
    let head = head.replace("../urdf/", &format!("{}/", crate_path("urdf").display()));
    std::fs::write(&path, format!("{head}[reference]\n{reference}\n")).unwrap();
    path
}

#[test]
fn a_line_turns_at_a_constant_rate_and_a_double_s_rides_its_profile() {
    let dir = tempfile::tempdir().unwrap();
    let down = from_rpy([std::f64::consts::PI, 0.0, 0.0]).unwrap();
    let end = from_rpy([std::f64::consts::PI, 0.0, 0.5]).unwrap();
    for (name, reference) in [
        (
            "line",
            "kind = \"cartesian_line\"\nvelocity = [0.0, 0.0, -0.05]\nduration = 1.0\norientation_rpy = [3.141592653589793, 0.0, 0.5]",
        ),
        (
            "double_s",
            "kind = \"double_s\"\nspace = \"cartesian\"\ntarget = [0.35, 0.05, 0.45]\nv_max = 0.2\na_max = 1.0\nj_max = 10.0\norientation_rpy = [3.141592653589793, 0.0, 0.5]",
        ),
    ] {
        let path = with_reference(dir.path(), name, reference);
        let sc = load_scene_at(&path, &[]);
        let prepared = armlab::assemble::prepare(&sc).unwrap();
        let reference = armlab::assemble::build_controller_reference(&sc, &prepared).unwrap();
        // The path starts at the tool's orientation at q0 (pointing down) and ends at the
        // written one, at rest.
        let first = reference.sample(0.0).orientation.expect("an orientation path");
        assert!(first.rotation.angle_to(&down) < 1e-5, "{name}");
        let t_end = reference.end_time().unwrap();
        let last = reference.sample(t_end + 0.1).orientation.unwrap();
        assert!(last.rotation.angle_to(&end) < 1e-12, "{name}");
        assert_eq!(last.angular_velocity.norm(), 0.0, "{name}");
        // Midway in time the line is midway in angle (constant rate); the double-S, symmetric
        // in time, is midway too.
        let mid = reference.sample(t_end / 2.0).orientation.unwrap();
        let tool_down = first.rotation;
        assert!(
            mid.rotation.angle_to(&slerp(&tool_down, &end, 0.5)) < 1e-9,
            "{name}"
        );
        let out = run_completed(&sc, PlantKind::Analytic);
        let (orientation, _, at_rest) = tracking(&out);
        println!("{name}: orientation error ≤ {orientation:.2e} rad, at rest {at_rest:.2e}");
        // The line's rate steps at both ends (as its velocity does). For the critically damped
        // loop (ω_n = √K_P = 20 rad/s) a step Δω in the rate leaves e(t) = Δω t e^(−ω_n t), at
        // most Δω/(e ω_n) = 0.5/(20 e) = 9.2e-3 rad; measured 9.5e-3 (the step's ZOH adds).
        // The double-S turns its 0.5 rad in about 0.5 s (peak ~2 rad/s, a 0.2 rad lag without
        // the feed-forward); measured 1.2e-4 rad.
        let bound = if name == "line" { 1.2e-2 } else { 3e-4 };
        assert!(orientation <= bound, "{name}: {orientation:e} rad");
        assert!(at_rest <= 1e-4, "{name}: at rest {at_rest:e} rad");
    }
}

#[test]
fn orientation_keys_that_cannot_be_followed_exit_2_naming_the_key() {
    let scene = crate_path("scenes/panda_pose_slerp.toml");
    let scene = scene.to_str().unwrap();
    let cases: [(&[&str], &str); 4] = [
        (
            &["--set", "reference.orientations_rpy=[[3.14, 0.0, 0.0]]"],
            "reference.orientations_rpy: expected 3 orientations (one per waypoint), got 1",
        ),
        (
            &["--set", "controller.task=\"position\""],
            "reference.orientations_rpy: the controller's task has no angular rows",
        ),
        (
            &["--set", "reference.space=\"joint\""],
            "reference.orientations_rpy: expected reference.space = \"cartesian\"",
        ),
        (
            &[
                "--set",
                "reference.orientations=[[1.0, 0.0, 0.0, 0.0], [1.0, 0.5, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]]",
            ],
            "reference.orientations_rpy: give either orientations",
        ),
    ];
    for (args, needle) in cases {
        let mut all = vec!["run", scene, "--plant", "analytic"];
        all.extend_from_slice(args);
        assert_bad_input(&armlab(&all), needle);
    }
    // A quaternion that is not unit names the waypoint's entry.
    let dir = tempfile::tempdir().unwrap();
    let path = with_reference(
        dir.path(),
        "bad_quaternion",
        "kind = \"quintic\"\nspace = \"cartesian\"\nwaypoints = [[0.30689, 0.0, 0.48688], [0.4, 0.1, 0.4]]\ntimes = [0.0, 1.0]\norientations = [[0.0, 1.0, 0.0, 0.0], [1.0, 0.5, 0.0, 0.0]]",
    );
    assert_bad_input(
        &armlab(&["run", path.to_str().unwrap(), "--plant", "analytic"]),
        "reference.orientations.1: expected a unit quaternion",
    );
    // A joint-space law would drop the orientation (it follows the ee position through IK).
    let good = with_reference(
        dir.path(),
        "good",
        "kind = \"quintic\"\nspace = \"cartesian\"\nwaypoints = [[0.30689, 0.0, 0.48688], [0.4, 0.1, 0.4]]\ntimes = [0.0, 1.0]\norientations = [[0.0, 1.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]]",
    );
    let text = std::fs::read_to_string(good).unwrap();
    let controller = &text[text.find("[controller]").unwrap()..text.find("[reference]").unwrap()];
    let joint_law = dir.path().join("joint_law.toml");
    std::fs::write(
        &joint_law,
        text.replace(
            controller,
            "[controller]\nkind = \"pd\"\nkp = 100.0\nkd = 20.0\n\n",
        ),
    )
    .unwrap();
    assert_bad_input(
        &armlab(&["run", joint_law.to_str().unwrap(), "--plant", "analytic"]),
        "reference.orientations: controller.kind \"pd\" does not follow a tool orientation",
    );
    // A sine has no path parameter to slerp along.
    let path = with_reference(
        dir.path(),
        "sine",
        "kind = \"sine\"\nspace = \"cartesian\"\namplitude = [0.0, 0.05, 0.0]\nomega = 1.0\norientation = [0.0, 1.0, 0.0, 0.0]",
    );
    assert_bad_input(
        &armlab(&["run", path.to_str().unwrap(), "--plant", "analytic"]),
        "reference.orientation: not used by reference kind \"sine\"",
    );
}
