//! DH tables against the URDF forward kinematics, Jacobians (geometric, analytical, J̇ q̇) against
//! finite differences, ZYZ angles, and the singular conditions of every robot.

mod common;
use armlab::analytic::Family;
use common::{load_model as load, random_q, Rng};

use armlab::analytic::{self, det_jv_closed_form, singularities};
use armlab::dynamics::Data;
use armlab::kinematics::analytical::{
    analytical_jacobian, ee_analytical_jacobian, AnalyticalError, ZyzAngles, ZyzSingularity,
};
use armlab::kinematics::singularity::{is_near_singular, manipulability, sigma_min};
use armlab::kinematics::{
    ee_position, forward_kinematics, frame_jacobian, frame_jacobian_dot_times_qd, frame_pose,
};
use armlab::task::{det_jv, position_task_rows};
use nalgebra::{DMatrix, Rotation3, UnitQuaternion, Vector3};
use std::f64::consts::PI;

/// The closed-form families' names.
fn robots() -> impl Iterator<Item = &'static str> {
    Family::ALL.into_iter().map(Family::name)
}

/// The families with closed-form kinematics (a DH table, IK branches).
fn with_kinematics() -> impl Iterator<Item = &'static str> {
    Family::ALL
        .into_iter()
        .filter(|f| f.kinematics().is_some())
        .map(Family::name)
}

#[test]
fn dh_tables_reproduce_the_urdf_forward_kinematics() {
    // Both sides multiply at most six rigid transforms with O(1 m) entries: rounding stays
    // ~1e-15 m, so 1e-12 m leaves a margin of ~1000 and still catches any wrong sign or offset.
    for name in with_kinematics() {
        let model = load(name);
        let table = analytic::dh_table(&model).expect("seed table");
        assert_eq!(table.dof(), model.dof(), "{name}");
        let mut data = Data::new(&model);
        let mut rng = Rng::new(7);
        let mut worst: f64 = 0.0;
        for _ in 0..1000 {
            let q = random_q(&model, &mut rng);
            let urdf = ee_position(&model, &mut data, &q);
            let dh = table.tool_position(&q).unwrap();
            worst = worst.max((urdf - dh).norm());
        }
        println!("{name}: max |DH - URDF| = {worst:.3e} m");
        assert!(worst <= 1e-12, "{name}: DH FK differs by {worst:e} m");
    }
}

#[test]
fn dh_tool_positions_match_the_task_formulas() {
    let q: [f64; 3] = [0.3, -0.7, 0.25];
    let (c1, s1, c12, s12) = (
        q[0].cos(),
        q[0].sin(),
        (q[0] + q[1]).cos(),
        (q[0] + q[1]).sin(),
    );
    // scara3: (0.5 c1 + 0.4 c12, 0.5 s1 + 0.4 s12, 0.75 − q3).
    let p = analytic::scara3::dh_table().tool_position(&q).unwrap();
    let expect = Vector3::new(0.5 * c1 + 0.4 * c12, 0.5 * s1 + 0.4 * s12, 0.75 - q[2]);
    assert!((p - expect).norm() < 1e-15);
    // planar2: (c1 + c12, 0, s1 + s12).
    let p = analytic::planar2::dh_table()
        .tool_position(&q[..2])
        .unwrap();
    assert!((p - Vector3::new(c1 + c12, 0.0, s1 + s12)).norm() < 1e-15);
    // rpr3: (s1 ρ, −c1 ρ, 1 + 0.2 c3) with ρ = 0.3 + d2 − 0.2 s3.
    let (t1, d2, t3): (f64, f64, f64) = (0.4, 0.2, -1.1);
    let rho: f64 = 0.3 + d2 - 0.2 * t3.sin();
    let p = analytic::rpr3::dh_table()
        .tool_position(&[t1, d2, t3])
        .unwrap();
    let expect = Vector3::new(t1.sin() * rho, -t1.cos() * rho, 1.0 + 0.2 * t3.cos());
    assert!((p - expect).norm() < 1e-15);
    // A wrong number of joint values is an error, not a panic.
    assert!(analytic::rpr3::dh_table()
        .tool_position(&[0.0, 0.0])
        .is_err());
}

/// Central differences with step h: truncation O(h² |x'''|) ~ 1e-12 and rounding
/// O(ε |x| / h) ~ 2e-16 · 2 m / 1e-6 ≈ 4e-10, so agreement to 1e-7 is a safe and sharp check.
const H: f64 = 1e-6;
const FD_TOL: f64 = 1e-7;

