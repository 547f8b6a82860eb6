//! A law written outside armlab (examples/user_law/cartesian_spring.rs), registered by name and
//! run through the public run builder, against the built-in law it re-implements and against
//! the scene's theory; and the run builder's own contract for a caller's law and a caller's
//! torques.

#[path = "../examples/user_law/cartesian_spring.rs"]
mod cartesian_spring;
mod common;

use armlab::record::{csv_header, Sample, Trace};
use armlab::run::{RunBuilder, RunError, StepOutcome};
use armlab::scene::{PlantKind, Registry, Scene};
use common::crate_path;

fn registry() -> Registry {
    let mut r = Registry::with_builtins();
    cartesian_spring::register(&mut r).unwrap();
    r
}

fn scene(name: &str, sets: &[&str], registry: &Registry) -> Scene {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scene::load_with(&crate_path(&format!("scenes/{name}.toml")), &sets, registry)
        .unwrap_or_else(|e| panic!("{e}"))
}

fn traced(scene: &Scene, plant: PlantKind) -> Trace {
    common::kept_run(scene, plant).unwrap().trace
}

/// Every value of the rows both samples have: |a − b| ≤ 1e-12 + 1e-9 |b| (NaN equals NaN).
fn assert_rows_close(a: &Sample, b: &Sample, t: f64) {
    let values = |s: &Sample| -> Vec<f64> {
        let mut v = vec![s.t];
        v.extend(&s.q);
        v.extend(&s.qd);
        v.extend(&s.q_ref);
        v.extend(&s.tau);
        v.extend(s.ee.iter());
        v.extend(s.force.iter());
        v
    };
    for (i, (x, y)) in values(a).iter().zip(values(b)).enumerate() {
        let same = (x.is_nan() && y.is_nan()) || (x - y).abs() <= 1e-12 + 1e-9 * y.abs();
        assert!(same, "t = {t}: column {i}: {x} against {y}");
    }
}

#[test]
fn the_user_law_with_the_scenes_damping_is_the_builtin_compliance() {
    // The same equation from the run's internal model (M, g, J, the tool's twist) as the
    // built-in law computes from its own: row for row on the analytic plant to round-off
    // (1e-9 relative, 1e-12 absolute), the settled force and tool height on rapier to 1e-6.
    let r = registry();
    let builtin = scene("scara3_compliance_equal", &[], &r);
    let user = scene(
        "scara3_compliance_equal",
        &["controller.kind=cartesian_spring"],
        &r,
    );
    assert_eq!(user.law.name(), "cartesian_spring");
    let (a, b) = (
        traced(&user, PlantKind::Analytic),
        traced(&builtin, PlantKind::Analytic),
    );
    assert_eq!(a.samples.len(), b.samples.len());
    for (sa, sb) in a.samples.iter().zip(&b.samples) {
        assert_rows_close(sa, sb, sb.t);
    }
    // The law's signals are extra columns; the Cartesian reference follows them.
    let header = csv_header(&a);
    assert!(header.ends_with(&[
        "damping_x".into(),
        "damping_y".into(),
        "damping_z".into(),
        "x_ref".into(),
        "y_ref".into(),
        "z_ref".into()
    ]));
    let (a, b) = (
        traced(&user, PlantKind::Rapier),
        traced(&builtin, PlantKind::Rapier),
    );
    let (la, lb) = (a.samples.last().unwrap(), b.samples.last().unwrap());
    assert!((la.force - lb.force).norm() <= 1e-6 * lb.force.norm());
    assert!((la.ee - lb.ee).norm() <= 1e-6 * lb.ee.norm());
}

