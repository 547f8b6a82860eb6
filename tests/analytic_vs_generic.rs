//! Verification ladder step 1: the hand-derived closed forms (src/analytic) equal the generic
//! algorithms (RNEA, CRBA, Coriolis factorisation) on the same URDF, also after mass and length
//! scaling; and the closed forms satisfy the structural identities of Lagrangian dynamics.
//!
//! Run with `--nocapture` to see the largest deviations measured.

use armlab::analytic::closed_form;
use armlab::dynamics::{Dynamics, GenericDynamics};
use armlab::multibody::{JointKind, Model};
use common::{load_model, Rng};
use nalgebra::{DMatrix, DVector};
use std::sync::Arc;

mod common;

/// (q, q̇, q̈): revolute angles over a full turn and more, prismatic within the URDF limits.
fn random_state(rng: &mut Rng, model: &Model) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let q = model
        .joints
        .iter()
        .map(|j| match j.kind {
            JointKind::Revolute => rng.uniform(-4.0, 4.0),
            JointKind::Prismatic => rng.uniform(j.lower, j.upper),
        })
        .collect();
    let qd = (0..model.dof()).map(|_| rng.uniform(-3.0, 3.0)).collect();
    let qdd = (0..model.dof()).map(|_| rng.uniform(-10.0, 10.0)).collect();
    (q, qd, qdd)
}

const ROBOTS: [&str; 4] = ["planar2", "scara3", "rpr3", "pendulum1"];

/// Closed form and generic algorithms compute the same sums in different orders; entries are O(1)
/// (inertias 1e-4..4 kg m², torques up to ~100 N m), so rounding differences are ~1e-15 relative.
/// 1e-12 relative per entry with an absolute floor of 1e-12 leaves ~3 orders of magnitude margin.
const TOL: f64 = 1e-12;

/// Random states per robot (and per scaling).
const STATES: usize = 1000;

/// Largest error of `got` against `want`, in units of the tolerance scale max(|want|, 1).
fn scaled_error(got: &[f64], want: &[f64]) -> f64 {
    got.iter()
        .zip(want)
        .map(|(g, w)| (g - w).abs() / w.abs().max(1.0))
        .fold(0.0, f64::max)
}

/// Max errors per quantity: M, c, g, τ, C, forward dynamics.
#[derive(Default, Debug)]
struct MaxErrors {
    m: f64,
    c: f64,
    g: f64,
    tau: f64,
    cmat: f64,
    qdd: f64,
}

fn compare(
    closed: &mut dyn Dynamics,
    generic: &mut dyn Dynamics,
    model: &Model,
    rng: &mut Rng,
    label: &str,
) -> MaxErrors {
    let n = model.dof();
    assert_eq!(closed.dof(), n);
    assert_eq!(closed.friction(), generic.friction(), "{label}: friction");
    let (mut ma, mut mb) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    let (mut ca, mut cb) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    let (mut va, mut vb) = (DVector::zeros(n), DVector::zeros(n));
    let mut e = MaxErrors::default();
    let check = |what: &str, a: &[f64], b: &[f64], q: &[f64], qd: &[f64], slot: &mut f64| {
        let err = scaled_error(a, b);
        assert!(
            err <= TOL,
            "{label}: {what} differs by {err:e} (scaled) at q = {q:?}, qd = {qd:?}:\nclosed  {a:?}\ngeneric {b:?}"
        );
        *slot = slot.max(err);
    };
    for _ in 0..STATES {
        let (q, qd, qdd) = random_state(rng, model);
        closed.mass_matrix(&q, &mut ma);
        generic.mass_matrix(&q, &mut mb);
        check("M", ma.as_slice(), mb.as_slice(), &q, &qd, &mut e.m);
        closed.coriolis_vector(&q, &qd, &mut va);
        generic.coriolis_vector(&q, &qd, &mut vb);
        check("c", va.as_slice(), vb.as_slice(), &q, &qd, &mut e.c);
        closed.gravity(&q, &mut va);
        generic.gravity(&q, &mut vb);
        check("g", va.as_slice(), vb.as_slice(), &q, &qd, &mut e.g);
        closed.inverse_dynamics(&q, &qd, &qdd, &mut va);
        generic.inverse_dynamics(&q, &qd, &qdd, &mut vb);
        check("tau", va.as_slice(), vb.as_slice(), &q, &qd, &mut e.tau);
        closed.coriolis_matrix(&q, &qd, &mut ca);
        generic.coriolis_matrix(&q, &qd, &mut cb);
        check("C", ca.as_slice(), cb.as_slice(), &q, &qd, &mut e.cmat);
        // Forward dynamics inverts inverse dynamics: q̈ back from τ. M's condition number is below
        // ~1e3 on these robots, so the solve loses at most ~3 digits: 1e-9 is the tolerance here.
        let tau = vb.clone();
        assert!(closed.forward_dynamics(&q, &qd, tau.as_slice(), &mut va));
        let err = scaled_error(va.as_slice(), &qdd);
        assert!(
            err <= 1e-9,
            "{label}: forward dynamics q̈ {va:?} vs {qdd:?} ({err:e})"
        );
        e.qdd = e.qdd.max(err);
    }
    e
}

