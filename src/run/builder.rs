//! [`RunBuilder`]: the one way to run a scene, with its own law, a law of the caller's, or
//! torques the caller passes step by step, writing what the CLI writes (the streamed CSV with the
//! law's signals as extra columns, the JSON summary with its `info`, the `.rrd` with the same
//! blueprint).

use super::actuators::{Actuators, TAU_CMD_PREFIX};
use super::energy::EnergyStage;
use super::ft_sensor::{sensor_body, FtStage, FT_NAMES};
use super::momentum::MomentumStage;
use super::observation::Observer;
use super::passivity::{PassivityStage, PASSIVITY_NAMES};
use super::sensors::SensorStage;
use super::simulation::{
    fill_q_ref, prepare_recorder, Internal, Recorder, Run, Torques, Workspace, ORIENTATION_ERROR,
};
use super::{RrdOptions, RunError};

/// The trace column that marks a control instant (1) among the physics steps (0), present when
/// the control period is more than one step.
pub const CONTROL_COLUMN: &str = "control";
use crate::assemble::{
    build_controller, build_controller_reference, build_plant, internal_dynamics,
    maps_reference_to_joints, plant_dynamics, scene_reference, Prepared,
};
use crate::control::operational_space::EeTask;
use crate::control::task_config::SingularityConfig;
use crate::control::{Controller, ModelState};
use crate::multibody::Data;
use crate::plant::Plant;
use crate::record::{
    reserved_column, BodyPose, RecordError, RrdRecorder, Sample, Sinks, EE_REF_NAMES,
};
use crate::reference::{RefSample, Reference};
use crate::scene::{ObjectConfig, PlantKind, Scene, Space};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Where the law comes from.
enum LawSource {
    /// The one the scene's `controller.kind` names.
    Scene,
    /// A law the caller made.
    Given(Box<dyn Controller>),
    /// No law: the caller passes the torques to [`Run::step_with`].
    Caller,
}

/// Builds a [`Run`] of a scene. Everything but the scene is optional: by default the run uses
/// the scene's plant, its law and its reference, and writes nothing but the summary.
///
/// ```
/// use armlab::run::{RunBuilder, StepOutcome};
/// use armlab::scene::{PlantKind, Scene};
///
/// let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/planar2_hold.toml");
/// let scene = Scene::load(&path, &["plant.duration=0.05".to_string()]).unwrap();
/// // The scene's own law on the analytic plant, keeping the samples.
/// let done = RunBuilder::new(&scene).plant(PlantKind::Analytic).trace(true).build().unwrap()
///     .finish().unwrap();
/// assert_eq!(done.trace.samples.len(), 51);
///
/// // The caller's torques, one step at a time: here gravity compensation from the internal model.
/// let mut run = RunBuilder::new(&scene).plant(PlantKind::Analytic).external().build().unwrap();
/// while !run.is_done() {
///     let tau = run.model_state().unwrap().gravity().clone();
///     assert_eq!(run.step_with(tau.as_slice(), &[]).unwrap(), StepOutcome::Continue);
/// }
/// let held = run.finish().unwrap();
/// assert_eq!(held.summary.status, "completed");
/// ```
pub struct RunBuilder<'a> {
    scene: Scene,
    prepared: Option<Prepared>,
    plant_kind: Option<PlantKind>,
    plant: Option<Box<dyn Plant>>,
    law: LawSource,
    reference: Option<Box<dyn Reference>>,
    signal_names: Vec<String>,
    csv: Option<PathBuf>,
    rrd: RrdOptions,
    trace: bool,
    recorder: Option<&'a mut RrdRecorder>,
    cancel: Option<Arc<AtomicBool>>,
}

impl<'a> RunBuilder<'a> {
    /// A run of `scene` (copied: the builder and the run do not borrow it).
    pub fn new(scene: &Scene) -> Self {
        Self {
            scene: scene.clone(),
            prepared: None,
            plant_kind: None,
            plant: None,
            law: LawSource::Scene,
            reference: None,
            signal_names: Vec::new(),
            csv: None,
            rrd: RrdOptions::default(),
            trace: false,
            recorder: None,
            cancel: None,
        }
    }

