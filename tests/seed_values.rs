//! armlab's closed forms against the formulas and numbers printed in the seeds, with the seeds'
//! errors corrected (each difference is explained in docs/seed_errors_dynamics.md).

use armlab::analytic::{closed_form, Lagrangian, Rpr3Params};
use armlab::dynamics::{Dynamics, GenericDynamics};
use common::{load_model, Rng};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::FRAC_PI_2;
use std::sync::Arc;

mod common;

const G: f64 = 9.81;

/// Evaluates M, c, g of a model (closed form).
fn mcg(
    model: &mut dyn Dynamics,
    q: &[f64],
    qd: &[f64],
) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let n = model.dof();
    let (mut m, mut c, mut g) = (DMatrix::zeros(n, n), DVector::zeros(n), DVector::zeros(n));
    model.mass_matrix(q, &mut m);
    model.coriolis_vector(q, qd, &mut c);
    model.gravity(q, &mut g);
    (m, c, g)
}

/// Entries are O(1..30); the formulas are the same sums in another order: 1e-13 absolute.
fn assert_close(got: &[f64], want: &[f64], what: &str) {
    for (a, b) in got.iter().zip(want) {
        assert!(
            (a - b).abs() < 1e-13,
            "{what}: armlab {got:?}, expected {want:?}"
        );
    }
}

#[test]
fn planar2_equals_seed_000_j_d_c_g() {
    // Seed 000 (m1 = m2 = 1 kg, L1 = L2 = 1 m, uniform rods), "Dynamic Equations (6)":
    //   J q̈ + D [θ̇1², θ̇2²] + C [θ̇1 θ̇2, θ̇2 θ̇1] + G = T.
    let (m1, m2, l1, l2) = (1.0, 1.0, 1.0, 1.0);
    let mut model = closed_form(&load_model("planar2")).unwrap();
    let mut rng = Rng::new(1);
    for _ in 0..1000 {
        let q = rng.vec(2, -4.0, 4.0);
        let qd = rng.vec(2, -3.0, 3.0);
        let (c2, s2) = (q[1].cos(), q[1].sin());
        let (c1, c12) = (q[0].cos(), (q[0] + q[1]).cos());
        let j11 = m1 * l1 * l1 / 3.0 + m2 * l1 * l1 + m2 * l2 * l2 / 3.0 + m2 * l1 * l2 * c2;
        let j12 = m2 * l2 * l2 / 3.0 + m2 * l1 * l2 * c2 / 2.0;
        let j22 = m2 * l2 * l2 / 3.0;
        let d12 = -m2 * l1 * l2 * s2 / 2.0;
        let d21 = m2 * l1 * l2 * s2 / 2.0;
        let (cc11, cc12) = (-m2 * l1 * l2 * s2 / 2.0, -m2 * l1 * l2 * s2 / 2.0);
        let coriolis = [
            d12 * qd[1] * qd[1] + cc11 * qd[0] * qd[1] + cc12 * qd[1] * qd[0],
            d21 * qd[0] * qd[0],
        ];
        let g1 = (m1 / 2.0 + m2) * G * l1 * c1 + m2 * G * l2 * c12 / 2.0;
        let g2 = m2 * G * l2 * c12 / 2.0;
        let (m, c, g) = mcg(model.as_mut(), &q, &qd);
        assert_close(
            m.as_slice(),
            &[j11, j12, j12, j22],
            "planar2 M vs seed 000 J",
        );
        assert_close(c.as_slice(), &coriolis, "planar2 c vs seed 000 D, C");
        assert_close(g.as_slice(), &[g1, g2], "planar2 g vs seed 000 G");
    }
}

