//! The loop allocates nothing per step (issue 10 item 6): a counting global allocator, counted
//! per thread (the harness's other threads do not pollute the count), around steps 100 to 1100
//! of runs driven with `run::Run::step`. Allocations made inside rapier's own step
//! (`engine::inside_engine_step`) are counted apart and printed: rapier 0.36 allocates in its
//! multibody solver every step, which is not armlab's to fix. The operational-space and
//! interaction laws are also counted on their own: each law's `compute`, with the generic and the
//! closed-form internal model.

mod common;
use common::robot;

use armlab::control::force_filter::ForceFilter;
use armlab::control::interaction::{
    Admittance, ContactSurface, ForceControl, Impedance, NormalForceLoop, NormalForcePi,
    ParallelForcePosition,
};
use armlab::control::operational_space::{EeTask, OsInverseDynamics, OsPdGravity};
use armlab::control::task_law::TaskLaw;
use armlab::control::{ControlInput, Controller};
use armlab::dynamics::{Dynamics, GenericDynamics};
use armlab::plant::Sensors;
use armlab::reference::RefSample;
use armlab::run::{prepare, RunBuilder, StepOutcome};
use armlab::scene::{PlantKind, Scene};
use nalgebra::{DVector, Isometry3, Vector3};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static OURS: Cell<u64> = const { Cell::new(0) };
    static ENGINE: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: the thread-locals may be gone while a thread shuts down.
    if COUNTING.try_with(|c| c.get()).unwrap_or(false) {
        let cell = if armlab::engine::inside_engine_step() {
            &ENGINE
        } else {
            &OURS
        };
        let _ = cell.try_with(|n| n.set(n.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations during steps 100..1100 of `scene` on `plant`: (armlab's, rapier's).
fn allocations(scene: &str, plant: PlantKind, overrides: &[&str]) -> (u64, u64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(scene);
    let sets: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let scene = Scene::load(&path, &sets).expect("scene loads");
    let prepared = prepare(&scene).expect("scene prepares");
    // No trace, no files: what the loop itself allocates.
    let mut run = RunBuilder::new(&scene)
        .prepared(prepared)
        .plant(plant)
        .build()
        .expect("run builds");
    assert!(
        run.planned_steps() >= 1100,
        "{}: needs 1100 steps, has {}",
        scene.name,
        run.planned_steps()
    );
    for _ in 0..100 {
        assert_eq!(run.step().unwrap(), StepOutcome::Continue);
    }
    OURS.with(|n| n.set(0));
    ENGINE.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    let mut outcomes_ok = true;
    for _ in 100..1100 {
        outcomes_ok &= run.step().is_ok_and(|o| o == StepOutcome::Continue);
    }
    COUNTING.with(|c| c.set(false));
    assert!(
        outcomes_ok,
        "{}: a step failed or ended the run",
        scene.name
    );
    let counts = (OURS.with(|n| n.get()), ENGINE.with(|n| n.get()));
    // Finishing (summary, controller facts) may allocate; it is not per step.
    run.finish().expect("run finishes");
    counts
}

#[test]
fn joint_space_law_on_the_analytic_plant_allocates_nothing() {
    for kind in ["computed_torque", "adaptive_mass", "inertia_pd"] {
        let set = format!("controller.kind=\"{kind}\"");
        let (ours, engine) = allocations("planar2_hold.toml", PlantKind::Analytic, &[&set]);
        assert_eq!(engine, 0);
        assert_eq!(
            ours, 0,
            "planar2_hold with {kind}: {ours} allocations in 1000 steps"
        );
    }
}

#[test]
fn slotine_li_on_the_analytic_plant_allocates_nothing() {
    let (ours, _) = allocations("pendulum1_slotine_li.toml", PlantKind::Analytic, &[]);
    assert_eq!(
        ours, 0,
        "pendulum1_slotine_li: {ours} allocations in 1000 steps"
    );
}

#[test]
fn armlab_allocates_nothing_around_the_rapier_step() {
    let (ours, engine) = allocations(
        "planar2_hold.toml",
        PlantKind::Rapier,
        &["controller.kind=\"computed_torque\""],
    );
    println!("planar2_hold (computed_torque) on rapier, steps 100..1100: armlab {ours} allocations, rapier's own calls {engine}");
    assert_eq!(
        ours, 0,
        "planar2_hold on rapier: armlab made {ours} allocations in 1000 steps"
    );
}

#[test]
fn interaction_law_allocates_nothing_on_either_plant() {
    let (ours, engine) = allocations("scara3_impedance.toml", PlantKind::Analytic, &[]);
    assert_eq!(engine, 0);
    assert_eq!(
        ours, 0,
        "scara3_impedance (analytic): {ours} allocations in 1000 steps"
    );
    let (ours, engine) = allocations("scara3_impedance.toml", PlantKind::Rapier, &[]);
    println!("scara3_impedance on rapier, steps 100..1100: armlab {ours} allocations, rapier's own calls {engine}");
    assert_eq!(
        ours, 0,
        "scara3_impedance (rapier): armlab made {ours} allocations in 1000 steps"
    );
}

#[test]
fn a_force_law_fed_by_the_wrist_sensor_allocates_nothing_on_either_plant() {
    let ft = [
        "sensors.ft.link=\"quill\"",
        "sensors.ft.tare=true",
        "sensors.ft.noise_std=0.01",
        "sensors.ft.delay=1",
        "controller.force_source=\"ft\"",
    ];
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let (ours, _) = allocations("scara3_impedance.toml", plant, &ft);
        assert_eq!(
            ours, 0,
            "scara3_impedance fed by the F/T sensor ({plant:?}): {ours} allocations in 1000 steps"
        );
    }
}

#[test]
fn cartesian_reference_mapped_to_joints_allocates_nothing() {
    // planar2_line: a joint-space law following a Cartesian line through the IK joint map, whose
    // samples are copied in place from the table solved before the run.
    let (ours, engine) = allocations("planar2_line.toml", PlantKind::Analytic, &[]);
    assert_eq!(engine, 0);
    assert_eq!(
        ours, 0,
        "planar2_line (analytic): {ours} allocations in 1000 steps"
    );
}

/// Allocations on this thread while `f` runs (outside any engine step).
fn allocations_in(mut f: impl FnMut()) -> usize {
    OURS.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    OURS.with(Cell::get) as usize
}

fn laws(closed_form: bool) -> Vec<Box<dyn Controller>> {
    let m = robot("scara3");
    let task = || EeTask::new(m.clone(), Isometry3::identity()).unwrap();
    let model = || -> Box<dyn Dynamics> {
        if closed_form {
            armlab::analytic::closed_form(&m).unwrap()
        } else {
            Box::new(GenericDynamics::new(m.clone()))
        }
    };
    let g = |v: f64| DVector::from_element(3, v);
    let plate = ContactSurface {
        point: Vector3::new(0.6, 0.4, 0.25),
        normal: Vector3::z_axis(),
    };
    let filtered = || TaskLaw::new(task(), model()).with_filter(ForceFilter::new(Some(20.0)));
    let force_loop = || NormalForceLoop::new(&task(), plate, NormalForcePi::new(0.01, 0.5, 1.0));
    vec![
        Box::new(OsPdGravity::new(
            "compliance",
            task(),
            Some(model()),
            g(50.0),
            g(10.0),
        )),
        Box::new(OsInverseDynamics::new(
            TaskLaw::new(task(), model()),
            g(100.0),
            g(20.0),
        )),
        Box::new(Impedance::new(filtered(), g(1.0), g(15.0), g(50.0))),
        Box::new(Admittance::new(
            filtered(),
            (g(1.0), g(15.0), g(50.0)),
            (g(2500.0), g(100.0)),
        )),
        Box::new(ForceControl::new(
            filtered(),
            force_loop(),
            g(2500.0),
            g(100.0),
        )),
        Box::new(ParallelForcePosition::new(
            filtered(),
            force_loop(),
            g(400.0),
            g(40.0),
        )),
    ]
}

#[test]
fn operational_space_and_interaction_laws_do_not_allocate_per_step() {
    let sensors = Sensors {
        t: 0.0,
        q: &[0.1, 1.2, 0.45],
        qd: &[0.2, -0.1, 0.05],
        force: Vector3::new(0.1, -0.2, 0.8),
    };
    let reference = RefSample {
        pos: DVector::from_vec(vec![0.55, 0.45, 0.27]),
        vel: DVector::from_vec(vec![0.01, 0.0, -0.01]),
        acc: DVector::from_vec(vec![0.0, 0.1, 0.0]),
        orientation: None,
    };
    // The counter counts: a test that cannot see allocations would pass vacuously.
    assert!(allocations_in(|| drop(std::hint::black_box(vec![1.0f64; 4]))) >= 1);
    let mut tau = [0.0; 3];
    let mut checked = 0;
    for closed_form in [false, true] {
        for mut law in laws(closed_form) {
            let mut step = |k: usize| {
                let input = ControlInput {
                    t: k as f64 * 1e-3,
                    dt: 1e-3,
                    sensors: &sensors,
                    reference: &reference,
                    model: None,
                };
                law.compute(&input, &mut tau).unwrap();
            };
            // The first steps may initialise state (filters, the admittance frame).
            for k in 0..10 {
                step(k);
            }
            let n = allocations_in(|| (10..1010).for_each(&mut step));
            assert_eq!(
                n,
                0,
                "{} (closed form: {closed_form}): {n} allocations in 1000 steps",
                law.name()
            );
            assert!(tau.iter().all(|t| t.is_finite()));
            checked += 1;
        }
    }
    assert_eq!(checked, 12);
}

#[test]
fn a_caller_stepping_the_run_with_the_internal_model_allocates_nothing() {
    // What a user's own loop does every step: read the observation and the internal model
    // (M, c, g, J, Λ), then pass its torque: nothing allocated in armlab's code.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/scara3_compliance_equal.toml");
    let scene = Scene::load(&path, &[]).expect("scene loads");
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let mut run = RunBuilder::new(&scene)
            .plant(plant)
            .external()
            .signal_names(vec!["lambda_zz".into()])
            .build()
            .expect("run builds");
        let mut tau = vec![0.0; 3];
        let mut step = |run: &mut armlab::run::Run| {
            let z = run.observation().ee_pos.z;
            let state = run.model_state().unwrap();
            state.compute_task_inertia().unwrap();
            let lambda = state.task_inertia().unwrap()[(2, 2)];
            for (t, g) in tau.iter_mut().zip(state.gravity().iter()) {
                *t = *g;
            }
            // A soft spring on the quill towards z = 0.3 m (the joint moves along −z).
            tau[2] += 50.0 * (z - 0.3);
            run.step_with(&tau, &[lambda]).unwrap()
        };
        for _ in 0..100 {
            assert_eq!(step(&mut run), StepOutcome::Continue);
        }
        OURS.with(|n| n.set(0));
        COUNTING.with(|c| c.set(true));
        for _ in 100..1100 {
            step(&mut run);
        }
        COUNTING.with(|c| c.set(false));
        let ours = OURS.with(|n| n.get());
        assert_eq!(
            ours, 0,
            "{plant:?}: {ours} allocations in 1000 caller steps"
        );
        run.finish().expect("run finishes");
    }
}

#[test]
fn a_user_law_reading_the_internal_model_allocates_nothing() {
    #[path = "../examples/user_law/cartesian_spring.rs"]
    #[allow(dead_code)]
    mod cartesian_spring;
    let mut registry = armlab::scene::Registry::with_builtins();
    cartesian_spring::register(&mut registry).unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/scara3_compliance_equal.toml");
    let scene = Scene::load_with(
        &path,
        &["controller.kind=cartesian_spring".into()],
        &registry,
    )
    .expect("scene loads");
    let mut run = RunBuilder::new(&scene)
        .plant(PlantKind::Analytic)
        .build()
        .expect("run builds");
    for _ in 0..100 {
        assert_eq!(run.step().unwrap(), StepOutcome::Continue);
    }
    OURS.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    for _ in 100..1100 {
        run.step().unwrap();
    }
    COUNTING.with(|c| c.set(false));
    let ours = OURS.with(|n| n.get());
    assert_eq!(
        ours, 0,
        "cartesian_spring: {ours} allocations in 1000 steps"
    );
}

#[test]
fn the_actuator_stage_allocates_nothing_on_either_plant() {
    // Effort limits that saturate, armature on both plants and in the internal model, and the
    // velocity reflex armed.
    let sets = [
        "controller.kind=\"computed_torque\"",
        "robot.actuators.effort_limit=[5.0, 2.0]",
        "robot.actuators.armature=[0.1, 0.05]",
        "robot.actuators.velocity_limit=\"stop\"",
        "controller.model.armature=true",
    ];
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let (ours, _) = allocations("planar2_hold.toml", plant, &sets);
        assert_eq!(
            ours, 0,
            "planar2_hold with actuators on {plant:?}: {ours} allocations in 1000 steps"
        );
    }
}

