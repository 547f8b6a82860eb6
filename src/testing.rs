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

/// The tests' seeded generator: SplitMix64 ([`crate::random::SplitMix64`]), so that tests draw
/// the same states on every machine without a random-number crate.
pub use crate::random::SplitMix64 as Rng;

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

/// The bytes of a binary STL (for tests that write meshes): [`crate::robot::mesh::binary_stl`].
pub use crate::robot::mesh::binary_stl;
