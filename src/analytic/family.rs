//! Which closed-form robot a model is: chosen once, by its URDF name ([`Family::of`], the one
//! place robot names are matched), and then carried as a [`Family`] value. Each family's file
//! holds its formulas; the dispatchers in [`super`] (closed_form, closed_form_ik, singularities,
//! det_jv_closed_form, dh_table) go through this value.
//!
//! The name only says which formulas to try. Each capability then checks the model's structure
//! as it needs, as before: the dynamics check every element the formulas assume
//! ([`super::structure::Structure`]); the kinematics check the number of joints and measure the
//! lengths from the model by forward kinematics, and every IK solution is verified by forward
//! kinematics before it is returned.

use super::{pendulum1, planar2, rpr3, scara3};
use crate::dynamics::{Dynamics, DynamicsError};
use crate::kinematics::dh::DhTable;
use crate::kinematics::ik::IkError;
use crate::kinematics::singularity::SingularCondition;
use crate::multibody::Model;
use nalgebra::Vector3;

/// armlab's robots that have closed forms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Family {
    /// The planar two-link arm (`planar2`, revolute–revolute in the x-z plane).
    Planar2,
    /// The SCARA arm (`scara3`, revolute–revolute–prismatic, vertical axes).
    Scara3,
    /// Seed 002's R-P-R arm (`rpr3`).
    Rpr3,
    /// The one-link pendulum (`pendulum1`).
    Pendulum1,
}

impl Family {
    /// Every family, in the order messages list them.
    pub const ALL: [Family; 4] = [
        Family::Planar2,
        Family::Scara3,
        Family::Rpr3,
        Family::Pendulum1,
    ];

    /// The URDF `<robot name>` of the family.
    pub fn name(self) -> &'static str {
        match self {
            Family::Planar2 => "planar2",
            Family::Scara3 => "scara3",
            Family::Rpr3 => "rpr3",
            Family::Pendulum1 => "pendulum1",
        }
    }

    /// The family called `name`, if any.
    pub fn from_name(name: &str) -> Option<Family> {
        Family::ALL.into_iter().find(|f| f.name() == name)
    }

    /// The family `model` claims by its name (its structure is checked by each capability).
    pub fn of(model: &Model) -> Option<Family> {
        Family::from_name(&model.name)
    }

    /// The closed-form dynamics of `model`, an error if its structure differs from the one the
    /// formulas were derived for.
    pub fn dynamics(self, model: &Model) -> Result<Box<dyn Dynamics>, DynamicsError> {
        match self {
            Family::Planar2 => planar2::dynamics(model),
            Family::Scara3 => scara3::dynamics(model),
            Family::Rpr3 => rpr3::dynamics(model),
            Family::Pendulum1 => pendulum1::dynamics(model),
        }
    }

    /// The closed-form position kinematics, for the families that have them.
    pub fn kinematics(self) -> Option<&'static dyn ClosedFormKinematics> {
        match self {
            Family::Planar2 => Some(&planar2::Kinematics),
            Family::Scara3 => Some(&scara3::Kinematics),
            Family::Rpr3 => Some(&rpr3::Kinematics),
            Family::Pendulum1 => None,
        }
    }
}

/// What a family with closed-form position kinematics provides (its ee position task: IK, the
/// singular sets of J_v, and the seed's DH table).
pub trait ClosedFormKinematics: Sync {
    /// Every IK branch for the ee position `target`, before the joint limits are applied; an
    /// error when no configuration reaches it.
    fn ik_branches(&self, model: &Model, target: &Vector3<f64>) -> Result<Vec<Vec<f64>>, IkError>;
    /// The singular conditions: det J_v = 0 exactly on their union.
    fn singular_conditions(&self, model: &Model) -> Result<Vec<SingularCondition>, IkError>;
    /// det J_v, derived by hand.
    fn det_jv(&self, model: &Model, q: &[f64]) -> Result<f64, IkError>;
    /// The seed's DH table, in armlab's joint conventions.
    fn dh_table(&self) -> DhTable;
}

/// "a, b and c".
pub(crate) fn listed(names: &[&str]) -> String {
    match names {
        [] => String::new(),
        [one] => one.to_string(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_lists_read_as_before() {
        for f in Family::ALL {
            assert_eq!(Family::from_name(f.name()), Some(f));
        }
        assert_eq!(Family::from_name("ur5"), None);
        assert_eq!(
            listed(&["planar2", "scara3", "rpr3"]),
            "planar2, scara3 and rpr3"
        );
        assert_eq!(listed(&["planar2"]), "planar2");
    }
}
