//! Speed of the dynamics (issue 2 targets, on this 2-core machine): closed-form M + c + g of scara3
//! under 60 ns; generic RNEA of scara3 under 250 ns and CRBA under 150 ns, with no allocation in
//! the hot path (the workspace `Data` is reused). Pinocchio 4.1 measured ~300 ns RNEA and ~170 ns
//! CRBA on the two-link arm here.
//!
//! Issue 12 adds the real arms (urdf/ur5.urdf, 6 joints; urdf/panda.urdf, 7) and Khatib's
//! operational-space terms: `opspace/<robot>_<task>` is Λ, J̄ and N from M and J
//! (`dynamics::projection::TaskProjection::update`), `opspace_state/<robot>_<task>` the whole
//! state (CRBA for M, the task Jacobian, then Λ, J̄, N). scripts/dynamics_vs_pinocchio.py times
//! Pinocchio's C++ algorithms on the same URDFs and prints the ratios. The state's task is the
//! laws' (`Task::testing_sigma` at `SIGMA_MIN_LAWS`); `opspace_stage/<robot>_*` times its stages
//! apart: the task update without σ_min (`task_no_sigma`), σ_min by Jacobi sweeps (`sigma_min`)
//! and the Cholesky threshold test that replaces it above the threshold (`sigma_test`).
//!
//! `forward/<robot>` is q̈ by CRBA + RNEA + Cholesky (`dynamics::forward_dynamics`), `aba/<robot>`
//! the same q̈ by the articulated-body algorithm (`dynamics::aba`).
//!
//! `rnea_derivatives/<robot>` is ∂τ/∂q and ∂τ/∂q̇ of inverse dynamics
//! (`dynamics::derivatives::rnea_derivatives`, RNEA itself included) on the real arms, and
//! `fd_derivatives/<robot>` ∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ of forward dynamics (q̈ itself included).

use armlab::dynamics::{
    aba, crba, forward_dynamics, forward_dynamics_derivatives, rnea, rnea_derivatives, Data,
    DerivativeWorkspace,
};
use armlab::robot::{load_urdf, LoadOptions, Model};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, DVector};
use std::hint::black_box;
use std::path::PathBuf;

fn robot(name: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("urdf/{name}.urdf"));
    load_urdf(&path, &LoadOptions::default()).expect("shipped URDF loads")
}

fn bench_generic(c: &mut Criterion) {
    for (name, q, qd, qdd) in [
        ("planar2", vec![0.3, -0.7], vec![0.5, -1.0], vec![1.0, 2.0]),
        (
            "scara3",
            vec![0.3, -0.7, 0.2],
            vec![0.5, -1.0, 0.1],
            vec![1.0, 2.0, -0.5],
        ),
        (
            "ur5",
            vec![0.3, -1.2, 1.4, -1.6, -1.5, 0.2],
            vec![0.5, -1.0, 0.1, 0.3, -0.2, 0.4],
            vec![1.0, 2.0, -0.5, 0.7, -1.1, 0.3],
        ),
        (
            "panda",
            vec![0.1, -0.7, 0.2, -2.3, 0.1, 1.6, 0.7],
            vec![0.5, -1.0, 0.1, 0.3, -0.2, 0.4, 0.1],
            vec![1.0, 2.0, -0.5, 0.7, -1.1, 0.3, 0.2],
        ),
    ] {
        let model = robot(name);
        let mut data = Data::new(&model);
        c.bench_function(&format!("rnea/{name}"), |b| {
            b.iter(|| {
                rnea(
                    &model,
                    &mut data,
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                );
                black_box(data.tau[0])
            })
        });
        c.bench_function(&format!("crba/{name}"), |b| {
            b.iter(|| {
                crba(&model, &mut data, black_box(&q));
                black_box(data.mass_matrix[(0, 0)])
            })
        });
        // Forward dynamics two ways, the third vector read as the torque: CRBA + RNEA + Cholesky
        // (`forward_dynamics`, the analytic plant's) and the articulated-body algorithm.
        let mut out = DVector::zeros(model.dof());
        c.bench_function(&format!("forward/{name}"), |b| {
            b.iter(|| {
                forward_dynamics(
                    &model,
                    &mut data,
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                    &mut out,
                );
                black_box(out[0])
            })
        });
        c.bench_function(&format!("aba/{name}"), |b| {
            b.iter(|| {
                aba(
                    &model,
                    &mut data,
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                    &mut out,
                );
                black_box(out[0])
            })
        });
        if name == "ur5" || name == "panda" {
            let mut ws = DerivativeWorkspace::new(&model);
            c.bench_function(&format!("rnea_derivatives/{name}"), |b| {
                b.iter(|| {
                    rnea_derivatives(
                        &model,
                        &mut data,
                        &mut ws,
                        black_box(&q),
                        black_box(&qd),
                        black_box(&qdd),
                    );
                    black_box(ws.drnea_dq[(0, 0)])
                })
            });
            // The third vector read as the torque, as for `aba/<robot>`.
            c.bench_function(&format!("fd_derivatives/{name}"), |b| {
                b.iter(|| {
                    forward_dynamics_derivatives(
                        &model,
                        &mut data,
                        &mut ws,
                        black_box(&q),
                        black_box(&qd),
                        black_box(&qdd),
                    );
                    black_box(ws.dfd_dq[(0, 0)])
                })
            });
        }
    }
}

