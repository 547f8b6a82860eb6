//! Issue 3's engine tests: the rapier world against an independent reference, static equilibria,
//! contact forces against J_vᵀ f = g(q) − τ, the spring plate, determinism and bad input.

mod common;

use armlab::dynamics::Data;
use armlab::dynamics::{Dynamics, GenericDynamics};
use armlab::engine::{EngineError, RapierWorld, SolverSettings, WorldObject};
use armlab::kinematics::{all_frame_poses, frame_jacobian};
use nalgebra::{DVector, Isometry3, Matrix3, Unit, Vector3};

/// Seed 000's closed form (m = L = 1, g = 9.81), written here independently of src/analytic:
/// q̈ = M⁻¹ (τ − c − g).
fn planar2_qdd(q: [f64; 2], qd: [f64; 2], tau: [f64; 2]) -> [f64; 2] {
    let (m1, m2, l1, l2, g) = (1.0, 1.0, 1.0, 1.0, 9.81);
    let (c1, c2, s2) = (q[0].cos(), q[1].cos(), q[1].sin());
    let c12 = (q[0] + q[1]).cos();
    let m11 = m1 * l1 * l1 / 3.0 + m2 * (l1 * l1 + l2 * l2 / 3.0 + l1 * l2 * c2);
    let m12 = m2 * (l2 * l2 / 3.0 + l1 * l2 * c2 / 2.0);
    let m22 = m2 * l2 * l2 / 3.0;
    let cc1 = -m2 * l1 * l2 * s2 * (qd[0] * qd[1] + qd[1] * qd[1] / 2.0);
    let cc2 = m2 * l1 * l2 * s2 * qd[0] * qd[0] / 2.0;
    let g1 = (m1 / 2.0 + m2) * g * l1 * c1 + m2 * g * l2 * c12 / 2.0;
    let g2 = m2 * g * l2 * c12 / 2.0;
    let b1 = tau[0] - cc1 - g1;
    let b2 = tau[1] - cc2 - g2;
    let det = m11 * m22 - m12 * m12;
    [(m22 * b1 - m12 * b2) / det, (m11 * b2 - m12 * b1) / det]
}

