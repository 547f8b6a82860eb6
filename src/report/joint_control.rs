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

/// The joint target θ_d that scenes/planar2_hold.toml holds.
pub(super) fn hold_target(scene: &Scene) -> Result<Vec<f64>, String> {
    scene
        .reference
        .target
        .clone()
        .ok_or_else(|| "scenes/planar2_hold.toml has no reference.target to hold".into())
}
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
    if let Some(job) = same_start_job(plan) {
        for plant in plan.plants_for(ID_NOMINAL) {
            jobs.push(Job {
                plant,
                ..job.clone()
            });
        }
    }
    jobs
}

/// Seed 001 assignment 7's nominal and high-gain scenes.
const ID_NOMINAL: &str = "scara3_inverse_dynamics";
const ID_HIGH: &str = "scara3_inverse_dynamics_high_gains";

/// The nominal gains from the high-gain scene's start (off the trajectory), so that the two
/// torque records differ by their gains only; `None` without the high-gain scene.
fn same_start_job(plan: &Plan) -> Option<Job> {
    let q0 = &plan.scenes.get(ID_HIGH)?.robot.q0;
    let list = q0.iter().map(|v| format!("{v}")).collect::<Vec<_>>();
    Some(Job::new(ID_NOMINAL, PlantKind::Rapier).with(&format!("robot.q0=[{}]", list.join(", "))))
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
        "scenes/planar2_hold.toml holds θ_d = (30°, −60°) from a 1° error on both joints for {} s, with inertia-weighted gains from t_s = 0.3 s and 10 % overshoot: ζ = {} (the seed prints 0.6523, which matches neither its text's 10 % nor its table's 20 % overshoot: 20 % gives ζ = {}), ω_n = {} rad/s, K_p = {} s⁻², K_d = {} s⁻¹. Each column is an internal model whose masses are × 1.1, × 1.2, × 1.3 (`controller.model.mass_scale`). Steady-state error is the mean of e = θ_d − θ over the last 10 % of the run, in degrees; 'theory' solves B̃(q) K_p e = g(q) (PD) and B̃(q) K_p e = g(q) − g̃(q) (computed torque) at q = θ_d − e. docs/joint_control.md derives the seed's PD and computed-torque columns from its listings (gravity of the horizontal arm, hand-set gains); the seed's adaptive column is not reproduced (its listing changes the plant's masses during the run, which armlab does not model), so its adaptive cells are only shown beside armlab's.",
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
    // The designed loop ë + K_d ė + K_p e = 0 itself, not the formula's output: its free response
    // from e(0) = 1 must undershoot by the specified 10 % and stay inside 2 % after t_s = 0.3 s.
    let spec = design_response(design.kp, design.kd);
    doc.check(
        "gain design: overshoot of the designed loop's exact response",
        Basis::Theory,
        spec.overshoot * 100.0,
        "%",
        "10 ± 0.1 %",
        (spec.overshoot - 0.10).abs() <= 1e-3,
    );
    doc.check(
        "gain design: 2 % settling time of the designed loop's exact response",
        Basis::Theory,
        spec.settling_time,
        "s",
        "within [0.2, 0.3] s (the spec t_s = 0.3 s; 4/(ζ ω_n) is an envelope, the 2 % time is shorter)",
        (0.2..=0.3).contains(&spec.settling_time),
    );
    let q_d = hold_target(scene)?;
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

/// Overshoot and 2 % settling time of a second-order loop.
#[derive(Debug, Clone, Copy)]
pub(super) struct LoopSpec {
    /// Largest excursion past zero of the free response from e(0) = 1, ė(0) = 0 (the step
    /// response's overshoot), as a fraction.
    pub overshoot: f64,
    /// Last instant |e| ≥ 0.02, s.
    pub settling_time: f64,
}

/// e(t) of ë + k_d ė + k_p e = 0 from e(0) = 1, ė(0) = 0, in closed form for every damping.
pub(super) fn free_response(kp: f64, kd: f64, t: f64) -> f64 {
    let (sigma, w2) = (kd / 2.0, kp);
    let disc = sigma * sigma - w2;
    if disc < -1e-12 * w2 {
        let wd = (-disc).sqrt();
        (-sigma * t).exp() * ((wd * t).cos() + sigma / wd * (wd * t).sin())
    } else if disc > 1e-12 * w2 {
        let root = disc.sqrt();
        let (r1, r2) = (-sigma + root, -sigma - root);
        (r2 * (r1 * t).exp() - r1 * (r2 * t).exp()) / (r2 - r1)
    } else {
        (-sigma * t).exp() * (1.0 + sigma * t)
    }
}

/// The loop's overshoot and settling time, read off its exact free response on a 10 µs grid over
/// 2 s (the designed loops settle within 0.3 s).
pub(super) fn design_response(kp: f64, kd: f64) -> LoopSpec {
    let (h, n) = (1e-5, 200_000);
    let mut overshoot = 0.0f64;
    let mut settling_time = 0.0;
    for k in 0..=n {
        let t = k as f64 * h;
        let e = free_response(kp, kd, t);
        overshoot = overshoot.max(-e);
        if e.abs() >= 0.02 {
            settling_time = t;
        }
    }
    LoopSpec {
        overshoot,
        settling_time,
    }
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
        if panels.len() == 2 {
            // The desired motion in joint space (seed 000 §3 drew it in RecurDyn), once.
            panels.push(tracking_panel(
                format!("θ_d and θ on {}", plant_name(plant)),
                &o.trace,
                2,
            ));
            let model = ctx.plan.robot("planar2")?;
            let gap = line_gap(&model, &o.trace, SEED_LINE_SPEED, SEED_LINE_DURATION);
            doc.check(
                &format!(
                    "planar2_line on {}: FK(θ_d(t)) on the seed's line x = √3 m, z = 0.8 m/s · t",
                    plant_name(plant)
                ),
                Basis::Seed,
                gap,
                "m",
                "≤ 1e-9 m",
                gap <= 1e-9,
            );
        }
    }
    // Failed runs are in the Runs table; with none left there is nothing to show here.
    if rows.is_empty() {
        return Err(format!(
            "no run of {name} completed: {}",
            failures.join("; ")
        ));
    }
    doc.paragraph("Seed 000's motion: the end effector moves straight up at 0.8 m/s for 1 s from θ = (30°, −60°), mapped to joint references through IK on the elbow branch it starts on, tracked by computed torque (scenes/planar2_line.toml). The seed shows the desired motion only as an image; below, θ_d(t) is drawn and mapped back through armlab's forward kinematics onto the seed's line, which starts at θ = (30°, −60°), i.e. x = cos 30° + cos(−30°) = √3 m, z = 0, and rises at 0.8 m/s for 1 s.");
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
        "planar2_line: joint tracking errors, the tool's height against the 0.8 m/s line, and the desired joint trajectories θ_d(t) (dashed) with the measured θ(t).",
    );
    Ok(())
}

