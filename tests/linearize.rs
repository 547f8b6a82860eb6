//! The linearised closed loop (`armlab::linearize`) against closed forms and the run.

mod common;

use armlab::linearize::{linearize, LinearizeOptions, OperatingPoint};
use common::load_scene;

#[test]
fn explore() {
    for name in std::fs::read_dir(common::crate_path("scenes")).unwrap() {
        let path = name.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let scene = common::load_scene_at(&path, &[]);
        let t = std::time::Instant::now();
        for at in [OperatingPoint::Equilibrium, OperatingPoint::Time(0.1)] {
            match linearize(&scene, &LinearizeOptions { at, plant: None }) {
                Ok(l) => println!(
                    "{} {at:?}: stable {} margin {:.6} states {} dropped {:?} cont {:?} ({:?})",
                    scene.name,
                    l.stable,
                    l.margin,
                    l.state_names.len(),
                    l.dropped_states,
                    l.continuous_margin,
                    t.elapsed()
                ),
                Err(e) => println!("{} {at:?}: ERROR {e} ({:?})", scene.name, t.elapsed()),
            }
        }
    }
    let _ = load_scene;
}

#[test]
fn explore_one() {
    let name = std::env::var("SCENE").unwrap_or("scara3_parallel".into());
    let scene = load_scene(&name, &[]);
    let l = linearize(&scene, &LinearizeOptions::default()).unwrap();
    println!("{}", serde_json::to_string(&l.to_json()).unwrap());
}
