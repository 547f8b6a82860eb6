//! Mechanical energy of the robot, for energy-drift checks of the plants.

use super::{crba, Data};
use crate::kinematics::forward_kinematics;
use crate::multibody::Model;
use nalgebra::{DVector, Point3};

/// Potential energy V(q) = −Σ m_i g·c_i (zero at the base origin), J.
pub fn potential_energy(model: &Model, q: &[f64]) -> f64 {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q);
    model
        .bodies
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let c = data.body_pose[i] * Point3::from(b.inertia.com);
            -b.inertia.mass * model.gravity.dot(&c.coords)
        })
        .sum()
}

/// Kinetic energy ½ q̇ᵀ M(q) q̇, J.
pub fn kinetic_energy(model: &Model, q: &[f64], qd: &[f64]) -> f64 {
    let mut data = Data::new(model);
    crba(model, &mut data, q);
    let v = DVector::from_column_slice(qd);
    0.5 * v.dot(&(&data.mass_matrix * &v))
}

/// Total mechanical energy, J.
pub fn total_energy(model: &Model, q: &[f64], qd: &[f64]) -> f64 {
    kinetic_energy(model, q, qd) + potential_energy(model, q)
}
