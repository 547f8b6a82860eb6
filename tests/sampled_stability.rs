//! The sampled loop of scenes/scara3_sampled_stability.toml against its discrete-time
//! prediction (`armlab::lti::sampled`): the quill pressing a spring plate under `compliance`,
//! computed every control period and held, is stable just below the predicted critical K_P and
//! unstable just above it on the analytic plant, with and without a period of measurement delay.
//!
//! The measurement is the report's (`armlab::report::sampled::growth`): the checks here bracket
//! the engine's critical gain within ±2 % of the prediction with two runs each, which is what a
//! bisection to 2 % would establish; the report's section 8 bisects on both plants, and so does
//! `engine_critical_gain_by_bisection` (ignored: about 11 s).

mod common;

use armlab::report::sampled::{engine_critical_kp, growth, z_loop, SCENE};
use armlab::scene::PlantKind;
use common::load_scene;

#[test]
fn the_scene_runs_at_four_fifths_of_the_predicted_critical_gain() {
    let scene = load_scene(SCENE, &[]);
    let z = z_loop(&scene).unwrap();
    let kc = z.predicted(0).unwrap();
    // The description's numbers: K_P,crit = 32536 N/m, the scene at 26000 ≈ 0.8 of it.
    assert!((kc - 32536.0).abs() < 1.0, "{kc}");
    let kp = scene.controller.kp.as_ref().unwrap().values()[2];
    assert!((kp / kc - 0.8).abs() < 0.01, "{}", kp / kc);
    let rho = z.spectral_radius(kp, 0);
    assert!((rho - 0.95017).abs() < 1e-5, "{rho}");
}

#[test]
fn the_analytic_plant_is_stable_below_and_unstable_above_the_predicted_critical_gain() {
    let scene = load_scene(SCENE, &[]);
    let z = z_loop(&scene).unwrap();
    let kc = z.predicted(0).unwrap();
    // At ±2 % the slowest pole's modulus is 1 ∓ 0.0049 per 2 ms period: over the 1.1 s between
    // the windows (550 periods) the amplitude changes by e^{∓2.7}, a factor 15 either way.
    let below = growth(&scene, &z, 0.98 * kc, 0, PlantKind::Analytic).unwrap();
    let above = growth(&scene, &z, 1.02 * kc, 0, PlantKind::Analytic).unwrap();
    println!("growth at 0.98: {below}, at 1.02: {above}");
    assert!(below < 0.5, "0.98 K_P,crit: growth {below}");
    assert!(above > 2.0, "1.02 K_P,crit: growth {above}");
}

#[test]
fn a_period_of_measurement_delay_lowers_the_limit_as_predicted() {
    // q and q̇ sensed one control period late (`[sensors] delay = 1`): the discrete loop with
    // d = 1 puts the limit at 10343 N/m, a third of the undelayed one; at ±2 % its slowest pole
    // is 1 ∓ 0.0039 per period, a factor about 9 over the 550 periods between the windows.
    let scene = load_scene(SCENE, &[]);
    let z = z_loop(&scene).unwrap();
    let kc = z.predicted(1).unwrap();
    assert!((kc - 10342.6).abs() < 0.5, "{kc}");
    let below = growth(&scene, &z, 0.98 * kc, 1, PlantKind::Analytic).unwrap();
    let above = growth(&scene, &z, 1.02 * kc, 1, PlantKind::Analytic).unwrap();
    println!("delay 1: growth at 0.98: {below}, at 1.02: {above}");
    assert!(below < 0.5, "0.98 K_P,crit: growth {below}");
    assert!(above > 2.0, "1.02 K_P,crit: growth {above}");
}

