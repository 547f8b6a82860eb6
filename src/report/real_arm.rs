//! Report section: interaction control on real arms. Seed 001's three compliance
//! cases (K ≪ K_P, K = K_P, K ≫ K_P) on the Franka Panda with the 6-D pose task and a null-space
//! posture, against the same linear theory as section 4, with the tool's orientation error at
//! rest; the UR5's impedance and force scenes and the Panda's null-space scene beside them.

use super::document::{format_number, Basis, Cell, Document};
use super::interaction::{
    check_settled_force, contact_panels_along, scene_or_note, ForceTolerance, TAIL,
};
use super::plot::{Figure, Panel};
use super::runs::{plant_name, Job};
use super::theory::contact_equilibrium;
use super::Context;
use crate::record::Trace;
use crate::scene::Scene;
use crate::task::orientation::{from_rpy, from_wxyz, rotation_error};
use crate::task::Task;
use nalgebra::{Isometry3, UnitQuaternion};
use std::sync::Arc;

/// The analytic plant's plate is the theory's spring: 1 %, the bound the real-arm scenes were
/// specified with.
const ANALYTIC_TOLERANCE: f64 = 0.01;
/// rapier: 2 %, set when its contact was softer than declared; the table beside the checks
/// shows the gaps measured now.
const RAPIER_TOLERANCE: f64 = 0.02;
const TOLERANCE: ForceTolerance = ForceTolerance {
    rapier: RAPIER_TOLERANCE,
    analytic: ANALYTIC_TOLERANCE,
};
/// The specified bound on the tool's orientation error at rest while pressing, rad.
const ORIENTATION_BOUND: f64 = 1e-3;

const PANDA: [&str; 3] = [
    "panda_compliance_soft",
    "panda_compliance_equal",
    "panda_compliance_stiff",
];
const OTHERS: [&str; 2] = ["ur5_impedance", "ur5_force_pi"];

/// Writes section 6 (interaction control on real arms) from its runs; a part whose runs failed is
/// marked not produced.
pub fn write(ctx: &Context, doc: &mut Document) {
    doc.heading(2, "6. Interaction control on real arms");
    doc.source("seed 001 assignment 11's three stiffness cases on a Franka Panda (urdf/panda.urdf, 7 joints, Gaz et al. 2019 inertias) and impedance and force control on a UR5 (urdf/ur5.urdf, 6 joints), every law on the 6-D pose task; redundancy by Khatib's null space (docs/interaction_control.md)");
    doc.paragraph(&format!(
        "The laws are those of section 4 on the pose task (position and orientation, the orientation error the rotation vector log(R_d Rᵀ)); on the 7-joint Panda a joint posture runs in the null space N = I − Jᵀ J̄ᵀ. The equilibria do not depend on the arm: z = (K_P z_d + K z_r)/(K_P + K), f = K (z_r − z). Settled values are means over the last {TAIL} s; the orientation error is that of the last sample. Checks allow {} % on the analytic plant and {} % on rapier (its soft contact is in series with the plate); the orientation error at rest must stay within {} rad.",
        ANALYTIC_TOLERANCE * 100.0,
        RAPIER_TOLERANCE * 100.0,
        format_number(ORIENTATION_BOUND, 1)
    ));
    let mut rows = Vec::new();
    let mut force = Vec::new();
    let mut height = Vec::new();
    for name in PANDA.iter().chain(OTHERS.iter()) {
        if let Some((f, h)) = scene_rows(ctx, doc, name, &mut rows) {
            if PANDA.contains(name) {
                force.push(f);
                height.push(h);
            }
        }
    }
    force.extend(height);
    if !force.is_empty() {
        doc.figure(
            Figure::new("real_arm_panda_compliance.png", force),
            "The Panda's compliance control against plates with K ≪ K_P, K = K_P and K ≫ K_P: contact force (top) and tool height (bottom), theory dashed.",
        );
    }
    doc.table(
        &[
            "scene",
            "plant",
            "height (m)",
            "theory height (m)",
            "f_w (N)",
            "theory f_w (N)",
            "gap",
            "orientation error (rad)",
        ],
        &rows,
    );
    nullspace(ctx, doc);
}

/// R_d of a scene: `controller.orientation` or `orientation_rpy`.
fn orientation_of(scene: &Scene) -> Option<UnitQuaternion<f64>> {
    let c = &scene.controller;
    match (c.orientation, c.orientation_rpy) {
        (Some(q), _) => from_wxyz(q).ok(),
        (None, Some(rpy)) => from_rpy(rpy).ok(),
        _ => None,
    }
}

