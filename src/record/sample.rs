//! What a run records: one [`Sample`] per control step, gathered in a [`Trace`] with the run's
//! metadata. The trace is plain data; CSV, JSON summary, metrics and rerun all read from it.

use super::RecordError;
use nalgebra::{Isometry3, Vector3};

/// The world pose of one free body (a cube) at a sample: what the CSV's `obj<k>_x`, `obj<k>_y`,
/// `obj<k>_z`, `obj<k>_qw`, `obj<k>_qx`, `obj<k>_qy`, `obj<k>_qz` columns hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyPose {
    /// The object's index k in the scene's `[[objects]]`.
    pub object: usize,
    /// The body's centre and orientation, world frame (the quaternion as the plant holds it:
    /// q and −q are the same rotation).
    pub pose: Isometry3<f64>,
}

impl BodyPose {
    /// The column names of object `k`'s pose, in CSV order.
    pub fn column_names(k: usize) -> [String; 7] {
        ["x", "y", "z", "qw", "qx", "qy", "qz"].map(|c| format!("obj{k}_{c}"))
    }

    /// The seven numbers of the pose, in the order of [`BodyPose::column_names`].
    pub fn values(&self) -> [f64; 7] {
        let t = &self.pose.translation.vector;
        let q = self.pose.rotation.quaternion();
        [t.x, t.y, t.z, q.w, q.i, q.j, q.k]
    }
}

/// One recorded control step.
///
/// `q`, `qd`, `q_ref` and `tau` have one entry per joint (length n). `extras` are named scalars
/// that a controller wants in the record (parameter estimates, filter states, ...): every sample
/// of a trace must carry the same names in the same order, so that the CSV columns are stable.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Joint positions (rad or m).
    pub q: Vec<f64>,
    /// Joint velocities (rad/s or m/s).
    pub qd: Vec<f64>,
    /// Reference joint positions.
    pub q_ref: Vec<f64>,
    /// Commanded joint torques/forces (N m or N), held over the step that follows.
    pub tau: Vec<f64>,
    /// End-effector position, world frame, m.
    pub ee: Vector3<f64>,
    /// Contact force the environment exerts on the robot, world frame, N (zero without contact).
    pub force: Vector3<f64>,
    /// The same force after the controller's filter, where the controller filters it.
    pub force_filtered: Option<Vector3<f64>>,
    /// Named scalar extras, in a fixed order across the trace.
    pub extras: Vec<(String, f64)>,
    /// The pose of every free body of the world, in scene order (the same objects in every
    /// sample of a trace); written after the extras.
    pub bodies: Vec<BodyPose>,
}

impl Sample {
    /// A sample at time `t` with every joint quantity zero for `dof` joints.
    pub fn zeros(t: f64, dof: usize) -> Self {
        Self {
            t,
            q: vec![0.0; dof],
            qd: vec![0.0; dof],
            q_ref: vec![0.0; dof],
            tau: vec![0.0; dof],
            ee: Vector3::zeros(),
            force: Vector3::zeros(),
            force_filtered: None,
            extras: Vec::new(),
            bodies: Vec::new(),
        }
    }

