//! The keys every operational-space and interaction law shares about its task: which rows
//! (`task`), the orientation to hold (`orientation` or `orientation_rpy`), the joint posture run
//! in the null space of a redundant task (`[controller.nullspace]`) and the singularity policy
//! (`[controller.singularity]`). docs/interaction_control.md gives the equations.

use crate::config::{all, issue, non_negative, positive, Check};
use serde::de::{self, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer};
use std::fmt;

/// `controller.task`: `"position"` (the ee position along the axes it can move in, the
/// default), `"pose"` (position and orientation, six rows) or a list of twist rows (0-2 linear
/// x, y, z; 3-5 angular about x, y, z; world axes), e.g. `[0, 1, 2, 5]`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum TaskChoice {
    /// The ee position along the axes it can move in.
    #[default]
    Position,
    /// Position and orientation, six rows.
    Pose,
    /// The listed rows of the ee twist, increasing, in 0..=5.
    Rows(Vec<usize>),
}

impl TaskChoice {
    /// True if the task has an angular row.
    pub fn has_orientation(&self) -> bool {
        match self {
            TaskChoice::Position => false,
            TaskChoice::Pose => true,
            TaskChoice::Rows(r) => r.iter().any(|&r| r >= 3),
        }
    }

    /// Fails unless a row list is non-empty, increasing and within 0..=5; `at` is the key path.
    pub fn check(&self, at: &str) -> Check {
        if let TaskChoice::Rows(rows) = self {
            if rows.is_empty()
                || rows.windows(2).any(|w| w[0] >= w[1])
                || rows.iter().any(|&r| r > 5)
            {
                return Err(issue(
                    at,
                    format!("expected \"position\", \"pose\" or increasing twist rows in 0..=5 (0-2 linear, 3-5 angular), got {rows:?}"),
                ));
            }
        }
        Ok(())
    }
}

impl<'de> Deserialize<'de> for TaskChoice {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct TaskVisitor;
        impl<'de> Visitor<'de> for TaskVisitor {
            type Value = TaskChoice;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("\"position\", \"pose\" or an array of twist rows (0-5)")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<TaskChoice, E> {
                match v {
                    "position" => Ok(TaskChoice::Position),
                    "pose" => Ok(TaskChoice::Pose),
                    other => Err(E::invalid_value(de::Unexpected::Str(other), &self)),
                }
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<TaskChoice, A::Error> {
                let mut rows = Vec::new();
                while let Some(r) = seq.next_element::<usize>()? {
                    rows.push(r);
                }
                Ok(TaskChoice::Rows(rows))
            }
        }
        deserializer.deserialize_any(TaskVisitor)
    }
}

/// `[controller.nullspace]`: τ₀ = K_p (q_posture − q) − K_d q̇, applied through the null-space
/// projector N of a redundant task (no effect on the task acceleration).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NullSpaceConfig {
    /// N m/rad (or N/m), one per joint or one for all.
    pub kp: crate::config::PerAxis,
    /// N m s/rad, one per joint or one for all.
    pub kd: crate::config::PerAxis,
    /// The posture, one per joint; `robot.q0` when omitted.
    pub q_posture: Option<Vec<f64>>,
    /// Seconds over which the posture target moves from `robot.q0` to `q_posture` (a quintic, so
    /// the posture starts and ends at rest); 0 or omitted: a step.
    #[serde(default)]
    pub move_time: f64,
}

impl NullSpaceConfig {
    /// Fails on a negative gain, a non-finite posture value or a negative `move_time`.
    pub fn check(&self, at: &str) -> Check {
        all(&format!("{at}.kp"), self.kp.values(), non_negative)?;
        all(&format!("{at}.kd"), self.kd.values(), non_negative)?;
        if let Some(q) = &self.q_posture {
            if q.iter().any(|v| !v.is_finite()) {
                return Err(issue(
                    format!("{at}.q_posture"),
                    "expected finite joint values",
                ));
            }
        }
        non_negative(&format!("{at}.move_time"), self.move_time)
    }
}

/// What a law does when σ_min(J) falls below the threshold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SingularityPolicy {
    /// Stop the run with the singular-Jacobian error (the default).
    #[default]
    Stop,
    /// Keep acting with damped least squares: Λ = (J M⁻¹ Jᵀ + δ I)⁻¹, δ growing from 0 at the
    /// threshold (docs/interaction_control.md).
    Damp,
}

/// `[controller.singularity]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SingularityConfig {
    /// σ_min(J) threshold, m/rad (default `task::SIGMA_MIN_LAWS` = 0.05).
    #[serde(default = "default_sigma")]
    pub sigma_min: f64,
    /// What the law does below the threshold (default `stop`).
    #[serde(default)]
    pub policy: SingularityPolicy,
}

fn default_sigma() -> f64 {
    crate::task::SIGMA_MIN_LAWS
}

impl Default for SingularityConfig {
    fn default() -> Self {
        Self {
            sigma_min: default_sigma(),
            policy: SingularityPolicy::Stop,
        }
    }
}

impl SingularityConfig {
    /// Fails unless `sigma_min > 0`.
    pub fn check(&self, at: &str) -> Check {
        positive(&format!("{at}.sigma_min"), self.sigma_min)
    }
}
