//! The task layer against finite differences: position and pose tasks on the seed arms (with a
//! base pose), and a position task with fewer rows than joints on a redundant 4-joint arm.

use super::*;
use crate::multibody::Model;
use crate::robot::{parse_urdf, LoadOptions};
use nalgebra::{DMatrix, Isometry3, Rotation3, UnitQuaternion, Vector3};
use std::sync::Arc;

/// Step of the central differences: truncation ~h² · (third derivatives ~1) plus rounding
/// ~1e-16 / h, so 1e-6 gives errors near 1e-10; the tolerances below are 1e-8.
const H: f64 = 1e-6;

use crate::testing::robot;
const FD_TOL: f64 = 1e-8;

/// A spatial 4-joint arm (yaw, pitch, pitch, roll about the tool axis with an offset tip), so
/// the 3-row position task has one redundant joint.
const REDUNDANT_URDF: &str = r#"<?xml version="1.0"?>
<robot name="redundant4">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="l1"><inertial><origin xyz="0 0 0.1"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="l2"><inertial><origin xyz="0.2 0 0"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="l3"><inertial><origin xyz="0.15 0 0"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.3 0 0"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="l4"><inertial><origin xyz="0.05 0.05 0"/><mass value="0.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="tip" type="fixed"><parent link="l4"/><child link="ee"/><origin xyz="0.1 0.08 0"/></joint>
  <link name="ee"/>
</robot>
"#;

fn redundant() -> Arc<Model> {
    let path = std::path::Path::new("redundant4.urdf");
    Arc::new(parse_urdf(REDUNDANT_URDF, path, &LoadOptions::default()).expect("test URDF"))
}

fn base() -> Isometry3<f64> {
    Isometry3::from_parts(
        Vector3::new(0.3, -0.2, 0.1).into(),
        UnitQuaternion::from_euler_angles(0.2, -0.4, 0.7),
    )
}

fn svd_sigma_min(j: &DMatrix<f64>) -> f64 {
    j.clone().svd(false, false).singular_values.min()
}

/// J's columns, ẋ = J q̇ and J̇ q̇ against central differences of the pose along each joint and
/// of the twist along q̇; linear rows from the position, angular rows from the rotation
/// increment's rotation vector. Returns how many rows were checked.
fn check_against_finite_differences(task: &mut Task, q: &[f64], qd: &[f64]) -> usize {
    let n = q.len();
    let state = task.update(q, qd).clone();
    let shifted = |task: &mut Task, dq: &[f64], s: f64| {
        let qs: Vec<f64> = q.iter().zip(dq).map(|(a, b)| a + s * b).collect();
        let st = task.update(&qs, qd);
        (st.x_world, st.rotation, st.twist)
    };
    let fd6 = |p: (Vector3<f64>, UnitQuaternion<f64>), m: (Vector3<f64>, UnitQuaternion<f64>)| {
        let v = (p.0 - m.0) / (2.0 * H);
        let w = (p.1 * m.1.inverse()).scaled_axis() / (2.0 * H);
        nalgebra::Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
    };
    for k in 0..n {
        let mut e = vec![0.0; n];
        e[k] = 1.0;
        let (pp, rp, _) = shifted(task, &e, H);
        let (pm, rm, _) = shifted(task, &e, -H);
        let col = fd6((pp, rp), (pm, rm));
        for (i, &r) in task.rows().iter().enumerate() {
            let err = (state.jacobian[(i, k)] - col[r]).abs();
            assert!(
                err < FD_TOL,
                "row {r}, joint {k}: {} vs {}",
                state.jacobian[(i, k)],
                col[r]
            );
        }
    }
    // ẋ = J q̇, and J̇ q̇ = d/dt (J q̇) at q̈ = 0.
    let (_, _, tp) = shifted(task, qd, H);
    let (_, _, tm) = shifted(task, qd, -H);
    for (i, &r) in task.rows().iter().enumerate() {
        let xd: f64 = (0..n).map(|c| state.jacobian[(i, c)] * qd[c]).sum();
        assert!((state.xd[i] - xd).abs() < 1e-12, "row {r}");
        let bias = (tp[r] - tm[r]) / (2.0 * H);
        assert!(
            (state.jdot_qd[i] - bias).abs() < 1e-7,
            "row {r}: {} vs {bias}",
            state.jdot_qd[i]
        );
    }
    assert!((state.sigma_min - svd_sigma_min(&state.jacobian)).abs() < 1e-13);
    task.rows().len()
}

