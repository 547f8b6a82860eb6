//! Report section 8, continued: the `force` law's loop with a delayed and a noisy force sensor.
//! scara3's quill presses a spring plate under force P (scenes/scara3_force_sampled.toml); the
//! critical K_F and the contact force's spread that `lti::sampled_force` predicts from the
//! discrete loop, against the engine's, on both plants.
//!
//! The measurements ([`force_growth`], [`force_spread`]) and the bisection
//! ([`engine_critical_kf`]) are public so that tests/sampled_stability.rs checks the numbers the
//! report shows.

use super::document::{format_number, Basis, Cell, Document};
use super::plot::{Figure, Panel, Series};
use super::runs::plant_name;
use super::sampled::{bisect, growth_of, quill_on_plate, run_with, BISECTION_RESOLUTION};
use super::Context;
use crate::lti::sampled::SpringMass;
use crate::lti::sampled_force::SampledForceP;
use crate::record::Trace;
use crate::scene::{PlantKind, Scene};

/// The scene of this part.
pub const SCENE: &str = "scara3_force_sampled";
/// The noisy sensor's standard deviation, N.
pub const NOISE_STD: f64 = 0.05;
/// The noisy run's length and the start of the window the spread is measured over, s.
pub const NOISE_RUN: (f64, f64) = (20.0, 2.0);
/// The noise seeds of the runs whose spreads are pooled: one 20 s run's spread scatters by ~6 %
/// (the loop's ~0.1 s correlation leaves ~200 independent samples), five pooled by ~3 %.
pub const NOISE_SEEDS: [u64; 5] = [1, 2, 3, 4, 5];
/// The analytic plant's critical K_F must agree with the prediction within this (relative).
pub const ANALYTIC_KF_TOLERANCE: f64 = 0.02;
/// The analytic plant's force spread must agree with the prediction within this (relative).
pub const ANALYTIC_STD_TOLERANCE: f64 = 0.1;

/// The force loop of the scene along z.
#[derive(Debug, Clone)]
pub struct ForceLoop {
    /// The quill on the plate: task mass along z, the plate's damping and stiffness.
    pub plate: SpringMass,
    /// The law's gains, period and sensing delay (K_F the scene's).
    pub law: SampledForceP,
    /// The desired force, N.
    pub fd: f64,
    /// The plate's rest surface z, m.
    pub z_r: f64,
}

/// The force loop of `scene` (scara3, one spring plate with normal +z, the force law).
pub fn force_loop(scene: &Scene) -> Result<ForceLoop, String> {
    let (plate, z_r) = quill_on_plate(scene)?;
    let c = &scene.controller;
    let last = |v: &Option<crate::scene::PerAxis>, key: &str| {
        v.as_ref()
            .and_then(|v| v.values().last().copied())
            .ok_or(format!("no controller.{key}"))
    };
    Ok(ForceLoop {
        plate,
        law: SampledForceP {
            inner_kp: last(&c.inner_kp, "inner_kp")?,
            inner_kd: last(&c.inner_kd, "inner_kd")?,
            kf: last(&c.kf, "kf")?,
            period: scene.plant.control_dt(),
            delay: scene
                .sensors
                .force
                .as_ref()
                .and_then(|f| f.delay)
                .unwrap_or(0.0) as usize,
        },
        fd: c.fd.ok_or("no controller.fd")?,
        z_r,
    })
}

impl ForceLoop {
    /// The settled force of the P law at `kf`, fd K_F K / (1 + K_F K), N.
    pub fn equilibrium_force(&self, kf: f64) -> f64 {
        crate::control::interaction::ForceControl::p_equilibrium_force(
            kf,
            self.fd,
            self.plate.stiffness,
        )
    }

    /// The predicted critical K_F.
    pub fn predicted(&self) -> Result<f64, String> {
        self.law.critical_kf(&self.plate).map_err(|e| e.to_string())
    }
}