/// |log(R_d Rᵀ)| of the tool at the trace's last sample.
fn final_orientation_error(scene: &Scene, trace: &Trace, r_d: &UnitQuaternion<f64>) -> Option<f64> {
    let model =
        crate::robot::load_urdf(&scene.robot.urdf, &crate::robot::LoadOptions::default()).ok()?;
    let mut task = Task::pose(Arc::new(model), Some(Isometry3::identity()), 0.0).ok()?;
    let q = &trace.samples.last()?.q;
    let r = task.update(q, &vec![0.0; q.len()]).rotation;
    Some(rotation_error(r_d, &r).norm())
}

fn scene_rows(
    ctx: &Context,
    doc: &mut Document,
    name: &str,
    rows: &mut Vec<Vec<Cell>>,
) -> Option<(Panel, Panel)> {
    let scene = scene_or_note(ctx, doc, name)?;
    let Some(theory) = contact_equilibrium(scene) else {
        doc.not_produced(
            &format!("{name} theory"),
            "no linear-theory equilibrium for this scene",
        );
        return None;
    };
    let r_d = orientation_of(scene);
    let short = name.trim_start_matches("panda_");
    let lines = Some((theory.force, theory.height));
    let panels = contact_panels_along(ctx, name, short, &theory.normal, lines, |plant, run| {
        let tag = plant_name(plant);
        let settled = match run {
            Ok(s) => s,
            Err(e) => {
                doc.not_produced(&format!("{name} on {tag}"), &e);
                return;
            }
        };
        let (f_end, h_end) = (settled.force, settled.height);
        let gap = check_settled_force(doc, name, plant, f_end, theory.force, TOLERANCE);
        let e_rot = r_d
            .as_ref()
            .and_then(|r| final_orientation_error(scene, &settled.run.trace, r))
            .unwrap_or(f64::NAN);
        rows.push(vec![
            Cell::text(name),
            Cell::text(tag),
            Cell::Num(h_end, 6),
            Cell::Num(theory.height, 6),
            Cell::Num(f_end, 5),
            Cell::Num(theory.force, 5),
            Cell::Text(format!("{} %", format_number(100.0 * gap, 2))),
            Cell::Num(e_rot, 2),
        ]);
        doc.check_at_most(
            &format!("{name} on {tag}: tool orientation error at rest"),
            Basis::Theory,
            e_rot,
            "rad",
            ORIENTATION_BOUND,
        );
    });
    Some(panels)
}

/// The Panda's null-space scene: how far the tool moved while the posture moved.
fn nullspace(ctx: &Context, doc: &mut Document) {
    let name = "panda_nullspace";
    doc.heading(3, "Redundancy: a posture moved in the null space");
    let mut rows = Vec::new();
    for plant in ctx.plan.plants_for(name) {
        let Ok(o) = ctx.runs.get(&Job::new(name, plant)) else {
            doc.not_produced(
                &format!("{name} on {}", plant_name(plant)),
                "the run failed",
            );
            continue;
        };
        let (Some(first), Some(last)) = (o.trace.samples.first(), o.trace.samples.last()) else {
            continue;
        };
        let tool = o
            .trace
            .samples
            .iter()
            .map(|s| (s.ee - first.ee).norm())
            .fold(0.0f64, f64::max);
        let dq = last
            .q
            .iter()
            .zip(&first.q)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        let tag = plant_name(plant);
        rows.push(vec![Cell::text(tag), Cell::Num(tool, 2), Cell::Num(dq, 3)]);
        doc.check_at_most(
            &format!("{name} on {tag}: tool motion"),
            Basis::Theory,
            tool,
            "m",
            1e-4,
        );
        doc.check(
            &format!("{name} on {tag}: posture motion ‖Δq‖"),
            Basis::Theory,
            dq,
            "rad",
            "≥ 0.2",
            dq >= 0.2,
        );
    }
    doc.paragraph("Operational-space inverse dynamics holds the Panda's tool pose while the posture target swings joints 1 and 3 by ±0.5 rad over 2 s; the posture torque acts through N only.");
    doc.table(
        &["plant", "max tool motion (m)", "‖Δq‖ at the end (rad)"],
        &rows,
    );
}
