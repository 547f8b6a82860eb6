//! Damped-least-squares IK for a full ee pose (position and orientation), for any model with at
//! least six joints: Levenberg–Marquardt on the 6-D error e = (p_d − p, log(R_d Rᵀ)) with the
//! geometric Jacobian (whose angular rows map q̇ to ω, and d/dt log(R_d Rᵀ) = −ω near the goal),
//! the damping adapted as in [`super::ik::dls_ik`]. Position in m and angle in rad are weighed
//! alike (an arm of ~1 m). Joint limits are enforced by projection; restarts as in `dls_ik`.

use super::ik::{project_to_limits, restart_configuration, DlsOptions, IkError};
use super::{forward_kinematics, frame_jacobian_at, frame_pose};
use crate::multibody::Data;
use crate::robot::Model;
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3, Vector6};

const MAX_DAMPING: f64 = 1e6;
const MIN_DAMPING: f64 = 1e-12;

/// The 6-D pose error of the ee at q towards (p_d, R_d), world = base frame.
fn pose_error(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    p_d: &Vector3<f64>,
    r_d: &UnitQuaternion<f64>,
) -> Vector6<f64> {
    forward_kinematics(model, data, q);
    let pose = frame_pose(model, data, model.ee_frame);
    let ep = p_d - pose.translation.vector;
    let er = (r_d * pose.rotation.inverse()).scaled_axis();
    Vector6::new(ep.x, ep.y, ep.z, er.x, er.y, er.z)
}

/// Joint values that put the ee at position `p_d` with orientation `r_d` (base frame), within
/// `options.tolerance` on the 6-D error norm. Unreachable when every attempt stalls.
pub fn dls_pose_ik(
    model: &Model,
    p_d: &Vector3<f64>,
    r_d: &UnitQuaternion<f64>,
    q_init: &[f64],
    options: &DlsOptions,
) -> Result<Vec<f64>, IkError> {
    let n = model.dof();
    if n < 6 {
        return Err(IkError::BadInput {
            reason: format!(
                "robot '{}' has {n} joints: a full pose (6 constraints) needs at least 6",
                model.name
            ),
        });
    }
    if q_init.len() != n || !q_init.iter().all(|v| v.is_finite()) {
        return Err(IkError::BadInput {
            reason: format!("q_init must be {n} finite values"),
        });
    }
    if !p_d.iter().all(|v| v.is_finite()) {
        return Err(IkError::BadInput {
            reason: "the target position must be finite".into(),
        });
    }
    let mut best = f64::INFINITY;
    for attempt in 0..=options.restarts {
        let start = if attempt == 0 {
            q_init.to_vec()
        } else {
            restart_configuration(model, attempt)
        };
        match attempt_from(model, p_d, r_d, &start, options) {
            Ok(q) => return Ok(q),
            Err(residual) => best = best.min(residual),
        }
    }
    Err(IkError::Unreachable {
        reason: format!(
            "damped least squares on the pose stalled {best:.3e} (m and rad) from the target (out of reach, outside the joint limits, or a local minimum)"
        ),
    })
}

fn attempt_from(
    model: &Model,
    p_d: &Vector3<f64>,
    r_d: &UnitQuaternion<f64>,
    q_init: &[f64],
    options: &DlsOptions,
) -> Result<Vec<f64>, f64> {
    let n = model.dof();
    let mut data = Data::new(model);
    let mut q = q_init.to_vec();
    project_to_limits(model, &mut q);
    let mut e = pose_error(model, &mut data, &q, p_d, r_d);
    let mut err = e.norm();
    let mut lambda = options.damping.max(MIN_DAMPING);
    let mut jac = DMatrix::zeros(6, n);
    for _ in 0..options.max_iterations {
        if err <= options.tolerance {
            return Ok(q);
        }
        forward_kinematics(model, &mut data, &q);
        frame_jacobian_at(model, &data, model.ee_frame, &mut jac);
        let grad = jac.transpose() * DVector::from_column_slice(e.as_slice());
        let jtj = jac.transpose() * &jac;
        let mut improved = false;
        while lambda <= MAX_DAMPING {
            let a = &jtj + DMatrix::identity(n, n) * (lambda * lambda);
            let Some(chol) = a.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let mut step = chol.solve(&grad);
            let big = step.amax();
            if big > options.max_step {
                step *= options.max_step / big;
            }
            let mut q_new: Vec<f64> = q.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            project_to_limits(model, &mut q_new);
            let e_new = pose_error(model, &mut data, &q_new, p_d, r_d);
            let err_new = e_new.norm();
            if err_new < err * (1.0 - 1e-14) {
                q = q_new;
                e = e_new;
                err = err_new;
                lambda = (lambda * 0.1).max(MIN_DAMPING);
                improved = true;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            return if err <= options.tolerance {
                Ok(q)
            } else {
                Err(err)
            };
        }
    }
    if err <= options.tolerance {
        Ok(q)
    } else {
        Err(err)
    }
}
