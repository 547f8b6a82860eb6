//! Closed-form IK (every branch, round trip through FK, limits, unreachable targets with reasons)
//! and damped-least-squares IK on every robot.

mod common;
use common::{family_names, kinematic_families, load_model as load, random_q, Rng};

use armlab::analytic::closed_form_ik;
use armlab::dynamics::Data;
use armlab::kinematics::ee_position;
use armlab::kinematics::ik::{dls_ik, DlsOptions, IkError};
use armlab::multibody::{JointKind, Model};
use nalgebra::Vector3;
use std::f64::consts::PI;

/// The closed forms are exact: FK of a solution reproduces the target to rounding (~1e-15 m).
const ROUND_TRIP: f64 = 1e-10;

fn same_config(model: &Model, a: &[f64], b: &[f64], tol: f64) -> bool {
    model.joints.iter().zip(a.iter().zip(b)).all(|(j, (x, y))| {
        let d = x - y;
        match j.kind {
            JointKind::Revolute => d.sin().abs() < tol && d.cos() > 0.0,
            JointKind::Prismatic => d.abs() < tol,
        }
    })
}

fn unreachable_reason(r: Result<Vec<Vec<f64>>, IkError>) -> String {
    match r {
        Err(IkError::Unreachable { reason }) => reason,
        other => panic!("expected Unreachable, got {other:?}"),
    }
}

#[test]
fn closed_form_solutions_round_trip_and_contain_the_generating_configuration() {
    for name in kinematic_families() {
        let model = load(name);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(41);
        let mut worst: f64 = 0.0;
        let mut counts = [0usize; 5];
        for _ in 0..1000 {
            let q = random_q(&model, &mut rng);
            let target = ee_position(&model, &mut data, &q);
            let solutions = closed_form_ik(&model, &target).unwrap();
            counts[solutions.len().min(4)] += 1;
            for s in &solutions {
                worst = worst.max((ee_position(&model, &mut data, s) - target).norm());
                for (v, j) in s.iter().zip(&model.joints) {
                    assert!(
                        *v >= j.lower && *v <= j.upper,
                        "{name}: {s:?} outside limits"
                    );
                }
            }
            // The configuration the target came from is one of the branches (angles mod 2π);
            // 1e-7 allows for the conditioning of acos near the reach boundary.
            assert!(
                solutions.iter().any(|s| same_config(&model, s, &q, 1e-7)),
                "{name}: {q:?} not among {solutions:?}"
            );
        }
        println!("{name}: max round-trip error {worst:.2e} m, solution counts {counts:?}");
        assert!(worst < ROUND_TRIP, "{name}: {worst:e}");
    }
}

#[test]
fn planar2_elbow_down_and_up_in_seed_000_form() {
    let model = load("planar2");
    // (1, 0, 1): c2 = 0, the two branches are (0, π/2) (elbow down) and (π/2, −π/2) (elbow up).
    let s = closed_form_ik(&model, &Vector3::new(1.0, 0.0, 1.0)).unwrap();
    assert_eq!(s.len(), 2);
    assert!((s[0][0] - 0.0).abs() < 1e-15 && (s[0][1] - PI / 2.0).abs() < 1e-15);
    assert!((s[1][0] - PI / 2.0).abs() < 1e-15 && (s[1][1] + PI / 2.0).abs() < 1e-15);
    // Fully stretched: both branches coincide and are reported once.
    let s = closed_form_ik(&model, &Vector3::new(0.0, 0.0, 2.0)).unwrap();
    assert_eq!(s.len(), 1, "{s:?}");
    assert!((s[0][0] - PI / 2.0).abs() < 1e-12 && s[0][1].abs() < 1e-7);
}

#[test]
fn scara3_both_elbows_and_the_quill() {
    let model = load("scara3");
    let mut data = Data::new(&model);
    let target = Vector3::new(0.6, 0.2, 0.4);
    let s = closed_form_ik(&model, &target).unwrap();
    assert_eq!(s.len(), 2);
    assert!(s[0][1] > 0.0 && s[1][1] < 0.0, "elbow down then up: {s:?}");
    for q in &s {
        // The quill alone sets the height: q3 = 0.75 − z.
        assert!((q[2] - 0.35).abs() < 1e-15);
        assert!((ee_position(&model, &mut data, q) - target).norm() < ROUND_TRIP);
    }
}

