//! Report section: the variants of seed 001 the main sections leave out. Assignment 5's
//! operational-space model at assignment 4's state, assignment 7's second gain set against ideal
//! double integrators, assignment 8's square-wave q̈_d, assignment 9 without g, with a wrong g and
//! with a sinusoidal reference, assignment 10's torques, assignment 13's compliant frame x_c
//! against x_d, assignment 15's P-only force law and its x/y positions.

use super::document::{format_number, Basis, Cell, Document};
use super::interaction::{ANALYTIC_FORCE_TOLERANCE, RAPIER_FORCE_TOLERANCE, TAIL};
use super::joint_control::torque_panel;
use super::plot::{Figure, Panel, Series};
use super::runs::{plant_name, Job};
use super::seed001_formulas::{Reading, ScaraParams, SCARA3};
use super::series;
use super::theory::contact_equilibrium;
use super::{Context, Plan};
use crate::analytic::closed_form;
use crate::config::PerAxis;
use crate::dynamics::opspace::OperationalSpace;
use crate::lti::{Poly, TransferFunction};
use crate::multibody::Model;
use crate::record::Trace;
use crate::scene::PlantKind;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::FRAC_PI_2;
use std::sync::Arc;

const OS_PD: &str = "scara3_os_pd";
const OS_PD_SINE: &str = "scara3_os_pd_sine";
const OS_ID: &str = "scara3_os_inverse_dynamics";
const ADMITTANCE: &str = "scara3_admittance";
const PARALLEL: &str = "scara3_parallel";
const JOINT_ID: &str = "scara3_inverse_dynamics";
/// §8.1.1's second gain set.
const ID_KP: [f64; 3] = [80.0, 1000.0, 1000.0];
const ID_KD: [f64; 3] = [100.0, 20.0, 100.0];
/// A start off the trajectory, so the error has something to decay from (the scene starts on it).
const ID_Q0: [f64; 3] = [0.1, 0.1, 0.02];

fn os_pd_variant(plant: PlantKind, wrong: bool) -> Job {
    if wrong {
        Job::new(OS_PD, plant).with("controller.model.mass_scale=1.5")
    } else {
        Job::new(OS_PD, plant).with("controller.gravity=none")
    }
}

fn parallel_p(plant: PlantKind) -> Job {
    Job::new(PARALLEL, plant).with("controller.ki_f=0")
}

fn second_gain_set(plant: PlantKind) -> Job {
    let list = |v: &[f64; 3]| format!("[{}, {}, {}]", v[0], v[1], v[2]);
    Job::new(JOINT_ID, plant)
        .with(&format!("controller.kp={}", list(&ID_KP)))
        .with(&format!("controller.kd={}", list(&ID_KD)))
        .with(&format!("robot.q0={}", list(&ID_Q0)))
}

/// The runs the section needs, on the plants each scene runs on: the `os_pd` gravity variants,
/// parallel control without the force integral, and the joint-space second gain set.
pub fn jobs(plan: &Plan) -> Vec<Job> {
    let mut jobs = Vec::new();
    for plant in plan.plants_for(OS_PD) {
        jobs.push(os_pd_variant(plant, false));
        jobs.push(os_pd_variant(plant, true));
    }
    for plant in plan.plants_for(PARALLEL) {
        jobs.push(parallel_p(plant));
    }
    for plant in plan.plants_for(JOINT_ID) {
        jobs.push(second_gain_set(plant));
    }
    jobs
}

/// Writes section 5 (seed 001's variants) from its runs; a part whose runs failed is marked not
/// produced.
pub fn write(ctx: &Context, doc: &mut Document) {
    doc.heading(2, "5. Seed 001: the variants");
    doc.paragraph("The cases of seed 001 that sections 2–4 do not show, in the seed's order.");
    let part = operational_space_model(ctx, doc);
    doc.produced("Seed 001 assignment 5", part);
    let part = double_integrators(ctx, doc);
    doc.produced("Seed 001 assignment 7 second gain set", part);
    square_wave(doc);
    let part = os_pd_variants(ctx, doc);
    doc.produced("Seed 001 assignment 9 variants", part);
    let part = os_id_torques(ctx, doc);
    doc.produced("Seed 001 assignment 10 torques", part);
    let part = admittance_frame(ctx, doc);
    doc.produced("Seed 001 assignment 13 compliant frame", part);
    let part = parallel_variants(ctx, doc);
    doc.produced("Seed 001 assignment 15 variants", part);
}

