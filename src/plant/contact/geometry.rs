//! Where the robot touches the objects: the robot's collision shapes (as the rapier world builds
//! them, [`crate::engine::shapes::robot_collision_shapes`]) placed by forward kinematics, against
//! the static objects' shapes, with parry's contact manifolds; and the generalised force
//! τ_ext = Σ J_p(body, point)ᵀ f of the forces the law gives at the manifolds' points.
//!
//! - A rigid wall or a table is the box the rapier world collides ([`crate::engine::objects::
//!   collider_box`]); a pair's points are parry's convex–convex manifold (several points where the
//!   shapes touch along a face: four for scara3's quill flat on a wall).
//! - A rigid object's stiffness is per pair (robot shape–object), spread over that manifold's
//!   points.
//! - A spring-mounted plate is a massless rigid plate on its spring: the points are the vertices
//!   of every robot shape's support feature towards the plate (parry's polygonal feature map)
//!   that lie behind the rest surface and over the plate's face, with their depth along the
//!   plate's normal; the plate is pushed in to the compression x where their surface forces
//!   balance the spring (the plate's `contact_stiffness` spread over all its points, in series
//!   with the spring), so a shape the plate has moved away from carries nothing (the Panda's hand
//!   behind its fingertips). The plate's thickness plays no part: a soft plate may be pressed in
//!   further than the rapier plate is thick.
//!
//! Nothing here keeps state between calls (every manifold starts empty), so the contact force is
//! a function of (q, q̇) alone, as the integrator needs, and nothing allocates once the buffers
//! have grown to the largest manifold.

use super::law::{plate_compression, ContactLaw, NormalLaw};
use crate::engine::convert::{iso_to_pose, vec_from_glam, vec_to_glam};
use crate::engine::shapes::RobotShape;
use crate::kinematics::jacobian::add_point_force_torques;
use crate::multibody::{Data, Model};
use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d_f64::parry::query::{
    ContactManifold, DefaultQueryDispatcher, PersistentQueryDispatcher,
};
use rapier3d_f64::parry::shape::{PolygonalFeature, SharedShape};

use crate::plant::free_body::{self, FreeBody, STATE_LEN};

/// The shape of a static object as the contact sees it.
#[derive(Clone)]
pub enum ObjectGeometry {
    /// A fixed box (a rigid wall's plate, a table).
    Box {
        /// The box.
        shape: SharedShape,
        /// World pose of its centre.
        pose: Isometry3<f64>,
    },
    /// A spring-mounted plate: its wall frame (x along the outward normal, origin on the rest
    /// surface) and the half extents of its face along the frame's y and z.
    Plate {
        /// The wall frame in the world.
        frame: Isometry3<f64>,
        /// Half width and half height, m.
        half: [f64; 2],
    },
}

impl std::fmt::Debug for ObjectGeometry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ObjectGeometry::Box { pose, .. } => f.debug_struct("Box").field("pose", pose).finish(),
            ObjectGeometry::Plate { frame, half } => f
                .debug_struct("Plate")
                .field("frame", frame)
                .field("half", half)
                .finish(),
        }
    }
}

/// A static object the robot can touch.
#[derive(Debug, Clone)]
pub struct ContactObject {
    /// The object's index in the scene's `[[objects]]`.
    pub object: usize,
    /// Its shape.
    pub geometry: ObjectGeometry,
    /// The pair's law (the same for every robot shape).
    pub law: ContactLaw,
}

/// A cube, a free rigid body of the analytic ODE: its shape, mass properties, initial state and
/// the laws of its pairs.
#[derive(Debug, Clone)]
pub struct FreeCube {
    /// The object's index in the scene.
    pub object: usize,
    /// Half its edge, m.
    pub half: f64,
    /// Its mass and inertia.
    pub body: FreeBody,
    /// Its state block at t = 0 ([`free_body::pack`]).
    pub initial: [f64; STATE_LEN],
    /// The law between the robot and the cube (the cube's keys).
    pub law: ContactLaw,
    /// The law between the cube and each static object, in [`ContactModel::objects`] order
    /// (`None` for a spring plate, which a cube does not touch).
    pub object_laws: Vec<Option<ContactLaw>>,
}

/// One contact point at the state of the last [`ContactModel::evaluate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSample {
    /// The object's index in the scene.
    pub object: usize,
    /// The model body touched.
    pub body: usize,
    /// The point on the robot's surface, world frame, m.
    pub point: Vector3<f64>,
    /// Unit normal from the object into the robot, world frame.
    pub normal: Vector3<f64>,
    /// Penetration (compression, for a plate), m.
    pub depth: f64,
    /// Force of the object on the robot there, world frame, N.
    pub force: Vector3<f64>,
}

