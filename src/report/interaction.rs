//! Report section 4: operational-space and interaction control (seed 001 assignments 9–15),
//! each contact run against the linear theory's equilibrium.

use super::document::{format_number, Basis, Cell, Document};
use super::plot::{Figure, Panel, Series};
use super::runs::{plant_name, Job};
use super::series;
use super::theory::{contact_equilibrium, ContactEquilibrium};
use super::Context;
use crate::scene::{PlantKind, Scene};

/// Window over which settled values are averaged, s.
pub(super) const TAIL: f64 = 0.2;
/// The contact budget: with armlab's contact defaults rapier adds ≈ 1.2e-7 m/N in series with a
/// plate (docs/contact.md), and its equilibria are within 0.5 % of theory.
pub(super) const RAPIER_FORCE_TOLERANCE: f64 = 0.005;
/// The analytic plant's plate is the theory's spring; what is left is the slowest mode not yet
/// settled at the end of the run (≤ 7e-4 measured).
pub(super) const ANALYTIC_FORCE_TOLERANCE: f64 = 1e-3;
const SECTION_TOLERANCE: ForceTolerance = ForceTolerance {
    rapier: RAPIER_FORCE_TOLERANCE,
    analytic: ANALYTIC_FORCE_TOLERANCE,
};

const FREE_SPACE: [(&str, &str); 2] = [
    (
        "scara3_os_pd",
        "assignment 9: operational-space PD + gravity compensation",
    ),
    (
        "scara3_os_inverse_dynamics",
        "assignment 10: operational-space inverse dynamics",
    ),
];
const COMPLIANCE: [&str; 3] = [
    "scara3_compliance_soft",
    "scara3_compliance_equal",
    "scara3_compliance_stiff",
];
const CONTACT: [(&str, &str); 9] = [
    (
        "scara3_compliance_rigid",
        "assignment 11: compliance control against the rigid wall",
    ),
    ("scara3_impedance", "assignment 12: impedance control"),
    ("scara3_admittance", "assignment 13: admittance control"),
    (
        "scara3_force_p",
        "assignment 14: force control with an inner position loop, P",
    ),
    (
        "scara3_force_pi",
        "assignment 14: force control with an inner position loop, PI, K_I = 20 (the faster variant)",
    ),
    (
        "scara3_force_pi_seed",
        "assignment 14: force control with an inner position loop, PI, the seed's K_I = 4 (10 s)",
    ),
    (
        "scara3_parallel",
        "assignment 15: parallel force/position control on the plate",
    ),
    (
        "scara3_parallel_rigid",
        "assignment 15: parallel force/position control on the rigid wall",
    ),
    (
        "scara3_cube_press",
        "the cube press: parallel control pressing the cube on the table with 5 N",
    ),
];

/// Writes section 4 (operational-space and interaction control) from its runs; a part whose runs
/// failed is marked not produced.
pub fn write(ctx: &Context, doc: &mut Document) {
    doc.heading(2, "4. Operational-space and interaction control");
    doc.source("seed 001 assignments 9–15 (operational-space PD and inverse dynamics, compliance, impedance, admittance, force control with an inner position loop, parallel force/position control), against a plate at z = 0.25 m");
    doc.paragraph(&format!(
        "f is the force the environment exerts on the robot and f_w = n · f the force the tool presses the surface with (n its outward normal); the height is the tool's coordinate along n. Settled values are means over the last {TAIL} s. The theory's equilibria (docs/interaction_control.md) are drawn dashed. rapier's checks allow {} % (its contact, stiff but not rigid, is in series with the plate's spring: docs/contact.md), the analytic plant's {}.",
        RAPIER_FORCE_TOLERANCE * 100.0,
        format_number(ANALYTIC_FORCE_TOLERANCE, 1)
    ));
    free_space(ctx, doc);
    let mut rows = Vec::new();
    doc.heading(3, "Compliance control: three plate stiffnesses");
    let mut force_panels = Vec::new();
    let mut height_panels = Vec::new();
    for name in COMPLIANCE {
        if let Some((f, h)) = contact_panels(ctx, doc, name, &mut rows) {
            force_panels.push(f);
            height_panels.push(h);
        }
    }
    force_panels.extend(height_panels);
    doc.figure(
        Figure::new("interaction_compliance_stiffness.png", force_panels),
        "Compliance control (assignment 11) against plates with K ≪ K_P, K = K_P and K ≫ K_P: contact force (top) and tool height (bottom), theory dashed.",
    );
    for (name, what) in CONTACT {
        let mut scratch = Vec::new();
        if let Some((f, h)) = contact_panels(ctx, doc, name, &mut scratch) {
            rows.append(&mut scratch);
            doc.figure(
                Figure::new(
                    format!("interaction_{}.png", name.trim_start_matches("scara3_")),
                    vec![h, f],
                ),
                &format!("{name} ({what}): tool height and contact force, theory dashed."),
            );
        }
    }
    let part = super::force_loop::write(ctx, doc);
    doc.produced("Seed 001 assignment 14 with the seed's K_I", part);
    doc.heading(3, "Settled values against theory");
    doc.table(
        &[
            "scene",
            "plant",
            "theory",
            "height (m)",
            "theory height (m)",
            "f_w (N)",
            "theory f_w (N)",
            "f_d (N)",
            "gap",
        ],
        &rows,
    );
}

