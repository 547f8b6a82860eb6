//! Open-loop torque sources (`kind = "none"` and `kind = "torque"`), so the plants can be checked
//! before any feedback law is involved.

use super::{ControlError, ControlInput, Controller};
use crate::config::{issue, length, non_empty, strictly_increasing, Check, LawConfig};
use serde::Deserialize;

/// `[controller.torque]`: a constant torque or a piecewise-constant schedule (exactly one).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueConfig {
    /// Constant joint torques, one per joint.
    pub tau: Option<Vec<f64>>,
    /// Rows `[t, τ0, τ1, ..]`, t strictly increasing; row i holds from its t on.
    pub schedule: Option<Vec<Vec<f64>>>,
}

impl LawConfig for TorqueConfig {
    /// Structure that does not depend on the robot; `at` is the table's key path.
    fn check(&self, at: &str) -> Check {
        let key = |k: &str| format!("{at}.{k}");
        match (&self.tau, &self.schedule) {
            (Some(_), Some(_)) => {
                return Err(issue(
                    key("schedule"),
                    "give either tau (constant) or schedule (piecewise constant), not both",
                ))
            }
            (None, None) => {
                return Err(issue(
                    key("tau"),
                    "kind \"torque\" needs tau = [..] or schedule = [[t, τ0, ..], ..]",
                ))
            }
            _ => {}
        }
        if let Some(tau) = &self.tau {
            non_empty(&key("tau"), tau.len())?;
        }
        if let Some(rows) = &self.schedule {
            let at = key("schedule");
            non_empty(&at, rows.len())?;
            let width = rows[0].len();
            for (i, row) in rows.iter().enumerate() {
                let here = format!("{at}.{i}");
                if row.len() < 2 {
                    return Err(issue(
                        here,
                        format!("expected [t, τ0, τ1, ..], got {} values", row.len()),
                    ));
                }
                if row.len() != width {
                    return Err(issue(
                        here,
                        format!("expected {width} values like {at}.0, got {}", row.len()),
                    ));
                }
            }
            strictly_increasing(&at, rows.iter().map(|row| row[0]), "schedule times")
                .map_err(|e| issue(format!("{}.0", e.key), e.message))?;
        }
        Ok(())
    }

    /// One torque per joint; schedule rows of t and one torque per joint.
    fn check_dof(&self, at: &str, dof: usize) -> Check {
        if let Some(tau) = &self.tau {
            length(&format!("{at}.tau"), tau.len(), dof, "one per joint")?;
        }
        for (i, row) in self.schedule.iter().flatten().enumerate() {
            length(
                &format!("{at}.schedule.{i}"),
                row.len(),
                dof + 1,
                "t and one torque per joint",
            )?;
        }
        Ok(())
    }
}

impl TorqueConfig {
    /// The law: a constant torque or the schedule (`check` guarantees exactly one is given).
    pub fn build(&self) -> Box<dyn Controller> {
        match (&self.tau, &self.schedule) {
            (_, Some(rows)) => Box::new(TorqueSchedule { rows: rows.clone() }),
            (tau, None) => Box::new(ConstantTorque {
                tau: tau.clone().unwrap_or_default(),
            }),
        }
    }
}

/// τ = 0.
#[derive(Debug, Clone)]
pub struct ZeroTorque;

impl Controller for ZeroTorque {
    fn name(&self) -> &'static str {
        "none"
    }
    fn compute(&mut self, _input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        tau.fill(0.0);
        Ok(())
    }
}

/// τ = constant.
#[derive(Debug, Clone)]
pub struct ConstantTorque {
    /// The torque per joint, N m or N.
    pub tau: Vec<f64>,
}

impl Controller for ConstantTorque {
    fn name(&self) -> &'static str {
        "torque"
    }
    fn compute(&mut self, _input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        tau.copy_from_slice(&self.tau);
        Ok(())
    }
}

/// Piecewise-constant torque: row k = [t_k, τ...] holds from t_k until the next row's time;
/// before the first row the torque is zero.
#[derive(Debug, Clone)]
pub struct TorqueSchedule {
    /// The rows [t_k (s), τ_1 … τ_n (N m or N)], times increasing.
    pub rows: Vec<Vec<f64>>,
}

impl Controller for TorqueSchedule {
    fn name(&self) -> &'static str {
        "torque"
    }
    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        // A small tolerance so that a row at t_k applies at the control instant k·dt despite
        // round-off in the accumulated time.
        let eps = 1e-9 * input.dt;
        match self.rows.iter().rev().find(|r| r[0] <= input.t + eps) {
            Some(row) => tau.copy_from_slice(&row[1..]),
            None => tau.fill(0.0),
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::Sensors;
    use crate::reference::RefSample;
    use nalgebra::Vector3;

    #[test]
    fn schedule_switches_at_row_times() {
        let mut s = TorqueSchedule {
            rows: vec![vec![0.5, 1.0, 2.0], vec![1.0, 3.0, 4.0]],
        };
        let sensors = Sensors {
            t: 0.0,
            q: &[0.0; 2],
            qd: &[0.0; 2],
            force: Vector3::zeros(),
        };
        let r = RefSample::zeros(2);
        let mut tau = [9.0; 2];
        for (t, want) in [
            (0.0, [0.0, 0.0]),
            (0.5, [1.0, 2.0]),
            (0.99, [1.0, 2.0]),
            (2.0, [3.0, 4.0]),
        ] {
            let input = ControlInput {
                t,
                dt: 0.01,
                sensors: &sensors,
                reference: &r,
                model: None,
            };
            s.compute(&input, &mut tau).unwrap();
            assert_eq!(tau, want, "t = {t}");
        }
    }
}
