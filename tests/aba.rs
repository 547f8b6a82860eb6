//! The articulated-body algorithm against CRBA + Cholesky forward dynamics and against the
//! equation of motion it solves, over random states of every shipped robot: the same q̈ to 1e-10
//! relative (cond(M) reaches 1e4 on the Panda), and M q̈ + c + g + F_v q̇ − τ = 0 to 1e-12
//! relative. The example-robot-data arms are covered in tests/real_world_urdf.rs.

mod common;

use armlab::dynamics::{aba, crba, forward_dynamics, rnea, Data};
use armlab::multibody::Model;
use common::{random_q, shipped_robots, Rng};
use nalgebra::DVector;

/// A random state: q within the limits, |q̇| up to 2, |τ| up to the effort limit (50 where none).
fn random_state(model: &Model, rng: &mut Rng) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let q = random_q(model, rng);
    let qd = (0..model.dof()).map(|_| rng.uniform(-2.0, 2.0)).collect();
    let tau = model
        .joints
        .iter()
        .map(|j| {
            let t = if j.effort.is_finite() { j.effort } else { 50.0 };
            rng.uniform(-t, t)
        })
        .collect();
    (q, qd, tau)
}

/// Worst (q̈ relative error against CRBA + Cholesky, equation-of-motion residual relative to its
/// largest term) over `states` random states.
fn worst_errors(model: &Model, rng: &mut Rng, states: usize) -> (f64, f64) {
    let n = model.dof();
    let mut data = Data::new(model);
    let (mut qdd, mut reference) = (DVector::zeros(n), DVector::zeros(n));
    let (mut worst_qdd, mut worst_residual) = (0.0f64, 0.0f64);
    for _ in 0..states {
        let (q, qd, tau) = random_state(model, rng);
        assert!(
            aba(model, &mut data, &q, &qd, &tau, &mut qdd),
            "{}",
            model.name
        );
        assert!(forward_dynamics(
            model,
            &mut data,
            &q,
            &qd,
            &tau,
            &mut reference
        ));
        worst_qdd = worst_qdd.max((&qdd - &reference).amax() / reference.amax().max(1e-300));
        // M q̈ + (c + g) + F_v q̇ − τ, each term from an algorithm ABA does not use.
        crba(model, &mut data, &q);
        let m_qdd = &data.mass_matrix * &qdd;
        rnea(model, &mut data, &q, &qd, &vec![0.0; n]);
        let (mut residual, mut scale) = (0.0f64, 0.0f64);
        for i in 0..n {
            let damping = model.joints[i].damping * qd[i];
            residual = residual.max((m_qdd[i] + data.tau[i] + damping - tau[i]).abs());
            scale = scale
                .max(m_qdd[i].abs())
                .max(data.tau[i].abs())
                .max(damping.abs())
                .max(tau[i].abs());
        }
        worst_residual = worst_residual.max(residual / scale.max(1e-300));
    }
    (worst_qdd, worst_residual)
}

/// Asserts the bounds on `model` over 1000 states and prints the worst errors.
fn check(model: &Model, rng: &mut Rng) {
    let (qdd, residual) = worst_errors(model, rng, 1000);
    eprintln!(
        "{}: worst q̈ error {qdd:.2e}, worst residual {residual:.2e}",
        model.name
    );
    assert!(
        qdd <= 1e-10,
        "{}: q̈ differs by {qdd:e} relative",
        model.name
    );
    assert!(
        residual <= 1e-12,
        "{}: residual {residual:e} relative",
        model.name
    );
}

#[test]
fn aba_matches_crba_cholesky_on_every_shipped_robot() {
    let mut rng = Rng::new(25);
    for model in shipped_robots() {
        check(&model, &mut rng);
    }
}

/// The shipped models with viscous friction on every joint (most ship without), so that F_v q̇
/// is exercised with the same sign convention as forward_dynamics.
#[test]
fn aba_matches_crba_cholesky_with_damping_on_every_joint() {
    let mut rng = Rng::new(26);
    for model in shipped_robots() {
        let mut damped = (*model).clone();
        for j in &mut damped.joints {
            j.damping = rng.uniform(0.1, 5.0);
        }
        check(&damped, &mut rng);
    }
}

#[test]
fn aba_refuses_a_joint_that_sees_no_inertia() {
    let mut model = (*shipped_robots()[0]).clone();
    for b in &mut model.bodies {
        b.inertia = armlab::multibody::Inertia::zero();
    }
    let n = model.dof();
    let mut data = Data::new(&model);
    let mut qdd = DVector::zeros(n);
    let z = vec![0.0; n];
    assert!(!aba(&model, &mut data, &z, &z, &z, &mut qdd));
}
