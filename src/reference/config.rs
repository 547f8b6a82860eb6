//! `[reference]`: the reference kinds' parameters and the checks that do not need the robot
//! (the dimension-dependent lengths are [`check_reference_dim`]).

use std::fmt;

use serde::Deserialize;

use nalgebra::UnitQuaternion;

use crate::config::{
    all, issue, length, non_empty, per_axis_length, positive, strictly_increasing, Check, Issue,
    PerAxis,
};
use crate::task::orientation::{from_rpy, from_wxyz, OrientationError};

/// `reference.kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceKind {
    /// Stay at `target` (default the start).
    #[default]
    Hold,
    /// Cubic blends through `waypoints` at `times` (velocity zero at every waypoint).
    Cubic,
    /// Quintic blends through `waypoints` at `times` (velocity and acceleration zero at every
    /// waypoint).
    Quintic,
    /// A double-S (jerk-limited) move to `target` within `v_max`, `a_max`, `j_max`.
    DoubleS,
    /// `center + amplitude ∘ sin(omega t)` per axis.
    Sine,
    /// A straight ee line at constant `velocity` for `duration`, then a hold.
    CartesianLine,
}

impl ReferenceKind {
    /// The name as scene files write it.
    pub fn name(self) -> &'static str {
        match self {
            ReferenceKind::Hold => "hold",
            ReferenceKind::Cubic => "cubic",
            ReferenceKind::Quintic => "quintic",
            ReferenceKind::DoubleS => "double_s",
            ReferenceKind::Sine => "sine",
            ReferenceKind::CartesianLine => "cartesian_line",
        }
    }
}

impl fmt::Display for ReferenceKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// `reference.space`: joint positions, or the ee position in the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Space {
    /// Joint positions (rad or m).
    #[default]
    Joint,
    /// The ee position in the world (m).
    Cartesian,
}

/// `[reference]`; omitted = hold q0 in joint space. `space` defaults to `cartesian` for
/// `cartesian_line` and to `joint` otherwise.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceConfig {
    /// `reference.kind` (default `hold`).
    pub kind: ReferenceKind,
    /// `reference.space`: joint or Cartesian; see the type's doc for the default.
    #[serde(default)]
    pub space: Space,
    /// `hold` (default: the start) and `double_s` (required): the point to reach.
    pub target: Option<Vec<f64>>,
    /// `cubic`, `quintic`: the points, the first included, reached at `times`.
    pub waypoints: Option<Vec<Vec<f64>>>,
    /// `cubic`, `quintic`: strictly increasing, >= 0, one per waypoint.
    pub times: Option<Vec<f64>>,
    /// `sine`: center + amplitude ∘ sin(omega t).
    pub amplitude: Option<PerAxis>,
    /// `sine`: rad/s.
    pub omega: Option<PerAxis>,
    /// `sine`: default the start.
    pub center: Option<Vec<f64>>,
    /// `cartesian_line`: m/s, world axes.
    pub velocity: Option<Vec<f64>>,
    /// `cartesian_line`: how long the line runs before holding, s (> 0).
    pub duration: Option<f64>,
    /// `double_s` velocity limits (> 0), per axis.
    pub v_max: Option<PerAxis>,
    /// `double_s` acceleration limits (> 0), per axis.
    pub a_max: Option<PerAxis>,
    /// `double_s` jerk limits (> 0), per axis.
    pub j_max: Option<PerAxis>,
    /// `hold`, `double_s`, `cartesian_line` (Cartesian, pose tasks): the tool orientation at the
    /// end, unit quaternion [w, x, y, z] in the world; the path slerps to it from the
    /// controller's orientation target on the position's timing.
    pub orientation: Option<[f64; 4]>,
    /// The same as roll-pitch-yaw, rad.
    pub orientation_rpy: Option<[f64; 3]>,
    /// `cubic`, `quintic` (Cartesian, pose tasks): one tool orientation per waypoint,
    /// [w, x, y, z] each, the first included.
    pub orientations: Option<Vec<[f64; 4]>>,
    /// The same as roll-pitch-yaw, rad.
    pub orientations_rpy: Option<Vec<[f64; 3]>>,
}

impl ReferenceConfig {
    /// True if the reference carries a tool orientation path.
    pub fn has_orientation(&self) -> bool {
        self.orientation_key().is_some()
    }