/// Fixed-step RK4 at 1e-5 s from rest at q = 0; returns q at every multiple of `sample_dt`
/// (the first entry is t = 0). RK4's error at h = 1e-5 is ~h⁴ × O(10²) ≈ 1e-18 per unit time:
/// exact for these tolerances.
fn planar2_reference(tau: [f64; 2], duration: f64, sample_dt: f64) -> Vec<[f64; 2]> {
    let h = 1e-5;
    let per_sample = (sample_dt / h).round() as usize;
    let samples = (duration / sample_dt).round() as usize;
    let (mut q, mut v) = ([0.0; 2], [0.0; 2]);
    let add = |a: [f64; 2], b: [f64; 2], s: f64| [a[0] + s * b[0], a[1] + s * b[1]];
    let mut out = vec![q];
    for _ in 0..samples {
        for _ in 0..per_sample {
            let k1q = v;
            let k1v = planar2_qdd(q, v, tau);
            let k2q = add(v, k1v, h / 2.0);
            let k2v = planar2_qdd(add(q, k1q, h / 2.0), k2q, tau);
            let k3q = add(v, k2v, h / 2.0);
            let k3v = planar2_qdd(add(q, k2q, h / 2.0), k3q, tau);
            let k4q = add(v, k3v, h);
            let k4v = planar2_qdd(add(q, k3q, h), k4q, tau);
            for i in 0..2 {
                q[i] += h / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
                v[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
            }
        }
        out.push(q);
    }
    out
}

/// Largest joint error of the rapier planar2 over `duration` against the reference.
fn planar2_max_error(tau: [f64; 2], dt: f64, duration: f64, settings: SolverSettings) -> f64 {
    let model = common::robot("planar2");
    let mut world =
        RapierWorld::with_settings(&model, Isometry3::identity(), &[], dt, settings).unwrap();
    let reference = planar2_reference(tau, duration, dt);
    let mut worst: f64 = 0.0;
    for r in &reference[1..] {
        world.step(&tau);
        let q = world.q();
        worst = worst.max((q[0] - r[0]).abs()).max((q[1] - r[1]).abs());
    }
    worst
}

/// Final joint error of the rapier planar2 after `duration`.
fn planar2_final_error(tau: [f64; 2], dt: f64, duration: f64) -> f64 {
    let model = common::robot("planar2");
    let mut world = RapierWorld::new(&model, Isometry3::identity(), &[], dt).unwrap();
    let reference = planar2_reference(tau, duration, duration);
    for _ in 0..(duration / dt).round() as usize {
        world.step(&tau);
    }
    let q = world.q();
    (q[0] - reference[1][0])
        .abs()
        .max((q[1] - reference[1][1]).abs())
}

// rapier integrates the multibody semi-implicitly (first order) once per substep, so the error
// is about C · dt / substeps. With the default 4 substeps the measured final errors are
// 2.9e-4 (free fall) and 3.5e-4 (τ = (12, 3)) rad at dt = 1e-3, ten times less at dt = 1e-4:
// a margin of about 3 on the issue's 1e-3 and 1e-4.
#[test]
fn planar2_free_fall_matches_reference_at_1ms() {
    let e = planar2_final_error([0.0, 0.0], 1e-3, 1.0);
    assert!(e < 1e-3, "final error {e:e} rad");
}

#[test]
fn planar2_free_fall_matches_reference_at_0_1ms() {
    let e = planar2_final_error([0.0, 0.0], 1e-4, 1.0);
    assert!(e < 1e-4, "final error {e:e} rad");
}

#[test]
fn planar2_constant_torque_matches_reference_at_1ms() {
    let e = planar2_final_error([12.0, 3.0], 1e-3, 1.0);
    assert!(e < 1e-3, "final error {e:e} rad");
}

#[test]
fn planar2_constant_torque_matches_reference_at_0_1ms() {
    let e = planar2_final_error([12.0, 3.0], 1e-4, 1.0);
    assert!(e < 1e-4, "final error {e:e} rad");
}

// Over the whole trajectory (not only at t = 1 s) the error is larger where the arm is fastest
// (measured 1.2e-3 rad at dt = 1e-3) but still first order: dividing dt by 10 divides it by 10.
#[test]
fn planar2_trajectory_error_is_first_order_in_dt() {
    let s = SolverSettings::default();
    let coarse = planar2_max_error([0.0, 0.0], 1e-3, 1.0, s);
    let fine = planar2_max_error([0.0, 0.0], 1e-4, 1.0, s);
    assert!(coarse < 2e-3, "max error {coarse:e} rad at dt = 1e-3");
    let ratio = coarse / fine;
    // First order: ratio 10; a second-order term would push it above, noise below.
    assert!((8.0..12.0).contains(&ratio), "error ratio {ratio}");
}

fn gravity_torque(model: &std::sync::Arc<armlab::multibody::Model>, q: &[f64]) -> Vec<f64> {
    let mut dynamics = GenericDynamics::new(model.clone());
    let mut g = DVector::zeros(model.dof());
    dynamics.gravity(q, &mut g);
    g.iter().copied().collect()
}

#[test]
fn planar2_static_equilibrium_holds_for_2s() {
    let model = common::robot("planar2");
    for q0 in [[0.3, -0.8], [1.2, 0.9], [-0.5, 2.0]] {
        let tau = gravity_torque(&model, &q0);
        let mut world = RapierWorld::new(&model, Isometry3::identity(), &[], 1e-3).unwrap();
        world.set_state(&q0, &[0.0, 0.0]);
        let mut worst: f64 = 0.0;
        for _ in 0..2000 {
            world.step(&tau);
            let q = world.q();
            worst = worst.max((q[0] - q0[0]).abs()).max((q[1] - q0[1]).abs());
        }
        // rapier's generalized gravity (Jᵀ m g over the bodies) equals RNEA's g(q) to rounding;
        // the upright equilibria are unstable (growth ~e^(3.5 t)), which amplifies rounding by
        // ~1e3 in 2 s: still far below the issue's 1e-6.
        assert!(worst < 1e-6, "q0 {q0:?}: drift {worst:e} rad");
    }
}

#[test]
fn frame_poses_match_forward_kinematics() {
    let base = Isometry3::new(Vector3::new(2.5, 2.5, 0.1), Vector3::new(0.0, 0.0, 0.7));
    let mut rng = common::Rng::new(3);
    for model in common::family_robots() {
        let mut world = RapierWorld::new(&model, base, &[], 1e-3).unwrap();
        for _ in 0..5 {
            let q = common::random_q(&model, &mut rng);
            world.set_state(&q, &vec![0.0; model.dof()]);
            let got_q = world.q();
            for i in 0..q.len() {
                assert!(
                    (got_q[i] - q[i]).abs() < 1e-12,
                    "{}: q round trip",
                    model.name
                );
            }
            let mut data = Data::new(&model);
            let expected = all_frame_poses(&model, &mut data, &q);
            let got = world.frame_poses();
            assert_eq!(got.len(), expected.len());
            for (f, (g, e)) in got.iter().zip(&expected).enumerate() {
                let e = base * e;
                // Two compositions of the same rigid motions in double precision.
                let err = (g.to_homogeneous() - e.to_homogeneous()).norm();
                assert!(
                    err < 1e-12,
                    "{} frame {}: pose error {err:e}",
                    model.name,
                    model.frames[f].name
                );
            }
        }
    }
}

fn scara_wall(stiffness: Option<f64>) -> WorldObject {
    WorldObject::Wall {
        point: Vector3::new(0.645, 0.373, 0.25),
        normal: Vector3::z_axis(),
        size: [0.4, 0.4],
        stiffness,
        damping: 20.0,
        friction: 0.8,
    }
}

/// Seed 001's press: q0 puts the tool 5 cm above the plate at z = 0.25; τ3 = 5 N pushes the
/// quill down on top of its weight. Returns the world after `seconds`.
fn scara_pressed(objects: &[WorldObject], tau: &[f64], seconds: f64) -> RapierWorld {
    let model = common::robot("scara3");
    let mut world = RapierWorld::new(&model, Isometry3::identity(), objects, 1e-3).unwrap();
    world.set_state(&[0.0, 1.2, 0.45], &[0.0; 3]);
    for _ in 0..(seconds / 1e-3).round() as usize {
        world.step(tau);
    }
    world
}

#[test]
fn cube_rests_on_table_for_10s() {
    let model = common::robot("scara3");
    let objects = [
        WorldObject::Table {
            top_center: Vector3::new(0.0, 0.75, 0.5),
            size: Vector3::new(0.5, 0.5, 0.5),
            friction: 0.5,
        },
        WorldObject::Cube {
            center: Vector3::new(0.0, 0.75, 0.55),
            size: 0.1,
            mass: 0.2,
            friction: 0.5,
        },
    ];
    let mut world = RapierWorld::new(&model, Isometry3::identity(), &objects, 1e-3).unwrap();
    let q0 = [0.0, 0.0, 0.1];
    world.set_state(&q0, &[0.0; 3]);
    let tau = gravity_torque(&model, &q0);
    let start = world.object_position(1);
    for _ in 0..10_000 {
        world.step(&tau);
    }
    let moved = (world.object_position(1) - start).norm();
    assert!(moved < 1e-3, "cube moved {moved:e} m");
    // The arm never touches them.
    assert_eq!(world.contact_force_on_robot(), Vector3::zeros());
}

#[test]
fn rigid_wall_contact_force_balances_joint_torques() {
    let model = common::robot("scara3");
    let tau = [0.0, 0.0, 5.0];
    let world = scara_pressed(&[scara_wall(None)], &tau, 2.0);
    let q = world.q();
    let qd = world.qd();
    assert!(qd.iter().all(|v| v.abs() < 1e-6), "not settled: qd {qd:?}");
    let f = world.contact_force_on_robot();
    // docs/design.md's equation at rest: J_vᵀ f = g(q) − τ.
    let mut data = Data::new(&model);
    let jac = frame_jacobian(&model, &mut data, &q, model.ee_frame);
    let lhs = jac.rows(0, 3).transpose() * f;
    let g = gravity_torque(&model, &q);
    let rhs: Vec<f64> = g.iter().zip(&tau).map(|(g, t)| g - t).collect();
    // 1 % of the pressing force (5.981 N) on every row; rows 1 and 2 are ~0 on both sides.
    let scale = rhs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..3 {
        assert!(
            (lhs[i] - rhs[i]).abs() < 0.01 * scale,
            "row {i}: J_vᵀ f = {} vs g − τ = {} (f = {f:?})",
            lhs[i],
            rhs[i]
        );
    }
    assert!((f.z - 5.981).abs() < 0.01 * 5.981, "f = {f:?}");
}

/// Lateral torques on joints 1 and 2, held by friction: every contact point's force enters
/// through the Jacobian of that point, Σ J_v(p_k)ᵀ f_k = g(q) − τ, which checks the friction
/// impulses and the contact points, not only the net normal force.
#[test]
fn rigid_wall_friction_holds_lateral_torques() {
    let model = common::robot("scara3");
    let tau = [0.2, -0.1, 5.0];
    let world = scara_pressed(&[scara_wall(None)], &tau, 2.0);
    let q = world.q();
    let qd = world.qd();
    assert!(qd.iter().all(|v| v.abs() < 1e-6), "not settled: qd {qd:?}");
    let mut data = Data::new(&model);
    let jac = frame_jacobian(&model, &mut data, &q, model.ee_frame);
    let p_ee = world.frame_poses()[model.ee_frame].translation.vector;
    let mut lhs = DVector::zeros(3);
    for c in world.contacts() {
        // v(p) = v_ee + ω × (p − p_ee)  ⇒  J_v(p) = J_v − [p − p_ee]× J_ω.
        let r = c.point - p_ee;
        let skew = Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0);
        let jp = jac.rows(0, 3) - skew * jac.rows(3, 3);
        lhs += jp.transpose() * c.force;
    }
    let g = gravity_torque(&model, &q);
    for i in 0..3 {
        let rhs = g[i] - tau[i];
        // 1 % of each row's own load (the lateral rows carry only 0.1–0.2 N m).
        assert!(
            (lhs[i] - rhs).abs() < 0.01 * rhs.abs(),
            "row {i}: Σ J_v(p)ᵀ f = {} vs g − τ = {rhs}",
            lhs[i]
        );
    }
}