/// A penetrating point before the law is applied.
#[derive(Debug, Clone, Copy)]
struct Touch {
    /// On the robot's surface, world frame.
    point: Vector3<f64>,
    /// Unit, from the object into the robot, world frame.
    normal: Vector3<f64>,
    depth: f64,
    body: usize,
    /// Points of the manifold (one robot shape against the object) this one belongs to.
    points: usize,
    /// The point in the robot's base frame.
    p_base: Vector3<f64>,
    /// Its velocity, world frame.
    velocity: Vector3<f64>,
}

/// Largest manifold a convex pair gives (a face clipped by a face: up to eight points), the
/// buffers' initial room per pair.
const POINTS_PER_PAIR: usize = 8;

/// The robot's shapes against the objects; see the module documentation.
pub struct ContactModel {
    shapes: Vec<RobotShape>,
    objects: Vec<ContactObject>,
    cubes: Vec<FreeCube>,
    cube_shapes: Vec<SharedShape>,
    /// Force and torque (about its centre) on each cube at the last evaluation, world frame.
    wrenches: Vec<(Vector3<f64>, Vector3<f64>)>,
    manifold: ContactManifold<(), ()>,
    feature: PolygonalFeature,
    /// One object's points, every robot shape's.
    pair: Vec<Touch>,
    points: Vec<ContactSample>,
    object_forces: Vec<Vector3<f64>>,
    compression: Vec<f64>,
}

impl ContactModel {
    /// The shapes on moving bodies of `shapes` (base geometry cannot move, so its contacts are
    /// not the robot's) against `objects`; `n_objects` is the scene's object count.
    pub fn new(
        shapes: Vec<RobotShape>,
        objects: Vec<ContactObject>,
        cubes: Vec<FreeCube>,
        n_objects: usize,
    ) -> Self {
        let shapes: Vec<RobotShape> = shapes.into_iter().filter(|s| s.body.is_some()).collect();
        let mut manifold = ContactManifold::new();
        manifold.points.reserve(2 * POINTS_PER_PAIR);
        let room = (shapes.len() * (objects.len() + cubes.len())).max(1) * POINTS_PER_PAIR;
        let shapes_room = (shapes.len() + cubes.len()).max(1) * POINTS_PER_PAIR;
        let cube_shapes = cubes
            .iter()
            .map(|c| SharedShape::cuboid(c.half, c.half, c.half))
            .collect();
        Self {
            shapes,
            objects,
            wrenches: vec![(Vector3::zeros(), Vector3::zeros()); cubes.len()],
            cubes,
            cube_shapes,
            manifold,
            feature: PolygonalFeature::default(),
            pair: Vec::with_capacity(shapes_room),
            points: Vec::with_capacity(room),
            object_forces: vec![Vector3::zeros(); n_objects],
            compression: vec![0.0; n_objects],
        }
    }

    /// The objects, in the order given.
    pub fn objects(&self) -> &[ContactObject] {
        &self.objects
    }

    /// The free cubes, in the order of their state blocks.
    pub fn cubes(&self) -> &[FreeCube] {
        &self.cubes
    }

    /// The wrench (force, torque about the centre; world, N and N m) of the contacts on each
    /// cube at the last evaluation.
    pub fn wrenches(&self) -> &[(Vector3<f64>, Vector3<f64>)] {
        &self.wrenches
    }

    /// The contact points of the last evaluation.
    pub fn points(&self) -> &[ContactSample] {
        &self.points
    }

    /// Each scene object's force on the robot at the last evaluation (world, N).
    pub fn object_forces(&self) -> &[Vector3<f64>] {
        &self.object_forces
    }

    /// The compression x of spring plate `object` at the last evaluation (k x is the spring's
    /// force), m; zero untouched.
    pub fn compression(&self, object: usize) -> f64 {
        self.compression.get(object).copied().unwrap_or(0.0)
    }

