//! Joint-space motion control with an internal model (seed 000, seed 001 assignments 6–7):
//! `pd`, `pid`, `inertia_pd` and `computed_torque`. e = q_ref − q throughout.
//!
//! - `pd`: τ = K_p e + K_d ė + g̃, with g̃ = 0, g̃(q) or g̃(q_ref) (`gravity = none | model |
//!   desired`, default `model`). Without g̃ a constant load g_i sags joint i by g_i / K_p,i.
//! - `pid`: `pd` + K_i ∫e, the integral term clamped to ±`anti_windup` per joint.
//! - `inertia_pd` (seed 000's "PD"): τ = B̃(q)(q̈_ref + K_d ė + K_p e): inertia-weighted, but no
//!   Coriolis, gravity or friction terms, so gravity pulls it to B̃(q) K_p e = g(q).
//! - `computed_torque`: τ = B̃(q)(q̈_ref + K_d ė + K_p e) + C̃(q, q̇) q̇ + g̃(q) + F̃ q̇. With an exact
//!   model the error obeys ë + K_d ė + K_p e = 0; with a wrong one it settles where
//!   B̃(q) K_p e = g(q) − g̃(q).

use super::design::SecondOrderDesign;
use super::{ControlError, ControlInput, Controller};
use crate::config::{gains, per_axis_length, Check, LawConfig, PerAxis};
use crate::dynamics::Dynamics;
use crate::reference::RefSample;
use serde::Deserialize;

/// `controller.gravity` of the `pd` family: no gravity term, g̃(q), or g̃(q_ref).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GravityMode {
    /// No gravity compensation.
    None,
    /// g̃(q), the internal model's gravity at the measured configuration.
    Model,
    /// g̃(q_ref), the internal model's gravity at the reference configuration.
    Desired,
}

/// `[controller.pid]`; the law also takes `kp`, `kd`, `gravity` from `[controller]`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidConfig {
    /// K_i, per joint (required when `pid` runs).
    pub ki: Option<PerAxis>,
    /// Limit on |K_i ∫e| per joint, >= 0; `None` = no limit.
    pub anti_windup: Option<PerAxis>,
}

impl LawConfig for PidConfig {
    /// Signs; `at` is the table's key path.
    fn check(&self, at: &str) -> Check {
        gains(&format!("{at}.ki"), &self.ki)?;
        gains(&format!("{at}.anti_windup"), &self.anti_windup)
    }

    fn check_dof(&self, at: &str, dof: usize) -> Check {
        per_axis_length(&format!("{at}.ki"), &self.ki, dof, "one per joint")?;
        per_axis_length(
            &format!("{at}.anti_windup"),
            &self.anti_windup,
            dof,
            "one per joint",
        )
    }
}
use nalgebra::{DMatrix, DVector};
use serde_json::{json, Map, Value};

/// Checks that a joint-space reference fits `n` joints.
pub(crate) fn check_reference(r: &RefSample, n: usize, law: &str) -> Result<(), ControlError> {
    if r.pos.len() == n && r.vel.len() == n && r.acc.len() == n {
        Ok(())
    } else {
        Err(ControlError::ReferenceSize {
            law: law.to_string(),
            got: r.pos.len(),
            joints: n,
        })
    }
}

/// Checks the sensors fit `n` joints.
pub(crate) fn check_sensors(input: &ControlInput, n: usize, law: &str) -> Result<(), ControlError> {
    if input.sensors.q.len() == n && input.sensors.qd.len() == n {
        Ok(())
    } else {
        Err(ControlError::SensorSize {
            law: law.to_string(),
            got: input.sensors.q.len(),
            joints: n,
        })
    }
}

/// u = q̈_ref + K_d ė + K_p e, the commanded acceleration of the inertia-weighted laws.
pub(super) fn commanded_acceleration(
    input: &ControlInput,
    kp: &[f64],
    kd: &[f64],
    u: &mut DVector<f64>,
) {
    let r = input.reference;
    let s = input.sensors;
    for i in 0..u.len() {
        let e = r.pos[i] - s.q[i];
        let ed = r.vel[i] - s.qd[i];
        u[i] = r.acc[i] + kd[i] * ed + kp[i] * e;
    }
}

