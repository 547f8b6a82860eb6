//! [`TaskLaw`]: the skeleton every operational-space inverse-dynamics law shares, so that each
//! law writes only its task acceleration (and the task force it cancels): the ee task, the
//! internal model, the optional force filter, the reference and error buffers, the task force
//! and acceleration, and the torque resolution with its null-space posture
//! ([`ResolvedTorque`]). A law calls [`TaskLaw::sense_force`] (if it filters), then
//! [`TaskLaw::start`], fills [`TaskLaw::a`] (and [`TaskLaw::f_t`]), and ends with
//! [`TaskLaw::resolve`]; its summary facts come from [`TaskLaw::info`].
//!
//! A law told the drive's effort limits ([`TaskLaw::with_effort_limits`]) knows after each
//! [`TaskLaw::resolve`] whether its command exceeds them ([`TaskLaw::saturated`]): the actuator
//! stage of the run will clip it there, and a law with an integrator holds it at the next
//! control instant (conditional-integration anti-windup). The law only looks; it never clips.

use super::force_filter::ForceFilter;
use super::nullspace::NullSpacePosture;
use super::operational_space::{gains_info, task_info, Desired, EeTask, ResolvedTorque};
use super::{ControlError, ControlInput};
use crate::dynamics::Dynamics;
use nalgebra::{DVector, Vector3};

/// See the module documentation.
pub struct TaskLaw {
    /// The ee task, in the internal model's kinematics.
    pub task: EeTask,
    dynamics: Box<dyn Dynamics>,
    /// The low-pass on the sensed force, for the laws that use a force.
    filter: Option<ForceFilter>,
    /// x_d, ẋ_d, ẍ_d along the task axes, this step.
    pub desired: Desired,
    /// The task error towards the law's target ([`EeTask::error_into`]).
    pub error: DVector<f64>,
    /// The force the law cancels, along the task axes (zero unless it sets it).
    pub f_t: DVector<f64>,
    /// The commanded task acceleration.
    pub a: DVector<f64>,
    torque: ResolvedTorque,
    /// The drive's effort limit per joint (N m or N, infinite where there is none), when the law
    /// is told them.
    effort_limits: Option<Vec<f64>>,
    /// Whether the latest resolved torque exceeded an effort limit.
    saturated: bool,
}

impl TaskLaw {
    /// The skeleton of a law on `task` with the internal model `dynamics`.
    pub fn new(task: EeTask, dynamics: Box<dyn Dynamics>) -> Self {
        let m = task.dim();
        Self {
            torque: ResolvedTorque::for_task(&task),
            task,
            dynamics,
            filter: None,
            desired: Desired::new(m),
            error: DVector::zeros(m),
            f_t: DVector::zeros(m),
            a: DVector::zeros(m),
            effort_limits: None,
            saturated: false,
        }
    }

    /// Told the drive's effort limits (one per joint, `None`: the torque is applied as asked),
    /// so that [`Self::saturated`] says when the command will be clipped.
    pub fn with_effort_limits(mut self, limits: Option<Vec<f64>>) -> Self {
        self.effort_limits = limits;
        self
    }

    /// True when the torque of the latest [`Self::resolve`] exceeds an effort limit on some
    /// joint, by the actuator stage's criterion (|τᵢ| > limitᵢ); false without limits.
    pub fn saturated(&self) -> bool {
        self.saturated
    }

    /// With the force filter a law that uses the sensed force runs it through.
    pub fn with_filter(mut self, filter: ForceFilter) -> Self {
        self.filter = Some(filter);
        self
    }

    /// With a joint posture run in the task's null space.
    pub fn with_posture(mut self, posture: Option<NullSpacePosture>) -> Self {
        self.torque = self.torque.with_posture(posture);
        self
    }

    /// m, the task's rows.
    pub fn dim(&self) -> usize {
        self.a.len()
    }

    /// The sensed force through the filter (world axes): the first thing a force-using law does
    /// each step. Without a filter, the sensed force itself.
    pub fn sense_force(&mut self, input: &ControlInput) -> Vector3<f64> {
        match &mut self.filter {
            Some(filter) => filter.update(&input.sensors.force, input.dt),
            None => input.sensors.force,
        }
    }

    /// Drops the filter's memory and takes the raw sensed force as this step's force (what a law
    /// does when the contact it was filtering is lost); the raw force.
    pub fn restart_force(&mut self, input: &ControlInput) -> Vector3<f64> {
        if let Some(filter) = &mut self.filter {
            filter.restart(&input.sensors.force);
        }
        input.sensors.force
    }