fn free_space(ctx: &Context, doc: &mut Document) {
    doc.heading(3, "Operational-space motion control");
    let mut panels = Vec::new();
    let mut rows = Vec::new();
    for (name, what) in FREE_SPACE {
        for plant in ctx.plan.plants_for(name) {
            let Ok(o) = ctx.runs.get(&Job::new(name, plant)) else {
                continue;
            };
            let err = tracking_error(&o.trace);
            free_space_check(doc, name, plant, err);
            rows.push(vec![
                Cell::text(name),
                Cell::text(what),
                Cell::text(plant_name(plant)),
                Cell::Num(err.0, 3),
                Cell::Num(err.1, 3),
            ]);
            if plant == ctx.plan.plants_for(name)[0] {
                let mut p = Panel::new(
                    format!(
                        "{} ({})",
                        name.trim_start_matches("scara3_"),
                        plant_name(plant)
                    ),
                    "t (s)",
                    "ee position (m)",
                );
                for (axis, label) in ["x", "y", "z"].iter().enumerate() {
                    p.series
                        .push(Series::line(*label, series::ee(&o.trace, axis)));
                    if let Some(r) = series::extra(&o.trace, &format!("{label}_ref")) {
                        p.series.push(Series::dashed(format!("{label} ref"), r));
                    }
                }
                panels.push(p);
            }
        }
    }
    doc.paragraph("Assignment 9 (operational-space PD with gravity compensation) and 10 (operational-space inverse dynamics) in free space: the tool's position against its Cartesian reference.");
    doc.table(
        &[
            "scene",
            "reproduces",
            "plant",
            "max |x_ref − x| (m)",
            "final |x_ref − x| (m)",
        ],
        &rows,
    );
    doc.figure(
        Figure::new("interaction_operational_space.png", panels),
        "Operational-space PD + gravity compensation and inverse dynamics: ee position (solid) and reference (dashed).",
    );
}

/// What theory says of the free-space runs with an exact model: PD + gravity compensation comes
/// to rest on its target (e → 0), inverse dynamics started on its trajectory keeps e ≡ 0 up to
/// the controller's 1 ms hold (and, on rapier, its first-order integrator).
fn free_space_check(doc: &mut Document, name: &str, plant: PlantKind, (max, last): (f64, f64)) {
    let tag = plant_name(plant);
    if name == "scara3_os_pd" {
        doc.check_at_most(
            &format!(
                "{name} on {tag}: final distance to x_d = 0 (PD + exact gravity compensation)"
            ),
            Basis::Theory,
            last,
            "m",
            1e-6,
        );
    } else {
        let bound = match plant {
            PlantKind::Analytic => 5e-5,
            PlantKind::Rapier => 2e-4,
        };
        doc.check_at_most(
            &format!("{name} on {tag}: max distance to x_d on the trajectory = 0 (exact-model inverse dynamics, up to the 1 ms hold)"),
            Basis::Theory,
            max,
            "m",
            bound,
        );
    }
}