#[test]
fn pose_task_jacobian_and_bias_match_finite_differences_on_scara3_and_rpr3() {
    for (name, q, qd) in [
        ("scara3", [0.3, 1.1, 0.2], [0.4, -0.7, 0.1]),
        ("rpr3", [0.4, 0.25, 0.9], [-0.3, 0.2, 0.6]),
    ] {
        for placement in [None, Some(base())] {
            let mut task = Task::pose(robot(name), placement, 0.0).unwrap();
            assert_eq!(task.rows(), &POSE_ROWS);
            assert!(!task.is_square() && !task.is_position());
            assert_eq!(check_against_finite_differences(&mut task, &q, &qd), 6);
        }
    }
}

#[test]
fn position_task_on_a_redundant_arm_has_fewer_rows_than_joints() {
    let model = redundant();
    assert_eq!(model.dof(), 4);
    let mut task = Task::position(model.clone(), Some(base()), SIGMA_MIN_LAWS).unwrap();
    assert_eq!(task.rows(), &[0, 1, 2]);
    assert!(!task.is_square() && task.is_position());
    let (q, qd) = ([0.3, -0.6, 1.1, 0.8], [0.5, -0.2, 0.4, 1.2]);
    assert_eq!(check_against_finite_differences(&mut task, &q, &qd), 3);
    // The 3 × 4 J has full row rank here, well above the laws' threshold.
    let state = task.update_checked(&q, &qd).unwrap();
    assert_eq!(state.jacobian.shape(), (3, 4));
    let mut pose = Task::pose(model, None, 0.0).unwrap();
    assert_eq!(check_against_finite_differences(&mut pose, &q, &qd), 6);
}

#[test]
fn planar_rows_follow_the_base_rotation_and_a_tilted_plane_is_refused() {
    let planar = robot("planar2");
    let task = Task::position(planar.clone(), None, 0.0).unwrap();
    assert_eq!(task.rows(), &[0, 2]);
    // A quarter turn about z puts the x-z plane on y-z.
    let quarter = Isometry3::rotation(Vector3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
    let task = Task::position(planar.clone(), Some(quarter), 0.0).unwrap();
    assert_eq!(task.rows(), &[1, 2]);
    let tilted = Isometry3::rotation(Vector3::new(0.0, 0.0, 0.3));
    assert!(matches!(
        Task::position(planar.clone(), Some(tilted), 0.0),
        Err(TaskError::TiltedPlane { .. })
    ));
    assert!(matches!(
        Task::new(planar, &[2, 0], None, 0.0),
        Err(TaskError::InvalidRows { .. })
    ));
    // Full groups stay full under any rotation.
    let r = Rotation3::from_euler_angles(0.1, 0.2, 0.3);
    assert_eq!(world_rows(&POSE_ROWS, &r), Some(POSE_ROWS.to_vec()));
}

#[test]
fn pose_error_is_the_position_difference_and_the_rotation_vector() {
    let mut task = Task::pose(robot("rpr3"), Some(base()), 0.0).unwrap();
    let state = task.update(&[0.4, 0.25, 0.9], &[0.0; 3]).clone();
    let turn = Vector3::new(0.02, -0.05, 0.03);
    let r_d = UnitQuaternion::from_scaled_axis(turn) * state.rotation;
    let p_d = state.x_world + Vector3::new(0.01, 0.0, -0.02);
    let mut e = nalgebra::DVector::zeros(6);
    task.pose_error_into(&p_d, &r_d, &mut e);
    let want = [0.01, 0.0, -0.02, turn.x, turn.y, turn.z];
    for (i, w) in want.iter().enumerate() {
        assert!((e[i] - w).abs() < 1e-14, "{i}: {} vs {w}", e[i]);
    }
}

#[test]
fn singular_states_are_refused_at_the_callers_threshold() {
    // scara3 stretched (q2 = 0): σ_min is rounding-level.
    let mut task = Task::position(robot("scara3"), None, SIGMA_MIN_JOINT_MAP).unwrap();
    let err = task
        .update_checked(&[0.0, 0.0, 0.3], &[0.0; 3])
        .unwrap_err();
    assert!(err.sigma_min < 1e-12 && err.threshold == SIGMA_MIN_JOINT_MAP);
    // sin q2 = 0.1 → σ_min ≈ 0.02: fine for the joint map, refused by the laws' threshold.
    assert!(task.update_checked(&[0.0, 0.1, 0.3], &[0.0; 3]).is_ok());
    let mut strict = task.with_sigma_threshold(SIGMA_MIN_LAWS);
    assert!(strict.update_checked(&[0.0, 0.1, 0.3], &[0.0; 3]).is_err());
}

#[test]
fn det_jv_is_the_position_task_determinant() {
    let model = robot("scara3");
    let mut task = Task::position(model.clone(), None, 0.0).unwrap();
    let q = [0.2, 0.9, 0.1];
    let want = task.update(&q, &[0.0; 3]).jacobian.determinant();
    assert_eq!(det_jv(&model, &q), Some(want));
    assert_eq!(det_jv(&robot("pendulum1"), &[0.3]), None);
}
