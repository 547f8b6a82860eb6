//! The sampled loop of scenes/scara3_sampled_stability.toml against its discrete-time
//! prediction (`armlab::lti::sampled`): the quill pressing a spring plate under `compliance`,
//! computed every control period and held, is stable just below the predicted critical K_P and
//! unstable just above it on the analytic plant.
//!
//! The check brackets the engine's critical gain within ±2 % of the prediction with two runs
//! (0.98 and 1.02 of it), which is what a bisection to 2 % would establish; the full bisection on
//! both plants is `engine_critical_gain_by_bisection` (ignored: about 12 runs per plant).

mod common;

use armlab::dynamics::{crba, Data};
use armlab::lti::sampled::{critical_kp, SampledPd, SpringMass};
use armlab::record::Trace;
use armlab::scene::{ObjectConfig, PlantKind, Scene};
use common::{kept_run, load_scene};

const SCENE: &str = "scara3_sampled_stability";

/// The z loop of the scene: the quill's task mass, the plate and the law's period and K_D.
struct ZLoop {
    plant: SpringMass,
    kd: f64,
    period: f64,
    /// Plate surface z_r and commanded z_d, m.
    z_r: f64,
    z_d: f64,
}

fn z_loop(scene: &Scene) -> ZLoop {
    let model = armlab::robot::load_urdf(&scene.robot.urdf, &Default::default()).unwrap();
    let mut data = Data::new(&model);
    crba(&model, &mut data, &scene.robot.q0);
    let m = &data.mass_matrix;
    // The prismatic joint moves the tool along z alone (J_z = (0, 0, −1)) and M does not couple
    // it to the arm, so the task mass along z is M₃₃.
    assert!(m[(0, 2)].abs() < 1e-15 && m[(1, 2)].abs() < 1e-15, "{m}");
    let ObjectConfig::Wall(wall) = &scene.objects[0] else {
        panic!("the scene's object is its plate");
    };
    let kd = scene.controller.kd.as_ref().unwrap().values()[2];
    let target = scene.reference.target.clone().expect("a hold target");
    ZLoop {
        plant: SpringMass {
            mass: m[(2, 2)],
            damping: wall.damping.unwrap_or(0.0),
            stiffness: wall.stiffness.unwrap(),
        },
        kd,
        period: scene.plant.control_period.unwrap(),
        z_r: wall.point[2],
        z_d: target[2],
    }
}

impl ZLoop {
    fn equilibrium(&self, kp: f64) -> f64 {
        let k = self.plant.stiffness;
        (kp * self.z_d + k * self.z_r) / (kp + k)
    }

    /// The scene at `kp` along z, started 0.5 mm above that gain's equilibrium at rest, the law
    /// measuring q and q̇ `delay` control periods late (`[sensors]`).
    fn scene_at(&self, kp: f64, delay: usize) -> Scene {
        let z0 = self.equilibrium(kp) + 5e-4;
        let mut sets = vec![
            format!("controller.kp=[100.0, 100.0, {kp}]"),
            format!("robot.q0=[0.0, 1.2, {}]", 0.75 - z0),
        ];
        if delay > 0 {
            sets.push(format!("sensors.q.delay={delay}"));
            sets.push(format!("sensors.qd.delay={delay}"));
        }
        load_scene(SCENE, &sets)
    }
}

/// The largest |z − z_eq| over [from, to).
fn amplitude(trace: &Trace, z_eq: f64, from: f64, to: f64) -> f64 {
    trace
        .samples
        .iter()
        .filter(|s| s.t >= from && s.t < to)
        .map(|s| (s.ee[2] - z_eq).abs())
        .fold(0.0, f64::max)
}

/// The oscillation's growth from the window after the start to the last window of the run
/// (each 0.3 s, 1.1 s apart): below 1 it decays. A run that blows up (the growing oscillation
/// lifts the tool off the plate, where the same gains have no plate stiffness and damping to
/// lean on) has grown without bound.
fn growth(z: &ZLoop, kp: f64, delay: usize, plant: PlantKind) -> f64 {
    let scene = z.scene_at(kp, delay);
    let out = kept_run(&scene, plant).unwrap();
    if out.summary.status != "completed" {
        let reason = out.summary.stop_reason.unwrap_or_default();
        assert!(reason.contains("blow-up"), "{reason}");
        return f64::INFINITY;
    }
    let z_eq = z.equilibrium(kp);
    amplitude(&out.trace, z_eq, 1.2, 1.5) / amplitude(&out.trace, z_eq, 0.1, 0.4)
}