/// (max, final) distance between the ee and its Cartesian reference (the x/y/z_ref extras).
fn tracking_error(trace: &crate::record::Trace) -> (f64, f64) {
    let index = |k: &str| {
        trace
            .samples
            .first()?
            .extras
            .iter()
            .position(|(n, _)| n == k)
    };
    let (Some(ix), Some(iy), Some(iz)) = (index("x_ref"), index("y_ref"), index("z_ref")) else {
        return (f64::NAN, f64::NAN);
    };
    let gap = |s: &crate::record::Sample| {
        let r = nalgebra::Vector3::new(s.extras[ix].1, s.extras[iy].1, s.extras[iz].1);
        (r - s.ee).norm()
    };
    let max = trace.samples.iter().map(gap).fold(0.0, f64::max);
    (max, trace.samples.last().map_or(f64::NAN, gap))
}

/// One plant's run of a contact scene and where it settled along the surface normal n: the
/// contact force n·f and the tool height n·x, averaged over the last [`TAIL`] s.
pub(super) struct Settled<'a> {
    pub run: &'a crate::run::Finished,
    pub force: f64,
    pub height: f64,
}

/// The force and height panels of scene `name` along `normal` ("{short}: contact force", "{short}:
/// tool height"; `theory` = (force, height) lines where known; the analytic plant dashed), with
/// `each` called for every plant the scene ran on, with its [`Settled`] or why it has none.
pub(super) fn contact_panels_along<'a>(
    ctx: &'a Context,
    name: &str,
    short: &str,
    normal: &nalgebra::Vector3<f64>,
    theory: Option<(f64, f64)>,
    mut each: impl FnMut(PlantKind, Result<Settled<'a>, String>),
) -> (Panel, Panel) {
    let mut force = Panel::new(format!("{short}: contact force"), "t (s)", "f_w (N)");
    let mut height = Panel::new(
        format!("{short}: tool height"),
        "t (s)",
        "height along n (m)",
    );
    if let Some((f, h)) = theory {
        force.hlines.push(("theory f_w".into(), f));
        height.hlines.push(("theory height".into(), h));
    }
    for plant in ctx.plan.plants_for(name) {
        let run = match ctx.runs.get(&Job::new(name, plant)) {
            Ok(run) => run,
            Err(e) => {
                each(plant, Err(e));
                continue;
            }
        };
        let tag = plant_name(plant);
        let f = series::normal_force(&run.trace, normal);
        let h = series::curve(&run.trace, |s| normal.dot(&s.ee));
        if plant == PlantKind::Analytic {
            force.series.push(Series::dashed(tag, f));
            height.series.push(Series::dashed(tag, h));
        } else {
            force.series.push(Series::line(tag, f));
            height.series.push(Series::line(tag, h));
        }
        let settled = Settled {
            run,
            force: series::tail_mean(&run.trace, TAIL, |s| normal.dot(&s.force)),
            height: series::tail_mean(&run.trace, TAIL, |s| normal.dot(&s.ee)),
        };
        each(plant, Ok(settled));
    }
    (force, height)
}

/// How far a settled force may be from theory, relative, on each plant.
#[derive(Debug, Clone, Copy)]
pub(super) struct ForceTolerance {
    pub rapier: f64,
    pub analytic: f64,
}

impl ForceTolerance {
    fn on(&self, plant: PlantKind) -> f64 {
        match plant {
            PlantKind::Rapier => self.rapier,
            PlantKind::Analytic => self.analytic,
        }
    }
}

/// The scene `name` of the plan, or None with the reason noted as not produced.
pub(super) fn scene_or_note<'a>(
    ctx: &'a Context,
    doc: &mut Document,
    name: &str,
) -> Option<&'a Scene> {
    match ctx.plan.scene(name) {
        Ok(s) => Some(s),
        Err(e) => {
            doc.not_produced(name, &e);
            None
        }
    }
}

