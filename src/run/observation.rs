//! [`Observation`]: what a caller stepping a run sees of the state at the current step, the row
//! the next step records (t = k·dt), computed on demand into buffers made once.

use crate::multibody::Model;
use crate::plant::{Plant, Sensors};
use crate::reference::{RefSample, Reference};
use crate::scene::Space;
use crate::task::{Task, TaskError, POSE_ROWS};
use nalgebra::{Isometry3, Matrix3, Vector3, Vector6};
use std::sync::Arc;

/// The state at the current step as the law senses it (`[sensors]`: the sensed q, q̇ and contact
/// force, held between control instants; the true values for a channel without a model), the
/// tool in the world from them, and the reference sample the law receives at t. The per-object
/// forces are the true ones (no sensor models them). Filled in place (no allocation after the first);
/// copy what must outlive the next step.
#[derive(Debug, Clone)]
pub struct Observation {
    /// Time, s (the step count times dt).
    pub t: f64,
    /// Joint positions (rad or m), URDF order.
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qd: Vec<f64>,
    /// The tool's position in the world, m (the CSV's `ee_*`).
    pub ee_pos: Vector3<f64>,
    /// The tool's orientation in the world.
    pub ee_rot: Matrix3<f64>,
    /// The tool's twist in the world, linear first (m/s, rad/s).
    pub ee_vel: Vector6<f64>,
    /// The total contact force the environment exerts on the robot, world, N (the CSV's `f_*`,
    /// or `f_sensed_*` with a `[sensors.force]` model).
    pub force: Vector3<f64>,
    /// The force each scene object exerts on the robot, in `[[objects]]` order.
    pub object_forces: Vec<Vector3<f64>>,
    /// The reference sample at t, in the space the law receives ([`Observation::space`]).
    pub reference: RefSample,
    /// What `reference` is: joint positions or the tool's world position.
    pub space: Space,
}

/// Fills an [`Observation`] from a plant and a reference.
pub(super) struct Observer {
    pub observation: Observation,
    tool: Task,
    /// The step the observation was last filled at.
    at: Option<usize>,
}

impl Observer {
    pub fn new(
        model: Arc<Model>,
        base: Isometry3<f64>,
        objects: usize,
        reference_dim: usize,
        space: Space,
    ) -> Result<Self, TaskError> {
        let n = model.dof();
        Ok(Self {
            observation: Observation {
                t: 0.0,
                q: vec![0.0; n],
                qd: vec![0.0; n],
                ee_pos: Vector3::zeros(),
                ee_rot: Matrix3::identity(),
                ee_vel: Vector6::zeros(),
                force: Vector3::zeros(),
                object_forces: vec![Vector3::zeros(); objects],
                reference: RefSample::zeros(reference_dim),
                space,
            },
            // The tool's pose and twist only: no σ_min, no J̇ q̇.
            tool: Task::in_world(model, &POSE_ROWS, base, 0.0)?.computing(false, false),
            at: None,
        })
    }

    /// The observation at step `k` (time `t`) of what the law senses, `sensors`, filled unless
    /// it already is.
    pub fn observe(
        &mut self,
        k: usize,
        t: f64,
        sensors: &Sensors,
        plant: &dyn Plant,
        reference: &dyn Reference,
    ) -> &Observation {
        if self.at == Some(k) {
            return &self.observation;
        }
        let o = &mut self.observation;
        o.t = t;
        o.q.copy_from_slice(sensors.q);
        o.qd.copy_from_slice(sensors.qd);
        o.force = sensors.force;
        plant.object_forces_into(&mut o.object_forces);
        if o.q.iter().chain(&o.qd).all(|v| v.is_finite()) {
            let tool = self.tool.update(&o.q, &o.qd);
            o.ee_pos = tool.x_world;
            o.ee_rot = *tool.rotation.to_rotation_matrix().matrix();
            o.ee_vel = tool.twist;
        } else {
            o.ee_pos = Vector3::repeat(f64::NAN);
            o.ee_rot = Matrix3::repeat(f64::NAN);
            o.ee_vel = Vector6::repeat(f64::NAN);
        }
        reference.sample_into(t, &mut o.reference);
        self.at = Some(k);
        &self.observation
    }
}
