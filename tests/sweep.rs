//! `armlab sweep`: combinations, determinism across thread counts, failing runs as rows, the CSV
//! and the command line.

mod common;

use armlab::scene::PlantKind;
use armlab::sweep::{run_sweep, SweepError, SweepOptions, Vary};
use common::crate_path;
use std::process::Command;

/// Seed 000's comparison: three laws × three mass cases on planar2_hold.
fn comparison() -> Vec<Vary> {
    vec![
        Vary::parse("controller.model.mass_scale=1.1,1.2,1.3").unwrap(),
        Vary::parse("controller.kind=inertia_pd,computed_torque,adaptive_mass").unwrap(),
    ]
}

fn options(jobs: usize) -> SweepOptions {
    SweepOptions {
        jobs,
        plant: Some(PlantKind::Analytic),
        ..SweepOptions::default()
    }
}

#[test]
fn same_rows_with_one_and_two_jobs() {
    let scene = crate_path("scenes/planar2_hold.toml");
    let one = run_sweep(&scene, &comparison(), &options(1)).unwrap();
    let two = run_sweep(&scene, &comparison(), &options(2)).unwrap();
    assert_eq!(one.rows.len(), 9);
    // Bit-identical: every run is deterministic and rows are ordered by combination index.
    assert_eq!(one.rows, two.rows);
    assert_eq!(one.csv_records(), two.csv_records());
    for (i, row) in one.rows.iter().enumerate() {
        assert_eq!(row.index, i);
        assert!(row.succeeded(), "{row:?}");
    }
    // First key slowest: rows 0..3 are mass × 1.1 with the three laws in order.
    assert_eq!(one.rows[0].values, vec!["1.1", "inertia_pd"]);
    assert_eq!(one.rows[5].values, vec!["1.2", "adaptive_mass"]);
    // The rows carry the figures of the runs: computed torque with masses × 1.1 settles at
    // docs/design.md's e_ss = (−0.0853°, 0.0187°) (to its printed digits).
    let ct = one.rows[1].outcome.as_ref().unwrap();
    let e = &ct.metrics.steady_state_error;
    assert!(
        (e[0].to_degrees() + 0.0853).abs() < 5e-5 && (e[1].to_degrees() - 0.0187).abs() < 5e-5,
        "{e:?}"
    );
    // adaptive_mass records its estimates: they are the last columns of its rows.
    let ad = one.rows[2].outcome.as_ref().unwrap();
    let names: Vec<&str> = ad.final_extras.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, vec!["m_hat.link1", "m_hat.link2"]);
}

/// The cancel flag: set while the sweep runs, the running combinations stop at their next step
/// ("interrupted", as on SIGINT) and the others do not start (their rows are errors saying so).
#[test]
fn a_cancelled_sweep_ends_within_a_step_of_each_run() {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;

    let scene = crate_path("scenes/planar2_hold.toml");
    let cancel = Arc::new(AtomicBool::new(false));
    let options = SweepOptions {
        jobs: 2,
        plant: Some(PlantKind::Rapier),
        // Long runs: hundreds of seconds each uncancelled.
        overrides: vec!["plant.duration=300".into()],
        cancel: Some(cancel.clone()),
        ..SweepOptions::default()
    };
    let setter = {
        let cancel = cancel.clone();
        std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_millis(200));
            cancel.store(true, Ordering::Relaxed);
        })
    };
    let start = std::time::Instant::now();
    let result = run_sweep(&scene, &comparison(), &options).unwrap();
    setter.join().unwrap();
    assert!(
        start.elapsed().as_secs_f64() < 10.0,
        "{:?}",
        start.elapsed()
    );
    assert_eq!(result.rows.len(), 9);
    for row in &result.rows {
        match &row.outcome {
            Ok(f) => {
                assert_eq!(f.status, "interrupted", "{row:?}");
                assert_eq!(
                    f.stop_reason.as_deref(),
                    Some("interrupted by SIGINT"),
                    "{row:?}"
                );
            }
            Err(e) => assert_eq!(e, armlab::batch::NOT_RUN),
        }
    }
}

