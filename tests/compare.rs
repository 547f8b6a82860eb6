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

/// Every shipped scene: `compare` runs both plants on it (shortened to 0.3 s, which crosses every
/// scene's set-up and first steps, where a plant could refuse).
#[test]
fn compare_runs_on_every_shipped_scene() {
    let mut ran = 0;
    for entry in std::fs::read_dir(crate_path("scenes")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let scene = Scene::load(&path, &["plant.duration=0.3".into()]).unwrap();
        let c = compare_scene(&scene).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(c.analytic.status, "completed", "{}", path.display());
        assert_eq!(c.rapier.status, "completed", "{}", path.display());
        ran += 1;
    }
    assert!(ran >= 45, "only {ran} scenes compared");
}

/// The main job (scara3 pushed onto the rigid wall with τ3 = 5 N): both plants settle on the
/// same force, 5.981 N, and on the wall within their declared (analytic) or measured (rapier)
/// compliance: 5.981 N / 1e7 N/m = 0.598 µm, and rapier's 0.38 µm at its 1 kHz softness.
#[test]
fn the_main_job_settles_on_the_same_force_on_both_plants() {
    let scene = Scene::load(&crate_path("scenes/scara3_wall_contact.toml"), &[]).unwrap();
    let c = compare_scene(&scene).unwrap();
    let (r, a) = (&c.rapier.final_state, &c.analytic.final_state);
    for (name, s) in [("rapier", r), ("analytic", a)] {
        assert!(
            (s.force[2] - 5.981).abs() < 1e-6,
            "{name}: f = {:?}",
            s.force
        );
        assert!(
            s.force[0].abs() < 1e-9 && s.force[1].abs() < 1e-9,
            "{name}: {:?}",
            s.force
        );
    }
    let depth = |s: &armlab::record::summary::FinalState| 0.25 - s.ee[2];
    assert!(
        (depth(a) - 5.981e-7).abs() < 1e-12,
        "analytic depth {:e}",
        depth(a)
    );
    assert!(
        (2e-7..6e-7).contains(&depth(r)),
        "rapier depth {:e}",
        depth(r)
    );
    // The joints agree to that depth (the quill's stroke) and nothing else.
    assert!(c.divergence.max_abs[0] < 1e-9 && c.divergence.max_abs[1] < 1e-9);
}
