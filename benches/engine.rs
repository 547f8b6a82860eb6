//! Speed of one rapier engine step (issue 3 targets, on this 2-core machine): planar2 without
//! contacts at dt = 1 ms under 15 µs; scara3 with its tool pressed on the rigid plate under 40 µs.
//! On this machine MuJoCo 4.0 stepped the two-link arm at about 2 µs, a minimal rapier3d-f64
//! multibody of it at about 12 µs. Measured here (criterion, release): planar2 8.3 µs, scara3 on
//! the rigid plate 14.7 µs, on the 1e3 N/m spring plate 21.5 µs (contact readout included).

use armlab::engine::{RapierWorld, WorldObject};
use armlab::robot::{load_urdf, LoadOptions, Model};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Isometry3, Vector3};
use std::hint::black_box;
use std::path::PathBuf;

fn robot(name: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("urdf/{name}.urdf"));
    load_urdf(&path, &LoadOptions::default()).expect("shipped URDF loads")
}

fn wall(stiffness: Option<f64>) -> WorldObject {
    WorldObject::Wall {
        point: Vector3::new(0.645, 0.373, 0.25),
        normal: Vector3::z_axis(),
        size: [0.4, 0.4],
        stiffness,
        damping: 20.0,
        friction: 0.8,
    }
}

fn bench_steps(c: &mut Criterion) {
    // planar2 swinging freely from q = 0 (a conservative motion, bounded however long it runs).
    let model = robot("planar2");
    let mut world = RapierWorld::new(&model, Isometry3::identity(), &[], 1e-3).expect("world");
    let tau = [0.0, 0.0];
    c.bench_function("engine_step/planar2_free", |b| {
        b.iter(|| {
            world.step(black_box(&tau));
            black_box(world.q()[0])
        })
    });

    // scara3 resting on the plate at z = 0.25 and pressing with 5 N (seed 001's contact).
    let model = robot("scara3");
    for (name, stiffness) in [("rigid_wall", None), ("spring_plate_1e3", Some(1e3))] {
        let mut world = RapierWorld::new(&model, Isometry3::identity(), &[wall(stiffness)], 1e-3)
            .expect("world");
        world.set_state(&[0.0, 1.2, 0.5], &[0.0; 3]);
        let tau = [0.0, 0.0, 5.0];
        for _ in 0..1000 {
            world.step(&tau); // settle into contact before timing
        }
        assert!(
            world.contact_force_on_robot().z > 5.0,
            "the tool must be in contact"
        );
        c.bench_function(&format!("engine_step/scara3_{name}"), |b| {
            b.iter(|| {
                world.step(black_box(&tau));
                black_box(world.contact_force_on_robot().z)
            })
        });
    }
}

criterion_group!(benches, bench_steps);
criterion_main!(benches);
