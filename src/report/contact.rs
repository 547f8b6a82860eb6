//! Report section: contact fidelity on rapier with armlab's default [`SolverSettings`]
//! (docs/contact.md): effective plate stiffness against the declared K, penetration against force
//! on the rigid wall and the cube, and the compliance / impedance / admittance equilibria across
//! K_P × K against theory.

use super::document::{Basis, Cell, Document};
use super::plot::{Figure, Panel, Series};
use super::runs::Job;
use super::{Context, Plan};
use crate::engine::probe::{compliance, press_cube, press_plate, press_rigid_wall, Press};
use crate::engine::SolverSettings;
use crate::scene::PlantKind;

/// The laws whose equilibria are checked, with the scene each starts from.
pub const LAWS: [(&str, &str); 3] = [
    ("compliance", "scara3_compliance_equal"),
    ("impedance", "scara3_impedance"),
    ("admittance", "scara3_admittance"),
];
/// (K_P, K) of the grid: its corners over K_P ∈ [10, 1000], K ∈ [1, 1e4], and K = K_P = 100.
pub const GRID: [(f64, f64); 5] = [
    (10.0, 1.0),
    (10.0, 1e4),
    (1000.0, 1.0),
    (1000.0, 1e4),
    (100.0, 100.0),
];
/// Plate stiffnesses of the stiffness figure, N/m.
pub const PLATE_K: [f64; 6] = [1.0, 10.0, 100.0, 1e3, 1e4, 1e5];
/// Pressing forces of the penetration figure, N.
const PUSHES: [f64; 4] = [1.0, 2.0, 5.0, 20.0];
/// The contact-fidelity targets of docs/contact.md, first the penetration per newton of pressing
/// force, m/N.
pub const PENETRATION_PER_NEWTON: f64 = 2e-6;
/// Bound on the equilibrium indentation error relative to the theory's indentation z_r − z.
pub const INDENTATION_REL: f64 = 0.005;
/// Floor of the indentation-error bound, m.
pub const INDENTATION_ABS: f64 = 2e-5;
/// Bound on the relative error of the equilibrium force against the theory's.
pub const FORCE_REL: f64 = 0.005;
/// Bound on the force ripple (peak-to-peak over the last second over its mean).
pub const RIPPLE: f64 = 0.01;
const Z_REST: f64 = 0.25;
const Z_GOAL: f64 = 0.2;
const DURATION: f64 = 5.0;

/// A damping ratio for every loop of the grid: fast settling without overshoot to speak of.
const ZETA: f64 = 0.7;

/// The run of `law` at (K_P, K): the scene's z gains replaced, the plate's damping and the law's
/// z damping set for ζ ≈ 0.7 (the quill and the plate weigh 0.1 kg each; M_d = 1 kg), and the
/// admittance law's inner z loop made faster than its outer one (ω = 316 rad/s) so that the stiff
/// plates do not destabilise it. The equilibrium depends on none of these dampings.
pub fn equilibrium_job(law: &str, kp: f64, k: f64) -> Job {
    let scene = LAWS
        .iter()
        .find(|(l, _)| *l == law)
        .map_or("scara3_compliance_equal", |(_, s)| s);
    let plate_damping = 2.0 * ZETA * (0.1 * k).sqrt();
    let mut job = Job::new(scene, PlantKind::Rapier)
        .with(&format!("objects.0.stiffness={k}"))
        .with(&format!("objects.0.damping={plate_damping:.6}"))
        .with(&format!("plant.duration={DURATION}"))
        .with(&format!("controller.kp=[100,100,{kp}]"));
    if law == "compliance" {
        let kd = 2.0 * ZETA * (0.1 * kp).sqrt();
        job = job.with(&format!("controller.kd=[20,20,{kd:.6}]"));
    } else {
        let kd = 2.0 * ZETA * (kp + k).sqrt();
        job = job
            .with(&format!("controller.kd=[15,15,{kd:.6}]"))
            .with("controller.md=[1,1,1]");
    }
    if law == "admittance" {
        job = job
            .with("controller.inner_kp=[2500,2500,1e5]")
            .with("controller.inner_kd=[100,100,632]");
    }
    job
}

/// Theory's equilibrium height (K_P z_d + K z_r) / (K_P + K) and force K (z_r − z).
pub fn theory(kp: f64, k: f64) -> (f64, f64) {
    let z = (kp * Z_GOAL + k * Z_REST) / (kp + k);
    (z, k * (Z_REST - z))
}

/// What the equilibrium run gave: height and force at the end, the force's peak-to-peak over
/// the last second over its mean.
#[derive(Debug, Clone, Copy)]
pub struct Settled {
    /// ee height at the end, world frame, m.
    pub z: f64,
    /// Contact force along z at the end, N.
    pub force: f64,
    /// The force's peak-to-peak over the last second over its mean.
    pub ripple: f64,
}

