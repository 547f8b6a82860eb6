//! `slotine_li`: adaptive control with the Slotine–Li regressor (seed 001 assignment 8).
//!
//! τ = Y(q, q̇, q̇_r, q̈_r) θ̂ + K_D σ,  σ = ė + Λ e,  q̇_r = q̇_ref + Λ e,  q̈_r = q̈_ref + Λ ė,
//! θ̂̇ = K_θ⁻¹ Yᵀ σ,
//!
//! where Y θ = M(q) q̈_r + C(q, q̇) q̇_r + g(q) + F q̇_r (C the Christoffel-consistent factorisation,
//! so Ṁ − 2C is skew and V = ½ σᵀ M σ + ½ θ̃ᵀ K_θ θ̃ decreases). Two parameterisations:
//!
//! - **reduced** (a robot with one revolute joint, e.g. pendulum1): θ = [I, F, G] with
//!   Y = [q̈_r, q̇_r, sin(q − φ)], the seed's form; φ is where the internal model's gravity torque
//!   G sin(q − φ) vanishes going up (φ = 0 for pendulum1, whose q = 0 hangs down);
//! - **full** (any URDF): θ = every link's 10 inertial parameters plus each joint's viscous
//!   friction, in the order of [`crate::dynamics::regressor`], Y its Slotine–Li regressor.
//!
//! The update is integrated with explicit Euler at the control rate.

use super::joint_space::{check_reference, check_sensors};
use super::{ControlError, ControlInput, Controller};
use crate::config::{gains, non_empty, per_axis_length, Check, LawConfig, PerAxis};
use crate::dynamics::regressor::{parameter_names, regressor_columns, regressor_into};
use crate::dynamics::{Data, Dynamics, GenericDynamics};
use crate::multibody::{JointKind, Model};
use serde::Deserialize;

/// `[controller.slotine_li]`; the law also takes `kd` from `[controller]`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlotineLiConfig {
    /// Λ of the sliding variable s = ė + Λ e, per joint.
    pub lambda: Option<PerAxis>,
    /// K_θ⁻¹, per parameter.
    pub k_theta_inv: Option<PerAxis>,
    /// Initial parameter estimates θ̂(0) (default: the internal model's own θ).
    pub theta0: Option<Vec<f64>>,
}

impl LawConfig for SlotineLiConfig {
    fn check_dof(&self, at: &str, dof: usize) -> Check {
        per_axis_length(&format!("{at}.lambda"), &self.lambda, dof, "one per joint")
    }

    /// Signs and counts; `at` is the table's key path.
    fn check(&self, at: &str) -> Check {
        gains(&format!("{at}.lambda"), &self.lambda)?;
        gains(&format!("{at}.k_theta_inv"), &self.k_theta_inv)?;
        if let Some(theta0) = &self.theta0 {
            non_empty(&format!("{at}.theta0"), theta0.len())?;
        }
        Ok(())
    }
}
use nalgebra::{DMatrix, DVector};
use serde_json::{json, Map, Value};
use std::sync::Arc;

/// Which θ the law estimates.
#[derive(Debug, Clone)]
pub enum Parameterization {
    /// One revolute joint: θ = [I, F, G], gravity torque G sin(q − φ).
    Reduced {
        /// φ of the gravity torque G sin(q − φ), rad.
        phi: f64,
    },
    /// θ = inertial parameters of every link, then joint friction; Y from the generic regressor
    /// of this (internal) model's kinematics.
    Full {
        /// The internal model whose kinematics give the regressor.
        robot: Box<Model>,
    },
}

impl Parameterization {
    /// The reduced form for a one-revolute-joint robot: φ from the model's gravity torque
    /// g(q) = G sin(q − φ), so g(0) = −G sin φ and g(π/2) = G cos φ. Also returns the model's θ.
    pub fn reduced_for(robot: &Model) -> Option<(Self, DVector<f64>)> {
        if robot.dof() != 1 || robot.joints[0].kind != JointKind::Revolute {
            return None;
        }
        let mut d = GenericDynamics::new(Arc::new(robot.clone()));
        let mut g = DVector::zeros(1);
        d.gravity(&[0.0], &mut g);
        let g0 = g[0];
        d.gravity(&[std::f64::consts::FRAC_PI_2], &mut g);
        let g90 = g[0];
        let big_g = g0.hypot(g90);
        let phi = (-g0).atan2(g90);
        let mut m = DMatrix::zeros(1, 1);
        d.mass_matrix(&[0.0], &mut m);
        let theta = DVector::from_vec(vec![m[(0, 0)], d.friction()[0], big_g]);
        Some((Parameterization::Reduced { phi }, theta))
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        match self {
            Parameterization::Reduced { .. } => 3,
            Parameterization::Full { robot } => regressor_columns(robot),
        }
    }

