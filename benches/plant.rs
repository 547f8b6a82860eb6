//! Plant speed per simulated second (issue 3): the analytic plant of planar2 at the tolerance that
//! matches the reference to 1e-8 (rtol 1e-10, atol 1e-12) should be at least 10× faster than the
//! rapier plant at dt = 1 ms.

use armlab::run::{build_plant, prepare};
use armlab::scene::{PlantKind, Scene};
use criterion::{criterion_group, criterion_main, Criterion};
use std::path::PathBuf;

fn scene() -> Scene {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/planar2_free_fall.toml");
    Scene::load(&p, &["plant.duration=1.0".to_string()]).expect("shipped scene loads")
}

fn bench_plants(c: &mut Criterion) {
    let scene = scene();
    let prepared = prepare(&scene).expect("scene prepares");
    let tau = [0.0, 0.0];
    let mut group = c.benchmark_group("planar2_one_simulated_second");
    group.sample_size(20);
    for (name, kind) in [
        ("analytic", PlantKind::Analytic),
        ("rapier", PlantKind::Rapier),
    ] {
        group.bench_function(name, |b| {
            b.iter_batched(
                || build_plant(&scene, &prepared, kind).expect("plant builds"),
                |mut plant| {
                    for _ in 0..1000 {
                        plant.step(&tau).expect("step");
                    }
                    plant
                },
                criterion::BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, bench_plants);
criterion_main!(benches);