#[test]
fn spring_plate_displacement_is_force_over_stiffness() {
    for k in [1e3, 1e4] {
        let world = scara_pressed(&[scara_wall(Some(k))], &[0.0, 0.0, 5.0], 3.0);
        let qd = world.qd();
        assert!(
            qd.iter().all(|v| v.abs() < 1e-6),
            "k {k}: not settled: qd {qd:?}"
        );
        let f = world.contact_force_on_robot();
        let x = world.plate_displacement(0).unwrap();
        // At rest the plate's spring carries the whole contact force (no gravity, no damping
        // force at zero speed): K x = |f|.
        let expected = f.norm() / k;
        assert!(
            (x - expected).abs() < 0.01 * expected,
            "k {k}: x = {x:e}, |f|/K = {expected:e}"
        );
        // And the arm pushes with what the torques say: 5 N + the quill's weight.
        assert!((f.norm() - 5.981).abs() < 0.01 * 5.981, "k {k}: f = {f:?}");
        // The plate surface moved with the plate.
        let surface = world.object_position(0);
        assert!((surface.z - (0.25 - x)).abs() < 1e-12);
    }
    // A rigid wall is no spring plate.
    let world = scara_pressed(&[scara_wall(None)], &[0.0; 3], 0.01);
    assert_eq!(world.plate_displacement(0), None);
}