/// What the run in `trace` settled at; `None` for a trace without samples.
pub fn settled(trace: &crate::record::Trace) -> Option<Settled> {
    let end = trace.samples.last()?;
    let tail: Vec<f64> = trace
        .samples
        .iter()
        .filter(|s| s.t >= end.t - 1.0)
        .map(|s| s.force.z)
        .collect();
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    let (lo, hi) = tail
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &f| {
            (a.min(f), b.max(f))
        });
    Some(Settled {
        z: end.ee.z,
        force: end.force.z,
        ripple: (hi - lo) / mean.abs().max(f64::MIN_POSITIVE),
    })
}

/// Indentation error |(z_r − z) − (z_r − z_theory)| and its bound (0.5 % or 0.02 mm).
pub fn indentation_error(z: f64, z_theory: f64) -> (f64, f64) {
    let bound = (INDENTATION_REL * (Z_REST - z_theory)).max(INDENTATION_ABS);
    ((z - z_theory).abs(), bound)
}

/// The runs the section needs: the equilibrium grid on rapier (none without the rapier plant).
pub fn jobs(plan: &Plan) -> Vec<Job> {
    if !plan.plants.contains(&PlantKind::Rapier) {
        return Vec::new();
    }
    let mut jobs = Vec::new();
    for (law, _) in LAWS {
        for (kp, k) in GRID {
            jobs.push(equilibrium_job(law, kp, k));
        }
    }
    jobs
}

/// Writes section 7 (contact fidelity on rapier) from its runs.
pub fn write(ctx: &Context, doc: &mut Document) {
    doc.heading(2, "7. Contact fidelity on rapier");
    if !ctx.plan.plants.contains(&PlantKind::Rapier) {
        doc.paragraph("Not run: the report was asked for without the rapier plant.");
        return;
    }
    let s = SolverSettings::default();
    doc.paragraph(&format!(
        "rapier's contact with armlab's defaults (docs/contact.md): contact softness {} Hz / ζ = {} between moving bodies, {} Hz / ζ = {} against fixed ones, {} substeps, dt = 1 ms. scara3's tool is pressed straight down with a known force (τ3 plus the quill's weight) on the rigid wall, on the 0.2 kg cube on its table and on spring plates (0.1 kg, damping near critical).",
        s.contact_softness.natural_frequency,
        s.contact_softness.damping_ratio,
        s.static_contact_softness.natural_frequency,
        s.static_contact_softness.damping_ratio,
        s.substeps
    ));
    let model = match ctx.plan.robot("scara3") {
        Ok(m) => m,
        Err(e) => return doc.not_produced("contact fidelity", &e),
    };
    let probed = probes(ctx, doc, &model, s);
    doc.produced("contact probes", probed);
    equilibria(ctx, doc);
}

