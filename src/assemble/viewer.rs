//! What a recording shows besides the run itself: the scene's text and the scale of its
//! contact arrows, both known before the first step.

use crate::multibody::{Model, STANDARD_GRAVITY};
use crate::record::ForceArrows;
use crate::scene::Scene;

/// Bounds on the arrows' reference force when it comes from the robot's weight, N: a heavy
/// arm's weight would shrink a press of a few newtons to nothing, a toy arm's would make every
/// touch a full-length arrow.
const WEIGHT_REFERENCE_BOUNDS: (f64, f64) = (1.0, 20.0);

/// The contact arrows' scale: the desired force of a force law, else the robot's weight (within
/// `WEIGHT_REFERENCE_BOUNDS`).
pub fn force_arrows(scene: &Scene, model: &Model) -> ForceArrows {
    let desired = scene.controller.fd.filter(|f| f.is_finite() && *f > 0.0);
    let weight = STANDARD_GRAVITY * model.bodies.iter().map(|b| b.inertia.mass).sum::<f64>();
    let (lo, hi) = WEIGHT_REFERENCE_BOUNDS;
    let reference = desired.unwrap_or_else(|| {
        if weight.is_finite() {
            weight.clamp(lo, hi)
        } else {
            hi
        }
    });
    ForceArrows { reference }
}

/// The scene's name, description and set-up as Markdown, for the recording's text view.
pub fn scene_markdown(scene: &Scene, model: &Model, plant: &str) -> String {
    let mut text = format!("## {}\n\n", scene.name);
    if let Some(d) = &scene.description {
        text.push_str(d.trim());
        text.push_str("\n\n");
    }
    text.push_str(&format!(
        "robot `{}` ({} joints), plant `{plant}`, controller `{}`, {} s at dt = {} s",
        model.name,
        model.dof(),
        scene.controller.kind,
        scene.plant.duration,
        scene.plant.dt
    ));
    text
}
