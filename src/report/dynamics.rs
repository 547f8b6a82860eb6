//! Report section 2: dynamics. Closed form vs generic algorithms vs the engine, seed 001's
//! Lagrange vs Newton–Euler numbers and its own formulas, seed 002's reduced R-P arm
//! ([`super::seed002_rp`]), seed 000's free fall on both plants.

use super::document::{Basis, Cell, Document};
use super::plot::{Figure, Panel, Series};
use super::runs::{plant_name, Job};
use super::seed001_formulas::{Reading, ScaraParams, SCARA3};
use super::series::{self, DEG};
use super::{Context, Plan, SplitMix};
use crate::analytic::closed_form;
use crate::compare::divergence;
use crate::dynamics::energy::total_energy;
use crate::dynamics::{Dynamics, GenericDynamics};
use crate::record::Trace;
use crate::scene::PlantKind;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use std::f64::consts::FRAC_PI_2;

const FREE_FALL: &str = "planar2_free_fall";

/// The free fall always runs on both plants, and on rapier at a tenth of the step too, to show
/// the engine's order of convergence.
pub fn jobs(_plan: &Plan) -> Vec<Job> {
    vec![
        Job::new(FREE_FALL, PlantKind::Rapier),
        Job::new(FREE_FALL, PlantKind::Analytic),
        Job::new(FREE_FALL, PlantKind::Rapier).with("plant.dt=0.0001"),
        Job::new(FREE_FALL, PlantKind::Analytic).with("plant.dt=0.0001"),
    ]
}

/// Writes section 2 (dynamics) from its runs; a part whose runs failed is marked not produced.
pub fn write(ctx: &Context, doc: &mut Document) {
    doc.heading(2, "2. Dynamics");
    closed_form_vs_generic(ctx, doc);
    let part = lagrange_vs_newton_euler(ctx, doc);
    doc.produced("Seed 001 Lagrange against Newton–Euler", part);
    let part = super::seed002_rp::write(ctx, doc);
    doc.produced("Seed 002 R-P arm", part);
    free_fall(ctx, doc);
}

/// max over entries of |a − b| / max(|b|, 1): relative for large entries, absolute for small.
fn gap(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0, f64::max)
}

/// Worst gaps in (M, c, g, τ) between two models over `n` random states.
fn model_gaps(
    a: &mut dyn Dynamics,
    b: &mut dyn Dynamics,
    model: &crate::multibody::Model,
    n: usize,
) -> [f64; 4] {
    let dof = model.dof();
    let mut rng = SplitMix::new(7);
    let (mut ma, mut mb) = (DMatrix::zeros(dof, dof), DMatrix::zeros(dof, dof));
    let (mut va, mut vb) = (DVector::zeros(dof), DVector::zeros(dof));
    let mut worst = [0.0f64; 4];
    for _ in 0..n {
        let q = rng.configuration(model);
        let qd: Vec<f64> = (0..dof).map(|_| rng.uniform(-3.0, 3.0)).collect();
        let qdd: Vec<f64> = (0..dof).map(|_| rng.uniform(-5.0, 5.0)).collect();
        a.mass_matrix(&q, &mut ma);
        b.mass_matrix(&q, &mut mb);
        worst[0] = worst[0].max(gap(ma.as_slice(), mb.as_slice()));
        a.coriolis_vector(&q, &qd, &mut va);
        b.coriolis_vector(&q, &qd, &mut vb);
        worst[1] = worst[1].max(gap(va.as_slice(), vb.as_slice()));
        a.gravity(&q, &mut va);
        b.gravity(&q, &mut vb);
        worst[2] = worst[2].max(gap(va.as_slice(), vb.as_slice()));
        a.inverse_dynamics(&q, &qd, &qdd, &mut va);
        b.inverse_dynamics(&q, &qd, &qdd, &mut vb);
        worst[3] = worst[3].max(gap(va.as_slice(), vb.as_slice()));
    }
    worst
}