/// Seed 001's Lagrangian B(q) (section 3.1) with the link lengths l1, l2, cylinder radii R1, R2 and
/// quill side L3, and the fraction `k` of l² that each link counts about its joint: the seed has
/// 7/12 (Steiner's shift and then the m Jᵀ J term again), the correct value is 1/3.
fn seed_001_b(q2: f64, k: f64) -> [[f64; 3]; 3] {
    let (m1, m2, m3) = (1.0, 0.8, 0.1);
    let (l1, l2, r1, r2, l3) = (0.5, 0.4, 0.03, 0.025, 0.04);
    let k1 = m1 * (k * l1 * l1 + r1 * r1 / 4.0)
        + m2 * (l1 * l1 + k * l2 * l2 + r2 * r2 / 4.0)
        + m3 * (l1 * l1 + l2 * l2 + l3 * l3 / 6.0);
    let k2 = m2 * (k * l2 * l2 + r2 * r2 / 4.0) + m3 * (l2 * l2 + l3 * l3 / 6.0);
    let k3 = k2;
    let c2 = q2.cos();
    let b11 = k1 + (m2 + 2.0 * m3) * l1 * l2 * c2;
    let b12 = k2 + (m2 / 2.0 + m3) * l1 * l2 * c2;
    [[b11, b12, 0.0], [b12, k3, 0.0], [0.0, 0.0, m3]]
}

#[test]
fn scara3_equals_seed_001_lagrangian_without_the_double_count() {
    let mut model = closed_form(&load_model("scara3")).unwrap();
    let mut rng = Rng::new(2);
    let (m1, m2, m3, l1, l2) = (1.0, 0.8, 0.1, 0.5, 0.4);
    for _ in 0..1000 {
        let q = vec![
            rng.uniform(-4.0, 4.0),
            rng.uniform(-4.0, 4.0),
            rng.uniform(0.0, 0.6),
        ];
        let qd = rng.vec(3, -3.0, 3.0);
        let (m, c, g) = mcg(model.as_mut(), &q, &qd);
        // With 1/3 l² per link the seed's B is armlab's M ...
        let b = seed_001_b(q[1], 1.0 / 3.0);
        let flat: Vec<f64> = (0..9).map(|k| b[k % 3][k / 3]).collect();
        assert_close(m.as_slice(), &flat, "scara3 M vs seed 001 B with 1/3 l²");
        // ... and the seed's 7/12 adds m l² / 4 per link.
        let seed = seed_001_b(q[1], 7.0 / 12.0);
        let extra = [
            m1 * l1 * l1 / 4.0 + m2 * l2 * l2 / 4.0,
            m2 * l2 * l2 / 4.0,
            m2 * l2 * l2 / 4.0,
        ];
        assert!((seed[0][0] - m[(0, 0)] - extra[0]).abs() < 1e-13);
        assert!((seed[0][1] - m[(0, 1)] - extra[1]).abs() < 1e-13);
        assert!((seed[1][1] - m[(1, 1)] - extra[2]).abs() < 1e-13);
        // Seed 001's C (section 4.1) has the right first row and an all-zero second row; the
        // Christoffel symbol c211 = −½ ∂b11/∂q2 gives c2 = h q̇1², h = ½ l1 l2 (m2 + 2 m3) sin q2.
        let h = 0.5 * l1 * l2 * (m2 + 2.0 * m3) * q[1].sin();
        let seed_c1 = -h * qd[1] * qd[0] - h * (qd[0] + qd[1]) * qd[1];
        assert_close(c.as_slice(), &[seed_c1, h * qd[0] * qd[0], 0.0], "scara3 c");
        // g3 = −m3 g: q3 points down in armlab (U = m3 g (const − q3)).
        assert_close(g.as_slice(), &[0.0, 0.0, -0.981], "scara3 g");
    }
}

