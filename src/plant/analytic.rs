//! The analytic plant: a dynamic model integrated by Dormand–Prince between control instants, in
//! contact with the scene's static objects (rigid walls, tables, spring-mounted plates) through
//! the declared-stiffness contact model of [`super::contact`]: the robot's collision shapes
//! against the objects, the forces at the manifolds' points mapped to the joints by the point
//! Jacobians. A cube is a free rigid body of the same ODE ([`super::free_body`]): its state block
//! (pose, unit quaternion, world twist) follows the joints' in the state, and its contacts with
//! the robot and with the static objects are forces on both.
//!
//! Joint friction: the model's viscous F_v q̇ (URDF `<dynamics damping>`), and Coulomb friction
//! of each joint's URDF `<dynamics friction>` F_c, regularised linearly so that the right-hand
//! side stays continuous: τ_f = −F_c sat(q̇ / v_s) with the stiction velocity
//! v_s = [`STICTION_VELOCITY`]. Below v_s the law is a steep viscous one (slope F_c / v_s): a
//! torque |τ| < F_c held on a joint makes it creep at q̇ = v_s τ / F_c rather than stick.
//!
//! Energy flows ([`Plant::track_energy`]): the contacts' work W_e = ∫ τ_extᵀ q̇ dt and the
//! friction's loss D = ∫ (F_v q̇² − τ_fᵀ q̇) dt are two more states of the same ODE, integrated by
//! the same stages but kept out of the step-size control, so q and q̇ are bit for bit the same
//! with and without them.

use super::contact::{ContactModel, ObjectGeometry};
use super::free_body;
use super::ode::{DormandPrince, Tolerances};
use super::{ContactPoint, EnergyFlows, Plant, PlantError, Sensors};
use crate::dynamics::{Data, Dynamics};
use crate::kinematics::{forward_kinematics, frame_pose};
use crate::multibody::Model;
use nalgebra::{DVector, Isometry3, Unit, Vector3};
use std::sync::Arc;

/// v_s of the regularised Coulomb friction, rad/s (revolute) or m/s (prismatic): the speed at
/// which the friction reaches F_c.
pub const STICTION_VELOCITY: f64 = 1e-2;

/// The regularised Coulomb friction torque of a joint with friction `f_c` moving at `qd`.
pub fn coulomb_friction(f_c: f64, qd: f64) -> f64 {
    -f_c * (qd / STICTION_VELOCITY).clamp(-1.0, 1.0)
}

/// A plate on a spring acting on the ee point only: pushes the ee out along `normal` when it is
/// behind the surface at `point` (the seeds' environment model, which the linearised loop uses;
/// the analytic plant touches the plate with the robot's shapes instead).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringWall {
    /// Index of the object in the scene (for plate displacement queries).
    pub object: usize,
    /// A point of the plate's surface at rest, world frame, m.
    pub point: Vector3<f64>,
    /// Outward unit normal of the surface, world frame.
    pub normal: Unit<Vector3<f64>>,
    /// Spring stiffness along the normal, N/m.
    pub stiffness: f64,
    /// Viscous damping along the normal, N s/m (the damper pushes only).
    pub damping: f64,
}

impl SpringWall {
    /// Force on the robot for an ee at `x` moving with `xd` (world frame); zero out of contact.
    pub fn force(&self, x: &Vector3<f64>, xd: &Vector3<f64>) -> Vector3<f64> {
        let n = self.normal.into_inner();
        let depth = (self.point - x).dot(&n);
        if depth <= 0.0 {
            return Vector3::zeros();
        }
        // A plate can push but not pull: clip the damper's pull at zero.
        let magnitude = (self.stiffness * depth - self.damping * xd.dot(&n)).max(0.0);
        n * magnitude
    }
}

/// Everything the right-hand side needs, apart from the integrator.
struct Rhs {
    model: Arc<Model>,
    data: Data,
    dynamics: Box<dyn Dynamics>,
    base: Isometry3<f64>,
    /// The contact with the objects; `None` in a scene without objects.
    contacts: Option<ContactModel>,
    /// τ_ext of the contacts at the state of the last [`Rhs::contact`] call.
    tau_ext: Vec<f64>,
    /// Length of the cubes' state blocks (13 per cube), after q and q̇.
    free_len: usize,
    tau_total: Vec<f64>,
    /// F_c per joint (URDF `<dynamics friction>`), all zero on most robots.
    coulomb: Vec<f64>,
    qdd: DVector<f64>,
}

