//! Speed of one rapier engine step at dt = 1 ms with armlab's default solver settings
//! (docs/contact.md): planar2 free (issue 3: < 15 µs; issue 11: ≤ 2× MuJoCo's mj_step, which
//! scripts/step_cost_vs_mujoco.py measures side by side), planar2 at 1, 2 and 8 substeps (item 4's
//! costs), scara3 with its tool pressed on the rigid plate (issue 11: ≤ 10 µs), on the 1e3 N/m
//! spring plate and on the cube, and a joint PD hold of the example-robot-data Panda when the venv
//! of scripts/setup_venv.sh has it. Figures measured are in docs/contact.md.

use armlab::engine::{RapierWorld, SolverSettings, WorldObject};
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
    for substeps in [1, 2, 8] {
        let settings = SolverSettings {
            substeps,
            ..SolverSettings::default()
        };
        let mut world =
            RapierWorld::with_settings(&model, Isometry3::identity(), &[], 1e-3, settings)
                .expect("world");
        c.bench_function(
            &format!("engine_step/planar2_free_{substeps}_substeps"),
            |b| {
                b.iter(|| {
                    world.step(black_box(&tau));
                    black_box(world.q()[0])
                })
            },
        );
    }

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

/// The example-robot-data Panda from the venv of scripts/setup_venv.sh, if it is there.
fn panda() -> Option<Model> {
    let venv = std::env::var_os("ARMLAB_VENV")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/armlab-venv"))
        })?;
    let lib = std::fs::read_dir(venv.join("lib")).ok()?;
    lib.flatten().find_map(|e| {
        let p = e.path().join(
            "site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf",
        );
        load_urdf(&p, &LoadOptions::default()).ok()
    })
}

fn bench_contact_and_arm(c: &mut Criterion) {
    // scara3 pressing the 0.2 kg cube on its table with 5 N.
    let model = robot("scara3");
    let objects = [
        WorldObject::Table {
            top_center: Vector3::new(0.0, 0.75, 0.5),
            size: Vector3::new(0.5, 0.5, 0.5),
            friction: 0.5,
        },
        WorldObject::Cube {
            center: Vector3::new(0.0, 0.75, 0.55),
            size: 0.1,
            mass: 0.2,
            friction: 0.5,
        },
    ];
    let mut world = RapierWorld::new(&model, Isometry3::identity(), &objects, 1e-3).expect("world");
    world.set_state(&[1.0552023205488061, 1.1796482834888409, 0.149], &[0.0; 3]);
    let tau = [0.0, 0.0, 4.0];
    for _ in 0..1000 {
        world.step(&tau);
    }
    assert!(
        world.contact_force_on_robot().z > 4.0,
        "the tool must press the cube"
    );
    c.bench_function("engine_step/scara3_cube", |b| {
        b.iter(|| {
            world.step(black_box(&tau));
            black_box(world.contact_force_on_robot().z)
        })
    });

    let Some(panda) = panda() else {
        eprintln!("engine_step/panda_hold skipped: example-robot-data not found");
        return;
    };
    let n = panda.dof();
    let mut world = RapierWorld::new(&panda, Isometry3::identity(), &[], 1e-3).expect("world");
    let (mut q, mut qd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    c.bench_function("engine_step/panda_hold", |b| {
        b.iter(|| {
            world.q_into(&mut q);
            world.qd_into(&mut qd);
            for i in 0..n {
                tau[i] = -100.0 * q[i] - 10.0 * qd[i];
            }
            world.step(black_box(&tau));
        })
    });
}

criterion_group!(benches, bench_steps, bench_contact_and_arm);
criterion_main!(benches);