#[test]
fn rpr3_branches_follow_from_the_dh_forward_kinematics() {
    let model = load("rpr3");
    let mut data = Data::new(&model);
    // z = 1.1: c3 = 0.5, θ3 = ±60°; ρ = l2 + d2 − l3 s3 = r on the target side (ρ = −r would need a
    // negative slide and is dropped by the limit d2 ≥ 0).
    let target = Vector3::new(0.3, -0.4, 1.1);
    let s = closed_form_ik(&model, &target).unwrap();
    assert_eq!(s.len(), 2, "{s:?}");
    let r = 0.5;
    for q in &s {
        assert!((q[2].cos() - 0.5).abs() < 1e-12);
        assert!((q[1] - (r - 0.3 + 0.2 * q[2].sin())).abs() < 1e-12);
        assert!((ee_position(&model, &mut data, q) - target).norm() < ROUND_TRIP);
    }
    // A raised slide limit lets through nothing but ρ > 0; widening d2 below zero admits ρ < 0.
    let mut wide = model.clone();
    wide.joints[1].lower = -2.0;
    let s = closed_form_ik(&wide, &target).unwrap();
    assert_eq!(s.len(), 4, "{s:?}");
    for q in &s {
        assert!((ee_position(&wide, &mut data, q) - target).norm() < ROUND_TRIP);
    }
}

#[test]
fn branches_equal_modulo_a_turn_are_one_solution() {
    let model = load("rpr3");
    let mut data = Data::new(&model);
    // `armlab ik urdf/rpr3.urdf --x 2.5,3.25,0.8 --base 2.5,2.5,0`: (0, 0.75, 0.8) in the robot's
    // frame, the lowest tool height, c3 = −1. The ±s3 branches meet at θ3 = π and θ3 = −π (both
    // inside [−π, π]): one pose, so one solution.
    let target = Vector3::new(0.0, 0.75, 0.8);
    let s = closed_form_ik(&model, &target).unwrap();
    assert_eq!(s.len(), 1, "{s:?}");
    assert!((s[0][2].abs() - PI).abs() < 1e-12, "{s:?}");
    assert!((ee_position(&model, &mut data, &s[0]) - target).norm() < ROUND_TRIP);
    // Just above the lowest height the two branches are distinct (θ3 = ±(π − 0.01)) and both stay.
    let q = [0.0, 0.45, PI - 0.01];
    let near = ee_position(&model, &mut data, &q);
    let s = closed_form_ik(&model, &near).unwrap();
    assert_eq!(s.len(), 2, "{s:?}");
    assert!(s.iter().any(|b| same_config(&model, b, &q, 1e-9)), "{s:?}");
}

#[test]
fn rpr3_cube_top_is_unreachable_because_of_the_height_range() {
    let model = load("rpr3");
    // Seed 002's world: base at (2.5, 2.5, 0), cube top centre at (2.5, 3.25, 0.6); in the robot's
    // frame that is (0, 0.75, 0.6). The tool height is 1.0 + 0.2 cos θ3 ∈ [0.8, 1.2] m.
    let reason = unreachable_reason(closed_form_ik(&model, &Vector3::new(0.0, 0.75, 0.6)));
    assert!(reason.contains("height range [0.8, 1.2]"), "{reason}");
    assert!(reason.contains("z = 0.6"), "{reason}");
}