/// The engine's critical gain by bisection on both plants, printed beside the prediction.
#[test]
#[ignore]
fn engine_critical_gain_by_bisection() {
    let scene = load_scene(SCENE, &[]);
    let z = z_loop(&scene).unwrap();
    for delay in [0, 1] {
        let kc = z.predicted(delay).unwrap();
        for plant in [PlantKind::Analytic, PlantKind::Rapier] {
            let engine = engine_critical_kp(&scene, &z, kc, delay, plant).unwrap();
            println!(
                "delay {delay}, {plant:?}: engine K_P,crit = {engine:.0} N/m, predicted {kc:.0} N/m ({:+.2} %)",
                100.0 * (engine / kc - 1.0)
            );
            if plant == PlantKind::Analytic {
                assert!((engine / kc - 1.0).abs() < 0.02);
            }
        }
    }
}

/// The force law of scenes/scara3_force_sampled.toml (`armlab::lti::sampled_force`).
mod force_loop {
    use super::common::load_scene;
    use armlab::report::sampled_force::{
        engine_critical_kf, force_growth, force_loop, force_spread, NOISE_RUN, NOISE_SEEDS,
        NOISE_STD, SCENE,
    };
    use armlab::scene::PlantKind;

    #[test]
    fn the_scene_runs_below_the_predicted_critical_force_gain() {
        let scene = load_scene(SCENE, &[]);
        let fl = force_loop(&scene).unwrap();
        let kc = fl.predicted().unwrap();
        // The description's number (an independent numpy evaluation gave 0.092099 m/N).
        assert!((kc - 0.0920990).abs() < 1e-6, "{kc}");
        assert!(fl.law.kf < 0.8 * kc);
    }

    #[test]
    fn a_delayed_force_sensor_puts_the_analytic_plants_limit_where_predicted() {
        // Stable at 0.98 and unstable at 1.02 of the prediction: what a bisection to 2 % would
        // establish.
        let scene = load_scene(SCENE, &[]);
        let fl = force_loop(&scene).unwrap();
        let kc = fl.predicted().unwrap();
        let below = force_growth(&scene, &fl, 0.98 * kc, PlantKind::Analytic).unwrap();
        let above = force_growth(&scene, &fl, 1.02 * kc, PlantKind::Analytic).unwrap();
        println!("force loop, delay 1: growth at 0.98: {below}, at 1.02: {above}");
        assert!(below < 0.8, "0.98 K_F,crit: growth {below}");
        assert!(above > 1.25, "1.02 K_F,crit: growth {above}");
    }

    #[test]
    fn a_noisy_force_sensor_spreads_the_contact_force_as_predicted() {
        // The report's five pooled 20 s runs (about 1.5 s on the analytic plant): their
        // spread's sampling error is ~3 %, the bound 10 %.
        let scene = load_scene(SCENE, &[]);
        let fl = force_loop(&scene).unwrap();
        let predicted = fl.law.force_std(&fl.plate, NOISE_STD).unwrap();
        let measured =
            force_spread(&scene, &fl, PlantKind::Analytic, NOISE_RUN.0, &NOISE_SEEDS).unwrap();
        println!("force spread: measured {measured}, predicted {predicted}");
        assert!(
            (measured / predicted - 1.0).abs() < 0.1,
            "{measured} vs {predicted}"
        );
    }

    /// The report's bisection and pooled noisy runs on both plants.
    #[test]
    #[ignore]
    fn engine_critical_force_gain_and_spread_on_both_plants() {
        let scene = load_scene(SCENE, &[]);
        let fl = force_loop(&scene).unwrap();
        let kc = fl.predicted().unwrap();
        let predicted = fl.law.force_std(&fl.plate, NOISE_STD).unwrap();
        for plant in [PlantKind::Analytic, PlantKind::Rapier] {
            let engine = engine_critical_kf(&scene, &fl, kc, plant).unwrap();
            let spread = force_spread(&scene, &fl, plant, NOISE_RUN.0, &NOISE_SEEDS).unwrap();
            println!(
                "{plant:?}: K_F,crit {engine} ({:+.2} %), spread {spread} ({:+.1} %)",
                100.0 * (engine / kc - 1.0),
                100.0 * (spread / predicted - 1.0)
            );
            if plant == PlantKind::Analytic {
                assert!((engine / kc - 1.0).abs() < 0.02);
                assert!((spread / predicted - 1.0).abs() < 0.1);
            }
        }
    }
}
