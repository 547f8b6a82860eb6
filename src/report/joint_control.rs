//! Report section 3: joint-space control. Seed 000's PD / computed torque / adaptive comparison
//! and its steady-state error table; seed 001 assignments 6–8.

use super::document::{format_number, Basis, Cell, Document};
use super::plot::{Figure, Panel, Series};
use super::runs::{plant_name, Job};
use super::series::{self, DEG};
use super::theory::{static_error, StaticLaw};
use super::{Context, Plan};
use crate::analytic::closed_form;
use crate::control::design::design_gains;
use crate::run::Finished as RunOutput;
use crate::scene::{GravityMode, PlantKind, ReferenceKind, Scene};
use nalgebra::{DMatrix, DVector};

pub(super) const HOLD: &str = "planar2_hold";
pub(super) const LAWS: [(&str, &str); 3] = [
    ("inertia_pd", "PD"),
    ("computed_torque", "PD + computed torque"),
    ("adaptive_mass", "adaptive"),
];
pub(super) const MASS_CASES: [f64; 3] = [1.1, 1.2, 1.3];
/// Seed 000's printed table (deg): [case][law] for θ1 and θ2.
const SEED_THETA1: [[f64; 3]; 3] = [
    [0.4580, 0.0416, -0.0178],
    [0.4996, 0.0833, -0.0036],
    [0.5412, 0.1249, 0.0148],
];
const SEED_THETA2: [[f64; 3]; 3] = [
    [0.1236, 0.0112, -0.0085],
    [0.1349, 0.0225, -0.0018],
    [0.1461, 0.0337, 0.0057],
];

fn comparison_job(law: &str, mass: f64, plant: PlantKind) -> Job {
    Job::new(HOLD, plant)
        .with(&format!("controller.kind={law}"))
        .with(&format!("controller.model.mass_scale={mass}"))
}

/// The runs the section needs: every seed-000 law on planar2_hold under each internal-model mass
/// case, on the plants the scene runs on.
pub fn jobs(plan: &Plan) -> Vec<Job> {
    let mut jobs = Vec::new();
    for plant in plan.plants_for(HOLD) {
        for (law, _) in LAWS {
            for mass in MASS_CASES {
                jobs.push(comparison_job(law, mass, plant));
            }
        }
    }
    jobs
}

/// Writes section 3 (joint-space control) from its runs; a part whose runs failed is marked not
/// produced.
pub fn write(ctx: &Context, doc: &mut Document) {
    doc.heading(2, "3. Joint-space control");
    let part = seed_000(ctx, doc);
    doc.produced("Seed 000 comparison", part);
    let part = seed_000_line(ctx, doc);
    doc.produced("Seed 000 line", part);
    seed_001_static(ctx, doc);
    seed_001_inverse_dynamics(ctx, doc);
    let part = seed_001_slotine_li(ctx, doc);
    doc.produced("Seed 001 assignment 8", part);
}