    /// A flag the caller sets (from another thread, or a signal check) to stop the run at its
    /// next step, as SIGINT stops the command line's: every complete row kept, the recordings
    /// closed, the summary's status `interrupted`.
    pub fn cancel(mut self, flag: Arc<AtomicBool>) -> Self {
        self.cancel = Some(flag);
        self
    }

    /// The robot already loaded and placed ([`crate::assemble::prepare`]), so that a batch of
    /// runs loads each URDF once; otherwise `build` prepares it.
    pub fn prepared(mut self, prepared: Prepared) -> Self {
        self.prepared = Some(prepared);
        self
    }

    /// The plant to run on (default: the scene's `plant.kind`).
    pub fn plant(mut self, kind: PlantKind) -> Self {
        self.plant_kind = Some(kind);
        self
    }

    /// A plant the caller built (a test double, a plant with a fault), instead of the scene's.
    pub fn plant_instance(mut self, plant: Box<dyn Plant>) -> Self {
        self.plant = Some(plant);
        self
    }

    /// The caller's law instead of the scene's. It receives the scene's reference as written
    /// (joint or Cartesian, as `reference.space` says), and the internal model it asks for
    /// ([`Controller::model_needs`]).
    pub fn controller(mut self, law: Box<dyn Controller>) -> Self {
        self.law = LawSource::Given(law);
        self
    }

    /// No law: the caller passes each step's torques to [`Run::step_with`], reading the state
    /// from [`Run::observation`] and the internal model from [`Run::model_state`].
    pub fn external(mut self) -> Self {
        self.law = LawSource::Caller;
        self
    }

    /// The names of the signals a caller-driven run records as extra CSV columns, whose values
    /// each [`Run::step_with`] passes.
    pub fn signal_names(mut self, names: Vec<String>) -> Self {
        self.signal_names = names;
        self
    }

    /// A reference the caller made, instead of the scene's.
    pub fn reference(mut self, reference: Box<dyn Reference>) -> Self {
        self.reference = Some(reference);
        self
    }

    /// Stream the samples to this CSV (a temporary sibling, renamed onto it when the run ends,
    /// also when it stops early).
    pub fn csv(mut self, path: impl Into<PathBuf>) -> Self {
        self.csv = Some(path.into());
        self
    }

    /// Record the run to this `.rrd` file.
    pub fn rrd(mut self, path: impl Into<PathBuf>) -> Self {
        self.rrd.path = Some(path.into());
        self
    }

    /// Stream the run to a rerun viewer it starts.
    pub fn spawn(mut self, spawn: bool) -> Self {
        self.rrd.spawn = spawn;
        self
    }

    /// The rerun recording as [`RrdOptions`].
    pub fn rrd_options(mut self, rrd: RrdOptions) -> Self {
        self.rrd = rrd;
        self
    }

    /// Keep every sample in memory as the result's [`crate::record::Trace`] (for the report,
    /// `compare` and tests; memory then grows with the run).
    pub fn trace(mut self, keep: bool) -> Self {
        self.trace = keep;
        self
    }

    /// Record into a recorder the caller made, prepared ([`prepare_recorder`], and whatever else
    /// it logs first) and finishes itself; the `.rrd` options are then ignored.
    pub fn recorder(mut self, recorder: &'a mut RrdRecorder) -> Self {
        self.recorder = Some(recorder);
        self
    }

