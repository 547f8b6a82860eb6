//! Contact probes: scara3's tool pressed straight down with a known force on the rigid wall, on
//! a cube resting on a table, and on spring plates, to measure what rapier's contact does with a
//! set of [`SolverSettings`] (docs/contact.md; tests/contact_fidelity.rs and the report's contact
//! section use them). The geometry is that of the shipped scenes: the tool over (0.645, 0.373)
//! for the wall, the cube of scenes/scara3_cube_press.toml.

use super::{EngineError, RapierWorld, SolverSettings, WorldObject};
use crate::multibody::Model;
use nalgebra::{Isometry3, Vector3};
use std::time::Instant;

/// scara3's quill weight (0.1 kg): τ3 = push − weight makes the total downward force `push`.
const QUILL_WEIGHT: f64 = 0.1 * crate::multibody::STANDARD_GRAVITY;
/// scara3's tool tip is at z = 0.75 − q3.
const TIP_AT_Q3_ZERO: f64 = 0.75;
/// The wall and plate surface of the interaction scenes, m.
pub const SURFACE_Z: f64 = 0.25;
const WALL_Q12: [f64; 2] = [0.0, 1.2];
/// scenes/scara3_cube_press.toml's arm pose over the cube.
const CUBE_Q12: [f64; 2] = [1.0552023205488061, 1.1796482834888409];
const CUBE_CENTER: [f64; 3] = [0.0, 0.75, 0.55];
const CUBE_SIZE: f64 = 0.1;
/// Steps at the end of a press over which ripple, contact and time are measured (1 s at 1 ms).
const TAIL_STEPS: usize = 1000;

/// What one press measured at its end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Press {
    /// Depth of the tool tip past the surface it presses (m; > 0 inside).
    pub depth: f64,
    /// Normal contact force on the robot at the end, N.
    pub force: f64,
    /// Peak-to-peak of the normal force over the tail, divided by its mean.
    pub ripple: f64,
    /// Steps of the tail without contact force.
    pub lost_steps: usize,
    /// Mean wall-clock time of one step over the tail, s (only a rough figure: criterion's
    /// benches/engine.rs measures the step).
    pub step_seconds: f64,
}

fn spring_wall(stiffness: Option<f64>, damping: f64) -> WorldObject {
    WorldObject::Wall {
        point: Vector3::new(0.645, 0.373, SURFACE_Z),
        normal: Vector3::z_axis(),
        size: [0.4, 0.4],
        stiffness,
        damping,
        friction: 0.8,
    }
}

fn cube_objects() -> [WorldObject; 2] {
    [
        WorldObject::Table {
            top_center: Vector3::new(CUBE_CENTER[0], CUBE_CENTER[1], 0.5),
            size: Vector3::new(0.5, 0.5, 0.5),
            friction: 0.5,
        },
        WorldObject::Cube {
            center: Vector3::from(CUBE_CENTER),
            size: CUBE_SIZE,
            mass: 0.2,
            friction: 0.5,
        },
    ]
}

/// Where a press starts: the objects, the arm's first two joints, the tool tip's height.
struct Setup<'a> {
    objects: &'a [WorldObject],
    q12: [f64; 2],
    tip_z: f64,
}

/// Presses for `seconds` from `setup`; `surface` gives the pressed surface's height from the
/// world after the press.
fn press(
    scara3: &Model,
    setup: Setup,
    push: f64,
    seconds: f64,
    settings: SolverSettings,
    surface: impl Fn(&RapierWorld) -> f64,
) -> Result<Press, EngineError> {
    let dt = 1e-3;
    let mut world =
        RapierWorld::with_settings(scara3, Isometry3::identity(), setup.objects, dt, settings)?;
    let [q1, q2] = setup.q12;
    world.set_state(&[q1, q2, TIP_AT_Q3_ZERO - setup.tip_z], &[0.0; 3]);
    let tau = [0.0, 0.0, push - QUILL_WEIGHT];
    let steps = ((seconds / dt).round() as usize).max(TAIL_STEPS);
    let (mut fmin, mut fmax, mut fsum) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
    let (mut lost_steps, mut timed) = (0, 0.0);
    for k in 0..steps {
        let t0 = Instant::now();
        world.step(&tau);
        if k >= steps - TAIL_STEPS {
            timed += t0.elapsed().as_secs_f64();
            let f = world.contact_force_on_robot().z;
            fmin = fmin.min(f);
            fmax = fmax.max(f);
            fsum += f;
            if f <= 0.0 {
                lost_steps += 1;
            }
        }
    }
    let tip = TIP_AT_Q3_ZERO - world.q()[2];
    let mean = fsum / TAIL_STEPS as f64;
    Ok(Press {
        depth: surface(&world) - tip,
        force: world.contact_force_on_robot().z,
        ripple: (fmax - fmin) / mean.abs().max(f64::MIN_POSITIVE),
        lost_steps,
        step_seconds: timed / TAIL_STEPS as f64,
    })
}

/// The tool on the rigid wall at z = 0.25 with a total downward force `push` (N), 1.5 s.
pub fn press_rigid_wall(
    scara3: &Model,
    settings: SolverSettings,
    push: f64,
) -> Result<Press, EngineError> {
    press(
        scara3,
        Setup {
            objects: &[spring_wall(None, 0.0)],
            q12: WALL_Q12,
            tip_z: SURFACE_Z + 1e-3,
        },
        push,
        1.5,
        settings,
        |_| SURFACE_Z,
    )
}

/// The tool on the 0.2 kg cube resting on the table, 1.5 s; the depth is into the cube's top
/// face as it is at the end (the cube's own sinking into the table is not counted).
pub fn press_cube(
    scara3: &Model,
    settings: SolverSettings,
    push: f64,
) -> Result<Press, EngineError> {
    press(
        scara3,
        Setup {
            objects: &cube_objects(),
            q12: CUBE_Q12,
            tip_z: CUBE_CENTER[2] + CUBE_SIZE / 2.0 + 1e-3,
        },
        push,
        1.5,
        settings,
        |w| w.object_position(1).z + CUBE_SIZE / 2.0,
    )
}

/// The tool on a spring plate of stiffness `k` (N/m), pushed about 5 cm deep (0.05 k N, at
/// least 0.05 N, at most 5 N) with the plate's damping near critical for plate and quill; starts
/// at the predicted depth and lasts 8 s below K = 50 N/m (slow modes), 3 s above. The depth is
/// past the plate's rest surface.
pub fn press_plate(scara3: &Model, settings: SolverSettings, k: f64) -> Result<Press, EngineError> {
    let push = (0.05 * k).clamp(0.05, 5.0);
    let damping = 2.0 * (k * 0.2).sqrt();
    press(
        scara3,
        Setup {
            objects: &[spring_wall(Some(k), damping)],
            q12: WALL_Q12,
            tip_z: SURFACE_Z - push / k,
        },
        push,
        if k < 50.0 { 8.0 } else { 3.0 },
        settings,
        |_| SURFACE_Z,
    )
}

/// Penetration per newton: the slope of depth against force between two presses.
pub fn compliance(low: &Press, high: &Press) -> f64 {
    (high.depth - low.depth) / (high.force - low.force)
}
