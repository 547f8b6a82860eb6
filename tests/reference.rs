//! Trajectories: waypoints reached at their times with the required end conditions, continuity,
//! derivatives consistent with positions, double-S limits, and construction from scene configs.

use armlab::reference::{
    from_config, CartesianLine, Cubic, DoubleS, DoubleSProfile, Hold, Quintic, Reference, Sine,
};
use armlab::scene::{PerAxis, ReferenceConfig, ReferenceKind, Space};
use nalgebra::DVector;
use proptest::prelude::*;

fn v(values: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(values)
}

fn max_abs(x: &DVector<f64>) -> f64 {
    x.amax()
}

/// Central differences of position and velocity against the reported velocity and acceleration
/// at `t`. Step 1e-6 s: truncation error (step²/6)·|third derivative| stays below 1e-10 for the
/// derivatives these tests use (|q'''| < 1e3), and rounding (ε·|q|/step) is about 1e-10, so 1e-7
/// relative to the derivative's scale leaves a wide margin while catching any wrong formula.
fn check_derivatives(r: &dyn Reference, t: f64, scale: f64) {
    let step = 1e-6;
    let (before, after, here) = (r.sample(t - step), r.sample(t + step), r.sample(t));
    let fd_vel = (&after.pos - &before.pos) / (2.0 * step);
    let fd_acc = (&after.vel - &before.vel) / (2.0 * step);
    let tol = 1e-7 * scale.max(1.0);
    assert!(
        max_abs(&(&fd_vel - &here.vel)) < tol,
        "t = {t}: velocity {} vs finite difference {}",
        here.vel,
        fd_vel
    );
    assert!(
        max_abs(&(&fd_acc - &here.acc)) < tol,
        "t = {t}: acceleration {} vs finite difference {}",
        here.acc,
        fd_acc
    );
}

fn waypoints() -> (Vec<DVector<f64>>, Vec<f64>) {
    // Seed 001 assignment 7's waypoints for the three joints, at times of our choosing.
    let pi = std::f64::consts::PI;
    (
        vec![
            v(&[pi, pi / 2.0, -0.2]),
            v(&[pi / 2.0, -0.2, pi]),
            v(&[-0.2, pi, pi / 2.0]),
        ],
        vec![0.5, 2.0, 3.0],
    )
}

#[test]
fn cubic_reaches_every_waypoint_at_rest() {
    let (points, times) = waypoints();
    let r = Cubic::new(points.clone(), times.clone());
    assert_eq!(r.dim(), 3);
    assert_eq!(r.end_time(), Some(3.0));
    for (p, &t) in points.iter().zip(&times) {
        let s = r.sample(t);
        // Exactly the waypoint: b(0) = 0 and b(1) = 1 in floating point.
        assert!(max_abs(&(&s.pos - p)) < 1e-12, "at {t}: {} vs {p}", s.pos);
        assert!(max_abs(&s.vel) < 1e-12, "velocity at {t}: {}", s.vel);
    }
    // Held before the first time and after the last.
    for (t, p) in [(0.0, &points[0]), (10.0, &points[2])] {
        let s = r.sample(t);
        assert_eq!(&s.pos, p);
        assert_eq!(max_abs(&s.vel) + max_abs(&s.acc), 0.0);
    }
    // Midway through a segment a zero-velocity cubic is at the mean of its ends, at its fastest:
    // 1.5 Δ / h.
    let s = r.sample(1.25);
    let mean = (&points[0] + &points[1]) / 2.0;
    assert!(max_abs(&(&s.pos - &mean)) < 1e-12);
    let h = times[1] - times[0];
    let peak = (&points[1] - &points[0]) * (1.5 / h);
    assert!(max_abs(&(&s.vel - &peak)) < 1e-12);
}

