//! Report section: seed 000's per-law experiments on planar2_hold. The nominal (exact-model) runs
//! of "PD" (inertia_pd) and computed torque with the linearisation's t_p, t_r, t_s beside the
//! measured ones; computed torque under the six paired mass-and-length cases; adaptive control
//! under the six mass cases; and the three-law comparison for every mass case the seed compares.

use super::document::{format_number, Basis, Cell, Document};
use super::joint_control::{hold_target, HOLD, LAWS, MASS_CASES};
use super::plot::{Figure, Panel, Series};
use super::runs::{plant_name, Job};
use super::series::{self, DEG};
use super::theory::{static_error, StaticLaw};
use super::{Context, Plan};
use crate::analytic::closed_form;
use crate::control::design::design_gains;
use crate::lti::{SecondOrderPrediction, StepMetrics};
use crate::run::Finished as RunOutput;
use crate::scene::PlantKind;

/// The seed's six uncertainty factors, in its order.
pub const SIX_CASES: [f64; 6] = [1.1, 0.9, 1.2, 0.8, 1.3, 0.7];

/// A law on planar2_hold with the internal model's masses × `mass` and lengths × `length`.
pub fn case_job(law: &str, mass: f64, length: f64, plant: PlantKind) -> Job {
    let job = Job::new(HOLD, plant)
        .with(&format!("controller.kind={law}"))
        .with(&format!("controller.model.mass_scale={mass}"));
    if length == 1.0 {
        job
    } else {
        job.with(&format!("controller.model.length_scale={length}"))
    }
}

/// The runs the section needs, on the plants planar2_hold runs on: the nominal inertia PD and
/// computed torque, and computed torque and adaptive control under the six mass-and-length cases.
pub fn jobs(plan: &Plan) -> Vec<Job> {
    let mut jobs = Vec::new();
    for plant in plan.plants_for(HOLD) {
        jobs.push(case_job("inertia_pd", 1.0, 1.0, plant));
        jobs.push(case_job("computed_torque", 1.0, 1.0, plant));
        for s in SIX_CASES {
            jobs.push(case_job("computed_torque", s, s, plant));
            // ×1.1, ×1.2, ×1.3 already run for the comparison (joint_control.rs).
            if !MASS_CASES.contains(&s) {
                jobs.push(case_job("adaptive_mass", s, 1.0, plant));
            }
        }
    }
    jobs
}

/// Writes seed 000's per-law subsections from their runs; a part whose runs failed is marked not
/// produced.
pub fn write(ctx: &Context, doc: &mut Document) {
    let part = nominal(ctx, doc);
    doc.produced("Seed 000 nominal runs", part);
    let part = cases(ctx, doc, Cases::ComputedTorque);
    doc.produced("Seed 000 computed torque under six cases", part);
    let part = cases(ctx, doc, Cases::Adaptive);
    doc.produced("Seed 000 adaptive under six cases", part);
    let part = comparison(ctx, doc);
    doc.produced("Seed 000 three-law comparison per case", part);
}

fn error_panels(
    title: &str,
    runs: &[(String, Result<&RunOutput, String>)],
    missing: &mut Vec<String>,
) -> Vec<Panel> {
    let mut panels = Vec::new();
    for joint in 0..2 {
        let mut p = Panel::new(format!("{title}: e{}", joint + 1), "t (s)", "e (deg)");
        for (label, run) in runs {
            match run {
                Ok(o) => p.series.push(Series::line(
                    label.clone(),
                    series::error(&o.trace, joint, DEG),
                )),
                Err(e) if joint == 0 => missing.push(format!("{label}: {e}")),
                Err(_) => {}
            }
        }
        panels.push(p.hline("e = 0", 0.0));
    }
    panels
}