#[test]
fn closed_forms_equal_generic_algorithms() {
    let mut rng = Rng::new(0x9E37_79B9_7F4A_7C15);
    for name in ROBOTS {
        let model = load_model(name);
        let mut closed = closed_form(&model).unwrap();
        let mut generic = GenericDynamics::new(Arc::new(model.clone()));
        let e = compare(closed.as_mut(), &mut generic, &model, &mut rng, name);
        println!("{name}: max scaled errors {e:?}");
    }
}

#[test]
fn scaled_closed_forms_equal_generic_on_scaled_models() {
    let mut rng = Rng::new(0xD1B5_4A32_D192_ED03);
    let scales = [(1.1, 1.0), (1.0, 1.3), (1.3, 0.8), (0.8, 1.1), (1.1, 1.3)];
    for name in ROBOTS {
        let model = load_model(name);
        let closed = closed_form(&model).unwrap();
        let mut worst = MaxErrors::default();
        for (s, l) in scales {
            let scaled_model = model.scaled(s, l);
            let mut scaled_closed = closed.scaled(s, l).unwrap();
            let mut generic = GenericDynamics::new(Arc::new(scaled_model.clone()));
            let label = format!("{name} scaled ({s}, {l})");
            let e = compare(
                scaled_closed.as_mut(),
                &mut generic,
                &scaled_model,
                &mut rng,
                &label,
            );
            // The closed form read from the scaled model agrees with the scaled closed form.
            let mut from_scaled = closed_form(&scaled_model).unwrap();
            let e2 = compare(
                from_scaled.as_mut(),
                scaled_closed.as_mut(),
                &scaled_model,
                &mut rng,
                &label,
            );
            for (w, v) in [
                (&mut worst.m, e.m.max(e2.m)),
                (&mut worst.c, e.c.max(e2.c)),
                (&mut worst.g, e.g.max(e2.g)),
                (&mut worst.tau, e.tau.max(e2.tau)),
                (&mut worst.cmat, e.cmat.max(e2.cmat)),
                (&mut worst.qdd, e.qdd.max(e2.qdd)),
            ] {
                *w = w.max(v);
            }
        }
        println!("{name} scaled: max scaled errors {worst:?}");
    }
}