#[test]
fn the_sensor_stage_allocates_nothing_on_either_plant() {
    // Every channel modelled (noise, bias, quantisation, a delay ring of 7 samples), the
    // velocity differentiated, at a control period of 2 steps; an interaction law that reads
    // the sensed force.
    let joints = [
        "plant.control_period=0.002",
        "sensors.seed=9",
        "sensors.q.noise_std=0.0001",
        "sensors.q.bias=0.001",
        "sensors.q.resolution=0.0001",
        "sensors.q.delay=6",
        "sensors.qd.source=\"differentiated\"",
        "sensors.force.noise_std=[0.1, 0.1, 0.2]",
        "sensors.force.resolution=0.01",
        "sensors.force.delay=1",
    ];
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let (ours, _) = allocations("scara3_impedance.toml", plant, &joints);
        assert_eq!(
            ours, 0,
            "scara3_impedance with sensors on {plant:?}: {ours} allocations in 1000 steps"
        );
    }
    let mut measured = joints.to_vec();
    measured[6] = "sensors.qd.noise_std=0.01";
    let (ours, _) = allocations("planar2_hold.toml", PlantKind::Analytic, &measured);
    assert_eq!(ours, 0, "planar2_hold with sensors: {ours} allocations");
}

#[test]
fn the_momentum_observer_allocates_nothing_on_either_plant() {
    // The observer's update and f̂ at every control instant (here every step), the law reading
    // f̂ as its force.
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let (ours, _) = allocations("ur5_observer_force.toml", plant, &[]);
        assert_eq!(
            ours, 0,
            "ur5_observer_force on {plant:?}: {ours} allocations in 1000 steps"
        );
    }
}