#[test]
fn scara3_at_seed_001_comparison_state() {
    // Seed 001, assignment 4: q = (π/2, π/2, −0.05), q̇ = (0.1, 0.1, 0.1). M and c do not depend on
    // q3; 0.05 keeps it inside armlab's limits. The seed printed (with unprinted parameters)
    //   B_Lag = [[0.1095, 0.05534, 0], [0.05534, 0.05534, 0], [0, 0, 0.1]], C_Lag q̇ = (−0.00054, 0, 0),
    //   B_RNE = [[0.1428, 0.07966, 0], [0.06166, 0.06166, 0], [0, 0, 0.1]], C_RNE q̇ = (−0.00072, −0.00018, 0),
    //   G = (0, 0, 0.981).
    // armlab's values with its scara3 parameters (cos q2 = 6e-17 is kept, hence the 1e-15 tolerance):
    //   M11 = I1 + m1 c1² + I2 + I3 + m2 (l1² + c2²) + m3 (l1² + l2²) = 0.3673766666666667
    //   M12 = M22 = I2 + I3 + m2 c2² + m3 l2² = 0.05881833333333333,  M33 = m3 = 0.1
    //   c = (−h (2 q̇1 q̇2 + q̇2²), h q̇1², 0) with h = l1 (m2 c2 + m3 l2) = 0.1: (−0.003, 0.001, 0)
    //   g = (0, 0, −0.981)
    // so τ = (0.36738 q̈1 + 0.058818 q̈2 − 0.003, 0.058818 (q̈1 + q̈2) + 0.001, 0.1 q̈3 − 0.981).
    let mut model = closed_form(&load_model("scara3")).unwrap();
    let q = [FRAC_PI_2, FRAC_PI_2, 0.05];
    let qd = [0.1, 0.1, 0.1];
    let (m, c, g) = mcg(model.as_mut(), &q, &qd);
    let want_m = [
        0.3673766666666667,
        0.05881833333333333,
        0.0,
        0.05881833333333333,
        0.05881833333333333,
        0.0,
        0.0,
        0.0,
        0.1,
    ];
    for (a, b) in m.as_slice().iter().zip(want_m) {
        assert!((a - b).abs() < 1e-15, "M = {m}");
    }
    for (a, b) in c.iter().zip([-0.003, 0.001, 0.0]) {
        assert!((a - b).abs() < 1e-15, "c = {c}");
    }
    // 0.1 · 9.81 rounds to 0.9810000000000001: one ulp.
    assert!(
        g[0] == 0.0 && g[1] == 0.0 && (g[2] + 0.981).abs() < 1e-15,
        "g = {g}"
    );
    // Newton–Euler (the generic RNEA on the same URDF) gives the same numbers, as the seed's
    // assignment 4 intended: g = NE(q, 0, 0), c = NE(q, q̇, 0) − g, M e_i = NE(q, 0, e_i) − g. Its
    // M is symmetric, unlike the seed's B_RNE.
    let mut ne = GenericDynamics::new(Arc::new(load_model("scara3")));
    let ne_at = |ne: &mut GenericDynamics, qd: &[f64], qdd: &[f64]| {
        let mut tau = DVector::zeros(3);
        ne.inverse_dynamics(&q, qd, qdd, &mut tau);
        tau
    };
    let ne_g = ne_at(&mut ne, &[0.0; 3], &[0.0; 3]);
    let ne_c = ne_at(&mut ne, &qd, &[0.0; 3]) - &ne_g;
    let mut ne_m = DMatrix::zeros(3, 3);
    for i in 0..3 {
        let mut e = [0.0; 3];
        e[i] = 1.0;
        ne_m.set_column(i, &(ne_at(&mut ne, &[0.0; 3], &e) - &ne_g));
    }
    // Differences of O(1) torques: a few ulps of 1.
    assert!((&ne_m - &m).abs().max() < 1e-14, "NE M = {ne_m}");
    assert!((&ne_c - &c).abs().max() < 1e-14, "NE c = {ne_c}");
    assert!((&ne_g - &g).abs().max() < 1e-14, "NE g = {ne_g}");
    // The seed's own formula with these parameters gives B11 = 0.46188, B12 = B22 = 0.090818.
    let seed = seed_001_b(q[1], 7.0 / 12.0);
    assert!((seed[0][0] - 0.4618766666666667).abs() < 1e-15);
    assert!((seed[1][1] - 0.09081833333333333).abs() < 1e-15);
}

