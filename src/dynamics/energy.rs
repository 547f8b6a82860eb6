//! Mechanical energy of the robot, for energy-drift checks of the plants.

use super::{crba, Data, Dynamics};
use crate::kinematics::forward_kinematics;
use crate::multibody::Model;
use nalgebra::{DMatrix, DVector, Point3};

/// Potential energy V(q) = −Σ m_i g·c_i (zero at the base origin), J.
pub fn potential_energy(model: &Model, q: &[f64]) -> f64 {
    potential_energy_in(model, &mut Data::new(model), q)
}

/// [`potential_energy`] in a caller's workspace (no allocation; leaves the forward kinematics
/// of q in `data`).
pub fn potential_energy_in(model: &Model, data: &mut Data, q: &[f64]) -> f64 {
    forward_kinematics(model, data, q);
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

/// ½ q̇ᵀ M(q) q̇ with M from `dynamics` (so with its armature, if it has one), `m` an n × n
/// buffer (no allocation), J.
pub fn kinetic_energy_of(
    dynamics: &mut dyn Dynamics,
    q: &[f64],
    qd: &[f64],
    m: &mut DMatrix<f64>,
) -> f64 {
    dynamics.mass_matrix(q, m);
    let n = qd.len();
    let mut sum = 0.0;
    for c in 0..n {
        for r in 0..n {
            sum += qd[r] * m[(r, c)] * qd[c];
        }
    }
    0.5 * sum
}

/// Total mechanical energy, J.
pub fn total_energy(model: &Model, q: &[f64], qd: &[f64]) -> f64 {
    kinetic_energy(model, q, qd) + potential_energy(model, q)
}