#[test]
fn the_energy_audit_allocates_nothing_on_either_plant() {
    // T, V, the springs, W_c and the plant's flows at every step, against a spring plate.
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let (ours, _) = allocations(
            "scara3_compliance_equal.toml",
            plant,
            &["record.energy=true"],
        );
        assert_eq!(
            ours, 0,
            "scara3_compliance_equal with the energy audit on {plant:?}: {ours} allocations"
        );
    }
}

#[test]
fn the_passivity_observer_and_controller_allocate_nothing_on_either_plant() {
    // The force loop made non-passive by a two-period sensor delay, so that the controller
    // injects damping within the counted steps; and a hold law on rapier with both on.
    let force = [
        "sensors.force.delay=2",
        "controller.passivity.enabled=true",
        "robot.q0=[0.0, 1.2, 0.5049796]",
    ];
    let (ours, _) = allocations("scara3_force_sampled.toml", PlantKind::Analytic, &force);
    assert_eq!(
        ours, 0,
        "scara3_force_sampled with the passivity controller: {ours} allocations"
    );
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let (ours, _) = allocations(
            "scara3_compliance_equal.toml",
            plant,
            &["controller.passivity.enabled=true"],
        );
        assert_eq!(
            ours, 0,
            "scara3_compliance_equal with the passivity controller on {plant:?}: {ours} allocations"
        );
    }
}

