//! [`Dynamics`] by the generic algorithms on a URDF [`Model`].

use super::traits::{check_scale, Dynamics, DynamicsError, ModelKind};
use super::{bias_velocity, coriolis_matrix, crba, gravity, rnea, Data};
use crate::multibody::Model;
use nalgebra::{DMatrix, DVector};
use std::sync::Arc;

/// A URDF model with its workspace.
#[derive(Debug, Clone)]
pub struct GenericDynamics {
    model: Arc<Model>,
    data: Data,
    friction: Vec<f64>,
}

impl GenericDynamics {
    /// The generic dynamics of `model`, its friction F_v taken from the joints' URDF damping.
    pub fn new(model: Arc<Model>) -> Self {
        let data = Data::new(&model);
        let friction = model.damping();
        Self {
            model,
            data,
            friction,
        }
    }

    /// The URDF model the algorithms run on.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The workspace after the last call (poses, velocities, ...).
    pub fn data(&self) -> &Data {
        &self.data
    }
}

impl Dynamics for GenericDynamics {
    fn name(&self) -> &str {
        &self.model.name
    }
    fn kind(&self) -> ModelKind {
        ModelKind::Generic
    }
    fn dof(&self) -> usize {
        self.model.dof()
    }
    fn mass_matrix(&mut self, q: &[f64], out: &mut DMatrix<f64>) {
        crba(&self.model, &mut self.data, q);
        out.copy_from(&self.data.mass_matrix);
    }
    fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], out: &mut DMatrix<f64>) {
        coriolis_matrix(&self.model, &mut self.data, q, qd);
        out.copy_from(&self.data.coriolis);
    }
    fn coriolis_vector(&mut self, q: &[f64], qd: &[f64], out: &mut DVector<f64>) {
        bias_velocity(&self.model, &mut self.data, q, qd);
        out.copy_from(&self.data.tau);
    }
    fn gravity(&mut self, q: &[f64], out: &mut DVector<f64>) {
        gravity(&self.model, &mut self.data, q);
        out.copy_from(&self.data.tau);
    }
    fn friction(&self) -> &[f64] {
        &self.friction
    }
    fn inverse_dynamics(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut DVector<f64>) {
        rnea(&self.model, &mut self.data, q, qd, qdd);
        for i in 0..out.len() {
            out[i] = self.data.tau[i] + self.friction[i] * qd[i];
        }
    }
    fn forward_dynamics(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        out: &mut DVector<f64>,
    ) -> bool {
        // The articulated-body algorithm: on every benchmarked arm it is faster than CRBA +
        // Cholesky (README, *Speed*), and it needs no mass matrix.
        super::aba(&self.model, &mut self.data, q, qd, tau, out)
    }
    fn scaled(
        &self,
        mass_scale: f64,
        length_scale: f64,
    ) -> Result<Box<dyn Dynamics>, DynamicsError> {
        check_scale("mass_scale", mass_scale)?;
        check_scale("length_scale", length_scale)?;
        Ok(Box::new(GenericDynamics::new(Arc::new(
            self.model.scaled(mass_scale, length_scale),
        ))))
    }
    fn boxed_clone(&self) -> Box<dyn Dynamics> {
        Box::new(self.clone())
    }
}
