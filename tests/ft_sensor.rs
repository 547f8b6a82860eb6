//! `[sensors.ft]`, the wrist force/torque sensor of a run: pressing a plate at rest it reads the
//! contact wrench plus the distal bodies' weight (1e-9 on the analytic plant, 1e-6 on rapier); in
//! free motion −Σ mᵢ (aᵢ − g) and the matching moment; `tare` subtracts the t = 0 reading
//! exactly; force laws fed by it (`force_source = "ft"`) settle on the force they settle on when
//! fed the contact force.
//!
//! The expected wrenches are written here from masses, centres and forward kinematics only, not
//! with RNEA: sign convention of `armlab::dynamics::ft` (the wrench the distal side exerts on the
//! sensor, in the sensor's link frame, moment about its origin).

mod common;
use common::{load_scene, run_completed};

use armlab::dynamics::{Dynamics, GenericDynamics};
use armlab::kinematics::forward_kinematics;
use armlab::multibody::{Data, Model};
use armlab::record::{Sample, Trace};
use armlab::run::{RunBuilder, FT_NAMES};
use armlab::scene::PlantKind;
use nalgebra::{DVector, Point3, Vector3};
use std::sync::Arc;

fn sets(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

/// The F/T columns of `sample`: (force, moment), sensor frame.
fn reading(sample: &Sample) -> (Vector3<f64>, Vector3<f64>) {
    let column = |name: &str| {
        sample
            .extras
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("no column {name}"))
            .1
    };
    let v: Vec<f64> = FT_NAMES.iter().map(|n| column(n)).collect();
    (
        Vector3::new(v[0], v[1], v[2]),
        Vector3::new(v[3], v[4], v[5]),
    )
}

/// The bodies at and beyond `body`.
fn distal(model: &Model, body: usize) -> Vec<usize> {
    (0..model.dof())
        .filter(|&b| model.chains[b].contains(&body))
        .collect()
}

/// Each distal body's (mass, centre) at q, model frame.
fn centres(model: &Model, q: &[f64], body: usize) -> Vec<(f64, Vector3<f64>)> {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q);
    distal(model, body)
        .into_iter()
        .map(|b| {
            let pose = data.body_pose[b];
            let inertia = &model.bodies[b].inertia;
            (inertia.mass, (pose * Point3::from(inertia.com)).coords)
        })
        .collect()
}

fn model_of(scene: &armlab::scene::Scene) -> Model {
    armlab::robot::load_urdf(&scene.robot.urdf, &Default::default()).unwrap()
}

/// The static reading at `sample` with the plant's `contacts` (forces on the robot, world frame;
/// the robot's base translated by `base`): the contact wrench plus the distal weights, moments
/// about the sensor's origin, in the sensor frame.
fn static_wrench(
    model: &Model,
    sample: &Sample,
    contacts: &[armlab::plant::ContactPoint],
    body: usize,
    base: Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, &sample.q);
    let pose = data.body_pose[body];
    let origin = pose.translation.vector;
    let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
    for c in contacts {
        force += c.force;
        moment += (c.point - base - origin).cross(&c.force);
    }
    for (m, c) in centres(model, &sample.q, body) {
        let weight = m * model.gravity;
        force += weight;
        moment += (c - origin).cross(&weight);
    }
    let to_sensor = pose.rotation.inverse();
    (to_sensor * force, to_sensor * moment)
}

const PRESS: &str = "scara3_compliance_stiff";

fn pressing(plant: PlantKind, tare: bool) -> (Model, Trace) {
    let scene = load_scene(
        PRESS,
        &sets(&[
            "sensors.ft.link=\"quill\"",
            &format!("sensors.ft.tare={tare}"),
        ]),
    );
    let out = run_completed(&scene, plant);
    (model_of(&scene), out.trace)
}