fn closed_form_vs_generic(ctx: &Context, doc: &mut Document) {
    doc.heading(3, "Closed form, generic algorithms and the engine");
    doc.source("seed 000 §4–5 (Lagrangian J, D, C, G), seed 001 (Lagrangian B, C, g), seed 002 (Euler–Lagrange model)");
    let n = ctx.plan.samples(1000);
    doc.paragraph(&format!("The hand-derived Lagrangian models of src/analytic against RNEA/CRBA on the same URDF, over {n} random states (q inside the limits, |q̇| < 3, |q̈| < 5): the largest |a − b| / max(|b|, 1) per entry, as written and with the masses × 1.3 and lengths × 0.9 (the internal-model errors the controllers are tested with). The engine's agreement is in the free-fall section below."));
    let mut rows = Vec::new();
    for name in ["planar2", "scara3", "rpr3", "pendulum1"] {
        let closed = ctx
            .plan
            .robot(name)
            .and_then(|model| Ok((closed_form(&model).map_err(|e| e.to_string())?, model)));
        let (closed, model) = match closed {
            Ok(c) => c,
            Err(e) => {
                doc.not_produced(&format!("{name} closed form against generic"), &e);
                continue;
            }
        };
        let generic = GenericDynamics::new(model.clone());
        let scaled = |ms, ls| -> Result<_, String> {
            let e = |e: crate::dynamics::DynamicsError| e.to_string();
            Ok((
                closed.scaled(ms, ls).map_err(e)?,
                generic.scaled(ms, ls).map_err(e)?,
            ))
        };
        for (scale, pair) in [
            (
                "as written",
                Ok((closed.boxed_clone(), generic.boxed_clone())),
            ),
            ("× 1.3 mass, × 0.9 length", scaled(1.3, 0.9)),
        ] {
            let (mut a, mut b) = match pair {
                Ok(p) => p,
                Err(e) => {
                    doc.not_produced(&format!("{name} ({scale}) closed form against generic"), &e);
                    continue;
                }
            };
            let w = model_gaps(&mut *a, &mut *b, &model, n);
            let mut row = vec![Cell::text(name), Cell::text(scale)];
            row.extend(w.iter().map(|v| Cell::Num(*v, 2)));
            rows.push(row);
            doc.check_at_most(
                &format!("{name} ({scale}): closed form = generic in M, c, g, τ"),
                Basis::Theory,
                w.iter().copied().fold(0.0, f64::max),
                "rel.",
                1e-12,
            );
        }
    }
    doc.table(&["robot", "model", "M", "c", "g", "τ"], &rows);
}