fn seed_000(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(
        3,
        "Seed 000: PD, PD + computed torque and adaptive control under mass error",
    );
    doc.source("seed 000 §7 (comparison of control algorithms, steady-state error table)");
    let scene = ctx.plan.scene(HOLD)?;
    let model = ctx.plan.robot("planar2")?;
    // Gains from the seed's specification, t_s = 0.3 s and 10 % overshoot.
    let design = design_gains(0.3, 0.10).map_err(|e| format!("gain design: {e}"))?;
    doc.paragraph(&format!(
        "scenes/planar2_hold.toml holds θ_d = (30°, −60°) from a 1° error on both joints for {} s, with inertia-weighted gains from t_s = 0.3 s and 10 % overshoot: ζ = {} (the seed prints 0.6523, which matches neither its text's 10 % nor its table's 20 % overshoot: 20 % gives ζ = {}), ω_n = {} rad/s, K_p = {} s⁻², K_d = {} s⁻¹. Each column is an internal model whose masses are × 1.1, × 1.2, × 1.3 (`controller.model.mass_scale`). Steady-state error is the mean of e = θ_d − θ over the last 10 % of the run, in degrees; 'theory' solves B̃(q) K_p e = g(q) (PD) and B̃(q) K_p e = g(q) − g̃(q) (computed torque) at q = θ_d − e. docs/joint_control.md explains each of the seed's numbers.",
        scene.plant.duration,
        format_number(design.zeta, 4),
        format_number(
            crate::control::design::damping_from_overshoot(0.20).unwrap_or(f64::NAN),
            4
        ),
        format_number(design.omega_n, 5),
        format_number(design.kp, 5),
        format_number(design.kd, 5),
    ));
    doc.check_at_most(
        "gain design: ζ for 10 % overshoot = 0.591155",
        Basis::Theory,
        (design.zeta - 0.591155).abs(),
        "",
        1e-6,
    );
    let q_d = scene
        .reference
        .target
        .clone()
        .ok_or("scenes/planar2_hold.toml has no reference.target to hold")?;
    let mut plant_model = closed_form(&model).map_err(|e| e.to_string())?;
    let kp = vec![design.kp; 2];
    for plant in ctx.plan.plants_for(HOLD) {
        let mut tables = [Vec::new(), Vec::new()];
        for (case, &mass) in MASS_CASES.iter().enumerate() {
            let mut internal = plant_model
                .scaled(mass, 1.0)
                .map_err(|e| format!("internal model with masses × {mass}: {e}"))?;
            let theory = [
                static_error(
                    StaticLaw::InertiaPd,
                    &mut *plant_model,
                    &mut *internal,
                    &kp,
                    &q_d,
                ),
                static_error(
                    StaticLaw::ComputedTorque,
                    &mut *plant_model,
                    &mut *internal,
                    &kp,
                    &q_d,
                ),
            ];
            let mut cells = [
                vec![Cell::Text(format!("masses × {mass}"))],
                vec![Cell::Text(format!("masses × {mass}"))],
            ];
            let mut ct_error = [f64::NAN; 2];
            for (li, (law, label)) in LAWS.iter().enumerate() {
                let run = ctx.runs.get(&comparison_job(law, mass, plant));
                for joint in 0..2 {
                    let seed = if joint == 0 { SEED_THETA1 } else { SEED_THETA2 }[case][li];
                    match &run {
                        Ok(o) => {
                            let e = o.summary.metrics.steady_state_error[joint];
                            cells[joint].push(Cell::Num(e * DEG, 4));
                            if li < 2 {
                                let want = theory[li][joint];
                                cells[joint].push(Cell::Num(want * DEG, 4));
                                doc.check(
                                    &format!("planar2_hold {label}, masses × {mass}, θ{} on {}: e_ss = theory", joint + 1, plant_name(plant)), Basis::Theory,
                                    (e - want).abs() / want.abs(),
                                    "rel.",
                                    "≤ 1 %",
                                    (e - want).abs() <= 0.01 * want.abs(),
                                );
                                if li == 1 {
                                    ct_error[joint] = e;
                                }
                            } else {
                                doc.check(
                                    &format!("planar2_hold adaptive, masses × {mass}, θ{} on {}: |e_ss| / |computed torque's|", joint + 1, plant_name(plant)), Basis::Theory,
                                    (e / ct_error[joint]).abs(),
                                    "",
                                    "< 5 %",
                                    (e / ct_error[joint]).abs() < 0.05,
                                );
                            }
                        }
                        Err(err) => {
                            cells[joint].push(Cell::Text(format!("run failed: {err}")));
                            if li < 2 {
                                cells[joint].push(Cell::Num(theory[li][joint] * DEG, 4));
                            }
                        }
                    }
                    cells[joint].push(Cell::Num(seed, 4));
                }
            }
            for joint in 0..2 {
                tables[joint].push(std::mem::take(&mut cells[joint]));
            }
        }
        let header = [
            "case",
            "PD",
            "PD theory",
            "PD seed",
            "computed torque",
            "CT theory",
            "CT seed",
            "adaptive",
            "adaptive seed",
        ];
        for (joint, rows) in tables.iter().enumerate() {
            doc.paragraph(&format!(
                "Steady-state error of θ{} (deg) on the {} plant:",
                joint + 1,
                plant_name(plant)
            ));
            doc.table(&header, rows);
        }
    }
    // Responses for the middle case on the first plant.
    let plant = ctx.plan.plants_for(HOLD)[0];
    let mut panels = Vec::new();
    for joint in 0..2 {
        let mut p = Panel::new(
            format!("θ{}, masses × 1.2 ({})", joint + 1, plant_name(plant)),
            "t (s)",
            "e (deg)",
        );
        for (law, label) in LAWS {
            if let Ok(o) = ctx.runs.get(&comparison_job(law, 1.2, plant)) {
                p.series
                    .push(Series::line(label, series::error(&o.trace, joint, DEG)));
            }
        }
        panels.push(p.hline("e = 0", 0.0));
    }
    if let Ok(o) = ctx.runs.get(&comparison_job("adaptive_mass", 1.2, plant)) {
        let mut p = Panel::new(
            "adaptive: mass estimates (true 1 kg)",
            "t (s)",
            "estimated mass (kg)",
        );
        for name in series::extra_names(&o.trace, "m_hat.") {
            if let Some(s) = series::extra(&o.trace, &name) {
                p.series.push(Series::line(
                    name.trim_start_matches("m_hat.").to_string(),
                    s,
                ));
            }
        }
        panels.push(p.hline("true mass", 1.0));
    }
    doc.figure(
        Figure::new("joint_seed000_responses.png", panels),
        "planar2_hold with a model 20 % too heavy: tracking error of each law, and the adaptive law's mass estimates.",
    );
    Ok(())
}