#[test]
fn aba_allocates_nothing() {
    // Every shipped robot, 1000 calls after a warm-up call, the workspace reused.
    for name in ["planar2", "scara3", "rpr3", "pendulum1", "ur5", "panda"] {
        let model = robot(name);
        let n = model.dof();
        let mut data = armlab::dynamics::Data::new(&model);
        let mut qdd = DVector::zeros(n);
        let q: Vec<f64> = (0..n).map(|i| 0.1 * i as f64).collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.3 - 0.1 * i as f64).collect();
        let tau = vec![1.0; n];
        assert!(armlab::dynamics::aba(
            &model, &mut data, &q, &qd, &tau, &mut qdd
        ));
        let allocated = allocations_in(|| {
            for _ in 0..1000 {
                let tau_k = std::hint::black_box(&tau);
                assert!(armlab::dynamics::aba(
                    &model, &mut data, &q, &qd, tau_k, &mut qdd
                ));
                std::hint::black_box(qdd[0]);
            }
        });
        assert_eq!(
            allocated, 0,
            "{name}: {allocated} allocations in 1000 ABA calls"
        );
    }
}

#[test]
fn the_dynamics_derivatives_allocate_nothing_after_their_workspace() {
    use armlab::dynamics::derivatives::{
        forward_dynamics_derivatives, rnea_derivatives, DerivativeWorkspace,
    };
    for name in ["panda", "scara3"] {
        let model = robot(name);
        let n = model.dof();
        let mut data = armlab::dynamics::Data::new(&model);
        let mut ws = DerivativeWorkspace::new(&model);
        let (q, qd, x) = (vec![0.3; n], vec![-0.4; n], vec![0.7; n]);
        let inverse = allocations_in(|| {
            for _ in 0..10 {
                rnea_derivatives(&model, &mut data, &mut ws, &q, &qd, &x);
            }
        });
        let forward = allocations_in(|| {
            for _ in 0..10 {
                assert!(forward_dynamics_derivatives(
                    &model, &mut data, &mut ws, &q, &qd, &x
                ));
            }
        });
        assert_eq!(
            (inverse, forward),
            (0, 0),
            "{name}: allocations in 10 calls of each"
        );
    }
}

