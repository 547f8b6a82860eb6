//! The immutable kinematic tree of a robot (Pinocchio's `Model`): joints, bodies with their inertial
//! parameters, link frames and geometry. Everything that changes with the state lives in
//! [`crate::multibody::Data`] instead.

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use std::path::PathBuf;

/// Standard gravity, m/s².
pub const STANDARD_GRAVITY: f64 = 9.81;

/// A movable joint type. URDF `continuous` joints are revolute joints without position limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the joint axis; q in rad.
    Revolute,
    /// Translation along the joint axis; q in m.
    Prismatic,
}

/// One movable joint; joint `i` moves body `i` and owns generalized coordinate `q[i]`.
#[derive(Debug, Clone)]
pub struct Joint {
    /// Name of the URDF joint.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Body this joint hangs from; `None` is the fixed base (the URDF root link and everything
    /// rigidly attached to it).
    pub parent: Option<usize>,
    /// Pose of the joint frame in the parent body frame at q = 0 (URDF `<origin>`, with fixed joints
    /// between the two merged in).
    pub placement: Isometry3<f64>,
    /// Motion axis in the joint frame (unit).
    pub axis: Unit<Vector3<f64>>,
    /// Lower position limit (rad or m); −∞ for continuous joints.
    pub lower: f64,
    /// Upper position limit (rad or m); +∞ for continuous joints.
    pub upper: f64,
    /// Effort limit (N m or N); infinite where the URDF gives none.
    pub effort: f64,
    /// Velocity limit (rad/s or m/s); infinite where the URDF gives none.
    pub velocity: f64,
    /// Viscous friction F_v (URDF `<dynamics damping>`), N m s/rad or N s/m.
    pub damping: f64,
    /// Coulomb (dry) friction F_c (URDF `<dynamics friction>`), N m or N: the largest torque
    /// friction opposes the motion with.
    pub friction: f64,
    /// True for URDF `continuous`.
    pub continuous: bool,
}

impl Joint {
    /// Pose of the child body frame in the joint frame for joint value `q`.
    pub fn motion(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Revolute => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
        }
    }
}

/// Inertial parameters of a rigid body, in the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Total mass, kg.
    pub mass: f64,
    /// Centre of mass in the body frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, body axes.
    pub inertia_com: Matrix3<f64>,
}

impl Inertia {
    /// A body with no mass, centre of mass at the origin and no rotational inertia.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
        }
    }

    /// The same body seen from a frame in which the body frame sits at `pose`.
    pub fn transformed(&self, pose: &Isometry3<f64>) -> Self {
        let r = pose.rotation.to_rotation_matrix();
        Self {
            mass: self.mass,
            com: (pose * nalgebra::Point3::from(self.com)).coords,
            inertia_com: r.matrix() * self.inertia_com * r.matrix().transpose(),
        }
    }

    /// Sum of two bodies expressed in the same frame (parallel-axis theorem about the joint COM).
    pub fn combined(&self, other: &Self) -> Self {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Self::zero();
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |i: &Inertia| {
            let d = i.com - com;
            i.inertia_com + i.mass * (Matrix3::identity() * d.dot(&d) - d * d.transpose())
        };
        Self {
            mass,
            com,
            inertia_com: shift(self) + shift(other),
        }
    }

    /// Rotational inertia about the body-frame origin.
    pub fn inertia_origin(&self) -> Matrix3<f64> {
        let c = self.com;
        self.inertia_com + self.mass * (Matrix3::identity() * c.dot(&c) - c * c.transpose())
    }
}

/// A rigid body moved by the joint of the same index.
#[derive(Debug, Clone)]
pub struct Body {
    /// Name of the URDF link whose frame is this body frame.
    pub name: String,
    /// The link's inertia plus that of every link fixed to it.
    pub inertia: Inertia,
}

/// A URDF link frame. Every link has one, merged or not.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Name of the URDF link.
    pub name: String,
    /// Body the link is rigidly attached to; `None` is the fixed base.
    pub body: Option<usize>,
    /// Pose of the link frame in the body frame.
    pub placement: Isometry3<f64>,
}

/// A primitive or mesh shape, in its own frame (URDF conventions: cylinders along z, centred).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A box centred on its frame.
    Box {
        /// Edge lengths along x, y, z, m.
        size: Vector3<f64>,
    },
    /// A cylinder centred on its frame, axis along z.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Length along z, m.
        length: f64,
    },
    /// A capsule centred on its frame, axis along z: a cylinder with hemispherical caps.
    Capsule {
        /// Radius of the cylinder and the caps, m.
        radius: f64,
        /// Length of the cylindrical part along z, m (the caps add `2 * radius`).
        length: f64,
    },
    /// A sphere centred on its frame.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// A mesh file, resolved to a path on disk where possible (`package://` is kept as written).
    Mesh {
        /// The mesh file.
        path: PathBuf,
        /// Scale factors along x, y, z applied to the mesh vertices (URDF `scale`).
        scale: Vector3<f64>,
    },
}

