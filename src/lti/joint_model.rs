//! Seed 002, section II.5: one joint of an arm as θ/U = 1/(J s² + B s + K) about a posture, with the
//! other joints held, and its P, PD and PID closed loops.
//!
//! Linearising M q̈ + c + g + B q̇ = τ in joint i about a rest posture q₀ (other joints held, so
//! c = 0 to first order) gives J δ̈ + B δ̇ + K δ = τ − g_i(q₀) with δ = q_i − q₀ᵢ,
//! J = M_ii(q₀), B the joint's URDF damping and K = ∂g_i/∂q_i(q₀), the gravity stiffness. The seed
//! writes the same plant but drops K (its U = J s² θ + B s θ + K has no θ on K). K is zero for a
//! joint whose axis is vertical or that slides horizontally, and not zero for a link that swings in
//! a vertical plane (rpr3's joint 3): −m g c cos θ for a link whose centre of mass is c from the
//! axis and θ from upright, negative (unstable) above the axis and positive below it.
//!
//! The constant load g_i(q₀) is a step disturbance at the plant input. With C(s) the law acting on
//! the error E = R − Θ:
//! - reference loop T = C P / (1 + C P), so e_ss = 1 − T(0) to a unit step;
//! - load loop Θ/D = P / (1 + C P), so the gravity load leaves e_ss = (Θ/D)(0) · g_i(q₀).
//!
//! P: C = K_p, closed loop 1/(J s² + B s + K + K_p) times K_p, e_ss = K/(K + K_p) to a step.
//! PD: C = K_p + K_d s, characteristic polynomial J s² + (B + K_d) s + K + K_p.
//! PID: C = K_p + K_d s + K_i/s, characteristic polynomial J s³ + (B + K_d) s² + (K + K_p) s + K_i,
//! no steady-state error to a step or a constant load.

use super::transfer::StepResponse;
use super::{LtiError, Mode, Poly, TransferFunction};
use crate::dynamics::{crba, gravity, Data};
use crate::multibody::Model;
/// Central-difference step for K = ∂g_i/∂q_i, in rad or m. g is a smooth trigonometric (revolute)
/// or linear (prismatic) function of q_i with derivatives of the size of |g| itself on the arms
/// here (≲ 10 N·m), so the truncation error h²/6 |g'''| ≈ 2e-10 · |g|/6 and the rounding error
/// ε |g| / h ≈ 2e-11 · |g| are both far below anything the closed loops can resolve. (h ≈ ε^(1/3)
/// ≈ 6e-6 balances the two.)
pub const GRAVITY_STIFFNESS_STEP: f64 = 1e-5;

/// Why a joint plant or loop cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JointModelError {
    /// The joint index is not below the model's number of joints.
    #[error("joint index {joint} is out of range: the model has {dof} joints")]
    NoSuchJoint {
        /// The joint index asked for.
        joint: usize,
        /// Number of joints of the model.
        dof: usize,
    },
    /// The posture does not have one value per joint.
    #[error("posture has {got} values, the model has {dof} joints")]
    PostureLength {
        /// Number of values given.
        got: usize,
        /// Number of joints of the model.
        dof: usize,
    },
    /// A posture value is NaN or infinite.
    #[error("posture value {index} is not finite ({value})")]
    PostureNotFinite {
        /// Index of the value.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A gain is NaN or infinite.
    #[error("gain {name} must be finite, got {value}")]
    GainNotFinite {
        /// Name of the gain (`kp`, `kd`, `ki`).
        name: &'static str,
        /// The value.
        value: f64,
    },
    /// A PID law with K_i = 0 (use the PD law instead).
    #[error("PID with K_i = 0 is a PD law: its closed loop would carry a cancelled pole at s = 0")]
    PidWithoutIntegral,
    /// A transfer-function operation failed.
    #[error(transparent)]
    Lti(#[from] LtiError),
}

/// The one-joint plant 1/(J s² + B s + K) of joint `joint` about `posture`, with the gravity load
/// there.
#[derive(Debug, Clone, PartialEq)]
pub struct JointPlant {
    /// Index of the joint.
    pub joint: usize,
    /// The posture q₀ the plant is linearised about (rad or m, one value per joint).
    pub posture: Vec<f64>,
    /// J = M_ii(q₀), kg m² (revolute) or kg (prismatic).
    pub inertia: f64,
    /// B, the joint's URDF viscous damping, N·m·s/rad or N·s/m.
    pub damping: f64,
    /// K = ∂g_i/∂q_i(q₀), N·m/rad or N/m.
    pub gravity_stiffness: f64,
    /// g_i(q₀), the torque (force) gravity asks of the joint at the posture.
    pub gravity_load: f64,
}

/// The law acting on the joint error E = R − Θ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointLaw {
    /// Proportional: C = K_p.
    P {
        /// K_p, N m/rad or N/m.
        kp: f64,
    },
    /// Proportional-derivative: C = K_p + K_d s.
    Pd {
        /// K_p, N m/rad or N/m.
        kp: f64,
        /// K_d, N m s/rad or N s/m.
        kd: f64,
    },
    /// Proportional-integral-derivative: C = K_p + K_d s + K_i/s.
    Pid {
        /// K_p, N m/rad or N/m.
        kp: f64,
        /// K_d, N m s/rad or N s/m.
        kd: f64,
        /// K_i, N m/(rad s) or N/(m s); must not be zero.
        ki: f64,
    },
}