#[test]
fn the_damping_design_settles_where_the_theory_says() {
    // ζ = 1 from Λ(q): at rest z = (K_P z_d + K z_r) / (K_P + K) = 0.225 m, f = K (z_r − z)
    // = 2.5 N. The analytic plant's plate is exactly K (integration tolerance 1e-10), the run
    // has 3 s to settle a loop of time constant ≈ 2 Λ/D ≈ 0.03 s: 1e-6 N and 1e-8 m.
    let r = registry();
    let path = crate_path("scenes/scara3_compliance_equal.toml");
    let mut text: toml::Table = std::fs::read_to_string(&path).unwrap().parse().unwrap();
    if let Some(toml::Value::Table(c)) = text.get_mut("controller") {
        c.remove("kd");
    }
    let sets = [
        "controller.kind=cartesian_spring".to_string(),
        "controller.cartesian_spring.zeta=1.0".to_string(),
        // The plate's spring alone: its surface in series made stiff enough to vanish.
        "objects.0.contact_stiffness=1e10".to_string(),
    ];
    let s = Scene::from_value_with(text.into(), &path, &sets, &r).unwrap();
    let done = RunBuilder::new(&s)
        .plant(PlantKind::Analytic)
        .build()
        .and_then(|r| r.finish())
        .unwrap();
    let last = &done.last;
    assert!((last.force.z - 2.5).abs() < 1e-6, "f = {}", last.force.z);
    assert!((last.ee.z - 0.225).abs() < 1e-8, "z = {}", last.ee.z);
    // D_z = 2 √(Λ_zz K_P): Λ_zz is the quill's 0.1 kg along its own axis.
    let d_z = last.extras[2].1;
    assert!(
        (d_z - 2.0 * (0.1f64 * 100.0).sqrt()).abs() < 1e-9,
        "D_z = {d_z}"
    );
    assert_eq!(done.summary.extra["controller"]["zeta"], 1.0);
}

#[test]
fn a_user_law_is_checked_like_a_builtin_one() {
    let r = registry();
    let path = crate_path("scenes/scara3_compliance_equal.toml");
    let load = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Scene::load_with(&path, &sets, &r)
    };
    // Its sub-table refuses unknown keys and bad values, naming the key.
    let e = load(&[
        "controller.kind=cartesian_spring",
        "controller.cartesian_spring.zeta=-1",
    ])
    .unwrap_err();
    assert_eq!(e.key, "controller.cartesian_spring.zeta");
    let e = load(&["controller.cartesian_spring.z=1"]).unwrap_err();
    assert_eq!(e.key, "controller.cartesian_spring.z");
    assert!(
        e.message.contains("unknown key (expected one of zeta)"),
        "{e}"
    );
    // A family key it does not take, with its keys listed.
    let e = load(&["controller.kind=cartesian_spring", "controller.md=1"]).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}: controller.md: not a key of `cartesian_spring` (its keys: kp, kd, model; [controller.cartesian_spring] zeta) (from --set controller.md=1)",
            path.display()
        )
    );
    // The kinds listed include it; the built-in registry does not know it.
    let e = load(&["controller.kind=nope"]).unwrap_err();
    assert!(e.message.contains("\"cartesian_spring\""), "{e}");
    let e = Scene::load(&path, &["controller.kind=cartesian_spring".into()]).unwrap_err();
    assert_eq!(e.key, "controller.kind");
    // A joint reference is refused naming both.
    let e = load(&[
        "controller.kind=cartesian_spring",
        "reference.space=\"joint\"",
        "reference.target=[0.0, 1.2, 0.35]",
    ])
    .unwrap_err();
    assert_eq!(e.key, "reference.space");
    assert!(e
        .message
        .contains("\"cartesian_spring\" law takes a cartesian reference"));
    // Registering twice, or under a name that is a key, is refused.
    let mut again = registry();
    assert!(cartesian_spring::register(&mut again).is_err());
    let err = again
        .register::<armlab::config::NoConfig>(
            "kp",
            &[],
            armlab::scene::ReferenceSpaces::ANY,
            |_, _, _| Ok(Box::new(armlab::control::ZeroTorque)),
        )
        .unwrap_err();
    assert!(err.to_string().contains("[controller]-level key"), "{err}");
}