fn seed_000_line(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    let name = "planar2_line";
    let mut panels = Vec::new();
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    for plant in ctx.plan.plants_for(name) {
        let o = match ctx.runs.get(&Job::new(name, plant)) {
            Ok(o) => o,
            Err(e) => {
                failures.push(e);
                continue;
            }
        };
        let m = &o.summary.metrics;
        rows.push(vec![
            Cell::text(plant_name(plant)),
            Cell::Num(m.rms_error[0] * DEG, 3),
            Cell::Num(m.rms_error[1] * DEG, 3),
            Cell::Num(m.peak_tau[0], 4),
            Cell::Num(m.peak_tau[1], 4),
        ]);
        let mut p = Panel::new(
            format!("planar2_line on {}", plant_name(plant)),
            "t (s)",
            "e (deg)",
        );
        for j in 0..2 {
            p.series.push(Series::line(
                format!("e{}", j + 1),
                series::error(&o.trace, j, DEG),
            ));
        }
        panels.push(p);
        let z = Panel::new(
            format!("ee height on {}", plant_name(plant)),
            "t (s)",
            "z (m)",
        )
        .with(Series::line("z", series::ee(&o.trace, 2)))
        .with(Series::dashed(
            "0.8 m/s line",
            series::curve(&o.trace, |s| 0.8 * s.t.min(1.0)),
        ));
        panels.push(z);
    }
    // Failed runs are in the Runs table; with none left there is nothing to show here.
    if rows.is_empty() {
        return Err(format!(
            "no run of {name} completed: {}",
            failures.join("; ")
        ));
    }
    doc.paragraph("Seed 000's motion: the end effector moves straight up at 0.8 m/s for 1 s from θ = (30°, −60°), mapped to joint references through IK on the elbow branch it starts on, tracked by computed torque (scenes/planar2_line.toml).");
    doc.table(
        &[
            "plant",
            "RMS e1 (deg)",
            "RMS e2 (deg)",
            "peak |τ1| (N m)",
            "peak |τ2| (N m)",
        ],
        &rows,
    );
    doc.figure(
        Figure::new("joint_seed000_line.png", panels),
        "planar2_line: joint tracking errors and the tool's height against the 0.8 m/s line.",
    );
    Ok(())
}

