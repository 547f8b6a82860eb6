//! Fixtures for tests, armlab's own (unit and integration) and a user's: one seeded random
//! generator, one loader of the shipped URDFs and one random-state helper. It sits just above
//! `robot` (any layer's unit tests may use it; the list of shipped robots, which needs the
//! closed-form families, is in tests/common). The report keeps its own random sequences, so
//! that its checks do not move when a test changes what it draws.
//!
//! ```
//! use armlab::testing::{random_q, robot, Rng};
//!
//! let panda = robot("panda");
//! let mut rng = Rng::new(7);
//! let q = random_q(&panda, &mut rng);
//! assert_eq!(q.len(), 7);
//! assert!(panda.joints.iter().zip(&q).all(|(j, v)| j.lower <= *v && *v <= j.upper));
//! ```

use crate::multibody::Model;
use crate::robot::{load_urdf, LoadOptions};
use std::f64::consts::PI;
use std::path::PathBuf;
use std::sync::Arc;

/// The real arms shipped in urdf/ besides the closed-form families.
pub const REAL_ARMS: [&str; 2] = ["ur5", "panda"];

/// SplitMix64 (Steele, Lea and Flood 2014): a deterministic 64-bit generator, so that tests draw
/// the same states on every machine without a random-number crate in the library.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// The generator seeded with `seed` (its first output is the mix of `seed + γ`).
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// `n` values uniform in [lo, hi).
    pub fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }

    /// An index in 0..n (0 when n is 0), by the remainder of the next output: the bias of at
    /// most n / 2⁶⁴ does not matter to a test.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }

    /// True with probability `percent` / 100.
    pub fn chance(&mut self, percent: u64) -> bool {
        self.next_u64() % 100 < percent
    }

    /// One of `items` (which must not be empty), uniformly, by value (names, numbers, spans).
    pub fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.below(items.len())]
    }

    /// [`Rng::pick`] for items that are not `Copy` (files, texts): a reference to one.
    pub fn pick_ref<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// `urdf/<name>.urdf` of this crate.
pub fn urdf_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("urdf/{name}.urdf"))
}

/// `urdf/<name>.urdf`, loaded with the default options; panics with the loader's message (a
/// shipped URDF that does not load is a failed test).
pub fn model(name: &str) -> Model {
    load_urdf(&urdf_path(name), &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// [`model`], shared.
pub fn robot(name: &str) -> Arc<Model> {
    Arc::new(model(name))
}

/// A configuration drawn uniformly inside the joint limits, each range cut to [−π, π] (a
/// continuous joint, or a revolute one limited beyond a turn, is drawn over one turn; a
/// prismatic joint's range is its limits).
pub fn random_q(model: &Model, rng: &mut Rng) -> Vec<f64> {
    model
        .joints
        .iter()
        .map(|j| rng.uniform(j.lower.max(-PI), j.upper.min(PI)))
        .collect()
}