/// A law whose signal names collide with the run's columns.
struct Colliding(&'static str);

impl armlab::control::Controller for Colliding {
    fn name(&self) -> &'static str {
        "colliding"
    }
    fn compute(
        &mut self,
        _: &armlab::control::ControlInput,
        tau: &mut [f64],
    ) -> Result<(), armlab::control::ControlError> {
        tau.fill(0.0);
        Ok(())
    }
    fn signal_names(&self) -> Vec<String> {
        vec![self.0.to_string()]
    }
}

#[test]
fn a_signal_named_like_a_run_column_is_refused_when_the_run_is_built() {
    let s = scene("planar2_hold", &[], &Registry::with_builtins());
    for name in [
        "tau0",
        "f_x",
        "ee_z",
        "ft_fx",
        "q_sensed1",
        "tau_ext_hat0",
        "x_ref",
        "t",
    ] {
        let built = RunBuilder::new(&s)
            .controller(Box::new(Colliding(name)))
            .build();
        match built {
            Err(RunError::BadInput(e)) => assert!(e.key.contains(name), "{e}"),
            Err(e) => panic!("{name}: {e}"),
            Ok(_) => panic!("{name} was accepted"),
        }
    }
    // A name of its own is a column.
    let done = RunBuilder::new(&s)
        .plant(PlantKind::Analytic)
        .controller(Box::new(Colliding("my_signal")))
        .build()
        .and_then(|r| r.finish())
        .unwrap();
    assert_eq!(done.last.extras[0].0, "my_signal");
}

#[test]
fn caller_torques_are_recorded_as_given_and_bad_ones_record_nothing() {
    let s = scene(
        "planar2_hold",
        &["plant.duration=0.01"],
        &Registry::with_builtins(),
    );
    let mut run = RunBuilder::new(&s)
        .plant(PlantKind::Analytic)
        .external()
        .signal_names(vec!["mine".into()])
        .trace(true)
        .build()
        .unwrap();
    assert_eq!(run.planned_steps(), 10);
    // Misuse records nothing and leaves the run where it was.
    for (tau, signals) in [
        (vec![1.0], vec![0.0]),
        (vec![1.0, f64::NAN], vec![0.0]),
        (vec![1.0, 2.0], vec![]),
    ] {
        assert!(matches!(
            run.step_with(&tau, &signals),
            Err(RunError::BadInput(_))
        ));
    }
    assert!(matches!(run.step(), Err(RunError::BadInput(_))));
    assert_eq!(run.step_index(), 0);
    // The observation at step k is row k; its reference is the scene's joint hold.
    let mut rows = Vec::new();
    while !run.is_done() {
        let o = run.observation();
        rows.push((o.t, o.q.clone(), o.ee_pos));
        let k = run.step_index() as f64;
        assert_eq!(
            run.step_with(&[k, -k], &[k]).unwrap(),
            StepOutcome::Continue
        );
    }
    let done = run.finish().unwrap();
    assert_eq!(done.summary.status, "completed");
    let samples = &done.trace.samples;
    assert_eq!(samples.len(), 11);
    for (k, (s, (t, q, ee))) in samples.iter().zip(&rows).enumerate() {
        assert_eq!(s.t, *t);
        assert_eq!(&s.q, q);
        assert!((s.ee - ee).norm() < 1e-15, "ee at step {k}");
        assert_eq!(s.tau, [k as f64, -(k as f64)]);
        assert_eq!(s.extras[0], ("mine".to_string(), k as f64));
    }
    // The final row holds no torque.
    assert_eq!(samples[10].tau, [0.0, 0.0]);
}

#[test]
fn a_run_closed_early_keeps_its_rows_and_says_so() {
    let s = scene("planar2_hold", &[], &Registry::with_builtins());
    let mut run = RunBuilder::new(&s)
        .plant(PlantKind::Analytic)
        .external()
        .trace(true)
        .build()
        .unwrap();
    for _ in 0..5 {
        run.step_with(&[0.0, 0.0], &[]).unwrap();
    }
    let done = run.finish().unwrap();
    assert_eq!(done.summary.status, "stopped");
    assert_eq!(done.trace.samples.len(), 6);
    let reason = done.summary.stop_reason.unwrap();
    assert!(
        reason.contains("closed by the caller at t = 0.005 s"),
        "{reason}"
    );
}