#[test]
fn unreachable_targets_are_errors_for_every_robot() {
    let planar2 = load("planar2");
    let r = unreachable_reason(closed_form_ik(&planar2, &Vector3::new(2.3, 0.0, 0.0)));
    assert!(
        r.contains("2.3000 m from the shoulder, beyond the reach 2.0000 m"),
        "{r}"
    );
    let r = unreachable_reason(closed_form_ik(&planar2, &Vector3::new(1.0, 0.3, 0.5)));
    assert!(r.contains("off the arm's x-z plane"), "{r}");

    let scara3 = load("scara3");
    let r = unreachable_reason(closed_form_ik(&scara3, &Vector3::new(1.0, 0.0, 0.5)));
    assert!(r.contains("beyond the reach 0.9000 m"), "{r}");
    let r = unreachable_reason(closed_form_ik(&scara3, &Vector3::new(0.05, 0.0, 0.5)));
    assert!(r.contains("inside the inner radius"), "{r}");
    let r = unreachable_reason(closed_form_ik(&scara3, &Vector3::new(0.6, 0.0, 0.9)));
    assert!(r.contains("above the highest tool height 0.75"), "{r}");
    let r = unreachable_reason(closed_form_ik(&scara3, &Vector3::new(0.6, 0.0, 0.1)));
    assert!(r.contains("below the lowest tool height"), "{r}");

    let rpr3 = load("rpr3");
    // Too far: the slide would need more than its 0.6 m.
    let r = unreachable_reason(closed_form_ik(&rpr3, &Vector3::new(2.0, 0.0, 1.0)));
    assert!(r.contains("outside its limits [0, 0.6]"), "{r}");
    // Too close to the column: ρ ≥ l2 − l3 = 0.1 m with d2 ≥ 0.
    let r = unreachable_reason(closed_form_ik(&rpr3, &Vector3::new(0.05, 0.0, 1.0)));
    assert!(r.contains("slide would need"), "{r}");

    // pendulum1 has no closed form here; DLS reports its unreachable targets (below).
    let pendulum = load("pendulum1");
    assert!(matches!(
        closed_form_ik(&pendulum, &Vector3::new(0.0, 0.0, 0.4)),
        Err(IkError::NoClosedForm { .. })
    ));
    let r = dls_ik(
        &pendulum,
        &Vector3::new(0.0, 0.0, 5.0),
        &[0.2],
        &DlsOptions::default(),
    );
    assert!(matches!(r, Err(IkError::Unreachable { .. })), "{r:?}");

    // Non-finite input is a bad-input error, not a panic.
    assert!(matches!(
        closed_form_ik(&planar2, &Vector3::new(f64::NAN, 0.0, 0.0)),
        Err(IkError::BadInput { .. })
    ));
}

#[test]
fn out_of_limit_branches_are_dropped() {
    let mut model = load("scara3");
    let target = Vector3::new(0.6, 0.2, 0.4);
    // Elbow-up branch (q2 < 0, or q2 + 2π > π) no longer allowed.
    model.joints[1].lower = 0.0;
    model.joints[1].upper = PI;
    let s = closed_form_ik(&model, &target).unwrap();
    assert_eq!(s.len(), 1);
    assert!(s[0][1] > 0.0);
    model.joints[1].upper = 0.1; // and the elbow-down one needs q2 ≈ 1.5 rad
    let r = unreachable_reason(closed_form_ik(&model, &target));
    assert!(r.contains("joint limit") && r.contains("joint2"), "{r}");
}

#[test]
fn closed_forms_take_their_lengths_from_the_model() {
    // A scaled internal model (length × 1.3) still gets exact solutions.
    for name in kinematic_families() {
        let model = load(name).scaled(1.0, 1.3);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(43);
        for _ in 0..100 {
            let q = random_q(&model, &mut rng);
            let target = ee_position(&model, &mut data, &q);
            for s in closed_form_ik(&model, &target).unwrap() {
                assert!((ee_position(&model, &mut data, &s) - target).norm() < ROUND_TRIP);
            }
        }
    }
}

#[test]
fn dls_converges_from_several_starts_on_every_robot() {
    let options = DlsOptions::default();
    for name in family_names() {
        let model = load(name);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(47);
        let (mut runs, mut max_residual, mut first_try) = (0, 0.0f64, 0);
        let single = DlsOptions {
            restarts: 0,
            ..options
        };
        for _ in 0..50 {
            let q_true = random_q(&model, &mut rng);
            let target = ee_position(&model, &mut data, &q_true);
            for _ in 0..4 {
                let start = random_q(&model, &mut rng);
                if dls_ik(&model, &target, &start, &single).is_ok() {
                    first_try += 1;
                }
                let q = dls_ik(&model, &target, &start, &options)
                    .unwrap_or_else(|e| panic!("{name}: from {start:?} to {target:?}: {e}"));
                let residual = (ee_position(&model, &mut data, &q) - target).norm();
                max_residual = max_residual.max(residual);
                for (v, j) in q.iter().zip(&model.joints) {
                    assert!(*v >= j.lower && *v <= j.upper);
                }
                runs += 1;
            }
        }
        // Without restarts a start can fall into a limit-bound local minimum (rpr3: the θ3 branch
        // whose slide would exceed 0.6 m); the count shows how often that happens.
        println!(
            "{name}: {runs} DLS runs converged ({first_try} without a restart), max residual {max_residual:.2e} m"
        );
        assert!(max_residual <= options.tolerance);
    }
}