#[test]
fn pendulum1_is_seed_001_assignment_8() {
    let mut model = closed_form(&load_model("pendulum1")).unwrap();
    assert_eq!(model.friction(), &[0.1]);
    let mut rng = Rng::new(3);
    for _ in 0..1000 {
        let q = [rng.uniform(-4.0, 4.0)];
        let qd = [rng.uniform(-3.0, 3.0)];
        let (m, c, g) = mcg(model.as_mut(), &q, &qd);
        // I = 0.21 + 1 · 0.3² and G = 1 · 9.81 · 0.3 up to one rounding each.
        assert!((m[(0, 0)] - 0.3).abs() < 1e-15);
        assert_eq!(c[0], 0.0);
        assert!((g[0] - 2.943 * q[0].sin()).abs() < 1e-15);
        let mut tau = DVector::zeros(1);
        model.inverse_dynamics(&q, &qd, &[2.0], &mut tau);
        assert!((tau[0] - (0.3 * 2.0 + 0.1 * qd[0] + 2.943 * q[0].sin())).abs() < 1e-14);
    }
}

#[test]
fn rpr3_reduces_to_seed_002s_corrected_r_p_arm() {
    // Seed 002 section II.4: link 3 removed, link 2 a point mass at l* = L2 + d2, I1z the column's
    // inertia. Correct (docs/seed_errors_dynamics.md): M = diag(I1z + m2 l*², m2), c = (2 m2 l* l̇* θ̇1, −m2 l* θ̇1²);
    // the seed printed M = [[I1z, m2], [m2 l*², 0]].
    let full = Rpr3Params::from_model(&load_model("rpr3")).unwrap();
    let reduced = Rpr3Params {
        m3: 0.0,
        c2: 0.0,
        i2: 0.0,
        c3: 0.0,
        j3: [0.0; 3],
        ..full.clone()
    };
    let i1z = full.i1 + full.m1 * (full.x1 * full.x1 + full.y1 * full.y1);
    let mut rng = Rng::new(4);
    for _ in 0..1000 {
        let q = [
            rng.uniform(-4.0, 4.0),
            rng.uniform(0.0, 0.6),
            rng.uniform(-4.0, 4.0),
        ];
        let qd = [
            rng.uniform(-3.0, 3.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-3.0, 3.0),
        ];
        let ls = full.l2 + q[1];
        let m = reduced.mass(&q);
        assert!((m[0][0] - (i1z + full.m2 * ls * ls)).abs() < 1e-14);
        assert_eq!((m[0][1], m[1][0], m[1][1]), (0.0, 0.0, full.m2));
        let c = reduced.bias(&q, &qd);
        assert!((c[0] - 2.0 * full.m2 * ls * qd[1] * qd[0]).abs() < 1e-13);
        assert!((c[1] + full.m2 * ls * qd[0] * qd[0]).abs() < 1e-13);
        assert_eq!(reduced.gravity(&q), [0.0; 3]);
    }
}

#[test]
fn rpr3_inertia_seen_by_joint_1_at_home() {
    // Seed 002 section II.5 locks joints 2 and 3, sets I1z = 0 and gets J = m2 l2² = 0.045 kg m².
    // armlab's full model at q = 0 (link 3 up, d2 = 0): column izz + bar iyy + m2 (L2 − 0.15)²
    // + m3 L2² + link 3's ixx = 41069/1200000 = 0.034224166... kg m²; the joints 2-3 block is
    // [[m2 + m3, −m3 c3], [−m3 c3, izz3 + m3 c3²]] = [[0.7, −0.02], [−0.02, 101/37500]].
    let mut model = closed_form(&load_model("rpr3")).unwrap();
    let (m, _, g) = mcg(model.as_mut(), &[0.0; 3], &[0.0; 3]);
    let want = [
        41069.0 / 1200000.0,
        0.0,
        0.0,
        0.0,
        0.7,
        -0.02,
        0.0,
        -0.02,
        101.0 / 37500.0,
    ];
    for (a, b) in m.as_slice().iter().zip(want) {
        // Sums of a handful of O(0.01..1) products: a few ulps.
        assert!((a - b).abs() < 1e-15, "M = {m}");
    }
    assert_eq!(g.as_slice(), &[0.0, 0.0, 0.0]);
}
