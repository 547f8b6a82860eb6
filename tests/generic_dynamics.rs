//! The generic algorithms checked against each other and against mechanics identities
//! (verification ladder steps 2 and 3 of docs/design.md), on every shipped robot.
#![allow(clippy::needless_range_loop)] // index loops mirror the formulas they check

mod common;
use armlab::dynamics::{
    bias_velocity, coriolis_matrix, crba, gravity, rnea, rnea_with, Data, Dynamics, GenericDynamics,
};
use common::*;
use nalgebra::{DMatrix, DVector};

const STATES: usize = 300;

#[test]
fn newton_euler_columns_equal_crba_mass_matrix() {
    // M e_i = NE(q, 0, e_i) − g, the check of seed 001 assignment 4, between two independent
    // algorithms (RNEA and CRBA share only forward kinematics). Round-off is ~1e-15 relative.
    for model in family_robots() {
        let n = model.dof();
        let mut data = Data::new(&model);
        let mut rng = Rng::new(1);
        for _ in 0..STATES {
            let q = random_q(&model, &mut rng);
            crba(&model, &mut data, &q);
            let m = data.mass_matrix.clone();
            gravity(&model, &mut data, &q);
            let g = data.tau.clone();
            for i in 0..n {
                let mut e = vec![0.0; n];
                e[i] = 1.0;
                rnea(&model, &mut data, &q, &vec![0.0; n], &e);
                for r in 0..n {
                    let col = data.tau[r] - g[r];
                    assert!(
                        close(col, m[(r, i)], 1e-12),
                        "{}: M[{r},{i}] {} vs {}",
                        model.name,
                        m[(r, i)],
                        col
                    );
                }
            }
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    for model in family_robots() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(2);
        for _ in 0..STATES {
            let q = random_q(&model, &mut rng);
            crba(&model, &mut data, &q);
            let m = &data.mass_matrix;
            assert!((m - m.transpose()).amax() < 1e-15, "{}", model.name);
            let eig = m.clone().symmetric_eigen().eigenvalues;
            assert!(eig.min() > 0.0, "{}: eigenvalues {eig}", model.name);
        }
    }
}

#[test]
fn coriolis_matrix_times_qd_is_c_and_mdot_minus_2c_is_skew() {
    for model in family_robots() {
        let n = model.dof();
        let mut data = Data::new(&model);
        let mut rng = Rng::new(3);
        for _ in 0..STATES {
            let q = random_q(&model, &mut rng);
            let qd = rng.vec(n, -2.0, 2.0);
            coriolis_matrix(&model, &mut data, &q, &qd);
            let cm = data.coriolis.clone();
            bias_velocity(&model, &mut data, &q, &qd);
            let c = cm.clone() * DVector::from_column_slice(&qd);
            for r in 0..n {
                assert!(
                    close(c[r], data.tau[r], 1e-12),
                    "{}: (C q̇)[{r}] {} vs c {}",
                    model.name,
                    c[r],
                    data.tau[r]
                );
            }
            // Ṁ by central differences along q̇: truncation O(h²) ≈ 1e-10 at h = 1e-5,
            // round-off ≈ 1e-16/h ≈ 1e-11; 1e-7 leaves a wide margin.
            let h = 1e-5;
            let shifted = |s: f64, data: &mut Data| {
                let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, v)| a + s * v).collect();
                crba(&model, data, &qs);
                data.mass_matrix.clone()
            };
            let mdot = (shifted(h, &mut data) - shifted(-h, &mut data)) / (2.0 * h);
            let s = &mdot - 2.0 * &cm;
            assert!(
                (&s + s.transpose()).amax() < 1e-7,
                "{}: Ṁ − 2C not skew: {s}",
                model.name
            );
        }
    }
}

