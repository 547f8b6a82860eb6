//! Report section: sampled loops. scara3's quill pressing a spring plate under `compliance`,
//! computed every control period T from measurements d periods old (`[sensors]` delay): the
//! critical K_P that `lti::sampled` predicts from the discrete closed loop's poles, against the
//! engine's, found by bisection on runs of scenes/scara3_sampled_stability.toml on both plants.
//!
//! The measurement ([`growth`]) and the bisection ([`engine_critical_kp`]) are public so that
//! tests/sampled_stability.rs checks the same numbers the report shows.

use super::document::{format_number, Basis, Cell, Document};
use super::plot::{Figure, Panel, Series};
use super::runs::{plant_name, read_scene};
use super::Context;
use crate::dynamics::{crba, Data};
use crate::lti::sampled::{critical_kp, SampledPd, SpringMass};
use crate::record::{Sample, Trace};
use crate::run::RunBuilder;
use crate::scene::{ObjectConfig, PlantKind, Scene};

/// The scene of the section.
pub const SCENE: &str = "scara3_sampled_stability";
/// The bisection stops when its bracket is this fraction of the prediction wide.
pub const BISECTION_RESOLUTION: f64 = 2.5e-3;
/// The analytic plant's engine limit must agree with the prediction within this (relative).
pub const ANALYTIC_TOLERANCE: f64 = 0.02;
/// rapier's target (its plate has mass and its contact a compliance the model leaves out).
pub const RAPIER_TOLERANCE: f64 = 0.1;

/// The z loop of the scene: the quill's task mass, the plate and the law's period and K_D.
#[derive(Debug, Clone)]
pub struct ZLoop {
    /// The quill on the plate: task mass along z, the plate's damping and stiffness.
    pub plant: SpringMass,
    /// The law's K_D along z, N s/m.
    pub kd: f64,
    /// The control period T, s.
    pub period: f64,
    /// Plate surface z_r, m.
    pub z_r: f64,
    /// Commanded z_d, m.
    pub z_d: f64,
}

/// scara3's quill on the scene's first object, a spring plate: the plant along z (task mass M₃₃
/// at q0, the plate's damping and stiffness) and the plate's rest surface z, m.
pub(super) fn quill_on_plate(scene: &Scene) -> Result<(SpringMass, f64), String> {
    let model = crate::robot::load_urdf(&scene.robot.urdf, &Default::default())
        .map_err(|e| e.to_string())?;
    let mut data = Data::new(&model);
    crba(&model, &mut data, &scene.robot.q0);
    let m = &data.mass_matrix;
    // The prismatic joint moves the tool along z alone (J_z = (0, 0, −1)) and M does not couple
    // it to the arm, so the task mass along z is M₃₃.
    if m.nrows() != 3 || m[(0, 2)].abs() > 1e-15 || m[(1, 2)].abs() > 1e-15 {
        return Err("the quill is not decoupled from the arm (M₁₃, M₂₃ ≠ 0)".into());
    }
    let Some(ObjectConfig::Wall(wall)) = scene.objects.first() else {
        return Err("the scene's first object is not its plate".into());
    };
    let plant = SpringMass {
        mass: m[(2, 2)],
        damping: wall.damping.unwrap_or(0.0),
        stiffness: wall.stiffness.ok_or("the plate has no stiffness")?,
    };
    Ok((plant, wall.point[2]))
}

/// The z loop of `scene` (scara3 with one spring plate, a hold reference and a control period).
pub fn z_loop(scene: &Scene) -> Result<ZLoop, String> {
    let (plant, z_r) = quill_on_plate(scene)?;
    let kd = scene
        .controller
        .kd
        .as_ref()
        .ok_or("no controller.kd")?
        .values();
    let target = scene.reference.target.as_ref().ok_or("no hold target")?;
    Ok(ZLoop {
        plant,
        kd: *kd.last().ok_or("controller.kd is empty")?,
        period: scene.plant.control_dt(),
        z_r,
        z_d: *target.last().ok_or("the hold target is empty")?,
    })
}

impl ZLoop {
    /// The equilibrium height (K_P z_d + K z_r)/(K_P + K), m.
    pub fn equilibrium(&self, kp: f64) -> f64 {
        let k = self.plant.stiffness;
        (kp * self.z_d + k * self.z_r) / (kp + k)
    }

    /// The predicted critical K_P with `delay` periods of measurement delay.
    pub fn predicted(&self, delay: usize) -> Result<f64, String> {
        critical_kp(&self.plant, self.kd, self.period, delay).map_err(|e| e.to_string())
    }

    /// The discrete loop's spectral radius at `kp`.
    pub fn spectral_radius(&self, kp: f64, delay: usize) -> f64 {
        SampledPd {
            kp,
            kd: self.kd,
            period: self.period,
            delay,
        }
        .spectral_radius(&self.plant)
    }
}

/// The largest |deviation| over [from, to).
fn amplitude(trace: &Trace, deviation: &impl Fn(&Sample) -> f64, from: f64, to: f64) -> f64 {
    trace
        .samples
        .iter()
        .filter(|s| s.t >= from && s.t < to)
        .map(|s| deviation(s).abs())
        .fold(0.0, f64::max)
}