/// Bad input in any combination refuses the whole sweep before a run starts (exit code 2 on the
/// command line), with the combination and the key named: an out-of-range value
/// (`mass_scale = -1`), a key the selected law does not take (`pd` has no
/// `[controller.design]`), a key that does not exist.
#[test]
fn bad_combinations_refuse_the_sweep_before_any_run() {
    let scene = crate_path("scenes/planar2_hold.toml");
    let cases = [
        (
            vec!["controller.model.mass_scale=1.0,-1"],
            "sweep combination 2 of 2 (controller.model.mass_scale=-1)",
            "controller.model.mass_scale",
        ),
        (
            vec!["controller.kind=computed_torque,pd"],
            "sweep combination 2 of 2 (controller.kind=pd)",
            "controller.design: not a key of `pd`",
        ),
        (
            vec!["controller.bogus=1,2"],
            "sweep combination 1 of 2",
            "controller.bogus",
        ),
        (
            vec!["plant.dt=0.001,1e-12"],
            "sweep combination 2 of 2",
            "plant.dt",
        ),
    ];
    for (varies, combination, key) in cases {
        let varies: Vec<Vary> = varies.iter().map(|v| Vary::parse(v).unwrap()).collect();
        let err = run_sweep(&scene, &varies, &options(2)).unwrap_err();
        assert!(matches!(err, SweepError::BadInput(_)), "{err:?}");
        let err = err.to_string();
        assert!(
            err.contains(combination) && err.contains(key) && err.contains("planar2_hold.toml"),
            "{err}"
        );
        assert!(!err.contains('\n'), "{err}");
    }
    // The product of the value counts is bounded before the combinations are listed.
    let values = (0..100)
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(",");
    let huge: Vec<Vary> = ["a", "b", "c"]
        .iter()
        .map(|k| Vary::parse(&format!("{k}={values}")).unwrap())
        .collect();
    let err = run_sweep(&scene, &huge, &options(1))
        .unwrap_err()
        .to_string();
    assert!(err.contains("combinations"), "{err}");
}

/// What only a run can tell stays a row: a run that stops (blow-up), and a Cartesian path the
/// arm cannot follow (found by the IK along the path, when the run is built).
#[test]
fn failing_runs_are_rows() {
    // The pendulum scene's adaptation at 1 ms sampling blows up (docs/joint_control.md).
    let pend = crate_path("scenes/pendulum1_slotine_li.toml");
    let r = run_sweep(
        &pend,
        &[Vary::parse("plant.dt=0.0001,0.001").unwrap()],
        &options(2),
    )
    .unwrap();
    assert!(r.rows[0].succeeded(), "{:?}", r.rows[0]);
    let f = r.rows[1].outcome.as_ref().unwrap();
    assert_eq!(f.status, "stopped");
    assert!(r.rows[1].problem().unwrap().contains("blow-up"));

    // 5 m/s upwards for 1 s leaves planar2's 2 m reach.
    let line = crate_path("scenes/planar2_line.toml");
    let result = run_sweep(
        &line,
        &[Vary::parse("reference.velocity=[0.0,0.0,0.8],[0.0,0.0,5.0]").unwrap()],
        &options(2),
    )
    .unwrap();
    assert_eq!(result.rows.len(), 2);
    assert!(result.rows[0].succeeded(), "{:?}", result.rows[0]);
    let p = result.rows[1].problem().unwrap();
    assert!(
        p.contains("planar2_line.toml") && p.contains("reference"),
        "{p}"
    );
    assert!(!p.contains('\n'));
    assert_eq!(result.failures(), 1);
    let table = result.table();
    assert_eq!(table.lines().count(), 3);
    assert!(table.lines().nth(2).unwrap().contains("error: "), "{table}");
}

