//! The JSON summary of a run (`armlab run --json`): who ran, how it ended, the final state and the
//! metrics, plus an open `extra` object for what later features add (parameter estimates,
//! controller gains, ...).
//!
//! Non-finite numbers (a run that blew up) are written as `null`: serde_json does that for every
//! f64, so the output is always valid JSON.

use super::atomic::write_atomically;
use super::metrics::Metrics;
use super::{RecordError, RunStatus, Sample, Trace};
use serde::Serialize;
use std::path::Path;

/// The state at the last sample.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FinalState {
    /// Time of the last sample, s.
    pub t: f64,
    /// Joint positions, rad or m.
    pub q: Vec<f64>,
    /// Joint velocities, rad/s or m/s.
    pub qd: Vec<f64>,
    /// End-effector position, world frame, m.
    pub ee: [f64; 3],
    /// Contact force on the robot, world frame, N.
    pub force: [f64; 3],
    /// The named extras at the last sample (final parameter estimates, ...), by name.
    pub extras: serde_json::Map<String, serde_json::Value>,
}

/// Everything `armlab run --json` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Robot name (URDF `<robot name>`).
    pub robot: String,
    /// Which plant ran it (`rapier`, `analytic`).
    pub plant: String,
    /// Number of movable joints.
    pub dof: usize,
    /// Movable joint names in coordinate order.
    pub joints: Vec<String>,
    /// Time span of the recorded samples, s.
    pub duration: f64,
    /// Number of recorded samples (control steps).
    pub steps: usize,
    /// "completed", "stopped", or "interrupted" (SIGINT or SIGTERM, see
    /// [`super::interrupt`]).
    pub status: String,
    /// Time at which a stopped run stopped; null when completed.
    pub stopped_at: Option<f64>,
    /// Why a stopped run stopped; null when completed.
    pub stop_reason: Option<String>,
    /// The state at the last sample (`final` in the JSON).
    #[serde(rename = "final")]
    pub final_state: FinalState,
    /// The tracking figures over the whole run.
    pub metrics: Metrics,
    /// The energy audit's figures (`[record] energy`): `residual_max`, `residual_final`,
    /// `total_max`, `residual_free`, `residual_contact`, J; absent without the audit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy: Option<serde_json::Value>,
    /// Open for later issues: parameter estimates, controller gains, ...
    pub extra: serde_json::Map<String, serde_json::Value>,
}

impl Summary {
    /// The summary of `trace`, with metrics computed by [`Metrics::from_trace`] and an empty
    /// `extra`. A trace without samples gives NaN (null) final values.
    pub fn from_trace(trace: &Trace) -> Self {
        let span = match (trace.samples.first(), trace.samples.last()) {
            (Some(a), Some(b)) => Some((a.t, b)),
            _ => None,
        };
        Self::of_run(
            RunFacts {
                robot: &trace.robot,
                plant: &trace.plant,
                joints: &trace.joint_names,
                status: &trace.status,
            },
            span,
            trace.samples.len(),
            Metrics::from_trace(trace),
        )
    }

    /// The summary of a run that recorded `steps` samples: `span` is the first sample's time and
    /// the last sample (None without samples), `metrics` its figures.
    pub fn of_run(
        facts: RunFacts,
        span: Option<(f64, &Sample)>,
        steps: usize,
        metrics: Metrics,
    ) -> Self {
        let n = facts.joints.len();
        let final_state = match span {
            Some((_, s)) => FinalState {
                t: s.t,
                q: s.q.clone(),
                qd: s.qd.clone(),
                ee: [s.ee.x, s.ee.y, s.ee.z],
                force: [s.force.x, s.force.y, s.force.z],
                extras: s
                    .extras
                    .iter()
                    .map(|(name, v)| (name.clone(), serde_json::Value::from(*v)))
                    .collect(),
            },
            None => FinalState {
                t: f64::NAN,
                q: vec![f64::NAN; n],
                qd: vec![f64::NAN; n],
                ee: [f64::NAN; 3],
                force: [f64::NAN; 3],
                extras: serde_json::Map::new(),
            },
        };
        let (status, stopped_at, stop_reason) = match facts.status {
            RunStatus::Completed => ("completed", None, None),
            RunStatus::Stopped { at, reason } if super::interrupt::is_interruption(reason) => {
                ("interrupted", Some(*at), Some(reason.clone()))
            }
            RunStatus::Stopped { at, reason } => ("stopped", Some(*at), Some(reason.clone())),
        };
        Self {
            robot: facts.robot.to_string(),
            plant: facts.plant.to_string(),
            dof: n,
            joints: facts.joints.to_vec(),
            // As Trace::duration: last t − first t.
            duration: span.map_or(0.0, |(t0, last)| last.t - t0),
            steps,
            status: status.to_string(),
            stopped_at,
            stop_reason,
            final_state,
            metrics,
            energy: None,
            extra: serde_json::Map::new(),
        }
    }
}

/// Who ran and how it ended, for [`Summary::of_run`].
#[derive(Debug, Clone, Copy)]
pub struct RunFacts<'a> {
    /// Robot name (URDF `<robot name>`).
    pub robot: &'a str,
    /// Which plant ran it (`rapier`, `analytic`).
    pub plant: &'a str,
    /// Movable joint names in coordinate order.
    pub joints: &'a [String],
    /// How the run ended.
    pub status: &'a RunStatus,
}

/// The summary as pretty-printed JSON.
pub fn summary_json(summary: &Summary) -> String {
    // Serializing these plain structs cannot fail (string keys, no custom serializers); the
    // fallback only keeps this function total.
    serde_json::to_string_pretty(summary)
        .unwrap_or_else(|e| format!("{{\"error\": {:?}}}", e.to_string()))
}

/// Writes the pretty JSON summary to `path`, whole or not at all.
pub fn write_summary(summary: &Summary, path: &Path) -> Result<(), RecordError> {
    let text = summary_json(summary);
    write_atomically(path, |out| {
        out.write_all(text.as_bytes())
            .and_then(|()| out.write_all(b"\n"))
            .map_err(|e| RecordError::io(path, "cannot write", &e))
    })
}
