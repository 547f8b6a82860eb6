//! The operational-space model of the ee position (seed 001, assignment 5): τ = J_Aᵀ(Λ ẍ + μ + p)
//! reproduces the joint-space inverse dynamics, the seed's J⁻ᵀ forms agree, singular states are
//! errors.

mod common;
use common::{kinematic_families, random_q, robot as load, Rng};

use armlab::dynamics::opspace::{OpSpaceError, OperationalSpace};
use armlab::dynamics::{Dynamics, GenericDynamics};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;
use std::sync::Arc;

#[test]
fn task_space_torque_reproduces_joint_space_inverse_dynamics() {
    for (name, rows) in [
        ("planar2", vec![0, 2]),
        ("scara3", vec![0, 1, 2]),
        ("rpr3", vec![0, 1, 2]),
    ] {
        // pendulum1's damping shows the friction term; give the others some too.
        let mut m = (*load(name)).clone();
        for (i, j) in m.joints.iter_mut().enumerate() {
            j.damping = 0.05 * (i + 1) as f64;
        }
        let model = Arc::new(m);
        let n = model.dof();
        let mut os = OperationalSpace::new(model.clone()).unwrap();
        assert_eq!(os.rows(), &rows[..]);
        let mut dynamics = GenericDynamics::new(model.clone());
        let mut tau = DVector::zeros(n);
        let mut rng = Rng::new(71);
        let (mut tested, mut refused, mut worst, mut worst_ill) = (0, 0, 0.0f64, 0.0f64);
        for _ in 0..1000 {
            let q = random_q(&model, &mut rng);
            let qd = rng.vec(n, -2.0, 2.0);
            let qdd = DVector::from_vec(rng.vec(n, -5.0, 5.0));
            let terms = match os.compute(&mut dynamics, &q, &qd) {
                Ok(t) => t,
                Err(OpSpaceError::Singular { .. }) => {
                    refused += 1;
                    continue;
                }
                Err(e) => panic!("{name}: {e}"),
            };
            // The ee acceleration consistent with q̈.
            let xdd = &terms.jacobian * &qdd + &terms.jdot_qd;
            let tau_x = terms.joint_torque(&xdd);
            dynamics.inverse_dynamics(&q, &qd, qdd.as_slice(), &mut tau);
            let err = (&tau_x - &tau).amax() / tau.amax().max(1.0);
            // Λ ẍ and μ both carry Λ J̇ q̇, which cancels in τ; Λ ~ M / σ_min², so rounding grows
            // like ε cond(J)². Well-conditioned states (cond ≤ 100: ε·1e4 ≈ 2e-12) must meet the
            // issue's 1e-10; near the σ_min = 1e-3 threshold (cond up to ~2e3) the bound is
            // 1e-15 cond², still far below any physical torque.
            let sv = terms.jacobian.clone().svd(false, false).singular_values;
            let cond = sv.max() / sv.min();
            if cond <= 100.0 {
                worst = worst.max(err);
                assert!(err < 1e-10, "{name}: {tau_x} vs {tau} ({err:e})");
            } else {
                worst_ill = worst_ill.max(err);
                assert!(err < 1e-15 * cond * cond, "{name}: cond {cond:e}, {err:e}");
            }
            tested += 1;
        }
        println!(
            "{name}: {tested} states, {refused} refused as singular, max rel error {worst:.2e} (cond <= 100), {worst_ill:.2e} (cond > 100)"
        );
        assert!(tested > 900);
    }
}

