//! Cost of one simulated second on armlab's plants, and the trajectory it produced, for
//! scripts/cost_at_accuracy.py (which scores every engine against its own converged run) and for
//! the analytic plant's per-step cost beside MuJoCo's RK4.
//!
//! cargo run --release --example plant_cost -- CASE PLANT [key=value ...]
//!
//! CASE: `planar2_free` (seed 000's free fall from q = 0, τ = 0), `ur5_free` (the shipped UR5 from
//! q = 0, τ = 0) or `panda_hold` (the shipped Panda from its ready pose under a joint PD hold of
//! that pose, K_P = 100 N m/rad and K_D = 10 N m s/rad on every joint, computed from the plant's
//! state at every control period and held over it). PLANT: `analytic` or `rapier`.
//! Keys: `dt` (control period, s, default 1e-3), `duration` (s, default 1), `rtol` and `atol`
//! (analytic; default the scene defaults, 1e-10 and 1e-12), `substeps` (rapier; default 4),
//! `min_cpu` (s of thread CPU time the timing runs add up to at least, default 0.3; at most 9 runs).
//!
//! Prints one JSON object: the settings, `cpu_per_sim_s` (thread CPU time per simulated second of
//! the plant's steps and the PD, the least over the runs: a shared machine's other jobs only add
//! to it), `us_per_step`, the run count, the analytic plant's `accepted` and `rejected`
//! Dormand–Prince steps and `rhs` evaluations per control step, and `q`: the joint positions
//! every millisecond of the first run (t = 0 first).

use armlab::assemble::dynamics_for;
use armlab::engine::SolverSettings;
use armlab::plant::{AnalyticPlant, Plant, RapierPlant, Tolerances};
use armlab::robot::{load_urdf, LoadOptions};
use nalgebra::Isometry3;
use std::path::PathBuf;
use std::sync::Arc;

mod common;
use common::thread_seconds;

/// The shipped Panda's ready pose (franka's q of the "ready" posture), also energy_vs_mujoco's.
/// Written to six decimals as scripts/cost_at_accuracy.py writes it for MuJoCo and Drake: every
/// engine starts from the same numbers, not from π/4 and π/2 to the last bit.
#[allow(clippy::approx_constant)]
const PANDA_READY: [f64; 7] = [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398];
const KP: f64 = 100.0;
const KD: f64 = 10.0;
const SAMPLE: f64 = 1e-3;
const MAX_RUNS: usize = 9;

struct Settings {
    dt: f64,
    duration: f64,
    rtol: f64,
    atol: f64,
    substeps: usize,
    min_cpu: f64,
}

fn parse(args: &[String]) -> Result<Settings, String> {
    let mut s = Settings {
        dt: 1e-3,
        duration: 1.0,
        rtol: 1e-10,
        atol: 1e-12,
        substeps: SolverSettings::default().substeps,
        min_cpu: 0.3,
    };
    for a in args {
        let (key, value) = a
            .split_once('=')
            .ok_or(format!("expected key=value, got {a}"))?;
        let number = || {
            value
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v > 0.0)
                .ok_or(format!("{key}: expected a positive number, got {value}"))
        };
        match key {
            "dt" => s.dt = number()?,
            "duration" => s.duration = number()?,
            "rtol" => s.rtol = number()?,
            "atol" => s.atol = number()?,
            "min_cpu" => s.min_cpu = number()?,
            "substeps" => {
                s.substeps = value.parse().ok().filter(|n| *n > 0).ok_or(format!(
                    "substeps: expected a positive integer, got {value}"
                ))?
            }
            _ => return Err(format!("unknown key {key}")),
        }
    }
    Ok(s)
}