/// Whether a geometry is for collisions (engine) or only for display (viewer).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeometryRole {
    /// A shape the engine collides.
    Collision,
    /// A shape only drawn by the viewer.
    Visual,
}

/// One shape attached to a link frame.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// Index into [`Model::frames`].
    pub frame: usize,
    /// Pose of the shape in the link frame.
    pub origin: Isometry3<f64>,
    /// The shape, in its own frame placed at `origin`.
    pub shape: Shape,
    /// Whether the shape collides or is only drawn.
    pub role: GeometryRole,
    /// RGBA colour from the URDF material, if any.
    pub rgba: Option<[f64; 4]>,
}

/// A robot's kinematic tree with inertial parameters: immutable once built.
#[derive(Debug, Clone)]
pub struct Model {
    /// URDF `<robot name>`.
    pub name: String,
    /// The file it came from (for messages).
    pub source: PathBuf,
    /// Movable joints in URDF file order; `joints[i]` owns `q[i]` and moves `bodies[i]`.
    pub joints: Vec<Joint>,
    /// Bodies, one per joint; `bodies[i]` is moved by `joints[i]`.
    pub bodies: Vec<Body>,
    /// Body indices ordered so that every parent comes before its children.
    pub topological_order: Vec<usize>,
    /// Every URDF link frame, in file order.
    pub frames: Vec<Frame>,
    /// Every collision and visual shape, attached to link frames.
    pub geometries: Vec<Geometry>,
    /// Frame index of the end effector (the tool tip).
    pub ee_frame: usize,
    /// Gravity in the base frame, m/s².
    pub gravity: Vector3<f64>,
    /// Each body's chain from the base, base first: fixed topology, so it lives here and not in
    /// [`crate::multibody::Data`]. Filled by [`Model::with_chains`].
    pub chains: Vec<Vec<usize>>,
}

impl Model {
    /// The model with [`Model::chains`] computed from the joints' parents (every constructor
    /// ends with it).
    pub fn with_chains(mut self) -> Self {
        self.chains = (0..self.dof()).map(|i| self.chain_to(Some(i))).collect();
        self
    }

    /// Number of generalized coordinates.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Index of the frame called `name`.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// Names of the movable joints, in coordinate order.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Viscous friction coefficients F_v, one per joint.
    pub fn damping(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.damping).collect()
    }

    /// Chain of bodies from the base to `body` (inclusive), base side first.
    pub fn chain_to(&self, body: Option<usize>) -> Vec<usize> {
        let mut chain = Vec::new();
        let mut b = body;
        while let Some(i) = b {
            chain.push(i);
            b = self.joints[i].parent;
        }
        chain.reverse();
        chain
    }

    /// A copy whose masses and inertias are multiplied by `mass_scale` and whose lengths (joint
    /// offsets, frame placements, centres of mass, shapes) by `length_scale`, inertias by its square
    /// as well: the perturbed internal models of docs/design.md.
    pub fn scaled(&self, mass_scale: f64, length_scale: f64) -> Model {
        let mut m = self.clone();
        let scale_iso = |iso: &mut Isometry3<f64>| iso.translation.vector *= length_scale;
        for j in &mut m.joints {
            scale_iso(&mut j.placement);
        }
        for b in &mut m.bodies {
            b.inertia.mass *= mass_scale;
            b.inertia.com *= length_scale;
            b.inertia.inertia_com *= mass_scale * length_scale * length_scale;
        }
        for f in &mut m.frames {
            scale_iso(&mut f.placement);
        }
        for g in &mut m.geometries {
            scale_iso(&mut g.origin);
            g.shape = match &g.shape {
                Shape::Box { size } => Shape::Box {
                    size: size * length_scale,
                },
                Shape::Cylinder { radius, length } => Shape::Cylinder {
                    radius: radius * length_scale,
                    length: length * length_scale,
                },
                Shape::Capsule { radius, length } => Shape::Capsule {
                    radius: radius * length_scale,
                    length: length * length_scale,
                },
                Shape::Sphere { radius } => Shape::Sphere {
                    radius: radius * length_scale,
                },
                Shape::Mesh { path, scale } => Shape::Mesh {
                    path: path.clone(),
                    scale: scale * length_scale,
                },
            };
        }
        m
    }
}
