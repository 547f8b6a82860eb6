//! The simulation loop of docs/design.md, one control period per [`Run::step`]: sensors →
//! controller → torque held for one period → plant. One code path for both plants, and for a
//! law of the scene, a caller's law, or torques the caller passes ([`Run::step_with`]).
//!
//! A step is five named stages: [`Run::sense`] (the reference at t, the sensors sampled and the
//! momentum observer updated at a control instant, see `run::sensors` and `run::momentum`, and
//! the state's sanity),
//! [`Run::control`] (the torque), the actuators (the torque saturated at the effort limits, see
//! `run::actuators`), [`Run::record`] (the sample to every sink) and [`Run::actuate`] (the
//! plant advanced with the torque held). The loop allocates nothing per
//! step: the plant lends its sensors, the controller writes its torques and signals into buffers
//! made once, and each sample is filled in place and handed to the sinks (online metrics, CSV
//! stream, rerun, and the in-memory trace only when asked). Numerical trouble stops the run and
//! keeps what was recorded.

use super::actuators::Actuators;
use super::energy::EnergyStage;
use super::ft_sensor::FtStage;
use super::momentum::MomentumStage;
use super::observation::{Observation, Observer};
use super::passivity::PassivityStage;
use super::sensors::SensorStage;
use super::{numerical_trouble, RunError};
use crate::assemble::{ee_world, force_arrows, scene_markdown, viewer_objects, Prepared};
use crate::control::{ControlInput, Controller, ModelNeeds, ModelState};
use crate::kinematics::fk::frame_pose;
use crate::multibody::Data;
use crate::multibody::Model;
use crate::plant::{ContactPoint, Plant};
use crate::record::{RecordError, RrdRecorder, RunStatus, Sample, Sinks, Summary, Trace};
use crate::reference::{RefSample, Reference};
use crate::scene::{ForceSource, Scene};
use crate::task::orientation::rotation_error;
use nalgebra::{Isometry3, Vector3};
use std::sync::Arc;

/// A finished (or stopped) run: its summary, its samples when the builder asked to keep them
/// ([`super::RunBuilder::trace`]; otherwise `trace` holds none), the robot it ran and the last
/// sample.
pub struct Finished {
    /// The run's summary (what `armlab run --json` prints).
    pub summary: Summary,
    /// Every sample when kept, else an empty trace with the run's status.
    pub trace: Trace,
    /// The robot the run used.
    pub model: Arc<Model>,
    /// The last sample recorded (what a sweep row reports of the controller's signals).
    pub last: Sample,
}

/// What one [`Run::step`] did.
#[derive(Debug, Clone, PartialEq)]
pub enum StepOutcome {
    /// The step was recorded and the plant advanced; more steps follow.
    Continue,
    /// The last sample (the final state, no torque after it) was recorded.
    Completed,
    /// The run stopped at `at` (numerical trouble, a controller error, or the caller closing it
    /// early); what was recorded until then is kept.
    Stopped {
        /// Time at which the run stopped, s.
        at: f64,
        /// Why it stopped.
        reason: String,
    },
}

/// The rerun recording: the run's own, or one the caller made and finishes.
pub(super) enum Recorder<'a> {
    Owned(Box<RrdRecorder>),
    Borrowed(&'a mut RrdRecorder),
}

impl Recorder<'_> {
    fn get(&mut self) -> &mut RrdRecorder {
        match self {
            Recorder::Owned(r) => r,
            Recorder::Borrowed(r) => r,
        }
    }
}

/// Where the torques come from.
pub(super) enum Torques {
    /// A law: the scene's, or one the caller gave the builder.
    Law(Box<dyn Controller>),
    /// The caller, one step at a time ([`Run::step_with`]).
    Caller,
}

/// Buffers made once per run and filled in place every step.
pub(super) struct Workspace {
    pub data: Data,
    pub r: RefSample,
    pub tau: Vec<f64>,
    /// The current sample; after the run, the last one.
    pub sample: Sample,
    /// The law's (or the caller's) signal values, in the order of their names.
    pub signals: Vec<f64>,
    pub frames: Vec<Isometry3<f64>>,
    pub objects: Vec<Isometry3<f64>>,
    pub contacts: Vec<ContactPoint>,
    pub contact_pairs: Vec<(Vector3<f64>, Vector3<f64>)>,
}