/// A run's growth of `deviation` from the window [0.1, 0.4) s to [1.2, 1.5) s: below 1 it
/// decays; infinite for a run that blew up, an error for one that stopped otherwise.
pub(super) fn growth_of(
    out: &crate::run::Finished,
    deviation: impl Fn(&Sample) -> f64,
) -> Result<f64, String> {
    if out.summary.status != "completed" {
        let reason = out.summary.stop_reason.clone().unwrap_or_default();
        return if reason.contains("blow-up") {
            Ok(f64::INFINITY)
        } else {
            Err(reason)
        };
    }
    Ok(amplitude(&out.trace, &deviation, 1.2, 1.5) / amplitude(&out.trace, &deviation, 0.1, 0.4))
}

/// `scene` with `sets` applied, run on `plant` with its trace kept.
pub(super) fn run_with(
    scene: &Scene,
    sets: &[String],
    plant: PlantKind,
) -> Result<crate::run::Finished, String> {
    let scene = read_scene(&scene.path, sets).map_err(|e| e.to_string())?;
    RunBuilder::new(&scene)
        .plant(plant)
        .trace(true)
        .build()
        .and_then(|run| run.finish())
        .map_err(|e| e.to_string())
}

/// The engine's limit: bisection on `stable` between 0.5 and 1.5 of `predicted` until the
/// bracket is [`BISECTION_RESOLUTION`] of it wide; the bracket's middle.
pub(super) fn bisect(
    predicted: f64,
    mut stable: impl FnMut(f64) -> Result<bool, String>,
) -> Result<f64, String> {
    let (mut lo, mut hi) = (0.5 * predicted, 1.5 * predicted);
    while hi - lo > BISECTION_RESOLUTION * predicted {
        let mid = 0.5 * (lo + hi);
        if stable(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// The scene at `kp` along z, started 0.5 mm above that gain's equilibrium at rest, with q and
/// q̇ sensed `delay` periods late; the oscillation's growth from the window [0.1, 0.4) s to
/// [1.2, 1.5) s: below 1 it decays. A run that blows up (the growing oscillation lifts the tool
/// off the plate, where the same gains have neither its stiffness nor its damping) has grown
/// without bound.
pub fn growth(
    scene: &Scene,
    z: &ZLoop,
    kp: f64,
    delay: usize,
    plant: PlantKind,
) -> Result<f64, String> {
    let out = run_at(scene, z, kp, delay, plant)?;
    let z_eq = z.equilibrium(kp);
    growth_of(&out, |s| s.ee[2] - z_eq)
}

/// The scene at `kp` along z from 0.5 mm above that gain's equilibrium, q and q̇ sensed `delay`
/// periods late.
fn run_at(
    scene: &Scene,
    z: &ZLoop,
    kp: f64,
    delay: usize,
    plant: PlantKind,
) -> Result<crate::run::Finished, String> {
    let z0 = z.equilibrium(kp) + 5e-4;
    let mut sets = vec![
        format!("controller.kp=[100.0, 100.0, {kp}]"),
        format!("robot.q0=[0.0, 1.2, {}]", 0.75 - z0),
    ];
    if delay > 0 {
        sets.push(format!("sensors.q.delay={delay}"));
        sets.push(format!("sensors.qd.delay={delay}"));
    }
    run_with(scene, &sets, plant)
}

/// The section's figure: z(t) on the analytic plant at 0.98 and 1.02 of each delay's predicted
/// critical K_P, and the prediction's spectral radius over K_P for both delays.
fn figure(scene: &Scene, z: &ZLoop) -> Result<Figure, String> {
    let mut panels = Vec::new();
    let mut radius = Panel::new("discrete loop (prediction)", "K_P (N/m)", "spectral radius");
    let widest = z.predicted(0)?;
    for delay in [0, 1] {
        let kc = z.predicted(delay)?;
        let mut panel = Panel::new(
            format!(
                "d = {delay}: either side of K_P,crit = {} N/m",
                format_number(kc, 5)
            ),
            "t (s)",
            "z − z_eq (mm)",
        );
        for scale in [0.98, 1.02] {
            let out = run_at(scene, z, scale * kc, delay, PlantKind::Analytic)?;
            let z_eq = z.equilibrium(scale * kc);
            // Up to where the growing oscillation lifts the tool off the plate (then the run
            // diverges and would swamp the scale).
            let points = out
                .trace
                .samples
                .iter()
                .map(|s| (s.t, (s.ee[2] - z_eq) * 1e3))
                .take_while(|(_, dz)| dz.abs() < 2.0)
                .collect();
            panel = panel.with(Series::line(format!("{scale} K_P,crit"), points));
        }
        panels.push(panel);
        let curve = (1..=60)
            .map(|i| {
                let kp = 1.5 * widest * i as f64 / 60.0;
                (kp, z.spectral_radius(kp, delay))
            })
            .collect();
        radius = radius.with(Series::line(format!("d = {delay}"), curve));
    }
    panels.push(radius.hline("ρ = 1", 1.0));
    Ok(Figure::new("sampled_critical_gain.png", panels))
}

/// The engine's critical K_P: bisection on [`growth`] < 1 between 0.5 and 1.5 of `predicted`
/// until the bracket is [`BISECTION_RESOLUTION`] of it wide; the bracket's middle.
pub fn engine_critical_kp(
    scene: &Scene,
    z: &ZLoop,
    predicted: f64,
    delay: usize,
    plant: PlantKind,
) -> Result<f64, String> {
    bisect(
        predicted,
        |kp| Ok(growth(scene, z, kp, delay, plant)? < 1.0),
    )
}

/// Writes the section.
pub fn write(ctx: &Context, doc: &mut Document) {
    doc.heading(
        2,
        "8. Sampled loops: the control period, a measurement delay and the critical gain",
    );
    doc.source("scenes/scara3_sampled_stability.toml; the theory in docs/interaction_control.md (armlab::lti::sampled)");
    let scene = match ctx.plan.scene(SCENE) {
        Ok(s) => s,
        Err(e) => return doc.not_produced(SCENE, &e),
    };
    let z = match z_loop(scene) {
        Ok(z) => z,
        Err(e) => return doc.not_produced(SCENE, &e),
    };
    doc.paragraph(&format!(
        "Along z the quill (m = {} kg) on the plate (K = {} N/m, c = {} N s/m) under `compliance` is m z'' + c z' + K z = u, u = −K_P z(jT − dT) − K_D z'(jT − dT) held over each period (T = {} ms, K_D = {} N s/m). The exact discretisation gives the critical K_P where the closed loop's spectral radius reaches 1; the engine's is found by bisecting on runs (stable: the oscillation about the equilibrium shrinks between [0.1, 0.4) s and [1.2, 1.5) s), to {} % of the prediction. The delay d is made by sensing q and q̇ d periods late.",
        format_number(z.plant.mass, 4),
        format_number(z.plant.stiffness, 5),
        format_number(z.plant.damping, 3),
        format_number(z.period * 1e3, 3),
        format_number(z.kd, 3),
        format_number(BISECTION_RESOLUTION * 100.0, 2),
    ));
    let mut rows = Vec::new();
    for delay in [0, 1] {
        let predicted = match z.predicted(delay) {
            Ok(k) => k,
            Err(e) => {
                doc.not_produced(&format!("{SCENE} prediction, d = {delay}"), &e);
                continue;
            }
        };
        if ctx.plan.quick {
            rows.push(vec![
                Cell::Text(delay.to_string()),
                Cell::text("—"),
                Cell::Num(predicted, 5),
                Cell::text("quick mode: not bisected"),
                Cell::text("—"),
            ]);
            continue;
        }
        for &plant in &ctx.plan.plants {
            let tag = plant_name(plant);
            match engine_critical_kp(scene, &z, predicted, delay, plant) {
                Ok(engine) => {
                    let gap = engine / predicted - 1.0;
                    rows.push(vec![
                        Cell::Text(delay.to_string()),
                        Cell::text(tag),
                        Cell::Num(predicted, 5),
                        Cell::Num(engine, 5),
                        Cell::Text(format!("{:+.2} %", 100.0 * gap)),
                    ]);
                    let tol = match plant {
                        PlantKind::Analytic => ANALYTIC_TOLERANCE,
                        PlantKind::Rapier => RAPIER_TOLERANCE,
                    };
                    doc.check(
                        &format!("{SCENE}, d = {delay}, on {tag}: engine critical K_P = prediction ({} N/m)", format_number(predicted, 5)), Basis::Theory,
                        gap.abs(),
                        "rel.",
                        &format!("≤ {}", format_number(tol, 2)),
                        gap.abs() <= tol,
                    );
                }
                Err(e) => doc.not_produced(&format!("{SCENE}, d = {delay}, on {tag}"), &e),
            }
        }
    }
    doc.table(
        &[
            "d (periods)",
            "plant",
            "predicted K_P,crit (N/m)",
            "engine K_P,crit (N/m)",
            "gap",
        ],
        &rows,
    );
    match figure(scene, &z) {
        Ok(f) => doc.figure(f, &format!("{SCENE} on the analytic plant: the quill's height about the equilibrium at 0.98 and 1.02 of the predicted critical K_P without delay (left) and with one period (middle; above the limit the curve ends where the tool lifts off the plate, after which the run diverges); the discrete loop's spectral radius over K_P (right)")),
        Err(e) => doc.not_produced(&format!("{SCENE} figure"), &e),
    }
    doc.paragraph(&format!(
        "The scene itself runs at K_P = 0.8 of the d = 0 limit (spectral radius {}). rapier's gap is expected from what the model leaves out: the plate's own 0.1 kg and the contact's series compliance.",
        format_number(z.spectral_radius(scene_kp(scene), 0), 5)
    ));
}

/// The scene's own K_P along z (its last task axis), NaN without one.
fn scene_kp(scene: &Scene) -> f64 {
    scene
        .controller
        .kp
        .as_ref()
        .and_then(|k| k.values().last().copied())
        .unwrap_or(f64::NAN)
}
