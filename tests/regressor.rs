//! The joint-torque regressor: τ = Y θ against the generic inverse dynamics, linearity in the
//! parameters, and the Slotine–Li form against M q̈_r + C q̇_r + g + F_v q̇_r.

mod common;
use common::{load_model as load, random_q, Rng};

use armlab::dynamics::regressor::{
    inertial_parameters, parameter_names, regressor, regressor_columns, regressor_slotine_li,
};
use armlab::dynamics::{coriolis_matrix, crba, gravity, Data, Dynamics, GenericDynamics};
use nalgebra::{DVector, Matrix3, Vector3};
use std::sync::Arc;

/// The closed-form families' names.
fn robots() -> impl Iterator<Item = &'static str> {
    armlab::analytic::Family::ALL
        .into_iter()
        .map(armlab::analytic::Family::name)
}

/// The criterion: relative 1e-12 per entry with an absolute floor of 1e-12. Both sides sum
/// the same O(10) products of O(1–10) numbers in different orders, so they agree to ~1e-14.
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

fn max_rel(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0, f64::max)
}

#[test]
fn parameter_vector_layout() {
    let model = load("planar2");
    let theta = inertial_parameters(&model);
    assert_eq!(theta.len(), regressor_columns(&model));
    assert_eq!(theta.len(), 2 * 10 + 2);
    let names = parameter_names(&model);
    assert_eq!(names[0], "link1.m");
    assert_eq!(names[4], "link1.Ixx");
    assert_eq!(names[20], "joint1.Fv");
    // Link 1 of planar2: m = 1, COM (0.5, 0, 0), so m c_x = 0.5 and, about the body ORIGIN,
    // I_yy = m L²/12 + m (L/2)² = 1/3 (seed 000's I_L1 = m L²/3).
    assert_eq!(theta[0], 1.0);
    assert!((theta[1] - 0.5).abs() < 1e-15);
    assert!((theta[7] - 1.0 / 3.0).abs() < 1e-15);
}

#[test]
fn y_theta_reproduces_inverse_dynamics_on_every_robot() {
    for name in robots() {
        for (mass_scale, length_scale) in [(1.0, 1.0), (1.2, 0.9)] {
            let model = Arc::new(load(name).scaled(mass_scale, length_scale));
            let n = model.dof();
            let theta = inertial_parameters(&model);
            let mut generic = GenericDynamics::new(model.clone());
            let mut data = Data::new(&model);
            let mut tau = DVector::zeros(n);
            let mut rng = Rng::new(53);
            let mut worst: f64 = 0.0;
            for _ in 0..1000 {
                let q = random_q(&model, &mut rng);
                let qd = rng.vec(n, -2.0, 2.0);
                let qdd = rng.vec(n, -5.0, 5.0);
                generic.inverse_dynamics(&q, &qd, &qdd, &mut tau);
                let y = regressor(&model, &mut data, &q, &qd, &qdd);
                let tau_y = &y * &theta;
                for i in 0..n {
                    assert!(
                        close(tau_y[i], tau[i]),
                        "{name}: tau[{i}] {} vs {}",
                        tau_y[i],
                        tau[i]
                    );
                }
                worst = worst.max(max_rel(&tau_y, &tau));
            }
            println!("{name} (x{mass_scale} mass, x{length_scale} length): max |Y theta - ID| rel {worst:.2e}");
        }
    }
}

#[test]
fn regressor_does_not_depend_on_the_inertial_parameters() {
    // Y of the nominal model times θ of a model with arbitrary (physical) inertias and friction
    // must give that model's inverse dynamics: τ is linear in θ with a θ-free Y.
    for name in robots() {
        let nominal = load(name);
        let n = nominal.dof();
        let mut rng = Rng::new(59);
        let mut other = nominal.clone();
        for b in &mut other.bodies {
            b.inertia.mass = rng.uniform(0.2, 3.0);
            b.inertia.com = Vector3::new(
                rng.uniform(-0.3, 0.3),
                rng.uniform(-0.3, 0.3),
                rng.uniform(-0.3, 0.3),
            );
            // A random SPD tensor: A Aᵀ + 0.01 I.
            let a = Matrix3::from_fn(|_, _| rng.uniform(-0.2, 0.2));
            b.inertia.inertia_com = a * a.transpose() + Matrix3::identity() * 0.01;
        }
        for j in &mut other.joints {
            j.damping = rng.uniform(0.0, 0.5);
        }
        let other = Arc::new(other);
        let theta = inertial_parameters(&other);
        let mut generic = GenericDynamics::new(other.clone());
        let mut data = Data::new(&nominal);
        let mut tau = DVector::zeros(n);
        for _ in 0..200 {
            let q = random_q(&nominal, &mut rng);
            let qd = rng.vec(n, -2.0, 2.0);
            let qdd = rng.vec(n, -5.0, 5.0);
            generic.inverse_dynamics(&q, &qd, &qdd, &mut tau);
            let tau_y = regressor(&nominal, &mut data, &q, &qd, &qdd) * &theta;
            for i in 0..n {
                assert!(
                    close(tau_y[i], tau[i]),
                    "{name}: {} vs {}",
                    tau_y[i],
                    tau[i]
                );
            }
        }
    }
}