#[test]
fn at_rest_pressing_a_plate_it_reads_the_contact_wrench_plus_the_distal_weight() {
    // The scene's 3 s settle the compliance loop (slowest pole ~0.1 s) far below these bounds;
    // the second case moves the robot's base and the world with it, so the contacts (given in
    // the world) must be brought into the robot's frame.
    let moved = Vector3::new(0.3, -0.2, 0.05);
    let shift = |name: &str, v: [f64; 3]| {
        format!(
            "{name}=[{}, {}, {}]",
            v[0] + moved.x,
            v[1] + moved.y,
            v[2] + moved.z
        )
    };
    let cases = [
        (PlantKind::Analytic, 1e-9, Vector3::zeros()),
        (PlantKind::Rapier, 1e-6, Vector3::zeros()),
        (PlantKind::Analytic, 1e-9, moved),
        (PlantKind::Rapier, 1e-6, moved),
    ];
    for (plant, bound, base) in cases {
        let mut sets = vec!["sensors.ft.link=\"quill\"".to_string()];
        if plant == PlantKind::Analytic {
            // The analytic plate's regularised friction lets the tool creep towards the
            // frictionless rest over seconds (creep viscosity μ f_n / v_s = 2500 N s/m against
            // the law's stiffness): without it the 3 s end at rest, which this test is about.
            sets.push("objects.0.friction=0.0".to_string());
        }
        if base != Vector3::zeros() {
            sets.push(format!("robot.base=[{}, {}, {}]", base.x, base.y, base.z));
            sets.push(shift("objects.0.point", [0.645, 0.373, 0.25]));
            sets.push(shift("reference.target", [0.645, 0.373, 0.2]));
        }
        let scene = load_scene(PRESS, &sets);
        let model = model_of(&scene);
        let mut run = RunBuilder::new(&scene).plant(plant).build().unwrap();
        while !run.is_done() {
            run.step().unwrap();
        }
        let s = run.sample().clone();
        let contacts = run.plant().contacts();
        let quill = model.dof() - 1;
        let (force, moment) = reading(&s);
        let (want_f, want_m) = static_wrench(&model, &s, &contacts, quill, base);
        let gap = (force - want_f).norm().max((moment - want_m).norm());
        println!(
            "{plant:?}, base {base:?}: reads {force:?} / {moment:?}, static {want_f:?} / {want_m:?}, gap {gap:e}"
        );
        assert!(s.force.norm() > 1.0, "the tool presses the plate");
        assert!(gap < bound, "{plant:?}: gap {gap:e} over {bound:e}");
    }
}

#[test]
fn tare_subtracts_the_first_reading_exactly() {
    let (_, raw) = pressing(PlantKind::Analytic, false);
    let (_, tared) = pressing(PlantKind::Analytic, true);
    let (f0, m0) = reading(&raw.samples[0]);
    for (r, t) in raw.samples.iter().zip(&tared.samples).step_by(97) {
        let ((fr, mr), (ft, mt)) = (reading(r), reading(t));
        assert_eq!(fr - f0, ft);
        assert_eq!(mr - m0, mt);
    }
    assert_eq!(reading(&tared.samples[0]).0, Vector3::zeros());
}

/// The distal side's rate of momentum under gravity at (q, q̇, q̈): Σ mᵢ (aᵢ − g) and its moment
/// about the sensor origin o, Σ (cᵢ − o) × mᵢ (aᵢ − g) + d(Iᵢωᵢ)/dt, from forward kinematics along
/// q(s) = q + q̇ s + q̈ s²/2 by central differences: centres' accelerations, the bodies' angular
/// velocities from Ṙ Rᵀ and their rates. Richardson's extrapolation of steps 2e-4 and 1e-4
/// cancels the differences' h² error, which at the falling arm's 10 rad/s is ~1e-5.
fn momentum_rate(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    body: usize,
) -> (Vector3<f64>, Vector3<f64>) {
    let (f1, m1) = momentum_rate_at(model, q, qd, qdd, body, 2e-4);
    let (f2, m2) = momentum_rate_at(model, q, qd, qdd, body, 1e-4);
    ((4.0 * f2 - f1) / 3.0, (4.0 * m2 - m1) / 3.0)
}

