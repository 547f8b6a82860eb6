//! `adaptive_mass` (seed 000): computed torque whose link masses are estimated online.
//!
//! The seed's idea, derived for the full model (Craig, Hsu & Sastry's adaptive computed torque).
//! Each link's mass m_i scales its whole inertial description (mass, first moment, rotational
//! inertia: a uniform change of density), so that τ = B(q) q̈ + C(q, q̇) q̇ + g(q) + F q̇ is linear in
//! the masses: B q̈ + C q̇ + g = W(q, q̇, q̈) m, with column i of W the torque link i would need at
//! unit mass. The law τ = B̂(q) u + Ĉ(q, q̇) q̇ + ĝ(q) + F̃ q̇, u = q̈_ref + K_d ė + K_p e, leaves
//!
//!   ë + K_d ė + K_p e = B̂⁻¹ W (m − m̂),
//!
//! and with the filtered error e₁ = ė + Ψ e (0 < Ψ < K_d per joint, which makes
//! (s + Ψ)/(s² + K_d s + K_p) strictly positive real) the Lyapunov function
//! V = xᵀP x + m̃ᵀ Γ⁻¹ m̃ gives V̇ = −xᵀQ x ≤ 0 for the update law
//!
//!   m̂̇ = Γ Wᵀ B̂⁻¹ (ė + Ψ e).
//!
//! The seed's own form uses W of the gravity, Coriolis and centrifugal terms only, with the
//! inertia error dropped, and the weighting BᵀP e of its particular P; this is the same idea with
//! every term that mass enters.
//!
//! W needs the joint acceleration, which is not measured: it is taken as the backward difference
//! of the measured velocities over one control period (the mean acceleration of the last period).
//! The update is integrated with explicit Euler at the control rate, and each estimate is kept
//! above 1 % of its initial value so that B̂ stays positive definite (a projection, as Craig
//! suggests for bounded estimates).

use super::joint_space::{check_reference, check_sensors, commanded_acceleration};
use super::{ControlError, ControlInput, Controller};
use crate::config::{gains, per_axis_length, Check, LawConfig, PerAxis};
use crate::dynamics::crba::crba_after_rnea;
use crate::dynamics::forward::cholesky_solve_in_place;
use crate::dynamics::rnea::body_torques_after_rnea;
use crate::dynamics::{rnea, Data};
use crate::multibody::{Inertia, Model};
use serde::Deserialize;

/// `[controller.adaptive_mass]`; the law also takes `kp`, `kd` (or `[controller.design]`) from
/// `[controller]`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveMassConfig {
    /// Adaptation gains Γ: one per link with mass, or one number.
    pub gamma: Option<PerAxis>,
    /// Ψ of the filtered error ė + Ψ e, per joint, 0 < Ψ < K_d (default K_d / 2).
    pub psi: Option<PerAxis>,
}

impl LawConfig for AdaptiveMassConfig {
    /// Signs; `at` is the table's key path.
    fn check(&self, at: &str) -> Check {
        gains(&format!("{at}.gamma"), &self.gamma)?;
        gains(&format!("{at}.psi"), &self.psi)
    }

    fn check_dof(&self, at: &str, dof: usize) -> Check {
        per_axis_length(&format!("{at}.psi"), &self.psi, dof, "one per joint")
    }
}
use nalgebra::{DMatrix, DVector};
use serde_json::{json, Map, Value};

/// Estimates never fall below this fraction of their initial value.
const MASS_FLOOR: f64 = 0.01;

/// Adaptive computed torque with per-link mass estimates.
pub struct AdaptiveMass {
    kp: Vec<f64>,
    kd: Vec<f64>,
    /// Adaptation gain per estimated link.
    gamma: Vec<f64>,
    /// Filtered-error weight Ψ per joint.
    psi: Vec<f64>,
    /// The internal model; its body inertias follow the estimates.
    robot: Model,
    /// Each body's inertia at unit mass (same centre of mass, inertia / mass).
    unit: Vec<Inertia>,
    /// Bodies whose mass is estimated (the massive ones), in model order.
    estimated: Vec<usize>,
    m_hat: Vec<f64>,
    m_initial: Vec<f64>,
    friction: Vec<f64>,
    data: Data,
    /// W: column k is the torque estimated link k needs at unit mass.
    w: DMatrix<f64>,
    u: DVector<f64>,
    /// e₁, then B̂⁻¹ e₁ (solved in place).
    x: DVector<f64>,
    /// 1 / m̂ per estimated link (W from the current model's inertias).
    inverse_masses: Vec<f64>,
    qdd_est: Vec<f64>,
    prev_qd: Option<Vec<f64>>,
    /// `m_hat.<link>` per estimated link, the recorded signals' names.
    signal_names: Vec<String>,
    pub(crate) info: Map<String, Value>,
}

