//! Report section 1: kinematics. DH tables against the URDF ([`super::kinematics_dh`]), IK round
//! trips, the seeds' Jacobians ([`super::kinematics_jacobian`]), rpr3's workspace and singular
//! curves (checked in [`super::kinematics_singular`]), seed 002's world.

use super::document::{Basis, Cell, Document};
use super::plot::{Figure, Panel, Series};
use super::series::DEG;
use super::{Context, SplitMix};
use crate::analytic::{closed_form_ik, singularities};
use crate::kinematics::{ee_position, forward_kinematics, frame_pose};
use crate::multibody::Data;
use crate::multibody::Model;
use crate::scene::ObjectConfig;
use crate::task::det_jv;
use nalgebra::{Point3, Vector3};

/// Writes section 1 (kinematics): DH tables against the URDF, IK round trips, rpr3's workspace and
/// singular curves. It needs no runs.
pub fn write(ctx: &Context, doc: &mut Document) {
    doc.heading(2, "1. Kinematics");
    super::kinematics_dh::write(ctx, doc);
    ik_round_trips(ctx, doc);
    super::kinematics_jacobian::write(ctx, doc);
    let part = rpr3_singularities(ctx, doc);
    doc.produced("rpr3 workspace and singular configurations", part);
    let part = seed_002_world(ctx, doc);
    doc.produced("Seed 002's world", part);
}

/// The robot drawn as a polyline, base frame: for each joint its anchor on the parent (where a
/// slide starts) and its child's origin (where it ends), then the tool tip.
pub fn arm_points(model: &Model, data: &mut Data, q: &[f64]) -> Vec<Vector3<f64>> {
    forward_kinematics(model, data, q);
    let ee_body = model.frames[model.ee_frame].body;
    let mut pts = vec![Vector3::zeros()];
    for j in model.chain_to(ee_body) {
        let joint = &model.joints[j];
        let parent = joint
            .parent
            .map_or_else(nalgebra::Isometry3::identity, |p| data.body_pose[p]);
        pts.push((parent * joint.placement).translation.vector);
        pts.push(data.body_pose[j].translation.vector);
    }
    pts.push(frame_pose(model, data, model.ee_frame).translation.vector);
    pts
}

/// Each visual shape of the robot as a segment along its long axis, base frame: a drawing of the
/// links as built (a column, a slide, a bar) rather than lines between joint origins.
pub fn link_segments(model: &Model, data: &mut Data, q: &[f64]) -> Vec<[Vector3<f64>; 2]> {
    use crate::multibody::{GeometryRole, Shape};
    forward_kinematics(model, data, q);
    model
        .geometries
        .iter()
        .filter(|g| g.role == GeometryRole::Visual)
        .filter_map(|g| {
            let (axis, half) = match &g.shape {
                Shape::Box { size } => {
                    let k = size.imax();
                    (Vector3::ith(k, 1.0), 0.5 * size[k])
                }
                Shape::Cylinder { length, .. } | Shape::Capsule { length, .. } => {
                    (Vector3::z(), 0.5 * length)
                }
                Shape::Sphere { .. } | Shape::Mesh { .. } => return None,
            };
            let pose = frame_pose(model, data, g.frame) * g.origin;
            let a = pose * Point3::from(-axis * half);
            let b = pose * Point3::from(axis * half);
            Some([a.coords, b.coords])
        })
        .collect()
}

