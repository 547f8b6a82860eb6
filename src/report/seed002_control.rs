//! Report section: seed 002 §II.5, one joint as θ/U = 1/(J s² + B s + K). Each rpr3 joint's plant
//! about the posture of scenes/rpr3_joint_pid.toml (lti::joint_model), the P, PD and PID loops of
//! joint 3 with their poles and steady-state errors, and the scene's step on the full arm, on both
//! plants, beside the linear prediction.

use super::document::{format_number, Basis, Cell, Document};
use super::plot::{Figure, Panel, Series};
use super::runs::{plant_name, Job};
use super::series;
use super::Context;
use crate::lti::joint_model::{JointLaw, JointLoop, JointPlant};
use crate::lti::LtiError;
use crate::record::Trace;
use nalgebra::Complex;

/// The scene whose joint-3 step the section compares with the prediction.
pub const SCENE: &str = "rpr3_joint_pid";
/// Joint 3 (index 2): the one gravity loads.
const JOINT: usize = 2;

/// Writes the seed 002 §II.5 subsection: rpr3's joint plants, joint 3's P, PD and PID loops, and
/// the scene's step on each plant against the prediction.
pub fn write(ctx: &Context, doc: &mut Document) {
    doc.heading(
        3,
        "Seed 002 §II.5: one joint as J s² + B s + K, with P, PD and PID (rpr3)",
    );
    doc.source("seed 002 §II.5 (the one-joint plant, eqs. (21), (23), (24), P, PD and PID)");
    let part = section(ctx, doc);
    doc.produced("Seed 002 joint control", part);
}

fn gains(v: &Option<crate::config::PerAxis>, n: usize, key: &str) -> Result<Vec<f64>, String> {
    v.as_ref()
        .and_then(|p| p.resolve(n))
        .ok_or_else(|| format!("scenes/{SCENE}.toml: controller.{key} must give {n} values"))
}

fn pole_text(p: Complex<f64>) -> String {
    if p.im.abs() > 0.0 {
        format!(
            "{} ± {}i",
            format_number(p.re, 4),
            format_number(p.im.abs(), 4)
        )
    } else {
        format_number(p.re, 4)
    }
}