impl JointLaw {
    fn check(&self) -> Result<(), JointModelError> {
        let gains: &[(&'static str, f64)] = match self {
            JointLaw::P { kp } => &[("kp", *kp)],
            JointLaw::Pd { kp, kd } => &[("kp", *kp), ("kd", *kd)],
            JointLaw::Pid { kp, kd, ki } => &[("kp", *kp), ("kd", *kd), ("ki", *ki)],
        };
        for &(name, value) in gains {
            if !value.is_finite() {
                return Err(JointModelError::GainNotFinite { name, value });
            }
        }
        if let JointLaw::Pid { ki, .. } = self {
            if *ki == 0.0 {
                return Err(JointModelError::PidWithoutIntegral);
            }
        }
        Ok(())
    }

    /// C(s): K_p, K_p + K_d s, or (K_d s² + K_p s + K_i)/s (improper alone; C P is proper).
    pub fn controller(&self) -> Result<TransferFunction, JointModelError> {
        self.check()?;
        Ok(match *self {
            JointLaw::P { kp } => TransferFunction::gain(kp),
            JointLaw::Pd { kp, kd } => {
                TransferFunction::new(Poly::new(&[kp, kd]), Poly::constant(1.0))?
            }
            JointLaw::Pid { kp, kd, ki } => {
                TransferFunction::new(Poly::new(&[ki, kp, kd]), Poly::s())?
            }
        })
    }
}

/// A closed joint loop and what the seed's section II.5 asks of it.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLoop {
    /// The law C(s) closing the loop.
    pub law: JointLaw,
    /// Θ/R = C P / (1 + C P).
    pub reference: TransferFunction,
    /// Θ/D = P / (1 + C P), D a torque added at the plant input.
    pub load: TransferFunction,
    /// Poles of Θ/R with ω_n and ζ.
    pub modes: Vec<Mode>,
    /// e_ss = 1 − T(0) to a unit step reference (`Err(Unstable)` if the loop is unstable).
    pub step_error: Result<f64, LtiError>,
    /// e_ss left by a unit constant torque at the input, (Θ/D)(0), rad per N·m (m per N).
    pub load_error_per_unit: Result<f64, LtiError>,
    /// e_ss left by the gravity load at the posture, (Θ/D)(0) · g_i(q₀).
    pub gravity_error: Result<f64, LtiError>,
}