/// Runs `scene` at `kf` from 0.5 mm below that gain's equilibrium, with `sets` added.
fn run_at(
    scene: &Scene,
    fl: &ForceLoop,
    kf: f64,
    plant: PlantKind,
    extra: &[String],
) -> Result<crate::run::Finished, String> {
    let depth = fl.equilibrium_force(kf) / fl.plate.stiffness + 5e-4;
    let mut sets = vec![
        format!("controller.kf={kf}"),
        format!("robot.q0=[0.0, 1.2, {}]", 0.75 - (fl.z_r - depth)),
    ];
    sets.extend_from_slice(extra);
    run_with(scene, &sets, plant)
}

/// The force oscillation's growth at `kf` from the window [0.1, 0.4) s to [1.2, 1.5) s: below 1
/// it decays. A run that blows up or lets go of the plate has grown without bound (off the plate
/// the loop is another one, and the law's contact-loss guard takes over).
pub fn force_growth(
    scene: &Scene,
    fl: &ForceLoop,
    kf: f64,
    plant: PlantKind,
) -> Result<f64, String> {
    let out = run_at(scene, fl, kf, plant, &[])?;
    if out.trace.samples.iter().any(|s| s.force[2] <= 0.0) {
        return Ok(f64::INFINITY);
    }
    let f_eq = fl.equilibrium_force(kf);
    growth_of(&out, |s| s.force[2] - f_eq)
}

/// The engine's critical K_F: bisection on [`force_growth`] < 1 between 0.5 and 1.5 of
/// `predicted` until the bracket is [`BISECTION_RESOLUTION`] of it wide; the bracket's middle.
pub fn engine_critical_kf(
    scene: &Scene,
    fl: &ForceLoop,
    predicted: f64,
    plant: PlantKind,
) -> Result<f64, String> {
    bisect(
        predicted,
        |kf| Ok(force_growth(scene, fl, kf, plant)? < 1.0),
    )
}

/// The standard deviation of f_z over the window of [`NOISE_RUN`] (from 2 s, or a tenth of a
/// shorter run), pooled over runs of `duration` s, one per seed of `seeds`, with the force sensed
/// with Gaussian noise of [`NOISE_STD`], at the scene's K_F: the root of the mean of the runs'
/// variances about their own means.
pub fn force_spread(
    scene: &Scene,
    fl: &ForceLoop,
    plant: PlantKind,
    duration: f64,
    seeds: &[u64],
) -> Result<f64, String> {
    let mut variance = 0.0;
    for seed in seeds {
        let sets = [
            format!("plant.duration={duration}"),
            format!("sensors.force.noise_std={NOISE_STD}"),
            format!("sensors.seed={seed}"),
        ];
        let out = run_at(scene, fl, fl.law.kf, plant, &sets)?;
        if out.summary.status != "completed" {
            return Err(out.summary.stop_reason.unwrap_or_default());
        }
        let from = NOISE_RUN.1.min(0.1 * duration);
        let f: Vec<f64> = out
            .trace
            .samples
            .iter()
            .filter(|s| s.t >= from)
            .map(|s| s.force[2])
            .collect();
        let n = f.len() as f64;
        let mean = f.iter().sum::<f64>() / n;
        variance += f.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    }
    Ok((variance / seeds.len().max(1) as f64).sqrt())
}

/// f_z(t) of a run, every `every`-th sample.
fn force_points(trace: &Trace, every: usize) -> Vec<(f64, f64)> {
    trace
        .samples
        .iter()
        .step_by(every.max(1))
        .map(|s| (s.t, s.force[2]))
        .collect()
}

