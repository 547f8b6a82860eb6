//! The linearised closed loop (`armlab::linearize`) against closed forms, the run and the
//! independent sampled-loop predictions of `armlab::lti`:
//!
//! - scara3_compliance_equal's continuous loop has the roots of the quill's normal dynamics
//!   Λ_zz s² + (K_D + D) s + K_P + K among its eigenvalues, to 1e-6;
//! - a small step from the equilibrium along the slowest mode decays in the analytic run at that
//!   mode's rate, to 1 %;
//! - the sampled loop crosses |z| = 1 where `lti::sampled_force` puts the force law's critical
//!   K_F (one period of force-sensor delay) and where `lti::sampled` puts the compliance law's
//!   critical K_P (none and one period of q, q̇ delay), to 1 %;
//! - Φᵏ of a small initial deviation is the analytic run's deviation step by step, for the
//!   delayed force loop and for the admittance law with its filter and compliant frame;
//! - a law with states (filter, integral, compliant frame): the sampled modes' s = ln z / T
//!   approach the continuous loop's eigenvalues;
//! - what cannot be linearised says so in one line.

mod common;

use armlab::dynamics::{Dynamics, GenericDynamics};
use armlab::kinematics::frame_jacobian;
use armlab::linearize::{
    linearize, Linearization, LinearizeError, LinearizeOptions, OperatingPoint,
};
use armlab::multibody::Data;
use armlab::scene::{PlantKind, Scene};
use common::{load_scene, run_completed};
use nalgebra::{DMatrix, DVector};

fn at_rest(scene: &Scene) -> Linearization {
    linearize(scene, &LinearizeOptions::default()).unwrap_or_else(|e| panic!("{}: {e}", scene.name))
}

/// The roots of a s² + b s + c (real or complex), as (re, im).
fn quadratic_roots(a: f64, b: f64, c: f64) -> [(f64, f64); 2] {
    let disc = b * b - 4.0 * a * c;
    if disc >= 0.0 {
        let r = disc.sqrt();
        [((-b + r) / (2.0 * a), 0.0), ((-b - r) / (2.0 * a), 0.0)]
    } else {
        let r = (-disc).sqrt();
        [
            (-b / (2.0 * a), r / (2.0 * a)),
            (-b / (2.0 * a), -r / (2.0 * a)),
        ]
    }
}

/// The largest distance of each of `roots` from the nearest eigenvalue of `l`'s continuous loop,
/// relative to the root's modulus.
fn worst_root_error(l: &Linearization, roots: &[(f64, f64)]) -> f64 {
    roots
        .iter()
        .map(|&(re, im)| {
            l.modes
                .iter()
                .map(|m| (m.re - re).hypot(m.im - im) / re.hypot(im))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

/// Λ_zz = 1 / (J_z M⁻¹ J_zᵀ): the task inertia along the world z at q (the SCARA's base is
/// not rotated, so base z is world z).
fn task_inertia_z(scene: &Scene, q: &[f64]) -> f64 {
    let prepared = armlab::assemble::prepare(scene).unwrap();
    let model = prepared.model.clone();
    assert!(prepared.base.rotation.angle() < 1e-15);
    let mut data = Data::new(&model);
    let j = frame_jacobian(&model, &mut data, q, model.ee_frame);
    let n = model.dof();
    let mut m = DMatrix::zeros(n, n);
    GenericDynamics::new(model.clone()).mass_matrix(q, &mut m);
    let jz = DVector::from_iterator(n, (0..n).map(|i| j[(2, i)]));
    let x = m.cholesky().unwrap().solve(&jz);
    1.0 / jz.dot(&x)
}

#[test]
fn the_normal_mode_of_compliance_equal_is_the_quills_closed_form() {
    let scene = load_scene("scara3_compliance_equal", &[]);
    let l = at_rest(&scene);
    let kp = scene.controller.kp.as_ref().unwrap().values()[2];
    let kd = scene.controller.kd.as_ref().unwrap().values()[2];
    let (k, d) = match &scene.objects[0] {
        armlab::scene::ObjectConfig::Wall(w) => (w.stiffness.unwrap(), w.damping.unwrap()),
        _ => unreachable!(),
    };
    let lambda = task_inertia_z(&scene, &l.operating_point.q);
    // The quill is the SCARA's last, prismatic joint: its mass is the task inertia along z.
    assert!((lambda - 0.1).abs() < 1e-9, "Λ_zz {lambda}");
    let roots = quadratic_roots(lambda, kd + d, kp + k);
    let err = worst_root_error(&l, &roots);
    println!("roots {roots:?}, worst relative error {err:e}");
    assert!(err < 1e-6, "{err:e}");
    // The operating point is the description's: z = (K_P z_d + K z_r)/(K_P + K), f = 2.5 N.
    assert!((l.operating_point.force[2] - 2.5).abs() < 1e-9);
    assert!(l.stable && l.continuous_stable == Some(true));
}

/// The fitted exponential rate of |e(t)| over [t0, t1] by least squares on ln |e|.
fn fitted_rate(t: &[f64], e: &[f64], (t0, t1): (f64, f64)) -> f64 {
    let pts: Vec<(f64, f64)> = t
        .iter()
        .zip(e)
        .filter(|(t, _)| **t >= t0 && **t <= t1)
        .map(|(t, e)| (*t, e.abs().ln()))
        .collect();
    let n = pts.len() as f64;
    let (st, sy) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mt, my) = (st / n, sy / n);
    let (num, den) = pts.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + (p.0 - mt) * (p.1 - my), b + (p.0 - mt).powi(2))
    });
    num / den
}

