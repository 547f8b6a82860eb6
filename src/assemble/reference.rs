//! The reference a scene describes, from its start, mapped to joints where a joint-space law
//! follows a Cartesian reference.

use super::{BuildError, Prepared};
use crate::reference::Reference;
use crate::scene::{ReferenceUse, Scene, SceneError, Space};

/// The scene's reference, starting from `start` (q0 for a joint-space reference, the initial
/// ee position for a Cartesian one); errors name the scene's file.
pub fn build_reference(scene: &Scene, start: &[f64]) -> Result<Box<dyn Reference>, SceneError> {
    crate::reference::from_config(&scene.reference, start)
        .map_err(|e| scene.error(e.key, e.message))
}

/// The reference the controller sees: the scene's, from its start, with the tool orientation
/// path a Cartesian reference writes (slerped from the controller's orientation target), mapped
/// to joints where [`maps_reference_to_joints`].
pub fn build_controller_reference(
    scene: &Scene,
    prepared: &Prepared,
) -> Result<Box<dyn Reference>, BuildError> {
    let reference = scene_reference(scene, prepared)?;
    joint_reference(scene, prepared, reference)
}

/// The scene's reference as written, in `reference.space`, with the tool orientation path a
/// Cartesian reference writes (slerped from the controller's orientation target): what a law
/// that is not the scene's own receives.
pub fn scene_reference(
    scene: &Scene,
    prepared: &Prepared,
) -> Result<Box<dyn Reference>, BuildError> {
    let start = reference_start(scene, prepared);
    if scene.reference.has_orientation() {
        let start_rotation = super::interaction::orientation_target(scene, &prepared.model)?;
        Ok(
            crate::reference::pose_from_config(&scene.reference, &start, &start_rotation)
                .map_err(|e| scene.error(e.key, e.message))?,
        )
    } else {
        Ok(build_reference(scene, &start)?)
    }
}

/// The reference's start: q0 in joint space, the initial ee position in Cartesian space.
pub fn reference_start(scene: &Scene, prepared: &Prepared) -> Vec<f64> {
    match scene.reference.space {
        Space::Joint => scene.robot.q0.clone(),
        Space::Cartesian => {
            let mut data = crate::multibody::Data::new(&prepared.model);
            prepared
                .ee_world(&mut data, &scene.robot.q0)
                .as_slice()
                .to_vec()
        }
    }
}

/// True when a joint-space law gets a Cartesian reference, which is then mapped to joints
/// through IK ([`crate::reference::JointMap`]).
pub fn maps_reference_to_joints(scene: &Scene) -> bool {
    scene.reference_use() == ReferenceUse::CartesianViaIk
}

/// The reference the controller sees: mapped to joints where [`maps_reference_to_joints`].
pub fn joint_reference(
    scene: &Scene,
    prepared: &Prepared,
    reference: Box<dyn Reference>,
) -> Result<Box<dyn Reference>, BuildError> {
    if !maps_reference_to_joints(scene) {
        return Ok(reference);
    }
    let map = crate::reference::JointMap::new(
        reference,
        prepared.model.clone(),
        prepared.base,
        &scene.robot.q0,
        scene.plant.dt,
        scene.plant.duration,
    )
    .map_err(|e| match e {
        // Already names its key (plant.duration).
        crate::reference::JointMapError::TooLarge(i) => {
            BuildError::BadInput(scene.error(i.key, i.message))
        }
        e => BuildError::BadInput(scene.error("reference", e.to_string())),
    })?;
    Ok(Box::new(map))
}