    /// Always false (every form has parameters); for clippy's `len` convention.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Parameter names, for the recording.
    pub fn names(&self) -> Vec<String> {
        match self {
            Parameterization::Reduced { .. } => vec!["I".into(), "F".into(), "G".into()],
            Parameterization::Full { robot } => parameter_names(robot),
        }
    }
}

/// The Slotine–Li adaptive law.
pub struct SlotineLi {
    kd: Vec<f64>,
    lambda: Vec<f64>,
    k_theta_inv: Vec<f64>,
    form: Parameterization,
    theta: DVector<f64>,
    theta0: DVector<f64>,
    names: Vec<String>,
    data: Option<Data>,
    y: DMatrix<f64>,
    /// Workspaces: Yᵀ, Y θ̂ and Yᵀ σ.
    y_t: DMatrix<f64>,
    y_theta: DVector<f64>,
    rate: DVector<f64>,
    qd_r: Vec<f64>,
    qdd_r: Vec<f64>,
    sigma: DVector<f64>,
    pub(crate) info: Map<String, Value>,
}

impl SlotineLi {
    /// `theta0` has `form.len()` entries, `k_theta_inv` too; `kd`, `lambda` one per joint.
    pub fn new(
        kd: Vec<f64>,
        lambda: Vec<f64>,
        k_theta_inv: Vec<f64>,
        form: Parameterization,
        theta0: DVector<f64>,
    ) -> Self {
        let n = kd.len();
        let p = form.len();
        let data = match &form {
            Parameterization::Full { robot } => Some(Data::new(robot)),
            Parameterization::Reduced { .. } => None,
        };
        Self {
            names: form.names(),
            kd,
            lambda,
            k_theta_inv,
            form,
            theta: theta0.clone(),
            theta0,
            data,
            y: DMatrix::zeros(n, p),
            y_t: DMatrix::zeros(p, n),
            y_theta: DVector::zeros(n),
            rate: DVector::zeros(p),
            qd_r: vec![0.0; n],
            qdd_r: vec![0.0; n],
            sigma: DVector::zeros(n),
            info: Map::new(),
        }
    }

    /// The current estimate θ̂.
    pub fn estimate(&self) -> &DVector<f64> {
        &self.theta
    }
}

