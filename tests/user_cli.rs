//! A user's own `armlab`: `cli::main_with` with the law of examples/user_law added, driven as a
//! person would drive it: `run`, `--set` of the law's keys, `sweep --vary` over its own key,
//! `compare`, and its bad input. This binary is that program when `ARMLAB_USER_CLI` is set; run
//! as a test it spawns itself so.

#[path = "../examples/user_law/cartesian_spring.rs"]
mod cartesian_spring;

use std::path::Path;
use std::process::{Command, ExitCode, Output};

const AS_CLI: &str = "ARMLAB_USER_CLI";

/// One case: a temporary folder in, what went wrong out.
type Case = fn(&Path) -> Result<(), String>;

fn main() -> ExitCode {
    if std::env::var_os(AS_CLI).is_some() {
        let mut registry = armlab::scene::Registry::with_builtins();
        if let Err(e) = cartesian_spring::register(&mut registry) {
            eprintln!("{e}");
            return ExitCode::from(1);
        }
        return armlab::cli::main_with(registry);
    }
    let cases: [(&str, Case); 4] = [
        ("run_with_the_user_law", run_with_the_user_law),
        ("sweep_over_the_user_laws_key", sweep_over_the_user_laws_key),
        ("compare_with_the_user_law", compare_with_the_user_law),
        (
            "bad_input_names_the_user_laws_key",
            bad_input_names_the_user_laws_key,
        ),
    ];
    let mut failed = 0;
    for (name, case) in cases {
        let dir = tempfile::tempdir().expect("temporary folder");
        match case(dir.path()) {
            Ok(()) => println!("test {name} ... ok"),
            Err(e) => {
                failed += 1;
                println!("test {name} ... FAILED\n{e}");
            }
        }
    }
    println!("{} passed, {failed} failed", cases.len() - failed);
    if failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

/// This program as the user's command line.
fn user_armlab(args: &[&str]) -> Output {
    Command::new(std::env::current_exe().expect("the test binary"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env(AS_CLI, "1")
        .args(args)
        .output()
        .expect("spawn")
}

fn ok(o: &Output) -> Result<String, String> {
    if o.status.success() {
        Ok(String::from_utf8_lossy(&o.stdout).into_owned())
    } else {
        Err(format!(
            "exit {:?}: {}",
            o.status.code(),
            String::from_utf8_lossy(&o.stderr)
        ))
    }
}

fn check(cond: bool, what: impl FnOnce() -> String) -> Result<(), String> {
    if cond {
        Ok(())
    } else {
        Err(what())
    }
}

const SCENE: &str = "scenes/scara3_compliance_equal.toml";

fn run_with_the_user_law(dir: &Path) -> Result<(), String> {
    let csv = dir.join("out.csv");
    let csv_arg = csv.to_str().unwrap();
    let o = user_armlab(&[
        "run",
        SCENE,
        "--plant",
        "analytic",
        "--json",
        "--csv",
        csv_arg,
        "--set",
        "controller.kind=cartesian_spring",
        "--set",
        "controller.kd=[20, 20, 10]",
        // The plate's spring alone: its surface in series made stiff enough to vanish.
        "--set",
        "objects.0.contact_stiffness=1e10",
    ]);
    let summary: serde_json::Value =
        serde_json::from_str(&ok(&o)?).map_err(|e| format!("summary: {e}"))?;
    check(
        summary["extra"]["controller"]["kd"] == serde_json::json!([20.0, 20.0, 10.0]),
        || format!("the law's info: {}", summary["extra"]["controller"]),
    )?;
    let force = summary["final"]["force"][2].as_f64().unwrap_or(f64::NAN);
    // K = K_P = 100 N/m: the tool settles half way, f = 2.5 N.
    check((force - 2.5).abs() < 1e-6, || {
        format!("final force {force}")
    })?;
    let text = std::fs::read_to_string(&csv).map_err(|e| e.to_string())?;
    let header = text.lines().next().unwrap_or_default();
    check(header.contains("damping_x,damping_y,damping_z"), || {
        format!("header {header}")
    })
}

fn sweep_over_the_user_laws_key(dir: &Path) -> Result<(), String> {
    let csv = dir.join("sweep.csv");
    let o = user_armlab(&[
        "sweep",
        SCENE,
        "--plant",
        "analytic",
        "--jobs",
        "2",
        "--csv",
        csv.to_str().unwrap(),
        "--set",
        "controller.kind=cartesian_spring",
        "--set",
        "controller.kd=[20, 20, 10]",
        "--vary",
        "controller.kp=50,100",
    ]);
    ok(&o)?;
    let text = std::fs::read_to_string(&csv).map_err(|e| e.to_string())?;
    check(text.lines().count() == 3, || format!("sweep rows:\n{text}"))?;
    // Its own key: with kd in the file, zeta is refused for every combination before any run.
    let o = user_armlab(&[
        "sweep",
        SCENE,
        "--plant",
        "analytic",
        "--set",
        "controller.kind=cartesian_spring",
        "--vary",
        "controller.cartesian_spring.zeta=0.7,1.0",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    check(
        o.status.code() == Some(1) || o.status.code() == Some(0),
        || format!("exit {:?}: {stderr}", o.status.code()),
    )?;
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    check(
        stdout.contains("give either kd or [controller.cartesian_spring] zeta"),
        || format!("the rows' error:\n{stdout}\n{stderr}"),
    )?;
    // A scene without kd: the sweep over zeta runs, two rows.
    let scene = dir.join("no_kd.toml");
    let text = std::fs::read_to_string(SCENE)
        .map_err(|e| e.to_string())?
        .replace("kd = [20.0, 20.0, 10.0]\n", "")
        .replace("../urdf/", &format!("{}/urdf/", env!("CARGO_MANIFEST_DIR")));
    std::fs::write(&scene, text).map_err(|e| e.to_string())?;
    let csv = dir.join("zeta.csv");
    let o = user_armlab(&[
        "sweep",
        scene.to_str().unwrap(),
        "--plant",
        "analytic",
        "--csv",
        csv.to_str().unwrap(),
        "--set",
        "controller.kind=cartesian_spring",
        "--vary",
        "controller.cartesian_spring.zeta=0.7,1.0",
    ]);
    ok(&o)?;
    let rows = std::fs::read_to_string(&csv).map_err(|e| e.to_string())?;
    check(
        rows.lines().count() == 3
            && rows
                .lines()
                .skip(1)
                .all(|r| r.contains(",analytic,completed,,")),
        || format!("zeta rows:\n{rows}"),
    )
}

fn compare_with_the_user_law(_: &Path) -> Result<(), String> {
    let o = user_armlab(&[
        "compare",
        SCENE,
        "--json",
        "--set",
        "controller.kind=cartesian_spring",
        "--set",
        "controller.kd=[20, 20, 10]",
        "--set",
        "plant.duration=0.5",
    ]);
    let c: serde_json::Value =
        serde_json::from_str(&ok(&o)?).map_err(|e| format!("compare: {e}"))?;
    // Both plants ran the user's law: each side's summary names it.
    let laws: Vec<&serde_json::Value> = ["rapier", "analytic"]
        .iter()
        .map(|p| &c[p]["extra"]["controller"]["law"])
        .collect();
    check(
        laws.iter()
            .all(|l| l.as_str() == Some("tau = g(q) + J^T (K_P (x_d - x) - D xd)")),
        || format!("compare document: {c}"),
    )
}

fn bad_input_names_the_user_laws_key(_: &Path) -> Result<(), String> {
    let o = user_armlab(&[
        "run",
        SCENE,
        "--set",
        "controller.kind=cartesian_spring",
        "--set",
        "controller.cartesian_spring.zeta=-1",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    check(o.status.code() == Some(2), || {
        format!("exit {:?}", o.status.code())
    })?;
    check(stderr.lines().count() == 1, || {
        format!("not one line: {stderr}")
    })?;
    check(stderr.contains("controller.cartesian_spring.zeta"), || {
        stderr.clone()
    })?;
    // The shipped armlab does not know the law.
    let o = Command::new(env!("CARGO_BIN_EXE_armlab"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["run", SCENE, "--set", "controller.kind=cartesian_spring"])
        .output()
        .map_err(|e| e.to_string())?;
    check(o.status.code() == Some(2), || {
        format!("armlab: exit {:?}", o.status.code())
    })
}
