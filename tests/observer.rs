//! The momentum observer (`armlab::control::observer`) against the analytic plant: at rest
//! pressing a plate it reads the contact force, a step of unmodelled torque comes through as a
//! first-order response of time constant 1/K_O, and a mass error of the model biases it by the
//! predicted gravity term.
//!
//! The observer is fed from a run's kept samples: at sample k the measured q, q̇ and the torque
//! held over the step that ends there (sample k − 1's), as a run would feed it at each control
//! instant.

mod common;

use armlab::control::observer::MomentumObserver;
use armlab::dynamics::{Dynamics, GenericDynamics};
use armlab::kinematics::{forward_kinematics, frame_jacobian_at};
use armlab::multibody::{Data, Model};
use armlab::record::Trace;
use armlab::run::{RunBuilder, StepOutcome};
use armlab::scene::PlantKind;
use common::{load_scene, run_completed};
use nalgebra::{DMatrix, DVector, Vector3};
use std::sync::Arc;

const GAIN: f64 = 50.0;

/// The observer run over a trace with `tau_of(k)` the torque it is told was applied over the
/// step that ends at sample k: the observer after the last sample and the residual after every
/// sample.
fn observe(
    dynamics: Box<dyn Dynamics>,
    trace: &Trace,
    dt: f64,
    tau_of: impl Fn(usize) -> Vec<f64>,
) -> (MomentumObserver, Vec<DVector<f64>>) {
    let mut observer = MomentumObserver::new(dynamics, GAIN, dt).unwrap();
    let mut out = Vec::new();
    for (k, s) in trace.samples.iter().enumerate() {
        let tau = if k == 0 {
            vec![0.0; s.q.len()]
        } else {
            tau_of(k)
        };
        out.push(observer.update(&s.q, &s.qd, &tau).clone());
    }
    (observer, out)
}

/// [`observe`]'s residuals.
fn residuals(
    dynamics: Box<dyn Dynamics>,
    trace: &Trace,
    dt: f64,
    tau_of: impl Fn(usize) -> Vec<f64>,
) -> Vec<DVector<f64>> {
    observe(dynamics, trace, dt, tau_of).1
}

/// The tool's position Jacobian J_v at q (world axes; the scenes have no base pose).
fn position_jacobian(model: &Model, q: &[f64]) -> DMatrix<f64> {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q);
    let mut j = DMatrix::zeros(6, model.dof());
    frame_jacobian_at(model, &data, model.ee_frame, &mut j);
    j.rows(0, 3).into_owned()
}

/// f̂ = (J_vᵀ)⁺ r at q by nalgebra's SVD pseudo-inverse (independent of the observer's own
/// Cholesky path, which the first test compares with it).
fn force_estimate(model: &Model, q: &[f64], r: &DVector<f64>) -> Vector3<f64> {
    let pinv = position_jacobian(model, q)
        .transpose()
        .pseudo_inverse(1e-12)
        .unwrap();
    let f = pinv * r;
    Vector3::new(f[0], f[1], f[2])
}

#[test]
fn at_rest_pressing_a_plate_the_observer_reads_the_contact_force() {
    // A frictionless plate: the estimate is a force at the tool point, and the plate's friction
    // at the quill face's corners would add a moment about it that no such force gives.
    let scene = load_scene(
        "scara3_compliance_stiff",
        &["objects.0.friction=0.0".into()],
    );
    let out = run_completed(&scene, PlantKind::Analytic);
    let model = armlab::robot::load_urdf(&scene.robot.urdf, &Default::default()).unwrap();
    let exact = Box::new(GenericDynamics::new(Arc::new(model.clone())));
    let trace = &out.trace;
    let (mut observer, r) = observe(exact, trace, scene.plant.dt, |k| {
        trace.samples[k - 1].tau.clone()
    });
    let last = trace.samples.last().unwrap();
    let f_hat = force_estimate(&model, &last.q, r.last().unwrap());
    // At rest after 3 s (the plate's 4.95 N): the exact model's residual is τ_ext = Jᵀ f.
    let gap = (f_hat - last.force).norm() / last.force.norm();
    println!("static press: |f̂ − f| / |f| = {gap:e}");
    assert!(
        gap < 1e-6,
        "f̂ = {f_hat:?}, f = {:?}, gap {gap:e}",
        last.force
    );

    // The observer's own estimate (Cholesky on J Jᵀ) agrees with the SVD pseudo-inverse.
    let mut own = DVector::zeros(3);
    assert!(observer.force_estimate(&position_jacobian(&model, &last.q), &mut own));
    assert!((Vector3::new(own[0], own[1], own[2]) - f_hat).norm() < 1e-9 * f_hat.norm());
}

