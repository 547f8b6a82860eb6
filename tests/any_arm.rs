//! Issue 12: the interaction laws on real arms (urdf/ur5.urdf, 6 joints; urdf/panda.urdf, 7),
//! with 6-D pose tasks and, on the Panda, a posture task in the null space. The oracle is the
//! same linear theory as tests/interaction.rs (docs/interaction_control.md): at rest the task
//! force balances the contact, K_P x̃ = −f, whatever the arm, so z = (K_P z_d + K z_r)/(K_P + K)
//! and f = K (z_r − z). Khatib's quantities are checked on random states.

mod common;
use armlab::dynamics::projection::TaskProjection;
use armlab::dynamics::{Dynamics, GenericDynamics};
use armlab::record::Sample;
use armlab::scene::PlantKind;
use armlab::task::orientation::{from_rpy, from_wxyz, rotation_error};
use armlab::task::Task;
use common::{armlab, assert_bad_input, last, load_scene, robot, run_completed, Rng};
use nalgebra::{DMatrix, Isometry3, UnitQuaternion};

/// Contact equilibria on the analytic plant (exact model, ideal spring): the 1 %.
const ANALYTIC_TOLERANCE: f64 = 0.01;
/// Contact equilibria on rapier: the 0.5 %. rapier's contact is now as stiff as the
/// scene declares (docs/contact.md: ≤ 1.1e-7 m/N at the defaults), so what remains is the
/// engine's integration and the plate spring's, both far below this.
const RAPIER_TOLERANCE: f64 = 0.005;

fn rel(got: f64, want: f64) -> f64 {
    ((got - want) / want).abs()
}

fn tolerance(plant: PlantKind) -> f64 {
    match plant {
        PlantKind::Analytic => ANALYTIC_TOLERANCE,
        PlantKind::Rapier => RAPIER_TOLERANCE,
    }
}

/// The tool's orientation error log(R_d Rᵀ) at joint state `q`, rad.
fn orientation_error(urdf: &str, q: &[f64], r_d: &UnitQuaternion<f64>) -> f64 {
    let mut task = Task::pose(robot(urdf), Some(Isometry3::identity()), 0.0).unwrap();
    let r = task.update(q, &vec![0.0; q.len()]).rotation;
    rotation_error(r_d, &r).norm()
}

#[test]
fn panda_compliance_settles_on_seed_001_s_three_equilibria() {
    let (kp, z_d, z_r) = (100.0, 0.30, 0.35);
    for (case, k) in [("soft", 1.0), ("equal", 100.0), ("stiff", 1e4)] {
        let sc = load_scene(&format!("panda_compliance_{case}"), &[]);
        let z = (kp * z_d + k * z_r) / (kp + k);
        let f = k * (z_r - z);
        for plant in [PlantKind::Analytic, PlantKind::Rapier] {
            let out = run_completed(&sc, plant);
            let s = last(&out.trace);
            let (ez, ef) = (rel(s.ee.z, z), rel(s.force.z, f));
            println!(
                "panda {case} on {plant:?}: z = {:.6} (theory {z:.6}, {ez:.2e}), f = {:.5} (theory {f:.5}, {ef:.2e})",
                s.ee.z, s.force.z
            );
            assert!(
                ez < tolerance(plant) && ef < tolerance(plant),
                "{case} {plant:?}"
            );
            // The tool is held pointing down: the pose task's angular rows at rest.
            let e = orientation_error("panda", &s.q, &from_wxyz([0.0, 1.0, 0.0, 0.0]).unwrap());
            assert!(e < 1e-3, "{case} {plant:?}: orientation error {e:e} rad");
        }
    }
}

#[test]
fn ur5_holds_its_tool_pose_while_pressing_with_5_n() {
    let r_d = from_rpy([std::f64::consts::PI, 0.0, std::f64::consts::FRAC_PI_2]).unwrap();
    // Impedance: z = (100 · 0.15 + 100 · 0.25)/200 = 0.2 m, f = 5 N. Force PI: f = f_d = 5 N,
    // z = z_r − f_d/K = 0.2 m.
    for name in ["ur5_impedance", "ur5_force_pi"] {
        let sc = load_scene(name, &[]);
        for plant in [PlantKind::Analytic, PlantKind::Rapier] {
            let out = run_completed(&sc, plant);
            let s = last(&out.trace);
            let (ez, ef) = (rel(s.ee.z, 0.2), rel(s.force.z, 5.0));
            let e = orientation_error("ur5", &s.q, &r_d);
            println!(
                "{name} on {plant:?}: z = {:.6} ({ez:.2e}), f = {:.5} ({ef:.2e}), orientation error {e:.2e} rad",
                s.ee.z, s.force.z
            );
            assert!(
                ez < tolerance(plant) && ef < tolerance(plant),
                "{name} {plant:?}"
            );
            // The bound while pressing with 5 N.
            assert!(e <= 1e-3, "{name} {plant:?}: orientation error {e:e} rad");
        }
    }
}