/// Steps `plant` over the duration with the case's torque; records q every millisecond into
/// `samples` when given. Returns the thread CPU time of the loop.
fn run(
    plant: &mut dyn Plant,
    hold: Option<&[f64]>,
    s: &Settings,
    mut samples: Option<&mut Vec<Vec<f64>>>,
) -> Result<f64, Box<dyn std::error::Error>> {
    let n = plant.dof();
    let steps = (s.duration / s.dt).round() as usize;
    let every = ((SAMPLE / s.dt).round() as usize).max(1);
    let mut tau = vec![0.0; n];
    if let Some(out) = samples.as_deref_mut() {
        out.push(plant.sensors().q.to_vec());
    }
    let t0 = thread_seconds();
    for k in 1..=steps {
        if let Some(q_ref) = hold {
            let sensors = plant.sensors();
            for i in 0..n {
                tau[i] = -KP * (sensors.q[i] - q_ref[i]) - KD * sensors.qd[i];
            }
        }
        plant.step(&tau)?;
        if k % every == 0 {
            if let Some(out) = samples.as_deref_mut() {
                out.push(plant.sensors().q.to_vec());
            }
        }
    }
    Ok(thread_seconds() - t0)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage =
        "usage: plant_cost planar2_free|ur5_free|panda_hold analytic|rapier [key=value ...]";
    let (case, kind) = match (args.first(), args.get(1)) {
        (Some(c), Some(k)) => (c.as_str(), k.as_str()),
        _ => return Err(usage.into()),
    };
    let s = parse(&args[2..])?;
    let (urdf, q0, hold): (&str, Vec<f64>, bool) = match case {
        "planar2_free" => ("planar2", vec![0.0; 2], false),
        "ur5_free" => ("ur5", vec![0.0; 6], false),
        "panda_hold" => ("panda", PANDA_READY.to_vec(), true),
        _ => return Err(usage.into()),
    };
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("urdf/{urdf}.urdf"));
    let model = Arc::new(load_urdf(&path, &LoadOptions::default())?);
    let qd0 = vec![0.0; q0.len()];
    let q_ref = hold.then_some(q0.as_slice());
    let tolerances = Tolerances {
        rtol: s.rtol,
        atol: s.atol,
        ..Tolerances::default()
    };
    let analytic = || -> Result<AnalyticPlant, Box<dyn std::error::Error>> {
        let dynamics = dynamics_for(&model, None, 1.0, 1.0)?;
        Ok(AnalyticPlant::new(
            model.clone(),
            dynamics,
            Isometry3::identity(),
            None,
            Vec::new(),
            s.dt,
            tolerances,
            &q0,
            &qd0,
        )?)
    };
    let rapier = || -> Result<RapierPlant, Box<dyn std::error::Error>> {
        let settings = SolverSettings {
            substeps: s.substeps,
            ..SolverSettings::default()
        };
        Ok(RapierPlant::new(
            &model,
            Isometry3::identity(),
            &[],
            s.dt,
            settings,
            &q0,
            &qd0,
        )?)
    };
    let mut samples = Vec::new();
    let mut times = Vec::new();
    let mut counts = None;
    while times.len() < MAX_RUNS && (times.is_empty() || times.iter().sum::<f64>() < s.min_cpu) {
        let record = times.is_empty().then_some(&mut samples);
        let seconds = match kind {
            "analytic" => {
                let mut plant = analytic()?;
                let seconds = run(&mut plant, q_ref, &s, record)?;
                counts = Some((plant.step_counts(), plant.evaluations()));
                seconds
            }
            "rapier" => run(&mut rapier()?, q_ref, &s, record)?,
            _ => return Err(usage.into()),
        };
        times.push(seconds);
    }
    let runs = times.len();
    let least = times.iter().copied().fold(f64::INFINITY, f64::min);
    let steps = (s.duration / s.dt).round();
    let mut json = format!(
        "{{\"case\": \"{case}\", \"plant\": \"{kind}\", \"dt\": {:e}, \"duration\": {}, \
         \"cpu_per_sim_s\": {:e}, \"us_per_step\": {:e}, \"runs\": {runs}",
        s.dt,
        s.duration,
        least / s.duration,
        least / steps * 1e6
    );
    match (kind, counts) {
        ("analytic", Some(((accepted, rejected), evaluations))) => json += &format!(
            ", \"rtol\": {:e}, \"atol\": {:e}, \"accepted\": {:e}, \"rejected\": {:e}, \"rhs\": {:e}",
            s.rtol,
            s.atol,
            accepted as f64 / steps,
            rejected as f64 / steps,
            // As counted by the integrator: one at a period's start unless the held torque is
            // unchanged (FSAL across periods), six per attempted step.
            evaluations as f64 / steps
        ),
        _ => json += &format!(", \"substeps\": {}", s.substeps),
    }
    let rows: Vec<String> = samples
        .iter()
        .map(|q| {
            let v: Vec<String> = q.iter().map(|x| format!("{x:.17e}")).collect();
            format!("[{}]", v.join(","))
        })
        .collect();
    json += &format!(", \"q\": [{}]}}", rows.join(","));
    println!("{json}");
    Ok(())
}
