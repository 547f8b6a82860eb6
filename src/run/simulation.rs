//! The simulation loop of docs/design.md, one control period per [`Run::step`]: sensors →
//! controller → torque held for one period → plant. One code path for both plants.
//!
//! The loop allocates nothing per step: the plant lends its sensors, the controller writes its
//! torques and signals into buffers made once, and each sample is filled in place and handed
//! to the sinks (online metrics, CSV stream, rerun, and the in-memory trace only when asked).
//! Numerical trouble stops the run and keeps what was recorded.

use super::{numerical_trouble, RrdOptions, RunError};
use crate::assemble::{
    build_controller, build_controller_reference, build_plant, ee_world, force_arrows,
    maps_reference_to_joints, scene_markdown, viewer_objects, Prepared,
};
use crate::control::{ControlInput, Controller};
use crate::kinematics::fk::frame_pose;
use crate::multibody::Data;
use crate::plant::{ContactPoint, Plant};
use crate::record::{
    RecordError, RrdRecorder, RunStatus, Sample, Sinks, Summary, Trace, EE_REF_NAMES,
};
use crate::reference::{RefSample, Reference};
use crate::robot::Model;
use crate::scene::{PlantKind, Scene, Space};
use crate::task::orientation::rotation_error;
use nalgebra::{Isometry3, Vector3};
use std::path::PathBuf;
use std::sync::Arc;

/// What a run writes while it goes, besides the summary it always computes.
#[derive(Debug, Clone, Default)]
pub struct Outputs {
    /// Stream the samples to this CSV (a temporary sibling, renamed onto it when the run ends,
    /// also when it stops early).
    pub csv: Option<PathBuf>,
    /// The rerun recording, if any.
    pub rrd: RrdOptions,
    /// Keep every sample in memory as a [`Trace`] (for the report, `compare` and tests; memory
    /// then grows with the run).
    pub trace: bool,
}

/// A finished (or stopped) run, with its samples kept.
pub struct RunOutput {
    pub trace: Trace,
    pub summary: Summary,
    /// The robot the run used.
    pub model: Arc<Model>,
}

/// A finished (or stopped) run: its summary, and its samples if [`Outputs::trace`] asked.
pub struct Finished {
    pub summary: Summary,
    pub trace: Option<Trace>,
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
    /// The run stopped at `at` (numerical trouble or a controller error); what was recorded
    /// until then is kept.
    Stopped { at: f64, reason: String },
}

/// A part of a run that it either owns (built from the scene) or borrows from its caller.
enum Part<'a, T: ?Sized> {
    Owned(Box<T>),
    Borrowed(&'a mut T),
}

impl<T: ?Sized> Part<'_, T> {
    fn get(&mut self) -> &mut T {
        match self {
            Part::Owned(b) => b.as_mut(),
            Part::Borrowed(r) => r,
        }
    }
    fn get_ref(&self) -> &T {
        match self {
            Part::Owned(b) => b.as_ref(),
            Part::Borrowed(r) => r,
        }
    }
}

/// The reference: owned, or shared with the caller.
enum SharedPart<'a, T: ?Sized> {
    Owned(Box<T>),
    Borrowed(&'a T),
}

impl<T: ?Sized> SharedPart<'_, T> {
    fn get(&self) -> &T {
        match self {
            SharedPart::Owned(b) => b.as_ref(),
            SharedPart::Borrowed(r) => r,
        }
    }
}

/// Buffers made once per run and filled in place every step.
struct Workspace {
    data: Data,
    r: RefSample,
    tau: Vec<f64>,
    /// The current sample; after the run, the last one.
    sample: Sample,
    /// The controller's signal values ([`Controller::signal_names`] order).
    signals: Vec<f64>,
    frames: Vec<Isometry3<f64>>,
    objects: Vec<Isometry3<f64>>,
    contacts: Vec<ContactPoint>,
    contact_pairs: Vec<(Vector3<f64>, Vector3<f64>)>,
}