/// Checks a run's settled contact force against theory within the plant's tolerance; returns
/// the relative gap |f − f_theory| / |f_theory|.
pub(super) fn check_settled_force(
    doc: &mut Document,
    name: &str,
    plant: PlantKind,
    force: f64,
    theory: f64,
    tolerance: ForceTolerance,
) -> f64 {
    let gap = (force - theory).abs() / theory.abs();
    let tol = tolerance.on(plant);
    doc.check(
        &format!(
            "{name} on {}: settled contact force = theory ({} N)",
            plant_name(plant),
            format_number(theory, 5)
        ),
        Basis::Theory,
        gap,
        "rel.",
        &format!("≤ {}", format_number(tol, 1)),
        gap <= tol,
    );
    gap
}

/// How far a settled height may be from theory, m: rapier's contact adds ≈ 1.2e-7 m/N
/// (docs/contact.md), and the slowest runs (parallel control on the damped plate) are still
/// creeping by < 0.1 mm at their end; a wrong law or gain moves the height by ≥ 0.4 mm (K_P
/// 10 % off in compliance_soft; the P force law in place of PI, 1 mm).
pub(super) const HEIGHT_TOLERANCE: f64 = 1e-4;

/// Checks a run's settled height along n against theory within [`HEIGHT_TOLERANCE`].
fn check_settled_height(
    doc: &mut Document,
    name: &str,
    plant: PlantKind,
    height: f64,
    theory: f64,
) {
    doc.check_at_most(
        &format!(
            "{name} on {}: settled height = theory ({} m)",
            plant_name(plant),
            format_number(theory, 6)
        ),
        Basis::Theory,
        (height - theory).abs(),
        "m",
        HEIGHT_TOLERANCE,
    );
}

/// The scene's force and height panels (every plant it ran on, theory dashed) and its rows.
fn contact_panels(
    ctx: &Context,
    doc: &mut Document,
    name: &str,
    rows: &mut Vec<Vec<Cell>>,
) -> Option<(Panel, Panel)> {
    let scene = scene_or_note(ctx, doc, name)?;
    let theory: Option<ContactEquilibrium> = contact_equilibrium(scene);
    if theory.is_none() {
        doc.not_produced(
            &format!("{name} theory"),
            "the linear theory has no equilibrium for this scene's law, surface and reference",
        );
    }
    let normal = theory.as_ref().map_or(nalgebra::Vector3::z(), |t| t.normal);
    let short = name.trim_start_matches("scara3_");
    let lines = theory.as_ref().map(|t| (t.force, t.height));
    let fd_line = scene
        .controller
        .fd
        .filter(|fd| theory.as_ref().is_none_or(|t| (t.force - fd).abs() > 1e-9));
    let (mut force, height) =
        contact_panels_along(ctx, name, short, &normal, lines, |plant, run| {
            let settled = match run {
                Ok(s) => s,
                Err(e) => {
                    rows.push(vec![
                        Cell::text(name),
                        Cell::text(plant_name(plant)),
                        Cell::Text(format!("run failed: {e}")),
                    ]);
                    return;
                }
            };
            let tag = plant_name(plant);
            let (f_end, h_end) = (settled.force, settled.height);
            let (tf, th, formula) = theory
                .as_ref()
                .map_or((f64::NAN, f64::NAN, "—".to_string()), |t| {
                    (t.force, t.height, t.formula.clone())
                });
            let gap = match &theory {
                Some(t) => {
                    check_settled_height(doc, name, plant, h_end, t.height);
                    check_settled_force(doc, name, plant, f_end, t.force, SECTION_TOLERANCE)
                }
                None => (f_end - tf).abs() / tf.abs(),
            };
            rows.push(vec![
                Cell::text(name),
                Cell::text(tag),
                Cell::text(formula),
                Cell::Num(h_end, 6),
                Cell::Num(th, 6),
                Cell::Num(f_end, 5),
                Cell::Num(tf, 5),
                scene
                    .controller
                    .fd
                    .map_or_else(|| Cell::text("—"), |fd| Cell::Num(fd, 3)),
                Cell::Text(format!("{} %", format_number(100.0 * gap, 2))),
            ]);
        });
    if let Some(fd) = fd_line {
        force.hlines.push(("f_d".into(), fd));
    }
    Some((force, height))
}