#[test]
fn energy_is_conserved_in_free_motion() {
    // RK4 at 1e-4 s over 1 s of free fall: the energy error of a 4th-order method on these smooth
    // dynamics is far below 1e-7 J; a wrong C or g term shows up at 1e-2 J or more.
    let mut tested = Vec::new();
    for model in family_robots() {
        // Damping dissipates energy: only the undamped robots conserve it.
        if model.joints.iter().any(|j| j.damping > 0.0) {
            continue;
        }
        tested.push(model.name.clone());
        let n = model.dof();
        let mut dynamics = GenericDynamics::new(model.clone());
        let mut rng = Rng::new(4);
        let mut q = random_q(&model, &mut rng);
        let mut qd = rng.vec(n, -1.0, 1.0);
        let energy = |d: &mut GenericDynamics, q: &[f64], qd: &[f64]| {
            let mut m = DMatrix::zeros(n, n);
            d.mass_matrix(q, &mut m);
            let v = DVector::from_column_slice(qd);
            0.5 * v.dot(&(&m * &v)) + armlab::dynamics::potential_energy(&model, q)
        };
        let e0 = energy(&mut dynamics, &q, &qd);
        let dt = 1e-4;
        let zero = vec![0.0; n];
        let acc = |d: &mut GenericDynamics, q: &[f64], qd: &[f64]| {
            let mut a = DVector::zeros(n);
            assert!(d.forward_dynamics(q, qd, &zero, &mut a));
            a.as_slice().to_vec()
        };
        for _ in 0..10_000 {
            let add = |a: &[f64], b: &[f64], s: f64| -> Vec<f64> {
                a.iter().zip(b).map(|(x, y)| x + s * y).collect()
            };
            let k1v = acc(&mut dynamics, &q, &qd);
            let k1q = qd.clone();
            let q2 = add(&q, &k1q, dt / 2.0);
            let v2 = add(&qd, &k1v, dt / 2.0);
            let k2v = acc(&mut dynamics, &q2, &v2);
            let q3 = add(&q, &v2, dt / 2.0);
            let v3 = add(&qd, &k2v, dt / 2.0);
            let k3v = acc(&mut dynamics, &q3, &v3);
            let q4 = add(&q, &v3, dt);
            let v4 = add(&qd, &k3v, dt);
            let k4v = acc(&mut dynamics, &q4, &v4);
            for i in 0..n {
                q[i] += dt / 6.0 * (k1q[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
                qd[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
            }
        }
        let e1 = energy(&mut dynamics, &q, &qd);
        assert!(
            (e1 - e0).abs() < 1e-7,
            "{}: energy drift {}",
            model.name,
            e1 - e0
        );
    }
    assert_eq!(tested, ["planar2", "scara3", "rpr3"]);
}

#[test]
fn planar2_matches_seed_000_closed_form() {
    // Seed 000: J11 = m1L1²/3 + m2(L1² + L2²/3 + L1L2c2), J12 = m2(L2²/3 + L1L2c2/2), J22 = m2L2²/3,
    // c1 = −m2L1L2s2(θ̇1θ̇2 + θ̇2²/2), c2 = m2L1L2s2θ̇1²/2, G1 = (m1/2 + m2)gL1c1 + m2gL2c12/2,
    // G2 = m2gL2c12/2, with m = L = 1, g = 9.81.
    let model = robot("planar2");
    let mut data = Data::new(&model);
    let mut rng = Rng::new(5);
    for _ in 0..1000 {
        let q = rng.vec(2, -3.0, 3.0);
        let qd = rng.vec(2, -3.0, 3.0);
        let (c1, c2, s2, c12) = (q[0].cos(), q[1].cos(), q[1].sin(), (q[0] + q[1]).cos());
        let g = 9.81;
        let m = [
            [1.0 / 3.0 + 1.0 + 1.0 / 3.0 + c2, 1.0 / 3.0 + c2 / 2.0],
            [1.0 / 3.0 + c2 / 2.0, 1.0 / 3.0],
        ];
        let c = [
            -s2 * (qd[0] * qd[1] + qd[1] * qd[1] / 2.0),
            s2 * qd[0] * qd[0] / 2.0,
        ];
        let gv = [1.5 * g * c1 + g * c12 / 2.0, g * c12 / 2.0];
        crba(&model, &mut data, &q);
        for r in 0..2 {
            for k in 0..2 {
                assert!(close(data.mass_matrix[(r, k)], m[r][k], 1e-12));
            }
        }
        rnea_with(&model, &mut data, &q, &qd, &[0.0, 0.0], false);
        for r in 0..2 {
            assert!(
                close(data.tau[r], c[r], 1e-12),
                "c[{r}] {} vs {}",
                data.tau[r],
                c[r]
            );
        }
        gravity(&model, &mut data, &q);
        for r in 0..2 {
            assert!(close(data.tau[r], gv[r], 1e-12));
        }
    }
}

#[test]
fn forward_dynamics_inverts_inverse_dynamics() {
    for model in family_robots() {
        let n = model.dof();
        let mut d = GenericDynamics::new(model.clone());
        let mut rng = Rng::new(6);
        for _ in 0..STATES {
            let q = random_q(&model, &mut rng);
            let qd = rng.vec(n, -2.0, 2.0);
            let qdd = rng.vec(n, -5.0, 5.0);
            let mut tau = DVector::zeros(n);
            d.inverse_dynamics(&q, &qd, &qdd, &mut tau);
            let mut back = DVector::zeros(n);
            assert!(d.forward_dynamics(&q, &qd, tau.as_slice(), &mut back));
            for i in 0..n {
                assert!(
                    close(back[i], qdd[i], 1e-10),
                    "{}: q̈[{i}] {} vs {}",
                    model.name,
                    back[i],
                    qdd[i]
                );
            }
        }
    }
}

#[test]
fn newton_euler_agrees_with_the_closed_form_lagrangian_like_seed_001() {
    // Seed 001 assignment 4: g = NE(q, 0, 0), c = NE(q, q̇, 0) − g, M e_i = NE(q, 0, e_i) − g, with
    // NE the generic RNEA and the Lagrangian the hand-derived closed form of src/analytic.
    for model in family_robots() {
        let n = model.dof();
        let mut lagrange = armlab::analytic::closed_form(&model).unwrap();
        let mut data = Data::new(&model);
        let mut rng = Rng::new(7);
        let (mut m, mut c, mut g) = (DMatrix::zeros(n, n), DVector::zeros(n), DVector::zeros(n));
        let zero = vec![0.0; n];
        for _ in 0..STATES {
            let q = random_q(&model, &mut rng);
            let qd = rng.vec(n, -2.0, 2.0);
            lagrange.mass_matrix(&q, &mut m);
            lagrange.coriolis_vector(&q, &qd, &mut c);
            lagrange.gravity(&q, &mut g);
            rnea(&model, &mut data, &q, &zero, &zero);
            let ne_g = data.tau.clone();
            rnea(&model, &mut data, &q, &qd, &zero);
            for i in 0..n {
                assert!(close(ne_g[i], g[i], 1e-12), "{}: g[{i}]", model.name);
                assert!(
                    close(data.tau[i] - ne_g[i], c[i], 1e-12),
                    "{}: c[{i}]",
                    model.name
                );
            }
            for k in 0..n {
                let mut e = zero.clone();
                e[k] = 1.0;
                rnea(&model, &mut data, &q, &zero, &e);
                for i in 0..n {
                    assert!(
                        close(data.tau[i] - ne_g[i], m[(i, k)], 1e-12),
                        "{}: M[{i},{k}]",
                        model.name
                    );
                }
            }
        }
    }
}
