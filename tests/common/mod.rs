//! Helpers shared by the integration tests.
#![allow(dead_code)]

use armlab::multibody::Model;
use armlab::record::{Sample, Trace};
use armlab::run::{Finished as RunOutput, RunBuilder};
use armlab::scene::{PlantKind, Scene};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Arc;

/// Path of a file in the crate.
pub fn crate_path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Loads the scene at `path` with `--set` `overrides`, panicking with its error.
pub fn load_scene_at(path: &Path, overrides: &[String]) -> Scene {
    Scene::load(path, overrides).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Loads `scenes/<name>.toml` with `--set` `overrides`.
pub fn load_scene(name: &str, overrides: &[String]) -> Scene {
    load_scene_at(&crate_path(&format!("scenes/{name}.toml")), overrides)
}

/// Runs `scene` on `plant` in the library (no files written), keeping its samples.
pub fn kept_run(scene: &Scene, plant: PlantKind) -> Result<RunOutput, armlab::run::RunError> {
    RunBuilder::new(scene)
        .plant(plant)
        .trace(true)
        .build()?
        .finish()
}

/// Runs `scene` on `plant` in the library (no files written) and asserts it completed.
pub fn run_completed(scene: &Scene, plant: PlantKind) -> RunOutput {
    let out = kept_run(scene, plant).unwrap_or_else(|e| panic!("{} on {plant:?}: {e}", scene.name));
    assert_eq!(
        out.summary.status, "completed",
        "{} on {plant:?}: {:?}",
        scene.name, out.summary.stop_reason
    );
    out
}

/// The last sample of a trace.
pub fn last(trace: &Trace) -> &Sample {
    trace.samples.last().expect("samples")
}

#[allow(unused_imports)]
pub use armlab::testing::{model as load_model, random_q, robot, Rng};

/// The shipped robots with closed forms (`Family::ALL`): a missing one fails the test instead of
/// shrinking it.
pub fn family_robots() -> Vec<Arc<Model>> {
    armlab::analytic::Family::ALL
        .iter()
        .map(|f| robot(f.name()))
        .collect()
}

/// The names of the families with closed-form position kinematics (IK branches, det J_v): those
/// whose ee position task is square.
pub fn kinematic_families() -> Vec<&'static str> {
    armlab::analytic::Family::ALL
        .into_iter()
        .filter(|f| f.kinematics().is_some())
        .map(|f| f.name())
        .collect()
}

/// The names of every closed-form family (`Family::ALL`).
pub fn family_names() -> Vec<&'static str> {
    armlab::analytic::Family::ALL.map(|f| f.name()).to_vec()
}

/// Every shipped robot: the closed-form families, then the real arms.
pub fn shipped_robots() -> Vec<Arc<Model>> {
    let mut all = family_robots();
    all.extend(armlab::testing::REAL_ARMS.map(robot));
    all
}

/// |a − b| <= tol · max(1, |a|, |b|): relative with an absolute floor.
pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * 1f64.max(a.abs()).max(b.abs())
}

/// Runs the `armlab` binary from the crate root (so `urdf/…` and `scenes/…` resolve).
pub fn armlab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_armlab"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env_remove("RUST_BACKTRACE")
        .output()
        .expect("armlab runs")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Bad input: exit code 2, exactly one line on stderr that contains `needle`, and no panic.
pub fn assert_bad_input(o: &Output, needle: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(needle), "'{needle}' not in: {err}");
    assert!(!err.contains("panicked"), "{err}");
}