fn ik_round_trips(ctx: &Context, doc: &mut Document) {
    doc.heading(3, "Inverse kinematics round trips");
    doc.source(
        "seed 000 §4 (elbow up and down), seed 001 (inverse kinematics), seed 002 (IK code)",
    );
    let n = ctx.plan.samples(1000);
    doc.paragraph(&format!("For {n} random configurations q inside the limits: x = FK(q), every closed-form branch q' = IK(x), and the distance |FK(q') − x|; 'recovered' counts how often q itself is among the branches (to 1e-9)."));
    let mut rows = Vec::new();
    let mut panels = Vec::new();
    for name in ["planar2", "scara3", "rpr3"] {
        let model = match ctx.plan.robot(name) {
            Ok(m) => m,
            Err(e) => {
                doc.not_produced(&format!("{name} IK round trips"), &e);
                continue;
            }
        };
        let mut rng = SplitMix::new(3);
        let mut data = Data::new(&model);
        let (mut worst, mut recovered, mut branches) = (0.0f64, 0usize, (usize::MAX, 0usize));
        let mut failures = 0;
        for _ in 0..n {
            let q = rng.configuration(&model);
            let x = ee_position(&model, &mut data, &q);
            match closed_form_ik(&model, &x) {
                Ok(sols) => {
                    branches = (branches.0.min(sols.len()), branches.1.max(sols.len()));
                    let mut found = false;
                    for s in &sols {
                        worst = worst.max((ee_position(&model, &mut data, s) - x).norm());
                        let same = s.iter().zip(&q).all(|(a, b)| angle_gap(*a, *b) < 1e-9);
                        found |= same;
                    }
                    recovered += usize::from(found);
                }
                Err(_) => failures += 1,
            }
        }
        rows.push(vec![
            Cell::text(name),
            Cell::Num(n as f64, 4),
            Cell::text(format!("{}–{}", branches.0.min(branches.1), branches.1)),
            Cell::Num(worst, 2),
            Cell::Num(100.0 * recovered as f64 / n as f64, 4),
            Cell::Num(failures as f64, 1),
        ]);
        doc.check_at_most(
            &format!("{name}: IK round trip |FK(IK(x)) − x|"),
            Basis::Theory,
            worst,
            "m",
            1e-10,
        );
        doc.check(
            &format!("{name}: the original q is among the IK branches"),
            Basis::Theory,
            100.0 * recovered as f64 / n as f64,
            "%",
            "= 100 %",
            recovered == n,
        );
        match branch_panel(name, &model) {
            Ok(p) => panels.push(p),
            Err(e) => doc.not_produced(&format!("{name} IK branch drawing"), &e),
        }
    }
    doc.table(
        &[
            "robot",
            "configurations",
            "branches",
            "max |FK(IK(x)) − x| (m)",
            "recovered (%)",
            "IK errors",
        ],
        &rows,
    );
    doc.figure(
        Figure::new("kinematics_ik_branches.png", panels),
        "Every IK branch for one target per robot, drawn through the joint origins to the tool tip (planar2 in its x–z plane, scara3 and rpr3 from the top).",
    );
}

/// Distance between two joint values, modulo 2π (a revolute joint at ±π is the same pose).
fn angle_gap(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * std::f64::consts::PI);
    d.min(2.0 * std::f64::consts::PI - d).min((a - b).abs())
}

fn branch_panel(name: &str, model: &Model) -> Result<Panel, String> {
    let mut data = Data::new(model);
    let q0: Vec<f64> = match name {
        "planar2" => vec![30f64.to_radians(), -60f64.to_radians()],
        "scara3" => vec![0.4, 1.2, 0.1],
        _ => vec![0.6, 0.3, 0.8],
    };
    let target = ee_position(model, &mut data, &q0);
    let sols = closed_form_ik(model, &target).map_err(|e| e.to_string())?;
    // planar2 moves in x–z; the others are drawn from above (x–y).
    let (a, b, plane) = if name == "planar2" {
        (0, 2, "z (m)")
    } else {
        (0, 1, "y (m)")
    };
    let mut panel = Panel::new(format!("{name}: {} branch(es)", sols.len()), "x (m)", plane);
    panel.equal_aspect = true;
    for (k, s) in sols.iter().enumerate() {
        let pts = arm_points(model, &mut data, s);
        let label = format!(
            "branch {}: ({})",
            k + 1,
            s.iter()
                .zip(&model.joints)
                .map(|(v, j)| match j.kind {
                    crate::multibody::JointKind::Prismatic => format!("{v:.3} m"),
                    _ => format!("{:.1}°", v * DEG),
                })
                .collect::<Vec<_>>()
                .join(", ")
        );
        panel.series.push(Series::line(
            label,
            pts.iter().map(|p| (p[a], p[b])).collect(),
        ));
    }
    panel
        .series
        .push(Series::points("target", vec![(target[a], target[b])]));
    Ok(panel)
}

