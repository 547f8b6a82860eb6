//! Seed 002 §II.5 on the full arm: scenes/rpr3_joint_pid.toml steps rpr3's joint 3 under PID
//! (joints 1 and 2 held by a stiff PD) on both plants, and the run must follow the linear
//! prediction of `lti::joint_model` within what the linearisation and the sampled controller allow.

mod common;

use armlab::lti::joint_model::{JointLaw, JointPlant};
use armlab::scene::{PlantKind, Scene};
use common::{crate_path, robot};

const JOINT: usize = 2;

fn step_against_prediction(kind: PlantKind) {
    let scene = Scene::load(&crate_path("scenes/rpr3_joint_pid.toml"), &[]).unwrap();
    let model = robot("rpr3");
    let q0 = scene.robot.q0.clone();
    let step = scene.reference.target.as_ref().unwrap()[JOINT] - q0[JOINT];
    let gain = |v: &Option<armlab::config::PerAxis>| v.as_ref().unwrap().resolve(3).unwrap()[JOINT];
    let c = &scene.controller;
    let law = JointLaw::Pid {
        kp: gain(&c.kp),
        kd: gain(&c.kd),
        ki: gain(
            &c.table::<armlab::scene::PidConfig>("pid")
                .unwrap()
                .unwrap()
                .ki,
        ),
    };
    let plant = JointPlant::new(&model, JOINT, &q0).unwrap();
    let pred = plant.hold_step(law, step).unwrap();
    let out = common::kept_run(&scene, kind).unwrap();
    assert_eq!(out.summary.status, "completed");
    let samples = &out.trace.samples;

    let (mut gap, mut lo, mut hi) = (0.0f64, 0.0f64, 0.0f64);
    for s in samples {
        let d = s.q[JOINT] - q0[JOINT];
        lo = lo.min(d);
        hi = hi.max(d);
        gap = gap.max((d - pred.deviation(s.t).unwrap()).abs());
    }
    // The linearisation error: the neglected part of g3 over the visited range, ρ, and the
    // zero-order hold's largest torque change per step, Δτ, both torque disturbances at the joint;
    // the load loop turns a disturbance bounded by w into at most ‖h‖₁ w. 1e-4 rad for the held
    // joints' coupling (they move by under 1 mm).
    let rho = plant.gravity_remainder(&model, lo, hi);
    let applied = &samples[..samples.len() - 1];
    let dtau = applied
        .windows(2)
        .map(|w| (w[1].tau[JOINT] - w[0].tau[JOINT]).abs())
        .fold(0.0, f64::max);
    let bound = pred.load_l1_norm * (rho + dtau) + 1e-4;
    eprintln!("{kind:?}: gap {gap:.3e}, rho {rho:.3e}, dtau {dtau:.3e}, bound {bound:.3e}");
    assert!(gap <= bound, "{kind:?}: gap {gap} > bound {bound}");
    // The step is large enough that the comparison means something: the peak deviation is about
    // twice the step (gravity's load adds to it) and the gap is below 2 % of it.
    assert!(hi > 1.5 * step, "{hi}");
    assert!(gap < 0.02 * hi, "{gap}");
    // PID removes the steady-state error to the step and to gravity.
    let last = samples.last().unwrap();
    assert!((last.q_ref[JOINT] - last.q[JOINT]).abs() < 1e-6);
}

#[test]
fn rpr3_joint3_step_follows_the_linear_prediction_on_rapier() {
    step_against_prediction(PlantKind::Rapier);
}

#[test]
fn rpr3_joint3_step_follows_the_linear_prediction_on_the_analytic_plant() {
    step_against_prediction(PlantKind::Analytic);
}