#[test]
fn bad_scales_are_errors() {
    let closed = closed_form(&load_model("scara3")).unwrap();
    for (s, l) in [
        (0.0, 1.0),
        (1.0, -1.0),
        (f64::NAN, 1.0),
        (1.0, f64::INFINITY),
    ] {
        let err = closed.scaled(s, l).err().expect("bad scale accepted");
        assert!(err.to_string().contains("must be finite and > 0"), "{err}");
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let mut rng = Rng::new(0x2545_F491_4F6C_DD1D);
    for name in ROBOTS {
        let model = load_model(name);
        let n = model.dof();
        let mut closed = closed_form(&model).unwrap();
        let mut m = DMatrix::zeros(n, n);
        let mut min_eig = f64::INFINITY;
        for _ in 0..STATES {
            let (q, _, _) = random_state(&mut rng, &model);
            closed.mass_matrix(&q, &mut m);
            // Symmetric by construction: exactly.
            assert_eq!(m, m.transpose(), "{name}: M not symmetric at {q:?}");
            let eig = m.clone().symmetric_eigenvalues().min();
            assert!(
                eig > 0.0,
                "{name}: M not positive definite at {q:?} (min eigenvalue {eig})"
            );
            min_eig = min_eig.min(eig);
        }
        println!("{name}: smallest eigenvalue of M seen {min_eig:e}");
    }
}

#[test]
fn mdot_minus_two_c_is_skew_symmetric() {
    // Ṁ = dM/dt along q̇ by central differences with step h in time: truncation error
    // h² |d³M/dt³| / 6 ≈ 1e-10 · 27 · O(1) ≈ 3e-9 for |q̇| ≤ 3, rounding eps |M| / h ≈ 1e-11.
    // Tolerance 1e-7 on entries of size O(1) separates these from any real error in C (which would
    // be of the size of C itself, ~0.1..10).
    let h = 1e-5;
    let mut rng = Rng::new(0xA076_1D64_78BD_642F);
    for name in ROBOTS {
        let model = load_model(name);
        let n = model.dof();
        let mut closed = closed_form(&model).unwrap();
        let (mut mp, mut mm, mut c) = (
            DMatrix::zeros(n, n),
            DMatrix::zeros(n, n),
            DMatrix::zeros(n, n),
        );
        let mut worst = 0.0f64;
        for _ in 0..STATES {
            let (q, qd, _) = random_state(&mut rng, &model);
            let shift = |sign: f64| -> Vec<f64> {
                q.iter().zip(&qd).map(|(a, b)| a + sign * h * b).collect()
            };
            closed.mass_matrix(&shift(1.0), &mut mp);
            closed.mass_matrix(&shift(-1.0), &mut mm);
            closed.coriolis_matrix(&q, &qd, &mut c);
            let mdot = (&mp - &mm) / (2.0 * h);
            let n_mat = &mdot - 2.0 * &c;
            let asym = (&n_mat + n_mat.transpose()).abs().max();
            assert!(
                asym < 1e-7,
                "{name}: Ṁ − 2C not skew at q = {q:?}, qd = {qd:?}: |N + Nᵀ| = {asym:e}"
            );
            worst = worst.max(asym);
            // C q̇ = c, and C's Christoffel form makes Ṁ = C + Cᵀ.
            let mut cv = DVector::zeros(n);
            closed.coriolis_vector(&q, &qd, &mut cv);
            let cq = &c * DVector::from_column_slice(&qd);
            assert!((cq - &cv).abs().max() < 1e-12 * cv.abs().max().max(1.0));
            assert!((&c + c.transpose() - &mdot).abs().max() < 1e-7);
        }
        println!("{name}: max |(Ṁ − 2C) + (Ṁ − 2C)ᵀ| = {worst:e}");
    }
}

#[test]
fn energy_balance_in_free_motion() {
    // With τ = 0 and no friction, E = ½ q̇ᵀ M q̇ + U is constant: dE/dt = q̇ᵀ (M q̈ + ½ Ṁ q̇ + g) = 0.
    // Checked as the residual of q̇ᵀ(½ Ṁ − C) q̇ with q̈ from forward dynamics and Ṁ by central
    // differences (same error budget as above, 1e-7 on O(1) powers).
    let h = 1e-5;
    let mut rng = Rng::new(0xE703_7ED1_A0B4_28DB);
    for name in ROBOTS {
        let model = load_model(name);
        let n = model.dof();
        let mut closed = closed_form(&model).unwrap();
        let (mut mp, mut mm, mut m) = (
            DMatrix::zeros(n, n),
            DMatrix::zeros(n, n),
            DMatrix::zeros(n, n),
        );
        let (mut qdd, mut g) = (DVector::zeros(n), DVector::zeros(n));
        for _ in 0..200 {
            let (q, qdv, _) = random_state(&mut rng, &model);
            // Friction off: its power is −F q̇² by design.
            let tau: Vec<f64> = closed
                .friction()
                .iter()
                .zip(&qdv)
                .map(|(f, v)| f * v)
                .collect();
            assert!(closed.forward_dynamics(&q, &qdv, &tau, &mut qdd));
            let shift = |sign: f64| -> Vec<f64> {
                q.iter().zip(&qdv).map(|(a, b)| a + sign * h * b).collect()
            };
            closed.mass_matrix(&shift(1.0), &mut mp);
            closed.mass_matrix(&shift(-1.0), &mut mm);
            closed.mass_matrix(&q, &mut m);
            closed.gravity(&q, &mut g);
            let qd = DVector::from_column_slice(&qdv);
            let mdot = (&mp - &mm) / (2.0 * h);
            let power = qd.dot(&(&m * &qdd + 0.5 * &mdot * &qd + &g));
            assert!(
                power.abs() < 1e-7,
                "{name}: dE/dt = {power:e} at q = {q:?}, qd = {qdv:?}"
            );
        }
    }
}