/// q and q_ref of the first `joints` (revolute) joints, in degrees.
fn tracking_panel(title: String, trace: &crate::record::Trace, joints: usize) -> Panel {
    let mut p = Panel::new(title, "t (s)", "q (deg)");
    for j in 0..joints {
        let name = format!("q{}", j + 1);
        p.series
            .push(Series::line(name.clone(), series::q(trace, j, DEG)));
        p.series.push(Series::dashed(
            format!("{name} ref"),
            series::q_ref(trace, j, DEG),
        ));
    }
    p
}

/// Every joint's commanded torque or force.
pub(super) fn torque_panel(title: String, trace: &crate::record::Trace) -> Panel {
    let mut p = Panel::new(title, "t (s)", "τ (N m, N)");
    for j in 0..trace.dof() {
        p.series
            .push(Series::line(format!("τ{}", j + 1), series::tau(trace, j)));
    }
    p
}

/// The controller's joint gains as the run reports them (`kp` in the summary's controller info).
fn run_kp(o: &RunOutput) -> Option<Vec<f64>> {
    let kp = o.summary.extra.get("controller")?.get("kp")?.as_array()?;
    kp.iter().map(|v| v.as_f64()).collect()
}

/// The law's static equilibrium for a scene whose reference ends at rest; `Ok(None)` when the law
/// or the reference has none, an error when theory cannot be computed.
fn expected_error(scene: &Scene, o: &RunOutput) -> Result<Option<Vec<f64>>, String> {
    let c = &scene.controller;
    let law = match (c.kind.as_str(), c.gravity) {
        ("pd", Some(GravityMode::None)) => StaticLaw::PdWithoutGravity,
        ("pd", Some(GravityMode::Model) | None) => StaticLaw::PdWithModelGravity,
        ("inertia_pd", _) => StaticLaw::InertiaPd,
        ("computed_torque", _) => StaticLaw::ComputedTorque,
        _ => return Ok(None),
    };
    let target = match scene.reference.kind {
        ReferenceKind::Hold => scene.reference.target.clone(),
        ReferenceKind::Cubic | ReferenceKind::Quintic => scene
            .reference
            .waypoints
            .as_ref()
            .and_then(|w| w.last().cloned()),
        _ => None,
    };
    let Some(target) = target else {
        return Ok(None);
    };
    let mut plant = closed_form(&o.model).map_err(|e| e.to_string())?;
    let mut internal = plant
        .scaled(c.model.mass_scale, c.model.length_scale)
        .map_err(|e| format!("internal model: {e}"))?;
    let kp = run_kp(o).ok_or("the run's controller info has no kp")?;
    Ok(Some(static_error(
        law,
        &mut *plant,
        &mut *internal,
        &kp,
        &target,
    )))
}

