//! Recursive Newton–Euler inverse dynamics, world-frame form: τ = M(q) q̈ + C(q, q̇) q̇ + g(q).
//! Friction is not included here; [`crate::dynamics::Dynamics::inverse_dynamics`] adds F_v q̇.

use super::Data;
use crate::kinematics::forward_kinematics;
use crate::multibody::spatial::{rotate_symmetric, Force, Motion, SpatialInertia};
use crate::multibody::Model;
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
    rnea_passes(model, data, qd, qdd, gravity_on);
}

/// RNEA's two passes at the poses, subspaces and world inertias already in `data` (after
/// [`rnea_with`] or forward dynamics at the same q), for callers that evaluate another (q̇, q̈) at
/// the same configuration.
pub(crate) fn rnea_passes(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    qdd: &[f64],
    gravity_on: bool,
) {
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

/// Each listed body's own share of inverse dynamics without friction, scaled: column k of `out`
/// (n × `bodies.len()`) is `scales[k]` times the joint torque body `bodies[k]` alone needs to move
/// with (q̇, q̈) under gravity, τⱼ = Sⱼ · (I a + v ×* I v) for the joints j it hangs from, zero for
/// the others. With unit scales the columns add up to RNEA's τ; with scales 1/mᵦ they are the
/// mass regressor of the adaptive laws (τ linear in the masses).
///
/// Reads what [`rnea_with`] at the same (q, q̇) leaves in `data` (poses, subspaces, world inertias,
/// velocities) so that nothing is recomputed; overwrites `data.acceleration`.
pub(crate) fn body_torques_after_rnea(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    qdd: &[f64],
    bodies: &[usize],
    scales: &[f64],
    out: &mut nalgebra::DMatrix<f64>,
) {
    debug_assert_eq!(out.shape(), (model.dof(), bodies.len()));
    debug_assert_eq!(scales.len(), bodies.len());
    let base_acc = Motion::new(nalgebra::Vector3::zeros(), -model.gravity);
    for &i in &model.topological_order {
        let ap = match model.joints[i].parent {
            Some(p) => data.acceleration[p],
            None => base_acc,
        };
        let s = data.motion_subspace[i];
        let v = data.velocity[i];
        data.acceleration[i] = ap.add(&s.scale(qdd[i])).add(&v.cross(&s.scale(qd[i])));
    }
    out.as_mut_slice().fill(0.0);
    for (k, &b) in bodies.iter().enumerate() {
        let inertia = &data.inertia_world[b];
        let v = data.velocity[b];
        let mut f = inertia.apply(&data.acceleration[b]);
        f.add_assign(&v.cross_force(&inertia.apply(&v)));
        for &j in &model.chains[b] {
            out[(j, k)] = scales[k] * data.motion_subspace[j].dot(&f);
        }
    }
}

/// τ = M q̈ + C q̇ + g (no friction), into `data.tau`.
///
/// ```
/// use armlab::dynamics::{rnea, Data};
/// use armlab::robot::{load_urdf, LoadOptions};
///
/// let urdf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/planar2.urdf");
/// let model = load_urdf(&urdf, &LoadOptions::default()).unwrap();
/// let mut data = Data::new(&model);
/// // Stretched out horizontally at rest, the shoulder holds both 1 kg, 1 m rods: m g (L/2 + 3L/2).
/// rnea(&model, &mut data, &[0.0, 0.0], &[0.0, 0.0], &[0.0, 0.0]);
/// assert!((data.tau[0].abs() - 2.0 * 9.81).abs() < 1e-9);
/// ```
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