#[test]
fn identical_runs_are_bit_identical() {
    let run = || {
        let mut world = scara_pressed(&[scara_wall(Some(1e3))], &[0.1, -0.05, 5.0], 0.5);
        let mut trace = Vec::new();
        for i in 0..500 {
            world.step(&[0.1 * (i as f64 * 0.01).sin(), -0.05, 5.0]);
            trace.extend(world.q());
            trace.extend(world.qd());
        }
        trace
    };
    let (a, b) = (run(), run());
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
}

#[test]
fn bad_objects_are_errors_naming_index_and_field() {
    let model = common::robot("scara3");
    let table = WorldObject::Table {
        top_center: Vector3::new(0.0, 0.75, 0.5),
        size: Vector3::new(0.5, 0.5, 0.5),
        friction: 0.5,
    };
    let cases = [
        (
            WorldObject::Cube {
                center: Vector3::new(0.0, 0.75, 0.55),
                size: 0.0,
                mass: 0.2,
                friction: 0.5,
            },
            "object 1 (cube): size",
        ),
        (
            WorldObject::Table {
                top_center: Vector3::zeros(),
                size: Vector3::new(0.5, -0.5, 0.5),
                friction: 0.5,
            },
            "object 1 (table): size",
        ),
        (
            WorldObject::Wall {
                point: Vector3::new(0.6, 0.0, 0.25),
                normal: Unit::new_unchecked(Vector3::zeros()),
                size: [1.0, 1.0],
                stiffness: None,
                damping: 0.0,
                friction: 0.5,
            },
            "object 1 (wall): normal",
        ),
        (
            WorldObject::Wall {
                point: Vector3::new(0.6, 0.0, 0.25),
                normal: Vector3::z_axis(),
                size: [1.0, 0.0],
                stiffness: Some(1e3),
                damping: 0.0,
                friction: 0.5,
            },
            "object 1 (wall): size",
        ),
        (
            WorldObject::Wall {
                point: Vector3::new(0.6, 0.0, 0.25),
                normal: Vector3::z_axis(),
                size: [1.0, 1.0],
                stiffness: Some(-5.0),
                damping: 0.0,
                friction: 0.5,
            },
            "object 1 (wall): stiffness",
        ),
    ];
    for (object, prefix) in cases {
        let err = match RapierWorld::new(
            &model,
            Isometry3::identity(),
            &[table.clone(), object],
            1e-3,
        ) {
            Err(e) => e,
            Ok(_) => panic!("accepted a bad object ({prefix})"),
        };
        assert!(
            matches!(err, EngineError::BadObject { index: 1, .. }),
            "{err:?}"
        );
        let text = err.to_string();
        assert!(
            text.starts_with(prefix),
            "message '{text}' should start with '{prefix}'"
        );
        assert!(!text.contains('\n'), "one line: '{text}'");
    }
    let err = RapierWorld::new(&model, Isometry3::identity(), &[], 0.0)
        .err()
        .unwrap();
    assert!(err.to_string().starts_with("dt:"), "{err}");
}