fn rpr3_singularities(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(3, "rpr3: workspace and singular configurations");
    doc.source("seed 002 (geometric Jacobian and singularities)");
    let model = ctx.plan.robot("rpr3")?;
    let conditions = singularities(&model).map_err(|e| e.to_string())?;
    doc.paragraph("det J_v of the position Jacobian factors into the conditions below (armlab's angles; seed 002's θ3 is ours + 90°). Seed 002 (II.2.f) derives det J_v = −c3 l3 l2 − c3 l3 d2 − c3² l3² = −c3 l3 (l2 + d2 + l3 c3) and concludes \"singularities configuration for c3 = π/2\": it keeps the first factor and drops the second, l2 + d2 + l3 c3 = 0, which is `l2 + d2 - l3 sin(theta3) = 0` in armlab's angle (the tip on the θ1 axis). The seed states no slide range. On that curve d2 = l3 sin θ3 − l2 ≤ l3 − l2 = −0.1 m, below armlab's slide limit d2 ≥ 0 (urdf/rpr3.urdf), so armlab's arm does not reach it within its limits; the figure extends d2 past its limits to show the curve.");
    let rows: Vec<Vec<Cell>> = conditions
        .iter()
        .map(|c| {
            vec![
                Cell::text(format!("`{}`", c.equation)),
                Cell::text(if c.within_limits { "yes" } else { "no" }),
                Cell::text(&c.description),
            ]
        })
        .collect();
    doc.table(
        &["condition", "reached within the limits", "meaning"],
        &rows,
    );

    let (d2, t3) = (&model.joints[1], &model.joints[2]);
    let (d_lo, d_hi) = (d2.lower - 0.5, d2.upper + 0.2);
    let grid = if ctx.plan.quick { 120 } else { 400 };
    let th = |k: usize| -std::f64::consts::PI + 2.0 * std::f64::consts::PI * k as f64 / grid as f64;
    let dv = |k: usize| d_lo + (d_hi - d_lo) * k as f64 / grid as f64;
    // Zero sets of det J_v and of each condition: grid cells across which the sign changes.
    let mut joint_panel = Panel::new(
        "rpr3: det J_v = 0 in (d2, θ3), θ1 = 0",
        "d2 (m)",
        "θ3 (deg)",
    )
    .vline("d2 lower limit", d2.lower)
    .vline("d2 upper limit", d2.upper);
    // One evaluation per grid node, of det J_v and of each condition's residual.
    let on_grid = |f: &dyn Fn(&[f64]) -> f64| -> Vec<Vec<f64>> {
        (0..=grid)
            .map(|i| (0..=grid).map(|k| f(&[0.0, dv(i), th(k)])).collect())
            .collect()
    };
    let dets = on_grid(&|q| det_jv(&model, q).unwrap_or(f64::NAN));
    for c in conditions.iter() {
        let r = on_grid(&|q| c.residual(q));
        let mut pts = Vec::new();
        for i in 0..grid {
            for k in 0..grid {
                // A sign change towards a neighbour: the condition's zero set crosses this cell.
                if r[i][k] * r[i + 1][k] <= 0.0 || r[i][k] * r[i][k + 1] <= 0.0 {
                    pts.push((dv(i), th(k) * DEG));
                }
            }
        }
        joint_panel
            .series
            .push(Series::points(c.equation.clone(), pts));
    }
    let largest = dets.iter().flatten().fold(0.0f64, |a, b| a.max(b.abs()));
    let det_zero: Vec<(f64, f64)> = dets
        .iter()
        .enumerate()
        .flat_map(|(i, row)| {
            row.iter()
                .enumerate()
                .filter(|(_, d)| d.abs() < 0.01 * largest)
                .map(move |(k, _)| (dv(i), th(k) * DEG))
        })
        .collect();
    singular_curve_checks(ctx, doc, &model);
    joint_panel.series.insert(
        0,
        Series::points("|det J_v| < 1 % of its largest value", det_zero),
    );

    // Workspace from the side (θ1 = 0): every reachable tip position in the arm's plane.
    let mut data = Data::new(&model);
    let (mut reach, mut near) = (Vec::new(), Vec::new());
    let m = if ctx.plan.quick { 60 } else { 160 };
    for i in 0..=m {
        for k in 0..=m {
            let q = [
                std::f64::consts::FRAC_PI_2,
                d2.lower + (d2.upper - d2.lower) * i as f64 / m as f64,
                t3.lower.max(-std::f64::consts::PI)
                    + (t3.upper.min(std::f64::consts::PI) - t3.lower.max(-std::f64::consts::PI))
                        * k as f64
                        / m as f64,
            ];
            let p = ee_position(&model, &mut data, &q);
            let singular = conditions.iter().any(|c| c.residual(&q).abs() < 0.01);
            if singular {
                near.push((p.x, p.z));
            } else {
                reach.push((p.x, p.z));
            }
        }
    }
    let mut ws = Panel::new("rpr3 workspace at θ1 = 90° (side)", "x (m)", "z (m)")
        .with(Series::points("reachable tip positions", reach))
        .with(Series::points("within 0.01 of a singular condition", near));
    ws.equal_aspect = true;
    doc.figure(
        Figure::new("kinematics_rpr3_singularities.png", vec![ws, joint_panel]),
        "rpr3: reachable tip positions in the arm's plane with the near-singular ones marked (left); the zero sets of det J_v and of its factors in joint space, the slide's limits dashed (right).",
    );
    Ok(())
}

