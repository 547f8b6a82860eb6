//! Issue 11 item 4: rapier's planar2 free fall against the analytic plant (adaptive
//! Dormand–Prince, rtol 1e-10) for dt ∈ {1, 0.5, 0.1} ms and substeps ∈ {1, 2, 4, 8}: the largest
//! joint error over the first second, the error at t = 1 s, and the engine's cost per step and
//! per simulated second. With `--reference FILE` it also writes the analytic trajectory
//! (t, q0, q1 every 0.1 ms), which scripts/step_cost_vs_mujoco.py scores MuJoCo against.
//!
//! cargo run --release --example free_fall_accuracy [-- --reference FILE]

use armlab::engine::{RapierWorld, SolverSettings};
use armlab::run::RunBuilder;
use armlab::scene::{PlantKind, Scene};
use nalgebra::Isometry3;
use std::io::Write;
use std::path::PathBuf;

const DURATION: f64 = 1.0;

mod common;
use common::thread_seconds;

fn scene(set: &[String]) -> Result<Scene, Box<dyn std::error::Error>> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/planar2_free_fall.toml");
    Ok(Scene::load(&path, set)?)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let reference_out = args
        .iter()
        .position(|a| a == "--reference")
        .and_then(|i| args.get(i + 1));
    // The reference at 0.1 ms: every dt below is a multiple of it.
    let fine = 1e-4;
    let set = vec![
        format!("plant.duration={DURATION}"),
        format!("plant.dt={fine}"),
    ];
    let reference = RunBuilder::new(&scene(&set)?)
        .plant(PlantKind::Analytic)
        .trace(true)
        .build()
        .and_then(|r| r.finish())?;
    let reference: Vec<[f64; 2]> = reference
        .trace
        .samples
        .iter()
        .map(|s| [s.q[0], s.q[1]])
        .collect();
    if let Some(path) = reference_out {
        let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(f, "t,q0,q1")?;
        for (k, q) in reference.iter().enumerate() {
            writeln!(f, "{:.6},{:.17e},{:.17e}", k as f64 * fine, q[0], q[1])?;
        }
    }
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("urdf/planar2.urdf");
    let model = armlab::robot::load_urdf(&path, &armlab::robot::LoadOptions::default())?;
    println!("dt_ms substeps max_error_rad final_error_rad us_per_step us_per_sim_ms");
    for dt in [1e-3, 5e-4, 1e-4] {
        let every = (dt / fine).round() as usize;
        for substeps in [1, 2, 4, 8] {
            let settings = SolverSettings {
                substeps,
                ..SolverSettings::default()
            };
            let mut world =
                RapierWorld::with_settings(&model, Isometry3::identity(), &[], dt, settings)?;
            let steps = (DURATION / dt).round() as usize;
            let (mut worst, mut last) = (0.0f64, 0.0f64);
            let mut q = [0.0; 2];
            let t0 = thread_seconds();
            for k in 1..=steps {
                world.step(&[0.0, 0.0]);
                world.q_into(&mut q);
                let r = reference[k * every];
                last = (q[0] - r[0]).abs().max((q[1] - r[1]).abs());
                worst = worst.max(last);
            }
            let us = (thread_seconds() - t0) / steps as f64 * 1e6;
            println!(
                "{:.1} {substeps} {worst:.3e} {last:.3e} {us:.2} {:.2}",
                dt * 1e3,
                us * 1e-3 / dt
            );
        }
    }
    Ok(())
}