#[test]
fn panda_posture_moves_in_the_null_space_without_moving_the_tool() {
    let sc = load_scene("panda_nullspace", &[]);
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let out = run_completed(&sc, plant);
        let first = &out.trace.samples[0];
        let tool_motion = out
            .trace
            .samples
            .iter()
            .map(|s| (s.ee - first.ee).norm())
            .fold(0.0f64, f64::max);
        let s = last(&out.trace);
        let dq =
            s.q.iter()
                .zip(&first.q)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
        println!(
            "panda_nullspace on {plant:?}: tool moved {tool_motion:.2e} m, |Δq| = {dq:.3} rad"
        );
        // The bounds: the tool ≤ 1e-4 m while the posture moves ≥ 0.2 rad.
        assert!(
            tool_motion <= 1e-4,
            "{plant:?}: tool moved {tool_motion:e} m"
        );
        assert!(dq >= 0.2, "{plant:?}: posture moved only {dq} rad");
    }
}

#[test]
fn panda_cube_press_reaches_5_n_holding_the_tool() {
    let sc = load_scene("panda_cube_press", &[]);
    let out = run_completed(&sc, PlantKind::Rapier);
    // The force over the last second, against f_d = 5 N: a rigid cube on a table, armlab's stiff
    // default contact (below 1e-3 N of swing measured; ±0.27 N on the 30 Hz contact the scene
    // once needed); its mean within the rapier budget and its swings within 10 %.
    let window: Vec<&Sample> = out.trace.samples.iter().filter(|s| s.t >= 3.0).collect();
    let mean = window.iter().map(|s| s.force.z).sum::<f64>() / window.len() as f64;
    let swing = window
        .iter()
        .map(|s| (s.force.z - 5.0).abs())
        .fold(0.0f64, f64::max);
    println!("panda_cube_press: mean f_z = {mean:.4} N, largest |f_z - 5| = {swing:.3} N");
    assert!(rel(mean, 5.0) < RAPIER_TOLERANCE, "mean force {mean}");
    assert!(swing < 0.5, "force swings by {swing} N");
    let e = orientation_error(
        "panda",
        &last(&out.trace).q,
        &from_wxyz([0.0, 1.0, 0.0, 0.0]).unwrap(),
    );
    // The cube's friction holds whatever twist the impact left (2.9e-3 rad measured): a sanity
    // bound, not the 1e-3 (which the frictionless plates above meet).
    println!("panda_cube_press: orientation error {e:.2e} rad");
    assert!(e < 0.05, "orientation error {e:e} rad");
}

/// Random states of `urdf` inside its limits with cond(J) ≤ 100 for the task `rows`.
fn well_conditioned_states(
    urdf: &str,
    rows: &[usize],
    count: usize,
) -> Vec<(Vec<f64>, DMatrix<f64>)> {
    let model = robot(urdf);
    let mut task = Task::new(model.clone(), rows, None, 0.0).unwrap();
    let mut rng = Rng::new(12);
    let mut out = Vec::new();
    while out.len() < count {
        let q: Vec<f64> = model
            .joints
            .iter()
            .map(|j| {
                let (lo, hi) = if j.lower.is_finite() {
                    (j.lower, j.upper)
                } else {
                    (-3.0, 3.0)
                };
                rng.uniform(lo.max(-3.0), hi.min(3.0))
            })
            .collect();
        let j = task.update(&q, &vec![0.0; q.len()]).jacobian.clone();
        let sv = j.clone().svd(false, false).singular_values;
        if sv.max() / sv.min() <= 100.0 {
            out.push((q, j));
        }
    }
    out
}

