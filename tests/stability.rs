//! `armlab stability`: a map through the command line (its CSV columns and its PNG), the
//! theory's boundary against the analytic plant on a whole map, and the map's bad input (one
//! line, exit 2, nothing written).

mod common;

use armlab::scene::{PlantKind, Scene};
use armlab::stability::predict::predict;
use armlab::stability::{run_map, Axis, StabilityOptions};
use common::{assert_bad_input, crate_path, stderr};
use std::process::Command;

fn stability(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_armlab"))
        .arg("stability")
        .args(args)
        .output()
        .expect("armlab runs")
}

#[test]
fn a_3x3_map_writes_its_csv_columns_and_png_on_both_plants() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("map");
    let scene = crate_path("scenes/scara3_compliance_map.toml");
    let o = stability(&[
        scene.to_str().unwrap(),
        "--vary",
        "controller.kp.2=5000:50000:3",
        "--vary",
        "objects.0.stiffness=2000:20000:3",
        "--plant",
        "both",
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("stability.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "controller.kp.2,objects.0.stiffness,predicted_margin,predicted_stable,\
         analytic_outcome,analytic_envelope_ratio,analytic_stopped,analytic_contact_lost,\
         rapier_outcome,rapier_envelope_ratio,rapier_stopped,rapier_contact_lost"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 9);
    // First key slowest, LO to HI inclusive.
    assert_eq!((rows[0][0], rows[0][1]), ("5000", "2000"));
    assert_eq!((rows[5][0], rows[5][1]), ("27500", "20000"));
    for r in &rows {
        assert!(["stable", "unstable"].contains(&r[4]), "{r:?}");
        assert!(["stable", "unstable", "error"].contains(&r[8]), "{r:?}");
    }
    let png = std::fs::read(out.join("stability.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn on_the_analytic_plant_prediction_and_outcome_agree_away_from_the_boundary() {
    let axes = [
        Axis::parse("controller.kp.2=5000:50000:10").unwrap(),
        Axis::parse("objects.0.stiffness=2000:20000:10").unwrap(),
    ];
    let options = StabilityOptions {
        jobs: 2,
        plants: vec![PlantKind::Analytic],
        ..StabilityOptions::default()
    };
    let map = run_map(
        &crate_path("scenes/scara3_compliance_map.toml"),
        &axes,
        &options,
    )
    .unwrap();
    let unstable = map.cells.iter().filter(|c| !c.prediction.stable).count();
    assert!(
        unstable > 10 && unstable < 90,
        "the boundary must cross the grid: {unstable} predicted unstable"
    );
    let a = map.agreement(0);
    assert!(a.compared >= 60, "{a:?}");
    assert!(a.holds(), "{a:?}");
    assert!(armlab::report::stability::agreement_check(&map, 0).1);
    // The same outcomes against the theory of a loop sampled twice as fast (a wrong control
    // period in the prediction): its boundary leaves the grid and the check fails.
    let mut wrong = map.clone();
    for cell in &mut wrong.cells {
        let sets = vec![
            format!("controller.kp.2={}", cell.values[0]),
            format!("objects.0.stiffness={}", cell.values[1]),
            "plant.control_period=0.001".to_string(),
        ];
        let scene = Scene::load(&crate_path("scenes/scara3_compliance_map.toml"), &sets).unwrap();
        cell.prediction = predict(&scene).unwrap();
    }
    let (disagreements, pass) = armlab::report::stability::agreement_check(&wrong, 0);
    assert!(!pass && disagreements >= 20.0, "{disagreements}");
}

/// `armlab stability SCENE ARGS.. --out DIR/map` in a fresh folder, asserting that nothing was
/// written; the output, for the caller's checks of the refusal.
fn refused_map(scene: &str, args: &[&str]) -> std::process::Output {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("map");
    let scene = crate_path(scene);
    let mut all = vec![scene.to_str().unwrap()];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", out.to_str().unwrap()]);
    let o = stability(&all);
    assert!(!out.exists(), "{}", stderr(&o));
    o
}

#[test]
fn a_key_that_does_not_exist_is_refused_and_nothing_is_written() {
    let o = refused_map(
        "scenes/scara3_compliance_map.toml",
        &[
            "--vary",
            "controller.bogus=1:2:3",
            "--vary",
            "objects.0.stiffness=2000:20000:3",
        ],
    );
    assert_bad_input(&o, "controller.bogus");
}

#[test]
fn more_than_1e5_cells_are_refused_and_nothing_is_written() {
    let scene = "scenes/scara3_compliance_map.toml";
    let o = refused_map(
        scene,
        &[
            "--vary",
            "controller.kp.2=5000:50000:1000",
            "--vary",
            "objects.0.stiffness=2000:20000:101",
        ],
    );
    assert_bad_input(&o, "expected at most 100000 cells, got 1000 × 101");
    let one_axis = refused_map(scene, &["--vary", "controller.kp.2=5000:50000:3"]);
    assert_bad_input(&one_axis, "expected exactly two --vary");
}

#[test]
fn a_scene_without_an_equilibrium_is_refused_and_nothing_is_written() {
    // The sine reference never comes to rest: the loop has no equilibrium to linearise about.
    let o = refused_map(
        "scenes/scara3_pd_gravity_sine.toml",
        &[
            "--vary",
            "controller.kp=40:60:2",
            "--vary",
            "controller.kd=4:6:2",
        ],
    );
    assert_bad_input(&o, "equilibrium");
    assert!(
        stderr(&o).contains("stability cell 1 of 4"),
        "{}",
        stderr(&o)
    );
}