impl AdaptiveMass {
    /// `robot` is the internal model (its masses are the initial estimates); `gamma` has one entry
    /// per body with mass > 0, `psi` one per joint.
    pub fn new(
        kp: Vec<f64>,
        kd: Vec<f64>,
        gamma: Vec<f64>,
        psi: Vec<f64>,
        robot: Model,
    ) -> Result<Self, String> {
        let n = robot.dof();
        let estimated: Vec<usize> = (0..robot.bodies.len())
            .filter(|&b| robot.bodies[b].inertia.mass > 0.0)
            .collect();
        if gamma.len() != estimated.len() {
            return Err(format!(
                "expected one adaptation gain per link with mass ({}), got {}",
                estimated.len(),
                gamma.len()
            ));
        }
        let unit: Vec<Inertia> = robot
            .bodies
            .iter()
            .map(|b| {
                let i = b.inertia;
                if i.mass > 0.0 {
                    Inertia {
                        mass: 1.0,
                        com: i.com,
                        inertia_com: i.inertia_com / i.mass,
                    }
                } else {
                    i
                }
            })
            .collect();
        let m_hat: Vec<f64> = estimated
            .iter()
            .map(|&b| robot.bodies[b].inertia.mass)
            .collect();
        let ne = estimated.len();
        let signal_names = estimated
            .iter()
            .map(|&b| format!("m_hat.{}", robot.bodies[b].name))
            .collect();
        Ok(Self {
            kp,
            kd,
            gamma,
            psi,
            unit,
            m_initial: m_hat.clone(),
            m_hat,
            friction: robot.damping(),
            data: Data::new(&robot),
            w: DMatrix::zeros(n, ne),
            u: DVector::zeros(n),
            x: DVector::zeros(n),
            inverse_masses: vec![0.0; ne],
            qdd_est: vec![0.0; n],
            prev_qd: None,
            signal_names,
            estimated,
            robot,
            info: Map::new(),
        })
    }

    /// The current estimates, one per estimated link (model order).
    pub fn estimates(&self) -> &[f64] {
        &self.m_hat
    }

    /// Names of the estimated links.
    pub fn estimated_links(&self) -> Vec<String> {
        self.estimated
            .iter()
            .map(|&b| self.robot.bodies[b].name.clone())
            .collect()
    }

    fn apply_estimates(&mut self) {
        for (k, &b) in self.estimated.iter().enumerate() {
            let unit = self.unit[b];
            let m = self.m_hat[k];
            self.robot.bodies[b].inertia = Inertia {
                mass: m,
                com: unit.com,
                inertia_com: unit.inertia_com * m,
            };
        }
    }
}