fn nominal(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(3, "Seed 000: the nominal runs and the linearisation");
    doc.source("seed 000 §5 (7) and §6 (6) (PD and PD + computed torque with the exact model), §5 (4) (second-order figures of merit)");
    let design = design_gains(0.3, 0.10).map_err(|e| format!("gain design: {e}"))?;
    let pred = SecondOrderPrediction::new(design.zeta, design.omega_n)
        .ok_or("the design's ζ is not underdamped")?;
    doc.paragraph(&format!(
        "planar2_hold with the exact internal model, from e = (1°, 1°). With computed torque each joint error obeys ë + K_d ė + K_p e = 0 exactly, the linear second-order system of the gain design (ζ = {}, ω_n = {} rad/s), whose free response from e(0) = 1°, ė(0) = 0 is 1° minus its unit step response: the predicted peak, rise and settling times apply to it directly. \"PD\" (`inertia_pd`, T = B̂ T′ with neither gravity nor velocity terms) carries gravity as a constant load and settles where B K_p e = g. The table measures each run's e(t) with the 2 % band (times are sample instants, 1 ms).",
        format_number(design.zeta, 4),
        format_number(design.omega_n, 4),
    ));
    let mut rows = vec![vec![
        Cell::text("prediction (ζ, ω_n)"),
        Cell::text("—"),
        Cell::Num(pred.peak_time, 4),
        Cell::Num(pred.rise_time, 4),
        Cell::Num(pred.settling_time, 4),
        Cell::Num(pred.overshoot * 100.0, 4),
    ]];
    let mut runs = Vec::new();
    let mut missing = Vec::new();
    let mut pd_final = Vec::new();
    for plant in ctx.plan.plants_for(HOLD) {
        for (law, label) in &LAWS[..2] {
            let run = ctx.runs.get(&case_job(law, 1.0, 1.0, plant));
            if let Ok(o) = &run {
                let t: Vec<f64> = o.trace.samples.iter().map(|s| s.t).collect();
                for joint in 0..2 {
                    let e: Vec<f64> = o
                        .trace
                        .samples
                        .iter()
                        .map(|s| (s.q_ref[joint] - s.q[joint]) * DEG)
                        .collect();
                    let final_value = o.summary.metrics.steady_state_error[joint] * DEG;
                    let m = StepMetrics::measure(&t, &e, final_value, 0.02);
                    let opt = |v: Option<f64>| v.map_or(Cell::text("—"), |v| Cell::Num(v, 4));
                    rows.push(vec![
                        Cell::Text(format!("{label}, {}", plant_name(plant))),
                        Cell::Text(format!("e{}", joint + 1)),
                        opt(m.and_then(|m| m.peak_time)),
                        opt(m.and_then(|m| m.rise_time)),
                        opt(m.and_then(|m| m.settling_time)),
                        m.map_or(Cell::text("—"), |m| Cell::Num(m.overshoot * 100.0, 4)),
                    ]);
                    if *law == "inertia_pd" {
                        pd_final.push((plant, joint, o.summary.metrics.steady_state_error[joint]));
                    }
                    if *law == "computed_torque" {
                        if let Some(m) = m {
                            // The designed loop, run: its measured overshoot is the spec's.
                            doc.check(
                                &format!("planar2_hold nominal computed torque, e{} on {}: overshoot against the design's 10 %", joint + 1, plant_name(plant)),
                                Basis::Theory,
                                m.overshoot * 100.0,
                                "%",
                                "10 ± 0.5 % (1 ms hold)",
                                (m.overshoot - 0.10).abs() <= 0.005,
                            );
                        }
                        if let Some(ts) = m.and_then(|m| m.settling_time) {
                            // The run is the linear system sampled at 1 ms with a zero-order
                            // hold, so its times lie within a few samples of the prediction;
                            // t_s = 4/(ζω_n) is the envelope rule, not the exact 2 % time, and
                            // can differ by up to ~20 % at this ζ.
                            let rel = (ts - pred.settling_time).abs() / pred.settling_time;
                            doc.check(
                                &format!("planar2_hold nominal computed torque, e{} on {}: t_s against 4/(ζ ω_n)", joint + 1, plant_name(plant)), Basis::Theory,
                                rel,
                                "rel.",
                                "≤ 25 %",
                                rel <= 0.25,
                            );
                        }
                        if let Some(tp) = m.and_then(|m| m.peak_time) {
                            let gap = (tp - pred.peak_time).abs();
                            doc.check(
                                &format!("planar2_hold nominal computed torque, e{} on {}: t_p against π/ω_d", joint + 1, plant_name(plant)), Basis::Theory,
                                gap,
                                "s",
                                "≤ 3 ms (sample instants, 1 ms hold)",
                                gap <= 0.003,
                            );
                        }
                    }
                }
            }
            if plant == ctx.plan.plants_for(HOLD)[0] {
                runs.push((format!("{label}, exact model"), run));
            }
        }
    }
    doc.table(
        &[
            "run",
            "error",
            "peak time t_p (s)",
            "rise time t_r (s)",
            "settling time t_s (s)",
            "overshoot (%)",
        ],
        &rows,
    );
    pd_claim(ctx, doc, &pd_final)?;
    let plant = ctx.plan.plants_for(HOLD)[0];
    let panels = error_panels(
        &format!("exact model ({})", plant_name(plant)),
        &runs,
        &mut missing,
    );
    if !missing.is_empty() {
        return Err(missing.join("; "));
    }
    doc.figure(
        Figure::new("joint_seed000_nominal.png", panels),
        "planar2_hold with the exact model: e1 and e2 under \"PD\" (inertia_pd) and PD + computed torque.",
    );
    Ok(())
}

