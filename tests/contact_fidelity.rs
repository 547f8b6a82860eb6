//! Issue 11: rapier's contact with armlab's default solver settings at dt = 1 ms holds the
//! stiffness the scene declares (targets in docs/contact.md): penetration on the rigid wall and
//! the cube, spring plates for K = 1 … 1e5, the compliance / impedance / admittance equilibria
//! across K_P × K, no chatter, and a cube press that never loses contact.

mod common;
use armlab::engine::probe::{compliance, press_cube, press_plate, press_rigid_wall};
use armlab::engine::SolverSettings;
use armlab::report::contact::{
    equilibrium_job, indentation_error, settled, theory, FORCE_REL, GRID, LAWS,
    PENETRATION_PER_NEWTON, PLATE_K, RIPPLE,
};
use armlab::report::runs::load_scene;
use armlab::scene::PlantKind;
use common::crate_path;

#[test]
fn rigid_wall_and_cube_penetrate_at_most_2e_6_m_per_newton() {
    let model = common::robot("scara3");
    let s = SolverSettings::default();
    for (name, press) in [
        ("rigid wall", press_rigid_wall as fn(_, _, _) -> _),
        ("cube", press_cube),
    ] {
        let lo = press(&model, s, 2.0).unwrap();
        let hi = press(&model, s, 20.0).unwrap();
        let c = compliance(&lo, &hi);
        println!(
            "{name}: {c:.3e} m/N, depth {:.3e} m at {:.2} N",
            hi.depth, hi.force
        );
        // The target: 2e-6 m/N (0.02 mm at 10 N); measured 6.3e-8 (wall), 1.1e-7 (cube).
        assert!(c > 0.0 && c <= PENETRATION_PER_NEWTON, "{name}: {c:e} m/N");
        // The absolute depth too (no offset hidden by the slope).
        assert!(
            hi.depth <= 20.0 * PENETRATION_PER_NEWTON,
            "{name}: {:e} m",
            hi.depth
        );
        // The forces are the ones pressed with (τ3 + weight), to solver precision.
        assert!(
            (hi.force - 20.0).abs() < 1e-6 * 20.0,
            "{name}: {} N",
            hi.force
        );
        // Steady: no chatter, and the cube press never loses contact.
        assert!(hi.ripple <= RIPPLE && lo.ripple <= RIPPLE, "{name}: ripple");
        assert_eq!(lo.lost_steps + hi.lost_steps, 0, "{name}: contact lost");
    }
}

#[test]
fn spring_plates_hold_their_declared_stiffness() {
    let model = common::robot("scara3");
    for k in PLATE_K {
        let p = press_plate(&model, SolverSettings::default(), k).unwrap();
        let keff = p.force / p.depth;
        let err = (keff / k - 1.0).abs();
        println!("K = {k:e}: K_eff = {keff:.6e} ({:.3} %)", err * 100.0);
        // The targets: 1 % up to 1e4 N/m, 5 % at 1e5 (measured 0.12 % and 0.98 %).
        let bound = if k > 1e4 { 0.05 } else { 0.01 };
        assert!(err <= bound, "K = {k}: K_eff = {keff} ({err:e})");
        assert!(p.ripple <= RIPPLE, "K = {k}: ripple {}", p.ripple);
    }
}

#[test]
fn rapier_defaults_were_softer_than_declared() {
    // The reason for armlab's defaults: rapier's own (30 Hz / 60 Hz) leave a 1e4 N/m plate at
    // about 4.4e3 N/m and the wall at 1.8e-5 m/N (docs/contact.md's first row).
    let model = common::robot("scara3");
    let p = press_plate(&model, armlab::engine::RAPIER_DEFAULTS, 1e4).unwrap();
    let keff = p.force / p.depth;
    assert!(keff < 0.5e4, "K_eff = {keff}");
}