/// The loop's poles (one of each conjugate pair), with ω_n and ζ.
fn modes_text(lp: &JointLoop) -> (String, String) {
    let shown: Vec<_> = lp.modes.iter().filter(|m| m.pole.im >= 0.0).collect();
    let poles = shown
        .iter()
        .map(|m| pole_text(m.pole))
        .collect::<Vec<_>>()
        .join("; ");
    let wz = shown
        .iter()
        .map(|m| {
            format!(
                "{} / {}",
                format_number(m.natural_frequency, 4),
                format_number(m.damping_ratio, 3)
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    (poles, wz)
}

fn result_cell(r: &Result<f64, LtiError>) -> Cell {
    match r {
        Ok(v) => Cell::Num(*v, 4),
        Err(LtiError::Unstable { .. }) => Cell::text("none (not asymptotically stable)"),
        Err(LtiError::PoleAtOrigin) => Cell::text("none (pole at s = 0)"),
        Err(e) => Cell::Text(e.to_string()),
    }
}

fn section(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    let scene = ctx.plan.scene(SCENE)?;
    let model = ctx.plan.robot("rpr3")?;
    let n = model.dof();
    let q0 = scene.robot.q0.clone();
    let target = scene
        .reference
        .target
        .clone()
        .ok_or_else(|| format!("scenes/{SCENE}.toml has no reference.target"))?;
    let c = &scene.controller;
    let kp = gains(&c.kp, n, "kp")?;
    let kd = gains(&c.kd, n, "kd")?;
    let pid = c
        .table::<crate::scene::PidConfig>("pid")
        .map_err(|e| e.to_string())?;
    let ki = gains(&pid.and_then(|p| p.ki), n, "pid.ki")?;
    let step = target[JOINT] - q0[JOINT];

    doc.paragraph("The seed locks joints of its R-P arm until one is left, writes it as u = J q̈ + B q̇ + K q, and closes P, PD and PID loops around it. Corrected, the plant of joint i about a rest posture q₀ with the other joints held is J δ̈ + B δ̇ + K δ = τ − g_i(q₀) with δ = q_i − q₀ᵢ, J = M_ii(q₀) (the mass matrix), B the joint's damping (rpr3's URDF has none) and K = ∂g_i/∂q_i(q₀), the gravity stiffness. Velocity products drop out to first order about rest. The table gives each rpr3 joint at the posture of scenes/rpr3_joint_pid.toml.");
    let mut rows = Vec::new();
    let mut plants = Vec::new();
    for joint in 0..n {
        let p = JointPlant::new(&model, joint, &q0).map_err(|e| e.to_string())?;
        rows.push(vec![
            Cell::Text(format!("{} ({})", joint + 1, model.joints[joint].name)),
            Cell::Num(p.inertia, 5),
            Cell::Num(p.damping, 3),
            Cell::Num(p.gravity_stiffness, 5),
            Cell::Num(p.gravity_load, 5),
        ]);
        plants.push(p);
    }
    doc.paragraph(&format!(
        "Posture q₀ = ({}) (rad, m, rad):",
        q0.iter()
            .map(|v| format_number(*v, 5))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    doc.table(
        &[
            "joint",
            "J = M_ii (kg m², kg)",
            "B",
            "K = ∂g_i/∂q_i (N m/rad, N/m)",
            "g_i(q₀) (N m, N)",
        ],
        &rows,
    );
    let plant = &plants[JOINT];
    let l3 = &model.joints[JOINT];
    doc.paragraph(&format!(
        "Joint 1 turns about the vertical and joint 2 slides horizontally, so gravity neither loads nor stiffens them (K = 0, as the seed has for its joint). Joint 3 ({}) swings link 3 in a vertical plane: K = {} N m/rad and g3 = {} N m, which the seed's K = 0 leaves out.",
        l3.name,
        format_number(plant.gravity_stiffness, 4),
        format_number(plant.gravity_load, 4),
    ));

    doc.paragraph("**The seed's algebra, corrected.** (21) writes U = J s² θ + B s θ + K: the stiffness term needs θ, U = (J s² + B s + K) θ, so θ/U = 1/(J s² + B s + K) and θ = (U − K)/(J s² + B s) is not a transfer function. (23) and (24) leave θ on both sides; solved, with C(s) the law acting on E = θ_d − θ:\n\n- P, C = K_p: θ/θ_d = K_p / (J s² + B s + K + K_p);\n- PD, C = K_p + K_d s: θ/θ_d = (K_d s + K_p) / (J s² + (B + K_d) s + K + K_p);\n- PID, C = K_p + K_d s + K_i/s: θ/θ_d = (K_d s² + K_p s + K_i) / (J s³ + (B + K_d) s² + (K + K_p) s + K_i). The seed calls this one \"PD\" too.\n\nA constant load d (gravity's g_i(q₀) enters as d = −g_i(q₀)) goes through θ/d = 1/(J s² + B s + K) / (1 + C P), so a step leaves e_ss = K/(K + K_p) under P and PD (zero only when K = 0, the seed's case) and gravity leaves e_ss = g_i(q₀)/(K + K_p); the integral removes both.");

    // Joint 3's loops with the scene's gains, on armlab's plant and on the seed's (K = 0).
    let laws = [
        ("P", JointLaw::P { kp: kp[JOINT] }),
        (
            "PD",
            JointLaw::Pd {
                kp: kp[JOINT],
                kd: kd[JOINT],
            },
        ),
        (
            "PID",
            JointLaw::Pid {
                kp: kp[JOINT],
                kd: kd[JOINT],
                ki: ki[JOINT],
            },
        ),
    ];
    let mut rows = Vec::new();
    let mut loops = Vec::new();
    for (label, law) in laws {
        let lp = plant.close(law).map_err(|e| format!("{label} loop: {e}"))?;
        let (poles, wz) = modes_text(&lp);
        rows.push(vec![
            Cell::text(label),
            Cell::text("K = ∂g/∂q"),
            Cell::Text(poles),
            Cell::Text(wz),
            result_cell(&lp.step_error),
            result_cell(&lp.gravity_error),
        ]);
        loops.push((label, lp));
    }
    doc.paragraph(&format!(
        "Joint 3's loops with the scene's gains K_p = {}, K_d = {}, K_i = {} (J = {} kg m²):",
        format_number(kp[JOINT], 4),
        format_number(kd[JOINT], 4),
        format_number(ki[JOINT], 4),
        format_number(plant.inertia, 4),
    ));
    doc.table(
        &[
            "law",
            "plant",
            "poles (1/s)",
            "ω_n (rad/s) / ζ",
            "e_ss to a unit step",
            "e_ss from gravity (rad)",
        ],
        &rows,
    );
    doc.paragraph("Two more slips of the same section (docs/seed_errors_dynamics.md): to reach J = m2 l2² it drops 2 m2 l* l̇* θ̇1 because \"the derivative of joint 2 is constant\", but the term vanishes because joint 2 is locked, l̇* = 0 (a constant non-zero rate would keep it); and §II.4.b drops link 2's rotational kinetic energy (\"no rotational part for joint 2 as it is prismatic\"), though link 2 turns with joint 1, adding ½ I₂ θ̇1² (armlab's M_11 above includes it).");
    doc.paragraph("P alone has B = 0 here: its poles sit on the imaginary axis and it oscillates for ever, so no steady state exists. With K the P and PD loops keep K/(K + K_p) of the step; the seed's joint (below) has K = 0 and keeps none.");
    let seed = seed_joint(&model, plant, &laws)?;
    write_seed_joint(doc, &seed)?;

    // Step responses of the seed's closed loops (the law acting on the error).
    let horizon = 0.6;
    let mut lin = Panel::new("joint 3: closed loops θ/θ_d, unit step", "t (s)", "θ / θ_d");
    for (label, lp) in &loops {
        let pts: Result<Vec<(f64, f64)>, LtiError> = (0..=600)
            .map(|k| {
                let t = horizon * k as f64 / 600.0;
                lp.reference.step(t).map(|y| (t, y))
            })
            .collect();
        lin.series.push(Series::line(
            *label,
            pts.map_err(|e| format!("{label} step response: {e}"))?,
        ));
    }
    let seed_pd = seed
        .plant
        .close(seed.laws[1].1)
        .map_err(|e| format!("seed PD loop: {e}"))?;
    let pts: Result<Vec<(f64, f64)>, LtiError> = (0..=600)
        .map(|k| {
            let t = horizon * k as f64 / 600.0;
            seed_pd.reference.step(t).map(|y| (t, y))
        })
        .collect();
    lin.series.push(Series::dashed(
        "PD, the seed's joint 1 (K = 0)",
        pts.map_err(|e| format!("seed PD step response: {e}"))?,
    ));
    let lin = lin.hline("1", 1.0);

    // The full arm on both plants against the prediction of the loop the engine runs.
    let pred = plant
        .hold_step(laws[2].1, step)
        .map_err(|e| format!("PID prediction: {e}"))?;
    doc.paragraph(&format!(
        "**On the full arm.** scenes/rpr3_joint_pid.toml starts rpr3 at rest at q₀ and steps joint 3's reference by {} rad under armlab's `pid` law without gravity compensation, joints 1 and 2 held by a stiff PD (K_p = {}, {}). armlab's law differentiates the measurement, not the error (a hold reference has θ̇_d = 0), so the loop it runs is θ = (K_p + K_i/s) P/(1 + C P) · θ_d + P/(1 + C P) · d: the same poles as the PID row above and no zero from K_d. Gravity's load acts from t = 0 and the integral takes it over. The prediction is exact for the linear plant; the run departs from it by (i) the part of g3 the linearisation leaves out, ρ = max |g3(q₀ + δ) − g3(q₀) − K δ| over the δ the run visits, and (ii) the controller's zero-order hold, which misses the continuous law by at most the largest change of τ3 in one step, Δτ. Either is a torque disturbance at the joint, and the largest deviation a disturbance bounded by w can cause is ‖h‖₁ w, with ‖h‖₁ = {} rad/(N m) the L1 norm of the load loop's impulse response. The check's bound is ‖h‖₁ (ρ + Δτ) plus 1e-4 rad for the held joints' coupling (they move by less than 1 mm, 1e-4 rad).",
        format_number(step, 3),
        format_number(kp[0], 4),
        format_number(kp[1], 4),
        format_number(pred.load_l1_norm, 4),
    ));
    let mut full = Panel::new(
        "rpr3 joint 3: full arm and linear prediction",
        "t (s)",
        "θ3 − θ3(0) (rad)",
    );
    let mut gap_panel = Panel::new("full arm − linear prediction", "t (s)", "gap (rad)");
    let mut rows = Vec::new();
    let mut predicted_drawn = false;
    for p in ctx.plan.plants_for(SCENE) {
        let o = match ctx.runs.get(&Job::new(SCENE, p)) {
            Ok(o) => o,
            Err(e) => {
                doc.not_produced(&format!("{SCENE} on {}", plant_name(p)), &e);
                continue;
            }
        };
        let cmp = compare(&o.trace, &pred, &model, plant, q0[JOINT])?;
        if !predicted_drawn {
            full.series
                .push(Series::dashed("linear prediction", cmp.predicted.clone()));
            predicted_drawn = true;
        }
        full.series.push(Series::line(
            format!("full arm, {}", plant_name(p)),
            series::curve(&o.trace, |s| s.q[JOINT] - q0[JOINT]),
        ));
        gap_panel
            .series
            .push(Series::line(plant_name(p), cmp.gap.clone()));
        let bound = pred.load_l1_norm * (cmp.remainder + cmp.hold_error) + 1e-4;
        rows.push(vec![
            Cell::text(plant_name(p)),
            Cell::Num(cmp.max_gap, 3),
            Cell::Num(cmp.remainder, 3),
            Cell::Num(cmp.hold_error, 3),
            Cell::Num(bound, 3),
            Cell::Num(cmp.final_error, 3),
        ]);
        doc.check(
            &format!(
                "{SCENE} on {}: full arm against the linear prediction",
                plant_name(p)
            ),
            Basis::Theory,
            cmp.max_gap,
            "rad",
            &format!("≤ ‖h‖₁ (ρ + Δτ) + 1e-4 = {}", format_number(bound, 3)),
            cmp.max_gap <= bound,
        );
    }
    doc.table(
        &[
            "plant",
            "max |gap| (rad)",
            "ρ (N m)",
            "Δτ (N m)",
            "bound (rad)",
            "θ3 error at the end (rad)",
        ],
        &rows,
    );
    doc.figure(
        Figure::new(
            "joint_seed002_pid.png",
            vec![lin, full.hline("step", step), gap_panel.hline("0", 0.0)],
        ),
        "rpr3 joint 3 (seed 002 §II.5): the P, PD and PID closed loops' unit-step responses (the PD loop of the seed's joint 1, J = m2 l2², K = 0, dashed), the scene's step on the full arm on each plant beside the linear prediction, and their difference.",
    );
    Ok(())
}

/// Seed 002's own joint: joint 1 with joint 2 locked, J = m2 l2², B = K = 0 (§II.5.a).
pub struct SeedJoint {
    /// m2, kg (rpr3's link 2).
    pub m2: f64,
    /// l2, m (the seed's link length).
    pub l2: f64,
    /// J = m2 l2², B = K = 0.
    pub plant: JointPlant,
    /// The laws with joint 3's gains scaled by J / J3 (the seed gives no gains), so that each
    /// loop has the poles joint 3's would have without K.
    pub laws: Vec<(&'static str, JointLaw)>,
}

/// The seed's link length l2, m (seed 002 §II.1).
pub const SEED_L2: f64 = 0.3;

fn seed_joint(
    model: &crate::multibody::Model,
    joint3: &JointPlant,
    laws: &[(&'static str, JointLaw)],
) -> Result<SeedJoint, String> {
    let m2 = model
        .bodies
        .get(1)
        .map(|b| b.inertia.mass)
        .ok_or("rpr3 has no link 2")?;
    let inertia = m2 * SEED_L2 * SEED_L2;
    let r = inertia / joint3.inertia;
    let laws = laws
        .iter()
        .map(|(label, law)| {
            let scaled = match *law {
                JointLaw::P { kp } => JointLaw::P { kp: kp * r },
                JointLaw::Pd { kp, kd } => JointLaw::Pd {
                    kp: kp * r,
                    kd: kd * r,
                },
                JointLaw::Pid { kp, kd, ki } => JointLaw::Pid {
                    kp: kp * r,
                    kd: kd * r,
                    ki: ki * r,
                },
            };
            (*label, scaled)
        })
        .collect();
    Ok(SeedJoint {
        m2,
        l2: SEED_L2,
        plant: JointPlant {
            joint: 0,
            posture: joint3.posture.clone(),
            inertia,
            damping: 0.0,
            gravity_stiffness: 0.0,
            gravity_load: 0.0,
        },
        laws,
    })
}

/// θ(t) of J θ̈ + B θ̇ + K θ = u under `law` acting on e = 1 − θ (a unit step of θ_d at t = 0),
/// integrated with RK4 at `h` up to `t_end`, from rest. The step's derivative through K_d is an
/// impulse: it starts θ̇ at K_d / J.
pub fn simulate_loop(j: f64, b: f64, k: f64, law: JointLaw, t_end: f64, h: f64) -> Vec<(f64, f64)> {
    let (kp, kd, ki) = match law {
        JointLaw::P { kp } => (kp, 0.0, 0.0),
        JointLaw::Pd { kp, kd } => (kp, kd, 0.0),
        JointLaw::Pid { kp, kd, ki } => (kp, kd, ki),
    };
    // x = (θ, θ̇, ∫e).
    let f = |x: [f64; 3]| {
        let e = 1.0 - x[0];
        let u = kp * e - kd * x[1] + ki * x[2];
        [x[1], (u - b * x[1] - k * x[0]) / j, e]
    };
    let mut x = [0.0, kd / j, 0.0];
    let n = (t_end / h).round() as usize;
    let mut out = Vec::with_capacity(n + 1);
    out.push((0.0, x[0]));
    let axpy = |x: [f64; 3], d: [f64; 3], a: f64| std::array::from_fn(|i| x[i] + a * d[i]);
    for step in 1..=n {
        let k1 = f(x);
        let k2 = f(axpy(x, k1, h / 2.0));
        let k3 = f(axpy(x, k2, h / 2.0));
        let k4 = f(axpy(x, k3, h));
        x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        out.push((step as f64 * h, x[0]));
    }
    out
}

/// The angular frequency of an oscillation about 1, from the mean spacing of its crossings of 1
/// (half periods), rad/s; `None` with fewer than three crossings.
pub fn oscillation_frequency(y: &[(f64, f64)]) -> Option<f64> {
    let crossings: Vec<f64> = y
        .windows(2)
        .filter(|w| (w[0].1 - 1.0) * (w[1].1 - 1.0) < 0.0)
        .map(|w| w[0].0 + (1.0 - w[0].1) / (w[1].1 - w[0].1) * (w[1].0 - w[0].0))
        .collect();
    if crossings.len() < 3 {
        return None;
    }
    let half = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    Some(std::f64::consts::PI / half)
}

/// The P loop of a joint with inertia `j_sim`, simulated for 2 s, against the undamped
/// oscillation at √(K_p / J) that theory gives for `j_theory`: (measured ω, relative gap).
pub fn p_oscillation_gap(j_sim: f64, j_theory: f64, kp: f64) -> (f64, f64) {
    let y = simulate_loop(j_sim, 0.0, 0.0, JointLaw::P { kp }, 2.0, 1e-5);
    let want = (kp / j_theory).sqrt();
    let w = oscillation_frequency(&y).unwrap_or(f64::NAN);
    (w, ((w - want) / want).abs())
}

fn write_seed_joint(doc: &mut Document, seed: &SeedJoint) -> Result<(), String> {
    let j = seed.plant.inertia;
    doc.paragraph(&format!(
        "**The seed's own joint.** Seed 002 closes its loops around joint 1 of the R-P arm with joint 2 locked and I₁z = 0: J = m2 l2² = {} × {}² = {} kg m² (m2 = rpr3's link 2, l2 the seed's), B = K = 0. The seed gives no gains; these are joint 3's scaled by J/J3, so each loop has the poles joint 3's would have without K. Under P alone J s² + K_p has its poles at ±i√(K_p/J): the loop is marginally stable and oscillates between 0 and 2 for ever. Under PD and PID K = 0 leaves no steady-state error. The loops are also integrated directly (RK4, 10 µs; the step of θ_d through K_d s is the impulse that starts θ̇ at K_d/J) and compared with the transfer functions.",
        format_number(seed.m2, 3),
        format_number(seed.l2, 3),
        format_number(j, 4),
    ));
    let mut rows = Vec::new();
    for (label, law) in &seed.laws {
        let lp = seed
            .plant
            .close(*law)
            .map_err(|e| format!("seed's {label} loop: {e}"))?;
        let (poles, wz) = modes_text(&lp);
        let (kp, kd, ki) = match *law {
            JointLaw::P { kp } => (kp, 0.0, 0.0),
            JointLaw::Pd { kp, kd } => (kp, kd, 0.0),
            JointLaw::Pid { kp, kd, ki } => (kp, kd, ki),
        };
        let t_end = 3.0;
        let y = simulate_loop(j, 0.0, 0.0, *law, t_end, 1e-5);
        let measured = match law {
            JointLaw::P { kp } => {
                let (w, rel) = p_oscillation_gap(j, j, *kp);
                let want = (kp / j).sqrt();
                doc.check(
                    &format!("seed 002 joint 1 (J = m2 l2², K = 0) under P: oscillation at √(K_p/J) = {} rad/s", format_number(want, 4)),
                    Basis::Theory,
                    rel,
                    "rel.",
                    "≤ 1e-3",
                    rel <= 1e-3,
                );
                // Undamped: the last second still swings to 2 (its peak equals the first).
                let late_peak = y
                    .iter()
                    .filter(|(t, _)| *t >= t_end - 1.0)
                    .map(|p| p.1)
                    .fold(f64::NEG_INFINITY, f64::max);
                doc.check(
                    "seed 002 joint 1 under P: peak θ/θ_d in the last second (undamped: 2)",
                    Basis::Theory,
                    late_peak,
                    "",
                    "2 ± 1e-3",
                    (late_peak - 2.0).abs() <= 1e-3,
                );
                format!(
                    "ω = {} rad/s, late peak {}",
                    format_number(w, 5),
                    format_number(late_peak, 4)
                )
            }
            _ => {
                let gap = y
                    .iter()
                    .step_by(100)
                    .map(|(t, v)| lp.reference.step(*t).map(|w| (v - w).abs()))
                    .collect::<Result<Vec<f64>, LtiError>>()
                    .map_err(|e| format!("seed's {label} step response: {e}"))?
                    .into_iter()
                    .fold(0.0, f64::max);
                let end = y.last().map_or(f64::NAN, |p| p.1);
                doc.check(
                    &format!("seed 002 joint 1 under {label}: integrated θ(t) against the closed loop's step response"),
                    Basis::Theory,
                    gap,
                    "",
                    "≤ 1e-6",
                    gap <= 1e-6,
                );
                doc.check(
                    &format!("seed 002 joint 1 under {label}: e = 1 − θ at {} s (K = 0: no steady-state error)", format_number(t_end, 2)),
                    Basis::Theory,
                    (1.0 - end).abs(),
                    "",
                    "≤ 1e-3",
                    (1.0 - end).abs() <= 1e-3,
                );
                format!(
                    "θ({} s) = {}, max gap to the TF {}",
                    format_number(t_end, 2),
                    format_number(end, 6),
                    format_number(gap, 2)
                )
            }
        };
        rows.push(vec![
            Cell::text(*label),
            Cell::Text(format!(
                "{}, {}, {}",
                format_number(kp, 4),
                format_number(kd, 4),
                format_number(ki, 4)
            )),
            Cell::Text(poles),
            Cell::Text(wz),
            result_cell(&lp.step_error),
            Cell::Text(measured),
        ]);
    }
    doc.table(
        &[
            "law",
            "K_p, K_d, K_i",
            "poles (1/s)",
            "ω_n (rad/s) / ζ",
            "e_ss to a unit step",
            "integrated",
        ],
        &rows,
    );
    Ok(())
}

/// A run set beside the prediction.
pub struct Comparison {
    /// (t, predicted deviation of joint 3 from its start), rad.
    pub predicted: Vec<(f64, f64)>,
    /// (t, measured minus predicted deviation), rad.
    pub gap: Vec<(f64, f64)>,
    /// Largest |gap|, rad.
    pub max_gap: f64,
    /// ρ, N m.
    pub remainder: f64,
    /// Δτ, N m.
    pub hold_error: f64,
    /// q_ref − q of joint 3 at the last sample, rad.
    pub final_error: f64,
}

/// Compares joint 3 of `trace` with `pred` (see the section's text for ρ and Δτ).
pub fn compare(
    trace: &Trace,
    pred: &crate::lti::joint_model::HoldStepPrediction,
    model: &crate::multibody::Model,
    plant: &JointPlant,
    start: f64,
) -> Result<Comparison, String> {
    let mut predicted = Vec::with_capacity(trace.samples.len());
    let mut gap = Vec::with_capacity(trace.samples.len());
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for s in &trace.samples {
        let d = pred
            .deviation(s.t)
            .map_err(|e| format!("prediction at t = {}: {e}", s.t))?;
        let actual = s.q[JOINT] - start;
        lo = lo.min(actual);
        hi = hi.max(actual);
        predicted.push((s.t, d));
        gap.push((s.t, actual - d));
    }
    let max_gap = gap.iter().map(|(_, g)| g.abs()).fold(0.0, f64::max);
    // The last sample's τ is not applied over any step (a run's final sample), so it is left out.
    let applied = &trace.samples[..trace.samples.len().saturating_sub(1)];
    let hold_error = applied
        .windows(2)
        .map(|w| (w[1].tau[JOINT] - w[0].tau[JOINT]).abs())
        .fold(0.0, f64::max);
    let final_error = trace
        .samples
        .last()
        .map_or(f64::NAN, |s| s.q_ref[JOINT] - s.q[JOINT]);
    Ok(Comparison {
        predicted,
        gap,
        max_gap,
        remainder: plant.gravity_remainder(model, lo, hi),
        hold_error,
        final_error,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The P-loop check of the seed's joint passes with J = m2 l2² and fails when the loop is
    /// simulated with a 20 % larger inertia.
    #[test]
    fn the_p_oscillation_check_fails_with_a_wrong_inertia() {
        let j = 0.5 * SEED_L2 * SEED_L2;
        let (_, rel) = p_oscillation_gap(j, j, 33.4);
        assert!(rel <= 1e-3, "{rel}");
        let (_, rel) = p_oscillation_gap(1.2 * j, j, 33.4);
        assert!(rel > 1e-3, "{rel}");
    }

    /// The integrated PD loop equals the transfer function's step response (the check's two
    /// sides), and a wrong K_d in the simulation breaks it.
    #[test]
    fn the_pd_loop_check_fails_with_a_wrong_kd() {
        let plant = JointPlant {
            joint: 0,
            posture: vec![0.0],
            inertia: 0.045,
            damping: 0.0,
            gravity_stiffness: 0.0,
            gravity_load: 0.0,
        };
        let law = JointLaw::Pd { kp: 33.4, kd: 1.34 };
        let lp = plant.close(law).unwrap();
        let gap = |y: Vec<(f64, f64)>| {
            y.iter()
                .step_by(100)
                .map(|(t, v)| (v - lp.reference.step(*t).unwrap()).abs())
                .fold(0.0, f64::max)
        };
        assert!(gap(simulate_loop(0.045, 0.0, 0.0, law, 1.0, 1e-5)) <= 1e-6);
        let wrong = JointLaw::Pd { kp: 33.4, kd: 2.0 };
        assert!(gap(simulate_loop(0.045, 0.0, 0.0, wrong, 1.0, 1e-5)) > 1e-6);
    }
}
