//! Issue 5: every interaction scene should run at least 20× faster than real time on the rapier
//! plant at dt = 1 ms. Criterion reports the wall time of one whole run; the real-time factor is
//! the scene's duration divided by it (printed once per scene).

use armlab::run::RunBuilder;
use armlab::scene::{PlantKind, Scene};
use criterion::{criterion_group, criterion_main, Criterion};
use std::path::PathBuf;
use std::time::Instant;

const SCENES: &[&str] = &[
    "scara3_os_pd",
    "scara3_os_inverse_dynamics",
    "scara3_compliance_soft",
    "scara3_compliance_equal",
    "scara3_compliance_stiff",
    "scara3_compliance_rigid",
    "scara3_impedance",
    "scara3_admittance",
    "scara3_force_p",
    "scara3_force_pi",
    "scara3_parallel",
    "scara3_parallel_rigid",
    "scara3_cube_press",
];

fn bench_scenes(c: &mut Criterion) {
    let mut group = c.benchmark_group("rapier_scene_run");
    group.sample_size(10);
    for name in SCENES {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("scenes/{name}.toml"));
        let scene = Scene::load(&path, &[]).expect("shipped scene loads");
        let start = Instant::now();
        RunBuilder::new(&scene)
            .plant(PlantKind::Rapier)
            .trace(true)
            .build()
            .and_then(|r| r.finish())
            .expect("scene runs");
        let wall = start.elapsed().as_secs_f64();
        eprintln!(
            "{name}: {:.1} s simulated in {:.3} s: {:.0}x real time",
            scene.plant.duration,
            wall,
            scene.plant.duration / wall
        );
        group.bench_function(*name, |b| {
            b.iter(|| {
                RunBuilder::new(&scene)
                    .plant(PlantKind::Rapier)
                    .trace(true)
                    .build()
                    .and_then(|r| r.finish())
                    .expect("scene runs")
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_scenes);
criterion_main!(benches);