/// [`momentum_rate`] with differences of step `h`.
fn momentum_rate_at(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    body: usize,
    h: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let poses = |s: f64| {
        let qs: Vec<f64> = (0..q.len())
            .map(|i| q[i] + qd[i] * s + 0.5 * qdd[i] * s * s)
            .collect();
        let mut data = Data::new(model);
        forward_kinematics(model, &mut data, &qs);
        data.body_pose
    };
    let omega = |s: f64, b: usize| {
        let (before, now, after) = (poses(s - h), poses(s), poses(s + h));
        let rate = (after[b].rotation.to_rotation_matrix().into_inner()
            - before[b].rotation.to_rotation_matrix().into_inner())
            / (2.0 * h);
        let w = rate
            * now[b]
                .rotation
                .to_rotation_matrix()
                .into_inner()
                .transpose();
        Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)])
    };
    let (before, now, after) = (poses(-h), poses(0.0), poses(h));
    let origin = now[body].translation.vector;
    let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
    for b in distal(model, body) {
        let inertia = &model.bodies[b].inertia;
        let centre = |p: &nalgebra::Isometry3<f64>| (p * Point3::from(inertia.com)).coords;
        let a = (centre(&after[b]) - 2.0 * centre(&now[b]) + centre(&before[b])) / (h * h);
        let f = inertia.mass * (a - model.gravity);
        let r = now[b].rotation.to_rotation_matrix().into_inner();
        let i_world = r * inertia.inertia_com * r.transpose();
        let w = omega(0.0, b);
        let w_dot = (omega(h, b) - omega(-h, b)) / (2.0 * h);
        force += f;
        moment += (centre(&now[b]) - origin).cross(&f) + i_world * w_dot + w.cross(&(i_world * w));
    }
    (force, moment)
}

#[test]
fn in_free_motion_it_reads_minus_the_distal_momentum_rate_under_gravity() {
    // planar2 falling from rest (no torque, no contact); the sensor at each of its two joints.
    for (plant, link) in [
        (PlantKind::Analytic, "link1"),
        (PlantKind::Analytic, "link2"),
        (PlantKind::Rapier, "link2"),
    ] {
        let scene = load_scene(
            "planar2_free_fall",
            &sets(&[&format!("sensors.ft.link=\"{link}\"")]),
        );
        let model = model_of(&scene);
        let body = model.bodies.iter().position(|b| b.name == link).unwrap();
        let trace = run_completed(&scene, plant).trace;
        let mut dynamics = GenericDynamics::new(Arc::new(model.clone()));
        let dt = scene.plant.dt;
        let mut worst: f64 = 0.0;
        for k in [300, 700, 1100] {
            let s = &trace.samples;
            // The q̈ of the state: the model's forward dynamics with no torque (what the analytic
            // plant integrates), or rapier's velocity change over the step that ended there
            // (what its integrator applied).
            let qdd: Vec<f64> = match plant {
                PlantKind::Analytic => {
                    let mut out = DVector::zeros(model.dof());
                    let zero = vec![0.0; model.dof()];
                    assert!(dynamics.forward_dynamics(&s[k].q, &s[k].qd, &zero, &mut out));
                    out.iter().copied().collect()
                }
                PlantKind::Rapier => (0..model.dof())
                    .map(|i| (s[k].qd[i] - s[k - 1].qd[i]) / dt)
                    .collect(),
            };
            let (want_f, want_m) = momentum_rate(&model, &s[k].q, &s[k].qd, &qdd, body);
            let mut data = Data::new(&model);
            forward_kinematics(&model, &mut data, &s[k].q);
            let rotation = data.body_pose[body].rotation;
            let (force, moment) = reading(&s[k]);
            let gap = (rotation * force + want_f)
                .norm()
                .max((rotation * moment + want_m).norm());
            assert!(want_f.norm() > 1.0, "the falling arm accelerates");
            worst = worst.max(gap);
        }
        println!("{plant:?} at {link}: worst gap {worst:e}");
        // The extrapolated differences: truncation ~h⁴ ω⁶ ~1e-9 and rounding ~ε/h² ~1e-8.
        assert!(worst < 1e-6, "{plant:?} at {link}: gap {worst:e}");
    }
}

