//! World objects: tables, cubes and walls (rigid, or a plate on a spring along its normal), their
//! validation and their rapier bodies.
//!
//! Every object has a frame, which is what [`super::RapierWorld::object_poses`] reports:
//! a table's frame sits at the centre of its top face (the box hangs below it), a cube's at its
//! centre, a wall's on its contact surface at `point` with its x axis along the outward normal
//! (the plate lies behind the surface, along −x) and its y, z axes along `size[0]`, `size[1]`.

use super::convert::{iso_to_pose, vec_to_glam};
use super::EngineError;
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};
use rapier3d_f64::dynamics::{
    GenericJointBuilder, JointAxesMask, MultibodyJointHandle, RigidBodyBuilder, RigidBodyHandle,
};
use rapier3d_f64::geometry::{ColliderBuilder, Group, InteractionGroups, InteractionTestMode};
use rapier3d_f64::parry::mass_properties::MassProperties;
use rapier3d_f64::pipeline::PhysicsWorld;

/// Thickness of a wall plate behind its contact surface, m. Thick enough that a tool pressed into
/// it by the contact (micrometres with the defaults, millimetres with rapier's own softness) never
/// reaches the back face.
pub const WALL_THICKNESS: f64 = 0.05;

/// Mass of a spring-mounted plate, kg. Light, so that the environment is close to the pure
/// spring of the seeds' model, yet heavy enough that the plate's natural frequency
/// √(k/m) stays resolvable at 1 ms steps for k up to 1e4 N/m (316 rad/s, ω dt = 0.32). The
/// contact's compliance scales with 1 / (effective mass): with the 0.1 kg quill it is 1.2e-7 m/N
/// at armlab's defaults (docs/contact.md), so a heavier plate would buy little (the quill's side
/// dominates) and would take the environment further from a pure spring.
pub const PLATE_MASS: f64 = 0.1;

/// An object in the world, in world coordinates (m, kg, N/m, N s/m).
#[derive(Debug, Clone, PartialEq)]
pub enum WorldObject {
    /// Fixed box whose top face is centred at `top_center`; size = (x, y, height); it reaches down
    /// to top_center.z − height.
    Table {
        /// Centre of the top face, m.
        top_center: Vector3<f64>,
        /// Extent along x and y and the height, m.
        size: Vector3<f64>,
        /// Coulomb friction coefficient.
        friction: f64,
    },
    /// Dynamic box of edge `size` resting where placed (centre), with mass and friction.
    Cube {
        /// Centre of the cube, m.
        center: Vector3<f64>,
        /// Edge length, m.
        size: f64,
        /// Mass, kg.
        mass: f64,
        /// Coulomb friction coefficient.
        friction: f64,
    },
    /// A plate whose contact surface passes through `point` with outward unit `normal`, extent
    /// size = [w, h]. stiffness = None: rigid fixed plate (`damping` unused). Some(k): a plate of
    /// mass [`PLATE_MASS`] on a prismatic joint along the normal with spring k (N/m) and viscous
    /// damping (N s/m), exempt from gravity, its surface at rest exactly at `point`.
    Wall {
        /// A point of the contact surface (at rest, for a spring plate), m.
        point: Vector3<f64>,
        /// Outward unit normal of the contact surface.
        normal: Unit<Vector3<f64>>,
        /// Width and height of the plate's face, m.
        size: [f64; 2],
        /// Spring stiffness k along the normal, N/m; `None` for a rigid fixed plate.
        stiffness: Option<f64>,
        /// Viscous damping of the spring, N s/m (unused for a rigid plate).
        damping: f64,
        /// Coulomb friction coefficient.
        friction: f64,
    },
}