#[test]
fn khatib_identities_hold_on_random_states() {
    for (urdf, rows) in [
        ("ur5", vec![0, 1, 2]),
        ("ur5", vec![0, 1, 2, 3, 4, 5]),
        ("panda", vec![0, 1, 2]),
        ("panda", vec![0, 1, 2, 3, 4, 5]),
    ] {
        let model = robot(urdf);
        let n = model.dof();
        let mut dynamics = GenericDynamics::new(model.clone());
        let mut p = TaskProjection::new(rows.len(), n);
        let mut mass = DMatrix::zeros(n, n);
        let mut worst = 0.0f64;
        for (q, j) in well_conditioned_states(urdf, &rows, 50) {
            dynamics.mass_matrix(&q, &mut mass);
            p.update(&mass, &j, 0.0).unwrap();
            let minv = mass.clone().try_inverse().unwrap();
            let eye = DMatrix::<f64>::identity(rows.len(), rows.len());
            let e1 = (&j * &p.jbar - eye).amax();
            let e2 = (&p.null * &p.null - &p.null).amax();
            // J M⁻¹ N relative to ‖J M⁻¹‖: the UR5's light wrist puts entries of ~1e4 in M⁻¹.
            let j_minv = &j * &minv;
            let e3 = (&j_minv * &p.null).amax() / j_minv.amax();
            worst = worst.max(e1).max(e2).max(e3);
            // The 1e-10: with cond(J) ≤ 100 rounding leaves ~1e-12 (worst printed below).
            assert!(
                e1 < 1e-10 && e2 < 1e-10 && e3 < 1e-10,
                "{urdf} {rows:?} q = {q:?}: {e1:e} {e2:e} {e3:e}"
            );
        }
        println!("{urdf} rows {rows:?}: worst identity residual {worst:.2e}");
    }
}

#[test]
fn a_pose_task_on_a_3_dof_arm_is_refused_and_bad_task_keys_exit_2() {
    let soft = "scenes/scara3_compliance_soft.toml";
    assert_bad_input(
        &armlab(&[
            "run",
            soft,
            "--set",
            "controller.task=\"pose\"",
            "--set",
            "controller.kp=100",
            "--set",
            "controller.kd=10",
        ]),
        "controller.task: robot 'scara3': the ee pose task has 6 rows but the robot has 3 joints",
    );
    assert_bad_input(
        &armlab(&["run", soft, "--set", "controller.task=\"twist\""]),
        "controller.task",
    );
    assert_bad_input(
        &armlab(&[
            "run",
            "scenes/panda_compliance_soft.toml",
            "--set",
            "controller.orientation=[1.0,1.0,0.0,0.0]",
        ]),
        "controller.orientation: expected a unit quaternion",
    );
    assert_bad_input(
        &armlab(&[
            "run",
            "scenes/panda_compliance_soft.toml",
            "--set",
            "controller.kp=[100,100,100]",
        ]),
        "controller.kp: expected 6 values",
    );
    assert_bad_input(
        &armlab(&[
            "run",
            "scenes/panda_nullspace.toml",
            "--set",
            "controller.nullspace.q_posture=[0,0]",
        ]),
        "controller.nullspace.q_posture: expected 7 values",
    );
}

fn json_matrix(v: &serde_json::Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).unwrap();
    DMatrix::from_fn(rows.len(), rows[0].len(), |r, c| rows[r][c])
}