#[test]
fn geometric_jacobian_matches_finite_differences_of_position_and_rotation() {
    for name in robots() {
        let model = load(name);
        let n = model.dof();
        let mut data = Data::new(&model);
        let mut rng = Rng::new(11);
        let (mut worst_lin, mut worst_ang): (f64, f64) = (0.0, 0.0);
        for _ in 0..200 {
            let q = random_q(&model, &mut rng);
            let j = frame_jacobian(&model, &mut data, &q, model.ee_frame);
            for k in 0..n {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[k] += H;
                qm[k] -= H;
                forward_kinematics(&model, &mut data, &qp);
                let tp = frame_pose(&model, &data, model.ee_frame);
                forward_kinematics(&model, &mut data, &qm);
                let tm = frame_pose(&model, &data, model.ee_frame);
                let v = (tp.translation.vector - tm.translation.vector) / (2.0 * H);
                // Log map of the world-frame increment R₊ R₋ᵀ ≈ exp(2h [ω]×).
                let w = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * H);
                for r in 0..3 {
                    worst_lin = worst_lin.max((j[(r, k)] - v[r]).abs());
                    worst_ang = worst_ang.max((j[(r + 3, k)] - w[r]).abs());
                }
            }
        }
        println!("{name}: J vs FD: linear {worst_lin:.2e}, angular {worst_ang:.2e}");
        assert!(worst_lin < FD_TOL && worst_ang < FD_TOL, "{name}");
    }
}

#[test]
fn jdot_qd_matches_finite_differences_of_j_qd_along_qd() {
    for name in robots() {
        let model = load(name);
        let n = model.dof();
        let mut data = Data::new(&model);
        let mut rng = Rng::new(13);
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let q = random_q(&model, &mut rng);
            let qd = rng.vec(n, -2.0, 2.0);
            let qdv = DMatrix::from_column_slice(n, 1, &qd);
            let step = |s: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(a, b)| a + s * b).collect() };
            let jp = frame_jacobian(&model, &mut data, &step(H), model.ee_frame) * &qdv;
            let jm = frame_jacobian(&model, &mut data, &step(-H), model.ee_frame) * &qdv;
            let fd = (jp - jm) / (2.0 * H);
            let a = frame_jacobian_dot_times_qd(&model, &mut data, &q, &qd, model.ee_frame);
            for r in 0..6 {
                worst = worst.max((a[r] - fd[r]).abs());
            }
        }
        // |q̇| ≤ 2 rad/s makes J̇ q̇ up to ~10 m/s²: rounding ~ε·10/h ≈ 2e-9, truncation ~1e-11.
        println!("{name}: J̇q̇ vs FD: {worst:.2e}");
        assert!(worst < 1e-6, "{name}: {worst:e}");
    }
}

#[test]
fn zyz_angles_round_trip_including_the_singular_cases() {
    let mut rng = Rng::new(17);
    for _ in 0..1000 {
        let a = ZyzAngles {
            phi: rng.uniform(-PI, PI),
            theta: rng.uniform(0.0, PI),
            psi: rng.uniform(-PI, PI),
        };
        let r = a.to_rotation();
        let (b, singular) = ZyzAngles::from_rotation(&r);
        // Rebuilding the rotation is exact to rounding (~1e-15) in every case.
        assert!((b.to_rotation().matrix() - r.matrix()).amax() < 1e-12);
        if singular.is_none() {
            assert!((a.phi - b.phi).abs() < 1e-9 && (a.theta - b.theta).abs() < 1e-9);
        }
    }
    // ϑ = 0: R = Rz(φ + ψ).
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.7);
    let (a, s) = ZyzAngles::from_rotation(&r);
    assert_eq!(s, Some(ZyzSingularity::ThetaZero));
    assert!((a.phi + a.psi - 0.7).abs() < 1e-15 && a.theta == 0.0);
    // ϑ = π: only ψ − φ is defined.
    let r = ZyzAngles {
        phi: 0.4,
        theta: PI,
        psi: -0.9,
    }
    .to_rotation();
    let (a, s) = ZyzAngles::from_rotation(&r);
    assert_eq!(s, Some(ZyzSingularity::ThetaPi));
    assert!((a.to_rotation().matrix() - r.matrix()).amax() < 1e-15);
    assert!(((a.psi - a.phi) - (-0.9 - 0.4)).abs() < 1e-12);
    // T(φ) cannot be inverted there.
    assert!(matches!(
        a.rate_matrix_inverse(),
        Err(AnalyticalError::EulerSingular { .. })
    ));
}