fn bench_closed_form(c: &mut Criterion) {
    for (name, q, qd) in [
        ("planar2", vec![0.3, -0.7], vec![0.5, -1.0]),
        ("scara3", vec![0.3, -0.7, 0.2], vec![0.5, -1.0, 0.1]),
    ] {
        let model = robot(name);
        let mut cf = armlab::analytic::closed_form(&model).expect("closed form exists");
        let n = model.dof();
        let mut m = DMatrix::zeros(n, n);
        let mut cv = DVector::zeros(n);
        let mut g = DVector::zeros(n);
        c.bench_function(&format!("closed_form_m_c_g/{name}"), |b| {
            b.iter(|| {
                cf.mass_matrix(black_box(&q), &mut m);
                cf.coriolis_vector(black_box(&q), black_box(&qd), &mut cv);
                cf.gravity(black_box(&q), &mut g);
                black_box((m[(0, 0)], cv[0], g[0]))
            })
        });
    }
}

fn bench_opspace(c: &mut Criterion) {
    use armlab::dynamics::projection::TaskProjection;
    use armlab::task::{SigmaMin, Task, POSE_ROWS, SIGMA_MIN_LAWS};
    use std::sync::Arc;
    for (name, q) in [
        ("ur5", vec![0.3, -1.2, 1.4, -1.6, -1.5, 0.2]),
        ("panda", vec![0.1, -0.7, 0.2, -2.3, 0.1, 1.6, 0.7]),
    ] {
        let model = Arc::new(robot(name));
        let n = model.dof();
        let zeros = vec![0.0; n];
        for (task_name, rows) in [("position", vec![0, 1, 2]), ("pose", POSE_ROWS.to_vec())] {
            // As the laws evaluate it (control::operational_space::EeTask): the singularity
            // threshold tested by a Cholesky factor, σ_min's value only below it.
            let mut task = Task::new(model.clone(), &rows, None, SIGMA_MIN_LAWS)
                .expect("task")
                .testing_sigma();
            let mut data = Data::new(&model);
            let mut projection = TaskProjection::new(rows.len(), n);
            crba(&model, &mut data, &q);
            let mass = data.mass_matrix.clone();
            let j = task.update(&q, &zeros).jacobian.clone();
            c.bench_function(&format!("opspace/{name}_{task_name}"), |b| {
                b.iter(|| {
                    projection
                        .update(black_box(&mass), black_box(&j), 0.0)
                        .expect("SPD");
                    black_box(projection.null[(0, 0)])
                })
            });
            if task_name == "pose" {
                // The stages of opspace_state, one by one (the profile in docs/contact.md).
                let mut bare = Task::new(model.clone(), &rows, None, 0.0)
                    .expect("task")
                    .computing(false, true);
                c.bench_function(&format!("opspace_stage/{name}_task_no_sigma"), |b| {
                    b.iter(|| black_box(bare.update(black_box(&q), &zeros).jdot_qd[0]))
                });
                let mut sigma = SigmaMin::new(rows.len(), n);
                c.bench_function(&format!("opspace_stage/{name}_sigma_min"), |b| {
                    b.iter(|| black_box(sigma.compute(black_box(&j))))
                });
                c.bench_function(&format!("opspace_stage/{name}_sigma_test"), |b| {
                    b.iter(|| black_box(SigmaMin::exceeds(black_box(&j), SIGMA_MIN_LAWS)))
                });
            }
            c.bench_function(&format!("opspace_state/{name}_{task_name}"), |b| {
                b.iter(|| {
                    crba(&model, &mut data, black_box(&q));
                    let state = task.update(black_box(&q), &zeros);
                    projection
                        .update(&data.mass_matrix, &state.jacobian, 0.0)
                        .expect("SPD");
                    black_box(projection.null[(0, 0)])
                })
            });
        }
    }
}

criterion_group!(benches, bench_generic, bench_closed_form, bench_opspace);
criterion_main!(benches);