/// A run driven one control period at a time: [`Run::new`], then [`Run::step`] until it says
/// the run ended, then [`Run::finish`] (which also runs whatever steps remain).
pub struct Run<'a> {
    model: Arc<Model>,
    base: Isometry3<f64>,
    plant: Part<'a, dyn Plant + 'a>,
    controller: Part<'a, dyn Controller + 'a>,
    reference: SharedPart<'a, dyn Reference + 'a>,
    recorder: Option<Part<'a, RrdRecorder>>,
    sinks: Sinks,
    ws: Workspace,
    dt: f64,
    steps: usize,
    /// The next step's index; step k records time k·dt.
    k: usize,
    /// A Cartesian reference the controller takes as is (not mapped to joints).
    cartesian: bool,
    /// The reference has a tool orientation path: the trace records the tool's angle from
    /// R_d(t) (`orientation_error`, rad) before the ee reference.
    tracks_orientation: bool,
    outcome: Option<StepOutcome>,
}

/// The trace column of the tool's angle from a reference orientation path, rad.
pub const ORIENTATION_ERROR: &str = "orientation_error";

/// Writes the joint reference of the CSV's `qref` columns: the reference itself, or NaN for a
/// Cartesian one (it has no joint target). Errors if a joint reference does not fit n joints.
fn fill_q_ref(out: &mut [f64], r: &RefSample, cartesian: bool, t: f64) -> Result<(), RunError> {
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

impl<'a> Run<'a> {
    /// Builds the scene's plant of `kind`, controller, reference and recordings, ready for the
    /// first step.
    pub fn new(
        scene: &Scene,
        prepared: &Prepared,
        kind: PlantKind,
        outputs: &Outputs,
    ) -> Result<Run<'static>, RunError> {
        let plant = build_plant(scene, prepared, kind)?;
        let controller = build_controller(scene, &prepared.model)?;
        let reference = build_controller_reference(scene, prepared)?;
        let recorder = match (&outputs.rrd.path, outputs.rrd.spawn) {
            (None, false) => None,
            (path, spawn) => {
                let failed = |e: RecordError| RunError::Failed(e.to_string());
                let mut r =
                    RrdRecorder::open(&format!("armlab_{}", scene.name), path.as_deref(), spawn)
                        .map_err(failed)?;
                prepare_recorder(&mut r, scene, prepared, plant.kind()).map_err(failed)?;
                Some(Part::Owned(Box::new(r)))
            }
        };
        Run::from_parts(
            scene,
            prepared,
            Part::Owned(plant),
            Part::Owned(controller),
            SharedPart::Owned(reference),
            recorder,
            outputs,
        )
    }

    fn from_parts(
        scene: &Scene,
        prepared: &Prepared,
        plant: Part<'a, dyn Plant + 'a>,
        controller: Part<'a, dyn Controller + 'a>,
        reference: SharedPart<'a, dyn Reference + 'a>,
        recorder: Option<Part<'a, RrdRecorder>>,
        outputs: &Outputs,
    ) -> Result<Self, RunError> {
        let model = prepared.model.clone();
        let n = model.dof();
        let dt = scene.plant.dt;
        let steps = (scene.plant.duration / dt).round() as usize;
        let cartesian =
            scene.reference.space == Space::Cartesian && !maps_reference_to_joints(scene);
        // The metrics measure against the planned end: the reference at the last step, as the
        // last sample's qref columns will hold it.
        let t_end = steps as f64 * dt;
        let mut r = RefSample::zeros(reference.get().dim());
        reference.get().sample_into(t_end, &mut r);
        let mut r_end = vec![0.0; n];
        if fill_q_ref(&mut r_end, &r, cartesian, t_end).is_err() {
            // A reference that does not fit the joints fails the first step, with its time.
            r_end.fill(f64::NAN);
        }
        let mut extras: Vec<(String, f64)> = controller
            .get_ref()
            .signal_names()
            .into_iter()
            .map(|name| (name, 0.0))
            .collect();
        let n_signals = extras.len();
        let tracks_orientation = cartesian && r.orientation.is_some();
        if tracks_orientation {
            extras.push((ORIENTATION_ERROR.to_string(), 0.0));
        }
        if cartesian {
            extras.extend(EE_REF_NAMES.iter().map(|name| (name.to_string(), 0.0)));
        }
        // Checked before the trace is reserved (the joint table, if any, was checked when the
        // reference was built).
        let names: Vec<String> = extras.iter().map(|(name, _)| name.clone()).collect();
        let memory = super::memory::estimate(scene, n, &names, outputs.trace);
        super::memory::check(scene, &memory)?;
        let mut sample = Sample::zeros(0.0, n);
        sample.extras = extras;
        let mut sinks = Sinks::new(
            &model.name,
            plant.get_ref().kind(),
            model.joint_names(),
            (t_end, &r_end),
            outputs.csv.clone(),
            outputs.trace,
        );
        sinks.reserve(memory.samples as usize);
        let ws = Workspace {
            data: Data::new(&model),
            r,
            tau: vec![0.0; n],
            sample,
            signals: vec![0.0; n_signals],
            frames: Vec::with_capacity(model.frames.len()),
            objects: Vec::with_capacity(scene.objects.len()),
            contacts: Vec::with_capacity(crate::plant::rapier::CONTACT_CAPACITY),
            contact_pairs: Vec::with_capacity(crate::plant::rapier::CONTACT_CAPACITY),
        };
        Ok(Self {
            base: prepared.base,
            model,
            plant,
            controller,
            reference,
            recorder,
            sinks,
            ws,
            dt,
            steps,
            k: 0,
            cartesian,
            tracks_orientation,
            outcome: None,
        })
    }

    /// The number of control periods the run is planned for (it records one more sample).
    pub fn planned_steps(&self) -> usize {
        self.steps
    }

    /// The sample recorded by the latest step.
    pub fn sample(&self) -> &Sample {
        &self.ws.sample
    }

    /// The plant, for looking at the world between steps.
    pub fn plant(&self) -> &dyn Plant {
        self.plant.get_ref()
    }

    /// One control period: records the sample at t = k·dt, then (unless the run ends here)
    /// computes the torque and advances the plant. Once the run has ended, returns its outcome
    /// again without doing anything.
    pub fn step(&mut self) -> Result<StepOutcome, RunError> {
        if let Some(outcome) = &self.outcome {
            return Ok(outcome.clone());
        }
        // SIGINT/SIGTERM (installed by the CLI): stop before this step, keeping what was recorded.
        if let Some(signal) = crate::record::interrupt::requested() {
            let reason = crate::record::interrupt::stop_reason(signal);
            let outcome = StepOutcome::Stopped {
                at: self.k as f64 * self.dt,
                reason,
            };
            self.outcome = Some(outcome.clone());
            return Ok(outcome);
        }
        let outcome = self.advance()?;
        if outcome != StepOutcome::Continue {
            self.outcome = Some(outcome.clone());
        }
        Ok(outcome)
    }

    fn advance(&mut self) -> Result<StepOutcome, RunError> {
        let Run {
            model,
            base,
            plant,
            controller,
            reference,
            recorder,
            sinks,
            ws,
            dt,
            steps,
            k,
            cartesian,
            tracks_orientation,
            ..
        } = self;
        let (dt, steps, k, cartesian) = (*dt, *steps, *k, *cartesian);
        // Time from the step count, not by accumulation, so that runs are reproducible.
        let t = k as f64 * dt;
        let mut sensors = plant.get_ref().sensors();
        sensors.t = t;
        reference.get().sample_into(t, &mut ws.r);
        let stop = numerical_trouble(sensors.q, sensors.qd);
        let controller = controller.get();
        let computed = if stop.is_none() && k < steps {
            let input = ControlInput {
                t,
                dt,
                sensors: &sensors,
                reference: &ws.r,
            };
            controller.compute(&input, &mut ws.tau)
        } else {
            Ok(())
        };
        let stop = stop
            .or_else(|| computed.err().map(|e| e.to_string()))
            .or_else(|| {
                ws.tau
                    .iter()
                    .any(|v| !v.is_finite())
                    .then(|| format!("controller produced a non-finite torque at t = {t} s"))
            });
        // The last row shows the final state; no torque is applied after it.
        if k == steps || stop.is_some() {
            ws.tau.fill(0.0);
        }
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
        fill_q_ref(&mut s.q_ref, &ws.r, cartesian, t)?;
        s.tau.copy_from_slice(&ws.tau);
        s.force_filtered = controller.filtered_force();
        controller.signals(&mut ws.signals);
        let n_signals = ws.signals.len();
        for (slot, v) in s.extras.iter_mut().zip(&ws.signals) {
            slot.1 = *v;
        }
        let mut next_extra = n_signals;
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
        if cartesian {
            for (i, slot) in s.extras[next_extra..].iter_mut().enumerate() {
                slot.1 = ws.r.pos.get(i).copied().unwrap_or(f64::NAN);
            }
        }
        let plant = plant.get();
        if let Some(rec) = recorder {
            if stop.is_none() {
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
        }
        sinks
            .push(&ws.sample)
            .map_err(|e| RunError::Failed(e.to_string()))?;
        if let Some(reason) = stop {
            return Ok(StepOutcome::Stopped { at: t, reason });
        }
        if k == steps {
            return Ok(StepOutcome::Completed);
        }
        if let Err(e) = plant.step(&ws.tau) {
            return Ok(StepOutcome::Stopped {
                at: t + dt,
                reason: e.to_string(),
            });
        }
        self.k += 1;
        Ok(StepOutcome::Continue)
    }

    /// Runs the remaining steps, then closes the recordings (the rerun file first, then the
    /// CSV, each renamed onto its path) and returns the summary, with the controller's facts
    /// under `extra.controller`.
    pub fn finish(mut self) -> Result<Finished, RunError> {
        let status = loop {
            match self.step()? {
                StepOutcome::Continue => {}
                StepOutcome::Completed => break RunStatus::Completed,
                StepOutcome::Stopped { at, reason } => break RunStatus::Stopped { at, reason },
            }
        };
        if let Some(Part::Owned(r)) = self.recorder.take() {
            r.finish().map_err(|e| RunError::Failed(e.to_string()))?;
        }
        let (mut summary, trace) = self
            .sinks
            .finish(Some(&self.ws.sample), status)
            .map_err(|e| RunError::Failed(e.to_string()))?;
        summary.extra.insert(
            "controller".into(),
            serde_json::Value::Object(self.controller.get_ref().info()),
        );
        Ok(Finished {
            summary,
            trace,
            model: self.model,
            last: self.ws.sample,
        })
    }
}

/// Runs a scene on the plant of `kind`, keeping its samples.
pub fn run_scene(scene: &Scene, kind: PlantKind, rrd: &RrdOptions) -> Result<RunOutput, RunError> {
    run_prepared(scene, crate::assemble::prepare(scene)?, kind, rrd)
}

/// [`run_scene`] once the scene is prepared.
pub fn run_prepared(
    scene: &Scene,
    prepared: Prepared,
    kind: PlantKind,
    rrd: &RrdOptions,
) -> Result<RunOutput, RunError> {
    let outputs = Outputs {
        rrd: rrd.clone(),
        trace: true,
        ..Outputs::default()
    };
    let done = run_with(scene, &prepared, kind, &outputs)?;
    let trace = done
        .trace
        .ok_or_else(|| RunError::Failed("the run kept no trace".into()))?;
    Ok(RunOutput {
        trace,
        summary: done.summary,
        model: done.model,
    })
}

/// Runs a prepared scene with the given outputs (the command line streams its CSV and keeps
/// no trace: memory stays flat however long the run).
pub fn run_with(
    scene: &Scene,
    prepared: &Prepared,
    kind: PlantKind,
    outputs: &Outputs,
) -> Result<Finished, RunError> {
    Run::new(scene, prepared, kind, outputs)?.finish()
}

/// Runs a prepared scene on the plant of `kind` into a recorder the caller made, prepared
/// ([`prepare_recorder`], and whatever else it logs first) and finishes; `outputs.rrd` is
/// ignored.
pub fn run_recorded(
    scene: &Scene,
    prepared: &Prepared,
    kind: PlantKind,
    outputs: &Outputs,
    recorder: &mut RrdRecorder,
) -> Result<Finished, RunError> {
    let plant = build_plant(scene, prepared, kind)?;
    let controller = build_controller(scene, &prepared.model)?;
    let reference = build_controller_reference(scene, prepared)?;
    Run::from_parts(
        scene,
        prepared,
        Part::Owned(plant),
        Part::Owned(controller),
        SharedPart::Owned(reference),
        Some(Part::Borrowed(recorder)),
        outputs,
    )?
    .finish()
}

/// The loop on a caller's own plant, controller and reference (and rerun recording, which the
/// caller finishes), returning the samples.
pub fn simulate(
    scene: &Scene,
    prepared: &Prepared,
    plant: &mut dyn Plant,
    controller: &mut dyn Controller,
    reference: &dyn Reference,
    recorder: Option<&mut RrdRecorder>,
) -> Result<Trace, RunError> {
    let outputs = Outputs {
        trace: true,
        ..Outputs::default()
    };
    let run = Run::from_parts(
        scene,
        prepared,
        Part::Borrowed(plant),
        Part::Borrowed(controller),
        SharedPart::Borrowed(reference),
        recorder.map(Part::Borrowed),
        &outputs,
    )?;
    run.finish()?
        .trace
        .ok_or_else(|| RunError::Failed("the run kept no trace".into()))
}
