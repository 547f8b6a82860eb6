//! The rapier plant: the engine world of [`crate::engine`] behind the [`Plant`] trait.
//!
//! Energy flows ([`Plant::track_energy`]) are the plant's estimates from what a step leaves: the
//! contacts' work from the contact forces of the step at their points, τ_ext = Σ J_pᵀ f (J_p at
//! the state after the step), times the mean of q̇ before and after the step (trapezoid over the
//! step), and the friction's loss as the trapezoid of F_v q̇² + F_c |q̇|. What the engine's
//! solver does within the step is not visible, so the audit's residual on this plant is the
//! engine's own energy error plus these estimates' error.

use super::{ContactPoint, EnergyFlows, Plant, PlantError, Sensors};
use crate::engine::{RapierWorld, SolverSettings, WorldObject};
use crate::kinematics::forward_kinematics;
use crate::kinematics::jacobian::add_point_force_torques;
use crate::multibody::{Data, Model};
use nalgebra::{Isometry3, Point3, Vector3};
use std::sync::Arc;

/// Contacts a step is expected to have at most (the buffer grows beyond, once).
pub const CONTACT_CAPACITY: usize = 64;

/// The robot and its world objects in rapier; each [`Plant::step`] applies the torque over one
/// engine step.
pub struct RapierPlant {
    world: RapierWorld,
    t: f64,
    dt: f64,
    /// The sensors of the current state, read from the world once after each step so that
    /// [`Plant::sensors`] can lend them without allocating.
    q: Vec<f64>,
    qd: Vec<f64>,
    /// q̇ before the last step: (q̇ − this) / dt is the acceleration rapier integrated.
    qd_before: Vec<f64>,
    contacts: Vec<ContactPoint>,
    force: Vector3<f64>,
    /// The energy flows' estimator, once asked for.
    energy: Option<FlowEstimate>,
}

/// The workspace and the running sums of the rapier plant's energy flows.
struct FlowEstimate {
    model: Arc<Model>,
    to_model: Isometry3<f64>,
    data: Data,
    tau_ext: Vec<f64>,
    flows: EnergyFlows,
}

impl FlowEstimate {
    /// Adds the step that went from `qd_before` to (`q`, `qd`) under `contacts`.
    fn add_step(
        &mut self,
        dt: f64,
        q: &[f64],
        qd: &[f64],
        qd_before: &[f64],
        contacts: &[ContactPoint],
    ) {
        self.tau_ext.fill(0.0);
        if !contacts.is_empty() {
            forward_kinematics(&self.model, &mut self.data, q);
            for c in contacts {
                let Some(body) = c.body else { continue };
                let point = (self.to_model * Point3::from(c.point)).coords;
                let force = self.to_model.rotation * c.force;
                add_point_force_torques(
                    &self.model,
                    &self.data,
                    body,
                    &point,
                    &force,
                    &mut self.tau_ext,
                );
            }
        }
        for (i, joint) in self.model.joints.iter().enumerate() {
            let (a, b) = (qd_before[i], qd[i]);
            self.flows.contact_work += self.tau_ext[i] * 0.5 * (a + b) * dt;
            self.flows.friction_loss += (joint.damping * 0.5 * (a * a + b * b)
                + joint.friction * 0.5 * (a.abs() + b.abs()))
                * dt;
        }
    }
}

impl RapierPlant {
    /// A rapier world of `model` at `base` among `objects`, stepped by `dt` (s) with `settings`,
    /// the robot at (`q0`, `qd0`). [`PlantError::Robot`] if the robot cannot be built,
    /// [`PlantError::Setup`] for any other bad input.
    pub fn new(
        model: &Model,
        base: Isometry3<f64>,
        objects: &[WorldObject],
        dt: f64,
        settings: SolverSettings,
        q0: &[f64],
        qd0: &[f64],
    ) -> Result<Self, PlantError> {
        let mut world = RapierWorld::with_settings(model, base, objects, dt, settings).map_err(
            |e| match e {
                crate::engine::EngineError::BadRobot { .. } => PlantError::Robot(e.to_string()),
                e => PlantError::Setup(e.to_string()),
            },
        )?;
        world.set_state(q0, qd0);
        let n = model.dof();
        let mut plant = Self {
            world,
            t: 0.0,
            dt,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qd_before: vec![0.0; n],
            // Room for the contacts of a busy step, so that contacts appearing mid-run do not
            // grow the buffer inside the loop.
            contacts: Vec::with_capacity(CONTACT_CAPACITY),
            force: Vector3::zeros(),
            energy: None,
        };
        plant.read_sensors();
        plant.qd_before.copy_from_slice(&plant.qd);
        Ok(plant)
    }

