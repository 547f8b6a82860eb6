//! Wall-clock cost of one rapier plant step, for scripts/step_cost_vs_mujoco.py (which times
//! MuJoCo's `mj_step` on the same URDF in the same run) and for profiling with `perf`.
//!
//! cargo run --release --example step_cost -- free URDF [STEPS] [SUBSTEPS]
//!     the arm from q = 0 with τ = 0 (planar2: the free fall)
//! cargo run --release --example step_cost -- hold URDF [STEPS] [SUBSTEPS]
//!     a joint PD hold of q = 0 (K_P = 100, K_D = 10 per joint), no world objects
//! cargo run --release --example step_cost -- scara3_wall [STEPS] [SUBSTEPS]
//!     scara3's tool pressing the rigid wall with 5 N (benches/engine.rs's case)
//!
//! Prints `us_per_step <median of 7 batches>` and the batch spread, in this thread's CPU time
//! (`CLOCK_THREAD_CPUTIME_ID`): on a shared machine wall-clock time also counts the time the
//! thread waited for a core.

use armlab::engine::{RapierWorld, SolverSettings, WorldObject};
use armlab::robot::{load_urdf, LoadOptions};
use nalgebra::{Isometry3, Vector3};
use std::path::PathBuf;

const DT: f64 = 1e-3;
const BATCHES: usize = 7;

mod common;
use common::thread_seconds;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mode = args.first().map(String::as_str).unwrap_or("scara3_wall");
    let (urdf, rest) = if mode == "scara3_wall" {
        (
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("urdf/scara3.urdf"),
            &args[1.min(args.len())..],
        )
    } else {
        let path = args.get(1).ok_or("expected a URDF path after the mode")?;
        (PathBuf::from(path), &args[2.min(args.len())..])
    };
    let steps: usize = rest.first().map_or(Ok(2000), |s| s.parse())?;
    let substeps: usize = rest
        .get(1)
        .map_or(Ok(SolverSettings::default().substeps), |s| s.parse())?;
    let settings = SolverSettings {
        substeps,
        ..SolverSettings::default()
    };
    let model = load_urdf(&urdf, &LoadOptions::default())?;
    let n = model.dof();
    let objects = if mode == "scara3_wall" {
        vec![WorldObject::Wall {
            point: Vector3::new(0.645, 0.373, 0.25),
            normal: Vector3::z_axis(),
            size: [0.4, 0.4],
            stiffness: None,
            damping: 0.0,
            friction: 0.8,
        }]
    } else {
        Vec::new()
    };
    let mut world =
        RapierWorld::with_settings(&model, Isometry3::identity(), &objects, DT, settings)?;
    let mut tau = vec![0.0; n];
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    if mode == "scara3_wall" {
        world.set_state(&[0.0, 1.2, 0.5], &[0.0; 3]);
        tau[2] = 5.0;
        for _ in 0..1000 {
            world.step(&tau);
        }
    }
    let mut one = |world: &mut RapierWorld, tau: &mut [f64]| {
        if mode == "hold" {
            world.q_into(&mut q);
            world.qd_into(&mut qd);
            for i in 0..n {
                tau[i] = -100.0 * q[i] - 10.0 * qd[i];
            }
        }
        world.step(tau);
    };
    for _ in 0..steps / 4 {
        one(&mut world, &mut tau);
    }
    let mut per_step = Vec::with_capacity(BATCHES);
    for _ in 0..BATCHES {
        let t0 = thread_seconds();
        for _ in 0..steps {
            one(&mut world, &mut tau);
        }
        per_step.push((thread_seconds() - t0) / steps as f64 * 1e6);
    }
    per_step.sort_by(f64::total_cmp);
    println!(
        "us_per_step {:.3} (min {:.3}, max {:.3}; {mode}, {}, {n} dof, {substeps} substeps)",
        per_step[BATCHES / 2],
        per_step[0],
        per_step[BATCHES - 1],
        urdf.display()
    );
    Ok(())
}