/// armlab's det J_v on points of each singular curve solved in closed form with the seed's
/// lengths, and off both curves against the seed's closed form (src/report/kinematics_singular.rs).
fn singular_curve_checks(ctx: &Context, doc: &mut Document, model: &Model) {
    use super::kinematics_singular::{curves, OFF_CURVE, SINGULAR_TOL};
    let n = ctx.plan.samples(1000);
    let m = curves(model, 0.3, 0.2, n);
    doc.paragraph(&format!("Each condition solved in closed form with the seed's l2 = 0.3 m, l3 = 0.2 m at {n} points (θ3 = 0 or π with θ1, d2 random; θ3, θ1 random with d2 = l3 sin θ3 − l2), and det J_v from armlab's geometric Jacobian there, relative to its median |det J_v| = {} m² over random configurations inside the limits: largest {} on sin θ3 = 0 and {} on l2 + d2 − l3 sin θ3 = 0. Off both curves (|sin θ3| ≥ {OFF_CURVE}, |l2 + d2 − l3 sin θ3| ≥ {OFF_CURVE} m, {n} configurations inside the limits) armlab's det J_v differs from the seed's closed form −c3 l3 l2 − c3 l3 d2 − c3² l3² (c3 = cos(θ3 + 90°)) by at most {} of the median, and its smallest magnitude is {} of the median.", super::document::format_number(m.typical, 4), super::document::format_number(m.on_first, 2), super::document::format_number(m.on_second, 2), super::document::format_number(m.off_closed_form, 2), super::document::format_number(m.off_smallest, 3)));
    doc.check_at_most(
        &format!("rpr3: det J_v on sin θ3 = 0 (the seed's c3 = 0), relative to the median |det J_v| ({n} points)"),
        Basis::Theory,
        m.on_first,
        "",
        SINGULAR_TOL,
    );
    doc.check_at_most(
        &format!("rpr3: det J_v on l2 + d2 − l3 sin θ3 = 0 (the factor seed 002 dropped), relative to the median |det J_v| ({n} points)"),
        Basis::Theory,
        m.on_second,
        "",
        SINGULAR_TOL,
    );
    doc.check_at_most(
        &format!("rpr3: det J_v off the singular curves = seed 002's closed form (II.2.f), relative to the median ({n} configurations)"),
        Basis::Seed,
        m.off_closed_form,
        "",
        SINGULAR_TOL,
    );
    // |det J_v| = l3 |sin θ3| |ρ| ≥ l3 · 0.1² = 0.002 m² there (less a rounding margin).
    let bound = (1.0 - 1e-9) * 0.2 * OFF_CURVE * OFF_CURVE / m.typical;
    doc.check(
        &format!("rpr3: det J_v off the singular curves is not zero: smallest |det J_v| relative to the median ({n} configurations)"),
        Basis::Theory,
        m.off_smallest,
        "",
        &format!("≥ {}", super::document::format_number(bound, 2)),
        m.off_smallest >= bound,
    );
}