fn probes(
    ctx: &Context,
    doc: &mut Document,
    model: &crate::multibody::Model,
    s: SolverSettings,
) -> Result<(), String> {
    let e = |e: crate::engine::EngineError| e.to_string();
    let pushes: &[f64] = if ctx.plan.quick {
        &[2.0, 20.0]
    } else {
        &PUSHES
    };
    let mut wall = Vec::new();
    let mut cube = Vec::new();
    for &p in pushes {
        wall.push(press_rigid_wall(model, s, p).map_err(e)?);
        cube.push(press_cube(model, s, p).map_err(e)?);
    }
    let last = pushes.len() - 1;
    let wall_c = compliance(&wall[0], &wall[last]);
    let cube_c = compliance(&cube[0], &cube[last]);
    let ks: &[f64] = if ctx.plan.quick {
        &[1e2, 1e4]
    } else {
        &PLATE_K
    };
    let plates: Vec<(f64, Press)> = ks
        .iter()
        .map(|&k| press_plate(model, s, k).map(|p| (k, p)).map_err(e))
        .collect::<Result<_, _>>()?;

    let depth_points = |presses: &[Press]| -> Vec<(f64, f64)> {
        presses.iter().map(|p| (p.force, p.depth * 1e6)).collect()
    };
    doc.figure(
        Figure::new(
            "contact_penetration.png",
            vec![
                Panel::new("Penetration against force", "force (N)", "depth (µm)")
                    .with(Series::line("rigid wall", depth_points(&wall)))
                    .with(Series::line(
                        "cube (tool into its top face)",
                        depth_points(&cube),
                    ))
                    .with(Series::dashed(
                        "target 2e-6 m/N",
                        vec![(0.0, 0.0), (20.0, 20.0 * PENETRATION_PER_NEWTON * 1e6)],
                    )),
            ],
        ),
        "Depth of the tool tip past the surface it presses, against the contact force.",
    );
    let mut stiffness = Panel::new(
        "Effective plate stiffness",
        "log10 declared K (N/m)",
        "K_eff (N/m)",
    )
    .with(Series::points(
        "K_eff = force / depth",
        plates
            .iter()
            .map(|(k, p)| (k.log10(), p.force / p.depth))
            .collect(),
    ))
    .with(Series::dashed(
        "K_eff = K",
        plates.iter().map(|(k, _)| (k.log10(), *k)).collect(),
    ));
    stiffness.log_y = true;
    doc.figure(
        Figure::new("contact_plate_stiffness.png", vec![stiffness]),
        "Effective stiffness of spring plates (force over the tool's depth past the rest surface) against the declared K, log axes.",
    );
    let mut rows = Vec::new();
    for (k, p) in &plates {
        let keff = p.force / p.depth;
        let err = (keff / k - 1.0).abs();
        let bound = if *k > 1e4 { 0.05 } else { 0.01 };
        rows.push(vec![
            Cell::num(*k),
            Cell::num(keff),
            Cell::Num(err * 100.0, 3),
            Cell::Num(p.ripple * 100.0, 3),
        ]);
        doc.check_at_most(
            &format!("plate K = {k}: stiffness error"),
            Basis::Theory,
            err,
            "",
            bound,
        );
    }
    doc.table(
        &["K (N/m)", "K_eff (N/m)", "error (%)", "ripple (%)"],
        &rows,
    );
    doc.check_at_most(
        "rigid wall: penetration per newton",
        Basis::Theory,
        wall_c,
        "m/N",
        PENETRATION_PER_NEWTON,
    );
    doc.check_at_most(
        "cube: penetration per newton",
        Basis::Theory,
        cube_c,
        "m/N",
        PENETRATION_PER_NEWTON,
    );
    let lost: usize = cube.iter().map(|p| p.lost_steps).sum();
    doc.check_at_most(
        "cube press: steps without contact",
        Basis::Theory,
        lost as f64,
        "",
        0.0,
    );
    Ok(())
}

fn equilibria(ctx: &Context, doc: &mut Document) {
    doc.heading(3, "Equilibria across K_P × K");
    doc.paragraph(&format!(
        "Compliance, impedance and admittance control sent to z_d = {Z_GOAL} m through a plate resting at z_r = {Z_REST} m, {DURATION} s each (dampings for ζ ≈ {ZETA}; see `report::contact::equilibrium_job`). Theory: z = (K_P z_d + K z_r)/(K_P + K), f = K (z_r − z). Targets: the indentation within 0.5 % or 0.02 mm, the force within 0.5 %, the force's peak-to-peak over the last second within 1 % of its mean."
    ));
    let mut rows = Vec::new();
    for (law, _) in LAWS {
        for (kp, k) in GRID {
            let job = equilibrium_job(law, kp, k);
            let (zt, ft) = theory(kp, k);
            let out = match ctx.runs.get(&job) {
                Ok(o) => o,
                Err(e) => {
                    doc.not_produced(&format!("{law} K_P = {kp}, K = {k}"), &e);
                    continue;
                }
            };
            let Some(s) = settled(&out.trace) else {
                doc.not_produced(&format!("{law} K_P = {kp}, K = {k}"), "no samples");
                continue;
            };
            let (dz, bound) = indentation_error(s.z, zt);
            let df = ((s.force - ft) / ft).abs();
            rows.push(vec![
                Cell::text(law),
                Cell::num(kp),
                Cell::num(k),
                Cell::Num(s.z, 6),
                Cell::Num(zt, 6),
                Cell::Num(dz * 1e3, 4),
                Cell::Num(s.force, 5),
                Cell::Num(ft, 5),
                Cell::Num(df * 100.0, 3),
                Cell::Num(s.ripple * 100.0, 3),
            ]);
            if !ctx.plan.quick {
                let tag = format!("{law} K_P = {kp}, K = {k}");
                doc.check_at_most(
                    &format!("{tag}: indentation error"),
                    Basis::Theory,
                    dz,
                    "m",
                    bound,
                );
                doc.check_at_most(
                    &format!("{tag}: force error"),
                    Basis::Theory,
                    df,
                    "",
                    FORCE_REL,
                );
                doc.check_at_most(
                    &format!("{tag}: force ripple"),
                    Basis::Theory,
                    s.ripple,
                    "",
                    RIPPLE,
                );
            }
        }
    }
    doc.table(
        &[
            "law",
            "K_P (N/m)",
            "K (N/m)",
            "z (m)",
            "theory z (m)",
            "|Δ indentation| (mm)",
            "f (N)",
            "theory f (N)",
            "force error (%)",
            "ripple (%)",
        ],
        &rows,
    );
}