impl JointPlant {
    /// J, B, K and g_i of joint `joint` of `model` about `posture`, other joints held.
    pub fn new(model: &Model, joint: usize, posture: &[f64]) -> Result<Self, JointModelError> {
        let dof = model.dof();
        if joint >= dof {
            return Err(JointModelError::NoSuchJoint { joint, dof });
        }
        if posture.len() != dof {
            return Err(JointModelError::PostureLength {
                got: posture.len(),
                dof,
            });
        }
        if let Some((index, &value)) = posture.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(JointModelError::PostureNotFinite { index, value });
        }
        let mut data = Data::new(model);
        crba(model, &mut data, posture);
        let inertia = data.mass_matrix[(joint, joint)];
        gravity(model, &mut data, posture);
        let gravity_load = data.tau[joint];
        let gravity_stiffness = gravity_stiffness(model, &mut data, joint, posture);
        Ok(Self {
            joint,
            posture: posture.to_vec(),
            inertia,
            damping: model.joints[joint].damping,
            gravity_stiffness,
            gravity_load,
        })
    }

    /// 1/(J s² + B s + K).
    pub fn transfer_function(&self) -> TransferFunction {
        self.plant_with_stiffness(self.gravity_stiffness)
    }

    /// The seed's plant 1/(J s² + B s), K dropped, for comparison.
    pub fn transfer_function_without_gravity_stiffness(&self) -> TransferFunction {
        self.plant_with_stiffness(0.0)
    }

    fn plant_with_stiffness(&self, k: f64) -> TransferFunction {
        TransferFunction::new(
            Poly::constant(1.0),
            Poly::new(&[k, self.damping, self.inertia]),
        )
        .expect("J = M_ii > 0 keeps the denominator non-zero")
    }

    /// The loop closed by `law` around this plant.
    pub fn close(&self, law: JointLaw) -> Result<JointLoop, JointModelError> {
        let c = law.controller()?;
        let p = self.transfer_function();
        let reference = c.series(&p).unity_feedback()?;
        let load = p.feedback(&c)?;
        let load_error_per_unit = load.final_value();
        Ok(JointLoop {
            law,
            modes: reference.modes(),
            step_error: reference.step_error(),
            gravity_error: load_error_per_unit.clone().map(|e| e * self.gravity_load),
            load_error_per_unit,
            reference,
            load,
        })
    }
}

/// The response a run of armlab's `pd`/`pid` law on a hold reference is predicted to have: the arm
/// starts at rest at the posture, the reference is the posture plus `step` on the joint from t = 0,
/// and the law's derivative acts on the measurement (a hold has q̇_ref = 0, so K_d ė = −K_d θ̇).
/// Then Θ = C_r P/(1 + C P) · R + P/(1 + C P) · D with C_r = K_p (+ K_i/s), the part of the law that
/// sees the reference, and D = −g_i(q₀)/s, gravity's load from t = 0. This differs from the seed's
/// T = C P/(1 + C P), which differentiates the reference step too (an impulse K_d r at t = 0).
pub struct HoldStepPrediction {
    step: f64,
    gravity_load: f64,
    reference: StepResponse,
    load: StepResponse,
    /// ∫₀^∞ |h(t)| dt of the load loop's impulse response h, s·rad/(N·m): the largest |δθ| any
    /// input disturbance bounded by 1 N·m can cause.
    pub load_l1_norm: f64,
}

impl HoldStepPrediction {
    /// δ(t) = θ(t) − θ(0), the predicted deviation from the posture.
    pub fn deviation(&self, t: f64) -> Result<f64, LtiError> {
        Ok(self.step * self.reference.at(t)? - self.gravity_load * self.load.at(t)?)
    }
}

/// Grid of the L1-norm integral: a hundredth of the fastest time constant, out to ten of the slowest
/// (the tail beyond holds e^-10 of the response), at most this many points.
const L1_MAX_POINTS: usize = 400_000;

impl JointPlant {
    /// The prediction of a `step` on a hold reference under `law` (see [`HoldStepPrediction`]).
    pub fn hold_step(
        &self,
        law: JointLaw,
        step: f64,
    ) -> Result<HoldStepPrediction, JointModelError> {
        let lp = self.close(law)?;
        let c_ref = match law {
            JointLaw::P { kp } | JointLaw::Pd { kp, .. } => TransferFunction::gain(kp),
            JointLaw::Pid { kp, ki, .. } => TransferFunction::new(Poly::new(&[ki, kp]), Poly::s())?,
        };
        let reference = c_ref.series(&lp.load);
        if let Some(p) = lp.load.unstable_pole() {
            return Err(LtiError::Unstable { re: p.re, im: p.im }.into());
        }
        let poles = lp.load.poles();
        let fastest = poles.iter().map(|p| p.norm()).fold(0.0, f64::max);
        let slowest = poles.iter().map(|p| -p.re).fold(f64::INFINITY, f64::min);
        let dt = (0.01 / fastest).max(10.0 / slowest / L1_MAX_POINTS as f64);
        let n = ((10.0 / slowest) / dt).ceil() as usize + 1;
        // The total variation of the step response is ∫|h|.
        let s = lp.load.step_response(dt, n)?;
        let load_l1_norm = s.windows(2).map(|w| (w[1] - w[0]).abs()).sum();
        Ok(HoldStepPrediction {
            step,
            gravity_load: self.gravity_load,
            reference: StepResponse::new(&reference)?,
            load: StepResponse::new(&lp.load)?,
            load_l1_norm,
        })
    }