    /// Builds the plant, the law and its internal model, the reference and the recordings,
    /// ready for the first step. Bad input (a signal name that collides with a column the run
    /// writes, a run that would not fit in memory) is [`RunError::BadInput`].
    pub fn build(self) -> Result<Run<'a>, RunError> {
        let RunBuilder {
            scene,
            prepared,
            plant_kind,
            plant,
            law,
            reference,
            signal_names,
            csv,
            rrd,
            trace,
            recorder,
            cancel,
        } = self;
        let prepared = match prepared {
            Some(p) => p,
            None => crate::assemble::prepare(&scene)?,
        };
        let model = prepared.model.clone();
        let n = model.dof();
        let mut plant = match plant {
            Some(p) => p,
            None => build_plant(&scene, &prepared, plant_kind.unwrap_or(scene.plant.kind))?,
        };
        let scene_law = matches!(law, LawSource::Scene);
        let torques = match law {
            LawSource::Scene => Torques::Law(build_controller(&scene, &model)?),
            LawSource::Given(law) => Torques::Law(law),
            LawSource::Caller => Torques::Caller,
        };
        // The scene's own law gets its reference mapped to joints where it accepts a Cartesian
        // one only through the IK; another law gets the reference as written.
        let mapped = scene_law && maps_reference_to_joints(&scene);
        let reference = match reference {
            Some(r) => r,
            None if scene_law => build_controller_reference(&scene, &prepared)?,
            None => scene_reference(&scene, &prepared)?,
        };
        let cartesian = scene.reference.space == Space::Cartesian && !mapped;
        let dt = scene.plant.dt;
        let steps = super::memory::planned_steps(&scene);
        let t_end = steps as f64 * dt;
        let mut r = RefSample::zeros(reference.dim());
        reference.sample_into(t_end, &mut r);
        // The metrics measure against the planned end: the reference at the last step, as the
        // last sample's qref columns will hold it.
        let mut r_end = vec![0.0; n];
        if fill_q_ref(&mut r_end, &r, cartesian, t_end).is_err() {
            // A reference that does not fit the joints fails the first step, with its time.
            r_end.fill(f64::NAN);
        }

        let law_signals = match &torques {
            Torques::Law(law) => law.signal_names(),
            Torques::Caller => signal_names,
        };
        check_signal_names(&law_signals)?;
        let n_signals = law_signals.len();
        let mut extras: Vec<(String, f64)> =
            law_signals.into_iter().map(|name| (name, 0.0)).collect();
        // With a control period of k > 1 physics steps, which rows are control instants.
        let control_every = scene.plant.control_every();
        let control_column = (control_every > 1).then(|| {
            extras.push((CONTROL_COLUMN.to_string(), 0.0));
            n_signals
        });
        // With effort limits, the commanded torque beside the applied one.
        let actuators = Actuators::new(&scene.robot.actuators, &model);
        let tau_cmd_column = actuators.limits_on().then(|| {
            let first = extras.len();
            extras.extend((0..n).map(|i| (format!("{TAU_CMD_PREFIX}{i}"), 0.0)));
            first
        });
        // With sensor models, the sensed values beside the true ones.
        let sensors = SensorStage::new(&scene.sensors, n, scene.plant.control_dt());
        let sensed_names = sensors.column_names(n);
        let sensed_column = (!sensed_names.is_empty()).then(|| {
            let first = extras.len();
            extras.extend(sensed_names.into_iter().map(|name| (name, 0.0)));
            first
        });
        // With a wrist force/torque sensor, its reading.
        let ft = match &scene.sensors.ft {
            Some(config) => {
                let body = sensor_body(&model, &config.link)
                    .map_err(|e| RunError::BadInput(scene.error("sensors.ft.link", e)))?;
                Some(FtStage::new(config, body, &model, scene.sensors.seed))
            }
            None => None,
        };
        let ft_column = ft.is_some().then(|| {
            let first = extras.len();
            extras.extend(FT_NAMES.iter().map(|name| (name.to_string(), 0.0)));
            first
        });
        // With a momentum observer, its estimates.
        let momentum = match &scene.observer {
            Some(o) => Some(
                MomentumStage::new(
                    internal_dynamics(&scene, &model)?,
                    o.gain,
                    scene.plant.control_dt(),
                    model.clone(),
                    prepared.base,
                )
                .map_err(|e| RunError::BadInput(scene.error("observer.gain", e.to_string())))?,
            ),
            None => None,
        };
        let momentum_column = momentum.is_some().then(|| {
            let first = extras.len();
            extras.extend(
                MomentumStage::column_names(n)
                    .into_iter()
                    .map(|name| (name, 0.0)),
            );
            first
        });
        // With `[controller.passivity]` and a law (a caller's torques have no port), the observer.
        let passivity = match (&scene.controller.passivity, &torques) {
            (Some(config), Torques::Law(_)) if config.observe => {
                Some(PassivityStage::new(n, scene.plant.control_dt(), config))
            }
            _ => None,
        };
        let passivity_column = passivity.is_some().then(|| {
            let first = extras.len();
            extras.extend(PASSIVITY_NAMES.iter().map(|name| (name.to_string(), 0.0)));
            first
        });
        let tracks_orientation = cartesian && r.orientation.is_some();
        if tracks_orientation {
            extras.push((ORIENTATION_ERROR.to_string(), 0.0));
        }
        // With the energy audit, its columns last before the Cartesian reference (the recorder
        // plots them as their own group).
        let energy = if scene.record.energy {
            plant.track_energy(&model, &prepared.base);
            Some(EnergyStage::new(
                &scene,
                model.clone(),
                plant_dynamics(&scene, &model)?,
            ))
        } else {
            None
        };
        let energy_column = energy.is_some().then(|| {
            let first = extras.len();
            extras.extend(
                EnergyStage::column_names()
                    .into_iter()
                    .map(|name| (name, 0.0)),
            );
            first
        });
        if cartesian {
            extras.extend(EE_REF_NAMES.iter().map(|name| (name.to_string(), 0.0)));
        }
        // Checked before the trace is reserved (the joint table, if any, was checked when the
        // reference was built).
        let names: Vec<String> = extras.iter().map(|(name, _)| name.clone()).collect();
        let memory = super::memory::estimate(&scene, n, &names, trace);
        super::memory::check(&scene, &memory)?;