#[test]
fn model_task_prints_the_operational_space_model() {
    // Seed 001 assignment 5 on scara3 at assignment 4's state, and the Panda's pose task.
    for (urdf, q, qd, task) in [
        (
            "scara3",
            "1.5707963267948966,1.5707963267948966,-0.05",
            "0.1,0.1,0.1",
            "position",
        ),
        (
            "panda",
            "0.1,-0.7,0.2,-2.3,0.1,1.6,0.7",
            "0.1,-0.2,0.3,0.1,-0.1,0.2,0.1",
            "pose",
        ),
    ] {
        let path = format!("urdf/{urdf}.urdf");
        let o = armlab(&[
            "model", &path, "--q", q, "--qd", qd, "--task", task, "--json",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", common::stderr(&o));
        let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let os = &doc["operational_space"];
        let lambda = json_matrix(&os["lambda"]);
        let mass = json_matrix(&doc["M"]);
        let jac = json_matrix(&doc["jacobian"]);
        let rows: Vec<usize> = serde_json::from_value(os["rows"].clone()).unwrap();
        let j = DMatrix::from_fn(rows.len(), jac.ncols(), |r, c| jac[(rows[r], c)]);
        // Λ from the printed M and J by an independent route (a general inverse).
        let want = (&j * mass.clone().try_inverse().unwrap() * j.transpose())
            .try_inverse()
            .unwrap();
        let err = (&lambda - &want).amax() / want.amax();
        println!(
            "{urdf} {task}: Λ relative deviation {err:.2e}; p = {}",
            os["p"]
        );
        // Printed to 17 digits and inverted twice: 1e-9 relative.
        assert!(err < 1e-9, "{urdf}: {err:e}");
        // p = Λ J M⁻¹ g.
        let g: Vec<f64> = serde_json::from_value(doc["g"].clone()).unwrap();
        let p: Vec<f64> = serde_json::from_value(os["p"].clone()).unwrap();
        let want_p =
            &want * &j * mass.clone().try_inverse().unwrap() * nalgebra::DVector::from_vec(g);
        let err_p = (nalgebra::DVector::from_vec(p) - &want_p).amax() / want_p.amax().max(1.0);
        assert!(err_p < 1e-9, "{urdf}: p {err_p:e}");
    }
}

#[test]
fn ik_pose_targets_round_trip_through_forward_kinematics() {
    for (urdf, x, orientation) in [
        ("panda", [0.4, 0.1, 0.4], ["--quat", "0,1,0,0"]),
        (
            "ur5",
            [-0.4869, -0.1091, 0.2],
            ["--rpy", "3.141592653589793,0,1.5707963267948966"],
        ),
    ] {
        let path = format!("urdf/{urdf}.urdf");
        let xs = format!("{},{},{}", x[0], x[1], x[2]);
        let o = armlab(&[
            "ik",
            &path,
            "--x",
            &xs,
            orientation[0],
            orientation[1],
            "--json",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", common::stderr(&o));
        let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let q: Vec<f64> = serde_json::from_value(doc["solutions"][0].clone()).unwrap();
        let wxyz: Vec<f64> = serde_json::from_value(doc["orientation_wxyz"].clone()).unwrap();
        let r_d = from_wxyz([wxyz[0], wxyz[1], wxyz[2], wxyz[3]]).unwrap();
        let mut task = Task::pose(robot(urdf), None, 0.0).unwrap();
        let s = task.update(&q, &vec![0.0; q.len()]);
        let ep = (s.x_world - nalgebra::Vector3::from(x)).norm();
        let er = rotation_error(&r_d, &s.rotation).norm();
        // The solver stops at 1e-10 on the 6-D error; JSON keeps 17 digits.
        assert!(ep < 1e-9 && er < 1e-9, "{urdf}: {ep:e} m, {er:e} rad");
    }
    assert_bad_input(
        &armlab(&[
            "ik",
            "urdf/scara3.urdf",
            "--x",
            "0.5,0.1,0.4",
            "--rpy",
            "0,0,0",
        ]),
        "a full pose (6 constraints) needs at least 6",
    );
    assert_bad_input(
        &armlab(&[
            "ik",
            "urdf/panda.urdf",
            "--x",
            "0.4,0.1,0.4",
            "--quat",
            "1,1,0,0",
        ]),
        "--quat 1,1,0,0: expected a unit quaternion",
    );
}

#[test]
fn the_damp_policy_acts_through_a_singular_start_that_stop_refuses() {
    // The UR5 with wrist 2 at 0: wrist joints 4 and 6 aligned, σ_min(J) of the pose task ~1e-17.
    let singular =
        "robot.q0=[0.0,-1.5707963267948966,1.5707963267948966,-1.5707963267948966,0.0,0.0]";
    assert_bad_input(
        &armlab(&[
            "run",
            "scenes/ur5_impedance.toml",
            "--plant",
            "analytic",
            "--set",
            singular,
        ]),
        "robot.q0: the start is singular for the \"impedance\" law: the ee pose Jacobian",
    );
    // Without the UR5's effort limits: from this start the damped law asks about 440 N m of the
    // shoulder at t = 0 (its limit is 150), which a real UR5 would refuse; this is about the law.
    let sc = load_scene(
        "ur5_impedance",
        &[
            singular.to_string(),
            "controller.singularity.policy=\"damp\"".to_string(),
            "robot.actuators.effort_limit=\"none\"".to_string(),
        ],
    );
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let out = run_completed(&sc, plant);
        let s = last(&out.trace);
        // The damped law turns the wrist out of the singularity towards R_d and then meets the
        // same equilibrium as from the regular start (the damping is 0 above the threshold).
        let ef = rel(s.force.z, 5.0);
        println!(
            "ur5_impedance from a singular start, damp, on {plant:?}: f = {:.5} N ({ef:.2e})",
            s.force.z
        );
        assert!(ef < tolerance(plant), "{plant:?}: {}", s.force.z);
    }
}