impl Rhs {
    /// Contact force on the robot (world) at (q, q̇) and the cubes' blocks `free`, its joint
    /// torques into `tau_ext` and the cubes' wrenches into the contact model.
    fn contact(&mut self, q: &[f64], qd: &[f64], free: &[f64]) -> Vector3<f64> {
        let Some(contacts) = self.contacts.as_mut() else {
            return Vector3::zeros();
        };
        forward_kinematics(&self.model, &mut self.data, q);
        self.tau_ext.fill(0.0);
        contacts.evaluate(
            &self.model,
            &self.data,
            &self.base,
            qd,
            free,
            &mut self.tau_ext,
        )
    }

    /// dy of the state y = (q, q̇, cubes) or, when tracking energy, (q, q̇, cubes, W_e, D).
    fn derivative(&mut self, y: &[f64], tau: &[f64], dy: &mut [f64]) -> Result<(), String> {
        let n = tau.len();
        let m = self.free_len;
        let (q, qd) = (&y[..n], &y[n..2 * n]);
        self.contact(q, qd, &y[2 * n..2 * n + m]);
        if let Some(contacts) = &self.contacts {
            let gravity = Vector3::new(0.0, 0.0, -crate::multibody::STANDARD_GRAVITY);
            for (c, (cube, (force, torque))) in
                contacts.cubes().iter().zip(contacts.wrenches()).enumerate()
            {
                let at = 2 * n + c * free_body::STATE_LEN;
                let block = at..at + free_body::STATE_LEN;
                cube.body
                    .derivative(&y[block.clone()], &gravity, force, torque, &mut dy[block]);
            }
        }
        let in_contact = self.contacts.is_some();
        for (i, (total, applied)) in self.tau_total.iter_mut().zip(tau).enumerate() {
            let ext = if in_contact { self.tau_ext[i] } else { 0.0 };
            *total = applied + ext;
            // Skipped without friction, so that a frictionless robot's sums stay as they were.
            if self.coulomb[i] > 0.0 {
                *total += coulomb_friction(self.coulomb[i], qd[i]);
            }
        }
        if !self
            .dynamics
            .forward_dynamics(q, qd, &self.tau_total, &mut self.qdd)
        {
            return Err("the mass matrix is not positive definite".into());
        }
        dy[..n].copy_from_slice(qd);
        dy[n..2 * n].copy_from_slice(self.qdd.as_slice());
        if dy.len() > 2 * n + m {
            // The flows' rates at this state: τ_extᵀ q̇ and F_v q̇² − τ_coulombᵀ q̇.
            let viscous = self.dynamics.friction();
            let (mut contact, mut loss) = (0.0, 0.0);
            for i in 0..n {
                let coulomb = if self.coulomb[i] > 0.0 {
                    coulomb_friction(self.coulomb[i], qd[i])
                } else {
                    0.0
                };
                if in_contact {
                    contact += self.tau_ext[i] * qd[i];
                }
                loss += viscous[i] * qd[i] * qd[i] - coulomb * qd[i];
            }
            dy[2 * n + m] = contact;
            dy[2 * n + m + 1] = loss;
        }
        Ok(())
    }
}

/// See the module documentation.
pub struct AnalyticPlant {
    rhs: Rhs,
    integrator: DormandPrince,
    tolerances: Tolerances,
    state: Vec<f64>,
    t: f64,
    dt: f64,
    /// Every object's frame at rest, in scene order.
    object_frames: Vec<Isometry3<f64>>,
    /// Contact force on the robot at the current state.
    force: Vector3<f64>,
    /// Kinematics workspace for [`Plant::frame_poses_into`], apart from the integrator's.
    view_data: Data,
    /// The torque held over the last step (none before the first) and a buffer for the state's
    /// derivative, for [`Plant::acceleration_into`].
    last_tau: Vec<f64>,
    stepped: bool,
    derivative: Vec<f64>,
}

