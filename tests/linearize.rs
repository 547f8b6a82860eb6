//! The linearised closed loop (`armlab::linearize`) against closed forms and the run.

mod common;

use armlab::linearize::{linearize, LinearizeOptions, OperatingPoint};
use common::load_scene;

#[test]
fn explore() {
    for name in [
        "scara3_compliance_equal",
        "scara3_force_sampled",
        "scara3_sampled_stability",
    ] {
        let scene = load_scene(name, &[]);
        let l = linearize(&scene, &LinearizeOptions::default()).unwrap();
        println!("{name}: {}", serde_json::to_string(&l.to_json()).unwrap());
    }
    let _ = OperatingPoint::Time(0.5);
}