#[test]
fn a_small_step_along_the_slowest_mode_decays_at_its_predicted_rate() {
    let scene = load_scene("scara3_compliance_equal", &[]);
    let l = at_rest(&scene);
    let a = l.a.as_ref().unwrap();
    let slowest = l.modes[0];
    assert_eq!(slowest.im, 0.0, "the slowest mode is real: {slowest:?}");
    let sampled_rate = l.sampled_modes[0].magnitude().ln() / l.period;
    // The mode's direction: the null vector of A − λ I.
    let shifted = a - DMatrix::identity(a.nrows(), a.ncols()) * slowest.re;
    let svd = shifted.svd(false, true);
    let v_t = svd.v_t.unwrap();
    let v: Vec<f64> = v_t.row(v_t.nrows() - 1).iter().copied().collect();
    let n = l.operating_point.q.len();
    let scale = 1e-4 / v[..n].iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let q0: Vec<String> = (0..n)
        .map(|i| (l.operating_point.q[i] + scale * v[i]).to_string())
        .collect();
    let qd0: Vec<String> = (0..n).map(|i| (scale * v[n + i]).to_string()).collect();
    let stepped = load_scene(
        "scara3_compliance_equal",
        &[
            "plant.kind=analytic".into(),
            "plant.duration=1.5".into(),
            // The linearised loop's plate is frictionless (a spring on the tool point): so is
            // the run's, or the friction's creep would be one more, slower mode.
            "objects.0.friction=0.0".into(),
            format!("robot.q0=[{}]", q0.join(",")),
            format!("robot.qd0=[{}]", qd0.join(",")),
        ],
    );
    let out = run_completed(&stepped, PlantKind::Analytic);
    let t: Vec<f64> = out.trace.samples.iter().map(|s| s.t).collect();
    // The deviation along the mode's largest joint component.
    let i = (0..n)
        .max_by(|a, b| v[*a].abs().total_cmp(&v[*b].abs()))
        .unwrap();
    let e: Vec<f64> = out
        .trace
        .samples
        .iter()
        .map(|s| s.q[i] - l.operating_point.q[i])
        .collect();
    let rate = fitted_rate(&t, &e, (0.2, 1.2));
    println!(
        "fitted {rate}, continuous {}, sampled {sampled_rate}",
        slowest.re
    );
    assert!(
        (rate / sampled_rate - 1.0).abs() < 0.01,
        "{rate} vs {sampled_rate}"
    );
    assert!(
        (rate / slowest.re - 1.0).abs() < 0.01,
        "{rate} vs {}",
        slowest.re
    );
}