impl Controller for SlotineLi {
    fn name(&self) -> &'static str {
        "slotine_li"
    }

    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        let n = self.kd.len();
        check_reference(input.reference, n, "slotine_li")?;
        check_sensors(input, n, "slotine_li")?;
        let (s, r) = (input.sensors, input.reference);
        for i in 0..n {
            let e = r.pos[i] - s.q[i];
            let ed = r.vel[i] - s.qd[i];
            self.qd_r[i] = r.vel[i] + self.lambda[i] * e;
            self.qdd_r[i] = r.acc[i] + self.lambda[i] * ed;
            self.sigma[i] = ed + self.lambda[i] * e;
        }
        match (&self.form, &mut self.data) {
            (Parameterization::Reduced { phi }, _) => {
                self.y[(0, 0)] = self.qdd_r[0];
                self.y[(0, 1)] = self.qd_r[0];
                self.y[(0, 2)] = (s.q[0] - phi).sin();
            }
            (Parameterization::Full { robot }, Some(data)) => {
                regressor_into(robot, data, s.q, s.qd, &self.qd_r, &self.qdd_r, &mut self.y);
            }
            (Parameterization::Full { .. }, None) => {
                return Err(ControlError::MissingWorkspace { law: "slotine_li" })
            }
        }
        // Y θ̂ and Yᵀ σ into workspaces: the same products as `&y * &theta` and
        // `y.transpose() * &sigma`, without allocating.
        self.y.mul_to(&self.theta, &mut self.y_theta);
        for (i, t) in tau.iter_mut().enumerate().take(n) {
            *t = self.y_theta[i] + self.kd[i] * self.sigma[i];
        }
        self.y.transpose_to(&mut self.y_t);
        self.y_t.mul_to(&self.sigma, &mut self.rate);
        for k in 0..self.theta.len() {
            self.theta[k] += input.dt * self.k_theta_inv[k] * self.rate[k];
        }
        Ok(())
    }

    fn signal_names(&self) -> Vec<String> {
        self.names
            .iter()
            .map(|name| format!("theta_hat.{name}"))
            .collect()
    }

    fn signals(&self, out: &mut [f64]) {
        out.copy_from_slice(self.theta.as_slice());
    }

    fn info(&self) -> Map<String, Value> {
        let mut info = self.info.clone();
        info.insert("kd".into(), json!(self.kd));
        info.insert("lambda".into(), json!(self.lambda));
        info.insert("k_theta_inv".into(), json!(self.k_theta_inv));
        info.insert(
            "parameterization".into(),
            json!(match self.form {
                Parameterization::Reduced { .. } => "reduced [I, F, G]",
                Parameterization::Full { .. } => "full (inertial parameters + friction)",
            }),
        );
        super::adaptive::insert_estimates(
            &mut info,
            &self.names,
            self.theta0.as_slice(),
            self.theta.as_slice(),
        );
        info
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_support::model as robot;
    use crate::dynamics::regressor::inertial_parameters;
    use crate::plant::Sensors;
    use crate::reference::RefSample;

    use nalgebra::Vector3;

    #[test]
    fn pendulum_reduced_parameters_are_the_seeds() {
        // docs/design.md: I = 0.3 kg m², F = 0.1 N m s, G = m g ℓc = 2.943 N m, q = 0 hanging down.
        let (form, theta) = Parameterization::reduced_for(&robot("pendulum1")).unwrap();
        let Parameterization::Reduced { phi } = form else {
            panic!()
        };
        assert!(phi.abs() < 1e-12, "{phi}");
        // URDF decimals through the generic algorithms: 1e-12.
        for (got, want) in theta.iter().zip([0.3, 0.1, 2.943]) {
            assert!((got - want).abs() < 1e-12, "{theta}");
        }
        assert!(Parameterization::reduced_for(&robot("planar2")).is_none());
    }

    /// With θ̂ = θ and the robot on its reference (σ = 0) the law is the Slotine–Li feedforward
    /// M q̈_ref + C q̇_ref + g + F q̇_ref, i.e. inverse dynamics at q̇ = q̇_ref, and θ̂ stays put.
    #[test]
    fn on_the_reference_the_full_form_is_inverse_dynamics() {
        let model = robot("scara3");
        let theta = inertial_parameters(&model);
        let p = theta.len();
        let mut law = SlotineLi::new(
            vec![5.0; 3],
            vec![2.0; 3],
            vec![1.0; p],
            Parameterization::Full {
                robot: Box::new(model.clone()),
            },
            theta.clone(),
        );
        let q = [0.3, 1.2, 0.2];
        let qd = [0.4, -0.2, 0.05];
        let qdd = [1.0, -2.0, 0.3];
        let s = Sensors {
            t: 0.0,
            q: &q,
            qd: &qd,
            force: Vector3::zeros(),
        };
        let r = RefSample {
            pos: DVector::from_column_slice(&q),
            vel: DVector::from_column_slice(&qd),
            acc: DVector::from_column_slice(&qdd),
            orientation: None,
        };
        let mut tau = [0.0; 3];
        let input = ControlInput {
            t: 0.0,
            dt: 1e-3,
            sensors: &s,
            reference: &r,
            model: None,
        };
        law.compute(&input, &mut tau).unwrap();
        let mut want = DVector::zeros(3);
        GenericDynamics::new(Arc::new(model)).inverse_dynamics(&q, &qd, &qdd, &mut want);
        for i in 0..3 {
            // Regressor vs RNEA: round-off on O(1) N m sums.
            assert!((tau[i] - want[i]).abs() < 1e-12, "{tau:?} vs {want}");
        }
        assert_eq!(law.estimate(), &theta);
    }

    #[test]
    fn reduced_update_follows_y_transpose_sigma() {
        let (form, _) = Parameterization::reduced_for(&robot("pendulum1")).unwrap();
        let theta0 = DVector::from_vec(vec![0.29, 0.09, 0.2933]);
        let mut law = SlotineLi::new(
            vec![40.0],
            vec![300.0],
            vec![1e4, 100.0, 100.0],
            form,
            theta0.clone(),
        );
        let s = Sensors {
            t: 0.0,
            q: &[0.1],
            qd: &[0.0],
            force: Vector3::zeros(),
        };
        let r = RefSample {
            pos: DVector::from_vec(vec![0.2]),
            vel: DVector::from_vec(vec![0.5]),
            acc: DVector::from_vec(vec![-1.0]),
            orientation: None,
        };
        let mut tau = [0.0];
        let dt = 1e-3;
        let input = ControlInput {
            t: 0.0,
            dt,
            sensors: &s,
            reference: &r,
            model: None,
        };
        law.compute(&input, &mut tau).unwrap();
        // By hand: e = 0.1, ė = 0.5, q̇_r = 0.5 + 30 = 30.5, q̈_r = −1 + 150 = 149, σ = 30.5.
        let y = [149.0, 30.5, 0.1f64.sin()];
        let want_tau = y[0] * 0.29 + y[1] * 0.09 + y[2] * 0.2933 + 40.0 * 30.5;
        assert!((tau[0] - want_tau).abs() < 1e-9, "{} vs {want_tau}", tau[0]);
        for (k, gain) in [1e4, 100.0, 100.0].iter().enumerate() {
            let want = theta0[k] + dt * gain * y[k] * 30.5;
            assert!((law.estimate()[k] - want).abs() < 1e-12);
        }
    }
}