impl AnalyticPlant {
    /// `dynamics` is the plant's true model (closed-form or generic of `model`); `base` places the
    /// robot's root in the world. `contacts` is the contact with the scene's objects (`None`
    /// without objects); `object_frames` is every object's frame at rest, in scene order, as the
    /// rapier plant reports it (the length is the scene's object count).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: Arc<Model>,
        dynamics: Box<dyn Dynamics>,
        base: Isometry3<f64>,
        contacts: Option<ContactModel>,
        object_frames: Vec<Isometry3<f64>>,
        dt: f64,
        tolerances: Tolerances,
        q0: &[f64],
        qd0: &[f64],
    ) -> Result<Self, PlantError> {
        let n = model.dof();
        if dynamics.dof() != n || q0.len() != n || qd0.len() != n {
            return Err(PlantError::Setup(format!(
                "analytic plant: model has {n} joints, got q0 of {} and qd0 of {}",
                q0.len(),
                qd0.len()
            )));
        }
        let data = Data::new(&model);
        let data_for_view = Data::new(&model);
        let mut state = q0.to_vec();
        state.extend_from_slice(qd0);
        if let Some(contacts) = &contacts {
            for cube in contacts.cubes() {
                state.extend_from_slice(&cube.initial);
            }
        }
        let free_len = state.len() - 2 * n;
        let mut plant = Self {
            rhs: Rhs {
                data,
                dynamics,
                base,
                contacts,
                tau_ext: vec![0.0; n],
                free_len,
                tau_total: vec![0.0; n],
                coulomb: model.joints.iter().map(|j| j.friction).collect(),
                qdd: DVector::zeros(n),
                model,
            },
            integrator: DormandPrince::new(2 * n + free_len),
            tolerances,
            state,
            t: 0.0,
            dt,
            object_frames,
            force: Vector3::zeros(),
            view_data: data_for_view,
            last_tau: vec![0.0; n],
            stepped: false,
            derivative: vec![0.0; 2 * n + free_len],
        };
        let free = plant.state[2 * n..].to_vec();
        plant.force = plant.rhs.contact(q0, qd0, &free);
        Ok(plant)
    }

    /// q̈ at the current state under the torque `tau` (held), as the integrator sees it: the
    /// model's forward dynamics with contact and friction. For tests and checks; allocates.
    pub fn acceleration(&mut self, tau: &[f64]) -> Result<Vec<f64>, PlantError> {
        let n = self.dof();
        let len = 2 * n + self.rhs.free_len;
        let mut dy = vec![0.0; len];
        let y = self.state[..len].to_vec();
        self.rhs
            .derivative(&y, tau, &mut dy)
            .map_err(PlantError::Setup)?;
        dy.truncate(2 * n);
        Ok(dy.split_off(n))
    }

    /// Integrator statistics: (accepted, rejected) steps so far.
    pub fn step_counts(&self) -> (u64, u64) {
        (self.integrator.accepted, self.integrator.rejected)
    }

    /// Right-hand side evaluations of the integrator so far (for benchmarks).
    pub fn evaluations(&self) -> u64 {
        self.integrator.evaluations
    }
}

/// Orientation of a plate whose local +z is the wall's outward normal.
pub fn plate_rotation(normal: &Unit<Vector3<f64>>) -> nalgebra::UnitQuaternion<f64> {
    nalgebra::UnitQuaternion::rotation_between(&Vector3::z(), normal).unwrap_or_else(|| {
        // Antiparallel: half a turn about x.
        nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    })
}

impl AnalyticPlant {
    /// The contact points at the current state (empty without objects or out of contact).
    pub fn contact_samples(&self) -> &[super::contact::ContactSample] {
        self.rhs.contacts.as_ref().map_or(&[], |c| c.points())
    }
}