        let needs = match &torques {
            Torques::Law(law) => law.model_needs(),
            Torques::Caller => crate::control::ModelNeeds::ALL,
        };
        let internal = if needs.dynamics {
            Some(Internal {
                state: internal_model_state(&scene, &prepared)?,
                needs,
                at: None,
            })
        } else {
            None
        };
        let mut notes = Vec::new();
        let recorder = match (recorder, &rrd.path, rrd.spawn) {
            (Some(r), _, _) => Some(Recorder::Borrowed(r)),
            (None, None, false) => None,
            (None, path, spawn) => {
                let failed = |e: RecordError| RunError::Failed(e.to_string());
                let mut r =
                    RrdRecorder::open(&format!("armlab_{}", scene.name), path.as_deref(), spawn)
                        .map_err(failed)?;
                // The recording names the law that runs: the scene's, or the caller's.
                let mut shown = scene.clone();
                match &torques {
                    Torques::Law(law) if !scene_law => shown.controller.kind = law.name().into(),
                    Torques::Caller => shown.controller.kind = "the caller's torques".into(),
                    Torques::Law(_) => {}
                }
                notes =
                    prepare_recorder(&mut r, &shown, &prepared, plant.kind()).map_err(failed)?;
                Some(Recorder::Owned(Box::new(r)))
            }
        };
        let mut sample = Sample::zeros(0.0, n);
        sample.extras = extras;
        // The free bodies' poses, after every other column (record::csv); filled each step.
        sample.bodies = free_bodies(&scene);
        let mut sinks = Sinks::new(
            &model.name,
            plant.kind(),
            model.joint_names(),
            (t_end, &r_end),
            csv,
            trace,
        );
        sinks.reserve(memory.samples as usize);
        let space = if cartesian {
            Space::Cartesian
        } else {
            Space::Joint
        };
        let make_observer = || {
            Observer::new(
                model.clone(),
                prepared.base,
                scene.objects.len(),
                reference.dim(),
                space,
            )
            .map_err(|e| RunError::Failed(e.to_string()))
        };
        let observer = make_observer()?;
        // With sensor models the law's observation is not the true state: a second workspace
        // keeps the true one for a caller who asks.
        let true_observer = match sensed_column {
            Some(_) => Some(make_observer()?),
            None => None,
        };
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
        Ok(Run {
            base: prepared.base,
            model,
            plant,
            torques,
            reference,
            recorder,
            sinks,
            ws,
            internal,
            observer,
            dt,
            control_every,
            control_column,
            actuators,
            tau_cmd_column,
            sensors,
            sensed_column,
            momentum,
            momentum_column,
            energy,
            energy_column,
            passivity,
            passivity_column,
            ft,
            ft_column,
            force_source: scene.controller.force_source.unwrap_or_default(),
            true_observer,
            steps,
            k: 0,
            cartesian,
            tracks_orientation,
            closing: false,
            outcome: None,
            notes,
            cancel,
        })
    }
}