#[test]
fn zyz_rate_matrix_maps_angle_rates_to_angular_velocity() {
    let mut rng = Rng::new(19);
    for _ in 0..200 {
        let a = ZyzAngles {
            phi: rng.uniform(-PI, PI),
            theta: rng.uniform(0.2, PI - 0.2),
            psi: rng.uniform(-PI, PI),
        };
        let rate = Vector3::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        );
        let at = |s: f64| ZyzAngles {
            phi: a.phi + s * rate.x,
            theta: a.theta + s * rate.y,
            psi: a.psi + s * rate.z,
        };
        // Through a quaternion: Rotation3's own log takes acos of the trace, which loses half
        // the digits at angles ~1e-6.
        let inc = UnitQuaternion::from_rotation_matrix(
            &(at(H).to_rotation() * at(-H).to_rotation().inverse()),
        );
        let w_fd = inc.scaled_axis() / (2.0 * H);
        let w = a.rate_matrix() * rate;
        assert!((w - w_fd).amax() < FD_TOL, "{w:?} {w_fd:?} {a:?}");
        let back = a.rate_matrix_inverse().unwrap() * w;
        // T⁻¹ T = I to rounding amplified by 1/sin ϑ ≤ 5.
        assert!((back - rate).amax() < 1e-12);
    }
}

#[test]
fn analytical_jacobian_matches_finite_differences_of_the_euler_angles() {
    // rpr3's tool frame takes general orientations; ϑ stays away from 0 and π here.
    let model = load("rpr3");
    let mut data = Data::new(&model);
    let mut rng = Rng::new(23);
    let mut tested = 0;
    let mut worst: f64 = 0.0;
    for _ in 0..400 {
        let q = random_q(&model, &mut rng);
        let Ok((angles, ja)) = ee_analytical_jacobian(&model, &mut data, &q) else {
            continue;
        };
        if angles.theta.sin() < 0.2 || angles.phi.abs() > 3.0 || angles.psi.abs() > 3.0 {
            continue; // near the Euler singularity or the ±π wrap of φ, ψ
        }
        for k in 0..3 {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[k] += H;
            qm[k] -= H;
            let ang = |q: &[f64], data: &mut Data| {
                forward_kinematics(&model, data, q);
                let r = frame_pose(&model, data, model.ee_frame)
                    .rotation
                    .to_rotation_matrix();
                ZyzAngles::from_rotation(&r).0
            };
            let (ap, am) = (ang(&qp, &mut data), ang(&qm, &mut data));
            let fd = [
                (ap.phi - am.phi) / (2.0 * H),
                (ap.theta - am.theta) / (2.0 * H),
                (ap.psi - am.psi) / (2.0 * H),
            ];
            for r in 0..3 {
                worst = worst.max((ja[(r + 3, k)] - fd[r]).abs());
            }
        }
        tested += 1;
    }
    println!("rpr3: J_A angular rows vs FD of ZYZ angles over {tested} states: {worst:.2e}");
    assert!(tested > 100);
    // 1/sin ϑ ≤ 5 amplifies the rotation's FD error: 5 × 1e-7.
    assert!(worst < 5e-7);
}

#[test]
fn analytical_jacobian_refuses_the_euler_singularity_of_the_scara_tool() {
    // The scara3 tool axis is always vertical: ϑ = 0 or π for every q, so ZYZ rates are undefined.
    let model = load("scara3");
    let mut data = Data::new(&model);
    let r = ee_analytical_jacobian(&model, &mut data, &[0.3, 0.5, 0.1]);
    assert!(
        matches!(r, Err(AnalyticalError::EulerSingular { .. })),
        "{r:?}"
    );
    // A wrongly shaped Jacobian is an error, not a panic.
    let bad = DMatrix::zeros(3, 3);
    let a = ZyzAngles {
        phi: 0.0,
        theta: 1.0,
        psi: 0.0,
    };
    assert!(matches!(
        analytical_jacobian(&bad, &a),
        Err(AnalyticalError::BadShape { .. })
    ));
}

#[test]
fn task_rows_are_xz_for_the_planar_arm_and_xyz_for_the_others() {
    assert_eq!(position_task_rows(&load("planar2")), vec![0, 2]);
    assert_eq!(position_task_rows(&load("scara3")), vec![0, 1, 2]);
    assert_eq!(position_task_rows(&load("rpr3")), vec![0, 1, 2]);
    assert_eq!(position_task_rows(&load("pendulum1")), vec![0, 2]);
}

