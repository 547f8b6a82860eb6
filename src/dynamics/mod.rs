//! Generic rigid-body dynamics over (Model, Data), and the [`Dynamics`] trait shared with the
//! closed-form models.

pub mod aba;
pub mod armature;
pub mod coriolis;
pub mod crba;
pub mod derivatives;
pub mod energy;
pub mod forward;
pub mod ft;
pub mod generic;
pub mod opspace;
pub mod projection;
pub mod regressor;
pub mod rnea;
pub mod traits;

pub use aba::aba;
pub use armature::WithArmature;
pub use coriolis::coriolis_matrix;
pub use crba::crba;
pub use derivatives::{forward_dynamics_derivatives, rnea_derivatives, DerivativeWorkspace};
// Data and the spatial algebra live in the multibody core; the algorithms' callers find them here.
pub use crate::multibody::{spatial, Data};
pub use energy::{kinetic_energy, potential_energy, total_energy};
pub use forward::forward_dynamics;
pub use generic::GenericDynamics;
pub use rnea::{bias_velocity, gravity, rnea, rnea_with};
pub use traits::{check_scale, Dynamics, DynamicsError, ModelKind};
