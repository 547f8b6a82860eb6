//! `armlab compare`: one scene on both plants, and how far apart they drift; with a recording,
//! both arms in one world (the analytic plant's as a translucent ghost) and their joint traces
//! in shared plots.

use crate::dynamics::total_energy;
use crate::kinematics::all_frame_poses;
use crate::multibody::Data;
use crate::record::{Ghost, RecordError, RrdRecorder, Summary, Trace};
use crate::run::{prepare, prepare_recorder, Finished, Prepared, RrdOptions, RunBuilder, RunError};
use crate::scene::{PlantKind, Scene};
use nalgebra::Isometry3;
use serde::Serialize;

/// Joint-space divergence between two traces sampled at the same instants.
#[derive(Debug, Clone, Serialize)]
pub struct Divergence {
    /// max over time of |q_rapier − q_analytic| per joint.
    pub max_abs: Vec<f64>,
    /// RMS over time per joint.
    pub rms: Vec<f64>,
    /// (t, max over joints of |Δq|), about 100 points for plotting.
    pub series: Vec<(f64, f64)>,
}

/// Energy bookkeeping of one plant: E(end) − E(0), meaningful when no torque acts.
#[derive(Debug, Clone, Serialize)]
pub struct EnergyDrift {
    /// Total energy (kinetic + potential) at the first sample, J.
    pub initial: f64,
    /// Total energy at the last sample, J.
    pub last: f64,
    /// `last − initial`, J.
    pub drift: f64,
    /// True when the controller applied no torque, so drift measures the plant alone
    /// (minus what joint friction dissipates).
    pub torque_free: bool,
}

/// What `armlab compare` prints: both runs' summaries, their divergence and each plant's energy
/// drift.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// Name of the scene.
    pub scene: String,
    /// The run on the rapier plant.
    pub rapier: Summary,
    /// The run on the analytic plant.
    pub analytic: Summary,
    /// How far the two runs' joints drift apart.
    pub divergence: Divergence,
    /// Each plant's energy drift, by plant name (rapier first).
    pub energy: [(String, EnergyDrift); 2],
}

/// The joint divergence of two traces (compared over their common length).
pub fn divergence(a: &Trace, b: &Trace) -> Divergence {
    let n = a.dof();
    let len = a.samples.len().min(b.samples.len());
    let mut max_abs = vec![0.0f64; n];
    let mut sq = vec![0.0f64; n];
    let mut series = Vec::new();
    let every = (len / 100).max(1);
    for k in 0..len {
        let (sa, sb) = (&a.samples[k], &b.samples[k]);
        let mut worst = 0.0f64;
        for i in 0..n {
            let d = (sa.q[i] - sb.q[i]).abs();
            max_abs[i] = max_abs[i].max(d);
            sq[i] += d * d;
            worst = worst.max(d);
        }
        if k % every == 0 || k + 1 == len {
            series.push((sa.t, worst));
        }
    }
    let rms = sq.iter().map(|s| (s / len.max(1) as f64).sqrt()).collect();
    Divergence {
        max_abs,
        rms,
        series,
    }
}

fn energy_drift(model: &crate::multibody::Model, trace: &Trace) -> EnergyDrift {
    let e = |k: usize| {
        let s = &trace.samples[k];
        total_energy(model, &s.q, &s.qd)
    };
    let initial = e(0);
    let last = e(trace.samples.len() - 1);
    EnergyDrift {
        initial,
        last,
        drift: last - initial,
        torque_free: trace
            .samples
            .iter()
            .all(|s| s.tau.iter().all(|v| *v == 0.0)),
    }
}

/// The scene's run on `plant`, its samples kept.
fn kept_run(scene: &Scene, plant: PlantKind) -> Result<Finished, RunError> {
    RunBuilder::new(scene)
        .plant(plant)
        .trace(true)
        .build()?
        .finish()
}

/// Runs `scene` on both plants.
pub fn compare_scene(scene: &Scene) -> Result<Comparison, RunError> {
    let rapier = kept_run(scene, PlantKind::Rapier)?;
    let analytic = kept_run(scene, PlantKind::Analytic)?;
    Ok(comparison(
        scene,
        &rapier.trace,
        &rapier.model,
        rapier.summary,
        analytic,
    ))
}

/// The ghost's colour: a pale blue that stays apart from the URDF colours, mostly transparent.
const GHOST_RGBA: [f64; 4] = [0.55, 0.75, 1.0, 0.35];

/// [`compare_scene`], also recording both runs into one rerun recording (`rrd`: a file and/or a
/// spawned viewer): the rapier arm as in `armlab run`, the analytic arm as a translucent ghost
/// under `world/analytic`, its joint traces as `plots/{q,qd,tau}_analytic` in the same views.
/// The analytic plant runs first, so a scene it cannot run fails before anything is written.
pub fn compare_scene_recorded(scene: &Scene, rrd: &RrdOptions) -> Result<Comparison, RunError> {
    if rrd.path.is_none() && !rrd.spawn {
        return compare_scene(scene);
    }
    let analytic = kept_run(scene, PlantKind::Analytic)?;
    let prepared = prepare(scene)?;
    let failed = |e: RecordError| RunError::Failed(e.to_string());
    let mut recorder = RrdRecorder::open(
        &format!("armlab_compare_{}", scene.name),
        rrd.path.as_deref(),
        rrd.spawn,
    )
    .map_err(failed)?;
    prepare_recorder(&mut recorder, scene, &prepared, "rapier").map_err(failed)?;
    let poses = world_frame_poses(&prepared, &analytic.trace);
    recorder
        .log_ghost(&Ghost {
            label: "analytic",
            model: &analytic.model,
            rgba: GHOST_RGBA,
            samples: &analytic.trace.samples,
            frame_poses: &poses,
        })
        .map_err(failed)?;
    let rapier = RunBuilder::new(scene)
        .prepared(prepared)
        .plant(PlantKind::Rapier)
        .trace(true)
        .recorder(&mut recorder)
        .build()?
        .finish()?;
    recorder.finish().map_err(failed)?;
    Ok(comparison(
        scene,
        &rapier.trace,
        &rapier.model,
        rapier.summary,
        analytic,
    ))
}

/// Every model frame's world pose at each sample of `trace` (robot at `prepared.base`).
fn world_frame_poses(prepared: &Prepared, trace: &Trace) -> Vec<Vec<Isometry3<f64>>> {
    let model = &prepared.model;
    let mut data = Data::new(model);
    trace
        .samples
        .iter()
        .map(|s| {
            all_frame_poses(model, &mut data, &s.q)
                .into_iter()
                .map(|p| prepared.base * p)
                .collect()
        })
        .collect()
}

fn comparison(
    scene: &Scene,
    rapier_trace: &Trace,
    rapier_model: &crate::multibody::Model,
    rapier_summary: Summary,
    analytic: crate::run::Finished,
) -> Comparison {
    let divergence = divergence(rapier_trace, &analytic.trace);
    let energy = [
        (
            "rapier".to_string(),
            energy_drift(rapier_model, rapier_trace),
        ),
        (
            "analytic".to_string(),
            energy_drift(&analytic.model, &analytic.trace),
        ),
    ];
    Comparison {
        scene: scene.name.clone(),
        rapier: rapier_summary,
        analytic: analytic.summary,
        divergence,
        energy,
    }
}
