//! The actuator stage of a run, between the law and the plant (`[robot.actuators]`): the torque
//! saturates at the effort limits, each control instant that saturates a joint is counted, and a
//! joint faster than its URDF velocity limit stops the run when the scene asks for that reflex.
//! The laws stay ideal: they compute the torque they want, and this stage applies what the drive
//! can.

use crate::assemble::effort_limits;
use crate::multibody::{JointKind, Model};
use crate::scene::{ActuatorsConfig, VelocityLimit};

/// The trace columns of the commanded torque (`tau_cmd0..`), beside `tau0..` (the applied one),
/// present when the effort limits are on.
pub const TAU_CMD_PREFIX: &str = "tau_cmd";

/// The stage's state for one run; buffers made once.
pub(super) struct Actuators {
    /// Effort limit per joint (infinite where there is none), when the limits are on.
    limits: Option<Vec<f64>>,
    /// The torque the law (or the caller) commanded at the latest control instant.
    pub commanded: Vec<f64>,
    /// Per joint, the control instants at which the command exceeded the limit.
    saturated: Vec<u64>,
    /// URDF velocity limits, when the run stops on exceeding them.
    velocity_stop: Option<Vec<f64>>,
    /// Joint names and their velocity units, for the stop message.
    names: Vec<String>,
    units: Vec<&'static str>,
}

impl Actuators {
    /// The stage `config` describes for `model`'s joints (per-joint lengths were checked when
    /// the scene was loaded).
    pub fn new(config: &ActuatorsConfig, model: &Model) -> Self {
        let n = model.dof();
        let limits = effort_limits(&config.effort_limit, model);
        let velocity_stop = match config.velocity_limit {
            VelocityLimit::None => None,
            VelocityLimit::Stop => Some(model.joints.iter().map(|j| j.velocity).collect()),
        };
        Self {
            limits,
            commanded: vec![0.0; n],
            saturated: vec![0; n],
            velocity_stop,
            names: model.joint_names(),
            units: model
                .joints
                .iter()
                .map(|j| match j.kind {
                    JointKind::Revolute => "rad/s",
                    JointKind::Prismatic => "m/s",
                })
                .collect(),
        }
    }

    /// True when the torque saturates (the trace then has the `tau_cmd*` columns).
    pub fn limits_on(&self) -> bool {
        self.limits.is_some()
    }

    /// At a control instant: keeps the commanded `tau`, saturates it in place at the limits and
    /// counts the joints it clipped.
    pub fn saturate(&mut self, tau: &mut [f64]) {
        self.commanded.copy_from_slice(tau);
        let Some(limits) = &self.limits else {
            return;
        };
        for ((t, limit), count) in tau.iter_mut().zip(limits).zip(&mut self.saturated) {
            if t.abs() > *limit {
                *t = t.clamp(-limit, *limit);
                *count += 1;
            }
        }
    }

    /// Why the run must stop at this velocity, if a joint exceeds its URDF limit under
    /// `velocity_limit = "stop"`.
    pub fn velocity_trouble(&self, qd: &[f64]) -> Option<String> {
        let limits = self.velocity_stop.as_ref()?;
        let i = qd.iter().zip(limits).position(|(v, l)| v.abs() > *l)?;
        Some(format!(
            "joint '{}' moved at {:.6} {unit}, beyond its URDF velocity limit {} {unit} (robot.actuators.velocity_limit = \"stop\")",
            self.names[i], qd[i], limits[i], unit = self.units[i]
        ))
    }

    /// The summary's `extra.actuators` when the limits are on: the limits (null where a joint
    /// has none) and `saturated_instants`, the number of control instants at which each joint's
    /// command exceeded its limit.
    pub fn summary(&self) -> Option<serde_json::Value> {
        let limits = self.limits.as_ref()?;
        Some(serde_json::json!({
            "effort_limit": limits,
            "saturated_instants": self.saturated,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::EffortLimit;

    fn planar2() -> Model {
        crate::testing::model("planar2")
    }

    #[test]
    fn saturates_at_the_limit_and_counts() {
        let config = ActuatorsConfig {
            effort_limit: EffortLimit::PerJoint(vec![2.0, 5.0]),
            ..ActuatorsConfig::default()
        };
        let mut stage = Actuators::new(&config, &planar2());
        let mut tau = [-3.0, 4.0];
        stage.saturate(&mut tau);
        assert_eq!(tau, [-2.0, 4.0]);
        assert_eq!(stage.commanded, [-3.0, 4.0]);
        let mut tau = [1.0, 7.5];
        stage.saturate(&mut tau);
        assert_eq!(tau, [1.0, 5.0]);
        assert_eq!(stage.saturated, [1, 1]);
        assert_eq!(
            stage.summary().unwrap()["saturated_instants"],
            serde_json::json!([1, 1])
        );
    }

    #[test]
    fn without_limits_the_torque_passes_and_nothing_is_reported() {
        let mut stage = Actuators::new(&ActuatorsConfig::default(), &planar2());
        let mut tau = [1e6, -1e6];
        stage.saturate(&mut tau);
        assert_eq!(tau, [1e6, -1e6]);
        assert!(stage.summary().is_none() && !stage.limits_on());
        assert!(stage.velocity_trouble(&[1e3, 0.0]).is_none());
    }

    #[test]
    fn the_velocity_reflex_names_the_joint() {
        let config = ActuatorsConfig {
            velocity_limit: VelocityLimit::Stop,
            ..ActuatorsConfig::default()
        };
        let stage = Actuators::new(&config, &planar2());
        // planar2's URDF limit is 100 rad/s.
        assert!(stage.velocity_trouble(&[99.0, -99.0]).is_none());
        let why = stage.velocity_trouble(&[0.0, -100.5]).unwrap();
        assert!(why.contains("joint2") && why.contains("100 rad/s"), "{why}");
    }
}
