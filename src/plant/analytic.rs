//! The analytic plant: a dynamic model integrated by Dormand–Prince between control instants, with
//! compliant walls as unilateral spring-dampers on the ee along their normals (the seeds'
//! environment model). Rigid walls, tables and cubes have no analytic counterpart.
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

use super::ode::{DormandPrince, Tolerances};
use super::{ContactPoint, EnergyFlows, Plant, PlantError, Sensors};
use crate::dynamics::{Data, Dynamics};
use crate::kinematics::{forward_kinematics, frame_jacobian_at, frame_pose};
use crate::multibody::Model;
use nalgebra::{DMatrix, DVector, Isometry3, Unit, Vector3};
use std::sync::Arc;

/// v_s of the regularised Coulomb friction, rad/s (revolute) or m/s (prismatic): the speed at
/// which the friction reaches F_c.
pub const STICTION_VELOCITY: f64 = 1e-2;

/// The regularised Coulomb friction torque of a joint with friction `f_c` moving at `qd`.
pub fn coulomb_friction(f_c: f64, qd: f64) -> f64 {
    -f_c * (qd / STICTION_VELOCITY).clamp(-1.0, 1.0)
}

/// A plate on a spring: pushes the ee out along `normal` when it is behind the surface at `point`.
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
    walls: Vec<SpringWall>,
    jac: DMatrix<f64>,
    tau_total: Vec<f64>,
    /// F_c per joint (URDF `<dynamics friction>`), all zero on most robots.
    coulomb: Vec<f64>,
    qdd: DVector<f64>,
    /// World position of the ee at the state of the last [`Rhs::contact`] call with walls.
    ee_world: Vector3<f64>,
    /// Each wall's force on the robot at that state, in `walls` order.
    wall_forces: Vec<Vector3<f64>>,
}

impl Rhs {
    /// Contact force on the robot (world) and the ee state, at (q, q̇).
    fn contact(&mut self, q: &[f64], qd: &[f64]) -> Vector3<f64> {
        if self.walls.is_empty() {
            return Vector3::zeros();
        }
        forward_kinematics(&self.model, &mut self.data, q);
        frame_jacobian_at(&self.model, &self.data, self.model.ee_frame, &mut self.jac);
        let x = self.base
            * nalgebra::Point3::from(
                frame_pose(&self.model, &self.data, self.model.ee_frame)
                    .translation
                    .vector,
            );
        let mut xd_base = Vector3::zeros();
        for (i, v) in qd.iter().enumerate() {
            for r in 0..3 {
                xd_base[r] += self.jac[(r, i)] * v;
            }
        }
        let xd = self.base.rotation * xd_base;
        self.ee_world = x.coords;
        for (slot, w) in self.wall_forces.iter_mut().zip(&self.walls) {
            *slot = w.force(&x.coords, &xd);
        }
        self.wall_forces.iter().sum::<Vector3<f64>>()
    }