    /// The task's kinematics at the sensed state (refused near a singularity, as the task's
    /// policy says) and the reference along the task axes into [`Self::desired`].
    pub fn start(&mut self, law: &str, input: &ControlInput) -> Result<(), ControlError> {
        let s = input.sensors;
        self.task.checked(law, input.t, s.q, s.qd)?;
        self.task.desired_into(input, &mut self.desired)
    }

    /// The joint torque realising [`Self::a`] under the internal model, cancelling
    /// [`Self::f_t`] when `cancel_force`: the last thing every such law does.
    pub fn resolve(
        &mut self,
        input: &ControlInput,
        cancel_force: bool,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        let compensate = cancel_force.then_some(&self.f_t);
        self.torque.compute(
            self.dynamics.as_mut(),
            &self.task,
            input,
            &self.a,
            compensate,
            tau,
        )?;
        if let Some(limits) = &self.effort_limits {
            self.saturated = tau.iter().zip(limits).any(|(t, l)| t.abs() > *l);
        }
        Ok(())
    }

    /// g̃(q) of the internal model into `out`: the gravity part of the torque [`Self::resolve`]
    /// gives (for the passivity observer's port).
    pub fn gravity_into(&mut self, q: &[f64], out: &mut DVector<f64>) {
        self.dynamics.gravity(q, out);
    }

    /// ½ eᵀ Λ̃ diag(k) e with e the latest [`Self::error`] and Λ̃ the internal model's task
    /// inertia at `q`: the energy of a loop a = k e realised through inverse dynamics, which acts
    /// on the tool as the spring Λ̃ diag(k), J. `None` where Λ̃ cannot be formed.
    pub fn inner_spring_energy(&mut self, q: &[f64], k: &DVector<f64>) -> Option<f64> {
        let lambda = self
            .torque
            .task_inertia(self.dynamics.as_mut(), &self.task, q)?;
        let mut energy = 0.0;
        for r in 0..k.len() {
            for c in 0..k.len() {
                energy += 0.5 * self.error[r] * lambda[(r, c)] * k[c] * self.error[c];
            }
        }
        Some(energy)
    }

    /// The filtered force, when the law filters (recorded beside the raw one).
    pub fn filtered_force(&self) -> Option<Vector3<f64>> {
        self.filter.as_ref().and_then(ForceFilter::filtered)
    }

    /// The number of states the force filter carries (its f̂, 3 world axes, when it has a
    /// cut-off; 0 without one): the first states of a law's [`super::Controller::state`].
    pub fn filter_state_len(&self) -> usize {
        if self
            .filter
            .as_ref()
            .is_some_and(|f| f.cutoff_hz().is_some())
        {
            3
        } else {
            0
        }
    }

    /// The filter's state names (`f_filtered_x`, `_y`, `_z`), one per [`Self::filter_state_len`].
    pub fn filter_state_names(&self) -> Vec<String> {
        ["f_filtered_x", "f_filtered_y", "f_filtered_z"][..self.filter_state_len()]
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    /// f̂ into `out` (its first [`Self::filter_state_len`] slots; zero before the first sample).
    pub fn filter_state(&self, out: &mut [f64]) {
        if self.filter_state_len() == 3 {
            let f = self.filtered_force().unwrap_or_else(Vector3::zeros);
            out[..3].copy_from_slice(f.as_slice());
        }
    }

    /// Sets f̂ from the first [`Self::filter_state_len`] values of `s`.
    pub fn set_filter_state(&mut self, s: &[f64]) {
        if let (3, Some(filter)) = (self.filter_state_len(), &mut self.filter) {
            filter.restart(&Vector3::new(s[0], s[1], s[2]));
        }
    }

    /// The summary facts of a law: its equation, its task axes, its `gains` (key, value per
    /// task axis), the filter's cut-off where it filters, and the task's facts.
    pub fn info(
        &self,
        law: &str,
        gains: &[(&str, &DVector<f64>)],
    ) -> serde_json::Map<String, serde_json::Value> {
        let mut m = serde_json::Map::new();
        m.insert("law".into(), law.into());
        m.insert(
            "task_axes".into(),
            serde_json::Value::from(self.task.rows().to_vec()),
        );
        for (key, v) in gains {
            gains_info(&mut m, key, v);
        }
        if let Some(filter) = &self.filter {
            m.insert("force_filter_hz".into(), filter.cutoff_hz().into());
        }
        task_info(&mut m, &self.task, self.torque.posture());
        m
    }
}
