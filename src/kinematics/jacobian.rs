//! Geometric Jacobian of a frame origin: 6×n, world axes, linear rows first (the CLI contract).

use super::fk::{forward_kinematics, frame_pose};
use crate::multibody::Data;
use crate::multibody::Model;
use nalgebra::{DMatrix, Vector3};

/// Geometric Jacobian of `frame`'s origin after [`forward_kinematics`]: ẋ = J q̇ with ẋ = (v, ω).
pub fn frame_jacobian_at(model: &Model, data: &Data, frame: usize, out: &mut DMatrix<f64>) {
    let n = model.dof();
    debug_assert_eq!(out.shape(), (6, n));
    out.fill(0.0);
    let p = frame_pose(model, data, frame).translation.vector;
    if let Some(b) = model.frames[frame].body {
        for &j in &model.chains[b] {
            let s = &data.motion_subspace[j];
            let v = s.point_velocity(&p);
            for r in 0..3 {
                out[(r, j)] = v[r];
                out[(r + 3, j)] = s.angular[r];
            }
        }
    }
}

/// Adds J_pᵀ f to `tau` (one per joint): the joint torques of a force `force` on `body` at the
/// point `point`, both in the model's base axes, after [`forward_kinematics`]. J_p is the
/// position Jacobian of that point of the body, so tauᵀ q̇ is the force's power.
pub fn add_point_force_torques(
    model: &Model,
    data: &Data,
    body: usize,
    point: &Vector3<f64>,
    force: &Vector3<f64>,
    tau: &mut [f64],
) {
    for &j in &model.chains[body] {
        tau[j] += data.motion_subspace[j].point_velocity(point).dot(force);
    }
}

/// Geometric Jacobian of `frame`'s origin at configuration `q`.
pub fn frame_jacobian(model: &Model, data: &mut Data, q: &[f64], frame: usize) -> DMatrix<f64> {
    forward_kinematics(model, data, q);
    let mut j = DMatrix::zeros(6, model.dof());
    frame_jacobian_at(model, data, frame, &mut j);
    j
}

/// J̇ q̇ of `frame`'s origin (linear then angular): the ee acceleration at q̈ = 0, with the
/// classical (not spatial) linear part, i.e. d/dt(J q̇) at q̈ = 0.
pub fn frame_jacobian_dot_times_qd(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    frame: usize,
) -> nalgebra::Vector6<f64> {
    forward_kinematics(model, data, q);
    frame_jacobian_dot_times_qd_at(model, data, qd, frame)
}

/// [`frame_jacobian_dot_times_qd`] after [`forward_kinematics`] at the same q (no second FK).
pub fn frame_jacobian_dot_times_qd_at(
    model: &Model,
    data: &Data,
    qd: &[f64],
    frame: usize,
) -> nalgebra::Vector6<f64> {
    let mut out = nalgebra::Vector6::zeros();
    let Some(b) = model.frames[frame].body else {
        return out;
    };
    let p = frame_pose(model, data, frame).translation.vector;
    // Propagate the spatial velocity and the velocity-product acceleration along the chain.
    let mut v = crate::multibody::spatial::Motion::zero();
    let mut a = crate::multibody::spatial::Motion::zero();
    for &j in &model.chains[b] {
        let sq = data.motion_subspace[j].scale(qd[j]);
        v = v.add(&sq);
        a = a.add(&v.cross(&sq));
    }
    // Classical acceleration of the point p fixed in the body: a_O + α × p + ω × ṗ.
    let w = v.angular;
    let pdot: Vector3<f64> = v.point_velocity(&p);
    let lin = a.linear + a.angular.cross(&p) + w.cross(&pdot);
    for r in 0..3 {
        out[r] = lin[r];
        out[r + 3] = a.angular[r];
    }
    out
}
