//! From a scene's `[controller]` table to a controller: one arm per law (the laws' keys are
//! their config types; scene loading has checked them).

use std::sync::Arc;

use crate::control::{Controller, ZeroTorque};
use crate::robot::Model;
use crate::scene::{ControllerKind, Scene, SceneError};

/// Builds the scene's controller for `model` (the true robot with gravity in its base frame, as
/// [`super::prepare`] leaves it; the law builds its own internal model from `[controller.model]`).
pub fn build_controller(
    scene: &Scene,
    model: &Arc<Model>,
) -> Result<Box<dyn Controller>, SceneError> {
    let c = &scene.controller;
    match c.kind {
        ControllerKind::None => Ok(Box::new(ZeroTorque)),
        // Scene loading has run the table's check (tau or schedule, exactly one).
        ControllerKind::Torque => Ok(c.torque.clone().unwrap_or_default().build()),
        ControllerKind::Pd
        | ControllerKind::Pid
        | ControllerKind::InertiaPd
        | ControllerKind::ComputedTorque => super::joint_laws::joint_space(scene, model),
        ControllerKind::AdaptiveMass => super::joint_laws::adaptive_mass(scene, model),
        ControllerKind::SlotineLi => super::joint_laws::slotine_li(scene, model),
        ControllerKind::OsPdGravity
        | ControllerKind::OsInverseDynamics
        | ControllerKind::Compliance
        | ControllerKind::Impedance
        | ControllerKind::Admittance
        | ControllerKind::Force
        | ControllerKind::ParallelForcePosition => {
            super::interaction::operational_space(scene, model)
        }
    }
}