#[test]
fn cubic_is_continuous_with_consistent_derivatives() {
    let (points, times) = waypoints();
    let r = Cubic::new(points, times.clone());
    // Position and velocity continuous across each waypoint: a step of 1e-9 s moves them by at
    // most |q̇|·1e-9 and |q̈|·1e-9 (|q̈| <= 6Δ/h² < 60 here).
    for &t in &times {
        let (a, b) = (r.sample(t - 1e-9), r.sample(t + 1e-9));
        assert!(max_abs(&(&a.pos - &b.pos)) < 1e-12);
        assert!(max_abs(&(&a.vel - &b.vel)) < 1e-7);
    }
    for t in [0.6, 1.0, 1.7, 2.3, 2.9] {
        check_derivatives(&r, t, 60.0);
    }
}

#[test]
fn quintic_reaches_every_waypoint_at_rest_without_acceleration() {
    let (points, times) = waypoints();
    let r = Quintic::new(points.clone(), times.clone());
    for (p, &t) in points.iter().zip(&times) {
        let s = r.sample(t);
        assert!(max_abs(&(&s.pos - p)) < 1e-12);
        assert!(max_abs(&s.vel) < 1e-12);
        assert!(max_abs(&s.acc) < 1e-12);
    }
    // Position, velocity and acceleration continuous; |q'''| <= 60Δ/h³ < 600, so a 1e-9 s step
    // changes the acceleration by less than 1e-6.
    for &t in &times {
        let (a, b) = (r.sample(t - 1e-9), r.sample(t + 1e-9));
        assert!(max_abs(&(&a.pos - &b.pos)) < 1e-12);
        assert!(max_abs(&(&a.vel - &b.vel)) < 1e-7);
        assert!(max_abs(&(&a.acc - &b.acc)) < 1e-6);
    }
    for t in [0.6, 1.0, 1.7, 2.3, 2.9] {
        check_derivatives(&r, t, 600.0);
    }
    // Symmetric blend: the midpoint is the mean of the ends.
    let mid = r.sample(2.5);
    let (p1, p2) = (&points[1], &points[2]);
    assert!(max_abs(&(&mid.pos - (p1 + p2) / 2.0)) < 1e-12);
    assert!(max_abs(&mid.acc) < 1e-12);
}

#[test]
fn sine_derivatives_match_finite_differences() {
    // Seed 001: q̄ + Δ sin ωt with Δ = 0.1, ω = 5 rad/s; a different ω per joint here.
    let r = Sine::new(
        v(&[3.0, 1.5, 0.1]),
        v(&[0.1, 0.1, 0.02]),
        v(&[5.0, 2.0, 7.0]),
    );
    assert_eq!(r.end_time(), None);
    let s = r.sample(0.0);
    assert_eq!(s.pos, v(&[3.0, 1.5, 0.1]));
    assert_eq!(s.vel, v(&[0.5, 0.2, 0.14]));
    for t in [0.0, 0.1, 0.77, 2.0, 13.3] {
        check_derivatives(&r, t, 3.0);
    }
}

#[test]
fn hold_and_line() {
    let hold = Hold::new(v(&[0.3, -0.2]));
    let s = hold.sample(5.0);
    assert_eq!(s.pos, v(&[0.3, -0.2]));
    assert_eq!(max_abs(&s.vel) + max_abs(&s.acc), 0.0);

    // Seed 000: straight up at 0.8 m/s.
    let line = CartesianLine::new(v(&[1.366, 0.0, 0.366]), v(&[0.0, 0.0, 0.8]), 1.0);
    assert_eq!(line.dim(), 3);
    let s = line.sample(0.5);
    assert!((s.pos[2] - (0.366 + 0.4)).abs() < 1e-15);
    assert_eq!(s.vel, v(&[0.0, 0.0, 0.8]));
    let after = line.sample(3.0);
    assert!((after.pos[2] - 1.166).abs() < 1e-15);
    assert_eq!(max_abs(&after.vel), 0.0);
    assert_eq!(line.sample(-1.0).pos, v(&[1.366, 0.0, 0.366]));
    check_derivatives(&line, 0.3, 1.0);
}

