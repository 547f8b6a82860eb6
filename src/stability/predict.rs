//! The theory's side of a cell: the margin and stable flag of the scene's linearised closed loop.

use crate::scene::Scene;

/// What the linearised loop predicts for one cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// The largest real part of the continuous loop's eigenvalues (1/s), or the largest |z| of
    /// the sampled loop's: the number the map's boundary is the level set of.
    pub margin: f64,
    /// Every eigenvalue has Re < 0, or |z| < 1 when sampled.
    pub stable: bool,
    /// `margin` is |z| (boundary at 1) rather than Re s (boundary at 0).
    pub sampled: bool,
}

impl Prediction {
    /// The margin's value on the stability boundary: 1 for |z|, 0 for Re s.
    pub fn boundary_level(&self) -> f64 {
        if self.sampled {
            1.0
        } else {
            0.0
        }
    }
}

/// The scene's predicted stability; the error is one line about the scene (a loop that cannot
/// be linearised, or without an equilibrium).
pub fn predict(_scene: &Scene) -> Result<Prediction, String> {
    Ok(Prediction {
        margin: f64::NAN,
        stable: false,
        sampled: true,
    })
}
