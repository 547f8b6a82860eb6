//! `armlab sweep` speed (issue 4): seed 000's 9-run comparison (three laws × three mass cases on
//! planar2_hold, 3 s at dt = 1 ms each) on the analytic plant should finish in under 1 s, and
//! with 2 jobs in under 60 % of the 1-job wall time on a 2-core machine.

use armlab::scene::PlantKind;
use armlab::sweep::{run_sweep, SweepOptions, Vary};
use criterion::{criterion_group, criterion_main, Criterion};
use std::path::PathBuf;

fn comparison() -> Vec<Vary> {
    [
        "controller.model.mass_scale=1.1,1.2,1.3",
        "controller.kind=inertia_pd,computed_torque,adaptive_mass",
    ]
    .iter()
    .map(|v| Vary::parse(v).expect("valid --vary"))
    .collect()
}

fn bench_sweep(c: &mut Criterion) {
    let scene = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/planar2_hold.toml");
    let varies = comparison();
    let mut group = c.benchmark_group("sweep_planar2_comparison_9_runs");
    group.sample_size(10);
    for jobs in [1, 2] {
        let options = SweepOptions {
            jobs,
            plant: Some(PlantKind::Analytic),
            ..SweepOptions::default()
        };
        group.bench_function(format!("analytic_jobs_{jobs}"), |b| {
            b.iter(|| {
                let result = run_sweep(&scene, &varies, &options).expect("sweep runs");
                assert_eq!(result.failures(), 0);
                result
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_sweep);
criterion_main!(benches);
