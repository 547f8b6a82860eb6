//! Shared fixtures for the controllers' unit tests.

use crate::plant::Sensors;
use crate::robot::{load_urdf, LoadOptions, Model};
use nalgebra::Vector3;
use std::sync::Arc;

/// `urdf/<name>.urdf` as a plain model.
pub fn model(name: &str) -> Model {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("urdf/{name}.urdf"));
    load_urdf(&path, &LoadOptions::default()).expect("armlab's URDFs load")
}

/// `urdf/<name>.urdf`, shared.
pub fn robot(name: &str) -> Arc<Model> {
    Arc::new(model(name))
}

/// Sensors at rest contact-free: the state (q, q̇) at t = 0.
pub fn sensors<'a>(q: &'a [f64], qd: &'a [f64]) -> Sensors<'a> {
    Sensors {
        t: 0.0,
        q,
        qd,
        force: Vector3::zeros(),
    }
}
