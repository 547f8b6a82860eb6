//! The theory's side of a cell: the margin and stable flag of the scene's closed loop linearised
//! about its equilibrium ([`crate::linearize`]), sampled at the control period with the sensors'
//! delays, as the run executes it.

use crate::linearize::{linearize, LinearizeError, LinearizeOptions, OperatingPoint};
use crate::scene::Scene;

/// What the linearised loop predicts for one cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// The largest |z| of the sampled loop's eigenvalues, or the largest real part (1/s) of the
    /// continuous loop's: the number the map's boundary is the level set of.
    pub margin: f64,
    /// Every eigenvalue has |z| < 1 when sampled, Re s < 0 otherwise.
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

/// The scene's predicted stability about its equilibrium (the loop that runs: sampled); the
/// error is linearize's (no equilibrium, a law that cannot be linearised: bad input).
pub fn predict(scene: &Scene) -> Result<Prediction, LinearizeError> {
    let l = linearize(
        scene,
        &LinearizeOptions {
            at: OperatingPoint::Equilibrium,
            plant: None,
        },
    )?;
    Ok(Prediction {
        margin: l.margin,
        stable: l.stable,
        sampled: l.sampled,
    })
}