    /// The orientation key the reference writes (`reference.orientation`, ...), for messages.
    pub fn orientation_key(&self) -> Option<&'static str> {
        [
            ("reference.orientation", self.orientation.is_some()),
            ("reference.orientation_rpy", self.orientation_rpy.is_some()),
            ("reference.orientations", self.orientations.is_some()),
            (
                "reference.orientations_rpy",
                self.orientations_rpy.is_some(),
            ),
        ]
        .into_iter()
        .find_map(|(key, present)| present.then_some(key))
    }

    /// The written orientations, in order (one for the single-target kinds, one per waypoint for
    /// `cubic`/`quintic`); `None` without any. Errors name the key and the entry.
    pub fn orientation_targets(&self) -> Result<Option<Vec<UnitQuaternion<f64>>>, Issue> {
        let one = |key: &str, r: Result<UnitQuaternion<f64>, OrientationError>| {
            r.map_err(|e| issue(key, e.to_string()))
        };
        if let Some(q) = self.orientation {
            return Ok(Some(vec![one("reference.orientation", from_wxyz(q))?]));
        }
        if let Some(rpy) = self.orientation_rpy {
            return Ok(Some(vec![one("reference.orientation_rpy", from_rpy(rpy))?]));
        }
        if let Some(list) = &self.orientations {
            let parsed = list
                .iter()
                .enumerate()
                .map(|(i, &q)| one(&format!("reference.orientations.{i}"), from_wxyz(q)));
            return parsed.collect::<Result<Vec<_>, _>>().map(Some);
        }
        if let Some(list) = &self.orientations_rpy {
            let parsed = list
                .iter()
                .enumerate()
                .map(|(i, &rpy)| one(&format!("reference.orientations_rpy.{i}"), from_rpy(rpy)));
            return parsed.collect::<Result<Vec<_>, _>>().map(Some);
        }
        Ok(None)
    }
}

/// `kind, space, key, ..` for messages.
fn key_list(uses: &[(&str, bool)]) -> String {
    let mut keys = vec!["kind", "space"];
    keys.extend(uses.iter().map(|(k, _)| *k));
    keys.join(", ")
}

/// Which optional reference keys a kind uses; `true` = required.
fn reference_keys(kind: ReferenceKind) -> &'static [(&'static str, bool)] {
    match kind {
        ReferenceKind::Hold => &[
            ("target", false),
            ("orientation", false),
            ("orientation_rpy", false),
        ],
        ReferenceKind::Cubic | ReferenceKind::Quintic => &[
            ("waypoints", true),
            ("times", true),
            ("orientations", false),
            ("orientations_rpy", false),
        ],
        ReferenceKind::DoubleS => &[
            ("target", true),
            ("v_max", true),
            ("a_max", true),
            ("j_max", true),
            ("orientation", false),
            ("orientation_rpy", false),
        ],
        ReferenceKind::Sine => &[("amplitude", true), ("omega", true), ("center", false)],
        ReferenceKind::CartesianLine => &[
            ("velocity", true),
            ("duration", true),
            ("orientation", false),
            ("orientation_rpy", false),
        ],
    }
}

