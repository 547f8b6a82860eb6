//! The joint-torque regressor: τ = Y(q, q̇, q̈) θ, linear in the inertial parameters of every body
//! and in the joints' viscous friction.
//!
//! Parameter convention, per body i (10 each, bodies in model order), then one friction term per
//! joint: πᵢ = (m, m c_x, m c_y, m c_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz), where c is the centre
//! of mass in the BODY frame and I the rotational inertia about the BODY-FRAME ORIGIN (not the COM)
//! in body axes, I = I_C + m (cᵀc 𝟙 − c cᵀ); θ = (π₁, …, π_nb, F_v1, …, F_vn). About the origin,
//! a body's spatial inertia is linear in πᵢ, which is what makes τ linear in θ.
//!
//! Slotine–Li form: Y(q, q̇, q̇_r, q̈_r) θ = M q̈_r + C(q, q̇) q̇_r + g + F_v q̇_r with C the
//! factorisation of src/dynamics/coriolis.rs, C = Σ Jᵢᵀ (Iᵢ J̇ᵢ + B(Iᵢ, vᵢ) Jᵢ),
//! B(I, v) u = ½ [v ×* (I u) − I (v × u) + u ×* (I v)] (Christoffel-consistent, Ṁ − 2C skew).
//! Per body this is the wrench fᵢ = Iᵢ aᵢ + ½ [vᵢ ×* (Iᵢ uᵢ) − Iᵢ (vᵢ × uᵢ) + uᵢ ×* (Iᵢ vᵢ)] with
//! vᵢ = Jᵢ q̇, uᵢ = Jᵢ q̇_r, aᵢ = Jᵢ q̈_r + J̇ᵢ q̇_r − a_g, and τⱼ = Σ_{i ⪰ j} Sⱼ · fᵢ; with q̇_r = q̇
//! it is the Newton–Euler wrench Iᵢ aᵢ + vᵢ ×* Iᵢ vᵢ, so the plain regressor is the special case.
//! Every motion vector is taken to body i's frame (about its origin, in its axes), where Iᵢ is a
//! linear function of πᵢ; power pairings are frame-independent, so τ is unchanged.

use super::Data;
use crate::kinematics::forward_kinematics;
use crate::multibody::spatial::{skew, Motion};
use crate::multibody::Model;
use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, Vector3};

/// Parameters per body.
pub const PARAMS_PER_BODY: usize = 10;

type Matrix6x10 = SMatrix<f64, 6, 10>;

/// Number of regressor columns: 10 per body plus one friction column per joint.
pub fn regressor_columns(model: &Model) -> usize {
    PARAMS_PER_BODY * model.bodies.len() + model.dof()
}

/// θ of the model: each body's πᵢ (module docs) then the joints' viscous friction.
pub fn inertial_parameters(model: &Model) -> DVector<f64> {
    let mut theta = DVector::zeros(regressor_columns(model));
    for (i, body) in model.bodies.iter().enumerate() {
        let inertia = &body.inertia;
        let mc = inertia.com * inertia.mass;
        let io = inertia.inertia_origin();
        let values = [
            inertia.mass,
            mc.x,
            mc.y,
            mc.z,
            io[(0, 0)],
            io[(0, 1)],
            io[(0, 2)],
            io[(1, 1)],
            io[(1, 2)],
            io[(2, 2)],
        ];
        for (k, v) in values.iter().enumerate() {
            theta[PARAMS_PER_BODY * i + k] = *v;
        }
    }
    let base = PARAMS_PER_BODY * model.bodies.len();
    for (j, joint) in model.joints.iter().enumerate() {
        theta[base + j] = joint.damping;
    }
    theta
}

/// Names of θ's entries, e.g. "link1.m", "link1.mcx", "link1.Ixx", "joint1.Fv".
pub fn parameter_names(model: &Model) -> Vec<String> {
    const P: [&str; PARAMS_PER_BODY] = [
        "m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz",
    ];
    let mut names: Vec<String> = model
        .bodies
        .iter()
        .flat_map(|b| P.iter().map(move |p| format!("{}.{p}", b.name)))
        .collect();
    names.extend(model.joints.iter().map(|j| format!("{}.Fv", j.name)));
    names
}

/// Ī ω = L(ω) (I_xx, I_xy, I_xz, I_yy, I_yz, I_zz).
fn inertia_times(w: &Vector3<f64>) -> SMatrix<f64, 3, 6> {
    SMatrix::<f64, 3, 6>::from_row_slice(&[
        w.x, w.y, w.z, 0.0, 0.0, 0.0, //
        0.0, w.x, 0.0, w.y, w.z, 0.0, //
        0.0, 0.0, w.x, 0.0, w.y, w.z,
    ])
}