/// Proportional-derivative control with an optional gravity term.
pub struct Pd {
    kp: Vec<f64>,
    kd: Vec<f64>,
    gravity: GravityMode,
    model: Box<dyn Dynamics>,
    g: DVector<f64>,
    /// ½ Σ K_p e² at the latest compute, J.
    spring: f64,
    pub(crate) info: Map<String, Value>,
}

impl Pd {
    /// `model` supplies g̃ (unused with `GravityMode::None`).
    pub fn new(kp: Vec<f64>, kd: Vec<f64>, gravity: GravityMode, model: Box<dyn Dynamics>) -> Self {
        let n = kp.len();
        Self {
            kp,
            kd,
            gravity,
            model,
            g: DVector::zeros(n),
            spring: 0.0,
            info: Map::new(),
        }
    }

    fn torque(
        &mut self,
        input: &ControlInput,
        law: &str,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        let n = self.kp.len();
        check_reference(input.reference, n, law)?;
        check_sensors(input, n, law)?;
        if tau.len() != n {
            return Err(ControlError::TorqueSize {
                law: law.to_string(),
                got: tau.len(),
                joints: n,
            });
        }
        let r = input.reference;
        let s = input.sensors;
        match self.gravity {
            GravityMode::None => self.g.fill(0.0),
            GravityMode::Model => self.model.gravity(s.q, &mut self.g),
            GravityMode::Desired => self.model.gravity(r.pos.as_slice(), &mut self.g),
        }
        self.spring = 0.0;
        for (i, t) in tau.iter_mut().enumerate() {
            let e = r.pos[i] - s.q[i];
            let ed = r.vel[i] - s.qd[i];
            *t = self.kp[i] * e + self.kd[i] * ed + self.g[i];
            self.spring += 0.5 * self.kp[i] * e * e;
        }
        Ok(())
    }

    /// The port of [`Controller::port_gravity`]: the g̃ of the latest torque.
    fn port_gravity_into(&self, gravity: &mut DVector<f64>) -> bool {
        gravity.copy_from(&self.g);
        true
    }
}

impl Controller for Pd {
    fn name(&self) -> &'static str {
        "pd"
    }
    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        self.torque(input, "pd", tau)
    }
    fn port_gravity(&mut self, _q: &[f64], gravity: &mut DVector<f64>) -> bool {
        self.port_gravity_into(gravity)
    }
    /// The joint spring ½ Σ K_p (q_ref − q)².
    fn stored_energy(&mut self, _q: &[f64]) -> Option<f64> {
        Some(self.spring)
    }
    fn info(&self) -> Map<String, Value> {
        self.info.clone()
    }
}

/// `pd` plus an integral term with a clamp (anti-windup).
pub struct Pid {
    pd: Pd,
    ki: Vec<f64>,
    /// |K_i ∫e| ≤ limit per joint (∞ = no limit).
    limit: Vec<f64>,
    integral: Vec<f64>,
}

impl Pid {
    /// `pd` plus K_i (N m/(rad s) per joint) and the clamp on |K_i ∫e| per joint (N m; ∞ for none).
    pub fn new(pd: Pd, ki: Vec<f64>, limit: Vec<f64>) -> Self {
        let n = ki.len();
        Self {
            pd,
            ki,
            limit,
            integral: vec![0.0; n],
        }
    }

    /// ∫e per joint so far.
    pub fn integral(&self) -> &[f64] {
        &self.integral
    }
}