impl WorldObject {
    /// The scene name of the object's kind (`table`, `cube`, `wall`), for messages.
    pub fn kind(&self) -> &'static str {
        match self {
            WorldObject::Table { .. } => "table",
            WorldObject::Cube { .. } => "cube",
            WorldObject::Wall { .. } => "wall",
        }
    }

    /// Checks every field; `index` is the object's position, for the message.
    pub fn validate(&self, index: usize) -> Result<(), EngineError> {
        let kind = self.kind();
        let bad = |field: &'static str, reason: String| EngineError::BadObject {
            index,
            kind,
            field,
            reason,
        };
        let finite_vec = |field: &'static str, v: &Vector3<f64>| {
            if v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(bad(
                    field,
                    format!("must be finite, got {:?}", v.as_slice()),
                ))
            }
        };
        let positive = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(field, format!("must be finite and > 0, got {v}")))
            }
        };
        let non_negative = |field: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(bad(field, format!("must be finite and >= 0, got {v}")))
            }
        };
        match self {
            WorldObject::Table {
                top_center,
                size,
                friction,
            } => {
                finite_vec("top_center", top_center)?;
                if !size.iter().all(|s| s.is_finite() && *s > 0.0) {
                    return Err(bad(
                        "size",
                        format!(
                            "every entry must be finite and > 0, got {:?}",
                            size.as_slice()
                        ),
                    ));
                }
                non_negative("friction", *friction)
            }
            WorldObject::Cube {
                center,
                size,
                mass,
                friction,
            } => {
                finite_vec("center", center)?;
                positive("size", *size)?;
                positive("mass", *mass)?;
                non_negative("friction", *friction)
            }
            WorldObject::Wall {
                point,
                normal,
                size,
                stiffness,
                damping,
                friction,
            } => {
                finite_vec("point", point)?;
                // A `Unit` can be built unchecked, so the norm is checked here, not assumed.
                let n = normal.as_ref();
                if !(n.iter().all(|x| x.is_finite()) && n.norm() > 1e-9) {
                    return Err(bad(
                        "normal",
                        format!("must be a finite non-zero vector, got {:?}", n.as_slice()),
                    ));
                }
                if !size.iter().all(|s| s.is_finite() && *s > 0.0) {
                    return Err(bad(
                        "size",
                        format!("both entries must be finite and > 0, got {size:?}"),
                    ));
                }
                if let Some(k) = stiffness {
                    positive("stiffness", *k)?;
                }
                non_negative("damping", *damping)?;
                non_negative("friction", *friction)
            }
        }
    }
}

/// Collision groups: the robot's colliders touch only objects (never each other or the base);
/// objects touch the robot and each other.
pub fn robot_groups() -> InteractionGroups {
    InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And)
}

/// Collision groups of the world objects: they touch the robot and each other.
pub fn object_groups() -> InteractionGroups {
    InteractionGroups::new(
        Group::GROUP_2,
        Group::GROUP_1 | Group::GROUP_2,
        InteractionTestMode::And,
    )
}

/// The rapier side of one object.
#[derive(Debug, Clone)]
pub struct BuiltObject {
    /// The body whose pose is the object's frame (for a spring plate: the moving plate).
    pub body: RigidBodyHandle,
    /// Spring plate only: the prismatic joint (its handle is the plate body's) and the damping
    /// to install on its DoF once the multibody is finalized.
    pub spring: Option<(MultibodyJointHandle, f64)>,
}

/// The wall frame: x along the normal, y along the world x axis projected on the wall plane
/// (world y if the normal is nearly along x), z = x × y.
pub fn wall_frame(point: &Vector3<f64>, normal: &Unit<Vector3<f64>>) -> Isometry3<f64> {
    let n = normal.normalize();
    let reference = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = (reference - n * n.dot(&reference)).normalize();
    let v = n.cross(&u);
    let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[n, u, v]));
    Isometry3::from_parts(
        Translation3::from(*point),
        UnitQuaternion::from_rotation_matrix(&rot),
    )
}

/// The collision box of an object: its half extents and its centre in the object's body frame
/// (the frame the module documentation gives each kind), one source for the rapier collider and
/// the analytic plant's contact geometry.
pub fn collider_box(object: &WorldObject) -> (Vector3<f64>, Vector3<f64>) {
    match object {
        WorldObject::Table { size, .. } => (
            Vector3::new(size.x / 2.0, size.y / 2.0, size.z / 2.0),
            Vector3::new(0.0, 0.0, -size.z / 2.0),
        ),
        WorldObject::Cube { size, .. } => (Vector3::repeat(size / 2.0), Vector3::zeros()),
        WorldObject::Wall { size, .. } => {
            let t = WALL_THICKNESS / 2.0;
            (
                Vector3::new(t, size[0] / 2.0, size[1] / 2.0),
                Vector3::new(-t, 0.0, 0.0),
            )
        }
    }
}

/// The object's body frame in the world at rest (a table's top centre, a cube's centre, a
/// wall's [`wall_frame`]).
pub fn body_frame(object: &WorldObject) -> Isometry3<f64> {
    match object {
        WorldObject::Table { top_center, .. } => {
            Isometry3::translation(top_center.x, top_center.y, top_center.z)
        }
        WorldObject::Cube { center, .. } => Isometry3::translation(center.x, center.y, center.z),
        WorldObject::Wall { point, normal, .. } => wall_frame(point, normal),
    }
}