/// The gain in `[lo, hi]` where `margin(gain)` crosses 1, by bisection to 1e-5 relative.
fn crossing(lo: f64, hi: f64, margin: impl Fn(f64) -> f64) -> f64 {
    let (mut lo, mut hi) = (lo, hi);
    assert!(
        margin(lo) < 1.0 && margin(hi) > 1.0,
        "no crossing in [{lo}, {hi}]"
    );
    while hi - lo > 1e-5 * hi {
        let mid = 0.5 * (lo + hi);
        if margin(mid) < 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn the_sampled_force_loop_crosses_the_unit_circle_at_the_predicted_critical_kf() {
    let scene = load_scene("scara3_force_sampled", &[]);
    let fl = armlab::report::sampled_force::force_loop(&scene).unwrap();
    let predicted = fl.predicted().unwrap();
    let margin = |kf: f64| {
        let s = load_scene("scara3_force_sampled", &[format!("controller.kf={kf}")]);
        at_rest(&s).margin
    };
    let found = crossing(0.5 * predicted, 1.5 * predicted, margin);
    println!("critical K_F: linearised {found}, lti::sampled_force {predicted}");
    assert!(
        (found / predicted - 1.0).abs() < 0.01,
        "{found} vs {predicted}"
    );
    // The delayed force is in Φ's state, and there is no continuous loop.
    let l = at_rest(&scene);
    assert!(l.state_names.iter().any(|s| s == "f_z@k-1"));
    assert!(l.a.is_none());
}

#[test]
fn the_sampled_compliance_loop_crosses_where_lti_sampled_says_with_and_without_delay() {
    use armlab::report::sampled::{z_loop, SCENE};
    let scene = load_scene(SCENE, &[]);
    let z = z_loop(&scene).unwrap();
    for delay in [0usize, 1] {
        let predicted = z.predicted(delay).unwrap();
        let margin = |kp: f64| {
            let mut sets = vec![format!("controller.kp=[100.0, 100.0, {kp}]")];
            if delay > 0 {
                sets.push(format!("sensors.q.delay={delay}"));
                sets.push(format!("sensors.qd.delay={delay}"));
            }
            at_rest(&load_scene(SCENE, &sets)).margin
        };
        let found = crossing(0.5 * predicted, 1.5 * predicted, margin);
        println!("delay {delay}: critical K_P linearised {found}, lti::sampled {predicted}");
        assert!(
            (found / predicted - 1.0).abs() < 0.01,
            "{found} vs {predicted}"
        );
    }
}

#[test]
fn the_sampled_modes_of_laws_with_states_approach_the_continuous_ones() {
    // s = ln z / T of the sampled loop against the continuous eigenvalues: for the slow modes
    // (|s| T ≤ 0.02) the two agree to O(|s| T), a check of the law states' continuous rates.
    for name in ["scara3_force_pi", "scara3_admittance", "scara3_impedance"] {
        let scene = load_scene(name, &[]);
        let l = at_rest(&scene);
        assert!(
            !l.operating_point.law_state.is_empty(),
            "{name}: no law states"
        );
        let mut checked = 0;
        for m in &l.modes {
            // A repeated eigenvalue (the inner loop's critically damped s² + 40 s + 400 on the
            // lateral axes) splits by O(√T) under sampling: only isolated modes compare.
            let repeated = l.modes.iter().any(|o| {
                o != m
                    && (o.re - m.re).hypot(o.im - m.im) < 0.05 * m.natural_frequency
                    && !(o.re == m.re && o.im == -m.im)
            });
            if m.natural_frequency * l.period > 0.02 || repeated {
                continue;
            }
            let nearest = l
                .sampled_modes
                .iter()
                .map(|z| {
                    let r = z.magnitude();
                    let s = (r.ln() / l.period, z.im.atan2(z.re) / l.period);
                    (s.0 - m.re).hypot(s.1 - m.im) / m.natural_frequency
                })
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 0.02,
                "{name}: continuous {m:?} has no sampled counterpart ({nearest})"
            );
            checked += 1;
        }
        println!(
            "{name}: {checked} slow modes agree; states {:?}",
            l.state_names
        );
        assert!(checked >= 2, "{name}: only {checked} slow modes");
    }
}

#[test]
fn the_run_state_at_a_time_is_linearised_with_the_laws_states() {
    let scene = load_scene("scara3_force_pi", &[]);
    let l = linearize(
        &scene,
        &LinearizeOptions {
            at: OperatingPoint::Time(1.0),
            plant: None,
        },
    )
    .unwrap();
    assert_eq!(l.operating_point.kind, "time");
    assert!((l.operating_point.t - 1.0).abs() < 1e-9);
    assert!(l.state_names.iter().any(|s| s == "force_integral"));
    let beyond = linearize(
        &scene,
        &LinearizeOptions {
            at: OperatingPoint::Time(1e3),
            plant: None,
        },
    );
    assert!(matches!(beyond, Err(LinearizeError::BadInput(_))));
}

/// The error's line, asserting it is bad input on one line naming the scene.
fn refusal(scene: &Scene) -> String {
    let e = linearize(scene, &LinearizeOptions::default()).expect_err(&scene.name);
    assert!(e.is_bad_input(), "{e}");
    let line = e.to_string();
    println!("{line}");
    assert_eq!(line.lines().count(), 1, "{line}");
    assert!(line.contains(&scene.name), "{line}");
    line
}

#[test]
fn a_moving_reference_has_no_equilibrium() {
    let line = refusal(&load_scene("scara3_os_pd_sine", &[]));
    assert!(
        line.contains("no equilibrium") && line.contains("moves"),
        "{line}"
    );
}

#[test]
fn a_loop_without_a_rest_state_has_no_equilibrium() {
    // No torque on the SCARA: gravity pulls the quill down for ever (no joint limits here).
    let text = r#"name = "scara3_falling"
[robot]
urdf = "../urdf/scara3.urdf"
q0 = [0.0, 1.2, 0.35]
[plant]
kind = "analytic"
dt = 0.001
duration = 0.5
[controller]
kind = "none"
"#;
    let path = common::crate_path("scenes/scara3_falling.toml");
    let scene = Scene::from_str(text, &path, &[]).unwrap();
    let line = refusal(&scene);
    assert!(line.contains("no equilibrium"), "{line}");
}

#[test]
fn an_estimated_force_or_a_hidden_memory_is_refused() {
    let line = refusal(&load_scene("ur5_observer_force", &[]));
    assert!(line.contains("force_source"), "{line}");
    // The passivity controller's switched damping is not part of the law.
    let on = ["controller.passivity.enabled=true".to_string()];
    let line = refusal(&load_scene("scara3_compliance_equal", &on));
    assert!(line.contains("controller.passivity.enabled"), "{line}");
    let observed = ["controller.passivity.observe=true".to_string()];
    assert!(linearize(
        &load_scene("scara3_compliance_equal", &observed),
        &LinearizeOptions::default()
    )
    .is_ok());
    // adaptive_mass keeps its parameter estimates without exposing them as states.
    let scene = load_scene("planar2_hold", &["controller.kind=adaptive_mass".into()]);
    let line = refusal(&scene);
    assert!(line.contains("does not expose"), "{line}");
}

#[test]
fn the_sampled_map_predicts_the_delayed_force_loop_step_by_step() {
    // scara3_force_sampled starts 0.5 mm below its equilibrium; along z the loop is linear (a
    // prismatic quill on a linear plate under a linear law), so Φᵏ of the initial deviation,
    // the delayed force included, is the run's deviation up to the integrator's tolerance
    // (measured 4e-10). The plate's surface is made stiff enough to vanish beside its spring:
    // the linearised loop's plate is the spring alone (in series with the default 1e7 N/m
    // surface the run's plate is 1e-4 softer).
    let scene = load_scene(
        "scara3_force_sampled",
        &["objects.0.contact_stiffness=1e15".into()],
    );
    let l = at_rest(&scene);
    let out = run_completed(&scene, PlantKind::Analytic);
    let op = &l.operating_point;
    let first = &out.trace.samples[0];
    let n = op.q.len();
    let mut x = DVector::zeros(l.state_names.len());
    for (i, name) in l.state_names.iter().enumerate() {
        x[i] = match name.as_str() {
            s if s.starts_with("qd") && !s.contains('@') => {
                first.qd[s[2..].parse::<usize>().unwrap()]
            }
            s if s.starts_with('q') && !s.contains('@') => {
                let j: usize = s[1..].parse().unwrap();
                first.q[j] - op.q[j]
            }
            // The sensor's ring starts full of the first sample.
            s if s.starts_with("f_") => {
                let a = "xyz".find(&s[2..3]).unwrap();
                first.force[a] - op.force[a]
            }
            other => panic!("unexpected state {other}"),
        };
    }
    let every = (l.period / scene.plant.dt).round() as usize;
    let amplitude = (first.q[n - 1] - op.q[n - 1]).abs();
    let mut worst: f64 = 0.0;
    for (k, s) in out
        .trace
        .samples
        .iter()
        .step_by(every)
        .enumerate()
        .take(1000)
    {
        if k > 0 {
            x = &l.phi * &x;
        }
        let predicted = x[n - 1];
        let seen = s.q[n - 1] - op.q[n - 1];
        worst = worst.max((predicted - seen).abs() / amplitude);
    }
    println!("worst |Φᵏ x₀ − run| over 1 s: {worst:e} of the initial deviation");
    assert!(worst < 1e-6, "{worst:e}");
}

#[test]
fn the_cli_prints_the_json_keys_and_a_table() {
    let exe = env!("CARGO_BIN_EXE_armlab");
    let scene = common::crate_path("scenes/scara3_compliance_equal.toml");
    let out = std::process::Command::new(exe)
        .args(["linearize", scene.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    let v = common::json_of(&out);
    for key in [
        "eigenvalues",
        "stable",
        "margin",
        "continuous",
        "sampled",
        "state_names",
        "operating_point",
    ] {
        assert!(v.get(key).is_some(), "no {key}");
    }
    for key in ["eigenvalues", "damping_ratios", "natural_frequencies"] {
        assert_eq!(v["continuous"][key].as_array().unwrap().len(), 6, "{key}");
    }
    for key in [
        "period",
        "eigenvalues",
        "magnitudes",
        "damping_ratios",
        "natural_frequencies",
    ] {
        assert!(v["sampled"].get(key).is_some(), "no sampled.{key}");
    }
    assert_eq!(v["stable"], true);
    // The library's numbers, unchanged by the printing.
    let l = at_rest(&load_scene("scara3_compliance_equal", &[]));
    assert_eq!(v["margin"].as_f64().unwrap(), l.margin);
    let table = std::process::Command::new(exe)
        .args([
            "linearize",
            scene.to_str().unwrap(),
            "--set",
            "controller.kp=[100,100,50]",
        ])
        .output()
        .unwrap();
    assert!(table.status.success());
    let text = String::from_utf8(table.stdout).unwrap();
    assert!(text.contains("sampled loop (what runs): stable"), "{text}");
    assert!(text.contains("continuous loop: stable"), "{text}");
}

#[test]
fn the_sampled_map_predicts_the_admittance_loop_with_its_filter_and_frame() {
    // scara3_admittance held at its target (analytic plant), started 1e-5 off its equilibrium:
    // the law's first step puts its filter on the sensed force and its compliant frame on the
    // tool, so Φ's initial law states are those of the perturbed start, and Φᵏ of the initial
    // deviation follows the run's deviation up to the loop's nonlinearity, O(1e-5) (measured
    // 6e-6).
    let path = common::crate_path("scenes/scara3_admittance.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let held = format!(
        "{}[reference]\nkind = \"hold\"\nspace = \"cartesian\"\ntarget = [0.645, 0.373, 0.2]\n",
        &text[..text.find("[reference]").unwrap()]
    );
    let sets = [
        "plant.kind=analytic".to_string(),
        "plant.duration=1.0".into(),
        // The linearised loop's plate is frictionless (a spring on the tool point), and its
        // spring alone: the surface in series is made stiff enough to vanish beside it.
        "objects.0.friction=0.0".into(),
        "objects.0.contact_stiffness=1e15".into(),
    ];
    let scene = Scene::from_str(&held, &path, &sets).unwrap();
    let l = at_rest(&scene);
    let op = l.operating_point.clone();
    let q0: Vec<f64> =
        op.q.iter()
            .zip([1e-5, -1e-5, 1e-5])
            .map(|(q, d)| q + d)
            .collect();
    let mut sets = sets.to_vec();
    sets.push(format!(
        "robot.q0=[{}]",
        q0.iter().map(f64::to_string).collect::<Vec<_>>().join(",")
    ));
    let stepped = Scene::from_str(&held, &path, &sets).unwrap();
    let out = run_completed(&stepped, PlantKind::Analytic);
    let first = &out.trace.samples[0];
    let full = [
        "f_filtered_x",
        "f_filtered_y",
        "f_filtered_z",
        "xc0",
        "xc1",
        "xc2",
        "vc0",
        "vc1",
        "vc2",
    ];
    assert_eq!(op.law_state.len(), full.len());
    let mut x = DVector::zeros(l.state_names.len());
    for (i, name) in l.state_names.iter().enumerate() {
        let law = |s: &str| full.iter().position(|f| *f == s).unwrap();
        x[i] = match name.as_str() {
            s if s.starts_with("qd") => first.qd[s[2..].parse::<usize>().unwrap()],
            s if s.starts_with('q') => {
                let j: usize = s[1..].parse().unwrap();
                first.q[j] - op.q[j]
            }
            s if s.starts_with("f_filtered_") => {
                let a = "xyz".find(&s[11..12]).unwrap();
                first.force[a] - op.law_state[law(s)]
            }
            s if s.starts_with("xc") => {
                let a: usize = s[2..].parse().unwrap();
                first.ee[a] - op.law_state[law(s)]
            }
            s if s.starts_with("vc") => -op.law_state[law(s)],
            other => panic!("unexpected state {other}"),
        };
    }
    let n = op.q.len();
    let amplitude = (0..n).map(|j| x[j].abs()).fold(0.0, f64::max);
    let every = (l.period / scene.plant.dt).round() as usize;
    let mut worst: f64 = 0.0;
    for (k, s) in out.trace.samples.iter().step_by(every).enumerate() {
        if k > 0 {
            x = &l.phi * &x;
        }
        for j in 0..n {
            worst = worst.max((x[j] - (s.q[j] - op.q[j])).abs() / amplitude);
        }
    }
    println!(
        "states {:?}; worst |Φᵏ x₀ − run| over 1 s: {worst:e} of the initial deviation",
        l.state_names
    );
    assert!(worst < 1e-4, "{worst:e}");
}

#[test]
fn a_saturated_drive_leaves_the_quill_to_the_plate() {
    // The quill's drive limited to 1 N, below the 1.519 N the law asks at the unsaturated rest:
    // the drive holds its limit, the plate carries the rest of the quill's weight, and the
    // normal mode is the plate's alone, 0.1 s² + D s + K = 0.
    let scene = load_scene(
        "scara3_compliance_equal",
        &["robot.actuators.effort_limit=[100.0, 100.0, 1.0]".into()],
    );
    let l = at_rest(&scene);
    assert_eq!(l.operating_point.saturated, vec![2]);
    assert!(
        (l.operating_point.force[2] - (0.1 * 9.81 + 1.0)).abs() < 1e-6,
        "{:?}",
        l.operating_point
    );
    let err = worst_root_error(&l, &quadratic_roots(0.1, 5.0, 100.0));
    assert!(err < 1e-6, "{err:e}");
}

#[test]
fn the_sampled_map_predicts_delayed_and_differentiated_joint_sensing() {
    // planar2_hold's PD on q sensed one period late and q̇ the backward difference of that q,
    // started 1e-5 rad off its rest: the sensors' rings start full of the first sample, so Φ's
    // past values start at the first deviation, and Φᵏ follows the run to the loop's
    // nonlinearity (measured 2.5e-7).
    let sets = [
        "sensors.q.delay=1".to_string(),
        "sensors.qd.source=\"differentiated\"".into(),
    ];
    let scene = load_scene("planar2_hold", &sets);
    let l = at_rest(&scene);
    let op = l.operating_point.clone();
    assert_eq!(
        l.state_names,
        ["q0", "q1", "qd0", "qd1", "q0@k-1", "q1@k-1", "q0@k-2", "q1@k-2"]
    );
    let q0: Vec<f64> = op.q.iter().map(|q| q + 1e-5).collect();
    let mut sets = sets.to_vec();
    sets.push(format!("robot.q0=[{}, {}]", q0[0], q0[1]));
    let out = run_completed(&load_scene("planar2_hold", &sets), PlantKind::Analytic);
    let mut x = DVector::from_column_slice(&[1e-5, 1e-5, 0.0, 0.0, 1e-5, 1e-5, 1e-5, 1e-5]);
    let every = (l.period / scene.plant.dt).round() as usize;
    let mut worst: f64 = 0.0;
    for (k, s) in out.trace.samples.iter().step_by(every).enumerate() {
        if k > 0 {
            x = &l.phi * &x;
        }
        for j in 0..2 {
            worst = worst.max((x[j] - (s.q[j] - op.q[j])).abs() / 1e-5);
        }
    }
    println!("worst |Φᵏ x₀ − run|: {worst:e} of the initial deviation");
    assert!(worst < 1e-5, "{worst:e}");
}