impl Controller for Pid {
    fn name(&self) -> &'static str {
        "pid"
    }
    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        self.pd.torque(input, "pid", tau)?;
        let r = input.reference;
        let s = input.sensors;
        for (i, t) in tau.iter_mut().enumerate() {
            // Rectangle rule at the control rate, then clamp the state itself so that the
            // integral cannot wind up beyond what the clamp lets through.
            self.integral[i] += (r.pos[i] - s.q[i]) * input.dt;
            if self.ki[i] > 0.0 && self.limit[i].is_finite() {
                let bound = self.limit[i] / self.ki[i];
                self.integral[i] = self.integral[i].clamp(-bound, bound);
            }
            *t += self.ki[i] * self.integral[i];
        }
        Ok(())
    }
    fn port_gravity(&mut self, _q: &[f64], gravity: &mut DVector<f64>) -> bool {
        self.pd.port_gravity_into(gravity)
    }
    /// The joint spring ½ Σ K_p (q_ref − q)²; the integral term stores nothing at t = 0 (its
    /// state starts at 0) and is part of the port's torque after it.
    fn stored_energy(&mut self, _q: &[f64]) -> Option<f64> {
        Some(self.pd.spring)
    }
    fn signal_names(&self) -> Vec<String> {
        (0..self.integral.len())
            .map(|i| format!("integral_e{i}"))
            .collect()
    }
    fn signals(&self, out: &mut [f64]) {
        out.copy_from_slice(&self.integral);
    }
    fn state_len(&self) -> usize {
        self.integral.len()
    }
    fn state_names(&self) -> Vec<String> {
        self.signal_names()
    }
    fn state(&self, out: &mut [f64]) {
        out.copy_from_slice(&self.integral);
    }
    fn set_state(&mut self, s: &[f64]) {
        self.integral.copy_from_slice(s);
    }
    fn info(&self) -> Map<String, Value> {
        let mut info = self.pd.info.clone();
        info.insert("ki".into(), json!(self.ki));
        info.insert(
            "anti_windup".into(),
            json!(self
                .limit
                .iter()
                .map(|l| l.is_finite().then_some(*l))
                .collect::<Vec<_>>()),
        );
        info
    }
}

/// τ = B̃(q)(q̈_ref + K_d ė + K_p e).
pub struct InertiaPd {
    kp: Vec<f64>,
    kd: Vec<f64>,
    model: Box<dyn Dynamics>,
    m: DMatrix<f64>,
    u: DVector<f64>,
    pub(crate) info: Map<String, Value>,
}

impl InertiaPd {
    /// The law with K_p (1/s²) and K_d (1/s) per joint and the internal model B̃.
    pub fn new(kp: Vec<f64>, kd: Vec<f64>, model: Box<dyn Dynamics>) -> Self {
        let n = kp.len();
        Self {
            kp,
            kd,
            model,
            m: DMatrix::zeros(n, n),
            u: DVector::zeros(n),
            info: Map::new(),
        }
    }
}

impl Controller for InertiaPd {
    fn name(&self) -> &'static str {
        "inertia_pd"
    }
    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        let n = self.kp.len();
        check_reference(input.reference, n, "inertia_pd")?;
        check_sensors(input, n, "inertia_pd")?;
        commanded_acceleration(input, &self.kp, &self.kd, &mut self.u);
        self.model.mass_matrix(input.sensors.q, &mut self.m);
        // τ = B̃ u written straight into the output (no temporary vector per step).
        nalgebra::DVectorViewMut::from_slice(tau, n).gemv(1.0, &self.m, &self.u, 0.0);
        Ok(())
    }
    fn info(&self) -> Map<String, Value> {
        self.info.clone()
    }
}

/// Inverse-dynamics control: τ = B̃ u + C̃ q̇ + g̃ + F̃ q̇ with u = q̈_ref + K_d ė + K_p e.
pub struct ComputedTorque {
    kp: Vec<f64>,
    kd: Vec<f64>,
    model: Box<dyn Dynamics>,
    u: DVector<f64>,
    tau: DVector<f64>,
    pub(crate) info: Map<String, Value>,
}

impl ComputedTorque {
    /// The law with K_p (1/s²) and K_d (1/s) per joint and the internal model.
    pub fn new(kp: Vec<f64>, kd: Vec<f64>, model: Box<dyn Dynamics>) -> Self {
        let n = kp.len();
        Self {
            kp,
            kd,
            model,
            u: DVector::zeros(n),
            tau: DVector::zeros(n),
            info: Map::new(),
        }
    }
}