#[test]
fn force_laws_fed_by_the_tared_sensor_settle_as_ones_fed_the_contact_force() {
    // The SCARA's quill only turns about the vertical, so a tare at rest removes its weight
    // exactly and the tared reading at rest is the contact force: both runs end alike. (The
    // reading also carries the quill's inertial force, −m a, which the laws take for contact;
    // scara3_force_p's stiff inner loop (K_Pi K_F m / M ≫ 1 per period) turns that into an
    // acceleration feedback that diverges at the touch, as it would on a real arm without load
    // compensation, so it is not among these.)
    for name in ["scara3_impedance", "scara3_parallel"] {
        for plant in [PlantKind::Analytic, PlantKind::Rapier] {
            let contact = load_scene(name, &[]);
            let from_ft = load_scene(
                name,
                &sets(&[
                    "sensors.ft.link=\"quill\"",
                    "sensors.ft.tare=true",
                    "controller.force_source=\"ft\"",
                ]),
            );
            let a = run_completed(&contact, plant).trace;
            let b = run_completed(&from_ft, plant).trace;
            let (fa, fb) = (
                a.samples.last().unwrap().force,
                b.samples.last().unwrap().force,
            );
            println!("{name} on {plant:?}: contact-fed {fa:?}, ft-fed {fb:?}");
            assert!(fa.z > 0.1, "{name} on {plant:?} presses");
            // The two approaches differ (the ft-fed law also sees the quill's inertial force),
            // so the runs end at different points of their last ~1e-4 of settling.
            assert!(
                (fa.z - fb.z).abs() < 1e-3 * fa.z,
                "{name} on {plant:?}: {fa:?} vs {fb:?}"
            );
        }
    }
}

#[test]
fn the_panda_pressing_through_its_wrist_sensor_settles_the_sensed_force_on_fd() {
    // scenes/panda_ft_force.toml: the law sees the tared, noisy, biased, delayed reading. Its
    // bias (0.5 N along the sensor's z, which points down with the tool) makes the sensed
    // pressing force 0.5 N less than the true one, so the true force settles on fd + 0.5 N.
    let scene = load_scene("panda_ft_force", &[]);
    let trace = run_completed(&scene, PlantKind::Rapier).trace;
    let touch = trace
        .samples
        .iter()
        .find(|s| s.force.z > 0.0)
        .expect("the tool reaches the cube")
        .t;
    let after: Vec<f64> = trace
        .samples
        .iter()
        .filter(|s| s.t >= touch + 1.0)
        .map(|s| s.force.z)
        .collect();
    let mean = after.iter().sum::<f64>() / after.len() as f64;
    println!("first touch at {touch} s; true force over the last part {mean} N");
    assert!((mean - 5.5).abs() < 0.02 * 5.5, "mean true force {mean}");
    let lost = trace
        .samples
        .iter()
        .filter(|s| s.t >= touch + 0.5 && s.force.z <= 0.0)
        .count();
    assert_eq!(lost, 0, "contact lost after the impact");
}

#[test]
fn a_negative_contact_threshold_is_refused_at_load() {
    let o = common::armlab(&[
        "run",
        "scenes/scara3_force_p.toml",
        "--set",
        "controller.contact_threshold=-1.0",
    ]);
    common::assert_bad_input(&o, "controller.contact_threshold");
}