#[test]
fn the_scene_runs_at_four_fifths_of_the_predicted_critical_gain() {
    let scene = load_scene(SCENE, &[]);
    let z = z_loop(&scene);
    let kc = critical_kp(&z.plant, z.kd, z.period, 0).unwrap();
    // The description's numbers: K_P,crit = 32536 N/m, the scene at 26000 ≈ 0.8 of it.
    assert!((kc - 32536.0).abs() < 1.0, "{kc}");
    let kp = scene.controller.kp.as_ref().unwrap().values()[2];
    assert!((kp / kc - 0.8).abs() < 0.01, "{}", kp / kc);
    let rho = SampledPd {
        kp,
        kd: z.kd,
        period: z.period,
        delay: 0,
    }
    .spectral_radius(&z.plant);
    assert!((rho - 0.95017).abs() < 1e-5, "{rho}");
}

#[test]
fn the_analytic_plant_is_stable_below_and_unstable_above_the_predicted_critical_gain() {
    let z = z_loop(&load_scene(SCENE, &[]));
    let kc = critical_kp(&z.plant, z.kd, z.period, 0).unwrap();
    // At ±2 % the slowest pole's modulus is 1 ∓ 0.0049 per 2 ms period: over the 1.1 s between
    // the windows (550 periods) the amplitude changes by e^{∓2.7}, a factor 15 either way.
    let below = growth(&z, 0.98 * kc, 0, PlantKind::Analytic);
    let above = growth(&z, 1.02 * kc, 0, PlantKind::Analytic);
    println!("growth at 0.98: {below}, at 1.02: {above}");
    assert!(below < 0.5, "0.98 K_P,crit: growth {below}");
    assert!(above > 2.0, "1.02 K_P,crit: growth {above}");
}

#[test]
fn a_period_of_measurement_delay_lowers_the_limit_as_predicted() {
    // q and q̇ sensed one control period late (`[sensors] delay = 1`): the discrete loop with
    // d = 1 puts the limit at 10343 N/m, a third of the undelayed one; at ±2 % its slowest pole
    // is 1 ∓ 0.0039 per period, a factor about 9 over the 550 periods between the windows.
    let z = z_loop(&load_scene(SCENE, &[]));
    let kc = critical_kp(&z.plant, z.kd, z.period, 1).unwrap();
    assert!((kc - 10342.6).abs() < 0.5, "{kc}");
    let below = growth(&z, 0.98 * kc, 1, PlantKind::Analytic);
    let above = growth(&z, 1.02 * kc, 1, PlantKind::Analytic);
    println!("delay 1: growth at 0.98: {below}, at 1.02: {above}");
    assert!(below < 0.5, "0.98 K_P,crit: growth {below}");
    assert!(above > 2.0, "1.02 K_P,crit: growth {above}");
}

/// The engine's critical gain by bisection on the growth (resolution 0.25 % of the prediction),
/// on both plants, printed beside the prediction.
#[test]
#[ignore]
fn engine_critical_gain_by_bisection() {
    let z = z_loop(&load_scene(SCENE, &[]));
    for (delay, plant) in [0, 1]
        .into_iter()
        .flat_map(|d| [(d, PlantKind::Analytic), (d, PlantKind::Rapier)])
    {
        let kc = critical_kp(&z.plant, z.kd, z.period, delay).unwrap();
        let (mut lo, mut hi) = (0.5 * kc, 1.5 * kc);
        while hi - lo > 2.5e-3 * kc {
            let mid = 0.5 * (lo + hi);
            if growth(&z, mid, delay, plant) < 1.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let engine = 0.5 * (lo + hi);
        println!(
            "delay {delay}, {plant:?}: engine K_P,crit = {engine:.0} N/m, predicted {kc:.0} N/m ({:+.2} %)",
            100.0 * (engine / kc - 1.0)
        );
        if plant == PlantKind::Analytic {
            assert!((engine / kc - 1.0).abs() < 0.02);
        }
    }
}