#[test]
fn operational_space_terms_equal_the_seed_001_forms() {
    // B_A = J⁻ᵀ M J⁻¹, C_A ẋ = J⁻ᵀ c − B_A J̇ q̇, g_A = J⁻ᵀ g.
    for name in kinematic_families() {
        let model = load(name);
        let n = model.dof();
        let mut os = OperationalSpace::new(model.clone()).unwrap();
        let mut dynamics = GenericDynamics::new(model.clone());
        let (mut m, mut c, mut g) = (DMatrix::zeros(n, n), DVector::zeros(n), DVector::zeros(n));
        let mut rng = Rng::new(73);
        let (mut tested, mut refused) = (0, 0);
        for _ in 0..200 {
            let q = random_q(&model, &mut rng);
            let qd = rng.vec(n, -2.0, 2.0);
            let t = match os.compute(&mut dynamics, &q, &qd) {
                Ok(t) => t,
                // Only states within the model's singularity threshold may be skipped.
                Err(OpSpaceError::Singular { .. }) => {
                    refused += 1;
                    continue;
                }
                Err(e) => panic!("{name}: {e}"),
            };
            tested += 1;
            dynamics.mass_matrix(&q, &mut m);
            dynamics.coriolis_vector(&q, &qd, &mut c);
            dynamics.gravity(&q, &mut g);
            let j_inv = t.jacobian.clone().try_inverse().unwrap();
            let j_inv_t = j_inv.transpose();
            let b_a = &j_inv_t * &m * &j_inv;
            let mu = &j_inv_t * &c - &b_a * &t.jdot_qd;
            let p = &j_inv_t * &g;
            let scale = b_a.amax().max(1.0);
            assert!((&t.lambda - &b_a).amax() < 1e-9 * scale, "{name}");
            assert!((&t.mu - &mu).amax() < 1e-9 * mu.amax().max(1.0), "{name}");
            assert!((&t.p - &p).amax() < 1e-9 * p.amax().max(1.0), "{name}");
            // Λ is symmetric positive definite.
            assert!((&t.lambda - t.lambda.transpose()).amax() == 0.0);
            assert!(t.lambda.clone().cholesky().is_some());
        }
        println!("{name}: {tested} states compared, {refused} refused as singular");
        assert!(tested > 180, "{name}: only {tested} of 200 states compared");
    }
}

#[test]
fn singular_configurations_are_errors_not_huge_numbers() {
    let cases: [(&str, Vec<f64>); 4] = [
        ("planar2", vec![0.4, 0.0]),     // stretched
        ("planar2", vec![0.4, PI]),      // folded
        ("scara3", vec![0.4, 0.0, 0.2]), // stretched
        ("rpr3", vec![0.4, 0.2, 0.0]),   // last link vertical
    ];
    for (name, q) in cases {
        let model = load(name);
        let mut os = OperationalSpace::new(model.clone()).unwrap();
        let mut dynamics = GenericDynamics::new(model.clone());
        let qd = vec![0.1; model.dof()];
        match os.compute(&mut dynamics, &q, &qd) {
            Err(OpSpaceError::Singular { sigma_min, .. }) => assert!(sigma_min < 1e-12, "{name}"),
            other => panic!("{name} at {q:?}: expected Singular, got {other:?}"),
        }
    }
    // Close to the singularity but above the threshold it still works, and a stricter threshold
    // refuses it.
    let model = load("planar2");
    let mut dynamics = GenericDynamics::new(model.clone());
    let mut os = OperationalSpace::new(model.clone()).unwrap();
    assert!(os.compute(&mut dynamics, &[0.4, 0.05], &[0.0, 0.0]).is_ok());
    let mut strict = OperationalSpace::new(model.clone())
        .unwrap()
        .with_sigma_threshold(0.1);
    assert!(matches!(
        strict.compute(&mut dynamics, &[0.4, 0.05], &[0.0, 0.0]),
        Err(OpSpaceError::Singular { .. })
    ));
}

#[test]
fn non_square_tasks_and_bad_states_are_errors() {
    // pendulum1 moves its tip in x-z with one joint: no square position task.
    assert!(matches!(
        OperationalSpace::new(load("pendulum1")),
        Err(OpSpaceError::NotSquare {
            task: 2,
            dof: 1,
            ..
        })
    ));
    let model = load("scara3");
    let mut os = OperationalSpace::new(model.clone()).unwrap();
    let mut dynamics = GenericDynamics::new(model.clone());
    assert!(matches!(
        os.compute(&mut dynamics, &[0.1, 0.2], &[0.0, 0.0, 0.0]),
        Err(OpSpaceError::BadState { expected: 3 })
    ));
    assert!(matches!(
        os.compute(&mut dynamics, &[0.1, f64::NAN, 0.1], &[0.0, 0.0, 0.0]),
        Err(OpSpaceError::BadState { .. })
    ));
    let mut other = GenericDynamics::new(load("planar2"));
    assert!(matches!(
        os.compute(&mut other, &[0.1, 0.2, 0.1], &[0.0, 0.0, 0.0]),
        Err(OpSpaceError::DofMismatch { .. })
    ));
}