#[test]
fn equilibria_across_kp_and_k_match_theory() {
    let dir = crate_path("scenes");
    let mut worst = (0.0f64, String::new());
    for (law, _) in LAWS {
        for (kp, k) in GRID {
            let job = equilibrium_job(law, kp, k);
            let scene = load_scene(&dir, &job, None).unwrap();
            let out = common::kept_run(&scene, PlantKind::Rapier).unwrap();
            assert_eq!(out.summary.status, "completed", "{law} {kp} {k}");
            let s = settled(&out.trace).unwrap();
            let (zt, ft) = theory(kp, k);
            let (dz, bound) = indentation_error(s.z, zt);
            let df = ((s.force - ft) / ft).abs();
            let tag = format!("{law} K_P = {kp} K = {k}");
            println!(
                "{tag}: z = {:.6} (theory {zt:.6}, Δ {:.2e} m), f = {:.5} (theory {ft:.5}, {:.3} %), ripple {:.2e}",
                s.z, dz, s.force, df * 100.0, s.ripple
            );
            // The targets: indentation within 0.5 % or 0.02 mm, force within 0.5 %,
            // peak-to-peak over the last second within 1 % of the mean.
            assert!(
                dz <= bound,
                "{tag}: indentation off by {dz:e} m (bound {bound:e})"
            );
            assert!(df <= FORCE_REL, "{tag}: force off by {df:e}");
            assert!(s.ripple <= RIPPLE, "{tag}: ripple {}", s.ripple);
            if df > worst.0 {
                worst = (df, tag);
            }
        }
    }
    println!("worst force error {:.4} % ({})", worst.0 * 100.0, worst.1);
}

#[test]
fn cube_press_scene_never_loses_contact_after_the_first_touch() {
    let scene =
        armlab::scene::Scene::load(&crate_path("scenes/scara3_cube_press.toml"), &[]).unwrap();
    let out = common::kept_run(&scene, PlantKind::Rapier).unwrap();
    let samples = &out.trace.samples;
    let first = samples
        .iter()
        .position(|s| s.force.z > 0.0)
        .expect("the tool touches the cube");
    let lost = samples[first..].iter().filter(|s| s.force.z <= 0.0).count();
    assert_eq!(
        lost, 0,
        "contact lost for {lost} steps after t = {}",
        samples[first].t
    );
    let s = settled(&out.trace).unwrap();
    // f_d = 5 N held without chatter.
    assert!((s.force - 5.0).abs() < 0.005 * 5.0, "f = {}", s.force);
    assert!(s.ripple <= RIPPLE, "ripple {}", s.ripple);
}

#[test]
fn plant_contact_keys_reach_the_engine_and_bad_values_are_refused() {
    // rapier's own static softness (60 Hz) puts the tool 0.088 mm into the wall at 5 N (1.8e-5
    // m/N, docs/contact.md); the default leaves 0.3 µm.
    let path = crate_path("scenes/scara3_compliance_rigid.toml");
    let depth = |set: &[String]| {
        let scene = armlab::scene::Scene::load(&path, set).unwrap();
        let out = common::kept_run(&scene, PlantKind::Rapier).unwrap();
        0.25 - out.trace.samples.last().unwrap().ee.z
    };
    let soft = depth(&[
        "plant.contact.static_contact_softness.natural_frequency=60".into(),
        "plant.contact.num_solver_iterations=4".into(),
    ]);
    let stiff = depth(&[]);
    assert!((soft - 8.8e-5).abs() < 0.05 * 8.8e-5, "60 Hz: {soft:e} m");
    assert!(
        stiff.abs() < 5.0 * PENETRATION_PER_NEWTON,
        "default: {stiff:e} m"
    );

    let scene = path.to_str().unwrap();
    for (set, needle) in [
        (
            "plant.contact.num_solver_iterations=0",
            "plant.contact.num_solver_iterations: expected an integer from 1 to 1000, got 0",
        ),
        (
            "plant.contact.contact_softness.natural_frequency=-1",
            "plant.contact.contact_softness.natural_frequency: expected a number > 0",
        ),
        (
            "plant.contact.static_contact_softness.damping_ratio=-0.5",
            "plant.contact.static_contact_softness.damping_ratio: expected a number >= 0",
        ),
        (
            "plant.contact.prediction_distance=-1",
            "plant.contact.prediction_distance: expected a number >= 0",
        ),
        (
            "plant.contact.stiffness=1",
            "plant.contact.stiffness: unknown key",
        ),
    ] {
        let o = common::armlab(&["run", scene, "--set", set]);
        common::assert_bad_input(&o, needle);
    }
}