#[test]
fn the_model_state_is_the_internal_model_at_the_current_state() {
    // With mass_scale 1.2 the internal model's gravity is 1.2 × the true one (planar2: g is
    // linear in the masses), its Jacobian the true one's; Λ inverts J M⁻¹ Jᵀ.
    let s = scene(
        "planar2_hold",
        &["controller.model.mass_scale=1.2"],
        &Registry::with_builtins(),
    );
    let mut run = RunBuilder::new(&s)
        .plant(PlantKind::Analytic)
        .external()
        .build()
        .unwrap();
    let q = run.observation().q.clone();
    let model = armlab::assemble::prepare(&s).unwrap().model;
    let mut truth = armlab::dynamics::GenericDynamics::new(model.clone());
    let mut g = nalgebra::DVector::zeros(2);
    armlab::dynamics::Dynamics::gravity(&mut truth, &q, &mut g);
    let state = run.model_state().unwrap();
    assert!((state.gravity() - g * 1.2).amax() < 1e-12);
    state.compute_task_inertia().unwrap();
    let lambda = state.task_inertia().unwrap().clone();
    let j = state.jacobian().select_rows(&[0, 2]);
    let mobility = &j * state.mass_matrix().clone().try_inverse().unwrap() * j.transpose();
    assert!((lambda * mobility - nalgebra::DMatrix::identity(2, 2)).amax() < 1e-10);
}

#[test]
fn a_control_period_of_k_steps_holds_the_laws_torque_between_its_instants() {
    // k = 4 physics steps of 1 ms per control period: the torque is constant over each period,
    // changes only at control instants, and the `control` column says which rows those are.
    let r = Registry::with_builtins();
    let s = scene(
        "planar2_hold",
        &["plant.control_period=0.004", "plant.duration=0.1"],
        &r,
    );
    let trace = traced(&s, PlantKind::Analytic);
    let header = csv_header(&trace);
    assert!(header.contains(&"control".to_string()), "{header:?}");
    assert_eq!(trace.samples.len(), 101);
    for (k, row) in trace.samples.iter().enumerate().take(100) {
        let marked = row.extras.iter().find(|(n, _)| n == "control").unwrap().1;
        assert_eq!(
            marked,
            if k.is_multiple_of(4) { 1.0 } else { 0.0 },
            "row {k}"
        );
        let held = &trace.samples[k - k % 4].tau;
        assert_eq!(&row.tau, held, "row {k}");
    }
    // A caller's torque is held one control period: one step_with records 4 rows.
    let mut run = RunBuilder::new(&s)
        .plant(PlantKind::Analytic)
        .external()
        .build()
        .unwrap();
    assert_eq!(run.control_dt(), 0.004);
    run.step_with(&[1.0, 2.0], &[]).unwrap();
    assert_eq!(run.step_index(), 4);
    // Without control_period, no column: the shipped scenes' CSVs are unchanged.
    let plain = traced(
        &scene("planar2_hold", &["plant.duration=0.01"], &r),
        PlantKind::Analytic,
    );
    assert!(!csv_header(&plain).contains(&"control".to_string()));
}

#[test]
fn a_control_period_that_is_not_a_whole_multiple_of_dt_is_refused() {
    let r = Registry::with_builtins();
    let path = crate_path("scenes/planar2_hold.toml");
    for (value, fragment) in [
        (
            "0.0025",
            "expected a whole multiple (k >= 1) of plant.dt = 0.001 s, got 0.0025 s",
        ),
        (
            "0.0005",
            "expected a whole multiple (k >= 1) of plant.dt = 0.001 s, got 0.0005 s",
        ),
        ("-0.004", "plant.control_period"),
        ("100.0", "no longer than plant.duration"),
    ] {
        let e =
            Scene::load_with(&path, &[format!("plant.control_period={value}")], &r).unwrap_err();
        assert_eq!(e.key, "plant.control_period");
        assert!(e.to_string().contains(fragment), "{e}");
    }
}
