//! Closed-form Lagrangian models (placeholder until the models branch lands).
use crate::dynamics::{Dynamics, DynamicsError};
use crate::robot::Model;

pub fn closed_form(model: &Model) -> Result<Box<dyn Dynamics>, DynamicsError> {
    Err(DynamicsError::Unsupported(format!(
        "no closed-form model for robot '{}'",
        model.name
    )))
}
