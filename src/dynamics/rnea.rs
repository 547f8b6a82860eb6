//! Recursive Newton–Euler inverse dynamics, world-frame form: τ = M(q) q̈ + C(q, q̇) q̇ + g(q).
//! Friction is not included here; [`crate::dynamics::Dynamics::inverse_dynamics`] adds F_v q̇.

use super::spatial::{rotate_symmetric, Force, Motion, SpatialInertia};
use super::Data;
use crate::kinematics::forward_kinematics;
use crate::robot::Model;

/// Updates the world-frame body inertias after forward kinematics.
pub(crate) fn update_world_inertias(model: &Model, data: &mut Data) {
    for i in 0..model.dof() {
        let pose = &data.body_pose[i];
        let local = &model.bodies[i].inertia;
        let r = pose.rotation.to_rotation_matrix().into_inner();
        data.inertia_world[i] = SpatialInertia::from_com(
            local.mass,
            &(r * local.com + pose.translation.vector),
            &rotate_symmetric(&r, &local.inertia_com),
        );
    }
}

/// Inverse dynamics without friction; the result is left in `data.tau`.
/// `gravity_on = false` drops the gravity term (used for c = C q̇ and M columns).
pub fn rnea_with(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    gravity_on: bool,
) {
    forward_kinematics(model, data, q);
    update_world_inertias(model, data);
    // The base accelerates upwards at −g instead of applying gravity to every body.
    let g = if gravity_on {
        -model.gravity
    } else {
        nalgebra::Vector3::zeros()
    };
    let base_acc = Motion::new(nalgebra::Vector3::zeros(), g);
    for &i in &model.topological_order {
        let (vp, ap) = match model.joints[i].parent {
            Some(p) => (data.velocity[p], data.acceleration[p]),
            None => (Motion::zero(), base_acc),
        };
        let s = data.motion_subspace[i];
        let sq = s.scale(qd[i]);
        let v = vp.add(&sq);
        let a = ap.add(&s.scale(qdd[i])).add(&v.cross(&sq));
        let inertia = &data.inertia_world[i];
        let h = inertia.apply(&v);
        let mut f = inertia.apply(&a);
        f.add_assign(&v.cross_force(&h));
        data.velocity[i] = v;
        data.acceleration[i] = a;
        data.force[i] = f;
    }
    for &i in model.topological_order.iter().rev() {
        data.tau[i] = data.motion_subspace[i].dot(&data.force[i]);
        if let Some(p) = model.joints[i].parent {
            let f: Force = data.force[i];
            data.force[p].add_assign(&f);
        }
    }
}

/// Each listed body's own share of inverse dynamics without friction: column k of `out`
/// (n × `bodies.len()`) is the joint torque body `bodies[k]` alone would need, had it the inertia
/// `inertias[bodies[k]]` (body frame), to move with (q̇, q̈) under gravity:
/// τⱼ = Sⱼ · (I a + v ×* I v) for the joints j it hangs from, zero for the others. With every
/// body at its own inertia the columns add up to RNEA's τ; at unit masses they are the mass
/// regressor of the adaptive laws (τ linear in the masses).
///
/// Reads the forward kinematics at q already in `data` (`body_pose`, `motion_subspace`, as left
/// by [`rnea_with`] or [`forward_kinematics`]); overwrites `data.velocity` and
/// `data.acceleration`.
pub(crate) fn body_torques_after_kinematics(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    qdd: &[f64],
    bodies: &[usize],
    inertias: &[crate::robot::Inertia],
    out: &mut nalgebra::DMatrix<f64>,
) {
    debug_assert_eq!(out.shape(), (model.dof(), bodies.len()));
    let base_acc = Motion::new(nalgebra::Vector3::zeros(), -model.gravity);
    for &i in &model.topological_order {
        let (vp, ap) = match model.joints[i].parent {
            Some(p) => (data.velocity[p], data.acceleration[p]),
            None => (Motion::zero(), base_acc),
        };
        let s = data.motion_subspace[i];
        let sq = s.scale(qd[i]);
        let v = vp.add(&sq);
        data.velocity[i] = v;
        data.acceleration[i] = ap.add(&s.scale(qdd[i])).add(&v.cross(&sq));
    }
    out.as_mut_slice().fill(0.0);
    for (k, &b) in bodies.iter().enumerate() {
        let pose = &data.body_pose[b];
        let local = &inertias[b];
        let r = pose.rotation.to_rotation_matrix();
        let inertia = SpatialInertia::from_com(
            local.mass,
            &(pose * nalgebra::Point3::from(local.com)).coords,
            &(r.matrix() * local.inertia_com * r.matrix().transpose()),
        );
        let v = data.velocity[b];
        let mut f = inertia.apply(&data.acceleration[b]);
        f.add_assign(&v.cross_force(&inertia.apply(&v)));
        for &j in &data.chains[b] {
            out[(j, k)] = data.motion_subspace[j].dot(&f);
        }
    }
}

/// τ = M q̈ + C q̇ + g (no friction), into `data.tau`.
pub fn rnea(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64]) {
    rnea_with(model, data, q, qd, qdd, true);
}

/// g(q), into `data.tau`.
pub fn gravity(model: &Model, data: &mut Data, q: &[f64]) {
    let n = model.dof();
    // A zero slice without allocation for the common small robots.
    const Z: [f64; 16] = [0.0; 16];
    if n <= 16 {
        rnea_with(model, data, q, &Z[..n], &Z[..n], true);
    } else {
        let z = vec![0.0; n];
        rnea_with(model, data, q, &z, &z, true);
    }
}

/// c + g = RNEA(q, q̇, 0), into `data.tau`.
pub fn bias_and_gravity(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) {
    let n = model.dof();
    const Z: [f64; 16] = [0.0; 16];
    if n <= 16 {
        rnea_with(model, data, q, qd, &Z[..n], true);
    } else {
        let z = vec![0.0; n];
        rnea_with(model, data, q, qd, &z, true);
    }
}

/// c = C(q, q̇) q̇, into `data.tau`.
pub fn bias_velocity(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) {
    let n = model.dof();
    const Z: [f64; 16] = [0.0; 16];
    if n <= 16 {
        rnea_with(model, data, q, qd, &Z[..n], false);
    } else {
        let z = vec![0.0; n];
        rnea_with(model, data, q, qd, &z, false);
    }
}
