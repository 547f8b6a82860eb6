//! pendulum1: one revolute joint about −y, q = 0 hanging straight down (seed 001 assignment 8).
//!
//! Derivation. With the COM at (0, ·, −lc) in the link frame it sits at lc (sin q, −cos q) in the
//! (x, z) plane, so T = ½ (I_c + m lc²) q̇² and U = −m g lc cos q:
//!   M = I_c + m lc² (= I about the joint, 0.3),  C = 0,  g = m g lc sin q (= G sin q, G = 2.943),
//!   and the viscous friction F q̇ (F = 0.1).
//!
//! This file holds pendulum1's closed form: the dynamics only (its IK and singular sets are not
//! derived; DLS IK serves it).

use super::closed::{ClosedForm, Lagrangian};
use super::structure::Structure;
use crate::dynamics::{Dynamics, DynamicsError};
use crate::multibody::{JointKind, Model};
use nalgebra::Rotation3;

/// Parameters of the pendulum closed form (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct Pendulum1Params {
    /// Mass of the link, kg.
    pub m: f64,
    /// Distance from the pivot down to the COM at q = 0.
    pub lc: f64,
    /// Inertia about the COM, about the joint axis.
    pub i_c: f64,
    /// Gravity magnitude (acts along −z).
    pub g: f64,
    /// Viscous friction F_v of the joint, N m s/rad.
    pub friction: [f64; 1],
}

impl Pendulum1Params {
    /// Reads the parameters from a model, checking that it is built as the formula assumes; a
    /// [`DynamicsError::Unsupported`] names the first element that is not.
    pub fn from_model(model: &Model) -> Result<Self, DynamicsError> {
        let s = Structure::new(model, "pendulum1");
        s.serial_chain(&[JointKind::Revolute])?;
        s.axis(0, [0.0, -1.0, 0.0])?;
        s.rotation(0, &Rotation3::identity(), "identity")?;
        // The COM on the link's z axis (q = 0 hangs down); a y offset lies along the axis.
        s.com_zero(0, &[0])?;
        let g = s.vertical_gravity()?;
        let b = &model.bodies[0].inertia;
        Ok(Self {
            m: b.mass,
            lc: -b.com.z,
            i_c: b.inertia_com[(1, 1)],
            g,
            friction: s.friction(),
        })
    }

    /// Inertia about the joint, I.
    pub fn inertia_about_joint(&self) -> f64 {
        self.i_c + self.m * self.lc * self.lc
    }

    /// Gravity torque amplitude G = m g lc.
    pub fn gravity_amplitude(&self) -> f64 {
        self.m * self.g * self.lc
    }
}

impl Lagrangian<1> for Pendulum1Params {
    fn mass(&self, _q: &[f64; 1]) -> [[f64; 1]; 1] {
        [[self.inertia_about_joint()]]
    }
    fn coriolis(&self, _q: &[f64; 1], _qd: &[f64; 1]) -> [[f64; 1]; 1] {
        [[0.0]]
    }
    fn bias(&self, _q: &[f64; 1], _qd: &[f64; 1]) -> [f64; 1] {
        [0.0]
    }
    fn gravity(&self, q: &[f64; 1]) -> [f64; 1] {
        [self.gravity_amplitude() * q[0].sin()]
    }
    fn friction(&self) -> &[f64; 1] {
        &self.friction
    }
    fn scaled(&self, s: f64, l: f64) -> Self {
        Self {
            m: self.m * s,
            lc: self.lc * l,
            i_c: self.i_c * (s * l * l),
            g: self.g,
            friction: self.friction,
        }
    }
}

/// The closed-form dynamics, after checking the model's structure.
pub fn dynamics(model: &Model) -> Result<Box<dyn Dynamics>, DynamicsError> {
    Ok(Box::new(ClosedForm::new(
        "pendulum1",
        Pendulum1Params::from_model(model)?,
    )))
}
