//! A [`Model`] as a rapier multibody: a fixed base body at the URDF root, one dynamic body per
//! model body with the URDF's mass properties, one multibody joint per model joint, and the
//! collision geometry as massless colliders.

use super::convert::{iso_to_pose, mat_to_glam, vec_to_glam};
use super::objects::robot_groups;
use super::shapes::robot_collision_shapes;
use super::EngineError;
use crate::multibody::{JointKind, Model};
use nalgebra::{Isometry3, Vector3};
use rapier3d_f64::dynamics::{
    CoefficientCombineRule, GenericJointBuilder, JointAxesMask, JointAxis, MultibodyIndex,
    RigidBodyBuilder, RigidBodyHandle,
};
use rapier3d_f64::geometry::{ColliderBuilder, ColliderHandle};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::parry::mass_properties::MassProperties;
use rapier3d_f64::pipeline::PhysicsWorld;

/// `Collider::user_data` of the colliders on the robot's moving bodies (the ones whose contacts
/// are the robot's contact force) is this plus the body's index in the model; base colliders
/// keep 0 and objects have tags from `1 << 64`.
pub const MOVING_ROBOT_COLLIDER: u128 = 1 << 32;

/// The model body a collider's `user_data` says it is attached to, if it is on a moving body.
pub fn moving_robot_body(user_data: u128) -> Option<usize> {
    let body = user_data.checked_sub(MOVING_ROBOT_COLLIDER)?;
    if body < MOVING_ROBOT_COLLIDER {
        usize::try_from(body).ok()
    } else {
        None
    }
}

/// Friction coefficient of the robot's colliders, combined by multiplication (which takes
/// precedence over the objects' averaging), so that an object's `friction` is exactly the
/// friction coefficient between it and the robot.
const ROBOT_FRICTION: f64 = 1.0;

/// The rapier handles of the arm.
#[derive(Debug, Clone)]
pub struct RobotBodies {
    /// The fixed body of the URDF root link (and the links fixed to it).
    pub base: RigidBodyHandle,
    /// `links[i]` is the body of `model.bodies[i]`.
    pub links: Vec<RigidBodyHandle>,
    /// Index of the arm's multibody in the joint set (stable: the topology never changes).
    pub multibody: MultibodyIndex,
    /// `dof[i]`: index of `q[i]` in the multibody's generalized coordinates.
    pub dof: Vec<usize>,
    /// Index of `q[i]` in rapier's spatial coordinate layout of its joint (LinX = 0, AngX = 3).
    pub axis_slot: Vec<usize>,
    /// Colliders skipped (unsupported or unreadable meshes), one line each.
    pub warnings: Vec<String>,
}

/// Minimal rotation taking +x (rapier's free joint axis) onto `axis`.
fn axis_frame(axis: &Vector3<f64>) -> Rotation {
    Rotation::from_rotation_arc(Vector::X, vec_to_glam(&axis.normalize()))
}

