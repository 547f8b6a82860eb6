//! The articulated-body algorithm against CRBA + Cholesky forward dynamics and against the
//! equation of motion it solves, over random states of every shipped robot: the same q̈ to 1e-10
//! relative (cond(M) reaches 1e4 on the Panda), and M q̈ + c + g + F_v q̇ − τ = 0 to 1e-12
//! relative. The example-robot-data arms are covered in tests/real_world_urdf.rs.

mod common;

use armlab::dynamics::{aba, Data};
use armlab::multibody::Model;
use common::{shipped_robots, worst_aba_errors, Rng};
use nalgebra::DVector;

/// Asserts the bounds on `model` over 1000 states and prints the worst errors.
fn check(model: &Model, rng: &mut Rng) {
    let (qdd, residual) = worst_aba_errors(model, rng, 1000);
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
