//! From a scene's `[controller]` table to a controller: the constructor of the law the scene
//! resolved at load time (scene loading has checked its keys).

use std::sync::Arc;

use crate::control::Controller;
use crate::multibody::Model;
use crate::scene::{Scene, SceneError};

/// Builds the scene's controller for `model` (the true robot with gravity in its base frame, as
/// [`super::prepare`] leaves it; the law builds its own internal model from `[controller.model]`).
pub fn build_controller(
    scene: &Scene,
    model: &Arc<Model>,
) -> Result<Box<dyn Controller>, SceneError> {
    scene.law.build(scene, model)
}