#[test]
fn on_rapier_the_static_estimate_agrees_to_a_thousandth() {
    let scene = load_scene("scara3_compliance_stiff", &[]);
    let out = run_completed(&scene, PlantKind::Rapier);
    let model = armlab::robot::load_urdf(&scene.robot.urdf, &Default::default()).unwrap();
    let exact = Box::new(GenericDynamics::new(Arc::new(model.clone())));
    let trace = &out.trace;
    let r = residuals(exact, trace, scene.plant.dt, |k| {
        trace.samples[k - 1].tau.clone()
    });
    let last = trace.samples.last().unwrap();
    let f_hat = force_estimate(&model, &last.q, r.last().unwrap());
    let gap = (f_hat - last.force).norm() / last.force.norm();
    println!("rapier static press: |f̂ − f| / |f| = {gap:e}");
    assert!(gap < 1e-3, "f̂ = {f_hat:?}, f = {:?}", last.force);
}

#[test]
fn a_mass_error_biases_the_estimate_by_the_gravity_it_misses() {
    // With M̂ = 1.1 M the static residual is τ_ext + (ĝ − g) = τ_ext + 0.1 g(q), so
    // f̂ − f = (Jᵀ)⁺ 0.1 g(q).
    // A frictionless plate: the estimate is a force at the tool point, and the plate's friction
    // at the quill face's corners would add a moment about it that no such force gives.
    let scene = load_scene(
        "scara3_compliance_stiff",
        &["objects.0.friction=0.0".into()],
    );
    let out = run_completed(&scene, PlantKind::Analytic);
    let model = armlab::robot::load_urdf(&scene.robot.urdf, &Default::default()).unwrap();
    let heavier = Box::new(GenericDynamics::new(Arc::new(model.scaled(1.1, 1.0))));
    let trace = &out.trace;
    let r = residuals(heavier, trace, scene.plant.dt, |k| {
        trace.samples[k - 1].tau.clone()
    });
    let last = trace.samples.last().unwrap();
    let bias = force_estimate(&model, &last.q, r.last().unwrap()) - last.force;
    let mut g = DVector::zeros(3);
    GenericDynamics::new(Arc::new(model.clone())).gravity(&last.q, &mut g);
    let predicted = force_estimate(&model, &last.q, &(g * 0.1));
    let gap = (bias - predicted).norm() / predicted.norm();
    println!("mass × 1.1: bias {bias:?} against the predicted {predicted:?} ({gap:e})");
    assert!(gap < 0.01, "bias {bias:?}, predicted {predicted:?}");
}

#[test]
fn a_step_of_unmodelled_torque_comes_through_as_a_first_order_response() {
    // planar2 held by its gravity torque plus a step δ at t = 0.1 s that the observer is not
    // told about: the arm moves, and r follows δ (1 − e^{−K_O (t − 0.1)}).
    let scene = load_scene("planar2_hold", &["plant.duration=0.3".into()]);
    let delta = [0.2, -0.1];
    let mut run = RunBuilder::new(&scene)
        .plant(PlantKind::Analytic)
        .external()
        .trace(true)
        .build()
        .unwrap();
    let mut told = Vec::new();
    while !run.is_done() {
        let t = run.observation().t;
        let g = run.model_state().unwrap().gravity().clone();
        let step = if t >= 0.1 - 1e-12 { 1.0 } else { 0.0 };
        let tau = [g[0] + step * delta[0], g[1] + step * delta[1]];
        told.push(vec![g[0], g[1]]);
        assert_eq!(run.step_with(&tau, &[]).unwrap(), StepOutcome::Continue);
    }
    let done = run.finish().unwrap();
    let model = armlab::robot::load_urdf(&scene.robot.urdf, &Default::default()).unwrap();
    let exact = Box::new(GenericDynamics::new(Arc::new(model)));
    let trace = &done.trace;
    let r = residuals(exact, trace, scene.plant.dt, |k| told[k - 1].clone());
    // The time at which r₀ first reaches 1 − 1/e of δ₀, linearly between samples.
    let target = (1.0 - (-1.0f64).exp()) * delta[0];
    let k = (1..r.len())
        .find(|&k| r[k][0] >= target)
        .expect("r reaches 63 %");
    let (t0, t1) = (trace.samples[k - 1].t, trace.samples[k].t);
    let (r0, r1) = (r[k - 1][0], r[k][0]);
    let t_cross = t0 + (target - r0) / (r1 - r0) * (t1 - t0);
    let tau_measured = t_cross - 0.1;
    println!("time constant {tau_measured} s (1/K_O = {} s)", 1.0 / GAIN);
    assert!(
        (tau_measured * GAIN - 1.0).abs() < 0.01,
        "time constant {tau_measured} s, expected {} s",
        1.0 / GAIN
    );
    // And it settles on δ for both joints while the arm moves.
    let last = r.last().unwrap();
    assert!(
        (last[0] - delta[0]).abs() < 1e-3 * delta[0].abs() + 1e-6,
        "{last}"
    );
    assert!(
        (last[1] - delta[1]).abs() < 1e-3 * delta[1].abs() + 1e-6,
        "{last}"
    );
}

