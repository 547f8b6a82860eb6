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
pub mod orientation_path;
pub mod quintic;
pub mod sine;

use nalgebra::{DVector, UnitQuaternion};

use crate::config::{issue, Issue, PerAxis};

pub use config::{check_reference, check_reference_dim, ReferenceConfig, ReferenceKind, Space};

pub use cartesian_line::CartesianLine;
pub use cubic::Cubic;
pub use double_s::{DoubleS, DoubleSProfile};
pub use hold::Hold;
pub use joint_map::{JointMap, JointMapError};
pub use orientation_path::{OrientationPath, OrientationSample, PoseReference, Timing};
pub use quintic::Quintic;
pub use sine::Sine;

/// Position, velocity and acceleration of a reference at one instant, and the tool orientation
/// path's sample where a Cartesian reference has one ([`PoseReference`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RefSample {
    /// Position per axis: rad or m (joint space), m (Cartesian, world frame).
    pub pos: DVector<f64>,
    /// Velocity per axis, the units of `pos` per second.
    pub vel: DVector<f64>,
    /// Acceleration per axis, the units of `pos` per second squared.
    pub acc: DVector<f64>,
    /// R_d, ω_d, α_d (world) of a reference with `reference.orientation`(`s`); `None` keeps the
    /// controller's fixed orientation target.
    pub orientation: Option<OrientationSample>,
}

impl RefSample {
    /// Copies `other` into `self` in place when the sizes match (the per-step case, no
    /// allocation: nalgebra's derived `clone_from` reallocates), else reallocates once.
    pub fn copy_from(&mut self, other: &RefSample) {
        if self.pos.len() == other.pos.len() {
            self.pos.copy_from(&other.pos);
            self.vel.copy_from(&other.vel);
            self.acc.copy_from(&other.acc);
            self.orientation = other.orientation;
        } else {
            *self = other.clone();
        }
    }

    /// A zero sample of `dim` axes without orientation.
    pub fn zeros(dim: usize) -> Self {
        RefSample {
            pos: DVector::zeros(dim),
            vel: DVector::zeros(dim),
            acc: DVector::zeros(dim),
            orientation: None,
        }
    }

    /// At rest at `pos`.
    pub fn at_rest(pos: &DVector<f64>) -> Self {
        RefSample {
            pos: pos.clone(),
            vel: DVector::zeros(pos.len()),
            acc: DVector::zeros(pos.len()),
            orientation: None,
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

/// [`from_config`], with the tool orientation path where the reference writes one
/// (`orientation`, `orientation_rpy`, `orientations`, `orientations_rpy`): the samples then
/// carry R_d(t), slerped from `start_rotation` (the controller's orientation target) on the
/// position's own timing ([`OrientationPath`]).
pub fn pose_from_config(
    config: &ReferenceConfig,
    start: &[f64],
    start_rotation: &UnitQuaternion<f64>,
) -> Result<Box<dyn Reference>, Issue> {
    let position = from_config(config, start)?;
    let Some(targets) = config.orientation_targets()? else {
        return Ok(position);
    };
    let key = config.orientation_key().unwrap_or("reference.orientation");
    let end = |targets: &[UnitQuaternion<f64>]| -> Result<UnitQuaternion<f64>, Issue> {
        targets
            .first()
            .copied()
            .ok_or_else(|| issue(key, "expected one orientation"))
    };
    let path = match config.kind {
        ReferenceKind::Hold => OrientationPath::new(vec![end(&targets)?], Timing::Step),
        ReferenceKind::CartesianLine => OrientationPath::new(
            vec![*start_rotation, end(&targets)?],
            Timing::Linear {
                duration: config.duration.unwrap_or(0.0),
            },
        ),
        ReferenceKind::DoubleS => {
            // The turn rides on the position's unit profile s(t); a motion of zero length has
            // none (its limits are on the position axes).
            let profile = double_s_profile(config, start)?.ok_or_else(|| {
                issue(
                    key,
                    "a double_s whose target is its start has no profile to time the turn by; write the turn as quintic waypoints with orientations",
                )
            })?;
            OrientationPath::new(
                vec![*start_rotation, end(&targets)?],
                Timing::Profile(profile),
            )
        }
        ReferenceKind::Cubic | ReferenceKind::Quintic => {
            let blend = if config.kind == ReferenceKind::Cubic {
                cubic::blend
            } else {
                quintic::blend
            };
            OrientationPath::new(
                targets,
                Timing::Waypoints {
                    times: config.times.clone().unwrap_or_default(),
                    blend,
                },
            )
        }
        ReferenceKind::Sine => return Err(issue(key, "not used by reference kind \"sine\"")),
    };
    Ok(Box::new(PoseReference::new(position, path)))
}

/// The unit profile of a `double_s` from `start` (`None` for a motion of zero length).
fn double_s_profile(
    config: &ReferenceConfig,
    start: &[f64],
) -> Result<Option<DoubleSProfile>, Issue> {
    let dim = start.len();
    let values = |key: &str, v: &Option<PerAxis>| -> Result<DVector<f64>, Issue> {
        v.as_ref()
            .and_then(|v| v.resolve(dim))
            .map(DVector::from_vec)
            .ok_or_else(|| issue(format!("reference.{key}"), format!("expected {dim} values")))
    };
    let target = config.target.as_ref().ok_or_else(|| {
        issue(
            "reference.target",
            "missing required key for reference kind \"double_s\"",
        )
    })?;
    let motion = DoubleS::new(
        DVector::from_column_slice(start),
        DVector::from_column_slice(target),
        &values("v_max", &config.v_max)?,
        &values("a_max", &config.a_max)?,
        &values("j_max", &config.j_max)?,
    );
    Ok(motion.profile().copied())
}

/// Index `i` of the segment [times[i], times[i+1]] containing `t`, for `times[0] <= t < last`.
pub(crate) fn segment_at(times: &[f64], t: f64) -> usize {
    // partition_point: number of times <= t; the segment starts at the last of them.
    let after = times.partition_point(|&ti| ti <= t);
    after.saturating_sub(1).min(times.len().saturating_sub(2))
}

/// Where a waypoint path is at time t: the segment i, the blend (b, b', b'') at the segment's
/// own s = (t − t_i)/h, and h (so ḃ = b'/h, b̈ = b''/h²). Before the first time: segment 0 at
/// b = 0; after the last: the last segment at b = 1; at rest in both.
pub(crate) fn blended_progress(
    times: &[f64],
    t: f64,
    blend: fn(f64) -> (f64, f64, f64),
) -> (usize, (f64, f64, f64), f64) {
    let last = times.len() - 1;
    if t <= times[0] {
        return (0, (0.0, 0.0, 0.0), 1.0);
    }
    if t >= times[last] {
        return (last - 1, (1.0, 0.0, 0.0), 1.0);
    }
    let i = segment_at(times, t);
    let h = times[i + 1] - times[i];
    (i, blend((t - times[i]) / h), h)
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
    // The holds copy the end points exactly (from + Δ·1 may differ in the last bit).
    let last = times.len() - 1;
    if t <= times[0] || t >= times[last] {
        out.pos
            .copy_from(&points[if t <= times[0] { 0 } else { last }]);
        out.vel.fill(0.0);
        out.acc.fill(0.0);
        return;
    }
    let (i, (b, db, ddb), h) = blended_progress(times, t, blend);
    let (from, to) = (&points[i], &points[i + 1]);
    for k in 0..from.len() {
        let delta = to[k] - from[k];
        out.pos[k] = from[k] + delta * b;
        out.vel[k] = delta * db / h;
        out.acc[k] = delta * ddb / (h * h);
    }
}