/// Inserts a validated object into the world.
pub fn insert(object: &WorldObject, world: &mut PhysicsWorld) -> Result<BuiltObject, String> {
    match object {
        WorldObject::Table {
            top_center,
            friction,
            ..
        } => {
            let body = world.insert_body(RigidBodyBuilder::fixed().pose(iso_to_pose(
                &Isometry3::translation(top_center.x, top_center.y, top_center.z),
            )));
            let (half, offset) = collider_box(object);
            let collider = ColliderBuilder::cuboid(half.x, half.y, half.z)
                .translation(vec_to_glam(&offset))
                .friction(*friction)
                .collision_groups(object_groups());
            world.insert_collider(collider, Some(body));
            Ok(BuiltObject { body, spring: None })
        }
        WorldObject::Cube {
            center,
            size,
            mass,
            friction,
        } => {
            let body =
                world.insert_body(RigidBodyBuilder::dynamic().translation(vec_to_glam(center)));
            let h = size / 2.0;
            let collider = ColliderBuilder::cuboid(h, h, h)
                .mass(*mass)
                .friction(*friction)
                .collision_groups(object_groups());
            world.insert_collider(collider, Some(body));
            Ok(BuiltObject { body, spring: None })
        }
        WorldObject::Wall {
            point,
            normal,
            stiffness,
            damping,
            friction,
            ..
        } => {
            let frame = iso_to_pose(&wall_frame(point, normal));
            let (half, offset) = collider_box(object);
            let (t, w, h) = (half.x, half.y, half.z);
            let collider = ColliderBuilder::cuboid(t, w, h)
                .translation(vec_to_glam(&offset))
                .friction(*friction)
                .density(0.0)
                .collision_groups(object_groups());
            match stiffness {
                None => {
                    let body = world.insert_body(RigidBodyBuilder::fixed().pose(frame));
                    world.insert_collider(collider, Some(body));
                    Ok(BuiltObject { body, spring: None })
                }
                Some(k) => {
                    let anchor = world.insert_body(RigidBodyBuilder::fixed().pose(frame));
                    // Uniform box inertia; only the mass matters on a single prismatic DoF.
                    let (a, b, c) = (2.0 * t, 2.0 * w, 2.0 * h);
                    let m = PLATE_MASS;
                    let inertia =
                        Vector3::new(b * b + c * c, a * a + c * c, a * a + b * b) * m / 12.0;
                    let plate = world.insert_body(
                        RigidBodyBuilder::dynamic()
                            .pose(frame)
                            .gravity_scale(0.0)
                            .can_sleep(false)
                            .additional_mass_properties(MassProperties::new(
                                vec_to_glam(&Vector3::new(-t, 0.0, 0.0)),
                                m,
                                vec_to_glam(&inertia),
                            )),
                    );
                    world.insert_collider(collider, Some(plate));
                    // Both joint frames are the wall frame itself: the free LinX axis is the
                    // normal and the coordinate is 0 with the surface at `point`.
                    let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_PRISMATIC_AXES)
                        .contacts_enabled(false)
                        .build();
                    let handle = world
                        .insert_multibody_joint(anchor, plate, joint)
                        .ok_or("rapier refused the plate's prismatic joint")?;
                    let (mb, link) = world
                        .multibody_joints
                        .get_mut(handle)
                        .ok_or("the plate's joint vanished")?;
                    let link = mb.link_mut(link).ok_or("the plate's link vanished")?;
                    // Axis 0 = LinX in rapier's spatial layout: −k (x − 0), implicit.
                    link.joint.set_spring(0, *k, 0.0);
                    Ok(BuiltObject {
                        body: plate,
                        spring: Some((handle, *damping)),
                    })
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_frame_is_right_handed_with_x_along_normal() {
        for n in [
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(-1.0, 0.0, 0.0),
            Vector3::new(0.3, -0.4, 0.5),
        ] {
            let n = Unit::new_normalize(n);
            let f = wall_frame(&Vector3::new(1.0, 2.0, 3.0), &n);
            let r = f.rotation.to_rotation_matrix();
            assert!((r * Vector3::x() - n.into_inner()).norm() < 1e-12);
            assert!((r.matrix().determinant() - 1.0).abs() < 1e-12);
        }
        // A horizontal plate keeps size[0] along world x and size[1] along world y.
        let f = wall_frame(&Vector3::zeros(), &Vector3::z_axis());
        assert!((f.rotation * Vector3::y() - Vector3::x()).norm() < 1e-12);
        assert!((f.rotation * Vector3::z() - Vector3::y()).norm() < 1e-12);
    }
}