    /// Adds each joint's armature (kg m² or kg) to the multibody's mass matrix diagonal
    /// ([`RapierWorld::set_armature`]); the length must be the robot's DoF.
    pub fn set_armature(&mut self, armature: &[f64]) -> Result<(), PlantError> {
        if armature.len() != self.dof() {
            return Err(PlantError::Setup(format!(
                "armature: expected {} values (one per joint), got {}",
                self.dof(),
                armature.len()
            )));
        }
        self.world.set_armature(armature);
        Ok(())
    }

    /// Starts object `object` (a cube) moving: `linear` velocity of its centre (m/s) and
    /// `angular` velocity (rad/s), world frame. [`PlantError::Setup`] for an object that is not
    /// a free body.
    pub fn set_object_velocity(
        &mut self,
        object: usize,
        linear: &Vector3<f64>,
        angular: &Vector3<f64>,
    ) -> Result<(), PlantError> {
        if self.world.set_object_velocity(object, linear, angular) {
            Ok(())
        } else {
            Err(PlantError::Setup(format!(
                "object {object} is not a free body: only a cube can be given a velocity"
            )))
        }
    }

    /// The rapier world.
    pub fn world(&self) -> &RapierWorld {
        &self.world
    }

    fn read_sensors(&mut self) {
        self.world.q_into(&mut self.q);
        self.world.qd_into(&mut self.qd);
        self.world.contacts_into(&mut self.contacts);
        // Summed in contact order, as RapierWorld::contact_force_on_robot does.
        self.force = self.contacts.iter().map(|c| c.force).sum();
    }
}

impl Plant for RapierPlant {
    fn dof(&self) -> usize {
        self.q.len()
    }
    fn kind(&self) -> &'static str {
        "rapier"
    }
    fn sensors(&self) -> Sensors<'_> {
        Sensors {
            t: self.t,
            q: &self.q,
            qd: &self.qd,
            force: self.force,
        }
    }
    fn step(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        self.qd_before.copy_from_slice(&self.qd);
        self.world.step(tau);
        self.t += self.dt;
        self.read_sensors();
        if let Some(e) = &mut self.energy {
            e.add_step(self.dt, &self.q, &self.qd, &self.qd_before, &self.contacts);
        }
        Ok(())
    }
    fn frame_poses_into(&mut self, out: &mut Vec<Isometry3<f64>>) {
        self.world.frame_poses_into(out);
    }
    fn object_poses_into(&self, out: &mut Vec<Isometry3<f64>>) {
        self.world.object_poses_into(out);
    }
    fn contacts_into(&self, out: &mut Vec<ContactPoint>) {
        out.clear();
        out.extend_from_slice(&self.contacts);
    }
    fn acceleration_into(&mut self, out: &mut [f64]) {
        // Semi-implicit Euler: the velocity change over the step is dt times the acceleration
        // the solver applied (zero before the first step, where qd_before is qd0).
        for ((a, now), before) in out.iter_mut().zip(&self.qd).zip(&self.qd_before) {
            *a = (now - before) / self.dt;
        }
    }
    fn object_forces_into(&self, out: &mut [Vector3<f64>]) {
        out.fill(Vector3::zeros());
        for c in &self.contacts {
            if let Some(slot) = c.object.and_then(|i| out.get_mut(i)) {
                *slot += c.force;
            }
        }
    }
    fn plate_displacement(&self, i: usize) -> Option<f64> {
        self.world.plate_displacement(i)
    }
    fn track_energy(&mut self, model: &Arc<Model>, base: &Isometry3<f64>) -> bool {
        if self.energy.is_none() {
            self.energy = Some(FlowEstimate {
                data: Data::new(model),
                tau_ext: vec![0.0; model.dof()],
                model: model.clone(),
                to_model: base.inverse(),
                flows: EnergyFlows::default(),
            });
        }
        true
    }
    fn energy_flows(&self) -> Option<EnergyFlows> {
        self.energy.as_ref().map(|e| e.flows)
    }
}