    /// The contact forces at the state whose forward kinematics `data` holds (robot placed by
    /// `base`), joint velocities `qd` and the cubes' state blocks `free` (one [`STATE_LEN`]
    /// block per cube): adds τ_ext = Σ J_pᵀ f to `tau` (one per joint), sets the cubes'
    /// [`ContactModel::wrenches`] and returns the total force on the robot (world, N).
    pub fn evaluate(
        &mut self,
        model: &Model,
        data: &Data,
        base: &Isometry3<f64>,
        qd: &[f64],
        free: &[f64],
        tau: &mut [f64],
    ) -> Vector3<f64> {
        let Self {
            shapes,
            objects,
            cubes,
            cube_shapes,
            wrenches,
            manifold,
            feature,
            pair,
            points,
            object_forces,
            compression,
        } = self;
        points.clear();
        object_forces.fill(Vector3::zeros());
        compression.fill(0.0);
        let mut total = Vector3::zeros();
        let base_rotation_inverse = base.rotation.inverse();
        wrenches.fill((Vector3::zeros(), Vector3::zeros()));
        // The cubes against the static objects: forces on the cubes only.
        for (c, cube) in cubes.iter().enumerate() {
            let y = &free[c * STATE_LEN..(c + 1) * STATE_LEN];
            let pose = free_body::pose(y);
            for (object, law) in objects.iter().zip(&cube.object_laws) {
                let (Some(law), ObjectGeometry::Box { .. }) = (law, &object.geometry) else {
                    continue;
                };
                pair.clear();
                collide(
                    &cube_shapes[c],
                    &pose,
                    &object.geometry,
                    manifold,
                    feature,
                    pair,
                );
                let n = pair.len();
                for p in pair.iter() {
                    let v = free_body::point_velocity(y, &p.point);
                    let f = law.point_force(n, &p.normal, p.depth, &v);
                    let (force, torque) = &mut wrenches[c];
                    free_body::add_point_force(y, &p.point, &f, force, torque);
                }
            }
        }
        // The robot against each cube: equal and opposite forces.
        for (c, cube) in cubes.iter().enumerate() {
            let y = &free[c * STATE_LEN..(c + 1) * STATE_LEN];
            let geometry = ObjectGeometry::Box {
                shape: cube_shapes[c].clone(),
                pose: free_body::pose(y),
            };
            pair.clear();
            for shape in shapes.iter() {
                let Some(body) = shape.body else { continue };
                let pose = base * data.body_pose[body] * shape.pose;
                let start = pair.len();
                collide(&shape.shape, &pose, &geometry, manifold, feature, pair);
                let n = pair.len() - start;
                for p in &mut pair[start..] {
                    p.body = body;
                    p.points = n;
                }
            }
            for p in pair.iter_mut() {
                p.p_base = base.inverse_transform_point(&Point3::from(p.point)).coords;
                let mut v_base = Vector3::zeros();
                for &j in &model.chains[p.body] {
                    v_base += data.motion_subspace[j].point_velocity(&p.p_base) * qd[j];
                }
                // The robot's point relative to the cube's material point there.
                p.velocity = base.rotation * v_base - free_body::point_velocity(y, &p.point);
            }
            for p in pair.iter() {
                let force = cube
                    .law
                    .point_force(p.points, &p.normal, p.depth, &p.velocity);
                let f_base = base_rotation_inverse * force;
                add_point_force_torques(model, data, p.body, &p.p_base, &f_base, tau);
                let (on_cube, torque) = &mut wrenches[c];
                free_body::add_point_force(y, &p.point, &-force, on_cube, torque);
                object_forces[cube.object] += force;
                total += force;
                points.push(ContactSample {
                    object: cube.object,
                    body: p.body,
                    point: p.point,
                    normal: p.normal,
                    depth: p.depth,
                    force,
                });
            }
        }
        for object in objects.iter() {
            // Every robot shape's points on this object first: a spring plate is one plate on
            // one spring, so its stiffness is spread over all of them; a rigid object's over
            // each pair's own points.
            pair.clear();
            for shape in shapes.iter() {
                let Some(body) = shape.body else { continue };
                let pose = base * data.body_pose[body] * shape.pose;
                let start = pair.len();
                collide(
                    &shape.shape,
                    &pose,
                    &object.geometry,
                    manifold,
                    feature,
                    pair,
                );
                let n = pair.len() - start;
                for p in &mut pair[start..] {
                    p.body = body;
                    p.points = n;
                }
            }
            if pair.is_empty() {
                continue;
            }
            for p in pair.iter_mut() {
                p.p_base = base.inverse_transform_point(&Point3::from(p.point)).coords;
                let mut v_base = Vector3::zeros();
                for &j in &model.chains[p.body] {
                    v_base += data.motion_subspace[j].point_velocity(&p.p_base) * qd[j];
                }
                p.velocity = base.rotation * v_base;
            }
            // A spring plate: its compression, its force (k x + c ẋ)⁺ and each point's share of
            // it, the surface force a (δᵢ − x)⁺ it carries (ẋ the shares' mean depth rate).
            let plate = match object.law.normal {
                NormalLaw::Spring {
                    stiffness,
                    damping,
                    surface,
                } => {
                    let a = surface / pair.len() as f64;
                    let x = plate_compression(stiffness, a, pair.iter().map(|p| p.depth));
                    let carried: f64 = pair.iter().map(|p| (p.depth - x).max(0.0)).sum();
                    let rate: f64 = pair
                        .iter()
                        .map(|p| (p.depth - x).max(0.0) * -p.velocity.dot(&p.normal))
                        .sum::<f64>()
                        / carried.max(f64::MIN_POSITIVE);
                    compression[object.object] = x;
                    Some((x, (stiffness * x + damping * rate).max(0.0), carried))
                }
                NormalLaw::HuntCrossley { .. } => None,
            };
            for p in pair.iter() {
                let force = match plate {
                    Some((x, f, carried)) if carried > 0.0 => {
                        let share = (p.depth - x).max(0.0) / carried;
                        object.law.with_friction(f * share, &p.normal, &p.velocity)
                    }
                    Some(_) => Vector3::zeros(),
                    None => object
                        .law
                        .point_force(p.points, &p.normal, p.depth, &p.velocity),
                };
                let f_base = base_rotation_inverse * force;
                add_point_force_torques(model, data, p.body, &p.p_base, &f_base, tau);
                object_forces[object.object] += force;
                total += force;
                points.push(ContactSample {
                    object: object.object,
                    body: p.body,
                    point: p.point,
                    normal: p.normal,
                    depth: p.depth,
                    force,
                });
            }
        }
        total
    }
}

