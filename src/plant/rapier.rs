//! The rapier plant: the engine world of [`crate::engine`] behind the [`Plant`] trait.

use super::{ContactPoint, Plant, PlantError, Sensors};
use crate::engine::{RapierWorld, SolverSettings, WorldObject};
use crate::multibody::Model;
use nalgebra::{Isometry3, Vector3};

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
}
