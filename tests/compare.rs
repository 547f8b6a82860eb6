//! `armlab compare`: the rapier plant converges to the analytic plant at first order in dt, and the
//! analytic plant conserves energy in free motion (verification ladder step 4).

mod common;
use armlab::compare::compare_scene;
use armlab::scene::Scene;
use common::crate_path;

fn free_fall(dt: &str) -> Scene {
    Scene::load(
        &crate_path("scenes/planar2_free_fall.toml"),
        &[format!("plant.dt={dt}"), "plant.duration=1.0".into()],
    )
    .unwrap()
}

#[test]
fn rapier_converges_to_the_analytic_plant_at_first_order() {
    let coarse = compare_scene(&free_fall("0.001")).unwrap();
    let fine = compare_scene(&free_fall("0.0001")).unwrap();
    let worst =
        |c: &armlab::compare::Comparison| c.divergence.max_abs.iter().cloned().fold(0.0, f64::max);
    let (a, b) = (worst(&coarse), worst(&fine));
    // Semi-implicit Euler is first order: ten times smaller steps, about ten times smaller error.
    assert!(
        a < 5e-3 && b < 5e-4,
        "max |Δq|: {a:e} at 1 ms, {b:e} at 0.1 ms"
    );
    let ratio = a / b;
    assert!((7.0..13.0).contains(&ratio), "convergence ratio {ratio}");
    // The analytic plant (rtol 1e-10) conserves energy; rapier's drift is first order too.
    let drift = |c: &armlab::compare::Comparison, i: usize| c.energy[i].1.drift.abs();
    assert!(
        drift(&coarse, 1) < 1e-8,
        "analytic drift {:e}",
        drift(&coarse, 1)
    );
    assert!(coarse.energy[0].1.torque_free && coarse.energy[1].1.torque_free);
    assert!(drift(&fine, 0) < drift(&coarse, 0) / 5.0);
}

#[test]
fn compare_json_has_both_plants_and_the_divergence() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_armlab"))
        .args([
            "compare",
            "scenes/planar2_free_fall.toml",
            "--json",
            "--set",
            "plant.duration=0.2",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let v = common::json_of(&out);
    for key in ["rapier", "analytic", "divergence", "energy"] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["divergence"]["max_abs"].as_array().unwrap().len(), 2);
    assert_eq!(v["rapier"]["plant"], "rapier");
    assert_eq!(v["analytic"]["plant"], "analytic");
}