#[test]
fn the_pose_task_update_and_projection_on_the_real_arms_allocate_nothing() {
    use armlab::dynamics::projection::TaskProjection;
    use armlab::dynamics::{crba, Data};
    use armlab::task::{Task, POSE_ROWS, SIGMA_MIN_LAWS};
    // What each step of a pose-task law pays on a 6- and a 7-joint arm: CRBA, the task update
    // (threshold proven by the Cholesky test, and at a singular posture the Jacobi sweeps too),
    // the projection.
    for (name, good, singular) in [
        (
            "ur5",
            vec![0.3, -1.2, 1.4, -1.6, -1.5, 0.2],
            vec![0.3, -1.2, 0.0, -1.6, -1.5, 0.2],
        ),
        (
            "panda",
            vec![0.1, -0.7, 0.2, -2.3, 0.1, 1.6, 0.7],
            vec![0.0; 7],
        ),
    ] {
        let model = robot(name);
        let n = model.dof();
        let mut task = Task::new(model.clone(), &POSE_ROWS, None, SIGMA_MIN_LAWS)
            .unwrap()
            .testing_sigma();
        let mut data = Data::new(&model);
        let mut projection = TaskProjection::new(6, n);
        let qd = vec![0.2; n];
        // First calls outside the count, as a run's first step.
        crba(&model, &mut data, &good);
        task.update(&singular, &qd);
        let ours = allocations_in(|| {
            for _ in 0..10 {
                crba(&model, &mut data, &good);
                let state = task.update(&good, &qd);
                assert!(!state.sigma_exact);
                projection
                    .update(&data.mass_matrix, &state.jacobian, 0.0)
                    .unwrap();
                let state = task.update(&singular, &qd);
                assert!(state.sigma_exact && state.sigma_min < SIGMA_MIN_LAWS);
            }
        });
        assert_eq!(ours, 0, "{name}: {ours} allocations");
    }
}