#[test]
fn det_jv_closed_form_equals_the_numerical_determinant() {
    // Products of O(1) Jacobian entries: rounding ~1e-16; 1e-13 is strict yet safe.
    for name in with_kinematics() {
        let model = std::sync::Arc::new(load(name));
        let mut rng = Rng::new(29);
        let mut worst: f64 = 0.0;
        for _ in 0..1000 {
            let q = random_q(&model, &mut rng);
            let numeric = det_jv(&model, &q).unwrap();
            let closed = det_jv_closed_form(&model, &q).unwrap();
            worst = worst.max((numeric - closed).abs());
        }
        println!("{name}: |det J_v numeric - closed form| <= {worst:.2e}");
        assert!(worst < 1e-13, "{name}");
    }
}

#[test]
fn det_jv_vanishes_on_every_singular_condition_and_not_off_them() {
    for name in with_kinematics() {
        let model = std::sync::Arc::new(load(name));
        let conditions = singularities(&model).unwrap();
        let mut rng = Rng::new(31);
        for _ in 0..300 {
            let q = random_q(&model, &mut rng);
            for c in &conditions {
                let on = c.project(&q);
                assert!(c.residual(&on).abs() < 1e-12, "{name}: {}", c.equation);
                let det = det_jv(&model, &on).unwrap();
                // On the set det J_v is a rounding residue (entries O(1)).
                assert!(
                    det.abs() < 1e-12,
                    "{name}: {} at {on:?}: det {det:e}",
                    c.equation
                );
            }
            // Off every condition det J_v is the product of the residuals (times lengths), so
            // it vanishes only where one of them does.
            let min_residual = conditions
                .iter()
                .map(|c| c.residual(&q).abs())
                .fold(f64::INFINITY, f64::min);
            if min_residual > 1e-3 {
                assert!(det_jv(&model, &q).unwrap().abs() > 1e-6, "{name}: {q:?}");
            }
        }
    }
}

#[test]
fn rpr3_tip_on_the_base_axis_is_singular_the_case_seed_002_missed() {
    let model = std::sync::Arc::new(load("rpr3"));
    let conditions = singularities(&model).unwrap();
    assert_eq!(conditions.len(), 2);
    let axis = conditions
        .iter()
        .find(|c| c.equation.contains("d2"))
        .expect("the l2 + d2 - l3 sin(theta3) = 0 case is listed");
    // θ3 = π/2 with d2 = l3 − l2 = −0.1 m puts the tip exactly on the θ1 axis (ρ = 0). The
    // seed's only condition, c3 = 0 in its angle (θ3_seed = θ3 + 90°, i.e. our sin θ3 = 0), is
    // not met there (sin θ3 = 1), yet det J_v = 0.
    let q = [0.8, 0.2 - 0.3, PI / 2.0];
    assert!(axis.residual(&q).abs() < 1e-15);
    let det = det_jv(&model, &q).unwrap();
    assert!(det.abs() < 1e-15, "det {det:e}");
    let mut data = Data::new(&model);
    let tip = ee_position(&model, &mut data, &q);
    assert!(tip.x.hypot(tip.y) < 1e-15, "tip on the axis: {tip:?}");
    // The other condition (sin θ3 = 0) is clearly not what makes this configuration singular.
    let other = conditions
        .iter()
        .find(|c| !c.equation.contains("d2"))
        .unwrap();
    assert!((other.residual(&q).abs() - 1.0).abs() < 1e-15);
    // With armlab's limits d2 ∈ [0, 0.6] m the tip cannot reach the axis (ρ ≥ l2 − l3 = 0.1 m):
    // the condition exists but lies outside the workspace, as `within_limits` says.
    assert!(!axis.within_limits);
    assert!(other.within_limits);
}

#[test]
fn manipulability_and_near_singularity() {
    let model = load("planar2");
    let mut data = Data::new(&model);
    let rows = [0usize, 2];
    let jv = |q: &[f64], data: &mut Data| {
        let j = frame_jacobian(&model, data, q, model.ee_frame);
        DMatrix::from_fn(2, 2, |r, c| j[(rows[r], c)])
    };
    // For a square J manipulability = |det J| = L1 L2 |sin q2|.
    let j = jv(&[0.3, 0.9], &mut data);
    assert!((manipulability(&j) - 0.9f64.sin()).abs() < 1e-14);
    assert!(!is_near_singular(&j, 1e-3));
    let j = jv(&[0.3, 0.0], &mut data);
    assert!(manipulability(&j) < 1e-15 && sigma_min(&j) < 1e-15);
    assert!(is_near_singular(&j, 1e-3));
    // Wide matrices: sqrt(det(J Jᵀ)).
    let w = DMatrix::<f64>::from_row_slice(2, 3, &[1.0, 0.0, 1.0, 0.0, 2.0, 0.0]);
    let expect: f64 = (&w * w.transpose()).determinant().sqrt();
    assert!((manipulability(&w) - expect).abs() < 1e-14);
}