/// The part's figure: runs on the analytic plant either side of the limit, a noisy run, and the
/// prediction's spectral radius over K_F.
fn figure(
    scene: &Scene,
    fl: &ForceLoop,
    predicted: f64,
    predicted_std: f64,
) -> Result<Figure, String> {
    let mut limit = Panel::new("either side of the critical K_F", "t (s)", "f_z (N)");
    for (scale, label) in [(0.98, "0.98 K_F,crit"), (1.02, "1.02 K_F,crit")] {
        let out = run_at(scene, fl, scale * predicted, PlantKind::Analytic, &[])?;
        limit = limit.with(Series::line(label, force_points(&out.trace, 1)));
    }
    let limit = limit
        .hline("f_eq at 0.98", fl.equilibrium_force(0.98 * predicted))
        .hline("f_eq at 1.02", fl.equilibrium_force(1.02 * predicted));
    let sets = [
        format!("plant.duration={}", NOISE_RUN.0),
        format!("sensors.force.noise_std={NOISE_STD}"),
        format!("sensors.seed={}", NOISE_SEEDS[0]),
    ];
    let noisy = run_at(scene, fl, fl.law.kf, PlantKind::Analytic, &sets)?;
    let f_eq = fl.equilibrium_force(fl.law.kf);
    let spread = Panel::new(
        format!(
            "σ = {NOISE_STD} N sensor noise at K_F = {}",
            format_number(fl.law.kf, 3)
        ),
        "t (s)",
        "f_z (N)",
    )
    .with(Series::line(
        "contact force",
        force_points(&noisy.trace, 10),
    ))
    .hline("f_eq + σ_f", f_eq + predicted_std)
    .hline("f_eq − σ_f", f_eq - predicted_std);
    let radius: Vec<(f64, f64)> = (1..=60)
        .map(|i| {
            let kf = 1.5 * predicted * i as f64 / 60.0;
            (
                kf,
                SampledForceP { kf, ..fl.law }.spectral_radius(&fl.plate),
            )
        })
        .collect();
    let poles = Panel::new("discrete loop (prediction)", "K_F (m/N)", "spectral radius")
        .with(Series::line("ρ(A)", radius))
        .hline("ρ = 1", 1.0)
        .vline("K_F,crit", predicted);
    Ok(Figure::new(
        "sampled_force_loop.png",
        vec![limit, spread, poles],
    ))
}