/// The penetrating points of one shape (the robot's or a cube's) at world pose `pose` against
/// one object, into `out` (point on the shape, world; unit normal into the shape, world; depth).
fn collide(
    shape: &SharedShape,
    pose: &Isometry3<f64>,
    object: &ObjectGeometry,
    manifold: &mut ContactManifold<(), ()>,
    feature: &mut PolygonalFeature,
    out: &mut Vec<Touch>,
) {
    let mut push = |point: Vector3<f64>, normal: Vector3<f64>, depth: f64| {
        out.push(Touch {
            point,
            normal,
            depth,
            body: 0,
            points: 0,
            p_base: Vector3::zeros(),
            velocity: Vector3::zeros(),
        })
    };
    match object {
        ObjectGeometry::Box {
            shape: object_shape,
            pose: object_pose,
        } => {
            // A cheap overlap test of the two boxes' world AABBs first: most pairs are apart.
            let a = shape.compute_aabb(&iso_to_pose(pose));
            let b = object_shape.compute_aabb(&iso_to_pose(object_pose));
            if a.mins.cmpgt(b.maxs).any() || b.mins.cmpgt(a.maxs).any() {
                return;
            }
            // An empty manifold: parry's generators reuse a previous manifold when the shapes
            // barely moved, which would make the force depend on the integrator's trial states.
            manifold.clear();
            manifold.local_n1 = Default::default();
            manifold.local_n2 = Default::default();
            let pos12 = iso_to_pose(&(object_pose.inverse() * pose));
            let dispatcher = DefaultQueryDispatcher;
            // Every robot shape is convex (primitives and convex hulls) and parry collides any
            // convex pair; an unsupported one would only leave the pair without contact.
            if dispatcher
                .contact_manifold_convex_convex(
                    &pos12,
                    object_shape.as_ref(),
                    shape.as_ref(),
                    None,
                    None,
                    0.0,
                    manifold,
                )
                .is_err()
            {
                return;
            }
            let normal = object_pose.rotation * vec_from_glam(manifold.local_n1);
            for p in &manifold.points {
                if p.dist < 0.0 {
                    let point = pose * Point3::from(vec_from_glam(p.local_p2));
                    push(point.coords, normal, -p.dist);
                }
            }
        }
        ObjectGeometry::Plate { frame, half } => {
            // The shape in the plate's frame, where the rest surface is x = 0 and x points out.
            let local = frame.inverse() * pose;
            let towards_plate = local.rotation.inverse() * -Vector3::x();
            let normal = frame.rotation * Vector3::x();
            let mut touch = |p: Vector3<f64>, radius: f64| {
                let surface = p - Vector3::x() * radius;
                let depth = -surface.x;
                if depth > 0.0 && surface.y.abs() <= half[0] && surface.z.abs() <= half[1] {
                    push((frame * Point3::from(surface)).coords, normal, depth);
                }
            };
            if let Some((pfm, radius)) = shape.as_polygonal_feature_map() {
                pfm.local_support_feature(vec_to_glam(&towards_plate), feature);
                for v in &feature.vertices[..feature.num_vertices] {
                    touch((local * Point3::from(vec_from_glam(*v))).coords, radius);
                }
            } else if let Some(ball) = shape.as_ball() {
                touch(local.translation.vector, ball.radius);
            } else if let Some(support) = shape.as_support_map() {
                let v = support.local_support_point(vec_to_glam(&towards_plate));
                touch((local * Point3::from(vec_from_glam(v))).coords, 0.0);
            }
        }
    }
}
