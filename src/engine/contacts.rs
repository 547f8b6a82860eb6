//! Contact forces on the robot from the impulses of the last step.
//!
//! rapier stores, per solver contact, the normal impulse applied to the pair's first body along
//! −n (n: the manifold normal, outward from collider 1) and two friction impulses along a tangent
//! basis that is a fixed function of that direction (`OrthonormalBasis::orthonormal_vector`, then
//! the cross product). Both are totals over the step's substeps, so impulse / dt is the mean
//! force of the step. The unit test below checks the reconstruction on a box held by friction on
//! a slope, where the contact force must equal −m g. Per-point friction impulses exist with the
//! Coulomb friction model, which rapier always uses for multibody contacts and which
//! [`super::RapierWorld`] selects for every contact.

use super::convert::vec_from_glam;
use nalgebra::Vector3;
use rapier3d_f64::geometry::{ColliderHandle, ContactManifold};
use rapier3d_f64::math::Vector;
use rapier3d_f64::pipeline::PhysicsWorld;
use rapier3d_f64::utils::OrthonormalBasis;

/// One contact point on the robot, for the viewer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPoint {
    /// World position of the contact (midpoint of the two surface points), m.
    pub point: Vector3<f64>,
    /// Force the environment exerts on the robot at this point, world frame, N.
    pub force: Vector3<f64>,
    /// The scene object (its index in `[[objects]]`) the robot touches here, where known.
    pub object: Option<usize>,
    /// The robot body (index into the model's bodies) the force acts on, where known.
    pub body: Option<usize>,
}

/// Impulse applied to the manifold's first body by its solver contact `k`, world frame.
fn impulse_on_first(manifold: &ContactManifold, contact_id: usize) -> Option<Vector> {
    let data = &manifold.points.get(contact_id)?.data;
    let dir1 = -manifold.data.normal;
    let t1 = dir1.orthonormal_vector();
    let t2 = dir1.cross(t1);
    Some(dir1 * data.impulse + t1 * data.tangent_impulse[0] + t2 * data.tangent_impulse[1])
}

/// Every solver contact of the last step between a collider for which `on_robot` holds and one
/// for which it does not, with the force on the robot's side.
pub fn robot_contacts(
    world: &PhysicsWorld,
    dt: f64,
    on_robot: impl Fn(ColliderHandle) -> bool,
) -> Vec<ContactPoint> {
    let mut out = Vec::new();
    robot_contacts_into(world, dt, on_robot, |_| None, |_| None, &mut out);
    out
}

/// [`robot_contacts`] written into `out` (cleared first; no allocation once it has the capacity).
/// `object_of` names the scene object a collider belongs to, where it does, and `body_of` the
/// robot body a robot collider is attached to.
pub fn robot_contacts_into(
    world: &PhysicsWorld,
    dt: f64,
    on_robot: impl Fn(ColliderHandle) -> bool,
    object_of: impl Fn(ColliderHandle) -> Option<usize>,
    body_of: impl Fn(ColliderHandle) -> Option<usize>,
    out: &mut Vec<ContactPoint>,
) {
    out.clear();
    for pair in world.narrow_phase.contact_pairs() {
        let (sign, robot, other) = match (on_robot(pair.collider1), on_robot(pair.collider2)) {
            (true, false) => (1.0, pair.collider1, pair.collider2),
            (false, true) => (-1.0, pair.collider2, pair.collider1),
            _ => continue,
        };
        let object = object_of(other);
        let body = body_of(robot);
        for manifold in pair.solver_manifolds() {
            for sc in &manifold.data.solver_contacts {
                let id = sc.contact_indices()[0] as usize;
                let Some(impulse) = impulse_on_first(manifold, id) else {
                    continue;
                };
                let (p1, p2) = manifold.data.solver_contact_world_points(sc, &world.bodies);
                out.push(ContactPoint {
                    point: vec_from_glam((p1 + p2) * 0.5),
                    force: vec_from_glam(impulse) * (sign / dt),
                    object,
                    body,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rapier3d_f64::dynamics::{FrictionModel, RigidBodyBuilder};
    use rapier3d_f64::geometry::ColliderBuilder;
    use rapier3d_f64::math::{Pose, Rotation};

    #[test]
    fn friction_and_normal_impulses_balance_gravity_on_a_slope() {
        let mut world = PhysicsWorld {
            gravity: Vector::new(0.0, 0.0, -9.81),
            ..Default::default()
        };
        let dt = 1e-3;
        world.integration_parameters.dt = dt;
        // Per-point Coulomb friction, as rapier always uses for multibody contacts (the default
        // "simplified" model keeps one friction impulse per manifold, not per point).
        world.integration_parameters.friction_model = FrictionModel::Coulomb;
        // A 20° slope about an oblique axis so that both tangent directions carry friction.
        let tilt = Rotation::from_axis_angle(Vector::new(1.0, 1.0, 0.0).normalize(), 0.35);
        let ground = world.insert_body(RigidBodyBuilder::fixed().pose(Pose::from_rotation(tilt)));
        world.insert_collider(
            ColliderBuilder::cuboid(2.0, 2.0, 0.1).friction(1.0),
            Some(ground),
        );
        let up = tilt * Vector::Z;
        let cube = world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(Pose::from_parts(up * 0.2, tilt))
                .can_sleep(false),
        );
        let mass = 2.0;
        let cube_collider = world.insert_collider(
            ColliderBuilder::cuboid(0.1, 0.1, 0.1)
                .mass(mass)
                .friction(1.0),
            Some(cube),
        );
        for _ in 0..2000 {
            world.step();
        }
        let f: Vector3<f64> = robot_contacts(&world, dt, |h| h == cube_collider)
            .iter()
            .map(|c| c.force)
            .sum();
        let expected = Vector3::new(0.0, 0.0, mass * 9.81);
        // At rest on the slope the contact force is exactly the weight; solver residue of a
        // resting contact is far below 0.1 %.
        assert!(
            (f - expected).norm() < 1e-3 * expected.norm(),
            "contact force {f} vs {expected}"
        );
        // And it has a real friction share (tan 20° of the normal force).
        let n = vec_from_glam(up);
        let tangential = (f - n * n.dot(&f)).norm();
        assert!(tangential > 0.3 * f.norm(), "friction share {tangential}");
    }
}
