//! [`RapierWorld`]: the arm, its base and the world objects in one rapier physics world, stepped
//! with joint torques held over the step.

use super::contacts::{robot_contacts_into, ContactPoint};
use super::convert::{iso_from_pose, vec_from_glam, vec_to_glam};
use super::objects::{self, BuiltObject, WorldObject};
use super::robot_body::{self, moving_robot_body, RobotBodies};

/// `Collider::user_data` of a world object's colliders: this plus the object's index.
const OBJECT_COLLIDER_TAG: u128 = 1 << 64;
use super::settings::SolverSettings;
use super::EngineError;
use crate::multibody::{JointKind, Model};
use nalgebra::{Isometry3, Vector3};
use rapier3d_f64::dynamics::FrictionModel;
use rapier3d_f64::math::Vector;
use rapier3d_f64::pipeline::PhysicsWorld;

/// Joint data the stepping needs, copied out of the model.
#[derive(Debug, Clone)]
struct JointInfo {
    kind: JointKind,
    parent: Option<usize>,
    axis: Vector3<f64>,
}

/// A robot on a fixed base among world objects, in rapier.
pub struct RapierWorld {
    world: PhysicsWorld,
    robot: RobotBodies,
    joints: Vec<JointInfo>,
    /// (body, placement in the body frame) of every model frame.
    frames: Vec<(Option<usize>, Isometry3<f64>)>,
    base: Isometry3<f64>,
    objects: Vec<BuiltObject>,
    dt: f64,
}

impl RapierWorld {
    /// Builds the world with the default [`SolverSettings`]. `base` is the world pose of the URDF
    /// root link; the robot starts at q = 0, at rest.
    pub fn new(
        model: &Model,
        base: Isometry3<f64>,
        objects: &[WorldObject],
        dt: f64,
    ) -> Result<Self, EngineError> {
        Self::with_settings(model, base, objects, dt, SolverSettings::default())
    }