fn seed_001_static(ctx: &Context, doc: &mut Document) {
    doc.heading(
        3,
        "Seed 001 assignment 6: PD with gravity compensation (scara3)",
    );
    doc.source("seed 001 assignment 6 (joint-space PD + gravity compensation, without g, with a wrong g, sinusoidal q_d)");
    doc.paragraph("K_P = 50, K_D = 5 towards q_d = (π, π/2, 0.1) (armlab's quill coordinate points down, so the seed's −0.1 is +0.1 here). Theory: with exact gravity compensation e → 0; without it K_P e = g(q), so the quill sags by m3 g / K_P = 0.01962 m; with g̃ = 1.5 g it is lifted by half that.");
    let scenes = [
        "scara3_pd_gravity",
        "scara3_pd_gravity_none",
        "scara3_pd_gravity_wrong",
        "scara3_pd_gravity_sine",
    ];
    static_table(ctx, doc, &scenes);
    let mut panels = Vec::new();
    let plant = ctx.plan.plants_for(scenes[0])[0];
    let mut quill = Panel::new(
        format!("quill q3 ({})", plant_name(plant)),
        "t (s)",
        "q3 (m)",
    );
    for name in &scenes[..3] {
        let (Ok(o), Some(sc)) = (
            ctx.runs.get(&Job::new(name, plant)),
            ctx.plan.scenes.get(*name),
        ) else {
            continue;
        };
        quill.series.push(Series::line(
            name.trim_start_matches("scara3_"),
            series::q(&o.trace, 2, 1.0),
        ));
        // A theory that cannot be computed is said in the table above.
        if let (Ok(Some(e)), Some(t)) = (expected_error(sc, o), sc.reference.target.as_ref()) {
            quill.hlines.push((
                format!("theory {}", name.trim_start_matches("scara3_pd_")),
                t[2] - e[2],
            ));
        }
    }
    panels.push(quill);
    if let Ok(o) = ctx.runs.get(&Job::new(scenes[3], plant)) {
        panels.push(tracking_panel(
            format!("sinusoidal q_d ({})", plant_name(plant)),
            &o.trace,
            2,
        ));
        panels.push(torque_panel("torques, sinusoidal q_d".into(), &o.trace));
    }
    doc.figure(
        Figure::new("joint_seed001_pd_gravity.png", panels),
        "scara3, PD + gravity compensation: the quill with exact, missing and 1.5× gravity compensation against theory's rest positions (dashed), and the sinusoidal reference.",
    );
}