impl Controller for ComputedTorque {
    fn name(&self) -> &'static str {
        "computed_torque"
    }
    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        let n = self.kp.len();
        check_reference(input.reference, n, "computed_torque")?;
        check_sensors(input, n, "computed_torque")?;
        commanded_acceleration(input, &self.kp, &self.kd, &mut self.u);
        let s = input.sensors;
        self.model
            .inverse_dynamics(s.q, s.qd, self.u.as_slice(), &mut self.tau);
        tau.copy_from_slice(self.tau.as_slice());
        Ok(())
    }
    fn info(&self) -> Map<String, Value> {
        self.info.clone()
    }
}

/// K_p and K_d per joint, given or designed.
#[derive(Debug, Clone, PartialEq)]
pub struct JointGains {
    /// K_p per joint, in the law's units (N m/rad for a torque law, 1/s² for one through the
    /// model's inertia).
    pub kp: Vec<f64>,
    /// K_d per joint, in the law's units (N m s/rad for a torque law, 1/s for one through the
    /// model's inertia).
    pub kd: Vec<f64>,
    /// The spec they came from, if any.
    pub design: Option<SecondOrderDesign>,
}

impl JointGains {
    /// The gains as summary facts (the derived gains a person reads in the summary).
    pub fn to_info(&self) -> Map<String, Value> {
        let mut m = Map::new();
        m.insert("kp".into(), json!(self.kp));
        m.insert("kd".into(), json!(self.kd));
        if let Some(d) = &self.design {
            m.insert("design".into(), d.to_json());
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_support::{robot, sensors};
    use crate::dynamics::GenericDynamics;
    use crate::plant::Sensors;

    fn reference(pos: &[f64], vel: &[f64], acc: &[f64]) -> RefSample {
        RefSample {
            pos: DVector::from_column_slice(pos),
            vel: DVector::from_column_slice(vel),
            acc: DVector::from_column_slice(acc),
            orientation: None,
        }
    }

    fn run(c: &mut dyn Controller, s: &Sensors, r: &RefSample) -> Vec<f64> {
        let mut tau = vec![0.0; s.q.len()];
        let input = ControlInput {
            t: 0.0,
            dt: 1e-3,
            sensors: s,
            reference: r,
            model: None,
        };
        c.compute(&input, &mut tau).unwrap();
        tau
    }

    #[test]
    fn pd_gravity_modes() {
        let model = robot("planar2");
        let q = [0.3, -0.5];
        let qref = [0.35, -0.45];
        let mut g_q = DVector::zeros(2);
        let mut g_ref = DVector::zeros(2);
        let mut gd = GenericDynamics::new(model.clone());
        gd.gravity(&q, &mut g_q);
        gd.gravity(&qref, &mut g_ref);
        let s = sensors(&q, &[0.1, 0.2]);
        let r = reference(&qref, &[0.0, 0.0], &[9.0, 9.0]);
        for (mode, g) in [
            (GravityMode::None, DVector::zeros(2)),
            (GravityMode::Model, g_q.clone()),
            (GravityMode::Desired, g_ref.clone()),
        ] {
            let mut pd = Pd::new(
                vec![50.0, 40.0],
                vec![5.0, 4.0],
                mode,
                Box::new(GenericDynamics::new(model.clone())),
            );
            let tau = run(&mut pd, &s, &r);
            // PD ignores q̈_ref; exact arithmetic of a few terms, 1e-12.
            let want = [
                50.0 * 0.05 + 5.0 * -0.1 + g[0],
                40.0 * 0.05 + 4.0 * -0.2 + g[1],
            ];
            for i in 0..2 {
                assert!(
                    (tau[i] - want[i]).abs() < 1e-12,
                    "{mode:?}: {tau:?} vs {want:?}"
                );
            }
        }
    }

    #[test]
    fn computed_torque_is_inverse_dynamics_of_the_commanded_acceleration() {
        let model = robot("scara3");
        let q = [0.3, 1.1, 0.2];
        let qd = [0.5, -0.4, 0.1];
        let s = sensors(&q, &qd);
        let r = reference(&[0.4, 1.0, 0.25], &[0.2, 0.0, -0.1], &[1.0, 2.0, 0.5]);
        let kp = vec![80.0, 1000.0, 100.0];
        let kd = vec![20.0, 100.0, 20.0];
        let mut ct = ComputedTorque::new(
            kp.clone(),
            kd.clone(),
            Box::new(GenericDynamics::new(model.clone())),
        );
        let tau = run(&mut ct, &s, &r);
        let mut gd = GenericDynamics::new(model.clone());
        let mut m = DMatrix::zeros(3, 3);
        let mut c = DVector::zeros(3);
        let mut g = DVector::zeros(3);
        gd.mass_matrix(&q, &mut m);
        gd.coriolis_vector(&q, &qd, &mut c);
        gd.gravity(&q, &mut g);
        let u = DVector::from_fn(3, |i, _| {
            r.acc[i] + kd[i] * (r.vel[i] - qd[i]) + kp[i] * (r.pos[i] - q[i])
        });
        let f = DVector::from_fn(3, |i, _| gd.friction()[i] * qd[i]);
        let want = &m * &u + c + g + f;
        // RNEA vs the M, c, g assembly: round-off of sums of terms up to ~1e2 N m, 1e-11.
        for i in 0..3 {
            assert!((tau[i] - want[i]).abs() < 1e-11, "{tau:?} vs {want}");
        }
        // inertia_pd is the first term alone.
        let mut ipd = InertiaPd::new(kp, kd, Box::new(GenericDynamics::new(model)));
        let tau = run(&mut ipd, &s, &r);
        let want = &m * &u;
        for i in 0..3 {
            assert!((tau[i] - want[i]).abs() < 1e-11);
        }
    }

    #[test]
    fn pid_integral_is_clamped() {
        let model = robot("planar2");
        let pd = Pd::new(
            vec![0.0; 2],
            vec![0.0; 2],
            GravityMode::None,
            Box::new(GenericDynamics::new(model)),
        );
        let mut pid = Pid::new(pd, vec![10.0, 10.0], vec![f64::INFINITY, 2.0]);
        let s = sensors(&[0.0, 0.0], &[0.0, 0.0]);
        let r = reference(&[1.0, 1.0], &[0.0, 0.0], &[0.0, 0.0]);
        let mut tau = vec![0.0; 2];
        for _ in 0..1000 {
            let input = ControlInput {
                t: 0.0,
                dt: 1e-3,
                sensors: &s,
                reference: &r,
                model: None,
            };
            pid.compute(&input, &mut tau).unwrap();
        }
        // e = 1 for 1 s: ∫e = 1 (1000 rectangles of 1e-3; round-off ~1e-13), τ = K_i ∫e = 10 on
        // the free joint; the clamped one stops at its limit 2 N m.
        assert!((tau[0] - 10.0).abs() < 1e-9, "{tau:?}");
        assert!((tau[1] - 2.0).abs() < 1e-12, "{tau:?}");
        // And it unwinds at once when the error changes sign (no stored excess).
        let r = reference(&[-1.0, -1.0], &[0.0, 0.0], &[0.0, 0.0]);
        let input = ControlInput {
            t: 0.0,
            dt: 1e-3,
            sensors: &s,
            reference: &r,
            model: None,
        };
        pid.compute(&input, &mut tau).unwrap();
        assert!((tau[1] - (2.0 - 10.0 * 1e-3)).abs() < 1e-12, "{tau:?}");
    }

    #[test]
    fn a_cartesian_reference_is_refused() {
        let model = robot("planar2");
        let mut ct = ComputedTorque::new(
            vec![1.0; 2],
            vec![1.0; 2],
            Box::new(GenericDynamics::new(model)),
        );
        let s = sensors(&[0.0, 0.0], &[0.0, 0.0]);
        let r = RefSample::zeros(3);
        let input = ControlInput {
            t: 0.0,
            dt: 1e-3,
            sensors: &s,
            reference: &r,
            model: None,
        };
        let mut tau = vec![0.0; 2];
        assert!(matches!(
            ct.compute(&input, &mut tau),
            Err(ControlError::ReferenceSize { .. })
        ));
    }
}
