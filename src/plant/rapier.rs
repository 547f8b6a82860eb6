//! The rapier plant: the engine world of [`crate::engine`] behind the [`Plant`] trait.

use super::{ContactPoint, Plant, PlantError, Sensors};
use crate::engine::{RapierWorld, WorldObject};
use crate::robot::Model;
use nalgebra::Isometry3;

pub struct RapierPlant {
    world: RapierWorld,
    t: f64,
    dt: f64,
    dof: usize,
}

impl RapierPlant {
    pub fn new(
        model: &Model,
        base: Isometry3<f64>,
        objects: &[WorldObject],
        dt: f64,
        q0: &[f64],
        qd0: &[f64],
    ) -> Result<Self, PlantError> {
        let mut world = RapierWorld::new(model, base, objects, dt)
            .map_err(|e| PlantError::Setup(e.to_string()))?;
        world.set_state(q0, qd0);
        Ok(Self {
            world,
            t: 0.0,
            dt,
            dof: model.dof(),
        })
    }

    pub fn world(&self) -> &RapierWorld {
        &self.world
    }
}

impl Plant for RapierPlant {
    fn dof(&self) -> usize {
        self.dof
    }
    fn kind(&self) -> &'static str {
        "rapier"
    }
    fn sensors(&self) -> Sensors {
        Sensors {
            t: self.t,
            q: self.world.q(),
            qd: self.world.qd(),
            force: self.world.contact_force_on_robot(),
        }
    }
    fn step(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        self.world.step(tau);
        self.t += self.dt;
        Ok(())
    }
    fn frame_poses(&self) -> Vec<Isometry3<f64>> {
        self.world.frame_poses()
    }
    fn object_poses(&self) -> Vec<Isometry3<f64>> {
        self.world.object_poses()
    }
    fn contacts(&self) -> Vec<ContactPoint> {
        self.world
            .contacts()
            .into_iter()
            .map(|c| ContactPoint {
                point: c.point,
                force: c.force,
            })
            .collect()
    }
    fn plate_displacement(&self, i: usize) -> Option<f64> {
        self.world.plate_displacement(i)
    }
}