/// RK4 at `h` of M q̈ + c + g + F_v q̇ = τ with the generic algorithms (independent of rapier).
fn generic_reference(
    model: &armlab::multibody::Model,
    q0: &[f64],
    qd0: &[f64],
    tau: &[f64],
    duration: f64,
    h: f64,
) -> Vec<f64> {
    let n = model.dof();
    let mut data = Data::new(model);
    let mut acc = |q: &[f64], v: &[f64]| {
        let mut a = DVector::zeros(n);
        assert!(armlab::dynamics::forward_dynamics(
            model, &mut data, q, v, tau, &mut a
        ));
        a
    };
    let (mut q, mut v) = (
        DVector::from_column_slice(q0),
        DVector::from_column_slice(qd0),
    );
    for _ in 0..(duration / h).round() as usize {
        let k1q = v.clone();
        let k1v = acc(q.as_slice(), v.as_slice());
        let k2q = &v + &k1v * (h / 2.0);
        let k2v = acc((&q + &k1q * (h / 2.0)).as_slice(), k2q.as_slice());
        let k3q = &v + &k2v * (h / 2.0);
        let k3v = acc((&q + &k2q * (h / 2.0)).as_slice(), k3q.as_slice());
        let k4q = &v + &k3v * h;
        let k4v = acc((&q + &k3q * h).as_slice(), k4q.as_slice());
        q += (&k1q + &k2q * 2.0 + &k3q * 2.0 + &k4q) * (h / 6.0);
        v += (&k1v + &k2v * 2.0 + &k3v * 2.0 + &k4v) * (h / 6.0);
    }
    q.iter().copied().collect()
}

/// Every shipped robot, moving with URDF damping 0.25 on every joint (not rapier's default 0.1)
/// from a non-trivial state: the engine's joint frames, axes, mass properties, torque mapping
/// and damping agree with the generic model.
#[test]
fn every_robot_matches_the_generic_model_with_damping() {
    let mut rng = common::Rng::new(11);
    for shipped in common::family_robots() {
        let mut model = (*shipped).clone();
        for j in &mut model.joints {
            j.damping = 0.25;
        }
        let n = model.dof();
        // Inside the middle 60 % of every limited range, so no limit is reached in 0.5 s.
        let q0: Vec<f64> = model
            .joints
            .iter()
            .map(|j| {
                let (lo, hi) = if j.upper - j.lower < 2.0 * std::f64::consts::PI {
                    (j.lower, j.upper)
                } else {
                    (-1.0, 1.0)
                };
                rng.uniform(lo + 0.2 * (hi - lo), hi - 0.2 * (hi - lo))
            })
            .collect();
        let qd0 = vec![0.2; n];
        let model = std::sync::Arc::new(model);
        let mut tau = gravity_torque(&model, &q0);
        tau[0] += 0.3;
        let (dt, duration) = (1e-4, 0.5);
        let expected = generic_reference(&model, &q0, &qd0, &tau, duration, 1e-4);
        for (j, e) in model.joints.iter().zip(&expected) {
            assert!(
                j.upper - j.lower >= 2.0 * std::f64::consts::PI || (j.lower < *e && *e < j.upper)
            );
        }
        let mut world = RapierWorld::new(&model, Isometry3::identity(), &[], dt).unwrap();
        world.set_state(&q0, &qd0);
        for _ in 0..(duration / dt).round() as usize {
            world.step(&tau);
        }
        let q = world.q();
        // First-order engine at dt/4 = 2.5e-5 s over 0.5 s: measured errors 4e-8 … 2.5e-6
        // (rad or m) on the four robots; 2e-5 keeps a margin of 8.
        for i in 0..n {
            assert!(
                (q[i] - expected[i]).abs() < 2e-5,
                "{} q{i}: rapier {} vs reference {}",
                model.name,
                q[i],
                expected[i]
            );
        }
    }
}

