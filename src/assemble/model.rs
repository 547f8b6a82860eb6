//! The one decision "closed form or generic", with the mass/length scaling: used by the analytic
//! plant (`plant.model`), every internal model (`[controller.model]`) and `armlab model --model`.

use std::sync::Arc;

use nalgebra::Vector3;

use crate::dynamics::{Dynamics, DynamicsError, GenericDynamics, ModelKind};
use crate::multibody::{Model, STANDARD_GRAVITY};
/// Why the asked-for model cannot be built.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The closed forms assume gravity along the base's −z.
    #[error("the closed-form models assume gravity along the base's −z; a tilted robot.base_rpy needs \"generic\"")]
    Tilted,
    /// No closed form for this robot (or its structure differs from the one the form assumes).
    #[error("{0}")]
    NoClosedForm(DynamicsError),
    /// The scaled copy could not be made.
    #[error("{0}")]
    Scale(DynamicsError),
}

/// True when the model's gravity is not along its base's −z (a tilted `robot.base_rpy`).
pub fn tilted(model: &Model) -> bool {
    (model.gravity - Vector3::new(0.0, 0.0, -STANDARD_GRAVITY)).norm() > 1e-12
}

/// The dynamics of `model`: the implementation asked for, or (`None`) the closed form where one
/// exists and gravity is along the base's −z, else the generic algorithms; then scaled by
/// `mass_scale` and `length_scale` (no copy at 1, 1).
pub fn dynamics_for(
    model: &Arc<Model>,
    kind: Option<ModelKind>,
    mass_scale: f64,
    length_scale: f64,
) -> Result<Box<dyn Dynamics>, ModelError> {
    let generic = || Box::new(GenericDynamics::new(model.clone())) as Box<dyn Dynamics>;
    let exact = match kind {
        Some(ModelKind::Generic) => generic(),
        Some(ModelKind::ClosedForm) if tilted(model) => return Err(ModelError::Tilted),
        Some(ModelKind::ClosedForm) => {
            crate::analytic::closed_form(model).map_err(ModelError::NoClosedForm)?
        }
        None if tilted(model) => generic(),
        None => crate::analytic::closed_form(model).unwrap_or_else(|_| generic()),
    };
    if mass_scale == 1.0 && length_scale == 1.0 {
        return Ok(exact);
    }
    exact
        .scaled(mass_scale, length_scale)
        .map_err(ModelError::Scale)
}

/// `dynamics` with the drives' armature on M's diagonal (`robot.actuators.armature`), or as is
/// without one.
pub fn with_armature(
    dynamics: Box<dyn Dynamics>,
    armature: Option<&[f64]>,
) -> Result<Box<dyn Dynamics>, DynamicsError> {
    match armature {
        Some(a) => Ok(Box::new(crate::dynamics::WithArmature::new(dynamics, a)?)),
        None => Ok(dynamics),
    }
}
