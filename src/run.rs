//! The simulation loop of docs/design.md: sensors → controller → torque held for one period → plant.
//! One code path for both plants. Numerical trouble stops the run and keeps what was recorded.

use crate::assemble::{
    build_controller, build_reference, joint_reference, reference_start, BuildError,
};
use crate::control::{ControlInput, Controller};
use crate::plant::Plant;
use crate::record::{RrdRecorder, Sample, Summary, Trace};
use crate::reference::{RefSample, Reference};
use crate::robot::Model;
use crate::scene::{PlantKind, Scene, SceneError, Space};
use nalgebra::Vector3;
use std::path::PathBuf;
use std::sync::Arc;

// The builders live in the assembly layer; these names stay here for the batch runners.
pub use crate::assemble::{
    base_pose, build_plant, engine_objects, load_robot, maps_reference_to_joints, prepare,
    prepare_loaded, viewer_objects, Prepared,
};

/// Joint speeds beyond this (rad/s or m/s) mean the simulation has blown up.
pub const BLOW_UP_SPEED: f64 = 1e4;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scene or its files are wrong (exit code 2).
    #[error("{0}")]
    BadInput(String),
    /// Something else failed (exit code 1).
    #[error("{0}")]
    Failed(String),
}

impl From<SceneError> for RunError {
    fn from(e: SceneError) -> Self {
        RunError::BadInput(e.to_string())
    }
}

impl From<BuildError> for RunError {
    fn from(e: BuildError) -> Self {
        match e {
            BuildError::BadInput(m) => RunError::BadInput(m),
            BuildError::Failed(m) => RunError::Failed(m),
        }
    }
}

/// Where the optional rerun recording goes.
#[derive(Debug, Clone, Default)]
pub struct RrdOptions {
    pub path: Option<PathBuf>,
    pub spawn: bool,
}

/// A finished (or stopped) run.
pub struct RunOutput {
    pub trace: Trace,
    pub summary: Summary,
    /// The robot the run used.
    pub model: Arc<Model>,
}

/// The ee position in the world at configuration q.
fn ee_world(prepared: &Prepared, data: &mut crate::dynamics::Data, q: &[f64]) -> Vector3<f64> {
    prepared.ee_world(data, q)
}

/// Why a state means the run must stop, if it does.
fn numerical_trouble(q: &[f64], qd: &[f64]) -> Option<String> {
    if q.iter().chain(qd).any(|v| !v.is_finite()) {
        return Some("the state became NaN or infinite".into());
    }
    if let Some(v) = qd.iter().map(|v| v.abs()).reduce(f64::max) {
        if v > BLOW_UP_SPEED {
            return Some(format!(
                "blow-up: a joint speed reached {v:.3e} (limit {BLOW_UP_SPEED:e})"
            ));
        }
    }
    None
}

/// Runs a scene on the plant of `kind`.
pub fn run_scene(scene: &Scene, kind: PlantKind, rrd: &RrdOptions) -> Result<RunOutput, RunError> {
    run_prepared(scene, prepare(scene)?, kind, rrd)
}

/// [`run_scene`] once the scene is prepared.
pub fn run_prepared(
    scene: &Scene,
    prepared: Prepared,
    kind: PlantKind,
    rrd: &RrdOptions,
) -> Result<RunOutput, RunError> {
    let mut plant = build_plant(scene, &prepared, kind)?;
    let mut controller = build_controller(scene, &prepared.model)?;
    let reference = build_reference(scene, &reference_start(scene, &prepared))?;
    let reference = joint_reference(scene, &prepared, reference)?;
    let mut recorder = match (&rrd.path, rrd.spawn) {
        (None, false) => None,
        (path, spawn) => {
            let mut r =
                RrdRecorder::open(&format!("armlab_{}", scene.name), path.as_deref(), spawn)
                    .map_err(|e| RunError::Failed(e.to_string()))?;
            r.log_robot_geometry(&prepared.model)
                .map_err(|e| RunError::Failed(e.to_string()))?;
            r.log_objects(&viewer_objects(scene))
                .map_err(|e| RunError::Failed(e.to_string()))?;
            Some(r)
        }
    };
    let trace = simulate(
        scene,
        &prepared,
        plant.as_mut(),
        controller.as_mut(),
        reference.as_ref(),
        recorder.as_mut(),
    )?;
    if let Some(r) = recorder {
        r.finish().map_err(|e| RunError::Failed(e.to_string()))?;
    }
    let mut summary = Summary::from_trace(&trace);
    summary.extra.insert(
        "controller".into(),
        serde_json::Value::Object(controller.info()),
    );
    Ok(RunOutput {
        trace,
        summary,
        model: prepared.model,
    })
}

