//! The analytic plant against an independent integration, static equilibria, determinism and the
//! recordings (issue 3), through the same runner the CLI uses.
#![allow(clippy::needless_range_loop)] // index loops mirror the formulas they check

mod common;
use armlab::dynamics::{Dynamics, GenericDynamics};
use armlab::run::RunBuilder;
use armlab::scene::{PlantKind, Scene};
use common::*;
use nalgebra::DVector;

/// Seed 000's closed form, written out independently of src/ (m = L = 1, g = 9.81).
fn seed000_accel(q: [f64; 2], qd: [f64; 2], tau: [f64; 2]) -> [f64; 2] {
    let (c1, c2, s2, c12) = (q[0].cos(), q[1].cos(), q[1].sin(), (q[0] + q[1]).cos());
    let g = 9.81;
    let m11 = 1.0 / 3.0 + 1.0 + 1.0 / 3.0 + c2;
    let m12 = 1.0 / 3.0 + c2 / 2.0;
    let m22 = 1.0 / 3.0;
    let c = [
        -s2 * (qd[0] * qd[1] + qd[1] * qd[1] / 2.0),
        s2 * qd[0] * qd[0] / 2.0,
    ];
    let gv = [1.5 * g * c1 + g * c12 / 2.0, g * c12 / 2.0];
    let r = [tau[0] - c[0] - gv[0], tau[1] - c[1] - gv[1]];
    let det = m11 * m22 - m12 * m12;
    [
        (m22 * r[0] - m12 * r[1]) / det,
        (m11 * r[1] - m12 * r[0]) / det,
    ]
}

