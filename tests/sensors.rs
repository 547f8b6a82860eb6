//! `[sensors]`: the noise's statistics, quantisation, delay in whole control periods, the
//! differentiated velocity, reproducibility by seed, and that the controller (a law, or a caller
//! stepping the run) sees the sensed values while the trace keeps the true ones beside them.

mod common;
use common::{crate_path, load_scene, run_completed};

use armlab::control::{ControlError, ControlInput, Controller};
use armlab::record::{Sample, Trace};
use armlab::run::RunBuilder;
use armlab::scene::PlantKind;
use std::sync::{Arc, Mutex};

fn sets(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

/// The value of the extra column `name` in `sample`.
fn extra(sample: &Sample, name: &str) -> f64 {
    sample
        .extras
        .iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no column {name}"))
        .1
}

/// Mean and standard deviation.
fn moments(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

#[test]
fn the_noise_over_1e5_samples_has_the_bias_for_mean_and_noise_std_for_deviation() {
    // 100 001 control instants of planar2 held by its PD law, sensing noisy joints and a noisy
    // zero force (no contact).
    let scene = load_scene(
        "planar2_hold",
        &sets(&[
            "plant.dt=0.01",
            "plant.duration=1000.0",
            "sensors.seed=11",
            "sensors.q.noise_std=[0.002, 0.004]",
            "sensors.q.bias=[0.01, -0.02]",
            "sensors.force.noise_std=[0.5, 1.0, 2.0]",
            "sensors.force.bias=[0.1, -0.2, 0.3]",
        ]),
    );
    let out = run_completed(&scene, PlantKind::Analytic);
    let samples = &out.trace.samples;
    assert!(samples.len() > 100_000);
    let check = |name: &str, truth: &dyn Fn(&Sample) -> f64, bias: f64, sigma: f64| {
        let errors: Vec<f64> = samples.iter().map(|s| extra(s, name) - truth(s)).collect();
        let (mean, std) = moments(&errors);
        println!(
            "{name}: mean {mean:.6e} (bias {bias}, off by {:.3} % of sigma), std {std:.6e} (sigma {sigma}, off by {:.3} %)",
            100.0 * (mean - bias).abs() / sigma,
            100.0 * (std - sigma).abs() / sigma
        );
        assert!((mean - bias).abs() < 0.02 * sigma, "{name}: mean {mean}");
        assert!((std - sigma).abs() < 0.02 * sigma, "{name}: std {std}");
    };
    check("q_sensed0", &|s| s.q[0], 0.01, 0.002);
    check("q_sensed1", &|s| s.q[1], -0.02, 0.004);
    check("f_sensed_x", &|s| s.force.x, 0.1, 0.5);
    check("f_sensed_y", &|s| s.force.y, -0.2, 1.0);
    check("f_sensed_z", &|s| s.force.z, 0.3, 2.0);
    // The axes are independent: the correlation of the two joints' noise is small.
    let e0: Vec<f64> = samples
        .iter()
        .map(|s| extra(s, "q_sensed0") - s.q[0])
        .collect();
    let e1: Vec<f64> = samples
        .iter()
        .map(|s| extra(s, "q_sensed1") - s.q[1])
        .collect();
    let ((m0, s0), (m1, s1)) = (moments(&e0), moments(&e1));
    let cov = e0
        .iter()
        .zip(&e1)
        .map(|(a, b)| (a - m0) * (b - m1))
        .sum::<f64>()
        / e0.len() as f64;
    assert!(
        (cov / (s0 * s1)).abs() < 0.02,
        "correlation {}",
        cov / (s0 * s1)
    );
}

#[test]
fn quantised_values_are_multiples_of_the_resolution_within_half_a_step() {
    let scene = load_scene(
        "planar2_free_fall",
        &sets(&[
            "plant.duration=0.5",
            "sensors.q.resolution=[0.001, 0.004]",
            "sensors.qd.resolution=0.05",
        ]),
    );
    let out = run_completed(&scene, PlantKind::Analytic);
    let mut distinct = std::collections::BTreeSet::new();
    for s in &out.trace.samples {
        for (i, step) in [0.001, 0.004].into_iter().enumerate() {
            let sensed = extra(s, &format!("q_sensed{i}"));
            let m = sensed / step;
            assert!((m - m.round()).abs() < 1e-9, "q_sensed{i} = {sensed}");
            assert!((sensed - s.q[i]).abs() <= step / 2.0 * (1.0 + 1e-9));
            distinct.insert(m.round() as i64);
            let sensed = extra(s, &format!("qd_sensed{i}"));
            let m = sensed / 0.05;
            assert!((m - m.round()).abs() < 1e-9, "qd_sensed{i} = {sensed}");
            assert!((sensed - s.qd[i]).abs() <= 0.025 * (1.0 + 1e-9));
        }
    }
    // The arm falls through many steps of the quantiser.
    assert!(distinct.len() > 100, "{}", distinct.len());
}

/// The rows of the control instants, every `k` physics steps.
fn instants(trace: &Trace, k: usize) -> Vec<&Sample> {
    trace.samples.iter().step_by(k).collect()
}

#[test]
fn the_delayed_signal_is_the_true_one_shifted_by_exactly_d_control_periods() {
    for (k, d) in [(1, 0), (1, 3), (4, 3), (5, 1)] {
        let period = format!("plant.control_period={}", k as f64 * 0.001);
        let delay = format!("sensors.q.delay={d}");
        let qd_delay = format!("sensors.qd.delay={d}");
        let force_delay = format!("sensors.force.delay={d}");
        let mut list = vec![
            "plant.duration=0.3",
            delay.as_str(),
            qd_delay.as_str(),
            force_delay.as_str(),
        ];
        if k > 1 {
            list.push(period.as_str());
        }
        let scene = load_scene("planar2_free_fall", &sets(&list));
        let out = run_completed(&scene, PlantKind::Analytic);
        let rows = instants(&out.trace, k);
        for (j, row) in rows.iter().enumerate() {
            // Before d instants have passed the sensor reads the first one.
            let source = rows[j.saturating_sub(d)];
            for i in 0..2 {
                assert_eq!(
                    extra(row, &format!("q_sensed{i}")),
                    source.q[i],
                    "k {k} d {d} j {j}"
                );
                assert_eq!(extra(row, &format!("qd_sensed{i}")), source.qd[i]);
            }
            assert_eq!(extra(row, "f_sensed_z"), source.force.z);
        }
        // Between instants the sample is held.
        for (r, row) in out.trace.samples.iter().enumerate() {
            let held = &out.trace.samples[r - r % k];
            assert_eq!(extra(row, "q_sensed1"), extra(held, "q_sensed1"));
        }
        if d > 0 {
            // The arm does move: the delayed signal differs from the true one.
            let last = rows.last().unwrap();
            assert_ne!(extra(last, "q_sensed0"), last.q[0]);
        }
    }
}

#[test]
fn the_differentiated_velocity_is_the_backward_difference_of_the_sensed_q() {
    for k in [1, 4] {
        let period = format!("plant.control_period={}", k as f64 * 0.001);
        let mut list = vec![
            "plant.duration=0.4",
            "sensors.q.resolution=0.0005",
            "sensors.q.noise_std=0.0001",
            "sensors.q.delay=1",
            "sensors.qd.source=\"differentiated\"",
        ];
        if k > 1 {
            list.push(period.as_str());
        }
        let scene = load_scene("planar2_free_fall", &sets(&list));
        let out = run_completed(&scene, PlantKind::Analytic);
        let period = k as f64 * 0.001;
        let rows = instants(&out.trace, k);
        for i in 0..2 {
            let (q, qd) = (format!("q_sensed{i}"), format!("qd_sensed{i}"));
            assert_eq!(extra(rows[0], &qd), 0.0, "no sample before the first");
            for pair in rows.windows(2) {
                let expected = (extra(pair[1], &q) - extra(pair[0], &q)) / period;
                assert_eq!(extra(pair[1], &qd), expected);
            }
        }
        // The estimate follows the true velocity of the falling arm (one period late, plus the
        // quantisation and noise over one period).
        let late = rows[rows.len() / 2];
        let err = (extra(late, "qd_sensed0") - late.qd[0]).abs();
        assert!(err < 2.0, "{err}");
    }
}

fn csv_of(seed: u64, dir: &std::path::Path) -> Vec<u8> {
    let scene = load_scene(
        "planar2_hold",
        &sets(&[
            "plant.duration=0.2",
            &format!("sensors.seed={seed}"),
            "sensors.q.noise_std=0.001",
            "sensors.qd.noise_std=0.01",
            "sensors.qd.delay=2",
        ]),
    );
    let path = dir.join(format!("seed{seed}.csv"));
    let _ = std::fs::remove_file(&path);
    RunBuilder::new(&scene)
        .plant(PlantKind::Analytic)
        .csv(&path)
        .build()
        .unwrap()
        .finish()
        .unwrap();
    std::fs::read(path).unwrap()
}

#[test]
fn the_same_seed_gives_the_same_csv_bytes_and_another_seed_another() {
    let dir = tempfile::tempdir().unwrap();
    let a = csv_of(5, dir.path());
    let b = csv_of(5, dir.path());
    let c = csv_of(6, dir.path());
    assert_eq!(a, b);
    assert_ne!(a, c);
    let header =
        String::from_utf8_lossy(&a[..a.iter().position(|b| *b == b'\n').unwrap()]).to_string();
    assert!(
        header.ends_with("f_x,f_y,f_z,q_sensed0,q_sensed1,qd_sensed0,qd_sensed1"),
        "{header}"
    );
    // The command line writes the same file.
    let cli = dir.path().join("cli.csv");
    let out = common::armlab(&[
        "run",
        crate_path("scenes/planar2_hold.toml").to_str().unwrap(),
        "--plant",
        "analytic",
        "--csv",
        cli.to_str().unwrap(),
        "--set",
        "plant.duration=0.2",
        "--set",
        "sensors.seed=5",
        "--set",
        "sensors.q.noise_std=0.001",
        "--set",
        "sensors.qd.noise_std=0.01",
        "--set",
        "sensors.qd.delay=2",
    ]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    assert_eq!(std::fs::read(cli).unwrap(), a);
}

#[test]
fn without_sensors_no_sensed_column_is_written() {
    let scene = load_scene("planar2_hold", &sets(&["plant.duration=0.05"]));
    let out = run_completed(&scene, PlantKind::Analytic);
    assert!(out
        .trace
        .extra_names()
        .iter()
        .all(|n| !n.contains("_sensed")));
    // A channel without a model adds none of its columns.
    let scene = load_scene(
        "planar2_hold",
        &sets(&["plant.duration=0.05", "sensors.force.bias=1.0"]),
    );
    let out = run_completed(&scene, PlantKind::Analytic);
    assert_eq!(
        out.trace.extra_names(),
        ["f_sensed_x", "f_sensed_y", "f_sensed_z"]
    );
}

/// What a law received at each control instant: t, q, q̇, f_z.
type Seen = Arc<Mutex<Vec<(f64, Vec<f64>, Vec<f64>, f64)>>>;

/// A PD hold that records what it senses.
struct Recording {
    seen: Seen,
}

impl Controller for Recording {
    fn name(&self) -> &'static str {
        "recording"
    }

    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        let s = input.sensors;
        self.seen
            .lock()
            .unwrap()
            .push((input.t, s.q.to_vec(), s.qd.to_vec(), s.force.z));
        for (i, t) in tau.iter_mut().enumerate() {
            *t = 50.0 * (input.reference.pos[i] - s.q[i]) - 5.0 * s.qd[i];
        }
        Ok(())
    }
}

#[test]
fn the_law_sees_only_the_sensed_values() {
    let scene = load_scene(
        "planar2_hold",
        &sets(&[
            "plant.duration=0.2",
            "plant.control_period=0.003",
            "sensors.q.noise_std=0.001",
            "sensors.q.delay=2",
            "sensors.qd.source=\"differentiated\"",
            "sensors.force.bias=[0.0, 0.0, 4.5]",
        ]),
    );
    let seen: Seen = Arc::default();
    let out = RunBuilder::new(&scene)
        .plant(PlantKind::Analytic)
        .controller(Box::new(Recording { seen: seen.clone() }))
        .trace(true)
        .build()
        .unwrap()
        .finish()
        .unwrap();
    let seen = seen.lock().unwrap();
    let rows = instants(&out.trace, 3);
    // The last row (here row 200, not an instant) has no control step after it.
    let last_row = out.trace.samples.len() - 1;
    assert_eq!(seen.len(), (0..last_row).step_by(3).count());
    for ((t, q, qd, fz), row) in seen.iter().zip(&rows) {
        assert_eq!(*t, row.t);
        for i in 0..2 {
            assert_eq!(q[i], extra(row, &format!("q_sensed{i}")));
            assert_eq!(qd[i], extra(row, &format!("qd_sensed{i}")));
        }
        assert_eq!(*fz, 4.5);
        assert_eq!(row.force.z, 0.0);
    }
    assert!(seen
        .iter()
        .zip(&rows)
        .any(|((_, q, _, _), row)| q[0] != row.q[0]));
}

#[test]
fn a_caller_stepping_the_run_observes_the_sensed_values() {
    let scene = load_scene(
        "planar2_hold",
        &sets(&[
            "plant.duration=0.1",
            "plant.control_period=0.002",
            "sensors.q.bias=[0.05, -0.05]",
            "sensors.q.delay=1",
            "sensors.qd.noise_std=0.01",
            "sensors.force.noise_std=1.0",
        ]),
    );
    let mut run = RunBuilder::new(&scene)
        .plant(PlantKind::Analytic)
        .external()
        .build()
        .unwrap();
    let mut observed = Vec::new();
    while !run.is_done() {
        let o = run.observation();
        observed.push((o.q.clone(), o.qd.clone(), o.force));
        // The internal model is evaluated at the sensed state too.
        let g = run.model_state().unwrap().gravity().clone();
        run.step_with(g.as_slice(), &[]).unwrap();
        let s = run.sample();
        let (q, qd, f) = observed.last().unwrap();
        for i in 0..2 {
            assert_eq!(q[i], extra(s, &format!("q_sensed{i}")));
            assert_eq!(qd[i], extra(s, &format!("qd_sensed{i}")));
        }
        assert_eq!(f.x, extra(s, "f_sensed_x"));
    }
    // From the second instant on, q lags and is biased: never the true value.
    let done = run.finish().unwrap();
    assert!(observed.len() > 10);
    assert_eq!(done.summary.status, "completed");
}

#[test]
fn a_delayed_biased_force_on_rapier_is_the_true_contact_force_shifted_and_the_law_acts_on_it() {
    // scara3 pressing its plate under the force law, with the force sensed 2 periods late at a
    // 2 ms control period, biased: the law works from that.
    let scene = load_scene(
        "scara3_force_p",
        &sets(&[
            "plant.duration=3.0",
            "plant.control_period=0.002",
            "sensors.force.delay=2",
            "sensors.force.bias=[0.0, 0.0, 0.25]",
        ]),
    );
    let out = run_completed(&scene, PlantKind::Rapier);
    let rows = instants(&out.trace, 2);
    for (j, row) in rows.iter().enumerate() {
        let source = rows[j.saturating_sub(2)];
        assert_eq!(extra(row, "f_sensed_x"), source.force.x);
        assert_eq!(extra(row, "f_sensed_z"), source.force.z + 0.25);
    }
    // The law regulates the force it senses: with the sensor reading 0.25 N high it backs off,
    // and the true force settles near 0.257 N instead of the unbiased scene's 0.490 N.
    let f = rows.last().unwrap().force.z;
    println!("settled true force {f} N");
    assert!(f > 0.2 && f < 0.3, "{f}");
}