impl Plant for AnalyticPlant {
    fn dof(&self) -> usize {
        self.rhs.model.dof()
    }
    fn kind(&self) -> &'static str {
        "analytic"
    }
    fn sensors(&self) -> Sensors<'_> {
        let n = self.dof();
        let (q, qd) = (&self.state[..n], &self.state[n..2 * n]);
        Sensors {
            t: self.t,
            q,
            qd,
            force: self.force,
        }
    }
    fn step(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        let n = self.dof();
        let rhs = &mut self.rhs;
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| rhs.derivative(y, tau, dy);
        let t1 = self.t + self.dt;
        // Under the same held torque the right-hand side is the same function as over the last
        // period, so its last stage is the derivative where this one starts (bit-identical).
        if self.stepped && tau == self.last_tau.as_slice() {
            self.integrator.integrate_continuing(
                &mut f,
                self.t,
                t1,
                &mut self.state,
                &self.tolerances,
            )?;
        } else {
            self.integrator
                .integrate(&mut f, self.t, t1, &mut self.state, &self.tolerances)?;
        }
        self.t = t1;
        let m = self.rhs.free_len;
        for block in self.state[2 * n..2 * n + m].chunks_exact_mut(free_body::STATE_LEN) {
            free_body::renormalize(block);
        }
        let (q, rest) = self.state.split_at(n);
        let (qd, rest) = rest.split_at(n);
        self.force = self.rhs.contact(q, qd, &rest[..m]);
        self.last_tau.copy_from_slice(tau);
        self.stepped = true;
        Ok(())
    }
    fn acceleration_into(&mut self, out: &mut [f64]) {
        let n = self.dof();
        if !self.stepped {
            out.fill(0.0);
            return;
        }
        // The right-hand side at the current state: forward dynamics with the contact and the
        // friction the integrator applies (it leaves the contact force of this state as it was).
        let len = 2 * n + self.rhs.free_len;
        match self
            .rhs
            .derivative(&self.state[..len], &self.last_tau, &mut self.derivative)
        {
            Ok(()) => out.copy_from_slice(&self.derivative[n..2 * n]),
            Err(_) => out.fill(f64::NAN),
        }
    }
    fn frame_poses_into(&mut self, out: &mut Vec<Isometry3<f64>>) {
        let n = self.dof();
        let model = &self.rhs.model;
        forward_kinematics(model, &mut self.view_data, &self.state[..n]);
        out.clear();
        out.extend(
            (0..model.frames.len()).map(|f| self.rhs.base * frame_pose(model, &self.view_data, f)),
        );
    }
    fn object_poses_into(&self, out: &mut Vec<Isometry3<f64>>) {
        // Static objects stay where they are; a spring plate is drawn pushed in by its current
        // compression, its local +z along the normal (as the viewer's plate).
        out.clear();
        out.extend_from_slice(&self.object_frames);
        let Some(contacts) = &self.rhs.contacts else {
            return;
        };
        let n = self.dof();
        for (c, cube) in contacts.cubes().iter().enumerate() {
            let at = 2 * n + c * free_body::STATE_LEN;
            if let Some(slot) = out.get_mut(cube.object) {
                *slot = free_body::pose(&self.state[at..at + free_body::STATE_LEN]);
            }
        }
        for o in contacts.objects() {
            if let (ObjectGeometry::Plate { frame, .. }, Some(slot)) =
                (&o.geometry, out.get_mut(o.object))
            {
                let normal = Unit::new_unchecked(frame.rotation * Vector3::x());
                let depth = contacts.compression(o.object);
                *slot = Isometry3::from_parts(
                    (frame.translation.vector - normal.into_inner() * depth).into(),
                    plate_rotation(&normal),
                );
            }
        }
    }
    fn contacts_into(&self, out: &mut Vec<ContactPoint>) {
        out.clear();
        out.extend(self.contact_samples().iter().map(|c| ContactPoint {
            point: c.point,
            force: c.force,
            object: Some(c.object),
            body: Some(c.body),
        }));
    }
    fn object_forces_into(&self, out: &mut [Vector3<f64>]) {
        out.fill(Vector3::zeros());
        if let Some(contacts) = &self.rhs.contacts {
            for (slot, f) in out.iter_mut().zip(contacts.object_forces()) {
                *slot = *f;
            }
        }
    }
    fn plate_displacement(&self, i: usize) -> Option<f64> {
        let contacts = self.rhs.contacts.as_ref()?;
        let plate = contacts
            .objects()
            .iter()
            .any(|o| o.object == i && matches!(o.geometry, ObjectGeometry::Plate { .. }));
        plate.then(|| contacts.compression(i))
    }
    fn track_energy(&mut self, _model: &Arc<Model>, _base: &Isometry3<f64>) -> bool {
        let n = self.dof();
        let len = 2 * n + self.rhs.free_len;
        if self.state.len() == len {
            // W_e and D start at zero; the integrator gets room for them outside its error
            // control. Its carried step is kept, so a plant that has stepped goes on alike.
            self.state.extend_from_slice(&[0.0, 0.0]);
            let h = self.integrator.h;
            let (accepted, rejected) = (self.integrator.accepted, self.integrator.rejected);
            self.integrator = DormandPrince::with_free_tail(len, 2);
            self.integrator.h = h;
            self.integrator.accepted = accepted;
            self.integrator.rejected = rejected;
        }
        true
    }
    fn energy_flows(&self) -> Option<EnergyFlows> {
        let len = 2 * self.dof() + self.rhs.free_len;
        (self.state.len() == len + 2).then(|| EnergyFlows {
            contact_work: self.state[len],
            friction_loss: self.state[len + 1],
        })
    }
}