impl Controller for AdaptiveMass {
    fn name(&self) -> &'static str {
        "adaptive_mass"
    }

    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        let n = self.kp.len();
        check_reference(input.reference, n, "adaptive_mass")?;
        check_sensors(input, n, "adaptive_mass")?;
        let (s, r) = (input.sensors, input.reference);
        self.apply_estimates();
        // Torque with the current estimates: RNEA of the internal model at q̈ = u, plus F̃ q̇.
        commanded_acceleration(input, &self.kp, &self.kd, &mut self.u);
        rnea(&self.robot, &mut self.data, s.q, s.qd, self.u.as_slice());
        for (i, t) in tau.iter_mut().enumerate() {
            *t = self.data.tau[i] + self.friction[i] * s.qd[i];
        }
        // Update law m̂̇ = Γ Wᵀ B̂⁻¹ (ė + Ψ e), Euler over this period.
        match &self.prev_qd {
            Some(prev) if input.dt > 0.0 => {
                for ((a, v), p) in self.qdd_est.iter_mut().zip(s.qd).zip(prev) {
                    *a = (v - p) / input.dt;
                }
            }
            _ => self.qdd_est.fill(0.0),
        }
        // W(q, q̇, q̈_est): each estimated link's share of inverse dynamics at unit mass (its share
        // at m̂ over m̂, the model being linear in each link's mass), and B̂(q), both from the
        // kinematics and world inertias RNEA has just left in `data` (same q, q̇, same m̂).
        for (inv, m) in self.inverse_masses.iter_mut().zip(&self.m_hat) {
            *inv = 1.0 / m;
        }
        body_torques_after_rnea(
            &self.robot,
            &mut self.data,
            s.qd,
            &self.qdd_est,
            &self.estimated,
            &self.inverse_masses,
            &mut self.w,
        );
        crba_after_rnea(&self.robot, &mut self.data);
        for i in 0..n {
            self.x[i] = (r.vel[i] - s.qd[i]) + self.psi[i] * (r.pos[i] - s.q[i]);
        }
        // B̂⁻¹ e₁ by Cholesky on a copy of B̂ (data.factor), without allocation.
        self.data.factor.copy_from(&self.data.mass_matrix);
        if !cholesky_solve_in_place(&mut self.data.factor, &mut self.x) {
            return Err(ControlError::NotPositiveDefinite {
                law: "adaptive_mass",
                t: input.t,
                estimates: self.m_hat.to_vec(),
            });
        }
        for k in 0..self.m_hat.len() {
            let rate = self.w.column(k).dot(&self.x);
            let next = self.m_hat[k] + input.dt * self.gamma[k] * rate;
            self.m_hat[k] = next.max(MASS_FLOOR * self.m_initial[k]);
        }
        match &mut self.prev_qd {
            Some(prev) => prev.copy_from_slice(s.qd),
            None => self.prev_qd = Some(s.qd.to_vec()),
        }
        Ok(())
    }

    fn signal_names(&self) -> Vec<String> {
        self.signal_names.clone()
    }

    fn signals(&self, out: &mut [f64]) {
        out.copy_from_slice(&self.m_hat);
    }

    fn info(&self) -> Map<String, Value> {
        let mut info = self.info.clone();
        info.insert("gamma".into(), json!(self.gamma));
        info.insert("psi".into(), json!(self.psi));
        insert_estimates(
            &mut info,
            &self.estimated_links(),
            &self.m_initial,
            &self.m_hat,
        );
        info
    }
}