/// Seed 000 §3's tool speed, m/s, and how long it moves, s.
const SEED_LINE_SPEED: f64 = 0.8;
const SEED_LINE_DURATION: f64 = 1.0;

/// Largest distance between FK(q_ref(t)) of `model` and the seed's line: from (√3, 0, 0) m (the
/// tip of a 1 m + 1 m arm at θ = (30°, −60°)) straight up at `speed` for `duration`, then held.
pub(super) fn line_gap(
    model: &crate::multibody::Model,
    trace: &crate::record::Trace,
    speed: f64,
    duration: f64,
) -> f64 {
    let mut data = crate::multibody::Data::new(model);
    trace
        .samples
        .iter()
        .map(|s| {
            let p = crate::kinematics::fk::ee_position(model, &mut data, &s.q_ref);
            let want = nalgebra::Vector3::new(3f64.sqrt(), 0.0, speed * s.t.min(duration));
            (p - want).norm()
        })
        .fold(0.0, f64::max)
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
    static_table(ctx, doc, &scenes, &[]);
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
    sine_quill(ctx, doc, scenes[3]);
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

/// Amplitude of the steady-state error of m ë + K_D ė + K_P e = m q̈_d for q_d = Δ sin ωt: the
/// quill's loop under PD with exact gravity compensation (the vertical slide is decoupled from
/// the two revolute joints, so its inertia is its mass m).
pub(super) fn sine_error_amplitude(m: f64, kp: f64, kd: f64, w: f64, delta: f64) -> f64 {
    m * w * w * delta / ((kp - m * w * w).powi(2) + (kd * w).powi(2)).sqrt()
}

/// Largest |e| of joint `j` over the last `window` seconds of a trace.
fn tail_peak(trace: &crate::record::Trace, j: usize, window: f64) -> f64 {
    let end = trace.samples.last().map_or(0.0, |s| s.t);
    trace
        .samples
        .iter()
        .filter(|s| s.t >= end - window)
        .map(|s| (s.q_ref[j] - s.q[j]).abs())
        .fold(0.0, f64::max)
}

/// Seed 001 Fig. 7.5: the quill's tracking error under the sinusoidal reference, against the
/// linear loop's steady-state amplitude.
fn sine_quill(ctx: &Context, doc: &mut Document, name: &str) {
    let (Ok(scene), Ok(model)) = (ctx.plan.scene(name), ctx.plan.robot("scara3")) else {
        return;
    };
    let c = &scene.controller;
    let r = &scene.reference;
    let pick =
        |v: &Option<crate::config::PerAxis>| v.as_ref().and_then(|p| p.resolve(3)).map(|v| v[2]);
    let (Some(kp), Some(kd), Some(delta), Some(w)) =
        (pick(&c.kp), pick(&c.kd), pick(&r.amplitude), pick(&r.omega))
    else {
        return;
    };
    let Some(m3) = model.bodies.get(2).map(|b| b.inertia.mass) else {
        return;
    };
    let want = sine_error_amplitude(m3, kp, kd, w, delta);
    doc.paragraph(&format!(
        "With a moving target (Fig. 7.5) the quill's error obeys m3 ë + K_D ė + K_P e = m3 q̈_d, so after the start it swings with amplitude m3 ω² Δ / |K_P − m3 ω² + i K_D ω| = {} m (m3 = {} kg, Δ = {} m, ω = {} rad/s); the check takes the largest |e3| over the last 1.5 s (the transient decays at K_D/(2 m3) = {} s⁻¹).",
        format_number(want, 4),
        format_number(m3, 3),
        format_number(delta, 3),
        format_number(w, 3),
        format_number(kd / (2.0 * m3), 3),
    ));
    for plant in ctx.plan.plants_for(name) {
        let Ok(o) = ctx.runs.get(&Job::new(name, plant)) else {
            continue;
        };
        let got = tail_peak(&o.trace, 2, 1.5);
        let rel = (got - want).abs() / want;
        doc.check(
            &format!(
                "{name} on {}: quill error amplitude against m3 ω² Δ / |K_P − m3 ω² + i K_D ω|",
                plant_name(plant)
            ),
            Basis::Theory,
            rel,
            "rel.",
            "≤ 2 %",
            rel <= 0.02,
        );
    }
}

/// One row per scene and plant: steady-state and RMS error per joint, with theory's e where the
/// law has a static equilibrium (the check is listed in the closing table) and the scene is not in
/// `unchecked` (where e_ss = 0 holds for any exact model, the check could not fail).
fn static_table(ctx: &Context, doc: &mut Document, scenes: &[&str], unchecked: &[&str]) {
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
            if let Some(t) = theory.filter(|_| !unchecked.contains(name)) {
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
    doc.paragraph("A cubic through (π/2, π/4, 0.1) to (π, π/2, 0.2) at t = 1.5 s and 3 s (the seed's waypoint matrix is garbled; docs/joint_control.md). With the exact model the error decays from its start and stays near zero (theory: none at rest); with masses × 1.2 and lengths × 0.9 the quill settles where B̃33 K_P3 e3 = g3 − g̃3. The high-gain run's e_ss = 0 is what any exact model gives after 4 s, so it is not checked; its transient is (below).");
    let scenes = [ID_NOMINAL, "scara3_inverse_dynamics_wrong_model", ID_HIGH];
    static_table(ctx, doc, &scenes, &[ID_HIGH]);
    let part = same_start(ctx, doc);
    doc.produced("Seed 001 Fig. 8.4 from the same start", part);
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
    let same = same_start_job(ctx.plan).map(|j| Job { plant, ..j });
    let torque_runs = [
        ("τ, nominal gains, start off the trajectory", same),
        (
            "τ, high gains, the same start",
            Some(Job::new(ID_HIGH, plant)),
        ),
    ];
    for (title, job) in torque_runs {
        let Some(Ok(o)) = job.map(|j| ctx.runs.get(&j)) else {
            continue;
        };
        panels.push(torque_panel(title.to_string(), &o.trace));
    }
    doc.figure(
        Figure::new("joint_seed001_inverse_dynamics.png", panels),
        &format!("scara3, inverse dynamics control on the {} plant: tracking errors, the nominal trajectory, and the torques of the nominal and the high gains from the same start (seed 001 Fig. 8.4).", plant_name(plant)),
    );
}

/// τ(0) of computed torque with the exact model from rest at `q0`:
/// B(q0)(q̈_d(0) + K_D q̇_d(0) + K_P (q_d(0) − q0)) + g(q0) (q̇ = 0, so no velocity terms).
pub(super) fn initial_torque(
    model: &mut dyn crate::dynamics::Dynamics,
    q0: &[f64],
    reference: &crate::reference::RefSample,
    kp: &[f64],
    kd: &[f64],
) -> Vec<f64> {
    let n = q0.len();
    let (mut m, mut g) = (DMatrix::zeros(n, n), DVector::zeros(n));
    model.mass_matrix(q0, &mut m);
    model.gravity(q0, &mut g);
    let v = DVector::from_fn(n, |i, _| {
        reference.acc[i] + kd[i] * reference.vel[i] + kp[i] * (reference.pos[i] - q0[i])
    });
    (m * v + g).iter().copied().collect()
}

/// Largest gap between a run's joint errors and the free response of ë + K_D ė + K_P e = 0 from
/// the run's e(0) (ė(0) = 0: the cubic starts at rest, and so does the arm), relative to the
/// largest |e(0)|: the exact model's error dynamics, so the transient is theory's.
pub(super) fn transient_gap(trace: &crate::record::Trace, kp: &[f64], kd: &[f64]) -> f64 {
    let Some(first) = trace.samples.first() else {
        return f64::NAN;
    };
    let e0: Vec<f64> = (0..kp.len()).map(|j| first.q_ref[j] - first.q[j]).collect();
    let scale = e0.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let mut gap = 0.0f64;
    for s in &trace.samples {
        for j in 0..kp.len() {
            let want = e0[j] * free_response(kp[j], kd[j], s.t - first.t);
            gap = gap.max((s.q_ref[j] - s.q[j] - want).abs());
        }
    }
    gap / scale
}

/// A gain vector of the run's controller info (`kp`, `kd`).
fn run_gain(o: &RunOutput, key: &str) -> Option<Vec<f64>> {
    let v = o.summary.extra.get("controller")?.get(key)?.as_array()?;
    v.iter().map(|v| v.as_f64()).collect()
}

/// Seed 001 Fig. 8.4 made fair: the nominal and the high gains from the same start.
fn same_start(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    // A missing scene is said once, by the table above.
    let Ok(high) = ctx.plan.scene(ID_HIGH) else {
        return Ok(());
    };
    let job = same_start_job(ctx.plan).ok_or("no high-gain scene")?;
    let model = ctx.plan.robot("scara3")?;
    // The generic algorithms (CRBA, RNEA), not the closed form the controller evaluates.
    let mut dynamics = crate::dynamics::GenericDynamics::new(model.clone());
    let q0 = high.robot.q0.clone();
    let reference = crate::reference::from_config(&high.reference, &q0)
        .map_err(|e| format!("{ID_HIGH}: reference: {e:?}"))?
        .sample(0.0);
    doc.paragraph(&format!(
        "**Fig. 8.4 from the same start.** The high-gain scene starts off the trajectory at q0 = ({}), where the gains act from t = 0; the nominal scene starts on it, so their torque peaks are not comparable. Below, the nominal gains run from the same q0 (`--set robot.q0=...`). With the exact model the largest torque is the first one, τ(0) = B(q0)(q̈_d(0) + K_P e(0)) + g(q0), so the peaks scale with K_P e(0); theory's τ(0) is computed with the generic B and g (CRBA, RNEA), not the closed form the controller uses. The transient check compares each joint's e(t) with the free response of ë + K_D ė + K_P e = 0 from e(0), relative to the largest |e(0)|; 5 % leaves room for the 1 ms zero-order hold (ω_n dt/2 ≈ 2 % at ω_n = 39 rad/s).",
        q0.iter().map(|v| format_number(*v, 3)).collect::<Vec<_>>().join(", ")
    ));
    let mut rows = Vec::new();
    for plant in ctx.plan.plants_for(ID_NOMINAL) {
        let mut peaks = Vec::new();
        for (label, job) in [
            (
                "nominal gains",
                Job {
                    plant,
                    ..job.clone()
                },
            ),
            ("high gains", Job::new(ID_HIGH, plant)),
        ] {
            let o = ctx.runs.get(&job)?;
            let (kp, kd) = match (run_gain(o, "kp"), run_gain(o, "kd")) {
                (Some(kp), Some(kd)) => (kp, kd),
                _ => {
                    return Err(format!(
                        "{}: the run's controller info has no kp, kd",
                        job.key()
                    ))
                }
            };
            let want = initial_torque(&mut dynamics, &q0, &reference, &kp, &kd);
            let first = o.trace.samples.first().ok_or("an empty trace")?;
            let tau0_gap = first
                .tau
                .iter()
                .zip(&want)
                .map(|(a, b)| (a - b).abs() / b.abs().max(1e-9))
                .fold(0.0, f64::max);
            let gap = transient_gap(&o.trace, &kp, &kd);
            let peak = &o.summary.metrics.peak_tau;
            rows.push(vec![
                Cell::text(plant_name(plant)),
                Cell::text(label),
                Cell::Text(
                    kp.iter()
                        .map(|v| format_number(*v, 4))
                        .collect::<Vec<_>>()
                        .join(", "),
                ),
                Cell::Text(
                    peak.iter()
                        .map(|v| format_number(*v, 3))
                        .collect::<Vec<_>>()
                        .join(", "),
                ),
                Cell::Text(
                    want.iter()
                        .map(|v| format_number(v.abs(), 3))
                        .collect::<Vec<_>>()
                        .join(", "),
                ),
                Cell::Num(gap * 100.0, 3),
            ]);
            let tag = format!(
                "{ID_HIGH} Fig. 8.4, {label} from the same start on {}",
                plant_name(plant)
            );
            doc.check(
                &format!("{tag}: τ(0) = B(q0)(q̈_d + K_P e0) + g(q0)"),
                Basis::Theory,
                tau0_gap,
                "rel.",
                "≤ 1e-6",
                tau0_gap <= 1e-6,
            );
            doc.check(
                &format!("{tag}: e(t) against ë + K_D ė + K_P e = 0"),
                Basis::Theory,
                gap,
                "of max |e(0)|",
                "≤ 5 %",
                gap <= 0.05,
            );
            peaks.push(peak.clone());
        }
        let ratio = peaks[1]
            .iter()
            .zip(&peaks[0])
            .map(|(h, n)| h / n)
            .fold(f64::INFINITY, f64::min);
        doc.check(
            &format!("{ID_HIGH} Fig. 8.4 on {}: high gains' peak |τ| over the nominal's from the same start, smallest joint", plant_name(plant)),
            Basis::Seed,
            ratio,
            "",
            "> 1 (the seed: high gains give torque peaks)",
            ratio > 1.0,
        );
    }
    doc.table(
        &[
            "plant",
            "gains",
            "K_P",
            "peak |τ| (N m, N)",
            "theory |τ(0)|",
            "transient gap (% of e0)",
        ],
        &rows,
    );
    Ok(())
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
    let scene = ctx.plan.scene(name)?;
    let setup = slotine_li_setup(scene)?;
    let (amplitude, omega) = (setup.amplitude, setup.omega);
    let mut ghat_ranges = Vec::new();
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
        // Per parameter: Î and F̂ converge; Ĝ barely moves because q̈_d = −A ω² sin ωt and
        // sin q_d are nearly collinear along this reference, so the fast Î absorbs Ĝ's error:
        // Y θ̃ ≈ 0 gives θ̃_I = −θ̃_G ⟨q̈_d, sin q_d⟩ / ⟨q̈_d, q̈_d⟩.
        for (k, label) in [(0, "Î"), (1, "F̂")] {
            let ratio = ((est[k] - truth[k].1) / (first[k] - truth[k].1)).abs();
            doc.check(
                &format!(
                    "pendulum1 Slotine–Li on {}: {label} error end / start",
                    plant_name(plant)
                ),
                Basis::Theory,
                ratio,
                "",
                "≤ 0.5",
                ratio <= 0.5,
            );
        }
        let share = collinear_share(amplitude, omega);
        let predicted = (est[2] - truth[2].1) * share;
        let offset = est[0] - truth[0].1;
        let rel = (offset - predicted).abs() / predicted.abs();
        // The exact plant only: rapier's pendulum is not exactly θ (its Î ends elsewhere).
        if plant == PlantKind::Analytic {
            doc.check(
            &format!("pendulum1 Slotine–Li on {}: Î − I against −(Ĝ − G) ⟨q̈_d, sin q_d⟩/⟨q̈_d, q̈_d⟩ (Ĝ's error carried by Î)", plant_name(plant)),
            Basis::Theory,
            rel,
            "rel.",
            "≤ 20 %",
            rel <= 0.2,
        );
        }
        ghat_ranges.push((plant, est[2] - first[2], offset, predicted));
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
    for (plant, moved, offset, predicted) in ghat_ranges {
        doc.paragraph(&format!(
            "Why Ĝ stays put on {}: it moves by {} over the run. Along q_d = A sin ωt the regressor's columns q̈_d = −A ω² sin ωt and sin q_d are nearly parallel, so the fast Î (gain 1e4 against Ĝ's 100) takes up Ĝ's error: Y θ̃ ≈ 0 needs Î − I = −(Ĝ − G) ⟨q̈_d, sin q_d⟩/⟨q̈_d, q̈_d⟩ = {} (share {}), and the run ends at Î − I = {}. What is left along that direction is excited only by the part of sin q_d the sine misses, so it decays far slower than the run. The seed's excitation differs: see below.",
            plant_name(plant),
            format_number(moved, 2),
            format_number(predicted, 3),
            format_number(collinear_share(amplitude, omega), 4),
            format_number(offset, 3),
        ));
    }
    let truth = [truth[0].1, truth[1].1, truth[2].1];
    seed_excitation(doc, &model, &setup, truth)
}

/// Λ, K_D, K_θ⁻¹, A, ω and the control period of scenes/pendulum1_slotine_li.toml.
fn slotine_li_setup(scene: &Scene) -> Result<super::slotine_li_square::Setup, String> {
    let bad = |what: &str| format!("scenes/pendulum1_slotine_li.toml: {what}");
    let c = &scene.controller;
    let kd =
        c.kd.as_ref()
            .and_then(|v| v.resolve(1))
            .ok_or_else(|| bad("controller.kd"))?[0];
    let table = c
        .table::<crate::scene::SlotineLiConfig>("slotine_li")
        .map_err(|e| bad(&e.to_string()))?
        .ok_or_else(|| bad("no [controller.slotine_li]"))?;
    let lambda = table
        .lambda
        .and_then(|v| v.resolve(1))
        .ok_or_else(|| bad("lambda"))?[0];
    let kti = table
        .k_theta_inv
        .and_then(|v| v.resolve(3))
        .ok_or_else(|| bad("k_theta_inv"))?;
    let r = &scene.reference;
    let amplitude = r
        .amplitude
        .as_ref()
        .and_then(|v| v.resolve(1))
        .ok_or_else(|| bad("reference.amplitude"))?[0];
    let omega = r
        .omega
        .as_ref()
        .and_then(|v| v.resolve(1))
        .ok_or_else(|| bad("reference.omega"))?[0];
    Ok(super::slotine_li_square::Setup {
        kd,
        lambda,
        k_theta_inv: [kti[0], kti[1], kti[2]],
        amplitude,
        omega,
        dt: scene.plant.dt,
        duration: scene.plant.duration,
    })
}

/// −⟨q̈_d, sin q_d⟩ / ⟨q̈_d, q̈_d⟩ over a period of q_d = A sin ωt: how much of Ĝ's error Î takes up.
pub(super) fn collinear_share(amplitude: f64, omega: f64) -> f64 {
    let n = 20_000;
    let (mut ab, mut aa) = (0.0, 0.0);
    for k in 0..n {
        let x = std::f64::consts::TAU * (k as f64 + 0.5) / n as f64;
        let a = -amplitude * omega * omega * x.sin();
        ab += a * (amplitude * x.sin()).sin();
        aa += a * a;
    }
    -ab / aa
}

/// Seed 001 Figs. 9.2/9.3 with the seed's square-wave q̈_d (see [`super::slotine_li_square`]).
fn seed_excitation(
    doc: &mut Document,
    model: &crate::multibody::Model,
    setup: &super::slotine_li_square::Setup,
    truth: [f64; 3],
) -> Result<(), String> {
    use super::slotine_li_square::{least_squares_limit, simulate, Excitation};
    use crate::control::slotine_li::Parameterization;
    // φ of the URDF's gravity torque G sin(q − φ) (0 for pendulum1, which hangs at q = 0).
    let Some((Parameterization::Reduced { phi }, _)) = Parameterization::reduced_for(model) else {
        return Err("pendulum1 is not one revolute joint".into());
    };
    let seed_theta0 = [truth[0] - 0.01, truth[1] - 0.01, 0.2933];
    let shifted_theta0 = [truth[0] - 0.01, truth[1] - 0.01, truth[2] - 0.01];
    let (a, w) = (setup.amplitude, setup.omega);
    let limit = least_squares_limit(truth, phi, a, w, Excitation::Square)
        .ok_or("the square-wave regressor is singular")?;
    let runs = [
        (
            "square-wave q̈_d, seed's Ĝ(0) = 0.2933",
            Excitation::Square,
            seed_theta0,
        ),
        (
            "square-wave q̈_d, Ĝ(0) = 2.933",
            Excitation::Square,
            shifted_theta0,
        ),
        (
            "exact q̈_d, seed's Ĝ(0) = 0.2933",
            Excitation::Exact,
            seed_theta0,
        ),
        ("exact q̈_d, Ĝ(0) = 2.933", Excitation::Exact, shifted_theta0),
    ];
    let mut results = Vec::new();
    for (label, excitation, theta0) in runs {
        let run = simulate(setup, truth, phi, theta0, excitation)?;
        results.push((label, excitation, theta0, run));
    }
    doc.heading(4, "The seed's excitation: a square-wave q̈_d");
    doc.paragraph(&format!(
        "The seed drives its Simulink model with q_d(t) = A sin(ωt) and q̈_d(t) = square_wave(±A) (seed 001 §9.1). No scene reference gives that pair, so armlab's `slotine_li` law is driven here directly, against the exact pendulum I q̈ + F q̇ + G sin q = τ integrated with RK4 over each {} ms control period (src/report/slotine_li_square.rs), with the scene's gains, A = {} rad and ω = {} rad/s, and q̈_d = −A sgn(sin ωt), the sign of the true q̈_d (the seed gives neither A, ω nor the phase). The square wave is not the second derivative of q_d, so the estimates cannot converge to θ: with tracking near perfect the update stops where Y θ̂ matches the torque the plant needs along q_d, i.e. at the least-squares fit of that torque onto the regressor [square wave, q̇_d, sin q_d], θ* = [{}, {}, {}]. Under the exact q̈_d that fit is θ itself.",
        format_number(setup.dt * 1e3, 2),
        format_number(a, 3),
        format_number(w, 3),
        format_number(limit[0], 4),
        format_number(limit[1], 4),
        format_number(limit[2], 4),
    ));
    let fmt = |v: [f64; 3]| {
        v.iter()
            .map(|x| format_number(*x, 4))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut rows = Vec::new();
    for (label, _, theta0, run) in &results {
        rows.push(vec![
            Cell::text(*label),
            Cell::Text(fmt(*theta0)),
            Cell::Text(match run.diverged_at {
                Some(t) => format!("diverged at t = {} s", format_number(t, 3)),
                None => fmt(run.last()),
            }),
            Cell::Num(run.range(2), 3),
            Cell::Num(run.rms_error, 3),
        ]);
    }
    doc.table(
        &[
            "run",
            "θ̂(0) = [I, F, G]",
            "θ̂(end)",
            "range of Ĝ",
            "RMS e (rad, to the end or the blow-up)",
        ],
        &rows,
    );
    let (seed_run, shifted_run, exact_run, exact_shifted) =
        (&results[0].3, &results[1].3, &results[2].3, &results[3].3);
    // The seed's printed Ĝ(0) with the exact q̈_d: the documented failure.
    doc.check(
        "pendulum1 Slotine–Li, exact q̈_d from the seed's Ĝ(0) = 0.2933: the run diverges (documented failure)",
        Basis::Seed,
        exact_run.diverged_at.unwrap_or(f64::INFINITY),
        "s",
        &format!("diverges before the end, {} s", format_number(setup.duration, 3)),
        exact_run.diverged_at.is_some(),
    );
    doc.check_at_most(
        "pendulum1 Slotine–Li, square-wave q̈_d from the seed's Ĝ(0) = 0.2933: RMS tracking error",
        Basis::Theory,
        if seed_run.diverged_at.is_some() {
            f64::INFINITY
        } else {
            seed_run.rms_error
        },
        "rad",
        1e-3,
    );
    let (g0, g_end) = (seed_theta0[2], seed_run.last()[2]);
    let toward = ((g_end - limit[2]) / (g0 - limit[2])).abs();
    doc.check(
        "pendulum1 Slotine–Li, square-wave q̈_d from the seed's Ĝ(0) = 0.2933: |Ĝ(end) − G*| / |Ĝ(0) − G*| (Ĝ moves to the least-squares limit)",
        Basis::Theory,
        toward,
        "",
        "≤ 0.2",
        toward <= 0.2,
    );
    doc.check(
        "pendulum1 Slotine–Li, square-wave q̈_d from Ĝ(0) = 2.933: range of Ĝ over the run",
        Basis::Theory,
        shifted_run.range(2),
        "",
        &format!(
            "≥ 1e-3 (the exact q̈_d from the same start: {})",
            format_number(exact_shifted.range(2), 2)
        ),
        shifted_run.range(2) >= 1e-3,
    );
    doc.paragraph(&format!(
        "So the seed's printed Ĝ(0) = 0.2933 is no failure under its own excitation: the run stays on the reference and Ĝ climbs from 0.2933 to {} in {} s, heading for θ*_G = {}, not for G = {}; with the exact q̈_d the same start diverges (the failure docs/joint_control.md documents, kept above as a check). From Ĝ(0) = 2.933 the square wave moves Ĝ too (range {} over the run, against {} under the exact q̈_d), away from G and toward θ*. The seed's \"oscillates back and forth around the true value\" is therefore not reproduced for Ĝ: the estimates oscillate (Î swings between {} and {} from Ĝ(0) = 2.933) about the fit θ* of a wrong q̈_d, which is not θ.",
        format_number(g_end, 4),
        format_number(setup.duration, 3),
        format_number(limit[2], 4),
        format_number(truth[2], 4),
        format_number(shifted_run.range(2), 3),
        format_number(exact_shifted.range(2), 2),
        format_number(shifted_run.estimates.iter().map(|e| e.1[0]).fold(f64::INFINITY, f64::min), 3),
        format_number(shifted_run.estimates.iter().map(|e| e.1[0]).fold(f64::NEG_INFINITY, f64::max), 3),
    ));
    let mut panels = Vec::new();
    for (label, _, _, run) in &results[..2] {
        let mut p = Panel::new(
            format!("estimates / truth, {label}"),
            "t (s)",
            "estimate / true value",
        );
        for (k, name) in ["I", "F", "G"].iter().enumerate() {
            p.series.push(Series::line(
                *name,
                run.estimates
                    .iter()
                    .map(|(t, e)| (*t, e[k] / truth[k]))
                    .collect(),
            ));
        }
        panels.push(
            p.hline("true value", 1.0)
                .hline("G*/G", limit[2] / truth[2]),
        );
    }
    panels.push(
        Panel::new("Ĝ from Ĝ(0) = 2.933", "t (s)", "Ĝ")
            .with(Series::line(
                "square-wave q̈_d",
                shifted_run
                    .estimates
                    .iter()
                    .map(|(t, e)| (*t, e[2]))
                    .collect(),
            ))
            .with(Series::dashed(
                "exact q̈_d",
                exact_shifted
                    .estimates
                    .iter()
                    .map(|(t, e)| (*t, e[2]))
                    .collect(),
            )),
    );
    panels.push(
        Panel::new(
            "tracking error, square-wave q̈_d, seed's Ĝ(0)",
            "t (s)",
            "e (rad)",
        )
        .with(Series::line("e", seed_run.error.clone())),
    );
    doc.figure(
        Figure::new("joint_seed001_slotine_li_square.png", panels),
        "pendulum1 under Slotine–Li with the seed's square-wave q̈_d: the estimates relative to the truth from the seed's Ĝ(0) = 0.2933 and from 2.933 (G*/G the least-squares limit), Ĝ from 2.933 under the square wave and under the exact q̈_d, and the tracking error.",
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::{Sample, Trace};

    fn planar2() -> crate::multibody::Model {
        crate::robot::load_urdf(
            std::path::Path::new("urdf/planar2.urdf"),
            &crate::robot::LoadOptions::default(),
        )
        .unwrap()
    }

    /// The design check passes for the designed gains and fails for a loop with half the damping.
    #[test]
    fn the_gain_design_check_fails_with_a_wrong_kd() {
        let d = design_gains(0.3, 0.10).unwrap();
        let good = design_response(d.kp, d.kd);
        assert!((good.overshoot - 0.10).abs() <= 1e-3);
        assert!((0.2..=0.3).contains(&good.settling_time));
        let bad = design_response(d.kp, 0.5 * d.kd);
        assert!((bad.overshoot - 0.10).abs() > 1e-3, "{bad:?}");
        assert!(!(0.2..=0.3).contains(&bad.settling_time), "{bad:?}");
    }

    /// A trace whose error is the exact free response passes the transient check with the gains
    /// that made it and fails with K_P doubled.
    #[test]
    fn the_transient_check_fails_with_a_wrong_kp() {
        let (kp, kd) = ([1500.0, 1000.0], [50.0, 40.0]);
        let mut trace = Trace::new("r", "analytic", vec!["a".into(), "b".into()]);
        for k in 0..=2000 {
            let t = k as f64 * 1e-3;
            let mut s = Sample::zeros(t, 2);
            for j in 0..2 {
                s.q[j] = 0.05 * free_response(kp[j], kd[j], t);
            }
            trace.samples.push(s);
        }
        assert!(transient_gap(&trace, &kp, &kd) < 1e-12);
        assert!(transient_gap(&trace, &[3000.0, 2000.0], &kd) > 0.05);
    }

    /// θ_d(t) along the seed's line (closed-form IK of the true arm) maps onto it through FK; an
    /// arm model with 5 % longer links puts it off the line.
    #[test]
    fn the_line_check_fails_with_a_wrong_link_length() {
        let model = planar2();
        let mut trace = Trace::new("planar2", "analytic", model.joint_names());
        for k in 0..=150 {
            let t = k as f64 * 0.01;
            let target = nalgebra::Vector3::new(3f64.sqrt(), 0.0, 0.8 * t.min(1.0));
            let branches = crate::analytic::closed_form_ik(&model, &target).unwrap();
            let q = branches.into_iter().find(|q| q[1] < 0.0).unwrap();
            let mut s = Sample::zeros(t, 2);
            s.q_ref = q;
            trace.samples.push(s);
        }
        assert!(line_gap(&model, &trace, 0.8, 1.0) <= 1e-9);
        let longer = model.scaled(1.0, 1.05);
        assert!(line_gap(&longer, &trace, 0.8, 1.0) > 1e-9);
    }

    /// τ(0) of the Fig. 8.4 check: an internal model 20 % too heavy moves it past the tolerance.
    #[test]
    fn the_initial_torque_check_fails_with_a_wrong_mass() {
        let model = std::sync::Arc::new(
            crate::robot::load_urdf(
                std::path::Path::new("urdf/scara3.urdf"),
                &crate::robot::LoadOptions::default(),
            )
            .unwrap(),
        );
        let q0 = [0.05, 0.05, 0.02];
        let mut r = crate::reference::RefSample::zeros(3);
        r.acc = DVector::from_vec(vec![4.2, 2.1, 0.27]);
        let (kp, kd) = ([1500.0, 1000.0, 1000.0], [50.0, 40.0, 40.0]);
        let mut truth = crate::dynamics::GenericDynamics::new(model.clone());
        let want = initial_torque(&mut truth, &q0, &r, &kp, &kd);
        let mut exact = closed_form(&model).unwrap();
        let mut heavy = closed_form(&model).unwrap().scaled(1.2, 1.0).unwrap();
        let gap = |got: Vec<f64>| {
            got.iter()
                .zip(&want)
                .map(|(a, b)| (a - b).abs() / b.abs())
                .fold(0.0, f64::max)
        };
        assert!(gap(initial_torque(&mut *exact, &q0, &r, &kp, &kd)) <= 1e-6);
        assert!(gap(initial_torque(&mut *heavy, &q0, &r, &kp, &kd)) > 1e-6);
    }

    /// The Fig. 7.5 amplitude with a 20 % heavier quill is off by more than the 2 % tolerance.
    #[test]
    fn the_sine_quill_check_fails_with_a_wrong_mass() {
        let want = sine_error_amplitude(0.1, 50.0, 5.0, 5.0, 0.05);
        let wrong = sine_error_amplitude(0.12, 50.0, 5.0, 5.0, 0.05);
        assert!((wrong - want).abs() / want > 0.02);
    }

    /// The collinearity share of the Slotine–Li check for the scene's q_d = sin 2t, and that a
    /// different ω changes it (the check's prediction depends on the reference).
    #[test]
    fn the_collinear_share_depends_on_the_reference() {
        let share = collinear_share(1.0, 2.0);
        assert!((share - 0.2200).abs() < 1e-3, "{share}");
        assert!((collinear_share(1.0, 1.0) - share).abs() > 0.1);
    }
}