/// Samples a double-S motion densely and checks the limits, continuity and the end state.
/// Positions, velocities and accelerations are evaluated from closed-form expressions, so limits
/// hold to rounding: 1e-9 relative. The jerk is the finite difference of a continuous, piecewise
/// linear acceleration, which is a weighted mean of the segment slopes and so bounded by j_max
/// even across breakpoints; dividing a rounding error of ~1e-15·a by the 1e-5 s step allows
/// 1e-9 relative plus 1e-8 absolute.
fn check_double_s(
    r: &DoubleS,
    start: &[f64],
    target: &[f64],
    v_max: &[f64],
    a_max: &[f64],
    j_max: &[f64],
) {
    let end = r.end_time().expect("finite duration");
    let step = 1e-5;
    let n = (end / step).ceil() as usize + 10;
    let mut previous = r.sample(-step);
    for i in 0..=n {
        let t = i as f64 * step;
        let s = r.sample(t);
        for k in 0..start.len() {
            assert!(
                s.vel[k].abs() <= v_max[k] * (1.0 + 1e-9),
                "v at t = {t}: {}",
                s.vel[k]
            );
            assert!(
                s.acc[k].abs() <= a_max[k] * (1.0 + 1e-9),
                "a at t = {t}: {}",
                s.acc[k]
            );
            let jerk = (s.acc[k] - previous.acc[k]) / step;
            assert!(
                jerk.abs() <= j_max[k] * (1.0 + 1e-9) + 1e-8,
                "j at t = {t}: {jerk}"
            );
            // Continuity: over one step the position moves at most v_max·step, the velocity
            // a_max·step, the acceleration j_max·step.
            assert!((s.pos[k] - previous.pos[k]).abs() <= v_max[k] * step * (1.0 + 1e-9) + 1e-15);
            assert!((s.vel[k] - previous.vel[k]).abs() <= a_max[k] * step * (1.0 + 1e-9) + 1e-15);
            // Straight-line synchronisation: every axis is at the same fraction of its way.
            let delta = target[k] - start[k];
            if delta.abs() > 0.0 && target[0] != start[0] {
                let fraction = (s.pos[k] - start[k]) / delta;
                let fraction0 = (s.pos[0] - start[0]) / (target[0] - start[0]);
                assert!((fraction - fraction0).abs() < 1e-12);
            }
        }
        previous = s;
    }
    let last = r.sample(end);
    for (k, goal) in target.iter().enumerate() {
        assert!(
            (last.pos[k] - goal).abs() < 1e-12,
            "end {} vs {goal}",
            last.pos[k]
        );
    }
    assert!(max_abs(&last.vel) < 1e-12 && max_abs(&last.acc) < 1e-12);
    // Just before the end it is still (slightly) moving: the duration is not padded.
    let near = r.sample(end * (1.0 - 1e-3));
    assert!(max_abs(&(&near.pos - v(target))) > 0.0);
    for t in [0.13, 0.5, 0.77] {
        check_derivatives(r, t * end, 1.0e3);
    }
}

#[test]
fn double_s_textbook_case_reaches_v_max() {
    // h = 10, v = 5, a = 10, j = 30 (the deceleration phase of Biagini–Melchiorri's example 3.9):
    // v j >= a² so tj = a/j = 1/3, ta = tj + v/a = 5/6, tv = h/v − ta = 7/6.
    let p = DoubleSProfile::new(10.0, 5.0, 10.0, 30.0);
    assert!((p.tj - 1.0 / 3.0).abs() < 1e-15);
    assert!((p.ta - 5.0 / 6.0).abs() < 1e-15);
    assert!((p.tv - 7.0 / 6.0).abs() < 1e-14);
    assert!((p.duration() - 17.0 / 6.0).abs() < 1e-14);
    assert!((p.v_peak - 5.0).abs() < 1e-14 && (p.a_peak - 10.0).abs() < 1e-14);
    let r = DoubleS::new(v(&[0.0]), v(&[10.0]), &v(&[5.0]), &v(&[10.0]), &v(&[30.0]));
    check_double_s(&r, &[0.0], &[10.0], &[5.0], &[10.0], &[30.0]);
}