/// Finite URDF limits are enforced: scara3's quill, unheld, falls onto its lower stop q3 = 0.6.
#[test]
fn prismatic_limit_stops_the_falling_quill() {
    let model = common::robot("scara3");
    let mut world = RapierWorld::new(&model, Isometry3::identity(), &[], 1e-3).unwrap();
    world.set_state(&[0.0, 0.0, 0.3], &[0.0; 3]);
    for _ in 0..1500 {
        world.step(&[0.0; 3]);
    }
    let q3 = world.q()[2];
    // rapier's joint limits are stiff soft constraints: millimetre-level give at the stop.
    assert!((q3 - 0.6).abs() < 1e-3, "q3 = {q3}");
    assert!(world.qd()[2].abs() < 1e-3);
}

/// A binary STL cube of half-edge 1 (12 triangles).
fn cube_stl() -> Vec<u8> {
    let corner = |i: usize| {
        [
            if i & 1 != 0 { 1.0f32 } else { -1.0 },
            if i & 2 != 0 { 1.0 } else { -1.0 },
            if i & 4 != 0 { 1.0 } else { -1.0 },
        ]
    };
    // Two triangles per face (winding does not matter for a convex hull).
    let faces = [
        [0, 1, 3, 2],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 3, 7, 6],
        [0, 2, 6, 4],
        [1, 3, 7, 5],
    ];
    let triangles: Vec<[[f32; 3]; 3]> = faces
        .iter()
        .flat_map(|f| [[f[0], f[1], f[2]], [f[0], f[2], f[3]]])
        .map(|tri| tri.map(corner))
        .collect();
    armlab::testing::binary_stl(&[0u8; 80], 12, &triangles)
}

/// STL meshes become convex hulls with their scale; unsupported meshes are skipped with a warning.
#[test]
fn mesh_collision_is_a_convex_hull_and_unsupported_meshes_warn() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("box.stl"), cube_stl()).unwrap();
    let urdf = r#"<robot name="meshbot">
  <link name="base"/>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="box"/>
    <origin xyz="0 0 1"/><axis xyz="0 0 -1"/>
    <limit lower="-1" upper="2" effort="100" velocity="10"/>
  </joint>
  <link name="box">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><mesh filename="box.stl" scale="0.1 0.1 0.1"/></geometry></collision>
    <collision><geometry><mesh filename="gear.3ds"/></geometry></collision>
  </link>
</robot>"#;
    let path = dir.path().join("meshbot.urdf");
    std::fs::write(&path, urdf).unwrap();
    let model = armlab::robot::load_urdf(&path, &armlab::robot::LoadOptions::default()).unwrap();
    let table = WorldObject::Table {
        top_center: Vector3::new(0.0, 0.0, 0.5),
        size: Vector3::new(1.0, 1.0, 0.5),
        friction: 0.5,
    };
    let mut world = RapierWorld::new(&model, Isometry3::identity(), &[table], 1e-3).unwrap();
    assert_eq!(world.warnings().len(), 1, "{:?}", world.warnings());
    assert!(
        world.warnings()[0].contains("gear.3ds"),
        "{:?}",
        world.warnings()
    );
    world.set_state(&[0.35], &[0.0]);
    for _ in 0..2000 {
        world.step(&[0.0]);
    }
    // The 0.2 m box (unit STL × 0.1) rests on the table top at z = 0.5: its centre at 0.6,
    // q = 1 − 0.6 = 0.4, to the contact's sub-millimetre penetration; it carries its weight.
    let q = world.q()[0];
    assert!((q - 0.4).abs() < 1e-3, "q = {q}");
    let f = world.contact_force_on_robot();
    assert!(
        (f - Vector3::new(0.0, 0.0, 9.81)).norm() < 1e-3 * 9.81,
        "f = {f:?}"
    );
}
