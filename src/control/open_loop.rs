//! Open-loop torque sources (`kind = "none"` and `kind = "torque"`), so the plants can be checked
//! before any feedback law is involved.

use super::{ControlError, ControlInput, Controller};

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
            };
            s.compute(&input, &mut tau).unwrap();
            assert_eq!(tau, want, "t = {t}");
        }
    }
}
