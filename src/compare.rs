//! `armlab compare`: one scene on both plants, and how far apart they drift.

use crate::dynamics::total_energy;
use crate::record::{Summary, Trace};
use crate::run::{run_scene, RrdOptions, RunError};
use crate::scene::{PlantKind, Scene};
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
    pub initial: f64,
    pub last: f64,
    pub drift: f64,
    /// True when the controller applied no torque, so drift measures the plant alone
    /// (minus what joint friction dissipates).
    pub torque_free: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub scene: String,
    pub rapier: Summary,
    pub analytic: Summary,
    pub divergence: Divergence,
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

fn energy_drift(model: &crate::robot::Model, trace: &Trace) -> EnergyDrift {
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

/// Runs `scene` on both plants.
pub fn compare_scene(scene: &Scene) -> Result<Comparison, RunError> {
    let rapier = run_scene(scene, PlantKind::Rapier, &RrdOptions::default())?;
    let analytic = run_scene(scene, PlantKind::Analytic, &RrdOptions::default())?;
    let divergence = divergence(&rapier.trace, &analytic.trace);
    let energy = [
        (
            "rapier".to_string(),
            energy_drift(&rapier.model, &rapier.trace),
        ),
        (
            "analytic".to_string(),
            energy_drift(&analytic.model, &analytic.trace),
        ),
    ];
    Ok(Comparison {
        scene: scene.name.clone(),
        rapier: rapier.summary,
        analytic: analytic.summary,
        divergence,
        energy,
    })
}
