//! From a scene's `[controller]` table to a controller: the one place that knows every law's keys.

use super::{ConstantTorque, Controller, TorqueSchedule, ZeroTorque};
use crate::robot::Model;
use crate::scene::{ControllerKind, Scene, SceneError};
use std::sync::Arc;

/// Builds the scene's controller for `model` (the true robot; the law builds its own internal
/// model from `[controller.model]`).
pub fn build_controller(
    scene: &Scene,
    model: &Arc<Model>,
) -> Result<Box<dyn Controller>, SceneError> {
    if let Some(law) = super::interaction_build::build_interaction_controller(scene, model)? {
        return Ok(law);
    }
    let c = &scene.controller;
    match c.kind {
        ControllerKind::None => Ok(Box::new(ZeroTorque)),
        ControllerKind::Torque => match (&c.tau, &c.schedule) {
            (Some(tau), None) => Ok(Box::new(ConstantTorque { tau: tau.clone() })),
            (None, Some(rows)) => Ok(Box::new(TorqueSchedule { rows: rows.clone() })),
            _ => Err(scene.error(
                "controller",
                "kind \"torque\" takes exactly one of `tau` or `schedule`",
            )),
        },
        ControllerKind::Pd
        | ControllerKind::Pid
        | ControllerKind::InertiaPd
        | ControllerKind::ComputedTorque => super::joint_space::from_scene(scene, model),
        ControllerKind::AdaptiveMass => super::adaptive::from_scene(scene, model),
        ControllerKind::SlotineLi => super::slotine_li::from_scene(scene, model),
        other => Err(scene.error(
            "controller.kind",
            format!("the \"{other}\" controller is not available in this build yet"),
        )),
    }
}
