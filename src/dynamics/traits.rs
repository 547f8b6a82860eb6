//! The one interface every dynamic model offers, closed-form or generic, so that controllers and the
//! analytic plant can take either: M(q) q̈ + C(q, q̇) q̇ + g(q) + F_v q̇ = τ.

use nalgebra::{DMatrix, DVector};

/// Which implementation a model is, or is asked to be: the one model-kind type, read by serde
/// (`plant.model`, `controller.model.kind`) and by clap (`armlab model --model`). Written
/// `closed_form` or `generic`; `closed-form` and `urdf` are accepted as aliases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// Hand-derived Lagrangian model of one of armlab's robots (src/analytic).
    #[serde(alias = "closed-form")]
    #[value(name = "closed_form", alias = "closed-form")]
    ClosedForm,
    /// Generic algorithms (RNEA, CRBA, ...) over a URDF model.
    #[serde(alias = "urdf")]
    #[value(alias = "urdf")]
    Generic,
}

impl ModelKind {
    /// The name as scene files write it.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::ClosedForm => "closed_form",
            ModelKind::Generic => "generic",
        }
    }
}

/// Errors from building or scaling a dynamic model.
#[derive(Debug, thiserror::Error)]
pub enum DynamicsError {
    /// The model cannot be built or scaled as asked (the message says why).
    #[error("{0}")]
    Unsupported(String),
    /// A scale factor that is not finite and positive.
    #[error("{what} must be finite and > 0, got {value}")]
    BadScale {
        /// Which quantity the factor scales.
        what: &'static str,
        /// The factor given.
        value: f64,
    },
}

/// A robot's joint-space dynamics. Methods take `&mut self` because generic models reuse a
/// workspace; outputs are written into caller-owned buffers of the right size (no allocation).
pub trait Dynamics: Send {
    /// Robot name (URDF `<robot name>`).
    fn name(&self) -> &str;
    /// Closed-form or generic.
    fn kind(&self) -> ModelKind;
    /// Number of generalized coordinates.
    fn dof(&self) -> usize;
    /// Joint-space inertia matrix M(q) (n × n).
    fn mass_matrix(&mut self, q: &[f64], out: &mut DMatrix<f64>);
    /// Coriolis/centrifugal matrix C(q, q̇) with Ṁ − 2C skew-symmetric.
    fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], out: &mut DMatrix<f64>);
    /// c = C(q, q̇) q̇.
    fn coriolis_vector(&mut self, q: &[f64], qd: &[f64], out: &mut DVector<f64>);
    /// Gravity torques g(q).
    fn gravity(&mut self, q: &[f64], out: &mut DVector<f64>);
    /// Viscous friction coefficients F_v (diagonal), one per joint.
    fn friction(&self) -> &[f64];
    /// τ = M q̈ + c + g + F_v q̇.
    fn inverse_dynamics(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut DVector<f64>);
    /// q̈ = M⁻¹(τ − c − g − F_v q̇); false if M is not positive definite at q.
    fn forward_dynamics(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        out: &mut DVector<f64>,
    ) -> bool;
    /// The same kind of model with every mass and inertia × `mass_scale` and every length ×
    /// `length_scale` (inertias also × its square): the perturbed internal models of docs/design.md.
    fn scaled(
        &self,
        mass_scale: f64,
        length_scale: f64,
    ) -> Result<Box<dyn Dynamics>, DynamicsError>;
    /// A boxed copy.
    fn boxed_clone(&self) -> Box<dyn Dynamics>;
}

/// Checks a scale factor.
pub fn check_scale(what: &'static str, value: f64) -> Result<(), DynamicsError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(DynamicsError::BadScale { what, value })
    }
}