fn seed_002_world(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(3, "Seed 002's world");
    doc.source("seed 002 (world layout: base, table, cube)");
    let scene = ctx.plan.scene("rpr3_world")?;
    let model = ctx.plan.robot("rpr3")?;
    let base = crate::run::base_pose(scene);
    let mut data = Data::new(&model);
    let arm: Vec<Vector3<f64>> = arm_points(&model, &mut data, &scene.robot.q0)
        .iter()
        .map(|p| (base * Point3::from(*p)).coords)
        .collect();
    let links: Vec<[Vector3<f64>; 2]> = link_segments(&model, &mut data, &scene.robot.q0)
        .iter()
        .map(|[a, b]| {
            [
                (base * Point3::from(*a)).coords,
                (base * Point3::from(*b)).coords,
            ]
        })
        .collect();
    let mut top = Panel::new("seed 002's world from the top", "x (m)", "y (m)");
    let mut side = Panel::new("seed 002's world from the side", "x (m)", "z (m)");
    top.equal_aspect = true;
    side.equal_aspect = true;
    for (i, o) in scene.objects.iter().enumerate() {
        let (label, outline_top, outline_side) = object_outlines(i, o);
        top.series.push(Series::line(label.clone(), outline_top));
        side.series.push(Series::line(label, outline_side));
    }
    let project = |f: fn(&Vector3<f64>) -> (f64, f64)| -> Vec<[(f64, f64); 2]> {
        links.iter().map(|[a, b]| [f(a), f(b)]).collect()
    };
    top.series.push(Series::segments(
        "rpr3 links at q0",
        project(|p| (p.x, p.y)),
    ));
    side.series.push(Series::segments(
        "rpr3 links at q0",
        project(|p| (p.x, p.z)),
    ));
    let tip = arm.last().copied().unwrap_or_default();
    doc.paragraph(&format!(
        "The robot stands at ({}) with q0 = ({}); its tool tip is at ({:.3}, {:.3}, {:.3}) m.",
        scene
            .robot
            .base
            .iter()
            .map(|v| format!("{v}"))
            .collect::<Vec<_>>()
            .join(", "),
        scene
            .robot
            .q0
            .iter()
            .map(|v| format!("{v:.4}"))
            .collect::<Vec<_>>()
            .join(", "),
        tip.x,
        tip.y,
        tip.z
    ));
    doc.figure(
        Figure::new("kinematics_seed002_world.png", vec![top, side]),
        "scenes/rpr3_world.toml: table, cube and the rpr3 arm at its initial configuration, from the top and the side.",
    );
    Ok(())
}

/// A closed outline in a drawing plane.
type Outline = Vec<(f64, f64)>;

/// A box's outline from the top (x–y) and the side (x–z).
fn box_outlines(center: Vector3<f64>, size: Vector3<f64>) -> (Outline, Outline) {
    let h = size * 0.5;
    let rect = |cx: f64, cy: f64, hx: f64, hy: f64| {
        vec![
            (cx - hx, cy - hy),
            (cx + hx, cy - hy),
            (cx + hx, cy + hy),
            (cx - hx, cy + hy),
            (cx - hx, cy - hy),
        ]
    };
    (
        rect(center.x, center.y, h.x, h.y),
        rect(center.x, center.z, h.x, h.z),
    )
}

fn object_outlines(i: usize, o: &ObjectConfig) -> (String, Outline, Outline) {
    match o {
        ObjectConfig::Table(t) => {
            let size = Vector3::from(t.size);
            let center = Vector3::from(t.top_center) - Vector3::z() * (0.5 * size.z);
            let (a, b) = box_outlines(center, size);
            (format!("table (object {i})"), a, b)
        }
        ObjectConfig::Cube(c) => {
            let (a, b) = box_outlines(Vector3::from(c.center), Vector3::repeat(c.size));
            (format!("cube (object {i})"), a, b)
        }
        ObjectConfig::Wall(w) => {
            // Drawn as its rest point with a stub along the normal.
            let p = Vector3::from(w.point);
            let n = Vector3::from(w.normal).normalize() * 0.1;
            (
                format!("wall (object {i})"),
                vec![(p.x, p.y), (p.x + n.x, p.y + n.y)],
                vec![(p.x, p.z), (p.x + n.x, p.z + n.z)],
            )
        }
    }
}
