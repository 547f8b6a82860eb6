//! `armlab report` speed (issue 6): the whole document (every scene on both plants, the seed
//! experiments' variants, all figures) should take under 2 minutes on this 2-core machine.

use armlab::report::{generate, ReportOptions};
use armlab::scene::PlantKind;
use criterion::{criterion_group, criterion_main, Criterion};
use std::path::PathBuf;
use std::time::Duration;

fn bench_report(c: &mut Criterion) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().expect("temporary folder");
    let options = ReportOptions {
        out: dir.path().join("report"),
        scenes: root.join("scenes"),
        urdf: root.join("urdf"),
        plants: vec![PlantKind::Rapier, PlantKind::Analytic],
        jobs: 2,
        quick: false,
        progress: false,
        map_grid: armlab::report::MAP_GRID,
    };
    let mut group = c.benchmark_group("report");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(40));
    group.bench_function("full_both_plants_jobs_2", |b| {
        b.iter(|| {
            let outcome = generate(&options).expect("the report is written");
            assert_eq!(outcome.failed_runs, 0);
            outcome
        })
    });
    group.finish();
}

criterion_group!(benches, bench_report);
criterion_main!(benches);