    /// Tracking error e = q_ref − q of joint `i`.
    pub fn error(&self, i: usize) -> f64 {
        self.q_ref[i] - self.q[i]
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunStatus {
    /// The run reached its duration.
    Completed,
    /// The run was stopped early (blow-up, NaN, ...) at time `at`; the samples up to then are kept.
    Stopped {
        /// Time at which the run stopped, s.
        at: f64,
        /// Why the run stopped.
        reason: String,
    },
}

/// A whole run: its samples in time order plus what is needed to read them.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// URDF `<robot name>`.
    pub robot: String,
    /// Which plant ran it ("rapier", "analytic").
    pub plant: String,
    /// Movable joint names in coordinate order; their count is the trace's dof.
    pub joint_names: Vec<String>,
    /// The samples, in time order.
    pub samples: Vec<Sample>,
    /// How the run ended.
    pub status: RunStatus,
}

impl Trace {
    /// An empty, completed trace.
    pub fn new(
        robot: impl Into<String>,
        plant: impl Into<String>,
        joint_names: Vec<String>,
    ) -> Self {
        Self {
            robot: robot.into(),
            plant: plant.into(),
            joint_names,
            samples: Vec::new(),
            status: RunStatus::Completed,
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joint_names.len()
    }

    /// Appends a sample after checking that it has the trace's shape (see [`Trace::check_sample`]).
    pub fn push(&mut self, sample: Sample) -> Result<(), RecordError> {
        self.check_sample(&sample)?;
        self.samples.push(sample);
        Ok(())
    }

    /// Marks the run as stopped early.
    pub fn stop(&mut self, at: f64, reason: impl Into<String>) {
        self.status = RunStatus::Stopped {
            at,
            reason: reason.into(),
        };
    }

    /// Time span covered by the samples (last t − first t), 0 for fewer than two samples.
    pub fn duration(&self) -> f64 {
        match (self.samples.first(), self.samples.last()) {
            (Some(a), Some(b)) => b.t - a.t,
            _ => 0.0,
        }
    }

    /// Extra names as fixed by the first sample (the CSV's extra columns).
    pub fn extra_names(&self) -> Vec<&str> {
        self.samples
            .first()
            .map(|s| s.extras.iter().map(|(n, _)| n.as_str()).collect())
            .unwrap_or_default()
    }

    /// Whether the trace records a filtered force (decided by the first sample).
    pub fn has_filtered_force(&self) -> bool {
        self.samples
            .first()
            .is_some_and(|s| s.force_filtered.is_some())
    }

    /// The objects whose poses the trace records (fixed by the first sample).
    pub fn body_objects(&self) -> Vec<usize> {
        self.samples
            .first()
            .map(|s| s.bodies.iter().map(|b| b.object).collect())
            .unwrap_or_default()
    }

    /// Checks that `sample` has n entries in every joint vector and the same extras, bodies and
    /// filtered force presence as the first sample, so that every CSV row has the header's
    /// columns.
    pub fn check_sample(&self, sample: &Sample) -> Result<(), RecordError> {
        let first = self.samples.first().map(|f| {
            (
                f.force_filtered.is_some(),
                f.extras.iter().map(|(n, _)| n.as_str()),
                f.bodies.iter().map(|b| b.object),
            )
        });
        check_shape(self.dof(), first, sample)
    }
}

/// Checks that `sample` has `n` entries in every joint vector and, given the first sample's
/// filtered-force presence, extra names and body objects, the same ones. Allocates only to
/// report an error.
pub(crate) fn check_shape<'a>(
    n: usize,
    first: Option<(
        bool,
        impl Iterator<Item = &'a str> + Clone,
        impl Iterator<Item = usize> + Clone,
    )>,
    sample: &Sample,
) -> Result<(), RecordError> {
    let lengths = [
        ("q", sample.q.len()),
        ("qd", sample.qd.len()),
        ("q_ref", sample.q_ref.len()),
        ("tau", sample.tau.len()),
    ];
    for (field, got) in lengths {
        if got != n {
            return Err(RecordError::Inconsistent {
                t: sample.t,
                field: field.to_string(),
                expected: format!("{n} values (one per joint)"),
                got: format!("{got} values"),
            });
        }
    }
    let Some((filtered, names, bodies)) = first else {
        return Ok(());
    };
    if filtered != sample.force_filtered.is_some() {
        return Err(RecordError::Inconsistent {
            t: sample.t,
            field: "force_filtered".to_string(),
            expected: presence(filtered).to_string(),
            got: presence(sample.force_filtered.is_some()).to_string(),
        });
    }
    let same_names = names.clone().count() == sample.extras.len()
        && names.clone().zip(&sample.extras).all(|(a, (b, _))| a == b);
    if !same_names {
        let list = |v: Vec<&str>| format!("[{}]", v.join(", "));
        return Err(RecordError::Inconsistent {
            t: sample.t,
            field: "extras".to_string(),
            expected: list(names.collect()),
            got: list(sample.extras.iter().map(|(n, _)| n.as_str()).collect()),
        });
    }
    let same_bodies = bodies.clone().count() == sample.bodies.len()
        && bodies
            .clone()
            .zip(&sample.bodies)
            .all(|(a, b)| a == b.object);
    if !same_bodies {
        let list = |v: Vec<usize>| {
            let v: Vec<String> = v.iter().map(|k| format!("obj{k}")).collect();
            format!("[{}]", v.join(", "))
        };
        return Err(RecordError::Inconsistent {
            t: sample.t,
            field: "bodies".to_string(),
            expected: list(bodies.collect()),
            got: list(sample.bodies.iter().map(|b| b.object).collect()),
        });
    }
    Ok(())
}

fn presence(present: bool) -> &'static str {
    if present {
        "present (as in the first sample)"
    } else {
        "absent (as in the first sample)"
    }
}