    /// The largest |g_i(q₀ + δ e_i) − g_i(q₀) − K δ| for δ in [lo, hi] (201 points): the torque the
    /// linear plant leaves out over that range, N·m (N).
    pub fn gravity_remainder(&self, model: &Model, lo: f64, hi: f64) -> f64 {
        let mut data = Data::new(model);
        let mut q = self.posture.clone();
        (0..=200)
            .map(|k| {
                let d = lo + (hi - lo) * k as f64 / 200.0;
                q[self.joint] = self.posture[self.joint] + d;
                gravity(model, &mut data, &q);
                (data.tau[self.joint] - self.gravity_load - self.gravity_stiffness * d).abs()
            })
            .fold(0.0, f64::max)
    }
}

/// K = ∂g_i/∂q_i by central differences (see [`GRAVITY_STIFFNESS_STEP`]).
fn gravity_stiffness(model: &Model, data: &mut Data, joint: usize, posture: &[f64]) -> f64 {
    let h = GRAVITY_STIFFNESS_STEP;
    let mut q = posture.to_vec();
    q[joint] = posture[joint] + h;
    gravity(model, data, &q);
    let plus = data.tau[joint];
    q[joint] = posture[joint] - h;
    gravity(model, data, &q);
    let minus = data.tau[joint];
    (plus - minus) / (2.0 * h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::multibody::STANDARD_GRAVITY;

    use nalgebra::Complex;
    use std::f64::consts::PI;

    // rpr3's link 3: 0.2 kg, centre of mass c3 = 0.1 m along the link, I_zz about it 6.9333e-4.
    const M3: f64 = 0.2;
    const C3: f64 = 0.1;
    const J3: f64 = 0.000_693_333_333_333_333_3 + M3 * C3 * C3;

    fn rpr3() -> Model {
        crate::testing::model("rpr3")
    }

    /// θ3 = 2π/3: link 3 is 30° below horizontal, so both its load and its stiffness are not zero.
    fn posture() -> Vec<f64> {
        vec![0.4, 0.2, 2.0 * PI / 3.0]
    }

    #[test]
    fn joint3_of_rpr3_has_the_gravity_stiffness_the_seed_drops() {
        let model = rpr3();
        let q = posture();
        let plant = JointPlant::new(&model, 2, &q).unwrap();
        // Link 3 from upright at θ3: U = m3 g c3 cos θ3 + const, g3 = −m3 g c3 sin θ3,
        // K = −m3 g c3 cos θ3 (positive below the horizontal: a hanging pendulum).
        let mgc = M3 * STANDARD_GRAVITY * C3;
        assert!((plant.gravity_load + mgc * q[2].sin()).abs() < 1e-12);
        let k_exact = -mgc * q[2].cos();
        assert!(k_exact > 0.05);
        // The central difference is within 1e-9 of the closed form (its error bound is ~1e-11).
        assert!(
            (plant.gravity_stiffness - k_exact).abs() < 1e-9,
            "{}",
            plant.gravity_stiffness
        );
        // …and agrees with an independent, coarser difference of g to that one's h² error
        // (h = 1e-3: |g'''| h²/6 ≈ 3e-8).
        let mut data = Data::new(&model);
        let h = 1e-3;
        let mut g_at = |x: f64| {
            let mut qq = q.clone();
            qq[2] = x;
            gravity(&model, &mut data, &qq);
            data.tau[2]
        };
        let fd = (g_at(q[2] + h) - g_at(q[2] - h)) / (2.0 * h);
        assert!((plant.gravity_stiffness - fd).abs() < 1e-7);
        // J = M_33 is link 3's inertia about the joint; rpr3 has no joint damping.
        assert!((plant.inertia - J3).abs() < 1e-12);
        assert_eq!(plant.damping, 0.0);
    }

    #[test]
    fn joints_1_and_2_of_rpr3_feel_no_gravity_stiffness() {
        // Joint 1 turns about the vertical, joint 2 slides horizontally: g1 = g2 = 0 everywhere.
        let model = rpr3();
        for joint in [0, 1] {
            let plant = JointPlant::new(&model, joint, &posture()).unwrap();
            assert!(plant.gravity_stiffness.abs() < 1e-10, "joint {joint}");
            assert!(plant.gravity_load.abs() < 1e-12, "joint {joint}");
        }
    }

    #[test]
    fn p_pd_pid_loops_of_rpr3_joint3_match_the_hand_algebra() {
        let plant = JointPlant::new(&rpr3(), 2, &posture()).unwrap();
        let (j, b, k, g0) = (
            plant.inertia,
            plant.damping,
            plant.gravity_stiffness,
            plant.gravity_load,
        );
        let (kp, kd, ki) = (2.0, 0.08, 5.0);

        // P: T = K_p/(J s² + B s + K + K_p): undamped here (B = 0), ω_n = √((K + K_p)/J);
        // e_ss = K/(K + K_p) to a step, g0/(K + K_p) from the load.
        let p = plant.close(JointLaw::P { kp }).unwrap();
        let wn = ((k + kp) / j).sqrt();
        for m in &p.modes {
            assert!((m.natural_frequency - wn).abs() < 1e-12 * wn);
            assert!(m.damping_ratio.abs() < 1e-12);
        }
        // Undamped: not asymptotically stable, so no steady state is claimed.
        assert!(matches!(p.step_error, Err(LtiError::Unstable { .. })));

        // PD: J s² + (B + K_d) s + K + K_p, ζ = (B + K_d)/(2 √(J (K + K_p))).
        let pd = plant.close(JointLaw::Pd { kp, kd }).unwrap();
        let zeta = (b + kd) / (2.0 * (j * (k + kp)).sqrt());
        assert!(zeta < 1.0);
        let (re, im) = (-(b + kd) / (2.0 * j), wn * (1.0 - zeta * zeta).sqrt());
        assert_eq!(pd.modes.len(), 2);
        assert!((pd.modes[0].pole - Complex::new(re, -im)).norm() < 1e-12 * wn);
        assert!((pd.modes[1].pole - Complex::new(re, im)).norm() < 1e-12 * wn);
        for m in &pd.modes {
            assert!((m.damping_ratio - zeta).abs() < 1e-12);
            assert!((m.natural_frequency - wn).abs() < 1e-12 * wn);
        }
        // Step error K/(K + K_p): the gravity stiffness resists the step like a spring.
        assert!((pd.step_error.clone().unwrap() - k / (k + kp)).abs() < 1e-14);
        assert!((pd.gravity_error.clone().unwrap() - g0 / (k + kp)).abs() < 1e-14);

        // PID: J s³ + (B + K_d) s² + (K + K_p) s + K_i; every pole a root of it, none left over.
        let pid = plant.close(JointLaw::Pid { kp, kd, ki }).unwrap();
        let chi = Poly::new(&[ki, k + kp, b + kd, j]);
        let den = pid.reference.den().scale(j / pid.reference.den().leading());
        for i in 0..4 {
            assert!((den.coeff(i) - chi.coeff(i)).abs() < 1e-14 * chi.coeff(i).abs().max(1.0));
        }
        assert_eq!(pid.modes.len(), 3);
        for m in &pid.modes {
            // |χ(p)| relative to the size of its terms at |p|.
            let scale = (0..4)
                .map(|i| chi.coeff(i).abs() * m.pole.norm().powi(i as i32))
                .sum::<f64>();
            assert!(chi.eval(m.pole).norm() < 1e-12 * scale);
            assert!(m.pole.re < 0.0);
        }
        // The integral removes both steady-state errors.
        assert!(pid.step_error.clone().unwrap().abs() < 1e-14);
        assert!(pid.gravity_error.clone().unwrap().abs() < 1e-14);
    }

    #[test]
    fn the_seed_plant_without_k_differs_only_by_the_stiffness() {
        let plant = JointPlant::new(&rpr3(), 2, &posture()).unwrap();
        let seed = plant.transfer_function_without_gravity_stiffness();
        assert_eq!(seed.den().coeff(0), 0.0);
        assert_eq!(
            plant.transfer_function().den().coeff(0),
            plant.gravity_stiffness
        );
        // Without K the seed's P loop has no step error; with it, K/(K + K_p).
        assert_eq!(seed.dc_gain(), Err(LtiError::PoleAtOrigin));
    }

    #[test]
    fn hold_step_of_a_pd_loop_is_the_hand_computed_second_order_response() {
        // J s² + K with PD, derivative on the measurement: Θ = K_p/(J s² + K_d s + K + K_p) R
        // + 1/(J s² + K_d s + K + K_p) D. Both have the shape y(t) = 1 − e^{−σt}(cos ω_d t +
        // (σ/ω_d) sin ω_d t) scaled by their DC gains K_p/(K + K_p) and 1/(K + K_p).
        let plant = JointPlant {
            joint: 0,
            posture: vec![0.0],
            inertia: 0.5,
            damping: 0.0,
            gravity_stiffness: 2.0,
            gravity_load: -0.3,
        };
        let (kp, kd, step) = (48.0, 4.0, 0.1);
        let pred = plant.hold_step(JointLaw::Pd { kp, kd }, step).unwrap();
        let (sigma, wn2) = (kd / (2.0 * 0.5), (2.0 + kp) / 0.5);
        let wd = (wn2 - sigma * sigma).sqrt();
        let shape =
            |t: f64| 1.0 - (-sigma * t).exp() * ((wd * t).cos() + sigma / wd * (wd * t).sin());
        for k in 0..=100 {
            let t = k as f64 * 0.01;
            // D = −g0 = +0.3 N m adds to K_p r.
            let want = (step * kp + 0.3) / (2.0 + kp) * shape(t);
            // The exact propagation is accurate to ~1e-15 on unit-sized responses (transfer.rs).
            assert!((pred.deviation(t).unwrap() - want).abs() < 1e-12, "t = {t}");
        }
        // ∫|h| of 1/(J s² + K_d s + K + K_p): the impulse response e^{−σt} sin(ω_d t)/(J ω_d)
        // changes sign every π/ω_d and its lobes shrink by r = e^{−σπ/ω_d}, so the step response's
        // total variation is (1/(K + K_p)) (1 + r)/(1 − r).
        let r = (-sigma * PI / wd).exp();
        let l1 = (1.0 + r) / (1.0 - r) / (2.0 + kp);
        // The grid (a hundredth of the fastest time constant) and the e^-10 tail: 1e-3 relative.
        assert!(
            (pred.load_l1_norm - l1).abs() < 1e-3 * l1,
            "{} vs {l1}",
            pred.load_l1_norm
        );
    }

    #[test]
    fn the_gravity_remainder_is_the_second_order_term_of_g() {
        let model = rpr3();
        let plant = JointPlant::new(&model, 2, &posture()).unwrap();
        // g3 = −m g c sin θ: over ±0.2 rad the remainder is ½ |g''| δ² = ½ m g c |sin θ| δ² up to
        // the third-order term |g'''| δ³/6 = m g c |cos θ| δ³/6 ≈ 1.3e-4 N m.
        let mgc = M3 * STANDARD_GRAVITY * C3;
        let r = plant.gravity_remainder(&model, -0.2, 0.2);
        let second = 0.5 * mgc * posture()[2].sin().abs() * 0.04;
        assert!((r - second).abs() < 2e-4, "{r} vs {second}");
    }

    #[test]
    fn bad_inputs_are_errors() {
        let model = rpr3();
        assert_eq!(
            JointPlant::new(&model, 3, &posture()),
            Err(JointModelError::NoSuchJoint { joint: 3, dof: 3 })
        );
        assert_eq!(
            JointPlant::new(&model, 0, &[0.0]),
            Err(JointModelError::PostureLength { got: 1, dof: 3 })
        );
        assert!(matches!(
            JointPlant::new(&model, 0, &[0.0, f64::NAN, 0.0]),
            Err(JointModelError::PostureNotFinite { index: 1, .. })
        ));
        let plant = JointPlant::new(&model, 2, &posture()).unwrap();
        assert_eq!(
            plant
                .close(JointLaw::Pid {
                    kp: 1.0,
                    kd: 0.1,
                    ki: 0.0
                })
                .unwrap_err(),
            JointModelError::PidWithoutIntegral
        );
        assert!(matches!(
            plant.close(JointLaw::P { kp: f64::INFINITY }),
            Err(JointModelError::GainNotFinite { name: "kp", .. })
        ));
    }
}