/// The loop itself, on any plant and controller.
pub fn simulate(
    scene: &Scene,
    prepared: &Prepared,
    plant: &mut dyn Plant,
    controller: &mut dyn Controller,
    reference: &dyn Reference,
    mut recorder: Option<&mut RrdRecorder>,
) -> Result<Trace, RunError> {
    let model = &prepared.model;
    let n = model.dof();
    let dt = scene.plant.dt;
    let steps = (scene.plant.duration / dt).round() as usize;
    let mut trace = Trace::new(model.name.clone(), plant.kind(), model.joint_names());
    // One sample per step: reserve them all so the trace never reallocates (and copies) mid-run.
    trace.samples.reserve_exact(steps + 1);
    let mut data = crate::dynamics::Data::new(model);
    let mut r = RefSample::zeros(reference.dim());
    let mut tau = vec![0.0; n];
    for k in 0..=steps {
        // Time from the step count, not by accumulation, so that runs are reproducible.
        let t = k as f64 * dt;
        let mut sensors = plant.sensors();
        sensors.t = t;
        reference.sample_into(t, &mut r);
        let stop = numerical_trouble(&sensors.q, &sensors.qd);
        let computed = if stop.is_none() && k < steps {
            let input = ControlInput {
                t,
                dt,
                sensors: &sensors,
                reference: &r,
            };
            controller.compute(&input, &mut tau)
        } else {
            Ok(())
        };
        let stop = stop
            .or_else(|| computed.err().map(|e| e.to_string()))
            .or_else(|| {
                tau.iter()
                    .any(|v| !v.is_finite())
                    .then(|| format!("controller produced a non-finite torque at t = {t} s"))
            });
        // The last row shows the final state; no torque is applied after it.
        if k == steps || stop.is_some() {
            tau.fill(0.0);
        }
        let ee = if sensors.q.iter().all(|v| v.is_finite()) {
            ee_world(prepared, &mut data, &sensors.q)
        } else {
            Vector3::repeat(f64::NAN)
        };
        // A Cartesian reference has no joint target: its columns are NaN and the ee reference is
        // recorded as extras instead (unless it was mapped to joints for a joint-space law).
        let cartesian =
            scene.reference.space == Space::Cartesian && !maps_reference_to_joints(scene);
        let q_ref = if cartesian {
            vec![f64::NAN; n]
        } else {
            r.pos.as_slice().to_vec()
        };
        let mut extras = controller.signals();
        if cartesian {
            for (axis, v) in ["x_ref", "y_ref", "z_ref"].iter().zip(r.pos.iter()) {
                extras.push((axis.to_string(), *v));
            }
        }
        // The sensor vectors are not needed after this step: they move into the sample.
        let sample = Sample {
            t,
            q: sensors.q,
            qd: sensors.qd,
            q_ref,
            tau: tau.clone(),
            ee,
            force: sensors.force,
            force_filtered: controller.filtered_force(),
            extras,
        };
        if let Some(rec) = recorder.as_deref_mut() {
            if stop.is_none() {
                rec.log_step(
                    t,
                    &plant.frame_poses(),
                    &plant.object_poses(),
                    &sample,
                    &contacts_of(plant),
                )
                .map_err(|e| RunError::Failed(e.to_string()))?;
            }
        }
        trace
            .push(sample)
            .map_err(|e| RunError::Failed(e.to_string()))?;
        if let Some(reason) = stop {
            trace.stop(t, reason);
            return Ok(trace);
        }
        if k == steps {
            break;
        }
        if let Err(e) = plant.step(&tau) {
            trace.stop(t + dt, e.to_string());
            return Ok(trace);
        }
    }
    Ok(trace)
}

fn contacts_of(plant: &dyn Plant) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    plant
        .contacts()
        .into_iter()
        .map(|c| (c.point, c.force))
        .collect()
}
