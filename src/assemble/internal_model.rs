//! The controller's internal model from `[controller.model]`: which implementation (closed form or
//! generic algorithms on the URDF) and how wrong it is (`mass_scale`, `length_scale`).
//!
//! The true robot is the scene's URDF; the internal model is that robot with every mass and
//! inertia × `mass_scale` and every length × `length_scale`, so that a test can predict the
//! consequences of the error from the same two numbers.

use super::model::{dynamics_for, with_armature, ModelError};
use crate::dynamics::Dynamics;
use crate::multibody::Model;
use crate::scene::{ModelConfig, Scene, SceneError};
use std::sync::Arc;

/// The internal model's dynamics: closed form where one exists (or asked for), else generic;
/// scaled as `[controller.model]` says, with `robot.actuators.armature` on M's diagonal when
/// `[controller.model] armature = true`.
pub fn internal_dynamics(
    scene: &Scene,
    model: &Arc<Model>,
) -> Result<Box<dyn Dynamics>, SceneError> {
    let config = &scene.controller.model;
    let dynamics = dynamics_from(config, model).map_err(|(key, msg)| scene.error(key, msg))?;
    let armature = scene
        .robot
        .actuators
        .armature
        .as_deref()
        .filter(|_| config.armature);
    with_armature(dynamics, armature)
        .map_err(|e| scene.error("robot.actuators.armature", e.to_string()))
}

/// [`internal_dynamics`] without a scene: errors are (key, message).
pub fn dynamics_from(
    config: &ModelConfig,
    model: &Arc<Model>,
) -> Result<Box<dyn Dynamics>, (&'static str, String)> {
    dynamics_for(model, config.kind, config.mass_scale, config.length_scale).map_err(|e| {
        let key = match e {
            ModelError::Scale(_) => "controller.model",
            ModelError::Tilted | ModelError::NoClosedForm(_) => "controller.model.kind",
        };
        (key, e.to_string())
    })
}

/// The internal model as a robot description (for the laws that need per-link parameters or a
/// regressor): the URDF model with `[controller.model]`'s scales applied. Its dynamics equal
/// [`internal_dynamics`] (closed forms and generic algorithms agree, verification ladder step 1).
/// Scene loading has checked both scales are > 0.
pub fn internal_robot(scene: &Scene, model: &Model) -> Result<Model, SceneError> {
    let c = &scene.controller.model;
    Ok(model.scaled(c.mass_scale, c.length_scale))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::ModelKind;

    use nalgebra::{DMatrix, DVector};

    fn planar2() -> Arc<Model> {
        crate::testing::robot("planar2")
    }

    #[test]
    fn scales_multiply_the_gravity_torque() {
        // g is linear in the masses and, at fixed angles, in the lengths: g̃ = s_m s_l g.
        let model = planar2();
        let config = |m, l| ModelConfig {
            kind: Some(ModelKind::Generic),
            mass_scale: m,
            length_scale: l,
            armature: false,
        };
        let q = [0.4, -0.9];
        let mut g = DVector::zeros(2);
        let mut g_scaled = DVector::zeros(2);
        dynamics_from(&config(1.0, 1.0), &model)
            .unwrap()
            .gravity(&q, &mut g);
        dynamics_from(&config(1.3, 0.8), &model)
            .unwrap()
            .gravity(&q, &mut g_scaled);
        // Round-off only (a handful of products of unit-size numbers).
        assert!((g_scaled - g * (1.3 * 0.8)).norm() < 1e-12);
        // And M scales by s_m s_l².
        let mut m = DMatrix::zeros(2, 2);
        let mut m_scaled = DMatrix::zeros(2, 2);
        dynamics_from(&config(1.0, 1.0), &model)
            .unwrap()
            .mass_matrix(&q, &mut m);
        dynamics_from(&config(1.3, 0.8), &model)
            .unwrap()
            .mass_matrix(&q, &mut m_scaled);
        assert!((m_scaled - m * (1.3 * 0.64)).norm() < 1e-12);
    }

    #[test]
    fn closed_form_and_generic_internal_models_agree() {
        // Verification ladder step 1 carried through the scales: both implementations of the
        // same perturbed robot give the same M and g (1e-12: round-off of O(1) sums).
        let model = planar2();
        let config = |kind| ModelConfig {
            kind: Some(kind),
            mass_scale: 1.3,
            length_scale: 0.8,
            armature: false,
        };
        let mut closed = dynamics_from(&config(ModelKind::ClosedForm), &model).unwrap();
        let mut generic = dynamics_from(&config(ModelKind::Generic), &model).unwrap();
        assert_eq!(closed.kind(), crate::dynamics::ModelKind::ClosedForm);
        let q = [0.4, -0.9];
        let (mut m1, mut m2) = (DMatrix::zeros(2, 2), DMatrix::zeros(2, 2));
        let (mut g1, mut g2) = (DVector::zeros(2), DVector::zeros(2));
        closed.mass_matrix(&q, &mut m1);
        generic.mass_matrix(&q, &mut m2);
        closed.gravity(&q, &mut g1);
        generic.gravity(&q, &mut g2);
        assert!((m1 - m2).amax() < 1e-12 && (g1 - g2).amax() < 1e-12);
        // The default is the closed form where one exists.
        let d = dynamics_from(&ModelConfig::default(), &model).unwrap();
        assert_eq!(d.kind(), crate::dynamics::ModelKind::ClosedForm);
        let bad = ModelConfig {
            mass_scale: -1.0,
            ..ModelConfig::default()
        };
        let err = dynamics_from(&bad, &model).err().unwrap();
        assert_eq!(err.0, "controller.model");
    }
}
