//! The Coriolis matrix C(q, q̇) with Ṁ − 2C skew-symmetric and C q̇ = c, from the factorisation
//! C = Σ_i J_iᵀ (I_i J̇_i + B(I_i, v_i) J_i), B = ½[(v×*) I − I (v×) + ((I v)×̄*)]
//! (Echeandia & Wensing 2021; Pinocchio's computeCoriolisMatrix uses the same idea).

use super::Data;
use crate::kinematics::forward_kinematics;
use crate::multibody::spatial::{
    force_cross_bar_matrix, force_cross_matrix, motion_cross_matrix, Motion,
};
use crate::multibody::Model;
/// C(q, q̇) into `data.coriolis`.
pub fn coriolis_matrix(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) {
    forward_kinematics(model, data, q);
    super::rnea::update_world_inertias(model, data);
    for &i in &model.topological_order {
        let vp = match model.joints[i].parent {
            Some(p) => data.velocity[p],
            None => Motion::zero(),
        };
        let v = vp.add(&data.motion_subspace[i].scale(qd[i]));
        data.velocity[i] = v;
        data.motion_subspace_dot[i] = v.cross(&data.motion_subspace[i]);
    }
    data.coriolis.fill(0.0);
    for i in 0..model.dof() {
        let inertia = data.inertia_world[i].matrix();
        let v = data.velocity[i];
        let h = data.inertia_world[i].apply(&v);
        let b = 0.5
            * (force_cross_matrix(&v) * inertia - inertia * motion_cross_matrix(&v)
                + force_cross_bar_matrix(&h));
        let chain = &model.chains[i];
        for &k in chain {
            let w = inertia * data.motion_subspace_dot[k].to_vector()
                + b * data.motion_subspace[k].to_vector();
            for &j in chain {
                data.coriolis[(j, k)] += data.motion_subspace[j].to_vector().dot(&w);
            }
        }
    }
}