/// K(x) with I x = K(x) π for a body-frame motion x = (ω, v) about the body origin:
/// (I x)_ang = Ī ω + mc × v, (I x)_lin = m v + ω × mc.
fn inertia_apply_matrix(x: &Motion) -> Matrix6x10 {
    let mut k = Matrix6x10::zeros();
    k.fixed_view_mut::<3, 3>(0, 1)
        .copy_from(&(-skew(&x.linear)));
    k.fixed_view_mut::<3, 6>(0, 4)
        .copy_from(&inertia_times(&x.angular));
    k.fixed_view_mut::<3, 1>(3, 0).copy_from(&x.linear);
    k.fixed_view_mut::<3, 3>(3, 1).copy_from(&skew(&x.angular));
    k
}

/// The force cross product v ×* f as a 6×6 matrix acting on (angular, linear) forces.
fn force_cross(v: &Motion) -> nalgebra::Matrix6<f64> {
    let mut m = nalgebra::Matrix6::zeros();
    let w = skew(&v.angular);
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&skew(&v.linear));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
    m
}

/// A world motion (about the world origin) in the frame of a body at pose (R, p).
fn to_body(m: &Motion, r: &Matrix3<f64>, p: &Vector3<f64>) -> Motion {
    Motion::new(
        r.transpose() * m.angular,
        r.transpose() * m.point_velocity(p),
    )
}

/// Y(q, q̇, q̇_r, q̈_r) into `out` (n × [`regressor_columns`]): the Slotine–Li regressor, with
/// Y θ = M q̈_r + C(q, q̇) q̇_r + g + F_v q̇_r. `qd_r = qd`, `qdd_r = qdd` gives τ of inverse dynamics.
pub fn regressor_into(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qd_r: &[f64],
    qdd_r: &[f64],
    out: &mut DMatrix<f64>,
) {
    let n = model.dof();
    debug_assert_eq!(out.shape(), (n, regressor_columns(model)));
    forward_kinematics(model, data, q);
    out.fill(0.0);
    // Velocities v (actual) and u (reference) and the reference acceleration a, world frame.
    // data.velocity holds v, data.acceleration holds a, data.motion_subspace_dot holds u.
    let base_acc = Motion::new(Vector3::zeros(), -model.gravity);
    for &i in &model.topological_order {
        let (vp, up, ap) = match model.joints[i].parent {
            Some(p) => (
                data.velocity[p],
                data.motion_subspace_dot[p],
                data.acceleration[p],
            ),
            None => (Motion::zero(), Motion::zero(), base_acc),
        };
        let s = data.motion_subspace[i];
        let v = vp.add(&s.scale(qd[i]));
        let u = up.add(&s.scale(qd_r[i]));
        // J̇ᵢ q̇_r adds Ṡᵢ q̇_rᵢ with Ṡᵢ = vᵢ × Sᵢ (as in coriolis.rs).
        let a = ap.add(&s.scale(qdd_r[i])).add(&v.cross(&s).scale(qd_r[i]));
        data.velocity[i] = v;
        data.motion_subspace_dot[i] = u;
        data.acceleration[i] = a;
    }
    for i in 0..n {
        let pose = &data.body_pose[i];
        let r = *pose.rotation.to_rotation_matrix().matrix();
        let p = pose.translation.vector;
        let v = to_body(&data.velocity[i], &r, &p);
        let u = to_body(&data.motion_subspace_dot[i], &r, &p);
        let a = to_body(&data.acceleration[i], &r, &p);
        let a_eff = a.add(&v.cross(&u).scale(-0.5));
        let block: Matrix6x10 = inertia_apply_matrix(&a_eff)
            + (force_cross(&v) * inertia_apply_matrix(&u)
                + force_cross(&u) * inertia_apply_matrix(&v))
                * 0.5;
        for &j in &model.chains[i] {
            let sj = to_body(&data.motion_subspace[j], &r, &p).to_vector();
            let row = sj.transpose() * block;
            for k in 0..PARAMS_PER_BODY {
                out[(j, PARAMS_PER_BODY * i + k)] = row[k];
            }
        }
    }
    let base = PARAMS_PER_BODY * model.bodies.len();
    for j in 0..n {
        out[(j, base + j)] = qd_r[j];
    }
}

/// The joint-torque regressor: Y(q, q̇, q̈) θ = M q̈ + C q̇ + g + F_v q̇ (inverse dynamics).
pub fn regressor(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> DMatrix<f64> {
    let mut y = DMatrix::zeros(model.dof(), regressor_columns(model));
    regressor_into(model, data, q, qd, qd, qdd, &mut y);
    y
}

/// The Slotine–Li regressor: Y θ = M(q) q̈_r + C(q, q̇) q̇_r + g(q) + F_v q̇_r.
pub fn regressor_slotine_li(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qd_r: &[f64],
    qdd_r: &[f64],
) -> DMatrix<f64> {
    let mut y = DMatrix::zeros(model.dof(), regressor_columns(model));
    regressor_into(model, data, q, qd, qd_r, qdd_r, &mut y);
    y
}