/// Writes the part (under section 8's heading).
pub fn write(ctx: &Context, doc: &mut Document) {
    doc.heading(3, "The force law with a delayed and a noisy force sensor");
    let scene = match ctx.plan.scene(SCENE) {
        Ok(s) => s,
        Err(e) => return doc.not_produced(SCENE, &e),
    };
    let fl = match force_loop(scene) {
        Ok(f) => f,
        Err(e) => return doc.not_produced(SCENE, &e),
    };
    let law = &fl.law;
    doc.paragraph(&format!(
        "scenes/{SCENE}.toml: the quill (m = {} kg) on a plate (K = {} N/m) under `force` with K_F = {} m/N, no integral and no filter, through the inner loop K_Pi = {} 1/s², K_Di = {} 1/s at T = {} ms, the contact force sensed d = {} period(s) late. Along z, m ẅ + c ẇ + K w = u_k, u_k = −m K_Pi w_k − m K_Di ẇ_k + (m K_Pi K_F − 1) φ_k, φ_k = −K w_(k−d) − c ẇ_(k−d) + ν_k (armlab::lti::sampled_force, docs/interaction_control.md). The critical K_F is where the discrete loop's spectral radius reaches 1; the engine's is bisected on runs started 0.5 mm below the equilibrium (stable: |f − f_eq| shrinks between [0.1, 0.4) s and [1.2, 1.5) s), to {} % of the prediction. The spread is the standard deviation of f_z over [{}, {}) s with the sensor's noise σ = {} N, pooled over {} runs with different noise seeds, against the stationary one of the Lyapunov equation P = A P Aᵀ + σ² b bᵀ.",
        format_number(fl.plate.mass, 4),
        format_number(fl.plate.stiffness, 5),
        format_number(law.kf, 3),
        format_number(law.inner_kp, 4),
        format_number(law.inner_kd, 3),
        format_number(law.period * 1e3, 3),
        law.delay,
        format_number(BISECTION_RESOLUTION * 100.0, 2),
        format_number(NOISE_RUN.1, 2),
        format_number(NOISE_RUN.0, 3),
        format_number(NOISE_STD, 2),
        NOISE_SEEDS.len(),
    ));
    let predicted = match fl.predicted() {
        Ok(k) => k,
        Err(e) => return doc.not_produced(&format!("{SCENE} prediction"), &e),
    };
    let predicted_std = match law.force_std(&fl.plate, NOISE_STD) {
        Ok(s) => s,
        Err(e) => return doc.not_produced(&format!("{SCENE} spread prediction"), &e.to_string()),
    };
    let mut rows = Vec::new();
    for &plant in &ctx.plan.plants {
        let tag = plant_name(plant);
        if ctx.plan.quick {
            rows.push(vec![
                Cell::text(tag),
                Cell::Num(predicted, 5),
                Cell::text("quick mode: not bisected"),
                Cell::Num(predicted_std, 4),
                Cell::text("quick mode: not run"),
            ]);
            continue;
        }
        // rapier's plate has a mass the model leaves out (see the paragraph below): its values
        // are shown beside the prediction, not checked against it.
        let checked = plant == PlantKind::Analytic;
        let (kf_tol, std_tol) = (ANALYTIC_KF_TOLERANCE, ANALYTIC_STD_TOLERANCE);
        let engine = engine_critical_kf(scene, &fl, predicted, plant);
        let spread = force_spread(scene, &fl, plant, NOISE_RUN.0, &NOISE_SEEDS);
        let mut row = vec![Cell::text(tag), Cell::Num(predicted, 5)];
        match &engine {
            Ok(k) => {
                let gap = k / predicted - 1.0;
                row.push(Cell::Text(format!(
                    "{} ({:+.2} %)",
                    format_number(*k, 5),
                    100.0 * gap
                )));
                if checked {
                    doc.check(
                        &format!(
                            "{SCENE}, d = {}, on {tag}: engine critical K_F = prediction ({} m/N)",
                            law.delay,
                            format_number(predicted, 5)
                        ),
                        Basis::Theory,
                        gap.abs(),
                        "rel.",
                        &format!("≤ {}", format_number(kf_tol, 2)),
                        gap.abs() <= kf_tol,
                    );
                }
            }
            Err(e) => {
                row.push(Cell::text("not produced"));
                doc.not_produced(&format!("{SCENE} critical K_F on {tag}"), e);
            }
        }
        row.push(Cell::Num(predicted_std, 4));
        match &spread {
            Ok(s) => {
                let gap = s / predicted_std - 1.0;
                row.push(Cell::Text(format!(
                    "{} ({:+.1} %)",
                    format_number(*s, 4),
                    100.0 * gap
                )));
                if checked {
                    doc.check(
                    &format!(
                        "{SCENE}, σ = {NOISE_STD} N, on {tag}: contact force spread over 5 × 20 s = Lyapunov prediction ({} N)",
                        format_number(predicted_std, 4)
                    ),
                    Basis::Theory,
                    gap.abs(),
                    "rel.",
                    &format!("≤ {}", format_number(std_tol, 2)),
                    gap.abs() <= std_tol,
                );
                }
            }
            Err(e) => {
                row.push(Cell::text("not produced"));
                doc.not_produced(&format!("{SCENE} force spread on {tag}"), e);
            }
        }
        rows.push(row);
    }
    doc.table(
        &[
            "plant",
            "predicted K_F,crit (m/N)",
            "engine K_F,crit (m/N)",
            "predicted σ_f (N)",
            "measured σ_f (N)",
        ],
        &rows,
    );
    match figure(scene, &fl, predicted, predicted_std) {
        Ok(f) => doc.figure(f, &format!("{SCENE} on the analytic plant: the contact force at 0.98 and 1.02 of the predicted critical K_F (left); one noisy run at the scene's K_F with the predicted ±σ_f about the equilibrium (middle); the discrete loop's spectral radius against K_F (right)")),
        Err(e) => doc.not_produced(&format!("{SCENE} figure"), &e),
    }
    doc.paragraph(&format!(
        "The scene itself runs at K_F = {} m/N, {} of the limit (spectral radius {}). rapier's plate is a body of {} kg (as heavy as the quill) on its spring, in rigid contact with the tool: the force the sensor reads there also carries the plate's inertial force −m_p ẅ, an acceleration feedback through the force law that the massless plate of the model (and of the analytic plant) does not have, so rapier's limit and spread are shown beside the prediction without a check; modelling that feedback is left open.",
        format_number(law.kf, 3),
        format_number(law.kf / predicted, 3),
        format_number(law.spectral_radius(&fl.plate), 5),
        format_number(crate::engine::objects::PLATE_MASS, 2),
    ));
}