/// Adds `initial_estimates` and `final_estimates` as {name: value} maps to a summary (shared by
/// the adaptive laws).
pub(crate) fn insert_estimates(
    info: &mut Map<String, Value>,
    names: &[String],
    initial: &[f64],
    last: &[f64],
) {
    let as_map = |v: &[f64]| -> Value {
        Value::Object(
            names
                .iter()
                .cloned()
                .zip(v.iter().map(|x| json!(x)))
                .collect(),
        )
    };
    info.insert("initial_estimates".into(), as_map(initial));
    info.insert("final_estimates".into(), as_map(last));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_support::model as robot;
    use crate::dynamics::{Dynamics, GenericDynamics};
    use crate::plant::Sensors;
    use crate::reference::RefSample;
    use std::sync::Arc;

    use nalgebra::Vector3;

    /// W m reproduces inverse dynamics (without friction) for any mass vector: the linearity the
    /// update law rests on. W is also the full inertial-parameter regressor Y restricted to
    /// unit-mass links (Y's block of link b times πᵦ / mᵦ).
    #[test]
    fn mass_regressor_is_linear_in_the_masses() {
        use crate::dynamics::regressor::{
            inertial_parameters, regressor_columns, regressor_into, PARAMS_PER_BODY,
        };
        for family in crate::analytic::Family::ALL {
            let model = robot(family.name());
            let n = model.dof();
            let mut law = AdaptiveMass::new(
                vec![0.0; n],
                vec![1.0; n],
                vec![1.0; n],
                vec![0.5; n],
                model.clone(),
            )
            .unwrap();
            let q: Vec<f64> = (0..n).map(|i| 0.3 + 0.2 * i as f64).collect();
            let qd: Vec<f64> = (0..n).map(|i| 0.5 - 0.3 * i as f64).collect();
            let qdd: Vec<f64> = (0..n).map(|i| -1.0 + 0.7 * i as f64).collect();
            // The robot's masses are the initial estimates: W is their share over the mass.
            rnea(&law.robot, &mut law.data, &q, &qd, &qdd);
            let inverse: Vec<f64> = law.m_hat.iter().map(|m| 1.0 / m).collect();
            let mut w = DMatrix::zeros(n, law.estimated.len());
            body_torques_after_rnea(
                &law.robot,
                &mut law.data,
                &qd,
                &qdd,
                &law.estimated,
                &inverse,
                &mut w,
            );
            // The same W from the full regressor.
            let mut unit_robot = law.robot.clone();
            for (b, body) in unit_robot.bodies.iter_mut().enumerate() {
                body.inertia = law.unit[b];
            }
            let params = inertial_parameters(&unit_robot);
            let mut y = DMatrix::zeros(n, regressor_columns(&law.robot));
            regressor_into(&law.robot, &mut law.data, &q, &qd, &qd, &qdd, &mut y);
            for (k, &b) in law.estimated.iter().enumerate() {
                let col = y.columns(PARAMS_PER_BODY * b, PARAMS_PER_BODY)
                    * params.rows(PARAMS_PER_BODY * b, PARAMS_PER_BODY);
                let scale = 1.0 + col.amax();
                assert!(
                    (col - w.column(k)).amax() < 1e-12 * scale,
                    "{}: column {k}",
                    family.name()
                );
            }
            let masses: Vec<f64> = (0..n).map(|i| 0.7 + 0.45 * i as f64).collect();
            let mut scaled = model.clone();
            for (b, body) in scaled.bodies.iter_mut().enumerate() {
                let i = body.inertia;
                body.inertia.mass = masses[b];
                body.inertia.inertia_com = i.inertia_com * (masses[b] / i.mass);
            }
            let mut gd = GenericDynamics::new(Arc::new(scaled));
            let mut tau = DVector::zeros(n);
            gd.inverse_dynamics(&q, &qd, &qdd, &mut tau);
            let friction = DVector::from_fn(n, |i, _| gd.friction()[i] * qd[i]);
            let got = &w * DVector::from_vec(masses);
            // Both are sums of O(10) N m terms: 1e-12 relative to the torque scale.
            let scale = 1.0 + tau.amax();
            assert!(
                (got - (tau - friction)).amax() < 1e-12 * scale,
                "{}",
                family.name()
            );
        }
    }

    /// With exact masses and the arm at rest on its reference, the law holds it with the gravity
    /// torque and leaves the estimates alone (e = ė = 0 ⇒ m̂̇ = 0).
    #[test]
    fn exact_model_at_rest_is_a_fixed_point() {
        let model = robot("planar2");
        let mut law = AdaptiveMass::new(
            vec![500.0; 2],
            vec![26.0; 2],
            vec![10.0; 2],
            vec![5.0; 2],
            model.clone(),
        )
        .unwrap();
        let q = [0.5, -1.0];
        let s = Sensors {
            t: 0.0,
            q: &q,
            qd: &[0.0; 2],
            force: Vector3::zeros(),
        };
        let r = RefSample::at_rest(&DVector::from_column_slice(&q));
        let mut tau = [0.0; 2];
        for _ in 0..3 {
            let input = ControlInput {
                t: 0.0,
                dt: 1e-3,
                sensors: &s,
                reference: &r,
                model: None,
            };
            law.compute(&input, &mut tau).unwrap();
        }
        let mut g = DVector::zeros(2);
        GenericDynamics::new(Arc::new(model)).gravity(&q, &mut g);
        assert!((tau[0] - g[0]).abs() < 1e-12 && (tau[1] - g[1]).abs() < 1e-12);
        assert_eq!(law.estimates(), &[1.0, 1.0]);
    }

    /// The estimate moves the way the error says: the arm sagging below a held reference (e > 0
    /// on the shoulder only) asks for more shoulder-link mass: ṁ̂₁ = Γ W₁₁ (B̂⁻¹ Ψ e)₁ with
    /// W₁₁ = ½ g L₁ c₁ > 0 and (B̂⁻¹)₁₁ > 0.
    #[test]
    fn sagging_arm_raises_the_estimates() {
        let model = robot("planar2");
        let mut law = AdaptiveMass::new(
            vec![500.0; 2],
            vec![26.0; 2],
            vec![10.0; 2],
            vec![5.0; 2],
            model,
        )
        .unwrap();
        let s = Sensors {
            t: 0.0,
            q: &[0.5 - 0.01, -1.0],
            qd: &[0.0; 2],
            force: Vector3::zeros(),
        };
        let r = RefSample::at_rest(&DVector::from_column_slice(&[0.5, -1.0]));
        let mut tau = [0.0; 2];
        let input = ControlInput {
            t: 0.0,
            dt: 1e-3,
            sensors: &s,
            reference: &r,
            model: None,
        };
        law.compute(&input, &mut tau).unwrap();
        let m = law.estimates();
        assert!(m[0] > 1.0, "{m:?}");
    }
}