#[test]
fn double_s_cases_where_limits_are_not_reached() {
    // a_max reached, v_max not: a short move with a generous v_max.
    let p = DoubleSProfile::new(1.0, 10.0, 2.0, 100.0);
    assert_eq!(p.tv, 0.0);
    assert!(p.ta > 2.0 * p.tj);
    assert!((p.a_peak - 2.0).abs() < 1e-14 && p.v_peak < 10.0);
    let r = DoubleS::new(v(&[0.0]), v(&[1.0]), &v(&[10.0]), &v(&[2.0]), &v(&[100.0]));
    check_double_s(&r, &[0.0], &[1.0], &[10.0], &[2.0], &[100.0]);

    // Neither reached: jerk segments only, h = 2 j tj³.
    let p = DoubleSProfile::new(0.01, 10.0, 10.0, 10.0);
    assert_eq!(p.tv, 0.0);
    assert!((p.ta - 2.0 * p.tj).abs() < 1e-15);
    assert!((2.0 * 10.0 * p.tj.powi(3) - 0.01).abs() < 1e-15);
    assert!(p.a_peak < 10.0 && p.v_peak < 10.0);
    let r = DoubleS::new(v(&[0.3]), v(&[0.29]), &v(&[10.0]), &v(&[10.0]), &v(&[10.0]));
    check_double_s(&r, &[0.3], &[0.29], &[10.0], &[10.0], &[10.0]);

    // v_max reached without reaching a_max (v j < a²): tj = √(v/j), ta = 2 tj.
    let p = DoubleSProfile::new(5.0, 1.0, 10.0, 4.0);
    assert!((p.tj - 0.5).abs() < 1e-15 && (p.ta - 1.0).abs() < 1e-15 && p.tv > 0.0);
    assert!((p.v_peak - 1.0).abs() < 1e-14 && p.a_peak < 10.0);
}

#[test]
fn double_s_synchronises_axes_on_a_straight_line() {
    // Seed 001's impedance approach: the tool from z = 0.4 to z = 0.2, with x and y moving too,
    // and different limits per axis; the tightest axis sets the pace.
    let (start, target) = ([0.6, 0.0, 0.4], [0.5, 0.05, 0.2]);
    let (vm, am, jm) = ([0.5, 0.1, 0.3], [1.0, 1.0, 0.5], [5.0, 10.0, 2.0]);
    let r = DoubleS::new(v(&start), v(&target), &v(&vm), &v(&am), &v(&jm));
    check_double_s(&r, &start, &target, &vm, &am, &jm);
    // Some axis runs at one of its limits (otherwise the motion could be faster).
    let mut at_limit = false;
    for i in 0..2000 {
        let s = r.sample(r.end_time().unwrap() * i as f64 / 2000.0);
        for k in 0..3 {
            at_limit |=
                (s.vel[k].abs() - vm[k]).abs() < 1e-9 || (s.acc[k].abs() - am[k]).abs() < 1e-9;
        }
    }
    assert!(at_limit);
    // Start = target: a hold.
    let still = DoubleS::new(v(&start), v(&start), &v(&vm), &v(&am), &v(&jm));
    assert_eq!(still.end_time(), Some(0.0));
    assert_eq!(still.sample(1.0).pos, v(&start));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn double_s_respects_limits_for_any_move(
        h in -3.0f64..3.0,
        vm in 0.05f64..5.0,
        am in 0.05f64..20.0,
        jm in 0.5f64..200.0,
    ) {
        prop_assume!(h.abs() > 1e-3);
        let r = DoubleS::new(v(&[0.0]), v(&[h]), &v(&[vm]), &v(&[am]), &v(&[jm]));
        // Bound the sampling cost of very slow moves.
        prop_assume!(r.end_time().unwrap() < 60.0);
        check_double_s(&r, &[0.0], &[h], &[vm], &[am], &[jm]);
    }
}