fn matrix_text(m: &DMatrix<f64>) -> String {
    (0..m.nrows())
        .map(|i| {
            format!(
                "[{}]",
                (0..m.ncols())
                    .map(|j| format_number(m[(i, j)], 5))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn vector_text(v: &DVector<f64>) -> String {
    format!(
        "({})",
        v.iter()
            .map(|x| format_number(*x, 5))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// Assignment 4's state in armlab's coordinates (the quill points down: +0.05 where the seed
/// writes −0.05).
const ASSIGNMENT4_Q: [f64; 3] = [FRAC_PI_2, FRAC_PI_2, 0.05];
/// Assignment 4's joint velocities.
const ASSIGNMENT4_QD: [f64; 3] = [0.1, 0.1, 0.1];
/// How far src/dynamics/opspace.rs may be from the seed's corrected closed form, relative: both
/// are a few solves of 3 × 3 systems whose condition stays below 10 on these states.
const OPSPACE_TOLERANCE: f64 = 1e-12;

/// Assignment 4's state, then `n` random ones with |sin q2| ≥ 0.3 (away from the straight and
/// folded elbow, where J_A is singular), |q̇| < 3.
fn opspace_states(n: usize) -> Vec<([f64; 3], [f64; 3])> {
    let mut rng = super::SplitMix::new(51);
    let mut states = vec![(ASSIGNMENT4_Q, ASSIGNMENT4_QD)];
    while states.len() < n + 1 {
        let q = [
            rng.uniform(-3.0, 3.0),
            rng.uniform(-3.0, 3.0),
            rng.uniform(0.0, 0.6),
        ];
        let qd = [
            rng.uniform(-3.0, 3.0),
            rng.uniform(-3.0, 3.0),
            rng.uniform(-3.0, 3.0),
        ];
        if q[1].sin().abs() >= 0.3 {
            states.push((q, qd));
        }
    }
    states
}

/// max |a − b| / max |b|.
fn relative_gap(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let worst = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    worst / scale.max(f64::MIN_POSITIVE)
}

/// The worst relative gaps in (B_A, C_A ẋ, g_A) over `states` between src/dynamics/opspace.rs
/// on `model` (with its closed-form M, c, g) and seed 001's corrected closed form with `params`.
fn opspace_gaps(
    model: &Arc<Model>,
    params: &ScaraParams,
    states: &[([f64; 3], [f64; 3])],
) -> Result<[f64; 3], String> {
    let mut dynamics = closed_form(model).map_err(|e| e.to_string())?;
    let mut os = OperationalSpace::new(model.clone()).map_err(|e| e.to_string())?;
    let mut worst = [0.0f64; 3];
    for (q, qd) in states {
        let terms = os
            .compute(&mut *dynamics, q, qd)
            .map_err(|e| e.to_string())?;
        let (b_a, mu, g_a) = params
            .operational_space(q, qd, Reading::Corrected)
            .ok_or("the seed's J_A is singular at a sample state")?;
        for (w, gap) in worst.iter_mut().zip([
            relative_gap(terms.lambda.as_slice(), b_a.as_slice()),
            relative_gap(terms.mu.as_slice(), mu.as_slice()),
            relative_gap(terms.p.as_slice(), g_a.as_slice()),
        ]) {
            *w = w.max(gap);
        }
    }
    Ok(worst)
}

fn operational_space_model(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(3, "Seed 001 assignment 5: B_A, C_A ẋ and g_A of scara3");
    doc.source("seed 001 assignment 5 (operational-space dynamic model)");
    let model = ctx.plan.robot("scara3")?;
    let mut dynamics = closed_form(&model).map_err(|e| e.to_string())?;
    let mut os = OperationalSpace::new(model.clone()).map_err(|e| e.to_string())?;
    let (q, qd) = (ASSIGNMENT4_Q, ASSIGNMENT4_QD);
    let terms = os
        .compute(&mut *dynamics, &q, &qd)
        .map_err(|e| e.to_string())?;
    let seed = |reading| {
        SCARA3
            .operational_space(&q, &qd, reading)
            .ok_or("the seed's J_A is singular at assignment 4's state")
    };
    let (corrected, written) = (seed(Reading::Corrected)?, seed(Reading::AsWritten)?);
    doc.paragraph("The seed derives B_A = J_A⁻ᵀ B J_A⁻¹, C_A ẋ = J_A⁻ᵀ C q̇ − B_A J̇_A q̇ and g_A = J_A⁻ᵀ g but prints no values (\"too big to be displayed\"). Here the seed's own symbolic B, C, g and J_A (§3.1, §4.1, §2.5, its position rows; J̇_A q̇ differentiated from it) are typed in as plain functions of q, q̇ and the link parameters (src/report/seed001_formulas.rs, which calls none of armlab's model code), with armlab's scara3 shapes (ℓ1 = 0.5 m, ℓ2 = 0.4 m, R1 = 0.03 m, R2 = 0.025 m, L3 = 0.04 m, 1.0, 0.8, 0.1 kg), and compared with src/dynamics/opspace.rs, which forms Λ = (J M⁻¹ Jᵀ)⁻¹ from armlab's closed-form M, c, g. \"Corrected\" fixes the seed's three slips (docs/seed_errors_dynamics.md): 1/3 ℓ² for its 7/12 ℓ², the missing second row of C (C21 = h q̇1) and the sign of g3 (+m3 g in the seed's coordinates, where q3 points up, as its printed G = +0.981 N has it). At assignment 4's state q = (π/2, π/2, 0.05), q̇ = (0.1, 0.1, 0.1) (armlab's quill points down: the seed's q3 = −0.05; B_A, C_A ẋ and g_A are in world axes, the same in both coordinates):");
    let mu_seed = |m: &nalgebra::Vector3<f64>| DVector::from_column_slice(m.as_slice());
    let mat = |m: &nalgebra::Matrix3<f64>| DMatrix::from_column_slice(3, 3, m.as_slice());
    let gaps = [
        relative_gap(terms.lambda.as_slice(), corrected.0.as_slice()),
        relative_gap(terms.mu.as_slice(), corrected.1.as_slice()),
        relative_gap(terms.p.as_slice(), corrected.2.as_slice()),
    ];
    let written_gaps = [
        relative_gap(written.0.as_slice(), terms.lambda.as_slice()),
        relative_gap(written.1.as_slice(), terms.mu.as_slice()),
        relative_gap(written.2.as_slice(), terms.p.as_slice()),
    ];
    let rows = vec![
        vec![
            Cell::text("B_A (kg)"),
            Cell::Text(matrix_text(&terms.lambda)),
            Cell::Text(matrix_text(&mat(&corrected.0))),
            Cell::Num(gaps[0], 2),
            Cell::Text(matrix_text(&mat(&written.0))),
            Cell::Num(written_gaps[0], 3),
        ],
        vec![
            Cell::text("C_A ẋ (N)"),
            Cell::Text(vector_text(&terms.mu)),
            Cell::Text(vector_text(&mu_seed(&corrected.1))),
            Cell::Num(gaps[1], 2),
            Cell::Text(vector_text(&mu_seed(&written.1))),
            Cell::Num(written_gaps[1], 3),
        ],
        vec![
            Cell::text("g_A (N)"),
            Cell::Text(vector_text(&terms.p)),
            Cell::Text(vector_text(&mu_seed(&corrected.2))),
            Cell::Num(gaps[2], 2),
            Cell::Text(vector_text(&mu_seed(&written.2))),
            Cell::Num(written_gaps[2], 3),
        ],
    ];
    doc.table(
        &[
            "term",
            "armlab (x, y, z)",
            "seed's closed form, corrected",
            "relative gap",
            "seed's closed form as written",
            "its relative gap",
        ],
        &rows,
    );
    for (name, gap) in ["B_A", "C_A ẋ", "g_A"].iter().zip(gaps) {
        doc.check_at_most(
            &format!(
                "scara3 operational-space model at assignment 4's state: {name} of src/dynamics/opspace.rs = the seed's closed form (corrected)"
            ),
            Basis::Seed,
            gap,
            "rel.",
            OPSPACE_TOLERANCE,
        );
    }
    let n = ctx.plan.samples(200);
    let worst = opspace_gaps(&model, &SCARA3, &opspace_states(n))?;
    doc.paragraph(&format!(
        "Over assignment 4's state and {n} random ones (|sin q2| ≥ 0.3, |q̇| < 3) the worst relative gaps are {} (B_A), {} (C_A ẋ) and {} (g_A). The seed's formulas as written are off by the relative amounts in the last column: the double-counted inertia in B_A, and in g_A the sign of g3 (the quill's weight would point up).",
        format_number(worst[0], 2),
        format_number(worst[1], 2),
        format_number(worst[2], 2),
    ));
    doc.check_at_most(
        &format!(
            "scara3 operational-space model, B_A, C_A ẋ, g_A of src/dynamics/opspace.rs = the seed's closed form (corrected) at {} random states",
            n
        ),
        Basis::Seed,
        worst.iter().copied().fold(0.0, f64::max),
        "rel.",
        OPSPACE_TOLERANCE,
    );
    Ok(())
}

/// e(t) of ë + K_d ė + K_p e = 0 from e(0) = e0, ė(0) = 0: e0 (1 − step of K_p/(s² + K_d s + K_p)).
fn double_integrator_error(kp: f64, kd: f64, e0: f64, t: f64) -> Result<f64, String> {
    let tf = TransferFunction::new(Poly::constant(kp), Poly::new(&[kp, kd, 1.0]))
        .map_err(|e| e.to_string())?;
    Ok(e0 * (1.0 - tf.step(t).map_err(|e| e.to_string())?))
}

fn double_integrators(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(
        3,
        "Seed 001 assignment 7, §8.1.1: the second gain set against ideal double integrators",
    );
    doc.source("seed 001 assignment 7 §8.1.1 (nominal inverse dynamics behaves as a set of stabilised double integrators)");
    doc.paragraph(&format!(
        "scenes/scara3_inverse_dynamics.toml with the seed's K_D = ({}, {}, {}), K_P = ({}, {}, {}) and a start off the trajectory, q0 = ({}, {}, {}) (the scene starts on it, where the prediction is e ≡ 0 and nothing is seen). With the exact model each joint's error obeys ë + K_D ė + K_P e = 0, a stabilised double integrator, whatever the trajectory: from e(0) = −q0, ė(0) = 0 (the cubic starts at rest) it is e(t) = e(0) (1 − y(t)) with y the unit step response of K_P/(s² + K_D s + K_P). The controller samples at 1 ms and holds its torque, so the run lags the continuous law by about half a step, and rapier's first-order integrator adds an error of the same order (section 2's free fall): the check allows two steps' change of the predicted error, 2 dt · max |ė|.",
        ID_KD[0], ID_KD[1], ID_KD[2], ID_KP[0], ID_KP[1], ID_KP[2], ID_Q0[0], ID_Q0[1], ID_Q0[2]
    ));
    let mut panels = Vec::new();
    let mut rows = Vec::new();
    for plant in ctx.plan.plants_for(JOINT_ID) {
        let o = ctx.runs.get(&second_gain_set(plant))?;
        let tr = &o.trace;
        let dt = tr
            .samples
            .get(1)
            .map(|s| s.t - tr.samples[0].t)
            .ok_or("the run has fewer than two samples")?;
        let mut p = Panel::new(
            format!("second gain set ({})", plant_name(plant)),
            "t (s)",
            "e (rad, m)",
        );
        for j in 0..3 {
            let e0 = tr.samples[0].q_ref[j] - tr.samples[0].q[j];
            let pred: Vec<(f64, f64)> = tr
                .samples
                .iter()
                .map(|s| double_integrator_error(ID_KP[j], ID_KD[j], e0, s.t).map(|e| (s.t, e)))
                .collect::<Result<_, _>>()?;
            let gap = tr
                .samples
                .iter()
                .zip(&pred)
                .map(|(s, (_, e))| ((s.q_ref[j] - s.q[j]) - e).abs())
                .fold(0.0, f64::max);
            let max_rate = pred
                .windows(2)
                .map(|w| (w[1].1 - w[0].1).abs() / dt)
                .fold(0.0, f64::max);
            let bound = 2.0 * dt * max_rate;
            rows.push(vec![
                Cell::text(plant_name(plant)),
                Cell::Text(format!("e{}", j + 1)),
                Cell::Num(e0, 3),
                Cell::Num(gap, 3),
                Cell::Num(bound, 3),
            ]);
            doc.check(
                &format!(
                    "scara3 inverse dynamics, second gain set, e{} on {}: against the double integrator",
                    j + 1,
                    plant_name(plant)
                ), Basis::Theory,
                gap,
                "rad or m",
                &format!("≤ 2 dt · max |ė| = {}", format_number(bound, 2)),
                gap <= bound,
            );
            p.series.push(Series::line(
                format!("e{}", j + 1),
                series::error(tr, j, 1.0),
            ));
            p.series.push(Series::dashed(
                format!("e{} double integrator", j + 1),
                pred,
            ));
        }
        panels.push(p.hline("0", 0.0));
    }
    doc.table(
        &[
            "plant",
            "error",
            "e(0)",
            "max |e − e_double integrator|",
            "bound",
        ],
        &rows,
    );
    doc.figure(
        Figure::new("joint_seed001_double_integrators.png", panels),
        "scara3 under inverse dynamics control with K_D = (100, 20, 100), K_P = (80, 1000, 1000) from an off-trajectory start: each joint's error (solid) on the double integrator's (dashed).",
    );
    Ok(())
}

fn square_wave(doc: &mut Document) {
    doc.heading(3, "Seed 001 assignment 8: the square-wave q̈_d");
    doc.paragraph("The seed writes q_d(t) = A sin(ω t) with q̈_d(t) = square_wave(±A). That is not the second derivative of q_d, which is −A ω² sin(ω t): a square wave has the right sign only, and the right size only when ω = 1. Slotine–Li feeds q̈_r = q̈_d + Λ ė forward through the regressor, so a wrong q̈_d is a disturbance the adaptation would try to absorb into Î. No scene reference gives that pair: scenes/pendulum1_slotine_li.toml's `sine` reference gives the exact q̈_d = −A ω² sin(ω t) (A = 1 rad, ω = 2 rad/s, which the seed does not state), and section 3's assignment 8 shows that run beside the law driven directly with the seed's square wave (\"The seed's excitation: a square-wave q̈_d\").");
}

fn os_pd_variants(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(
        3,
        "Seed 001 assignment 9: without g, with a wrong g, with a sinusoidal reference",
    );
    doc.source("seed 001 assignment 9 (Figure 10.3: operational-space PD without or with a wrong gravity model, and a sinusoidal reference)");
    let scene = ctx.plan.scene(OS_PD)?;
    let kp_z = scene
        .controller
        .kp
        .as_ref()
        .and_then(|k| k.resolve(3))
        .map(|k| k[2])
        .ok_or("scenes/scara3_os_pd.toml: controller.kp must give 3 values")?;
    let model = ctx.plan.robot("scara3")?;
    let mut dynamics = closed_form(&model).map_err(|e| e.to_string())?;
    let mut os = OperationalSpace::new(model.clone()).map_err(|e| e.to_string())?;
    doc.paragraph("scenes/scara3_os_pd.toml with `controller.gravity = \"none\"` and with `controller.model.mass_scale = 1.5` (gravity compensated with 1.5 g̃), and scenes/scara3_os_pd_sine.toml. Theory at rest: Jᵀ K_P e = g − ĝ, so e = K_P⁻¹ g_A without compensation and −½ K_P⁻¹ g_A with 1.5 g (g_A = J⁻ᵀ g at the rest posture, only its z part is non-zero on scara3).");
    let mut rows = Vec::new();
    let target = scene
        .reference
        .target
        .as_ref()
        .and_then(|t| t.get(2).copied())
        .ok_or("scenes/scara3_os_pd.toml has no reference.target")?;
    // z − z_d in mm after the 100 mm step has settled (from t = 0.6 s): the variants differ by
    // under a millimetre.
    let z_mm = |tr: &Trace| {
        series::curve(tr, |s| (s.ee[2] - target) * 1e3)
            .into_iter()
            .filter(|(t, _)| *t >= 0.6)
            .collect::<Vec<_>>()
    };
    let mut z_panel = Panel::new(
        "tool z − z_d after the step, gravity variants",
        "t (s)",
        "z − z_d (mm)",
    );
    let first = ctx.plan.plants_for(OS_PD)[0];
    if let Ok(o) = ctx.runs.get(&Job::new(OS_PD, first)) {
        z_panel.series.push(Series::line(
            format!("exact g ({})", plant_name(first)),
            z_mm(&o.trace),
        ));
    }
    for plant in ctx.plan.plants_for(OS_PD) {
        for (wrong, label, factor) in [(false, "no g", 1.0), (true, "1.5 g", -0.5)] {
            let o = ctx.runs.get(&os_pd_variant(plant, wrong))?;
            let last = o.trace.samples.last().ok_or("the run has no samples")?;
            let terms = os
                .compute(&mut *dynamics, &last.q, &[0.0; 3])
                .map_err(|e| e.to_string())?;
            let theory = factor * terms.p[2] / kp_z;
            let measured = target - series::tail_mean(&o.trace, 0.2, |s| s.ee[2]);
            let gap = (measured - theory).abs();
            rows.push(vec![
                Cell::text(label),
                Cell::text(plant_name(plant)),
                Cell::Num(measured * 1e3, 4),
                Cell::Num(theory * 1e3, 4),
            ]);
            // 1 % of the predicted sag, as for the joint-space variants.
            doc.check(
                &format!(
                    "scara3_os_pd {label} on {}: z error = K_P⁻¹ g_A theory",
                    plant_name(plant)
                ),
                Basis::Theory,
                gap / theory.abs(),
                "rel.",
                "≤ 1 %",
                gap <= 0.01 * theory.abs(),
            );
            if plant == first {
                z_panel.series.push(Series::line(
                    format!("{label} ({})", plant_name(plant)),
                    z_mm(&o.trace),
                ));
                z_panel
                    .hlines
                    .push((format!("theory, {label}"), -theory * 1e3));
            }
        }
    }
    doc.table(
        &["variant", "plant", "z_d − z at rest (mm)", "theory (mm)"],
        &rows,
    );
    let mut panels = vec![z_panel.hline("z_d", 0.0)];
    let o = ctx.runs.get(&Job::new(OS_PD_SINE, first))?;
    let mut sine = Panel::new(
        format!("sinusoidal x_d ({})", plant_name(first)),
        "t (s)",
        "ee position (m)",
    );
    let mut rms = Vec::new();
    for (axis, label) in ["x", "y", "z"].iter().enumerate() {
        sine.series
            .push(Series::line(*label, series::ee(&o.trace, axis)));
        let name = format!("{label}_ref");
        let index = o
            .trace
            .samples
            .first()
            .and_then(|s| s.extras.iter().position(|(n, _)| *n == name));
        if let Some(i) = index {
            let after: Vec<f64> = o
                .trace
                .samples
                .iter()
                .filter(|s| s.t >= 1.0)
                .map(|s| (s.extras[i].1 - s.ee[axis]).powi(2))
                .collect();
            rms.push((after.iter().sum::<f64>() / after.len().max(1) as f64).sqrt());
        }
        if let Some(r) = series::extra(&o.trace, &name) {
            sine.series.push(Series::dashed(format!("{label}_d"), r));
        }
    }
    panels.push(sine);
    doc.paragraph(&format!(
        "With the sinusoidal reference PD has no feed-forward, so the tool lags: RMS x_d − x after t = 1 s is ({}) mm along x, y, z.",
        rms.iter()
            .map(|v| format_number(v * 1e3, 3))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    doc.figure(
        Figure::new("interaction_os_pd_variants.png", panels),
        "Operational-space PD (assignment 9): the tool's z − z_d (mm, after the step has settled) with exact, missing and 1.5× gravity compensation against theory's rest values (dashed black), and the sinusoidal reference.",
    );
    Ok(())
}

fn os_id_torques(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(3, "Seed 001 assignment 10: the joint torques");
    doc.source("seed 001 assignment 10 (Figure 11.3, cited for the joint torques)");
    let mut panels = Vec::new();
    let mut rows = Vec::new();
    let model = ctx.plan.robot("scara3")?;
    let mut dynamics = closed_form(&model).map_err(|e| e.to_string())?;
    let mut g = DVector::zeros(3);
    for plant in ctx.plan.plants_for(OS_ID) {
        let o = ctx.runs.get(&Job::new(OS_ID, plant))?;
        // The last sample ends the run and carries no command: read the one before it.
        let last = o
            .trace
            .samples
            .iter()
            .rev()
            .nth(1)
            .ok_or("the run has fewer than two samples")?;
        dynamics.gravity(&last.q, &mut g);
        let gap = last
            .tau
            .iter()
            .zip(g.iter())
            .map(|(t, g)| (t - g).abs())
            .fold(0.0, f64::max);
        // At rest on the target the law's torque is g(q) plus K_P J^T e, with e of order 1e-7 m.
        doc.check_at_most(
            &format!(
                "{OS_ID} on {}: final τ = g(q) = (0, 0, −m3 g) at rest on the target",
                plant_name(plant)
            ),
            Basis::Theory,
            gap,
            "N m or N",
            1e-3,
        );
        let peak = &o.summary.metrics.peak_tau;
        rows.push(vec![
            Cell::text(plant_name(plant)),
            Cell::Text(
                peak.iter()
                    .map(|v| format_number(*v, 4))
                    .collect::<Vec<_>>()
                    .join(", "),
            ),
        ]);
        panels.push(torque_panel(
            format!("{OS_ID} ({})", plant_name(plant)),
            &o.trace,
        ));
    }
    doc.paragraph("Operational-space inverse dynamics on its trajectory: the seed's point is that the joint torques stay low even though the gains act on Cartesian errors.");
    doc.table(&["plant", "peak |τ| (N m, N)"], &rows);
    doc.figure(
        Figure::new("interaction_os_inverse_dynamics_torques.png", panels),
        "scara3_os_inverse_dynamics: joint torques (τ3 is the quill's force, mostly its weight).",
    );
    Ok(())
}

fn admittance_frame(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(
        3,
        "Seed 001 assignment 13: the compliant frame x_c against x_d",
    );
    doc.source("seed 001 assignment 13 (Figure 14.2: the compliant reference the admittance block makes from x_d)");
    let mut panels = Vec::new();
    for plant in ctx.plan.plants_for(ADMITTANCE) {
        let o = ctx.runs.get(&Job::new(ADMITTANCE, plant))?;
        admittance_rest_checks(ctx, doc, plant, &o.trace)?;
        let xc = series::extra(&o.trace, "xc_z").ok_or("the admittance run recorded no xc_z")?;
        let xd = series::extra(&o.trace, "z_ref").ok_or("the admittance run recorded no z_ref")?;
        panels.push(
            Panel::new(
                format!("admittance, z ({})", plant_name(plant)),
                "t (s)",
                "z (m)",
            )
            .with(Series::dashed("x_d (reference)", xd))
            .with(Series::line("x_c (compliant frame)", xc))
            .with(Series::line("x (tool)", series::ee(&o.trace, 2))),
        );
    }
    doc.paragraph("After contact the inner loop tracks x_c, which the admittance M_d z̈ + K_D ż + K_P z = −f (z = x_d − x_c) pulls away from x_d; the tool follows x_c, not x_d, as the seed says.");
    doc.figure(
        Figure::new("interaction_admittance_frame.png", panels),
        "scara3_admittance: the reference x_d, the compliant frame x_c and the tool, along z.",
    );
    Ok(())
}

/// How far the admittance's settled compliant frame may be from its rest, m (the frame is
/// integrated by backward Euler, exact at rest; what is left is the run's last creep).
const FRAME_TOLERANCE: f64 = 1e-5;
/// How far the settled tool may be from the frame or, tangentially, from its target, m: the
/// inner loops are stiff, but on rapier the plate's friction drags the sliding tool.
const TOOL_TOLERANCE: f64 = 5e-4;

/// Theory at rest for the admittance: the frame satisfies K_P (x_d − x_c) = −f, so along z
/// x_c = z_d + f_w/K_P, and the inner loop brings the tool onto x_c.
fn admittance_rest_checks(
    ctx: &Context,
    doc: &mut Document,
    plant: PlantKind,
    trace: &Trace,
) -> Result<(), String> {
    let scene = ctx.plan.scene(ADMITTANCE)?;
    let kp = scene
        .controller
        .kp
        .as_ref()
        .and_then(|k| k.resolve(3))
        .map(|k| k[2])
        .ok_or("scenes/scara3_admittance.toml: controller.kp must give 3 values")?;
    let z_d = scene
        .reference
        .target
        .as_ref()
        .and_then(|t| t.get(2).copied())
        .ok_or("scenes/scara3_admittance.toml has no reference.target")?;
    let index = trace
        .samples
        .first()
        .and_then(|s| s.extras.iter().position(|(n, _)| n == "xc_z"))
        .ok_or("the admittance run recorded no xc_z")?;
    let xc = series::tail_mean(trace, TAIL, |s| s.extras[index].1);
    let f_w = series::tail_mean(trace, TAIL, |s| s.force[2]);
    let z = series::tail_mean(trace, TAIL, |s| s.ee[2]);
    let rest = z_d + f_w / kp;
    let tag = plant_name(plant);
    doc.paragraph(&format!(
        "On {tag}: settled x_c = {} m against z_d + f_w/K_P = {} + {}/{} = {} m; the tool at {} m.",
        format_number(xc, 7),
        z_d,
        format_number(f_w, 5),
        kp,
        format_number(rest, 7),
        format_number(z, 7),
    ));
    doc.check_at_most(
        &format!("{ADMITTANCE} on {tag}: settled x_c = z_d + f_w/K_P (the admittance at rest)"),
        Basis::Theory,
        (xc - rest).abs(),
        "m",
        FRAME_TOLERANCE,
    );
    doc.check_at_most(
        &format!("{ADMITTANCE} on {tag}: the settled tool is on x_c, not on x_d"),
        Basis::Theory,
        (z - xc).abs(),
        "m",
        TOOL_TOLERANCE,
    );
    Ok(())
}

/// x and y of the tool against their references.
fn xy_panel(title: String, trace: &Trace) -> Panel {
    let mut p = Panel::new(title, "t (s)", "position (m)");
    for (axis, label) in ["x", "y"].iter().enumerate() {
        p.series.push(Series::line(*label, series::ee(trace, axis)));
        if let Some(r) = series::extra(trace, &format!("{label}_ref")) {
            p.series.push(Series::dashed(format!("{label}_d"), r));
        }
    }
    p
}

fn parallel_variants(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(
        3,
        "Seed 001 assignment 15: the P force law, and the x/y positions",
    );
    doc.source(
        "seed 001 assignment 15 (Figures 16.2 and 16.4: positions, forces with the P force law)",
    );
    let mut scene = ctx.plan.scene(PARALLEL)?.clone();
    scene.controller.ki_f = Some(PerAxis::Scalar(0.0));
    let theory = contact_equilibrium(&scene).ok_or("no theory for the P-only parallel law")?;
    doc.paragraph(&format!(
        "scenes/scara3_parallel.toml with `controller.ki_f = 0`: the force loop is P only, and the tool settles where {} (f = {} N against f_d = {} N), a steady-state force error, as the seed's Figure 16.4 shows.",
        theory.formula,
        format_number(theory.force, 4),
        scene.controller.fd.map_or("?".into(), |f| format_number(f, 3)),
    ));
    let mut force = Panel::new("P force law: contact force", "t (s)", "f_w (N)")
        .hline("theory f_w", theory.force);
    if let Some(fd) = scene.controller.fd {
        force = force.hline("f_d", fd);
    }
    let mut rows = Vec::new();
    let mut panels = Vec::new();
    for plant in ctx.plan.plants_for(PARALLEL) {
        let o = ctx.runs.get(&parallel_p(plant))?;
        let f = series::normal_force(&o.trace, &theory.normal);
        force.series.push(Series::line(plant_name(plant), f));
        let f_end = series::tail_mean(&o.trace, TAIL, |s| theory.normal.dot(&s.force));
        let h_end = series::tail_mean(&o.trace, TAIL, |s| theory.normal.dot(&s.ee));
        let gap = (f_end - theory.force).abs() / theory.force.abs();
        rows.push(vec![
            Cell::text(plant_name(plant)),
            Cell::Num(h_end, 6),
            Cell::Num(theory.height, 6),
            Cell::Num(f_end, 5),
            Cell::Num(theory.force, 5),
        ]);
        let tol = match plant {
            PlantKind::Rapier => RAPIER_FORCE_TOLERANCE,
            PlantKind::Analytic => ANALYTIC_FORCE_TOLERANCE,
        };
        doc.check(
            &format!(
                "scara3_parallel, P force law, on {}: settled contact force = theory ({} N)",
                plant_name(plant),
                format_number(theory.force, 5)
            ),
            Basis::Theory,
            gap,
            "rel.",
            &format!("≤ {}", format_number(tol, 1)),
            gap <= tol,
        );
    }
    doc.table(
        &[
            "plant",
            "height (m)",
            "theory height (m)",
            "f_w (N)",
            "theory f_w (N)",
        ],
        &rows,
    );
    panels.push(force);
    let target = scene
        .reference
        .target
        .clone()
        .filter(|t| t.len() >= 2)
        .ok_or("scenes/scara3_parallel.toml has no reference.target")?;
    for plant in ctx.plan.plants_for(PARALLEL) {
        let o = ctx.runs.get(&Job::new(PARALLEL, plant))?;
        let x = series::tail_mean(&o.trace, TAIL, |s| s.ee[0]);
        let y = series::tail_mean(&o.trace, TAIL, |s| s.ee[1]);
        let gap = (x - target[0]).hypot(y - target[1]);
        doc.check_at_most(
            &format!(
                "{PARALLEL} on {}: settled x, y = x_d, y_d ({}, {}) m (the position loop across the normal)",
                plant_name(plant),
                target[0],
                target[1]
            ),
            Basis::Theory,
            gap,
            "m",
            TOOL_TOLERANCE,
        );
    }
    let first = ctx.plan.plants_for(PARALLEL)[0];
    let o = ctx.runs.get(&Job::new(PARALLEL, first))?;
    panels.push(xy_panel(
        format!("PI force law: x, y ({})", plant_name(first)),
        &o.trace,
    ));
    let o = ctx.runs.get(&parallel_p(first))?;
    panels.push(xy_panel(
        format!("P force law: x, y ({})", plant_name(first)),
        &o.trace,
    ));
    doc.figure(
        Figure::new("interaction_parallel_variants.png", panels),
        "scara3_parallel: the contact force with the P force law (theory and f_d dashed), and the tool's x and y against their references with the PI and the P force law.",
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_opspace_check_passes_on_scara3_and_fails_on_a_wrong_model_or_wrong_parameters() {
        let model = crate::testing::robot("scara3");
        let states = opspace_states(20);
        let worst = |m: &Arc<Model>, p: &ScaraParams| {
            opspace_gaps(m, p, &states)
                .unwrap()
                .iter()
                .copied()
                .fold(0.0, f64::max)
        };
        assert!(worst(&model, &SCARA3) <= OPSPACE_TOLERANCE);
        // The seed's formula with link 1 a tenth short.
        let short = ScaraParams { l1: 0.45, ..SCARA3 };
        assert!(worst(&model, &short) > OPSPACE_TOLERANCE);
        // armlab's model with every mass 1.3 times too large.
        let heavy = Arc::new(model.scaled(1.3, 1.0));
        assert!(worst(&heavy, &SCARA3) > OPSPACE_TOLERANCE);
    }
}