    /// dy of the state y = (q, q̇) or, when tracking energy, (q, q̇, W_e, D).
    fn derivative(&mut self, y: &[f64], tau: &[f64], dy: &mut [f64]) -> Result<(), String> {
        let n = tau.len();
        let (q, qd) = (&y[..n], &y[n..2 * n]);
        let f = self.contact(q, qd);
        // τ_ext = J_vᵀ f with f rotated into the base frame (the Jacobian is in base axes).
        let f_base = self.base.rotation.inverse() * f;
        let in_contact = !self.walls.is_empty();
        for (i, (total, applied)) in self.tau_total.iter_mut().zip(tau).enumerate() {
            let ext = if in_contact {
                (0..3).map(|r| self.jac[(r, i)] * f_base[r]).sum()
            } else {
                0.0
            };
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
        if dy.len() > 2 * n {
            // The flows' rates at this state: τ_extᵀ q̇ (what is left of τ_total once the applied
            // torque and the Coulomb part are taken out) and F_v q̇² − τ_coulombᵀ q̇.
            let viscous = self.dynamics.friction();
            let (mut contact, mut loss) = (0.0, 0.0);
            for i in 0..n {
                let coulomb = if self.coulomb[i] > 0.0 {
                    coulomb_friction(self.coulomb[i], qd[i])
                } else {
                    0.0
                };
                if in_contact {
                    contact += (0..3).map(|r| self.jac[(r, i)] * f_base[r]).sum::<f64>() * qd[i];
                }
                loss += viscous[i] * qd[i] * qd[i] - coulomb * qd[i];
            }
            dy[2 * n] = contact;
            dy[2 * n + 1] = loss;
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
    n_objects: usize,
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
    /// robot's root in the world. `n_objects` is the scene's object count (poses are reported for
    /// spring walls only; other objects are rejected before this point).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: Arc<Model>,
        dynamics: Box<dyn Dynamics>,
        base: Isometry3<f64>,
        walls: Vec<SpringWall>,
        n_objects: usize,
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
        let mut plant = Self {
            rhs: Rhs {
                data,
                dynamics,
                base,
                wall_forces: vec![Vector3::zeros(); walls.len()],
                walls,
                jac: DMatrix::zeros(6, n),
                tau_total: vec![0.0; n],
                coulomb: model.joints.iter().map(|j| j.friction).collect(),
                qdd: DVector::zeros(n),
                ee_world: Vector3::zeros(),
                model,
            },
            integrator: DormandPrince::new(2 * n),
            tolerances,
            state,
            t: 0.0,
            dt,
            n_objects,
            force: Vector3::zeros(),
            view_data: data_for_view,
            last_tau: vec![0.0; n],
            stepped: false,
            derivative: vec![0.0; 2 * n],
        };
        plant.force = plant.rhs.contact(q0, qd0);
        Ok(plant)
    }

    /// q̈ at the current state under the torque `tau` (held), as the integrator sees it: the
    /// model's forward dynamics with contact and friction. For tests and checks; allocates.
    pub fn acceleration(&mut self, tau: &[f64]) -> Result<Vec<f64>, PlantError> {
        let n = self.dof();
        let mut dy = vec![0.0; 2 * n];
        let y = self.state[..2 * n].to_vec();
        self.rhs
            .derivative(&y, tau, &mut dy)
            .map_err(PlantError::Setup)?;
        Ok(dy.split_off(n))
    }

    /// Integrator statistics: (accepted, rejected) steps so far.
    pub fn step_counts(&self) -> (u64, u64) {
        (self.integrator.accepted, self.integrator.rejected)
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
    /// The ee in the world at the current state. Only the walls need it, and with walls
    /// [`Rhs::contact`] has just computed it for the current state (after `new` and each step).
    fn ee_world(&self) -> Vector3<f64> {
        self.rhs.ee_world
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
        self.integrator
            .integrate(&mut f, self.t, t1, &mut self.state, &self.tolerances)?;
        self.t = t1;
        let (q, qd) = (&self.state[..n], &self.state[n..2 * n]);
        self.force = self.rhs.contact(q, qd);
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
        match self
            .rhs
            .derivative(&self.state[..2 * n], &self.last_tau, &mut self.derivative)
        {
            Ok(()) => out.copy_from_slice(&self.derivative[n..]),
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
        // Only spring plates exist here; each is drawn pushed in by the current compression.
        out.clear();
        out.resize(self.n_objects, Isometry3::identity());
        let x = self.ee_world();
        for w in &self.rhs.walls {
            let depth = (w.point - x).dot(&w.normal).max(0.0);
            if w.object < out.len() {
                out[w.object] = Isometry3::from_parts(
                    (w.point - w.normal.into_inner() * depth).into(),
                    plate_rotation(&w.normal),
                );
            }
        }
    }
    fn contacts_into(&self, out: &mut Vec<ContactPoint>) {
        out.clear();
        if self.force != Vector3::zeros() {
            out.push(ContactPoint {
                point: self.ee_world(),
                force: self.force,
                object: match self.rhs.walls.as_slice() {
                    [only] => Some(only.object),
                    _ => None,
                },
                // The walls push on the tool point, which rides on the ee frame's body.
                body: self.rhs.model.frames[self.rhs.model.ee_frame].body,
            });
        }
    }
    fn object_forces_into(&self, out: &mut [Vector3<f64>]) {
        out.fill(Vector3::zeros());
        for (wall, f) in self.rhs.walls.iter().zip(&self.rhs.wall_forces) {
            if let Some(slot) = out.get_mut(wall.object) {
                *slot += f;
            }
        }
    }
    fn plate_displacement(&self, i: usize) -> Option<f64> {
        let wall = self.rhs.walls.iter().find(|w| w.object == i)?;
        Some((wall.point - self.ee_world()).dot(&wall.normal).max(0.0))
    }
    fn track_energy(&mut self, _model: &Arc<Model>, _base: &Isometry3<f64>) -> bool {
        let n = self.dof();
        if self.state.len() == 2 * n {
            // W_e and D start at zero; the integrator gets room for them outside its error
            // control. Its carried step is kept, so a plant that has stepped goes on alike.
            self.state.extend_from_slice(&[0.0, 0.0]);
            let h = self.integrator.h;
            let (accepted, rejected) = (self.integrator.accepted, self.integrator.rejected);
            self.integrator = DormandPrince::with_free_tail(2 * n, 2);
            self.integrator.h = h;
            self.integrator.accepted = accepted;
            self.integrator.rejected = rejected;
        }
        true
    }
    fn energy_flows(&self) -> Option<EnergyFlows> {
        let n = self.dof();
        (self.state.len() == 2 * n + 2).then(|| EnergyFlows {
            contact_work: self.state[2 * n],
            friction_loss: self.state[2 * n + 1],
        })
    }
}
