//! Composite-rigid-body algorithm, world-frame form: M_ij = S_iᵀ (I^c_i S_j) for j an ancestor of i.

use super::spatial::SpatialInertia;
use super::Data;
use crate::kinematics::forward_kinematics;
use crate::robot::Model;

/// The joint-space inertia matrix M(q), into `data.mass_matrix` (both triangles).
pub fn crba(model: &Model, data: &mut Data, q: &[f64]) {
    forward_kinematics(model, data, q);
    super::rnea::update_world_inertias(model, data);
    for i in 0..model.dof() {
        data.composite[i] = data.inertia_world[i];
    }
    // Children before parents: accumulate subtree inertias.
    for &i in model.topological_order.iter().rev() {
        if let Some(p) = model.joints[i].parent {
            let c: SpatialInertia = data.composite[i];
            data.composite[p] = data.composite[p].combined(&c);
        }
    }
    data.mass_matrix.fill(0.0);
    for i in 0..model.dof() {
        let f = data.composite[i].apply(&data.motion_subspace[i]);
        // Walk up the ancestors of i (its own entry included).
        let mut j = Some(i);
        while let Some(k) = j {
            let v = data.motion_subspace[k].dot(&f);
            data.mass_matrix[(i, k)] = v;
            data.mass_matrix[(k, i)] = v;
            j = model.joints[k].parent;
        }
    }
}