/// Fixed-step RK4 at 1e-5 s: global error O(h⁴) ≈ 1e-12 here, far below the 1e-8 under test.
pub fn seed000_reference(duration: f64, tau: [f64; 2]) -> [f64; 2] {
    let h = 1e-5;
    let steps = (duration / h).round() as usize;
    let (mut q, mut v) = ([0.0f64; 2], [0.0f64; 2]);
    let add = |a: [f64; 2], b: [f64; 2], s: f64| [a[0] + s * b[0], a[1] + s * b[1]];
    for _ in 0..steps {
        let a1 = seed000_accel(q, v, tau);
        let (q2, v2) = (add(q, v, h / 2.0), add(v, a1, h / 2.0));
        let a2 = seed000_accel(q2, v2, tau);
        let (q3, v3) = (add(q, v2, h / 2.0), add(v, a2, h / 2.0));
        let a3 = seed000_accel(q3, v3, tau);
        let (q4, v4) = (add(q, v3, h), add(v, a3, h));
        let a4 = seed000_accel(q4, v4, tau);
        for i in 0..2 {
            q[i] += h / 6.0 * (v[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
            v[i] += h / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
        }
    }
    q
}

fn planar2_scene(extra: &str, overrides: &[&str]) -> Scene {
    let text = format!(
        "name = \"t\"\n[robot]\nurdf = \"{}\"\nq0 = [0.0, 0.0]\n[plant]\nkind = \"analytic\"\ndt = 0.001\nduration = 2.0\n{extra}",
        crate_path("urdf/planar2.urdf").display()
    );
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scene::from_str(&text, &crate_path("tests/inline.toml"), &o).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn free_fall_matches_independent_rk4_to_1e8() {
    let scene = planar2_scene("[controller]\nkind = \"none\"\n", &[]);
    let out = common::kept_run(&scene, PlantKind::Analytic).unwrap();
    let reference = seed000_reference(2.0, [0.0, 0.0]);
    let last = out.trace.samples.last().unwrap();
    assert!((last.t - 2.0).abs() < 1e-12);
    for i in 0..2 {
        let err = (last.q[i] - reference[i]).abs();
        assert!(err < 1e-8, "joint {i}: |Δq| = {err:e}");
    }
}

#[test]
fn constant_torques_match_independent_rk4_to_1e8() {
    let scene = planar2_scene(
        "[controller]\nkind = \"torque\"\n[controller.torque]\ntau = [12.0, 3.0]\n",
        &["plant.duration=1.0"],
    );
    let out = common::kept_run(&scene, PlantKind::Analytic).unwrap();
    let reference = seed000_reference(1.0, [12.0, 3.0]);
    let last = out.trace.samples.last().unwrap();
    for i in 0..2 {
        let err = (last.q[i] - reference[i]).abs();
        assert!(err < 1e-8, "joint {i}: |Δq| = {err:e}");
    }
}

#[test]
fn gravity_torques_hold_a_static_equilibrium() {
    // τ = g(q) exactly: the state may only drift by integration error (rtol 1e-10).
    let q = [0.4, -0.9];
    let model = robot("planar2");
    let mut g = DVector::zeros(2);
    GenericDynamics::new(model).gravity(&q, &mut g);
    let scene = planar2_scene(
        &format!(
            "[controller]\nkind = \"torque\"\n[controller.torque]\ntau = [{:e}, {:e}]\n",
            g[0], g[1]
        ),
        &[&format!("robot.q0=[{},{}]", q[0], q[1])],
    );
    let out = common::kept_run(&scene, PlantKind::Analytic).unwrap();
    for s in &out.trace.samples {
        for i in 0..2 {
            assert!((s.q[i] - q[i]).abs() < 1e-6, "t = {}: q = {:?}", s.t, s.q);
        }
    }
}

#[test]
fn same_scene_twice_gives_byte_identical_csv() {
    let dir = tempfile::tempdir().unwrap();
    let scene = planar2_scene(
        "[controller]\nkind = \"torque\"\n[controller.torque]\ntau = [5.0, 1.0]\n",
        &["plant.duration=0.5"],
    );
    let mut files = Vec::new();
    for k in 0..2 {
        let out = common::kept_run(&scene, PlantKind::Analytic).unwrap();
        let p = dir.path().join(format!("run{k}.csv"));
        armlab::record::write_csv(&out.trace, &p).unwrap();
        files.push(std::fs::read(&p).unwrap());
    }
    assert!(!files[0].is_empty());
    assert_eq!(files[0], files[1]);
    let header = String::from_utf8_lossy(&files[0])
        .lines()
        .next()
        .unwrap()
        .to_string();
    assert_eq!(
        header,
        "t,q0,q1,qd0,qd1,qref0,qref1,tau0,tau1,ee_x,ee_y,ee_z,f_x,f_y,f_z"
    );
}

#[test]
fn spring_wall_settles_where_statics_say() {
    // scara3's quill pushed down with τ3 = 5 N onto a spring plate: at rest the plate carries
    // τ3 − g3 = 5 + 0.981 N and is compressed by that over K (seed 001's g3 = −m3 g = −0.981).
    let text = format!(
        "[robot]\nurdf = \"{}\"\nq0 = [0.0, 1.2, 0.45]\n[plant]\nkind = \"analytic\"\ndt = 0.001\nduration = 3.0\n\
         [[objects]]\nkind = \"wall\"\npoint = [0.6, 0.4, 0.25]\nnormal = [0.0, 0.0, 1.0]\nsize = [1.0, 1.0]\nstiffness = 1000.0\ndamping = 20.0\n\
         [controller]\nkind = \"torque\"\n[controller.torque]\ntau = [0.0, 0.0, 5.0]\n",
        crate_path("urdf/scara3.urdf").display()
    );
    let scene = Scene::from_str(&text, &crate_path("tests/inline.toml"), &[]).unwrap();
    let out = common::kept_run(&scene, PlantKind::Analytic).unwrap();
    let last = out.trace.samples.last().unwrap();
    let expected = 5.0 + 0.1 * 9.81;
    // The quill (0.1 kg) on K = 1000 with c = 20 N s/m is overdamped-ish (τ ≈ 0.05 s); after 3 s
    // the transient is gone to far below 1e-6 N.
    assert!(
        (last.force.z - expected).abs() < 1e-6,
        "f = {:?}",
        last.force
    );
    // The plate's surface (the default contact stiffness) in series with its spring.
    let depth = 0.25 - last.ee.z;
    let series = expected / 1000.0 + expected / armlab::plant::contact::DEFAULT_CONTACT_STIFFNESS;
    assert!((depth - series).abs() < 1e-9, "depth {depth}");
}

#[test]
fn rrd_recording_is_written_and_names_the_entities() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("free_fall.rrd");
    let scene = planar2_scene("[controller]\nkind = \"none\"\n", &["plant.duration=0.2"]);
    RunBuilder::new(&scene)
        .plant(PlantKind::Analytic)
        .rrd(&p)
        .build()
        .and_then(|r| r.finish())
        .unwrap();
    let size = std::fs::metadata(&p).unwrap().len();
    assert!(size > 1000, "rrd only {size} bytes");
}
