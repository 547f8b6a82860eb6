//! `[reference]`: the reference kinds' parameters and the checks that do not need the robot
//! (the dimension-dependent lengths are [`check_reference_dim`]).

use std::fmt;

use serde::Deserialize;

use crate::config::{
    all, issue, length, non_empty, per_axis_length, positive, strictly_increasing, Check, PerAxis,
};

/// `reference.kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceKind {
    #[default]
    Hold,
    Cubic,
    Quintic,
    DoubleS,
    Sine,
    CartesianLine,
}

impl ReferenceKind {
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
    #[default]
    Joint,
    Cartesian,
}

/// `[reference]`; omitted = hold q0 in joint space. `space` defaults to `cartesian` for
/// `cartesian_line` and to `joint` otherwise.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceConfig {
    pub kind: ReferenceKind,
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
    /// `double_s` limits (> 0), per axis.
    pub v_max: Option<PerAxis>,
    pub a_max: Option<PerAxis>,
    pub j_max: Option<PerAxis>,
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
        ReferenceKind::Hold => &[("target", false)],
        ReferenceKind::Cubic | ReferenceKind::Quintic => &[("waypoints", true), ("times", true)],
        ReferenceKind::DoubleS => &[
            ("target", true),
            ("v_max", true),
            ("a_max", true),
            ("j_max", true),
        ],
        ReferenceKind::Sine => &[("amplitude", true), ("omega", true), ("center", false)],
        ReferenceKind::CartesianLine => &[("velocity", true), ("duration", true)],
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
