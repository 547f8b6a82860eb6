//! The wrist force/torque sensor of a run (`[sensors.ft]`): at each control instant, the wrench
//! the distal side of the sensor's link exerts on the sensor ([`crate::dynamics::ft`]: RNEA over
//! the distal subtree at the plant's q, q̇, q̈, with the plant's contact forces on the distal
//! bodies), in the link's frame, then tared, then through the channel model of
//! [`super::sensors`] (delay, bias and noise, quantisation).
//!
//! Both plants give the sensor the same inputs: their state, the acceleration of the step that
//! ended at the sample (the analytic plant's right-hand side; rapier's velocity change over its
//! step) and their contacts, each naming the robot body it pushes on. Before the first step q̈ is
//! zero, so the t = 0 reading of a robot started at rest is its static load, which `tare`
//! removes.
//!
//! With `controller.force_source = "ft"` the force laws read the sensed force rotated into the
//! world: tared, at rest, that is the contact force on the robot (the laws' convention).

use super::sensors::{Channel, Gaussian};
use crate::dynamics::ft::{sensor_wrench, BodyForce};
use crate::multibody::{Data, Model};
use crate::plant::{ContactPoint, Plant};
use crate::scene::FtConfig;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};

/// The trace columns of the F/T sensor's reading: force (N) then moment (N m), sensor frame.
pub const FT_NAMES: [&str; 6] = ["ft_fx", "ft_fy", "ft_fz", "ft_tx", "ft_ty", "ft_tz"];

/// The sensor's noise stream (the other channels use 1 to 3).
const FT_STREAM: u64 = 4;

/// The sensor's state for one run; buffers made once.
pub(super) struct FtStage {
    /// The body whose joint carries the sensor.
    body: usize,
    tare: bool,
    /// The t = 0 reading, subtracted once taken when `tare` is on.
    offset: Option<[f64; 6]>,
    channel: Channel,
    data: Data,
    qdd: Vec<f64>,
    contacts: Vec<ContactPoint>,
    forces: Vec<BodyForce>,
    /// The tared true reading of the latest sample.
    reading: [f64; 6],
    /// The sensor frame's world orientation at the latest sample.
    rotation: UnitQuaternion<f64>,
    /// The step of the latest sample.
    at: Option<usize>,
}

impl FtStage {
    /// The sensor `config` describes at `body` of `model` (the link was resolved when the run
    /// was built), its noise seeded by `seed`.
    pub fn new(config: &FtConfig, body: usize, model: &Model, seed: u64) -> Self {
        let capacity = crate::plant::rapier::CONTACT_CAPACITY;
        FtStage {
            body,
            tare: config.tare,
            offset: None,
            channel: Channel::new(&config.channel(), 6, Gaussian::new(seed, FT_STREAM)),
            data: Data::new(model),
            qdd: vec![0.0; model.dof()],
            contacts: Vec::with_capacity(capacity),
            forces: Vec::with_capacity(capacity),
            reading: [0.0; 6],
            rotation: UnitQuaternion::identity(),
            at: None,
        }
    }

    /// Samples the plant's state of step `k` (a control instant), once however often asked.
    /// `base` places the model's frame in the world (contacts are given in the world).
    pub fn sample(
        &mut self,
        k: usize,
        plant: &mut dyn Plant,
        model: &Model,
        base: &Isometry3<f64>,
    ) {
        if self.at == Some(k) {
            return;
        }
        self.at = Some(k);
        plant.acceleration_into(&mut self.qdd);
        plant.contacts_into(&mut self.contacts);
        let to_model = base.inverse();
        self.forces.clear();
        self.forces.extend(self.contacts.iter().filter_map(|c| {
            Some(BodyForce {
                body: c.body?,
                point: (to_model * nalgebra::Point3::from(c.point)).coords,
                force: to_model.rotation * c.force,
            })
        }));
        let sensors = plant.sensors();
        let w = sensor_wrench(
            model,
            &mut self.data,
            sensors.q,
            sensors.qd,
            &self.qdd,
            self.body,
            &self.forces,
        );
        let truth = [
            w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z,
        ];
        if self.tare && self.offset.is_none() {
            self.offset = Some(truth);
        }
        let offset = self.offset.unwrap_or([0.0; 6]);
        for ((r, t), o) in self.reading.iter_mut().zip(truth).zip(offset) {
            *r = t - o;
        }
        self.rotation = base.rotation * self.data.body_pose[self.body].rotation;
        self.channel.sample(&self.reading);
    }

    /// The sensed force of the latest sample rotated into the world, N: what the force laws read
    /// with `force_source = "ft"`.
    pub fn force_world(&self) -> Vector3<f64> {
        let out = &self.channel.out;
        self.rotation * Vector3::new(out[0], out[1], out[2])
    }

    /// Writes the sensed reading into the sample's extras from their first column; returns the
    /// number of columns written (six).
    pub fn fill(&self, extras: &mut [(String, f64)]) -> usize {
        for (slot, v) in extras.iter_mut().zip(&self.channel.out) {
            slot.1 = *v;
        }
        FT_NAMES.len()
    }
}

/// The body whose joint carries a sensor at `link` of `model`, or why no joint does there
/// (the message says what was expected and what `link` is).
pub fn sensor_body(model: &Model, link: &str) -> Result<usize, String> {
    if let Some(body) = model.bodies.iter().position(|b| b.name == link) {
        return Ok(body);
    }
    let moving: Vec<&str> = model.bodies.iter().map(|b| b.name.as_str()).collect();
    match model.frame_index(link).map(|f| model.frames[f].body) {
        Some(Some(b)) => Err(format!(
            "expected a link with a moving joint, got '{link}', welded to '{}' by fixed joints (the model merges them, so no joint carries the sensor there; '{}' holds it and the links beyond)",
            model.bodies[b].name, model.bodies[b].name
        )),
        Some(None) => Err(format!(
            "expected a link with a moving joint, got '{link}', fixed to the base (no distal bodies move beyond it); links with moving joints: {}",
            moving.join(", ")
        )),
        None => Err(format!(
            "expected a link of the robot, got '{link}'; links with moving joints: {}",
            moving.join(", ")
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::model;

    #[test]
    fn the_sensor_sits_at_a_moving_link_and_says_why_not_elsewhere() {
        let m = model("scara3");
        let last = m.bodies.len() - 1;
        assert_eq!(sensor_body(&m, &m.bodies[last].name), Ok(last));
        let e = sensor_body(&m, "no_such_link").unwrap_err();
        assert!(
            e.contains("expected a link of the robot, got 'no_such_link'"),
            "{e}"
        );
        let root = &m.frames.iter().find(|f| f.body.is_none()).unwrap().name;
        let e = sensor_body(&m, root).unwrap_err();
        assert!(e.contains("fixed to the base"), "{e}");
    }
}
