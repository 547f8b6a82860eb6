//! What the analytic plant's contact costs: CPU time per simulated second of a scene's run on the
//! analytic plant, on the same scene without its objects, and on rapier; and, for the main job
//! (scara3 held on the rigid wall by τ3 = 5 N), the integrator's accepted and rejected steps per
//! control period in contact.
//!
//! cargo run --release --example analytic_contact_cost -- SCENE.toml [SCENE.toml ...]
//!
//! Prints one line per scene: `scene analytic_us_per_s free_us_per_s rapier_us_per_s`, in this
//! thread's CPU time (`CLOCK_THREAD_CPUTIME_ID`), the best of three runs.

use armlab::assemble::{analytic_plant, prepare};
use armlab::plant::Plant;
use armlab::run::RunBuilder;
use armlab::scene::{PlantKind, Scene};
use std::path::PathBuf;

mod common;
use common::thread_seconds;

/// Best of three CPU times of the whole run, µs per simulated second.
fn cost(scene: &Scene, plant: PlantKind) -> Result<f64, Box<dyn std::error::Error>> {
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let start = thread_seconds();
        RunBuilder::new(scene).plant(plant).build()?.finish()?;
        best = best.min(thread_seconds() - start);
    }
    Ok(best / scene.plant.duration * 1e6)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenes: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    println!("scene analytic_us_per_s free_us_per_s rapier_us_per_s");
    for path in &scenes {
        let scene = Scene::load(path, &[])?;
        let mut free = scene.clone();
        free.objects.clear();
        println!(
            "{} {:.0} {:.0} {:.0}",
            scene.name,
            cost(&scene, PlantKind::Analytic)?,
            cost(&free, PlantKind::Analytic)?,
            cost(&scene, PlantKind::Rapier)?
        );
    }
    let wall = Scene::load(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/scara3_wall_contact.toml"),
        &[],
    )?;
    let prepared = prepare(&wall)?;
    let mut plant = analytic_plant(&wall, &prepared)?;
    // The first second holds the fall and the touch; the second is the contact at rest.
    for _ in 0..1000 {
        plant.step(&[0.0, 0.0, 5.0])?;
    }
    let (a0, r0) = plant.step_counts();
    let start = thread_seconds();
    for _ in 0..1000 {
        plant.step(&[0.0, 0.0, 5.0])?;
    }
    let seconds = thread_seconds() - start;
    let (a1, r1) = plant.step_counts();
    println!(
        "scara3_wall_contact at rest: {:.2} accepted and {:.3} rejected steps per 1 ms period, {:.1} us per period, {:.2} us per accepted step",
        (a1 - a0) as f64 / 1000.0,
        (r1 - r0) as f64 / 1000.0,
        seconds * 1e3,
        seconds * 1e6 / (a1 - a0) as f64
    );
    let (a, r) = plant.step_counts();
    println!("scara3_wall_contact over 2 s: {a} accepted, {r} rejected");
    Ok(())
}