/// Seed 000's PD listing (PD_Control.m, Response_PD_Control.m): K_p, K_v.
const SEED_PD_KP: [f64; 2] = [2700.0, 2000.0];
const SEED_PD_KV: [f64; 2] = [70.0, 50.0];

/// Seed 000's PD_Control.m integrated as written (RK4, 0.1 ms) from e = (1°, 1°), ė = 0 for
/// `duration`: the state is the error, and the model is evaluated with θ set to it, so J, D, C
/// and G are those of the arm near θ = 0 (m = L = 1, g = 9.81). Returns e at the end, rad.
pub fn seed_pd_listing(kp: [f64; 2], kv: [f64; 2], duration: f64) -> [f64; 2] {
    let g = 9.81;
    let f = |x: [f64; 4]| -> [f64; 4] {
        let (s2, c2) = x[1].sin_cos();
        let (c1, c12) = (x[0].cos(), (x[0] + x[1]).cos());
        let j = nalgebra::Matrix2::new(
            1.0 / 3.0 + 1.0 + 1.0 / 3.0 + c2,
            1.0 / 3.0 + c2 / 2.0,
            1.0 / 3.0 + c2 / 2.0,
            1.0 / 3.0,
        );
        let d = nalgebra::Vector2::new(-s2 / 2.0 * x[3] * x[3], s2 / 2.0 * x[2] * x[2]);
        // The listing multiplies C by [x1 x2; x2 x1], the errors, not the velocities.
        let c = nalgebra::Vector2::new(-s2 / 2.0 * (x[0] * x[1] + x[1] * x[0]), 0.0);
        let gv = nalgebra::Vector2::new(1.5 * g * c1 + g * c12 / 2.0, g * c12 / 2.0);
        let rhs =
            nalgebra::Vector2::new(-kv[0] * x[2] - kp[0] * x[0], -kv[1] * x[3] - kp[1] * x[1])
                + gv
                + d
                + c;
        let acc = j.lu().solve(&rhs).unwrap_or_else(nalgebra::Vector2::zeros);
        [x[2], x[3], acc[0], acc[1]]
    };
    let h = 1e-4;
    let mut x = [1f64.to_radians(), 1f64.to_radians(), 0.0, 0.0];
    let axpy = |x: [f64; 4], k: [f64; 4], a: f64| std::array::from_fn(|i| x[i] + a * k[i]);
    for _ in 0..(duration / h).round() as usize {
        let k1 = f(x);
        let k2 = f(axpy(x, k1, h / 2.0));
        let k3 = f(axpy(x, k2, h / 2.0));
        let k4 = f(axpy(x, k3, h));
        x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    [x[0], x[1]]
}

/// The largest final |e| over the initial 1°: the seed's §5(7) claims it exceeds 1.
pub fn claim_ratio(finals: &[f64]) -> f64 {
    finals.iter().map(|e| e.abs()).fold(0.0, f64::max) / 1f64.to_radians()
}

/// Seed 000 §5(7): "the final steady state error is bigger than initial error" under PD.
fn pd_claim(
    ctx: &Context,
    doc: &mut Document,
    runs: &[(PlantKind, usize, f64)],
) -> Result<(), String> {
    let scene = ctx.plan.scene(HOLD)?;
    let model = ctx.plan.robot("planar2")?;
    let q_d = hold_target(scene)?;
    let design = design_gains(0.3, 0.10).map_err(|e| format!("gain design: {e}"))?;
    let mut plant_model = closed_form(&model).map_err(|e| e.to_string())?;
    let mut internal = closed_form(&model).map_err(|e| e.to_string())?;
    let theory = static_error(
        StaticLaw::InertiaPd,
        &mut *plant_model,
        &mut *internal,
        &[design.kp; 2],
        &q_d,
    );
    let listing = seed_pd_listing(SEED_PD_KP, SEED_PD_KV, 1.0);
    // The listing's own equilibrium: K_p e = G(e) (D and C vanish at rest to first order).
    let g = 9.81;
    let mut eq = [0.0f64; 2];
    for _ in 0..50 {
        let (c1, c12) = (eq[0].cos(), (eq[0] + eq[1]).cos());
        let s2 = eq[1].sin();
        let c = -s2 * eq[0] * eq[1];
        eq = [
            (1.5 * g * c1 + g * c12 / 2.0 + c) / SEED_PD_KP[0],
            (g * c12 / 2.0) / SEED_PD_KP[1],
        ];
    }
    doc.paragraph("**Seed 000 §5(7): \"the final steady state error is bigger than initial error\".** Theory for this \"PD\" (no gravity term) is the rest point B̂(q) K_p e = g(q) at q = θ_d − e with armlab's designed gains, and K_p e = G(e) for the seed's listing (its state is the error, so its gravity is that of the arm near θ = 0, with its hand-set K_p = diag(2700, 2000), K_v = diag(70, 50)). Neither exceeds the initial 1°: the error does not grow under PD, it settles at a gravity offset smaller than 1°. The claim would need K_p below G/1° (1124 N m/rad for joint 1 of the listing).");
    let mut rows = Vec::new();
    let mut finals = Vec::new();
    for &(plant, joint, e) in runs {
        let rel = (e - theory[joint]).abs() / theory[joint].abs();
        doc.check(
            &format!(
                "seed 000 §5(7) PD, exact model, θ{} on {}: e_ss = theory B̂ K_p e = g",
                joint + 1,
                plant_name(plant)
            ),
            Basis::Theory,
            rel,
            "rel.",
            "≤ 1 %",
            rel <= 0.01,
        );
        rows.push(vec![
            Cell::Text(format!("armlab `inertia_pd`, {}", plant_name(plant))),
            Cell::Text(format!("θ{}", joint + 1)),
            Cell::Num(e * DEG, 4),
            Cell::Num(theory[joint] * DEG, 4),
        ]);
        finals.push(e);
    }
    let mut listing_gap = 0.0f64;
    for j in 0..2 {
        rows.push(vec![
            Cell::text("seed's listing, 1 s"),
            Cell::Text(format!("θ{}", j + 1)),
            Cell::Num(listing[j] * DEG, 4),
            Cell::Num(eq[j] * DEG, 4),
        ]);
        listing_gap = listing_gap.max((listing[j] - eq[j]).abs() / eq[j].abs());
    }
    finals.extend(listing);
    doc.table(
        &["run", "joint", "e at the end (deg)", "theory (deg)"],
        &rows,
    );
    doc.check(
        "seed 000 §5(7) PD listing (K_p = diag(2700, 2000)) integrated for 1 s: e(1 s) against K_p e = G(e)",
        Basis::Seed,
        listing_gap,
        "rel.",
        "≤ 1 %",
        listing_gap <= 0.01,
    );
    let ratio = claim_ratio(&finals);
    doc.check(
        "seed 000 §5(7) \"final error bigger than initial\": largest |e(end)| / e(0) of armlab's runs and the seed's listing",
        Basis::Seed,
        ratio,
        "",
        "< 1 (the claim does not hold)",
        ratio < 1.0,
    );
    Ok(())
}

#[derive(Clone, Copy, PartialEq)]
enum Cases {
    ComputedTorque,
    Adaptive,
}

fn cases(ctx: &Context, doc: &mut Document, which: Cases) -> Result<(), String> {
    let (law, title, file) = match which {
        Cases::ComputedTorque => (
            "computed_torque",
            "Seed 000: computed torque with masses and lengths wrong together",
            "joint_seed000_ct_cases.png",
        ),
        Cases::Adaptive => (
            "adaptive_mass",
            "Seed 000: adaptive control with the masses wrong",
            "joint_seed000_adaptive_cases.png",
        ),
    };
    doc.heading(3, title);
    let scene = ctx.plan.scene(HOLD)?;
    let model = ctx.plan.robot("planar2")?;
    let q_d = hold_target(scene)?;
    let design = design_gains(0.3, 0.10).map_err(|e| format!("gain design: {e}"))?;
    let kp = vec![design.kp; 2];
    let mut plant_model = closed_form(&model).map_err(|e| e.to_string())?;
    match which {
        Cases::ComputedTorque => {
            doc.source("seed 000 §6 PD + computed torques with uncertainty (3), the six cases");
            doc.paragraph("The internal model's masses and lengths are both × 1.1, × 0.9, × 1.2, × 0.8, × 1.3, × 0.7 (`controller.model.mass_scale`, `length_scale`). Theory solves B̃(q) K_p e = g(q) − g̃(q) at q = θ_d − e; the error's sign follows the sign of g − g̃.");
        }
        Cases::Adaptive => {
            doc.source("seed 000 §6 Adaptive control (10), the six mass cases");
            doc.paragraph("The internal model's masses are × 1.1, × 0.9, × 1.2, × 0.8, × 1.3, × 0.7 (lengths exact) and the law estimates them (Γ = 10, Ψ = 5). Theory: the estimates move until g̃(θ_d) = g(θ_d), so e → 0. The last column is the steady-state error computed torque would keep with the same wrong masses (theory), the error adaptation removes. armlab runs the derivation's law, not the seed's listing: there W is a 2-vector (the torque mismatch at the current state) instead of the 2×2 regressor W(θ, θ̇, θ̈), and `Gamma = [40; 0` / `0; 40]` parses as the 4×1 column (40, 0, 0, 40), not diag(40, 40) (docs/seed_errors_dynamics.md).");
        }
    }
    let mut panels_runs = Vec::new();
    let mut missing = Vec::new();
    for plant in ctx.plan.plants_for(HOLD) {
        let mut rows = Vec::new();
        for s in SIX_CASES {
            let length = if which == Cases::ComputedTorque {
                s
            } else {
                1.0
            };
            let mut internal = plant_model
                .scaled(s, length)
                .map_err(|e| format!("internal model × {s}: {e}"))?;
            let ct_theory = static_error(
                StaticLaw::ComputedTorque,
                &mut *plant_model,
                &mut *internal,
                &kp,
                &q_d,
            );
            let run = ctx.runs.get(&case_job(law, s, length, plant));
            let label = match which {
                Cases::ComputedTorque => format!("masses, lengths × {s}"),
                Cases::Adaptive => format!("masses × {s}"),
            };
            let mut row = vec![Cell::Text(label.clone())];
            match &run {
                Ok(o) => {
                    #[allow(clippy::needless_range_loop)] // joint indexes three arrays
                    for joint in 0..2 {
                        let e = o.summary.metrics.steady_state_error[joint];
                        row.push(Cell::Num(e * DEG, 4));
                        match which {
                            Cases::ComputedTorque => {
                                let want = ct_theory[joint];
                                row.push(Cell::Num(want * DEG, 4));
                                doc.check(
                                    &format!("planar2_hold computed torque, masses and lengths × {s}, θ{} on {}: e_ss = theory", joint + 1, plant_name(plant)), Basis::Theory,
                                    (e - want).abs() / want.abs(),
                                    "rel.",
                                    "≤ 1 %",
                                    (e - want).abs() <= 0.01 * want.abs(),
                                );
                            }
                            Cases::Adaptive => {
                                row.push(Cell::num(0.0));
                                row.push(Cell::Num(ct_theory[joint] * DEG, 4));
                                let ratio = (e / ct_theory[joint]).abs();
                                doc.check(
                                    &format!("planar2_hold adaptive, masses × {s}, θ{} on {}: |e_ss| / |computed torque's theory|", joint + 1, plant_name(plant)), Basis::Theory,
                                    ratio,
                                    "",
                                    "< 5 %",
                                    ratio < 0.05,
                                );
                            }
                        }
                    }
                }
                Err(e) => {
                    row.push(Cell::Text(format!("run failed: {e}")));
                    missing.push(format!("{label} on {}: {e}", plant_name(plant)));
                }
            }
            rows.push(row);
            if plant == ctx.plan.plants_for(HOLD)[0] {
                panels_runs.push((format!("× {s}"), run));
            }
        }
        doc.paragraph(&format!(
            "Steady-state errors (deg) on the {} plant:",
            plant_name(plant)
        ));
        match which {
            Cases::ComputedTorque => {
                doc.table(&["case", "θ1", "θ1 theory", "θ2", "θ2 theory"], &rows)
            }
            Cases::Adaptive => doc.table(
                &[
                    "case",
                    "θ1",
                    "θ1 theory",
                    "θ1, computed torque (theory)",
                    "θ2",
                    "θ2 theory",
                    "θ2, computed torque (theory)",
                ],
                &rows,
            ),
        }
    }
    let plant = ctx.plan.plants_for(HOLD)[0];
    let mut sink = Vec::new();
    let panels = error_panels(
        &format!("{law} ({})", plant_name(plant)),
        &panels_runs,
        &mut sink,
    );
    doc.figure(
        Figure::new(file, panels),
        &match which {
            Cases::ComputedTorque => format!("planar2_hold under computed torque with masses and lengths × 1.1 … × 0.7 ({}): e1 and e2, six curves each.", plant_name(plant)),
            Cases::Adaptive => format!("planar2_hold under adaptive control with masses × 1.1 … × 0.7 ({}): e1 and e2, six curves each.", plant_name(plant)),
        },
    );
    if missing.is_empty() {
        Ok(())
    } else {
        Err(missing.join("; "))
    }
}

fn comparison(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(3, "Seed 000: the three laws for each mass case");
    doc.source("seed 000 §7 Comparison of control algorithms (2)");
    doc.paragraph("The runs of the steady-state error tables above, drawn per case: masses × 1.1, × 1.2 and × 1.3.");
    let plant = ctx.plan.plants_for(HOLD)[0];
    let mut panels = Vec::new();
    let mut missing = Vec::new();
    for mass in MASS_CASES {
        let runs: Vec<(String, Result<&RunOutput, String>)> = LAWS
            .iter()
            .map(|(law, label)| {
                (
                    label.to_string(),
                    ctx.runs.get(&case_job(law, mass, 1.0, plant)),
                )
            })
            .collect();
        panels.extend(error_panels(
            &format!("masses × {mass}"),
            &runs,
            &mut missing,
        ));
    }
    doc.figure(
        Figure::new("joint_seed000_comparison_cases.png", panels),
        &format!("planar2_hold, PD, PD + computed torque and adaptive for masses × 1.1, × 1.2, × 1.3 ({}): e1 and e2 per case.", plant_name(plant)),
    );
    if missing.is_empty() {
        Ok(())
    } else {
        Err(missing.join("; "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The seed's listing with its own gains ends below the initial 1° (the claim check passes);
    /// with K_p = diag(1000, 200) it ends above (the check fails).
    #[test]
    fn the_pd_claim_check_fails_with_weaker_gains() {
        let e = seed_pd_listing(SEED_PD_KP, SEED_PD_KV, 1.0);
        assert!((e[0].to_degrees() - 0.4163).abs() < 1e-3, "{e:?}");
        assert!(claim_ratio(&e) < 1.0);
        let weak = seed_pd_listing([1000.0, 200.0], SEED_PD_KV, 1.0);
        assert!(claim_ratio(&weak) > 1.0, "{weak:?}");
    }
}