/// Builds the arm into `world` with its base frame (URDF root link) at `base`, at q = 0.
/// `colliders = false` leaves the collision geometry out of the world (it is still read, so that
/// its warnings are the same): with no world objects the robot can touch nothing (its links never
/// collide with each other or the base), and colliders would only cost their broad-phase and
/// pose updates every step.
pub fn insert(
    model: &Model,
    base: &Isometry3<f64>,
    world: &mut PhysicsWorld,
    colliders: bool,
) -> Result<RobotBodies, EngineError> {
    let bad = |element: String, reason: String| EngineError::BadRobot {
        robot: model.name.clone(),
        element,
        reason,
    };
    let n = model.dof();
    if model.bodies.len() != n || model.topological_order.len() != n {
        return Err(bad(
            "model".into(),
            format!(
                "{} joints, {} bodies and {} entries in topological_order must agree",
                n,
                model.bodies.len(),
                model.topological_order.len()
            ),
        ));
    }
    if n == 0 {
        return Err(bad("model".into(), "has no movable joint".into()));
    }

    // Body poses at q = 0 (every joint motion is the identity there).
    let mut pose: Vec<Isometry3<f64>> = vec![Isometry3::identity(); n];
    for &i in &model.topological_order {
        let j = &model.joints[i];
        pose[i] = match j.parent {
            Some(p) => pose[p] * j.placement,
            None => j.placement,
        };
    }

    let base_body = world.insert_body(RigidBodyBuilder::fixed().pose(iso_to_pose(base)));
    let mut links = vec![base_body; n];
    for &i in &model.topological_order {
        let inertia = &model.bodies[i].inertia;
        // URDF inertials: mass, COM and inertia about the COM in the body frame.
        let mprops = MassProperties::with_inertia_matrix(
            vec_to_glam(&inertia.com),
            inertia.mass,
            mat_to_glam(&inertia.inertia_com),
        );
        links[i] = world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(iso_to_pose(&(base * pose[i])))
                .additional_mass_properties(mprops)
                // A held arm is at rest: it must keep being simulated, not put to sleep.
                .can_sleep(false),
        );
    }

    let mut axis_slot = vec![0; n];
    for &i in &model.topological_order {
        let j = &model.joints[i];
        let parent = j.parent.map_or(base_body, |p| links[p]);
        let frame = axis_frame(&j.axis);
        let (locked, free_axis, slot) = match j.kind {
            JointKind::Revolute => (JointAxesMask::LOCKED_REVOLUTE_AXES, JointAxis::AngX, 3),
            JointKind::Prismatic => (JointAxesMask::LOCKED_PRISMATIC_AXES, JointAxis::LinX, 0),
        };
        axis_slot[i] = slot;
        // Parent side: the URDF placement, turned so that x is the joint axis; child side: the
        // body frame is the joint frame, turned the same way.
        let mut builder = GenericJointBuilder::new(locked)
            .local_frame1(iso_to_pose(&j.placement) * Pose::from_rotation(frame))
            .local_frame2(Pose::from_rotation(frame))
            .contacts_enabled(false);
        if has_enforceable_limits(j.kind, j.lower, j.upper) {
            builder = builder.limits(free_axis, [j.lower, j.upper]);
        }
        world
            .insert_multibody_joint(parent, links[i], builder.build())
            .ok_or_else(|| {
                bad(
                    format!("joint '{}'", j.name),
                    "rapier refused the multibody joint".into(),
                )
            })?;
    }

    let (shapes, warnings) = robot_collision_shapes(model)?;
    if colliders {
        for s in shapes {
            let (parent, tag) = match s.body {
                Some(b) => (links[b], MOVING_ROBOT_COLLIDER + b as u128),
                None => (base_body, 0),
            };
            let collider = ColliderBuilder::new(s.shape)
                .position(iso_to_pose(&s.pose))
                // The URDF inertials are the whole mass: colliders add none.
                .density(0.0)
                .friction(ROBOT_FRICTION)
                .friction_combine_rule(CoefficientCombineRule::Multiply)
                .collision_groups(robot_groups())
                .user_data(tag);
            let _: ColliderHandle = world.insert_collider(collider, Some(parent));
        }
    }

    // The multibody starts with a free root; forward kinematics turns it into the fixed base
    // and removes the root's six DoFs, after which the DoF indices below are final.
    let link0 = *world
        .multibody_joints
        .rigid_body_link(links[model.topological_order[0]])
        .ok_or_else(|| bad("model".into(), "no multibody was created".into()))?;
    let multibody = link0.multibody;
    let mb = world
        .multibody_joints
        .get_multibody_mut(multibody)
        .ok_or_else(|| bad("model".into(), "no multibody was created".into()))?;
    mb.forward_kinematics(&world.bodies, true);
    mb.update_rigid_bodies(&mut world.bodies, true);
    if mb.ndofs() != n {
        return Err(bad(
            "model".into(),
            format!("the multibody has {} DoFs, expected {n}", mb.ndofs()),
        ));
    }
    let mut dof = vec![0; n];
    for (i, handle) in links.iter().enumerate() {
        let id = world
            .multibody_joints
            .rigid_body_link(*handle)
            .ok_or_else(|| {
                bad(
                    format!("body '{}'", model.bodies[i].name),
                    "not in the multibody".into(),
                )
            })?;
        if id.multibody != multibody {
            return Err(bad(
                format!("body '{}'", model.bodies[i].name),
                "not attached to the base's multibody".into(),
            ));
        }
        let mb = world
            .multibody_joints
            .get_multibody(multibody)
            .ok_or_else(|| bad("model".into(), "multibody vanished".into()))?;
        dof[i] = mb
            .link(id.id)
            .ok_or_else(|| {
                bad(
                    format!("body '{}'", model.bodies[i].name),
                    "link vanished".into(),
                )
            })?
            .assembly_id();
    }
    // Viscous joint friction is the URDF's damping and nothing else (rapier's default is 0.1 on
    // every angular DoF). Coulomb friction is the URDF's `friction`: rapier's per-DoF dry
    // friction, a velocity constraint towards zero joint velocity whose impulse is bounded by
    // friction · dt (a zero-velocity motor of that maximum force, MuJoCo's frictionloss).
    if let Some(mb) = world.multibody_joints.get_multibody_mut(multibody) {
        for (i, j) in model.joints.iter().enumerate() {
            mb.damping_mut()[dof[i]] = j.damping;
            mb.frictions_mut()[dof[i]] = j.friction;
        }
    }

    Ok(RobotBodies {
        base: base_body,
        links,
        multibody,
        dof,
        axis_slot,
        warnings,
    })
}

/// Finite URDF limits are enforced, except for revolute ranges of a full turn or more: rapier
/// derives the angle from the relative rotation, so such a range cannot be told from no limit.
pub fn has_enforceable_limits(kind: JointKind, lower: f64, upper: f64) -> bool {
    if !(lower.is_finite() && upper.is_finite() && lower <= upper) {
        return false;
    }
    match kind {
        JointKind::Revolute => upper - lower < 2.0 * std::f64::consts::PI,
        JointKind::Prismatic => true,
    }
}