// ---------------------------------------------------------------------------------------------
// The observer in a run (`[observer]`, `controller.force_source = "observer"`).

/// The value of `column` in the last sample's extras.
fn last_extra(trace: &Trace, column: &str) -> f64 {
    let s = trace.samples.last().unwrap();
    s.extras
        .iter()
        .find(|(name, _)| name == column)
        .unwrap_or_else(|| panic!("no column {column}"))
        .1
}

#[test]
fn a_run_with_an_observer_records_the_estimate_beside_the_true_force() {
    // Frictionless, as above: the estimate is a force at the tool point.
    let scene = load_scene(
        "scara3_compliance_stiff",
        &["observer.gain=50".into(), "objects.0.friction=0.0".into()],
    );
    let out = run_completed(&scene, PlantKind::Analytic);
    let f = common::last(&out.trace).force;
    let f_hat = Vector3::new(
        last_extra(&out.trace, "f_hat_x"),
        last_extra(&out.trace, "f_hat_y"),
        last_extra(&out.trace, "f_hat_z"),
    );
    assert!((f_hat - f).norm() < 1e-6 * f.norm(), "{f_hat:?} vs {f:?}");
    // τ̂_ext = Jᵀ f: the quill's joint carries −f_z (z = 0.75 − q₃).
    assert!((last_extra(&out.trace, "tau_ext_hat2") + f.z).abs() < 1e-6 * f.z.abs());
}

#[test]
fn sensorless_force_control_settles_on_the_desired_force_on_both_plants() {
    let scene = load_scene("ur5_observer_force", &[]);
    let fd = scene.controller.fd.unwrap();
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let out = run_completed(&scene, plant);
        let f = common::last(&out.trace).force;
        // The true force (the law never read it) within 0.1 % of f_d after 4 s.
        assert!((f.z - fd).abs() < 1e-3 * fd, "{plant:?}: f = {f:?}");
    }
}

#[test]
fn observer_keys_are_checked_at_load() {
    let cases: [(&[&str], &str); 4] = [
        (
            &["--set", "observer.gain=0"],
            "observer.gain: expected a finite number > 0",
        ),
        (&["--set", "observer.bandwidth=3"], "observer"),
        (
            &["--set", "controller.force_source=\"observer\""],
            "controller.force_source: expected an [observer] table",
        ),
        (
            &["--set", "controller.force_source=\"ft\""],
            "controller.force_source: expected a [sensors.ft] table",
        ),
    ];
    for (args, needle) in cases {
        let mut run = vec!["run", "scenes/scara3_force_p.toml"];
        run.extend_from_slice(args);
        common::assert_bad_input(&common::armlab(&run), needle);
    }
}

#[test]
fn an_observer_whose_internal_model_cannot_be_formed_is_refused_at_load() {
    // The UR5 has no closed form: the observer (and the law) would have no model to run on.
    let o = common::armlab(&[
        "run",
        "scenes/ur5_observer_force.toml",
        "--set",
        "controller.model.kind=\"closed_form\"",
    ]);
    common::assert_bad_input(
        &o,
        "controller.model.kind: no closed-form model for robot 'ur5'",
    );
}