/// One row per scene and plant: steady-state and RMS error per joint, with theory's e where the
/// law has a static equilibrium (the check is listed in the closing table).
fn static_table(ctx: &Context, doc: &mut Document, scenes: &[&str]) {
    let mut rows = Vec::new();
    let mut missing = Vec::new();
    for name in scenes {
        let sc = match ctx.plan.scene(name) {
            Ok(sc) => sc,
            Err(e) => {
                missing.push((name.to_string(), e));
                continue;
            }
        };
        for plant in ctx.plan.plants_for(name) {
            let Ok(o) = ctx.runs.get(&Job::new(name, plant)) else {
                rows.push(vec![
                    Cell::text(*name),
                    Cell::text(plant_name(plant)),
                    Cell::text("run failed"),
                ]);
                continue;
            };
            let m = &o.summary.metrics;
            let fmt = |v: &[f64]| {
                v.iter()
                    .map(|x| format_number(*x, 4))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let (theory, theory_cell) = match expected_error(sc, o) {
                Ok(Some(t)) => {
                    let cell = fmt(&t);
                    (Some(t), cell)
                }
                Ok(None) => (None, "—".to_string()),
                Err(e) => {
                    missing.push((format!("{name} theory on {}", plant_name(plant)), e));
                    (None, "not produced".to_string())
                }
            };
            rows.push(vec![
                Cell::text(*name),
                Cell::text(plant_name(plant)),
                Cell::text(fmt(&m.steady_state_error)),
                Cell::text(theory_cell),
                Cell::text(fmt(&m.rms_error)),
                Cell::text(fmt(&m.peak_tau)),
            ]);
            if let Some(t) = theory {
                let gap = m
                    .steady_state_error
                    .iter()
                    .zip(&t)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                let scale = t.iter().map(|v| v.abs()).fold(0.0, f64::max);
                // 1 % of the predicted error, or the O(dt) discretisation error of a 1 ms loop
                // where theory predicts none.
                let bound = (0.01 * scale).max(1e-5);
                doc.check(
                    &format!("{name} on {}: e_ss = theory", plant_name(plant)),
                    Basis::Theory,
                    gap,
                    "rad or m",
                    &format!("≤ {} (1 % of e, at least 1e-5)", format_number(bound, 2)),
                    gap <= bound,
                );
            }
        }
    }
    doc.table(
        &[
            "scene",
            "plant",
            "e_ss (rad, m)",
            "theory e_ss",
            "RMS e",
            "peak |τ| (N m, N)",
        ],
        &rows,
    );
    for (what, e) in missing {
        doc.not_produced(&what, &e);
    }
}

fn seed_001_inverse_dynamics(ctx: &Context, doc: &mut Document) {
    doc.heading(
        3,
        "Seed 001 assignment 7: inverse dynamics control (scara3)",
    );
    doc.source("seed 001 assignment 7 (inverse dynamics control on a cubic trajectory, nominal and wrong model, high gains)");
    doc.paragraph("A cubic through (π/2, π/4, 0.1) to (π, π/2, 0.2) at t = 1.5 s and 3 s (the seed's waypoint matrix is garbled; docs/joint_control.md). With the exact model the error decays from its start and stays near zero (theory: none at rest); with masses × 1.2 and lengths × 0.9 the quill settles where B̃33 K_P3 e3 = g3 − g̃3.");
    let scenes = [
        "scara3_inverse_dynamics",
        "scara3_inverse_dynamics_wrong_model",
        "scara3_inverse_dynamics_high_gains",
    ];
    static_table(ctx, doc, &scenes);
    let plant = ctx.plan.plants_for(scenes[0])[0];
    let mut panels = Vec::new();
    for name in scenes {
        let Ok(o) = ctx.runs.get(&Job::new(name, plant)) else {
            continue;
        };
        let mut p = Panel::new(
            name.trim_start_matches("scara3_").to_string(),
            "t (s)",
            "e (deg, mm)",
        );
        for j in 0..3 {
            let (scale, unit) = if j < 2 { (DEG, "deg") } else { (1e3, "mm") };
            p.series.push(Series::line(
                format!("e{} ({unit})", j + 1),
                series::error(&o.trace, j, scale),
            ));
        }
        panels.push(p);
    }
    if let Ok(o) = ctx.runs.get(&Job::new(scenes[0], plant)) {
        panels.push(tracking_panel("nominal: q and q_ref".into(), &o.trace, 2));
    }
    for name in [scenes[0], scenes[2]] {
        let Ok(o) = ctx.runs.get(&Job::new(name, plant)) else {
            continue;
        };
        panels.push(torque_panel(
            format!("τ, {}", name.trim_start_matches("scara3_")),
            &o.trace,
        ));
    }
    doc.figure(
        Figure::new("joint_seed001_inverse_dynamics.png", panels),
        &format!("scara3, inverse dynamics control on the {} plant: tracking errors, the nominal trajectory, and the torques at nominal and high gains.", plant_name(plant)),
    );
}

fn seed_001_slotine_li(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(
        3,
        "Seed 001 assignment 8: Slotine–Li adaptive control (pendulum1)",
    );
    doc.source("seed 001 assignment 8 (1-DoF adaptive control with the Slotine–Li regressor)");
    let name = "pendulum1_slotine_li";
    let model = ctx.plan.robot("pendulum1")?;
    // The true θ = [I, F, G] from the URDF: I q̈ + F q̇ + G sin q = τ.
    let mut dynamics = closed_form(&model).map_err(|e| e.to_string())?;
    let (mut m, mut g) = (DMatrix::zeros(1, 1), DVector::zeros(1));
    dynamics.mass_matrix(&[0.0], &mut m);
    dynamics.gravity(&[std::f64::consts::FRAC_PI_2], &mut g);
    let truth = [("I", m[(0, 0)]), ("F", dynamics.friction()[0]), ("G", g[0])];
    doc.paragraph(&format!(
        "I q̈ + F q̇ + G sin q = τ with the true θ = [I, F, G] = [{}, {}, {}] read from pendulum1.urdf, the seed's K_D = 40, Λ = 300, K_θ⁻¹ = diag(1e4, 100, 100), tracking q_d = sin(2t) rad. Initial estimates are the truth − 0.01. The seed prints Ĝ = 0.2933; reading it as 2.933 (= G − 0.01, like its Î and F̂) with a misplaced decimal is a guess, since the seed does not say (docs/joint_control.md).",
        format_number(truth[0].1, 4),
        format_number(truth[1].1, 4),
        format_number(truth[2].1, 4)
    ));
    let mut rows = Vec::new();
    let mut panels = Vec::new();
    for plant in ctx.plan.plants_for(name) {
        let Ok(o) = ctx.runs.get(&Job::new(name, plant)) else {
            continue;
        };
        let rms = o.summary.metrics.rms_error[0];
        // θ̂ = [I, F, G] as recorded in a sample's extras.
        let estimates = |sample: Option<&crate::record::Sample>| -> Vec<f64> {
            truth
                .iter()
                .map(|(k, _)| {
                    let name = format!("theta_hat.{k}");
                    sample
                        .and_then(|s| s.extras.iter().find(|(n, _)| *n == name))
                        .map_or(f64::NAN, |x| x.1)
                })
                .collect()
        };
        let first = estimates(o.trace.samples.first());
        let est = estimates(o.trace.samples.last());
        let distance = |v: &[f64]| {
            (v.iter()
                .zip(&truth)
                .map(|(a, (_, b))| (a - b).powi(2))
                .sum::<f64>()
                / truth.iter().map(|(_, b)| b * b).sum::<f64>())
            .sqrt()
        };
        rows.push(vec![
            Cell::text(plant_name(plant)),
            Cell::Num(rms, 3),
            Cell::Text(
                first
                    .iter()
                    .map(|v| format_number(*v, 5))
                    .collect::<Vec<_>>()
                    .join(", "),
            ),
            Cell::Text(
                est.iter()
                    .map(|v| format_number(*v, 5))
                    .collect::<Vec<_>>()
                    .join(", "),
            ),
            Cell::Num(distance(&first), 3),
            Cell::Num(distance(&est), 3),
        ]);
        doc.check_at_most(
            &format!(
                "pendulum1 Slotine–Li on {}: RMS tracking error",
                plant_name(plant)
            ),
            Basis::Theory,
            rms,
            "rad",
            1e-3,
        );
        doc.check(
            &format!("pendulum1 Slotine–Li on {}: θ̂ moves toward the truth (relative distance end / start)", plant_name(plant)), Basis::Theory,
            distance(&est) / distance(&first),
            "",
            "< 1",
            distance(&est) < distance(&first),
        );
        let tag = plant_name(plant);
        panels.push(
            Panel::new(format!("q and q_ref ({tag})"), "t (s)", "q (deg)")
                .with(Series::line("q", series::q(&o.trace, 0, DEG)))
                .with(Series::dashed("q_ref", series::q_ref(&o.trace, 0, DEG))),
        );
        panels.push(
            Panel::new(format!("tracking error ({tag})"), "t (s)", "e (deg)")
                .with(Series::line("e", series::error(&o.trace, 0, DEG))),
        );
        panels.push(
            Panel::new(format!("torque ({tag})"), "t (s)", "τ (N m)")
                .with(Series::line("τ", series::tau(&o.trace, 0))),
        );
        let mut est_panel = Panel::new(
            format!("parameter estimates ({})", plant_name(plant)),
            "t (s)",
            "estimate / true value",
        );
        for (k, v) in truth {
            if let Some(s) = series::extra(&o.trace, &format!("theta_hat.{k}")) {
                est_panel.series.push(Series::line(
                    k,
                    s.into_iter().map(|(t, x)| (t, x / v)).collect(),
                ));
            }
        }
        panels.push(est_panel.hline("true value", 1.0));
    }
    doc.table(
        &[
            "plant",
            "RMS e (rad)",
            "θ̂(0) = [I, F, G]",
            "θ̂(end)",
            "distance to θ at 0",
            "at the end",
        ],
        &rows,
    );
    doc.figure(
        Figure::new("joint_seed001_slotine_li.png", panels),
        "pendulum1 under Slotine–Li control: q against q_ref, the tracking error, the torque and the parameter estimates relative to their true values.",
    );
    Ok(())
}
