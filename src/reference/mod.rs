//! References (trajectories): q_ref, q̇_ref, q̈_ref (or the ee position and its derivatives) as
//! functions of time, one kind per file, all behind [`Reference`].
//!
//! Every reference is defined for all t: before its start it holds its first point, after its end
//! it holds its last, with zero velocity and acceleration there.

pub mod cartesian_line;
pub mod config;
pub mod cubic;
pub mod double_s;
pub mod hold;
pub mod joint_map;
pub mod quintic;
pub mod sine;

use nalgebra::DVector;

use crate::config::{issue, Issue, PerAxis};

pub use config::{check_reference, check_reference_dim, ReferenceConfig, ReferenceKind, Space};

pub use cartesian_line::CartesianLine;
pub use cubic::Cubic;
pub use double_s::{DoubleS, DoubleSProfile};
pub use hold::Hold;
pub use joint_map::{JointMap, JointMapError};
pub use quintic::Quintic;
pub use sine::Sine;

/// Position, velocity and acceleration of a reference at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct RefSample {
    pub pos: DVector<f64>,
    pub vel: DVector<f64>,
    pub acc: DVector<f64>,
}

impl RefSample {
    /// Copies `other` into `self` in place when the sizes match (the per-step case, no
    /// allocation: nalgebra's derived `clone_from` reallocates), else reallocates once.
    pub fn copy_from(&mut self, other: &RefSample) {
        if self.pos.len() == other.pos.len() {
            self.pos.copy_from(&other.pos);
            self.vel.copy_from(&other.vel);
            self.acc.copy_from(&other.acc);
        } else {
            *self = other.clone();
        }
    }

    pub fn zeros(dim: usize) -> Self {
        RefSample {
            pos: DVector::zeros(dim),
            vel: DVector::zeros(dim),
            acc: DVector::zeros(dim),
        }
    }

    /// At rest at `pos`.
    pub fn at_rest(pos: &DVector<f64>) -> Self {
        RefSample {
            pos: pos.clone(),
            vel: DVector::zeros(pos.len()),
            acc: DVector::zeros(pos.len()),
        }
    }
}

/// A trajectory in joint space or in the ee position space (which one is the scene's
/// `reference.space`; mapping a Cartesian reference to joints is the caller's business).
pub trait Reference: Send + Sync {
    /// Number of coordinates.
    fn dim(&self) -> usize;

    /// Writes the sample at time `t` (s) into `out`, whose vectors have `dim()` entries; this
    /// allocates nothing, for use in the control loop.
    fn sample_into(&self, t: f64, out: &mut RefSample);

    /// The sample at time `t`.
    fn sample(&self, t: f64) -> RefSample {
        let mut out = RefSample::zeros(self.dim());
        self.sample_into(t, &mut out);
        out
    }

    /// The time after which the reference stands still (`None` if it never does, e.g. a sine).
    fn end_time(&self) -> Option<f64>;
}

/// Builds the reference a scene describes. `start` is where the robot starts in the reference's
/// space: q0 for a joint-space reference, the initial ee position for a Cartesian one; it fixes
/// the dimension, is the default `target` of `hold` and `center` of `sine`, and the start of
/// `double_s` and `cartesian_line`. `cubic` and `quintic` use their waypoints as given (the first
/// waypoint is the start of the motion).
///
/// Errors name the key (`reference.target`, ...) but no file; the assembly layer adds it.
pub fn from_config(config: &ReferenceConfig, start: &[f64]) -> Result<Box<dyn Reference>, Issue> {
    check_reference(config)?;
    let dim = start.len();
    if dim == 0 {
        return Err(issue("reference", "the start point has no coordinates"));
    }
    check_reference_dim(config, dim, "as many as the start point")?;
    let start = DVector::from_column_slice(start);
    // check_reference guarantees the keys a kind requires; these are only the fallbacks for a
    // hand-built config that skipped it.
    let missing = |key: &str| {
        issue(
            format!("reference.{key}"),
            format!(
                "missing required key for reference kind \"{}\"",
                config.kind
            ),
        )
    };
    let vector = |v: &Vec<f64>| DVector::from_column_slice(v);
    let per_axis = |key: &str, v: &Option<PerAxis>| -> Result<DVector<f64>, Issue> {
        let values = v.as_ref().ok_or_else(|| missing(key))?;
        values
            .resolve(dim)
            .map(DVector::from_vec)
            .ok_or_else(|| issue(format!("reference.{key}"), format!("expected {dim} values")))
    };
    let reference: Box<dyn Reference> = match config.kind {
        ReferenceKind::Hold => Box::new(Hold::new(config.target.as_ref().map_or(start, vector))),
        ReferenceKind::Cubic | ReferenceKind::Quintic => {
            let points: Vec<DVector<f64>> = config
                .waypoints
                .as_ref()
                .ok_or_else(|| missing("waypoints"))?
                .iter()
                .map(vector)
                .collect();
            let times = config.times.clone().ok_or_else(|| missing("times"))?;
            if config.kind == ReferenceKind::Cubic {
                Box::new(Cubic::new(points, times))
            } else {
                Box::new(Quintic::new(points, times))
            }
        }
        ReferenceKind::DoubleS => {
            let target = vector(config.target.as_ref().ok_or_else(|| missing("target"))?);
            Box::new(DoubleS::new(
                start,
                target,
                &per_axis("v_max", &config.v_max)?,
                &per_axis("a_max", &config.a_max)?,
                &per_axis("j_max", &config.j_max)?,
            ))
        }
        ReferenceKind::Sine => Box::new(Sine::new(
            config.center.as_ref().map_or(start, vector),
            per_axis("amplitude", &config.amplitude)?,
            per_axis("omega", &config.omega)?,
        )),
        ReferenceKind::CartesianLine => Box::new(CartesianLine::new(
            start,
            vector(
                config
                    .velocity
                    .as_ref()
                    .ok_or_else(|| missing("velocity"))?,
            ),
            config.duration.ok_or_else(|| missing("duration"))?,
        )),
    };
    Ok(reference)
}

/// Index `i` of the segment [times[i], times[i+1]] containing `t`, for `times[0] <= t < last`.
pub(crate) fn segment_at(times: &[f64], t: f64) -> usize {
    // partition_point: number of times <= t; the segment starts at the last of them.
    let after = times.partition_point(|&ti| ti <= t);
    after.saturating_sub(1).min(times.len().saturating_sub(2))
}

/// A piecewise polynomial through waypoints with zero velocity (and, for quintics, zero
/// acceleration) at every waypoint: each segment is start + Δ·b(s), s = (t − t_i)/h, and `blend`
/// returns (b, b', b'') with respect to s.
pub(crate) fn sample_blended(
    points: &[DVector<f64>],
    times: &[f64],
    t: f64,
    blend: fn(f64) -> (f64, f64, f64),
    out: &mut RefSample,
) {
    let last = times.len() - 1;
    if t <= times[0] || t >= times[last] {
        let hold = if t <= times[0] {
            &points[0]
        } else {
            &points[last]
        };
        out.pos.copy_from(hold);
        out.vel.fill(0.0);
        out.acc.fill(0.0);
        return;
    }
    let i = segment_at(times, t);
    let h = times[i + 1] - times[i];
    let s = (t - times[i]) / h;
    let (b, db, ddb) = blend(s);
    let (from, to) = (&points[i], &points[i + 1]);
    for k in 0..from.len() {
        let delta = to[k] - from[k];
        out.pos[k] = from[k] + delta * b;
        out.vel[k] = delta * db / h;
        out.acc[k] = delta * ddb / (h * h);
    }
}
