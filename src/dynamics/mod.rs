//! Generic rigid-body dynamics over (Model, Data), and the [`Dynamics`] trait shared with the
//! closed-form models.

pub mod coriolis;
pub mod crba;
pub mod data;
pub mod energy;
pub mod forward;
pub mod generic;
pub mod opspace;
pub mod regressor;
pub mod rnea;
pub mod spatial;
pub mod traits;

pub use coriolis::coriolis_matrix;
pub use crba::crba;
pub use data::Data;
pub use energy::{kinetic_energy, potential_energy, total_energy};
pub use forward::forward_dynamics;
pub use generic::GenericDynamics;
pub use rnea::{bias_velocity, gravity, rnea, rnea_with};
pub use traits::{check_scale, Dynamics, DynamicsError, ModelKind};