/// A pose slot for every free body (cube) of the scene, in scene order, NaN until the first
/// step records it.
fn free_bodies(scene: &Scene) -> Vec<BodyPose> {
    let nan = Isometry3::from_parts(
        Translation3::from(Vector3::repeat(f64::NAN)),
        UnitQuaternion::new_unchecked(Quaternion::new(f64::NAN, f64::NAN, f64::NAN, f64::NAN)),
    );
    scene
        .objects
        .iter()
        .enumerate()
        .filter(|(_, o)| matches!(o, ObjectConfig::Cube(_)))
        .map(|(object, _)| BodyPose { object, pose: nan })
        .collect()
}

/// A law's signal names must be new columns: none of the run's own, and no name twice.
fn check_signal_names(names: &[String]) -> Result<(), RunError> {
    for (i, name) in names.iter().enumerate() {
        if name.is_empty() || name.contains([',', '\n', '\r', '"']) {
            return Err(RunError::bad_input(
                format!("signal name {name:?}"),
                "expected a non-empty CSV column name without commas, quotes or line breaks",
            ));
        }
        if reserved_column(name)
            || name == ORIENTATION_ERROR
            || EE_REF_NAMES.contains(&name.as_str())
        {
            return Err(RunError::bad_input(
                format!("signal name \"{name}\""),
                "collides with a column the run writes (t, q*, qd*, qref*, tau*, ee_*, f_*, ff_*, control, tau_cmd*, *_sensed*, ft_*, tau_ext_hat*, f_hat*, obj<k>_*, energy_*, passivity_*, orientation_error, x_ref, y_ref, z_ref)",
            ));
        }
        if names[..i].contains(name) {
            return Err(RunError::bad_input(
                format!("signal name \"{name}\""),
                "given twice",
            ));
        }
    }
    Ok(())
}

/// The scene's internal model for a law that asks for it, or a caller stepping the run: the
/// `[controller.model]` dynamics, the tool in the internal model's lengths, Λ over the scene's
/// task rows (`controller.task`, the position task by default).
fn internal_model_state(scene: &Scene, prepared: &Prepared) -> Result<ModelState, RunError> {
    let model = &prepared.model;
    let dynamics = internal_dynamics(scene, model)?;
    let c = &scene.controller;
    let kin_model = if c.model.length_scale == 1.0 {
        model.clone()
    } else {
        Arc::new(model.scaled(1.0, c.model.length_scale))
    };
    let choice = c.task.clone().unwrap_or_default();
    let key = if c.task.is_some() {
        "controller.task"
    } else {
        "robot.urdf"
    };
    let bad = |e: String| RunError::BadInput(scene.error(key, e));
    let task = EeTask::with_choice(
        kin_model.clone(),
        prepared.base,
        &choice,
        &SingularityConfig::default(),
    )
    .map_err(|e| bad(e.to_string()))?;
    ModelState::new(dynamics, kin_model, prepared.base, task.rows()).map_err(|e| bad(e.to_string()))
}