    /// [`RapierWorld::new`] with the given solver settings; fails on a bad `dt`, base pose, object
    /// or robot element.
    pub fn with_settings(
        model: &Model,
        base: Isometry3<f64>,
        objects: &[WorldObject],
        dt: f64,
        settings: SolverSettings,
    ) -> Result<Self, EngineError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(EngineError::BadParameter {
                field: "dt",
                reason: format!("must be finite and > 0, got {dt}"),
            });
        }
        if !(base.translation.vector.iter().all(|v| v.is_finite())
            && base.rotation.coords.iter().all(|v| v.is_finite()))
        {
            return Err(EngineError::BadParameter {
                field: "base",
                reason: "pose must be finite".into(),
            });
        }
        settings.validate()?;
        for (i, o) in objects.iter().enumerate() {
            o.validate(i)?;
        }

        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -crate::multibody::STANDARD_GRAVITY);
        let p = &mut world.integration_parameters;
        p.dt = dt;
        settings.apply(p);
        // Recycling keeps contact points of a pair frozen while it moves less than 5 cm; a
        // robot sliding its tool along a wall needs fresh contacts every step.
        p.contact_recycling = false;
        // One friction impulse per contact point (rapier's default keeps one per manifold for
        // rigid-rigid pairs, which the contact readout could not attribute to points).
        p.friction_model = FrictionModel::Coulomb;

        // Robot colliders only where there is something to touch (robot_body::insert).
        let robot = robot_body::insert(model, &base, &mut world, !objects.is_empty())?;
        let mut built = Vec::with_capacity(objects.len());
        for (index, o) in objects.iter().enumerate() {
            let b = objects::insert(o, &mut world).map_err(|reason| EngineError::BadObject {
                index,
                kind: o.kind(),
                field: "body",
                reason,
            })?;
            // Tag the object's colliders with its index, so that a contact names what it touches.
            let colliders: Vec<_> = world
                .bodies
                .get(b.body)
                .map(|body| body.colliders().to_vec())
                .unwrap_or_default();
            for h in colliders {
                if let Some(c) = world.colliders.get_mut(h) {
                    c.user_data = OBJECT_COLLIDER_TAG + index as u128;
                }
            }
            built.push(b);
        }
        // Finalize the plates' multibodies (free root → fixed anchor) before touching DoFs.
        for b in &built {
            if let Some((handle, damping)) = b.spring {
                if let Some((mb, link)) = world.multibody_joints.get_mut(handle) {
                    mb.forward_kinematics(&world.bodies, true);
                    mb.update_rigid_bodies(&mut world.bodies, true);
                    let dof = mb.link(link).map(|l| l.assembly_id());
                    if let Some(dof) = dof {
                        mb.damping_mut()[dof] = damping;
                    }
                }
            }
        }

        Ok(Self {
            world,
            robot,
            joints: model
                .joints
                .iter()
                .map(|j| JointInfo {
                    kind: j.kind,
                    parent: j.parent,
                    axis: j.axis.normalize(),
                })
                .collect(),
            frames: model.frames.iter().map(|f| (f.body, f.placement)).collect(),
            base,
            objects: built,
            dt,
        })
    }

    /// Number of the robot's joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The time step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Collision geometries that could not be built (and were skipped), one line each.
    pub fn warnings(&self) -> &[String] {
        &self.robot.warnings
    }

    /// Sets each joint's armature (reflected rotor inertia, kg m² or kg, one per joint): rapier's
    /// multibody adds it to the diagonal of its joint-space mass matrix, the same term the
    /// analytic plant adds to M. Panics if the length is not [`Self::dof`] (a caller bug).
    pub fn set_armature(&mut self, armature: &[f64]) {
        assert_eq!(armature.len(), self.dof(), "set_armature: wrong length");
        if let Some(mb) = self
            .world
            .multibody_joints
            .get_multibody_mut(self.robot.multibody)
        {
            for (i, a) in armature.iter().enumerate() {
                mb.armature_mut()[self.robot.dof[i]] = *a;
            }
        }
    }

    /// Puts the arm at (q, q̇) exactly. Panics if the lengths are not [`Self::dof`] (a caller bug).
    pub fn set_state(&mut self, q: &[f64], qd: &[f64]) {
        assert_eq!(q.len(), self.dof(), "set_state: q has the wrong length");
        assert_eq!(qd.len(), self.dof(), "set_state: qd has the wrong length");
        let current = self.q();
        let Some(mb) = self
            .world
            .multibody_joints
            .get_multibody_mut(self.robot.multibody)
        else {
            return;
        };
        let mut disp = vec![0.0; mb.ndofs()];
        for i in 0..q.len() {
            disp[self.robot.dof[i]] = q[i] - current[i];
        }
        mb.apply_displacements(&disp);
        {
            let mut v = mb.generalized_velocity_mut();
            for i in 0..qd.len() {
                v[self.robot.dof[i]] = qd[i];
            }
        }
        mb.forward_kinematics(&self.world.bodies, false);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
    }

    /// One engine step of dt with the joint torques (N m, or N for prismatic joints) held.
    /// Panics if the length is not [`Self::dof`] (a caller bug).
    pub fn step(&mut self, tau: &[f64]) {
        assert_eq!(tau.len(), self.dof(), "step: tau has the wrong length");
        // rapier allocates inside its own calls: in the pipeline step (multibody LU, islands)
        // and in `RigidBodySet`'s modification tracking, which grows its list of modified
        // bodies again after each step (the first `bodies[h]` of a step allocates). The scope
        // lets an allocation counter tell those allocations from armlab's.
        let _engine = super::EngineStepScope::enter();
        let bodies = &mut self.world.bodies;
        // User forces and torques persist in rapier; both must be cleared every step.
        for &h in &self.robot.links {
            let rb = &mut bodies[h];
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        for (i, j) in self.joints.iter().enumerate() {
            let child = &bodies[self.robot.links[i]];
            let axis = vec_to_glam(&(iso_from_pose(child.position()).rotation * j.axis));
            let parent = j.parent.map(|p| self.robot.links[p]);
            match j.kind {
                // +τ a on the child, −τ a on the parent: J_childᵀ − J_parentᵀ picks out exactly
                // the joint's own column, so the generalized force is τ e_i.
                JointKind::Revolute => {
                    let torque = axis * tau[i];
                    bodies[self.robot.links[i]].add_torque(torque, false);
                    if let Some(p) = parent {
                        bodies[p].add_torque(-torque, false);
                    }
                }
                // The pair of forces acts at one point (the child's COM), so it does work only
                // through the relative sliding along a.
                JointKind::Prismatic => {
                    let force = axis * tau[i];
                    let at = child.center_of_mass();
                    bodies[self.robot.links[i]].add_force(force, false);
                    if let Some(p) = parent {
                        bodies[p].add_force_at_point(-force, at, false);
                    }
                }
            }
        }
        self.world.step();
    }

    /// Joint positions (rad, m).
    pub fn q(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.dof()];
        self.q_into(&mut q);
        q
    }

    /// [`Self::q`] written into `out` (length [`Self::dof`]).
    pub fn q_into(&self, out: &mut [f64]) {
        let Some(mb) = self
            .world
            .multibody_joints
            .get_multibody(self.robot.multibody)
        else {
            out.fill(f64::NAN);
            return;
        };
        for ((o, h), &slot) in out
            .iter_mut()
            .zip(&self.robot.links)
            .zip(&self.robot.axis_slot)
        {
            *o = self
                .world
                .multibody_joints
                .rigid_body_link(*h)
                .and_then(|id| mb.link(id.id))
                .map_or(f64::NAN, |l| l.joint().coords()[slot]);
        }
    }

    /// Joint velocities (rad/s, m/s).
    pub fn qd(&self) -> Vec<f64> {
        let mut qd = vec![0.0; self.dof()];
        self.qd_into(&mut qd);
        qd
    }

    /// [`Self::qd`] written into `out` (length [`Self::dof`]).
    pub fn qd_into(&self, out: &mut [f64]) {
        let Some(mb) = self
            .world
            .multibody_joints
            .get_multibody(self.robot.multibody)
        else {
            out.fill(f64::NAN);
            return;
        };
        let v = mb.generalized_velocity();
        for (o, &d) in out.iter_mut().zip(&self.robot.dof) {
            *o = v[d];
        }
    }

    /// The model body a collider is attached to, if it is on one of the robot's moving bodies.
    fn robot_body_of(&self, h: rapier3d_f64::geometry::ColliderHandle) -> Option<usize> {
        moving_robot_body(self.world.colliders.get(h)?.user_data)
    }

    /// Contact points on the robot's moving links during the last step, with the force on the
    /// robot at each (world frame, N).
    pub fn contacts(&self) -> Vec<ContactPoint> {
        let mut out = Vec::new();
        self.contacts_into(&mut out);
        out
    }

    /// [`Self::contacts`] written into `out` (cleared first).
    pub fn contacts_into(&self, out: &mut Vec<ContactPoint>) {
        robot_contacts_into(
            &self.world,
            self.dt,
            |h| self.robot_body_of(h).is_some(),
            |h| {
                let tag = self.world.colliders.get(h)?.user_data;
                tag.checked_sub(OBJECT_COLLIDER_TAG)
                    .and_then(|i| usize::try_from(i).ok())
            },
            |h| self.robot_body_of(h),
            out,
        )
    }

    /// The force the environment exerted on the robot's moving links during the last step: the
    /// sum of the contact impulses on their colliders divided by dt, world frame, N.
    pub fn contact_force_on_robot(&self) -> Vector3<f64> {
        self.contacts().iter().map(|c| c.force).sum()
    }

    /// World pose of every `model.frames[i]`.
    pub fn frame_poses(&self) -> Vec<Isometry3<f64>> {
        let mut out = Vec::new();
        self.frame_poses_into(&mut out);
        out
    }

    /// [`Self::frame_poses`] written into `out` (cleared first).
    pub fn frame_poses_into(&self, out: &mut Vec<Isometry3<f64>>) {
        out.clear();
        out.extend(self.frames.iter().map(|(body, placement)| match body {
            Some(b) => self.body_pose(self.robot.links[*b]) * placement,
            None => self.base * placement,
        }));
    }

    fn body_pose(&self, h: rapier3d_f64::dynamics::RigidBodyHandle) -> Isometry3<f64> {
        self.world
            .bodies
            .get(h)
            .map_or(Isometry3::identity(), |rb| iso_from_pose(rb.position()))
    }

    /// World pose of every object's frame, in order (see [`super::objects`] for the frames).
    pub fn object_poses(&self) -> Vec<Isometry3<f64>> {
        let mut out = Vec::new();
        self.object_poses_into(&mut out);
        out
    }

    /// [`Self::object_poses`] written into `out` (cleared first).
    pub fn object_poses_into(&self, out: &mut Vec<Isometry3<f64>>) {
        out.clear();
        out.extend(self.objects.iter().map(|o| self.body_pose(o.body)));
    }

    /// Spring plate `object`: its displacement along −normal (compression, m). None for other
    /// objects or an index out of range.
    pub fn plate_displacement(&self, object: usize) -> Option<f64> {
        let (handle, _) = self.objects.get(object)?.spring?;
        let (mb, link) = self.world.multibody_joints.get(handle)?;
        Some(-mb.link(link)?.joint().coords()[0])
    }

    /// World position of an object's frame origin: a cube's centre, a table's top centre, a
    /// wall's surface point (moving with a spring plate). NaN for an index out of range.
    pub fn object_position(&self, object: usize) -> Vector3<f64> {
        self.objects
            .get(object)
            .map_or(Vector3::repeat(f64::NAN), |o| {
                self.body_pose(o.body).translation.vector
            })
    }

    /// Sets the velocity of a dynamic object (a cube): `linear` of its centre (m/s) and
    /// `angular` (rad/s), both in the world frame. False, and nothing changed, for an index out
    /// of range or an object that is not a free body (a table, a wall, a spring plate).
    pub fn set_object_velocity(
        &mut self,
        object: usize,
        linear: &Vector3<f64>,
        angular: &Vector3<f64>,
    ) -> bool {
        let Some(o) = self.objects.get(object) else {
            return false;
        };
        if o.spring.is_some() {
            return false;
        }
        match self.world.bodies.get_mut(o.body) {
            Some(rb) if rb.is_dynamic() => {
                rb.set_linvel(vec_to_glam(linear), true);
                rb.set_angvel(vec_to_glam(angular), true);
                true
            }
            _ => false,
        }
    }

    /// Velocity of an object's body at its frame origin, world frame, m/s.
    pub fn object_velocity(&self, object: usize) -> Vector3<f64> {
        self.objects
            .get(object)
            .and_then(|o| self.world.bodies.get(o.body))
            .map_or(Vector3::repeat(f64::NAN), |rb| {
                vec_from_glam(rb.velocity_at_point(rb.position().translation))
            })
    }
}
