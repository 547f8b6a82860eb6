//! Force laws that survive an impact: scenes/panda_cube_press.toml on armlab's default (stiff)
//! contact, with the Panda's effort limits on. The first touch is an impact that bounces the
//! tool off the cube; the force loop's contact-loss handling brings it back at the approach
//! speed and the press settles (docs/interaction_control.md, Impacts).

mod common;

use armlab::record::Sample;
use armlab::scene::PlantKind;
use common::{load_scene, run_completed};

/// The desired force of the scene, N.
const FD: f64 = 5.0;

/// In contact: the cube pushes the tool up (the force on the robot along the top face's
/// outward normal +z is positive).
fn in_contact(s: &Sample) -> bool {
    s.force.z > 0.0
}

#[test]
fn panda_cube_press_settles_on_the_stiff_contact_and_stays_on_it() {
    let sc = load_scene("panda_cube_press", &[]);
    // The scene's own settings: no softer contact, the URDF's effort limits.
    assert!(sc.plant.contact.contact_softness.is_none());
    assert!(sc.robot.actuators.effort_limit.is_on());
    let out = run_completed(&sc, PlantKind::Rapier);
    let samples = &out.trace.samples;
    // First touch: the first sample in contact.
    let first = samples
        .iter()
        .position(in_contact)
        .expect("the tool touches");
    let t0 = samples[first].t;
    let after = &samples[first..];
    let peak = after
        .iter()
        .take_while(|s| s.t < t0 + 0.05)
        .map(|s| s.force.z)
        .fold(0.0f64, f64::max);
    let losses: Vec<f64> = after
        .windows(2)
        .filter(|w| in_contact(&w[0]) && !in_contact(&w[1]))
        .map(|w| w[1].t - t0)
        .collect();
    let settled = after
        .iter()
        .rev()
        .find(|s| (s.force.z - FD).abs() > 0.01 * FD)
        .map_or(0.0, |s| s.t - t0);
    println!(
        "panda_cube_press: first touch at {t0:.3} s, peak {peak:.1} N, contact lost at {losses:?} s after it, within 1 % of f_d from {settled:.3} s after it"
    );
    // The impact did bounce the tool (the handling was needed) ...
    assert!(
        !losses.is_empty() && peak > 10.0 * FD,
        "{losses:?}, {peak} N"
    );
    // ... and from 0.5 s after the first touch the contact holds ...
    for s in after.iter().filter(|s| s.t >= t0 + 0.5) {
        assert!(in_contact(s), "contact lost at t = {} s", s.t);
    }
    // ... and from 1 s after it the force is within 1 % of f_d.
    for s in after.iter().filter(|s| s.t >= t0 + 1.0) {
        assert!(
            (s.force.z - FD).abs() <= 0.01 * FD,
            "f_z = {} N at t = {} s",
            s.force.z,
            s.t
        );
    }
    let controller = &out.summary.extra["controller"];
    assert_eq!(controller["contact_losses"], losses.len());
}