fn config(kind: ReferenceKind) -> ReferenceConfig {
    ReferenceConfig {
        kind,
        ..ReferenceConfig::default()
    }
}

#[test]
fn from_scene_builds_each_kind() {
    let start = [0.1, 0.2];
    let hold = from_config(&config(ReferenceKind::Hold), &start).unwrap();
    assert_eq!(
        hold.sample(3.0).pos,
        v(&start),
        "hold defaults to the start"
    );

    let mut c = config(ReferenceKind::Quintic);
    c.waypoints = Some(vec![vec![0.1, 0.2], vec![1.0, 2.0]]);
    c.times = Some(vec![0.0, 2.0]);
    let q = from_config(&c, &start).unwrap();
    assert_eq!(q.sample(2.0).pos, v(&[1.0, 2.0]));

    let mut c = config(ReferenceKind::DoubleS);
    c.target = Some(vec![1.0, 0.2]);
    c.v_max = Some(PerAxis::Scalar(1.0));
    c.a_max = Some(PerAxis::List(vec![2.0, 2.0]));
    c.j_max = Some(PerAxis::Scalar(10.0));
    let d = from_config(&c, &start).unwrap();
    let end = d.end_time().unwrap();
    assert!((d.sample(end).pos[0] - 1.0).abs() < 1e-12);

    let mut c = config(ReferenceKind::Sine);
    c.amplitude = Some(PerAxis::Scalar(0.1));
    c.omega = Some(PerAxis::Scalar(5.0));
    let s = from_config(&c, &start).unwrap();
    assert_eq!(
        s.sample(0.0).pos,
        v(&start),
        "sine centred on the start by default"
    );

    let mut c = config(ReferenceKind::CartesianLine);
    c.space = Space::Cartesian;
    c.velocity = Some(vec![0.0, 0.0, 0.8]);
    c.duration = Some(1.0);
    let line = from_config(&c, &[1.366, 0.0, 0.366]).unwrap();
    assert_eq!(line.dim(), 3);
}

#[test]
fn from_scene_rejects_bad_configs_naming_the_key() {
    let mut c = config(ReferenceKind::Hold);
    c.target = Some(vec![1.0]);
    let err = from_config(&c, &[0.0, 0.0]).err().expect("length");
    assert_eq!(err.key, "reference.target");
    assert_eq!(
        err.to_string(),
        "reference.target: expected 2 values (as many as the start point), got 1"
    );

    let mut c = config(ReferenceKind::Cubic);
    c.waypoints = Some(vec![vec![0.0], vec![1.0]]);
    let err = from_config(&c, &[0.0]).err().expect("missing times");
    assert_eq!(err.key, "reference.times");

    c.times = Some(vec![1.0, 1.0]);
    let err = from_config(&c, &[0.0]).err().expect("times not increasing");
    assert_eq!(err.key, "reference.times.1");

    let mut c = config(ReferenceKind::DoubleS);
    c.target = Some(vec![1.0]);
    c.v_max = Some(PerAxis::List(vec![1.0, 1.0]));
    c.a_max = Some(PerAxis::Scalar(1.0));
    c.j_max = Some(PerAxis::Scalar(-1.0));
    let err = from_config(&c, &[0.0]).err().expect("bad limits");
    assert_eq!(err.key, "reference.j_max.0");

    let mut c = config(ReferenceKind::CartesianLine);
    c.velocity = Some(vec![0.0, 0.8]);
    c.duration = Some(1.0);
    let err = from_config(&c, &[0.0, 0.0])
        .err()
        .expect("joint-space line");
    assert_eq!(err.key, "reference.space");
}