#[test]
fn slotine_li_form_matches_m_qddr_plus_c_qdr_plus_g_plus_f_qdr() {
    for name in robots() {
        let model = load(name);
        let n = model.dof();
        let theta = inertial_parameters(&model);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(61);
        let mut worst: f64 = 0.0;
        for _ in 0..1000 {
            let q = random_q(&model, &mut rng);
            let qd = rng.vec(n, -2.0, 2.0);
            let qd_r = rng.vec(n, -2.0, 2.0);
            let qdd_r = rng.vec(n, -5.0, 5.0);
            crba(&model, &mut data, &q);
            let m = data.mass_matrix.clone();
            coriolis_matrix(&model, &mut data, &q, &qd);
            let c = data.coriolis.clone();
            gravity(&model, &mut data, &q);
            let g = data.tau.clone();
            let qd_r_v = DVector::from_column_slice(&qd_r);
            let f = DVector::from_iterator(
                n,
                model.joints.iter().zip(&qd_r).map(|(j, v)| j.damping * v),
            );
            let expect = &m * DVector::from_column_slice(&qdd_r) + &c * &qd_r_v + g + f;
            let y = regressor_slotine_li(&model, &mut data, &q, &qd, &qd_r, &qdd_r);
            let got = &y * &theta;
            for i in 0..n {
                assert!(
                    close(got[i], expect[i]),
                    "{name}: {} vs {}",
                    got[i],
                    expect[i]
                );
            }
            worst = worst.max(max_rel(&got, &expect));
            // With q̇_r = q̇ and q̈_r = q̈ it is the plain regressor.
            let plain = regressor(&model, &mut data, &q, &qd, &qdd_r);
            let sl = regressor_slotine_li(&model, &mut data, &q, &qd, &qd, &qdd_r);
            assert!((plain - sl).amax() < 1e-13);
        }
        println!("{name}: max |Y_SL theta - (M qdd_r + C qd_r + g + F qd_r)| rel {worst:.2e}");
    }
}

#[test]
fn the_coriolis_factorisation_used_is_the_christoffel_one() {
    // C_ij = Σ_k ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k with ∂M by central differences
    // (h = 1e-6: truncation ~1e-12, rounding ~ε|M|/h ≈ 1e-10), so 1e-8 is a sharp check that the
    // Slotine–Li regressor's C is the Christoffel-consistent one its documentation claims.
    for name in robots() {
        let model = load(name);
        let n = model.dof();
        let mut data = Data::new(&model);
        let mut rng = Rng::new(79);
        let h = 1e-6;
        for _ in 0..50 {
            let q = random_q(&model, &mut rng);
            let qd = rng.vec(n, -2.0, 2.0);
            let dm: Vec<_> = (0..n)
                .map(|k| {
                    let mut qp = q.clone();
                    let mut qm = q.clone();
                    qp[k] += h;
                    qm[k] -= h;
                    crba(&model, &mut data, &qp);
                    let mp = data.mass_matrix.clone();
                    crba(&model, &mut data, &qm);
                    (mp - &data.mass_matrix) / (2.0 * h)
                })
                .collect();
            coriolis_matrix(&model, &mut data, &q, &qd);
            for i in 0..n {
                for j in 0..n {
                    let c: f64 = (0..n)
                        .map(|k| 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[k])
                        .sum();
                    assert!(
                        (c - data.coriolis[(i, j)]).abs() < 1e-8,
                        "{name}: C[{i},{j}]"
                    );
                }
            }
        }
    }
}