/// The internal model evaluated for the law or the caller, once per step.
pub(super) struct Internal {
    pub state: ModelState,
    /// What the law asks for before each compute.
    pub needs: ModelNeeds,
    /// The step the state was last evaluated at.
    pub at: Option<usize>,
}

/// A run driven one control period at a time: built by [`super::RunBuilder`], then
/// [`Run::step`] (or [`Run::step_with`]) until it says the run ended, then [`Run::finish`]
/// (which also runs whatever steps remain).
pub struct Run<'a> {
    pub(super) model: Arc<Model>,
    pub(super) base: Isometry3<f64>,
    pub(super) plant: Box<dyn Plant>,
    pub(super) torques: Torques,
    pub(super) reference: Box<dyn Reference>,
    pub(super) recorder: Option<Recorder<'a>>,
    pub(super) sinks: Sinks,
    pub(super) ws: Workspace,
    pub(super) internal: Option<Internal>,
    pub(super) observer: Observer,
    pub(super) dt: f64,
    /// k: the law runs every k physics steps, its torque held in between.
    pub(super) control_every: usize,
    /// The slot of the `control` column (1 at a control instant) among the extras, when k > 1.
    pub(super) control_column: Option<usize>,
    /// Between the law and the plant: effort limits and the velocity reflex.
    pub(super) actuators: Actuators,
    /// The slot of `tau_cmd0` (then one per joint) among the extras, when the limits are on.
    pub(super) tau_cmd_column: Option<usize>,
    /// Between the plant and the law: what the law measures (`[sensors]`).
    pub(super) sensors: SensorStage,
    /// The slot of the first sensed column among the extras, when a channel has a model.
    pub(super) sensed_column: Option<usize>,
    /// The momentum observer (`[observer]`), beside the law.
    pub(super) momentum: Option<MomentumStage>,
    /// The slot of `tau_ext_hat0` (then f̂) among the extras, with an observer.
    pub(super) momentum_column: Option<usize>,
    /// The energy audit (`[record] energy`).
    pub(super) energy: Option<EnergyStage>,
    /// The slot of `energy_kinetic` (then the six other columns) among the extras, with it.
    pub(super) energy_column: Option<usize>,
    /// The passivity observer and controller (`[controller.passivity]`), after the law.
    pub(super) passivity: Option<PassivityStage>,
    /// The slot of `passivity_energy` (then `passivity_damping`) among the extras.
    pub(super) passivity_column: Option<usize>,
    /// The wrist force/torque sensor (`[sensors.ft]`).
    pub(super) ft: Option<FtStage>,
    /// The slot of `ft_fx` (then the five other axes) among the extras, with an F/T sensor.
    pub(super) ft_column: Option<usize>,
    /// Where the law reads its contact force (`controller.force_source`).
    pub(super) force_source: ForceSource,
    /// The true state's observation, when `[sensors]` models a channel (else the law's
    /// observation is the true state).
    pub(super) true_observer: Option<Observer>,
    pub(super) steps: usize,
    /// The next step's index; step k records time k·dt.
    pub(super) k: usize,
    /// A Cartesian reference the controller takes as is (not mapped to joints).
    pub(super) cartesian: bool,
    /// The reference has a tool orientation path: the trace records the tool's angle from
    /// R_d(t) (`orientation_error`, rad) before the ee reference.
    pub(super) tracks_orientation: bool,
    /// Set by [`Run::finish`] on a run the caller drives and closes before its end.
    pub(super) closing: bool,
    pub(super) outcome: Option<StepOutcome>,
    /// What the recording could not show (geometry it could not read), for a person.
    pub(super) notes: Vec<String>,
    /// Set by the caller to stop the run at its next step, as SIGINT does.
    pub(super) cancel: Option<Arc<std::sync::atomic::AtomicBool>>,
}