#[test]
fn bad_sweep_input_is_an_error() {
    let scene = crate_path("scenes/planar2_hold.toml");
    assert!(Vary::parse("controller.kind").is_err());
    let twice = vec![Vary::parse("a=1").unwrap(), Vary::parse("a=2").unwrap()];
    assert!(run_sweep(&scene, &twice, &options(1)).is_err());
    assert!(run_sweep(&scene, &[], &options(1)).is_err());
    assert!(run_sweep(&scene, &comparison(), &options(0)).is_err());
    let missing = crate_path("scenes/no_such_scene.toml");
    let err = run_sweep(&missing, &comparison(), &options(1))
        .unwrap_err()
        .to_string();
    assert!(err.contains("no_such_scene.toml"), "{err}");
}

#[test]
fn csv_has_one_row_per_run() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sweep.csv");
    let scene = crate_path("scenes/planar2_hold.toml");
    // pd without [controller.design] (its gains given instead) so that every combination is
    // valid; adaptive_mass and computed_torque take the design.
    let varies = vec![Vary::parse("controller.kind=computed_torque,adaptive_mass").unwrap()];
    let result = run_sweep(&scene, &varies, &options(2)).unwrap();
    result.write_csv(&path).unwrap();
    let mut reader = csv::Reader::from_path(&path).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        &header[..5],
        ["index", "controller.kind", "plant", "status", "error"]
    );
    assert!(header.contains(&"steady_state_error.joint1".to_string()));
    assert!(header.contains(&"m_hat.link2".to_string()));
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 2);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    // The CSV is SI (radians) and round-trips the summary's numbers exactly.
    let e: f64 = rows[0][col("steady_state_error.joint1")].parse().unwrap();
    let want = result.rows[0]
        .outcome
        .as_ref()
        .unwrap()
        .metrics
        .steady_state_error[0];
    assert_eq!(e, want);
    // Non-adaptive rows leave the estimate columns empty.
    assert_eq!(&rows[0][col("m_hat.link1")], "");
    assert_ne!(&rows[1][col("m_hat.link1")], "");
    // A failed row has its error.
    let line = crate_path("scenes/planar2_line.toml");
    let failed = run_sweep(
        &line,
        &[Vary::parse("reference.velocity=[0.0,0.0,5.0]").unwrap()],
        &options(1),
    )
    .unwrap();
    failed.write_csv(&path).unwrap();
    let mut reader = csv::Reader::from_path(&path).unwrap();
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(&rows[0][3], "error");
    assert!(rows[0][4].contains("reference"), "{:?}", &rows[0]);
}

#[test]
fn cli_sweep_prints_the_table_and_exit_codes() {
    let exe = env!("CARGO_BIN_EXE_armlab");
    let scene = crate_path("scenes/planar2_hold.toml");
    let out = Command::new(exe)
        .args([
            "sweep",
            scene.to_str().unwrap(),
            "--plant",
            "analytic",
            "--jobs",
            "2",
        ])
        .args(["--vary", "controller.model.mass_scale=1.1,1.3"])
        .args(["--vary", "controller.kind=computed_torque,adaptive_mass"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(stdout.lines().count(), 5, "{stdout}");
    assert!(stdout.lines().next().unwrap().contains("e_ss joint1 [deg]"));
    assert!(stdout.contains("-0.08529"), "{stdout}");
    // Bad --vary: exit code 2, one line on stderr, nothing on stdout.
    let out = Command::new(exe)
        .args([
            "sweep",
            scene.to_str().unwrap(),
            "--vary",
            "controller.kind",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    assert_eq!(String::from_utf8_lossy(&out.stderr).lines().count(), 1);
    // A bad value in one combination: exit code 2 before any run, one line, nothing on stdout.
    let out = Command::new(exe)
        .args(["sweep", scene.to_str().unwrap(), "--plant", "analytic"])
        .args(["--vary", "controller.model.mass_scale=1.0,-1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("mass_scale"), "{stderr}");
    // A failing row: the table is printed, the exit code is 1.
    let line = crate_path("scenes/planar2_line.toml");
    let out = Command::new(exe)
        .args(["sweep", line.to_str().unwrap(), "--plant", "analytic"])
        .args(["--vary", "reference.velocity=[0.0,0.0,0.8],[0.0,0.0,5.0]"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("completed") && stdout.contains("error: "),
        "{stdout}"
    );
}