#[test]
fn dls_reports_unreachable_and_not_converged_with_the_residual() {
    let model = load("planar2");
    let options = DlsOptions::default();
    // Beyond the reach: the closest point is 1 m short.
    match dls_ik(&model, &Vector3::new(3.0, 0.0, 0.0), &[0.3, 0.4], &options) {
        Err(IkError::Unreachable { reason }) => assert!(reason.contains("1.000e0 m"), "{reason}"),
        other => panic!("{other:?}"),
    }
    // Off the x-z plane: the y row of J is zero, so DLS solves the in-plane part and stalls at
    // exactly the 0.3 m it cannot remove.
    match dls_ik(&model, &Vector3::new(1.0, 0.3, 1.0), &[0.3, 0.4], &options) {
        Err(IkError::Unreachable { reason }) => assert!(reason.contains("3.000e-1 m"), "{reason}"),
        other => panic!("{other:?}"),
    }
    // Too few iterations.
    let short = DlsOptions {
        max_iterations: 1,
        ..options
    };
    match dls_ik(&model, &Vector3::new(0.0, 0.0, 1.9), &[0.0, 0.3], &short) {
        Err(IkError::NotConverged {
            residual,
            iterations,
        }) => assert!(residual > 1e-3 && iterations == 1),
        other => panic!("{other:?}"),
    }
    // Wrong q_init length.
    assert!(matches!(
        dls_ik(&model, &Vector3::new(1.0, 0.0, 1.0), &[0.0], &options),
        Err(IkError::BadInput { .. })
    ));
}

#[test]
fn seed_002_listing_errors_are_not_reproduced() {
    let model = load("rpr3");
    let mut data = Data::new(&model);
    let (l2, l3) = (0.3, 0.2);
    let mut rng = Rng::new(67);
    for _ in 0..200 {
        let q = random_q(&model, &mut rng);
        let t = ee_position(&model, &mut data, &q);
        let r = t.x.hypot(t.y);
        // The listing's "angle": S3 = sqrt(S1² + S2²) makes the law-of-cosines numerator zero,
        // so phi = arccos(0) = 90° for every target.
        let (s1, s2) = (r, t.z - 1.0);
        let s3 = (s1 * s1 + s2 * s2).sqrt();
        let phi = ((s1 * s1 + s2 * s2 - s3 * s3) / (2.0 * s1 * s2)).acos();
        assert!((phi - PI / 2.0).abs() < 1e-9, "phi = {phi}");
        // The listing's slide d2 = r − l2 − l3 drops the l3 cos(θ3_seed) = −l3 sin θ3 term; the
        // correct value (armlab's) is d2 = r − l2 + l3 sin θ3, which is what the target came from.
        let seed_d2 = r - l2 - l3;
        let d2 = r - l2 + l3 * q[2].sin();
        assert!((d2 - q[1]).abs() < 1e-12);
        assert!((seed_d2 - d2 - (-l3 * (1.0 + q[2].sin()))).abs() < 1e-12);
    }
    // The FK listing's RTx_3 uses 0.3 m for l3 = 0.2 m: its tip is 0.1 m further along link 3.
    let q = [0.4, 0.2, 0.7];
    let tip = ee_position(&model, &mut data, &q);
    let mut seed_table = armlab::analytic::rpr3::dh_table();
    seed_table.rows[2].a = 0.3;
    let seed_tip = seed_table.tool_position(&q).unwrap();
    assert!(((seed_tip - tip).norm() - 0.1).abs() < 1e-15);
}