fn lagrange_vs_newton_euler(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(3, "Seed 001: Lagrange against Newton–Euler");
    doc.source("seed 001 assignment 4 (equivalence of the Lagrange and Newton–Euler models)");
    let model = ctx.plan.robot("scara3")?;
    let mut lagrange = closed_form(&model).map_err(|e| e.to_string())?;
    let mut ne = GenericDynamics::new(model.clone());
    // The seed's state, with armlab's quill pointing down (+0.05 where the seed writes −0.05).
    let q = [FRAC_PI_2, FRAC_PI_2, 0.05];
    let qd = [0.1, 0.1, 0.1];
    let mut m = DMatrix::zeros(3, 3);
    let (mut c, mut g) = (DVector::zeros(3), DVector::zeros(3));
    lagrange.mass_matrix(&q, &mut m);
    lagrange.coriolis_vector(&q, &qd, &mut c);
    lagrange.gravity(&q, &mut g);
    // Newton–Euler the seed's way: g = NE(q,0,0), c = NE(q,q̇,0) − g − F q̇, M e_i = NE(q,0,e_i) − g.
    let mut tau = DVector::zeros(3);
    ne.inverse_dynamics(&q, &[0.0; 3], &[0.0; 3], &mut tau);
    let g_ne = tau.clone();
    ne.inverse_dynamics(&q, &qd, &[0.0; 3], &mut tau);
    let friction = ne.friction().to_vec();
    let c_ne: Vec<f64> = (0..3)
        .map(|i| tau[i] - g_ne[i] - friction[i] * qd[i])
        .collect();
    let mut m_ne = DMatrix::zeros(3, 3);
    for j in 0..3 {
        let mut e = [0.0; 3];
        e[j] = 1.0;
        ne.inverse_dynamics(&q, &[0.0; 3], &e, &mut tau);
        for i in 0..3 {
            m_ne[(i, j)] = tau[i] - g_ne[i];
        }
    }
    let corrected = SCARA3.joint_space(&q, &qd, Reading::Corrected);
    let written = SCARA3.joint_space(&q, &qd, Reading::AsWritten);
    let why_b = "the seed counts each link's inertia twice (7/12 ℓ² for 1/3 ℓ²), and its link parameters are not given";
    let entry = |t: &(Matrix3<f64>, Vector3<f64>, Vector3<f64>), i: usize| match i {
        0..=3 => t.0[(i / 2, i % 2)],
        4 => t.0[(2, 2)],
        5 | 6 => t.1[i - 5],
        _ => t.2[2],
    };
    let rows: Vec<(&str, f64, f64, f64, f64, &str)> = vec![
        (
            "B11 (kg m²)",
            0.1095,
            0.1428,
            m[(0, 0)],
            m_ne[(0, 0)],
            why_b,
        ),
        (
            "B12 (kg m²)",
            0.05534,
            0.07966,
            m[(0, 1)],
            m_ne[(0, 1)],
            "as B11; the seed's NE matrix is not even symmetric",
        ),
        (
            "B21 (kg m²)",
            0.05534,
            0.06166,
            m[(1, 0)],
            m_ne[(1, 0)],
            "as B12",
        ),
        (
            "B22 (kg m²)",
            0.05534,
            0.06166,
            m[(1, 1)],
            m_ne[(1, 1)],
            why_b,
        ),
        (
            "B33 (kg)",
            0.1,
            0.1,
            m[(2, 2)],
            m_ne[(2, 2)],
            "agree: the quill's mass",
        ),
        (
            "c1 (N m)",
            -0.00054,
            -0.00072,
            c[0],
            c_ne[0],
            "link parameters differ (the seed's imply h = 0.018)",
        ),
        (
            "c2 (N m)",
            0.0,
            -0.00018,
            c[1],
            c_ne[1],
            "the seed's C lacks its second row (C21 = h q̇1); its NE has the wrong sign",
        ),
        (
            "g3 (N)",
            0.981,
            0.981,
            g[2],
            g_ne[2],
            "armlab's q3 points down (tool z = 0.75 − q3), so g3 = −m3 g",
        ),
    ];
    doc.paragraph("At the seed's state q = (π/2, π/2, 0.05), q̇ = (0.1, 0.1, 0.1): the seed's printed Lagrange and Newton–Euler values beside armlab's closed-form Lagrangian model and its RNEA used the seed's way (g = NE(q,0,0), c = NE(q,q̇,0) − g, M e_i = NE(q,0,e_i) − g), and the seed's own symbolic B, C q̇ and g typed in as plain functions (src/report/seed001_formulas.rs, no armlab model code) with armlab's scara3 shapes (ℓ1 = 0.5 m, ℓ2 = 0.4 m, R1 = 0.03 m, R2 = 0.025 m, L3 = 0.04 m, 1.0, 0.8, 0.1 kg): as written (7/12 ℓ², no C21, g3 = −g m3 in its coordinates) and corrected (1/3 ℓ², C21 = h q̇1, g3 = +m3 g), mapped to armlab's q3 (which points down: joint 3's rows change sign). So τ = B q̈ + C q̇ + g reads, for armlab, τ = (0.367377 q̈1 + 0.058818 q̈2 − 0.003, 0.058818 (q̈1 + q̈2) + 0.001, 0.1 q̈3 − 0.981) against the seed's (0.1095 q̈1 + 0.05534 q̈2 − 0.00054, 0.05534 (q̈1 + q̈2), 0.1 q̈3 + 0.981). docs/seed_errors_dynamics.md has the derivations.");
    let table: Vec<Vec<Cell>> = rows
        .iter()
        .enumerate()
        .map(|(i, (what, sl, sn, al, an, why))| {
            vec![
                Cell::text(*what),
                Cell::Num(*sl, 4),
                Cell::Num(*sn, 4),
                Cell::Num(*al, 6),
                Cell::Num(*an, 6),
                Cell::Num(entry(&written, i), 6),
                Cell::Num(entry(&corrected, i), 6),
                Cell::text(*why),
            ]
        })
        .collect();
    doc.table(
        &[
            "quantity",
            "seed Lagrange",
            "seed NE",
            "armlab Lagrange",
            "armlab NE",
            "seed's formula as written",
            "seed's formula corrected",
            "why they differ",
        ],
        &table,
    );
    let worst = rows.iter().map(|r| (r.3 - r.4).abs()).fold(0.0, f64::max);
    doc.check_at_most(
        "scara3 at seed 001's state: Lagrange = Newton–Euler (M, c, g)",
        Basis::Theory,
        worst,
        "abs.",
        1e-12,
    );
    doc.check_at_most(
        "scara3: g3 = −m3 g = −0.981 N",
        Basis::Seed,
        (g[2] + 0.981).abs(),
        "N",
        1e-12,
    );
    let printed = printed_entry_gap(&m, &c, &g);
    doc.check_at_most(
        "scara3 at seed 001's state: the entries that need no link parameters (B13, B23, B33, B12 − B22, g, c3) = the seed's printed values",
        Basis::Seed,
        printed,
        "abs.",
        PRINTED_TOLERANCE,
    );
    let n = ctx.plan.samples(200);
    let mut states = vec![(q, qd, [1.0, -1.0, 0.5])];
    let mut rng = SplitMix::new(41);
    while states.len() < n + 1 {
        let q = rng.configuration(&model);
        let qd: Vec<f64> = (0..3).map(|_| rng.uniform(-3.0, 3.0)).collect();
        let qdd: Vec<f64> = (0..3).map(|_| rng.uniform(-5.0, 5.0)).collect();
        states.push((
            [q[0], q[1], q[2]],
            [qd[0], qd[1], qd[2]],
            [qdd[0], qdd[1], qdd[2]],
        ));
    }
    let gaps = seed_formula_gaps(&mut *lagrange, &SCARA3, &states);
    doc.paragraph(&format!(
        "The seed's corrected formula against armlab's closed form at the seed's state (with q̈ = (1, −1, 0.5) for τ) and {n} random states: worst gaps {} (B), {} (C q̇), {} (g), {} (τ), as max |a − b| / max(|b|, 1) per entry.",
        super::document::format_number(gaps[0], 2),
        super::document::format_number(gaps[1], 2),
        super::document::format_number(gaps[2], 2),
        super::document::format_number(gaps[3], 2),
    ));
    doc.check_at_most(
        &format!("scara3, seed 001's B, C q̇, g and τ corrected (1/3 ℓ², C21 = h q̇1, the sign of g3) = armlab's closed form at seed 001's state and {n} random states"),
        Basis::Seed,
        gaps.iter().copied().fold(0.0, f64::max),
        "rel.",
        SEED_FORMULA_TOLERANCE,
    );
    Ok(())
}

