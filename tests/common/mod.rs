//! Helpers shared by the integration tests.
#![allow(dead_code)]

use armlab::dynamics::{aba, crba, forward_dynamics, rnea, Data};
use armlab::multibody::Model;
use armlab::record::{Sample, Trace};
use armlab::run::{Finished as RunOutput, RunBuilder};
use armlab::scene::{PlantKind, Scene};
use nalgebra::DVector;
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

/// The JSON a command printed on stdout, after asserting that it succeeded.
pub fn json_of(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", stderr(o));
    serde_json::from_slice(&o.stdout).expect("the command prints JSON")
}

/// Bad input: exit code 2, exactly one line on stderr that contains `needle`, and no panic.
pub fn assert_bad_input(o: &Output, needle: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(needle), "'{needle}' not in: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// A random state: q within the limits, |q̇| up to 2, |τ| up to the effort limit (50 where none).
pub fn random_state(model: &Model, rng: &mut Rng) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let q = random_q(model, rng);
    let qd = (0..model.dof()).map(|_| rng.uniform(-2.0, 2.0)).collect();
    let tau = model
        .joints
        .iter()
        .map(|j| {
            let t = if j.effort.is_finite() { j.effort } else { 50.0 };
            rng.uniform(-t, t)
        })
        .collect();
    (q, qd, tau)
}

/// ABA's worst (q̈ relative error against CRBA + Cholesky, equation-of-motion residual relative to its
/// largest term) over `states` random states.
pub fn worst_aba_errors(model: &Model, rng: &mut Rng, states: usize) -> (f64, f64) {
    let n = model.dof();
    let mut data = Data::new(model);
    let (mut qdd, mut reference) = (DVector::zeros(n), DVector::zeros(n));
    let (mut worst_qdd, mut worst_residual) = (0.0f64, 0.0f64);
    for _ in 0..states {
        let (q, qd, tau) = random_state(model, rng);
        assert!(
            aba(model, &mut data, &q, &qd, &tau, &mut qdd),
            "{}",
            model.name
        );
        assert!(forward_dynamics(
            model,
            &mut data,
            &q,
            &qd,
            &tau,
            &mut reference
        ));
        worst_qdd = worst_qdd.max((&qdd - &reference).amax() / reference.amax().max(1e-300));
        // M q̈ + (c + g) + F_v q̇ − τ, each term from an algorithm ABA does not use.
        crba(model, &mut data, &q);
        let m_qdd = &data.mass_matrix * &qdd;
        rnea(model, &mut data, &q, &qd, &vec![0.0; n]);
        let (mut residual, mut scale) = (0.0f64, 0.0f64);
        for i in 0..n {
            let damping = model.joints[i].damping * qd[i];
            residual = residual.max((m_qdd[i] + data.tau[i] + damping - tau[i]).abs());
            scale = scale
                .max(m_qdd[i].abs())
                .max(data.tau[i].abs())
                .max(damping.abs())
                .max(tau[i].abs());
        }
        worst_residual = worst_residual.max(residual / scale.max(1e-300));
    }
    (worst_qdd, worst_residual)
}