/// The trace column of the tool's angle from a reference orientation path, rad.
pub const ORIENTATION_ERROR: &str = "orientation_error";

/// Writes the joint reference of the CSV's `qref` columns: the reference itself, or NaN for a
/// Cartesian one (it has no joint target). Errors if a joint reference does not fit n joints.
pub(super) fn fill_q_ref(
    out: &mut [f64],
    r: &RefSample,
    cartesian: bool,
    t: f64,
) -> Result<(), RunError> {
    if cartesian {
        out.fill(f64::NAN);
    } else if r.pos.len() == out.len() {
        out.copy_from_slice(r.pos.as_slice());
    } else {
        return Err(RunError::Failed(
            RecordError::Inconsistent {
                t,
                field: "q_ref".to_string(),
                expected: format!("{} values (one per joint)", out.len()),
                got: format!("{} values", r.pos.len()),
            }
            .to_string(),
        ));
    }
    Ok(())
}

/// Logs what a recording shows before the first step: the robot, the objects, the scene's text
/// and the scale of its contact arrows. Returns notes on geometry that cannot be shown.
pub fn prepare_recorder(
    recorder: &mut RrdRecorder,
    scene: &Scene,
    prepared: &Prepared,
    plant_kind: &str,
) -> Result<Vec<String>, RecordError> {
    let mut notes = recorder.log_robot_geometry(&prepared.model)?;
    notes.extend(recorder.log_objects(&viewer_objects(scene))?);
    recorder.log_scene_text(&scene_markdown(scene, &prepared.model, plant_kind))?;
    recorder.set_force_arrows(force_arrows(scene, &prepared.model));
    Ok(notes)
}