/// The seed's printed entries that no link parameter changes: B13 = B23 = 0, B33 = m3 = 0.1 kg,
/// B12 = B22 (cos q2 = 0 at its state), g = (0, 0, ±0.981) N (armlab's q3 points down: −), c3 = 0.
const PRINTED_TOLERANCE: f64 = 5e-6;
/// The seed's corrected formula against armlab's closed form: rounding only.
const SEED_FORMULA_TOLERANCE: f64 = 1e-12;

/// The largest gap between armlab's (M, c, g) at seed 001's state and the seed's printed values
/// of the entries that need no link parameters (see [`PRINTED_TOLERANCE`]), N, kg or kg m².
fn printed_entry_gap(m: &DMatrix<f64>, c: &DVector<f64>, g: &DVector<f64>) -> f64 {
    // The seed's B_Lag: B13 = B23 = 0, B33 = 0.1, B12 = B22 = 0.05534; G_Lag = (0, 0, 0.981) in
    // its coordinates; C_Lag q̇ has c3 = 0.
    let (b12, b22) = (0.05534, 0.05534);
    let printed: [(f64, f64); 8] = [
        (m[(0, 2)], 0.0),
        (m[(1, 2)], 0.0),
        (m[(2, 2)], 0.1),
        (m[(0, 1)] - m[(1, 1)], b12 - b22),
        (g[0], 0.0),
        (g[1], 0.0),
        (-g[2], 0.981),
        (c[2], 0.0),
    ];
    printed
        .iter()
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// Worst gaps in (B, C q̇, g, τ) between `dynamics` and seed 001's corrected formula with
/// `params` over `states` (q, q̇, q̈), each max |a − b| / max(|b|, 1) per entry.
fn seed_formula_gaps(
    dynamics: &mut dyn Dynamics,
    params: &ScaraParams,
    states: &[([f64; 3], [f64; 3], [f64; 3])],
) -> [f64; 4] {
    let mut m = DMatrix::zeros(3, 3);
    let mut v = DVector::zeros(3);
    let mut worst = [0.0f64; 4];
    for (q, qd, qdd) in states {
        let (b, cq, g) = params.joint_space(q, qd, Reading::Corrected);
        let tau = b * Vector3::from(*qdd) + cq + g;
        dynamics.mass_matrix(q, &mut m);
        worst[0] = worst[0].max(gap(m.as_slice(), b.as_slice()));
        dynamics.coriolis_vector(q, qd, &mut v);
        worst[1] = worst[1].max(gap(v.as_slice(), cq.as_slice()));
        dynamics.gravity(q, &mut v);
        worst[2] = worst[2].max(gap(v.as_slice(), g.as_slice()));
        // scara3 has no friction, so τ is B q̈ + C q̇ + g alone.
        dynamics.inverse_dynamics(q, qd, qdd, &mut v);
        worst[3] = worst[3].max(gap(v.as_slice(), tau.as_slice()));
    }
    worst
}

fn energy_curve(model: &crate::multibody::Model, trace: &Trace) -> Vec<(f64, f64)> {
    series::curve(trace, |s| total_energy(model, &s.q, &s.qd))
}

fn free_fall(ctx: &Context, doc: &mut Document) {
    doc.heading(3, "Seed 000: free fall on both plants");
    doc.source("seed 000 §6 (state equations for a simulation, free fall against a commercial multibody code)");
    let rapier = ctx.runs.get(&Job::new(FREE_FALL, PlantKind::Rapier));
    let analytic = ctx.runs.get(&Job::new(FREE_FALL, PlantKind::Analytic));
    let fine = ctx
        .runs
        .get(&Job::new(FREE_FALL, PlantKind::Rapier).with("plant.dt=0.0001"));
    let fine_analytic = ctx
        .runs
        .get(&Job::new(FREE_FALL, PlantKind::Analytic).with("plant.dt=0.0001"));
    let (rapier, analytic, fine, fine_analytic) = match (rapier, analytic, fine, fine_analytic) {
        (Ok(r), Ok(a), Ok(f), Ok(fa)) => (r, a, f, fa),
        (r, a, f, fa) => {
            for e in [r.err(), a.err(), f.err(), fa.err()].into_iter().flatten() {
                doc.paragraph(&format!("Free-fall run failed: {e}"));
            }
            return;
        }
    };
    let model = &analytic.model;
    let d = divergence(&rapier.trace, &analytic.trace);
    let d_fine = divergence(&fine.trace, &fine_analytic.trace);
    let worst = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    let (e1, e01) = (worst(&d.max_abs), worst(&d_fine.max_abs));
    let energy = |t: &Trace| {
        let e = |s: &crate::record::Sample| total_energy(model, &s.q, &s.qd);
        match (t.samples.first(), t.samples.last()) {
            (Some(a), Some(b)) => e(b) - e(a),
            _ => f64::NAN,
        }
    };
    let drift = [
        energy(&analytic.trace),
        energy(&rapier.trace),
        energy(&fine.trace),
    ];
    doc.paragraph(&format!(
        "planar2 released from rest at q0 = ({}) with no torque. The analytic plant integrates the closed-form model with adaptive Dormand–Prince 5(4), landing on every sample instant; rapier steps its multibody with a fixed dt. The largest joint-angle gap between them is {} rad at dt = 1 ms and {} rad at dt = 0.1 ms (each against the analytic run sampled at the same dt): ratio {:.2}, first order in dt, as a semi-implicit integrator should be. Energy drift over the run: analytic {} J, rapier {} J (1 ms) and {} J (0.1 ms).",
        analytic.trace.samples.first().map(|s| s.q.iter().map(|v| format!("{:.1}°", v * DEG)).collect::<Vec<_>>().join(", ")).unwrap_or_default(),
        super::document::format_number(e1, 3),
        super::document::format_number(e01, 3),
        e1 / e01,
        super::document::format_number(drift[0], 2),
        super::document::format_number(drift[1], 3),
        super::document::format_number(drift[2], 3),
    ));
    doc.table(
        &[
            "plant",
            "dt (s)",
            "max |q − q_analytic| (rad)",
            "energy drift (J)",
        ],
        &[
            vec![
                Cell::text("analytic"),
                Cell::text("adaptive"),
                Cell::num(0.0),
                Cell::Num(drift[0], 2),
            ],
            vec![
                Cell::text("rapier"),
                Cell::num(0.001),
                Cell::Num(e1, 3),
                Cell::Num(drift[1], 3),
            ],
            vec![
                Cell::text("rapier"),
                Cell::num(0.0001),
                Cell::Num(e01, 3),
                Cell::Num(drift[2], 3),
            ],
        ],
    );
    doc.check_at_most(
        "free fall: analytic plant's energy drift",
        Basis::Theory,
        drift[0].abs(),
        "J",
        1e-8,
    );
    let reference = free_fall_reference(&analytic.trace, model);
    match &reference {
        Ok(r) => {
            doc.paragraph(&format!(
                "The seed compared its ode45 run with a commercial multibody code (RecurDyn). Here the third, independent trajectory is fixed-step Runge–Kutta 4 on the closed-form model at h = {} s (src/report/reference_ode.rs), whose own error, estimated by step doubling against h/2, is {} rad. The analytic plant stays within {} rad of it and rapier (1 ms) within {} rad.",
                super::document::format_number(r.h, 2),
                super::document::format_number(r.own_error, 2),
                super::document::format_number(r.analytic_gap, 3),
                super::document::format_number(worst(&divergence(&rapier.trace, &r.trace).max_abs), 3),
            ));
            // The analytic plant runs Dormand–Prince at rtol 1e-10 on angles of order 1 rad over
            // a 2 s fall; 1e-6 rad leaves room for the chaotic growth of the double pendulum
            // without hiding a wrong model (which would differ by whole degrees).
            doc.check_at_most(
                "free fall: analytic plant against the RK4 reference ODE",
                Basis::Theory,
                r.analytic_gap,
                "rad",
                1e-6,
            );
            doc.check_at_most(
                "free fall: RK4 reference's own error (step doubling)",
                Basis::Theory,
                r.own_error,
                "rad",
                1e-8,
            );
        }
        Err(e) => doc.not_produced("Free-fall reference ODE", e),
    }
    doc.check(
        "free fall: rapier converges to the analytic plant at first order (gap ratio for dt × 1/10)", Basis::OtherPlant,
        e1 / e01,
        "",
        "between 8 and 12",
        (8.0..=12.0).contains(&(e1 / e01)),
    );

    let mut angles = Panel::new("joint angles", "t (s)", "q (deg)");
    for (tr, tag) in [
        (&analytic.trace, "analytic"),
        (&rapier.trace, "rapier 1 ms"),
    ] {
        for i in 0..tr.dof() {
            let s = series::q(tr, i, DEG);
            angles.series.push(if tag == "analytic" {
                Series::line(format!("q{} {tag}", i + 1), s)
            } else {
                Series::dashed(format!("q{} {tag}", i + 1), s)
            });
        }
    }
    if let Ok(r) = &reference {
        // Every 50th sample as points, so the plants' curves stay visible under them.
        let every = (r.trace.samples.len() / 40).max(1);
        for i in 0..r.trace.dof() {
            let pts = series::q(&r.trace, i, DEG)
                .into_iter()
                .step_by(every)
                .collect();
            angles
                .series
                .push(Series::points(format!("q{} RK4 reference", i + 1), pts));
        }
    }
    let mut gap_panel = Panel::new("gaps between trajectories", "t (s)", "max_i |Δq_i| (rad)");
    gap_panel.log_y = true;
    if let Ok(r) = &reference {
        let dv = divergence(&analytic.trace, &r.trace);
        gap_panel
            .series
            .push(Series::line("analytic − RK4 reference", dv.series.clone()));
    }
    for (tr, reference, tag) in [
        (
            &rapier.trace,
            &analytic.trace,
            "rapier − analytic, dt = 1 ms",
        ),
        (
            &fine.trace,
            &fine_analytic.trace,
            "rapier − analytic, dt = 0.1 ms",
        ),
    ] {
        let dv = divergence(tr, reference);
        gap_panel.series.push(Series::line(tag, dv.series.clone()));
    }
    let mut energy_panel = Panel::new("total energy", "t (s)", "E (J)");
    for (tr, tag) in [
        (&analytic.trace, "analytic"),
        (&rapier.trace, "rapier 1 ms"),
        (&fine.trace, "rapier 0.1 ms"),
    ] {
        energy_panel
            .series
            .push(Series::line(tag, energy_curve(model, tr)));
    }
    doc.figure(
        Figure::new("dynamics_free_fall.png", vec![angles, gap_panel, energy_panel]),
        &format!(
            "Free fall of planar2 on the {} and {} plants with the RK4 reference ODE (points): joint angles, the gaps between the trajectories over time (log scale) and the total energy.",
            plant_name(PlantKind::Analytic),
            plant_name(PlantKind::Rapier)
        ),
    );
}

/// The RK4 reference beside the analytic run (see [`super::reference_ode`]).
struct FreeFallReference {
    trace: Trace,
    h: f64,
    own_error: f64,
    analytic_gap: f64,
}

/// Substeps of RK4 per 1 ms sample: h = 0.1 ms, where RK4's h⁴ error on this fall is ~1e-11 rad.
const RK4_SUBSTEPS: usize = 10;

fn free_fall_reference(
    analytic: &Trace,
    model: &crate::multibody::Model,
) -> Result<FreeFallReference, String> {
    let (Some(first), Some(second), Some(last)) = (
        analytic.samples.first(),
        analytic.samples.get(1),
        analytic.samples.last(),
    ) else {
        return Err("the analytic free-fall run has fewer than two samples".into());
    };
    let dt = second.t - first.t;
    let mut dynamics = closed_form(model).map_err(|e| e.to_string())?;
    let run = |sub: usize, d: &mut dyn Dynamics| {
        super::reference_ode::rk4_free_motion(d, &first.q, &first.qd, dt, sub, last.t - first.t)
    };
    let coarse = run(RK4_SUBSTEPS, &mut *dynamics)?;
    let fine = run(2 * RK4_SUBSTEPS, &mut *dynamics)?;
    // Step doubling: the error of the h run is about 16/15 of its gap to the h/2 run.
    let own_error = coarse
        .iter()
        .zip(&fine)
        .flat_map(|(a, b)| a.1.iter().zip(&b.1).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max)
        * 16.0
        / 15.0;
    let mut trace = analytic.clone();
    trace.plant = "RK4 reference".into();
    for (s, (t, q, qd)) in trace.samples.iter_mut().zip(&coarse) {
        s.t = first.t + t;
        s.q.clone_from(q);
        s.qd.clone_from(qd);
    }
    let analytic_gap = divergence(analytic, &trace)
        .max_abs
        .iter()
        .copied()
        .fold(0.0, f64::max);
    Ok(FreeFallReference {
        trace,
        h: dt / RK4_SUBSTEPS as f64,
        own_error,
        analytic_gap,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn states() -> Vec<([f64; 3], [f64; 3], [f64; 3])> {
        vec![
            ([FRAC_PI_2, FRAC_PI_2, 0.05], [0.1; 3], [1.0, -1.0, 0.5]),
            ([0.3, -1.1, 0.2], [1.0, -2.0, 0.5], [2.0, 1.0, -3.0]),
            ([-2.0, 0.4, 0.5], [-0.5, 0.7, -1.0], [-1.0, 4.0, 0.3]),
        ]
    }

    #[test]
    fn the_seed_formula_check_fails_on_a_wrong_mass_or_length() {
        let model = crate::testing::model("scara3");
        let mut exact = closed_form(&model).unwrap();
        let worst = |d: &mut dyn Dynamics, p: &ScaraParams| {
            seed_formula_gaps(d, p, &states())
                .iter()
                .copied()
                .fold(0.0, f64::max)
        };
        assert!(worst(&mut *exact, &SCARA3) <= SEED_FORMULA_TOLERANCE);
        let heavy_quill = ScaraParams { m3: 0.12, ..SCARA3 };
        assert!(worst(&mut *exact, &heavy_quill) > SEED_FORMULA_TOLERANCE);
        let mut short = exact.scaled(1.0, 0.9).unwrap();
        assert!(worst(&mut *short, &SCARA3) > SEED_FORMULA_TOLERANCE);
    }

    #[test]
    fn the_printed_entries_check_fails_on_a_wrong_quill_mass() {
        let model = crate::testing::model("scara3");
        let (q, qd) = ([FRAC_PI_2, FRAC_PI_2, 0.05], [0.1; 3]);
        let mcg = |d: &mut dyn Dynamics| {
            let (mut m, mut c, mut g) =
                (DMatrix::zeros(3, 3), DVector::zeros(3), DVector::zeros(3));
            d.mass_matrix(&q, &mut m);
            d.coriolis_vector(&q, &qd, &mut c);
            d.gravity(&q, &mut g);
            printed_entry_gap(&m, &c, &g)
        };
        assert!(mcg(&mut *closed_form(&model).unwrap()) <= PRINTED_TOLERANCE);
        let mut heavy = closed_form(&model).unwrap().scaled(1.1, 1.0).unwrap();
        assert!(mcg(&mut *heavy) > PRINTED_TOLERANCE);
    }
}
