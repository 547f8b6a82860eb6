//! Helpers shared by the integration tests.
#![allow(dead_code)]

use armlab::record::{Sample, Trace};
use armlab::robot::{load_urdf, LoadOptions, Model};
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

/// Runs `scene` on `plant` in the library (no files written) and asserts it completed.
pub fn run_completed(scene: &Scene, plant: PlantKind) -> RunOutput {
    let out = RunBuilder::new(scene)
        .plant(plant)
        .trace(true)
        .build()
        .and_then(|r| r.finish())
        .unwrap_or_else(|e| panic!("{} on {plant:?}: {e}", scene.name));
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

/// Loads `urdf/<name>.urdf`.
pub fn robot(name: &str) -> Arc<Model> {
    Arc::new(
        load_urdf(
            &crate_path(&format!("urdf/{name}.urdf")),
            &LoadOptions::default(),
        )
        .unwrap_or_else(|e| panic!("{e}")),
    )
}

/// The robots shipped in urdf/ (all of them: a missing one fails the test instead of shrinking it).
pub fn shipped_robots() -> Vec<Arc<Model>> {
    ["planar2", "scara3", "rpr3", "pendulum1"]
        .iter()
        .map(|n| robot(n))
        .collect()
}

/// A small deterministic generator (64-bit LCG, Knuth's constants) so tests are reproducible
/// without pulling a RNG crate into the library.
pub struct Lcg(u64);

impl Lcg {
    pub fn new(seed: u64) -> Self {
        Self(
            seed.wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407),
        )
    }
    /// The generator at exactly this state (no seed mixing), for tests that fix their sequence.
    pub fn from_state(state: u64) -> Self {
        Self(state)
    }
    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
    /// A vector of `n` values in [lo, hi).
    pub fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
}

/// A configuration inside the model's joint limits (angles in ±π where unlimited).
pub fn random_q(model: &Model, rng: &mut Lcg) -> Vec<f64> {
    model
        .joints
        .iter()
        .map(|j| {
            let lo = if j.lower.is_finite() {
                j.lower
            } else {
                -std::f64::consts::PI
            };
            let hi = if j.upper.is_finite() {
                j.upper
            } else {
                std::f64::consts::PI
            };
            rng.uniform(lo.max(-std::f64::consts::PI), hi.min(std::f64::consts::PI))
        })
        .collect()
}

/// |a − b| <= tol · max(1, |a|, |b|): relative with an absolute floor.
pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * 1f64.max(a.abs()).max(b.abs())
}

/// Loads `urdf/<name>.urdf` as a plain model.
pub fn load_model(name: &str) -> Model {
    load_urdf(
        &crate_path(&format!("urdf/{name}.urdf")),
        &LoadOptions::default(),
    )
    .expect("armlab's URDFs load")
}

/// SplitMix64: deterministic, dependency-free random numbers for reproducible tests.
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
    /// A configuration inside the joint limits (revolute limits wider than ±π are cut to ±π).
    pub fn config(&mut self, model: &Model) -> Vec<f64> {
        model
            .joints
            .iter()
            .map(|j| {
                self.uniform(
                    j.lower.max(-std::f64::consts::PI),
                    j.upper.min(std::f64::consts::PI),
                )
            })
            .collect()
    }
    pub fn vector(&mut self, n: usize, scale: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(-scale, scale)).collect()
    }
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