/// Structure of a reference that does not depend on its dimension: the keys its kind needs (and
/// no others), counts, time order, signs. Run by scene loading and
/// by [`crate::reference::from_config`].
pub fn check_reference(r: &ReferenceConfig) -> Check {
    let present = [
        ("target", r.target.is_some()),
        ("waypoints", r.waypoints.is_some()),
        ("times", r.times.is_some()),
        ("amplitude", r.amplitude.is_some()),
        ("omega", r.omega.is_some()),
        ("center", r.center.is_some()),
        ("velocity", r.velocity.is_some()),
        ("duration", r.duration.is_some()),
        ("v_max", r.v_max.is_some()),
        ("a_max", r.a_max.is_some()),
        ("j_max", r.j_max.is_some()),
        ("orientation", r.orientation.is_some()),
        ("orientation_rpy", r.orientation_rpy.is_some()),
        ("orientations", r.orientations.is_some()),
        ("orientations_rpy", r.orientations_rpy.is_some()),
    ];
    let uses = reference_keys(r.kind);
    for (key, is_present) in present {
        let used = uses.iter().find(|(k, _)| *k == key);
        match used {
            None if is_present => {
                return Err(issue(
                    format!("reference.{key}"),
                    format!(
                        "not used by reference kind \"{}\" (its keys: {})",
                        r.kind,
                        key_list(uses)
                    ),
                ))
            }
            Some((_, true)) if !is_present => {
                return Err(issue(
                    format!("reference.{key}"),
                    format!("missing required key for reference kind \"{}\"", r.kind),
                ))
            }
            _ => {}
        }
    }
    if r.kind == ReferenceKind::CartesianLine && r.space != Space::Cartesian {
        return Err(issue(
            "reference.space",
            "expected \"cartesian\": a cartesian_line is an ee path",
        ));
    }
    for (key, list) in [
        ("reference.target", &r.target),
        ("reference.center", &r.center),
        ("reference.velocity", &r.velocity),
    ] {
        if let Some(list) = list {
            non_empty(key, list.len())?;
        }
    }
    for (key, values) in [
        ("reference.amplitude", &r.amplitude),
        ("reference.omega", &r.omega),
    ] {
        if let Some(values) = values {
            non_empty(key, values.values().len())?;
        }
    }
    if let (Some(points), Some(times)) = (&r.waypoints, &r.times) {
        if points.len() < 2 {
            return Err(issue(
                "reference.waypoints",
                format!("expected at least 2 waypoints, got {}", points.len()),
            ));
        }
        if times.len() != points.len() {
            return Err(issue(
                "reference.times",
                format!(
                    "expected {} times (one per waypoint), got {}",
                    points.len(),
                    times.len()
                ),
            ));
        }
        let width = points[0].len();
        non_empty("reference.waypoints.0", width)?;
        for (i, p) in points.iter().enumerate() {
            if p.len() != width {
                return Err(issue(
                    format!("reference.waypoints.{i}"),
                    format!(
                        "expected {width} values like reference.waypoints.0, got {}",
                        p.len()
                    ),
                ));
            }
        }
        strictly_increasing("reference.times", times.iter().copied(), "times")?;
    }
    if let Some(duration) = r.duration {
        positive("reference.duration", duration)?;
    }
    check_orientation_keys(r)?;
    for (key, values) in [
        ("reference.v_max", &r.v_max),
        ("reference.a_max", &r.a_max),
        ("reference.j_max", &r.j_max),
    ] {
        if let Some(values) = values {
            non_empty(key, values.values().len())?;
            all(key, values.values(), positive)?;
        }
    }
    Ok(())
}

/// The orientation keys: one form of each, on a Cartesian reference, valid rotations, and one
/// per waypoint.
fn check_orientation_keys(r: &ReferenceConfig) -> Check {
    if r.orientation.is_some() && r.orientation_rpy.is_some() {
        return Err(issue(
            "reference.orientation_rpy",
            "give either orientation ([w, x, y, z]) or orientation_rpy, not both",
        ));
    }
    if r.orientations.is_some() && r.orientations_rpy.is_some() {
        return Err(issue(
            "reference.orientations_rpy",
            "give either orientations ([w, x, y, z] each) or orientations_rpy, not both",
        ));
    }
    if let (Some(key), false) = (r.orientation_key(), r.space == Space::Cartesian) {
        return Err(issue(
            key,
            "expected reference.space = \"cartesian\": a tool orientation path goes with an ee path",
        ));
    }
    let targets = r.orientation_targets()?;
    if let (Some(targets), Some(points)) = (&targets, &r.waypoints) {
        if targets.len() != points.len() {
            let key = if r.orientations.is_some() {
                "reference.orientations"
            } else {
                "reference.orientations_rpy"
            };
            return Err(issue(
                key,
                format!(
                    "expected {} orientations (one per waypoint), got {}",
                    points.len(),
                    targets.len()
                ),
            ));
        }
    }
    Ok(())
}

/// The dimension-dependent lengths of the reference, for a reference of dimension `dim`.
pub fn check_reference_dim(r: &ReferenceConfig, dim: usize, what: &str) -> Check {
    for (key, list) in [
        ("reference.target", &r.target),
        ("reference.center", &r.center),
        ("reference.velocity", &r.velocity),
    ] {
        if let Some(list) = list {
            length(key, list.len(), dim, what)?;
        }
    }
    if let Some(points) = &r.waypoints {
        for (i, p) in points.iter().enumerate() {
            length(&format!("reference.waypoints.{i}"), p.len(), dim, what)?;
        }
    }
    for (key, values) in [
        ("reference.amplitude", &r.amplitude),
        ("reference.omega", &r.omega),
        ("reference.v_max", &r.v_max),
        ("reference.a_max", &r.a_max),
        ("reference.j_max", &r.j_max),
    ] {
        per_axis_length(key, values, dim, what)?;
    }
    Ok(())
}