impl Run<'_> {
    /// The number of control periods the run is planned for (it records one more sample).
    pub fn planned_steps(&self) -> usize {
        self.steps
    }

    /// The physics step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The control period, s: k physics steps ([`Run::step_with`] holds a torque that long).
    pub fn control_dt(&self) -> f64 {
        self.control_every as f64 * self.dt
    }

    /// True when the next step is a control instant (the law runs, or a caller's torque starts).
    pub fn is_control_instant(&self) -> bool {
        self.k.is_multiple_of(self.control_every)
    }

    /// The number of joints.
    pub fn dof(&self) -> usize {
        self.model.dof()
    }

    /// The robot the run simulates.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The index of the next step (the row it records is at t = k·dt).
    pub fn step_index(&self) -> usize {
        self.k
    }

    /// The sample recorded by the latest step.
    pub fn sample(&self) -> &Sample {
        &self.ws.sample
    }

    /// The plant, for looking at the world between steps.
    pub fn plant(&self) -> &dyn Plant {
        self.plant.as_ref()
    }

    /// True once the run has ended (its last row recorded, or stopped), and when the current
    /// state is the final one (the step about to be recorded is the last, with no torque after).
    pub fn is_done(&self) -> bool {
        self.outcome.is_some() || self.k == self.steps
    }

    /// Notes for a person from building the run: geometry the recording cannot show.
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// How the run ended, once it has.
    pub fn outcome(&self) -> Option<&StepOutcome> {
        self.outcome.as_ref()
    }

    /// The state at the current step (the row the next step records) as the law would sense
    /// it (`[sensors]`; the true state without), with the reference the law receives at that
    /// time.
    pub fn observation(&mut self) -> &Observation {
        let t = self.k as f64 * self.dt;
        self.sample_sensors();
        let sensors = self.sensors.view(self.plant.sensors());
        self.observer.observe(
            self.k,
            t,
            &sensors,
            self.plant.as_ref(),
            self.reference.as_ref(),
        )
    }

    /// [`Run::observation`] of the true state (the plant's, not what the sensors report): the
    /// same observation when no `[sensors]` channel has a model.
    pub fn true_observation(&mut self) -> &Observation {
        if self.true_observer.is_none() {
            return self.observation();
        }
        let t = self.k as f64 * self.dt;
        let observer = self.true_observer.as_mut().expect("checked above");
        observer.observe(
            self.k,
            t,
            &self.plant.sensors(),
            self.plant.as_ref(),
            self.reference.as_ref(),
        )
    }

    /// Whether what the law senses differs from the true state (a `[sensors]` channel has a
    /// model).
    pub fn has_sensor_models(&self) -> bool {
        self.true_observer.is_some()
    }

    /// At a control instant, the sensors' sample of the current state (once per step).
    fn sample_sensors(&mut self) {
        if self.is_control_instant() {
            self.sensors.sample(self.k, &self.plant.sensors());
            if let Some(ft) = &mut self.ft {
                ft.sample(self.k, self.plant.as_mut(), &self.model, &self.base);
            }
        }
    }

    /// The scene's internal model (`[controller.model]`) evaluated at the current sensed state: M, c,
    /// g, the tool's world Jacobian and J̇ q̇, computed once per step whoever asks first. An
    /// error for a run built without one ([`super::RunBuilder`] makes it for a caller-driven run
    /// and for a law that asks).
    pub fn model_state(&mut self) -> Result<&mut ModelState, RunError> {
        self.sample_sensors();
        let sensors = self.sensors.view(self.plant.sensors());
        let Some(internal) = &mut self.internal else {
            return Err(RunError::Failed(
                "this run has no internal model (the scene's law keeps its own)".into(),
            ));
        };
        if internal.at != Some(self.k) {
            internal.state.update(sensors.q, sensors.qd);
            internal.at = Some(self.k);
        }
        Ok(&mut internal.state)
    }

    /// One physics step: records the sample at t = k·dt, then (unless the run ends here) advances
    /// the plant with the law's torque, computed anew at a control instant and held otherwise.
    /// Once the run has ended, returns its outcome again without doing anything.
    pub fn step(&mut self) -> Result<StepOutcome, RunError> {
        if let Some(outcome) = &self.outcome {
            return Ok(outcome.clone());
        }
        if matches!(self.torques, Torques::Caller) && !self.closing && self.k < self.steps {
            return Err(RunError::bad_input(
                "",
                "this run takes its torques from the caller: use step_with(tau, signals)",
            ));
        }
        self.advance()
    }

    /// One control period with the caller's torque `tau` (one per joint, held for the period's k
    /// physics steps) and the values of the signals the builder named: records the samples from
    /// t = k·dt on with them, advancing the plant each step, until the next control instant or
    /// the run's end. A wrong length, a non-finite torque or a run that has ended is bad input
    /// and records nothing.
    pub fn step_with(&mut self, tau: &[f64], signals: &[f64]) -> Result<StepOutcome, RunError> {
        if !matches!(self.torques, Torques::Caller) {
            return Err(RunError::bad_input(
                "",
                "this run's torques come from its law: use step()",
            ));
        }
        if let Some(outcome) = &self.outcome {
            return Err(RunError::bad_input(
                "",
                format!(
                    "the run has ended ({}): nothing more to step",
                    describe(outcome)
                ),
            ));
        }
        let n = self.ws.tau.len();
        if tau.len() != n {
            return Err(RunError::bad_input(
                "tau",
                format!("expected {n} values (one per joint), got {}", tau.len()),
            ));
        }
        if let Some(i) = tau.iter().position(|v| !v.is_finite()) {
            return Err(RunError::bad_input(
                "tau",
                format!("expected finite torques, got {} at joint {i}", tau[i]),
            ));
        }
        if signals.len() != self.ws.signals.len() {
            return Err(RunError::bad_input(
                "signals",
                format!(
                    "expected {} values (one per signal name), got {}",
                    self.ws.signals.len(),
                    signals.len()
                ),
            ));
        }
        self.ws.tau.copy_from_slice(tau);
        self.ws.signals.copy_from_slice(signals);
        let mut outcome = self.advance()?;
        while outcome == StepOutcome::Continue && !self.is_control_instant() && self.k < self.steps
        {
            outcome = self.advance()?;
        }
        Ok(outcome)
    }

    fn advance(&mut self) -> Result<StepOutcome, RunError> {
        // SIGINT/SIGTERM (installed by the CLI), or the caller's cancel flag (Python's Ctrl-C,
        // a cancelled sweep), taken as SIGINT: stop before this step, keeping what was recorded.
        let cancelled = self
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed))
            .then_some(libc::SIGINT);
        if let Some(signal) = crate::record::interrupt::requested().or(cancelled) {
            let reason = crate::record::interrupt::stop_reason(signal);
            let outcome = StepOutcome::Stopped {
                at: self.k as f64 * self.dt,
                reason,
            };
            self.outcome = Some(outcome.clone());
            return Ok(outcome);
        }
        // Time from the step count, not by accumulation, so that runs are reproducible.
        let t = self.k as f64 * self.dt;
        let last = self.k == self.steps;
        let mut stop = self.sense(t);
        // Between control instants the torque of the last one is held (zero-order hold).
        if stop.is_none() && !last && self.is_control_instant() {
            stop = self.control(t);
            if stop.is_none() {
                self.actuators.saturate(&mut self.ws.tau);
                if let Some(m) = &mut self.momentum {
                    m.hold(&self.ws.tau);
                }
                if let Some(p) = &mut self.passivity {
                    p.hold(&self.ws.tau);
                }
            }
        }
        // The last row shows the final state; no torque is applied after it.
        if last || stop.is_some() {
            self.ws.tau.fill(0.0);
            self.actuators.commanded.fill(0.0);
        }
        self.record(t, stop.is_none())?;
        let outcome = match stop {
            Some(reason) => StepOutcome::Stopped { at: t, reason },
            None if last => StepOutcome::Completed,
            None => self.actuate(t),
        };
        if outcome != StepOutcome::Continue {
            self.outcome = Some(outcome.clone());
        }
        Ok(outcome)
    }

    /// The reference at t into the workspace and, at a control instant, the sensors' sample and
    /// the observer's update (from the torque held over the period that ends now); why the run
    /// must stop here, if it must (judged on the true state).
    fn sense(&mut self, t: f64) -> Option<String> {
        self.reference.sample_into(t, &mut self.ws.r);
        self.sample_sensors();
        if self.is_control_instant() {
            if let Some(m) = &mut self.momentum {
                let sensed = self.sensors.view(self.plant.sensors());
                m.update(sensed.q, sensed.qd);
            }
        }
        // The port's period ends at each control instant (the last sample's included; a last
        // period cut short by the run's end stays open, as the sensors are held over it).
        if self.is_control_instant() {
            if let Some(p) = &mut self.passivity {
                p.observe(t, self.sensors.view(self.plant.sensors()).q);
            }
        }
        if self.closing {
            return Some(format!(
                "closed by the caller at t = {t} s, before the planned end ({} s)",
                self.steps as f64 * self.dt
            ));
        }
        let sensors = self.plant.sensors();
        numerical_trouble(sensors.q, sensors.qd)
            .or_else(|| self.actuators.velocity_trouble(sensors.qd))
    }

    /// The torque of this step into the workspace (the law's; the caller's is there already);
    /// why the run must stop, if the law fails or its torque is not finite.
    fn control(&mut self, t: f64) -> Option<String> {
        let Torques::Law(law) = &mut self.torques else {
            return None;
        };
        let mut sensors = self.sensors.view(self.plant.sensors());
        sensors.t = t;
        match (self.force_source, &self.momentum, &self.ft) {
            (ForceSource::Observer, Some(m), _) => sensors.force = m.force(),
            (ForceSource::Ft, _, Some(ft)) => sensors.force = ft.force_world(),
            _ => {}
        }
        let model = match &mut self.internal {
            Some(internal) if internal.needs.dynamics => {
                if internal.at != Some(self.k) {
                    internal.state.update(sensors.q, sensors.qd);
                    internal.at = Some(self.k);
                }
                if internal.needs.task_inertia {
                    if let Err(e) = internal.state.compute_task_inertia() {
                        return Some(format!("internal model at t = {t} s: {e}"));
                    }
                }
                Some(&internal.state)
            }
            _ => None,
        };
        let input = ControlInput {
            t,
            dt: self.control_every as f64 * self.dt,
            sensors: &sensors,
            reference: &self.ws.r,
            model,
        };
        if let Err(e) = law.compute(&input, &mut self.ws.tau) {
            return Some(e.to_string());
        }
        if let Some(p) = &mut self.passivity {
            if let Some(reason) = p.control(law.as_mut(), sensors.q, sensors.qd, &mut self.ws.tau) {
                return Some(reason);
            }
        }
        self.ws
            .tau
            .iter()
            .any(|v| !v.is_finite())
            .then(|| format!("controller produced a non-finite torque at t = {t} s"))
    }

    /// Fills the sample of this step and hands it to the recording and the sinks.
    fn record(&mut self, t: f64, log_world: bool) -> Result<(), RunError> {
        let control_instant = self.k.is_multiple_of(self.control_every);
        let Run {
            model,
            base,
            plant,
            torques,
            recorder,
            sinks,
            ws,
            cartesian,
            tracks_orientation,
            control_column,
            actuators,
            tau_cmd_column,
            sensors: sensor_stage,
            sensed_column,
            momentum,
            momentum_column,
            energy,
            energy_column,
            passivity,
            passivity_column,
            ft,
            ft_column,
            ..
        } = self;
        let sensors = plant.sensors();
        let s = &mut ws.sample;
        s.t = t;
        s.q.copy_from_slice(sensors.q);
        s.qd.copy_from_slice(sensors.qd);
        s.ee = if sensors.q.iter().all(|v| v.is_finite()) {
            ee_world(model, base, &mut ws.data, sensors.q)
        } else {
            Vector3::repeat(f64::NAN)
        };
        s.force = sensors.force;
        // A Cartesian reference has no joint target: its columns are NaN and the ee reference is
        // recorded as extras instead (unless it was mapped to joints for a joint-space law).
        fill_q_ref(&mut s.q_ref, &ws.r, *cartesian, t)?;
        s.tau.copy_from_slice(&ws.tau);
        if let Torques::Law(law) = torques {
            s.force_filtered = law.filtered_force();
            law.signals(&mut ws.signals);
        }
        for (slot, v) in s.extras.iter_mut().zip(&ws.signals) {
            slot.1 = *v;
        }
        let mut next_extra = ws.signals.len();
        if let Some(slot) = *control_column {
            s.extras[slot].1 = if control_instant { 1.0 } else { 0.0 };
            next_extra += 1;
        }
        if let Some(first) = *tau_cmd_column {
            for (slot, v) in s.extras[first..].iter_mut().zip(&actuators.commanded) {
                slot.1 = *v;
            }
            next_extra += actuators.commanded.len();
        }
        if let Some(first) = *sensed_column {
            next_extra = first + sensor_stage.fill(&mut s.extras[first..]);
        }
        if let (Some(first), Some(ft)) = (*ft_column, ft.as_ref()) {
            next_extra = first + ft.fill(&mut s.extras[first..]);
        }
        if let (Some(first), Some(m)) = (*momentum_column, momentum.as_ref()) {
            next_extra = first + m.fill(&mut s.extras[first..]);
        }
        if let (Some(first), Some(p)) = (*passivity_column, passivity.as_ref()) {
            next_extra = first + p.fill(&mut s.extras[first..]);
        }
        if *tracks_orientation {
            // ee_world above left the forward kinematics of q in ws.data.
            s.extras[next_extra].1 = match (&ws.r.orientation, s.ee.iter().all(|v| v.is_finite())) {
                (Some(o), true) => {
                    let tool = base.rotation * frame_pose(model, &ws.data, model.ee_frame).rotation;
                    rotation_error(&o.rotation, &tool).norm()
                }
                _ => f64::NAN,
            };
            next_extra += 1;
        }
        if let (Some(first), Some(e)) = (*energy_column, energy.as_mut()) {
            e.sample(plant.as_ref());
            next_extra = first + e.fill(&mut s.extras[first..]);
        }
        if *cartesian {
            for (i, slot) in s.extras[next_extra..].iter_mut().enumerate() {
                slot.1 = ws.r.pos.get(i).copied().unwrap_or(f64::NAN);
            }
        }
        if !s.bodies.is_empty() {
            plant.object_poses_into(&mut ws.objects);
            for b in &mut s.bodies {
                if let Some(pose) = ws.objects.get(b.object) {
                    b.pose = *pose;
                }
            }
        }
        if let (Some(rec), true) = (recorder, log_world) {
            plant.frame_poses_into(&mut ws.frames);
            plant.object_poses_into(&mut ws.objects);
            plant.contacts_into(&mut ws.contacts);
            ws.contact_pairs.clear();
            ws.contact_pairs
                .extend(ws.contacts.iter().map(|c| (c.point, c.force)));
            rec.get()
                .log_step(t, &ws.frames, &ws.objects, &ws.sample, &ws.contact_pairs)
                .map_err(|e| RunError::Failed(e.to_string()))?;
        }
        sinks
            .push(&ws.sample)
            .map_err(|e| RunError::Failed(e.to_string()))
    }

    /// Advances the plant one period with the torque held.
    fn actuate(&mut self, t: f64) -> StepOutcome {
        if let Some(e) = &mut self.energy {
            e.before_step(self.plant.sensors().q, &self.ws.tau);
        }
        if let Err(e) = self.plant.step(&self.ws.tau) {
            return StepOutcome::Stopped {
                at: t + self.dt,
                reason: e.to_string(),
            };
        }
        if let Some(e) = &mut self.energy {
            let contact = self.plant.sensors().force != Vector3::zeros();
            e.after_step(self.plant.sensors().q, contact);
        }
        self.k += 1;
        StepOutcome::Continue
    }

    /// Runs the remaining steps (a run the caller drives records its current state as the last
    /// row: complete at the planned end, else stopped as closed early), then closes the
    /// recordings (the rerun file first, then the CSV, each renamed onto its path) and returns
    /// the summary, with the law's facts under `extra.controller`.
    pub fn finish(mut self) -> Result<Finished, RunError> {
        if matches!(self.torques, Torques::Caller) && self.outcome.is_none() && self.k < self.steps
        {
            self.closing = true;
        }
        let status = loop {
            match self.step()? {
                StepOutcome::Continue => {}
                StepOutcome::Completed => break RunStatus::Completed,
                StepOutcome::Stopped { at, reason } => break RunStatus::Stopped { at, reason },
            }
        };
        if let Some(Recorder::Owned(r)) = self.recorder.take() {
            r.finish().map_err(|e| RunError::Failed(e.to_string()))?;
        }
        let joints = self.model.joint_names();
        let plant = self.plant.kind();
        let (mut summary, trace) = self
            .sinks
            .finish(Some(&self.ws.sample), status.clone())
            .map_err(|e| RunError::Failed(e.to_string()))?;
        let info = match &self.torques {
            Torques::Law(law) => law.info(),
            Torques::Caller => serde_json::Map::new(),
        };
        summary
            .extra
            .insert("controller".into(), serde_json::Value::Object(info));
        if let Some(actuators) = self.actuators.summary() {
            summary.extra.insert("actuators".into(), actuators);
        }
        if let Some(e) = &self.energy {
            summary.energy = Some(e.summary());
        }
        if let Some(p) = &self.passivity {
            summary.extra.insert("passivity".into(), p.summary());
        }
        let trace = trace.unwrap_or_else(|| {
            let mut empty = Trace::new(&self.model.name, plant, joints);
            empty.status = status;
            empty
        });
        Ok(Finished {
            summary,
            trace,
            model: self.model,
            last: self.ws.sample,
        })
    }
}

/// "completed" or "stopped at t = … s: …", for messages.
fn describe(outcome: &StepOutcome) -> String {
    match outcome {
        StepOutcome::Continue => "running".into(),
        StepOutcome::Completed => "completed".into(),
        StepOutcome::Stopped { at, reason } => format!("stopped at t = {at} s: {reason}"),
    }
}
