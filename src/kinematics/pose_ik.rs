//! Damped-least-squares IK for a full ee pose (position and orientation), for any model with at
//! least six joints: Levenberg–Marquardt on the 6-D error e = (p_d − p, log(R_d Rᵀ)) with the
//! geometric Jacobian (whose angular rows map q̇ to ω, and d/dt log(R_d Rᵀ) = −ω near the goal),
//! the damping, the joint limits (active set) and the restarts of `kinematics::levenberg_marquardt`,
//! as [`super::ik::dls_ik`]. Position in m and angle in rad are weighed alike (an arm of ~1 m).

use super::ik::{DlsOptions, IkError};
use super::levenberg_marquardt::{lm_attempt, restart_configuration};
use super::{forward_kinematics, frame_pose};
use crate::multibody::Data;
use crate::multibody::Model;
use nalgebra::{DVector, UnitQuaternion, Vector3};

/// The 6-D pose error of the ee at q towards (p_d, R_d), world = base frame.
fn pose_error(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    p_d: &Vector3<f64>,
    r_d: &UnitQuaternion<f64>,
) -> DVector<f64> {
    forward_kinematics(model, data, q);
    let pose = frame_pose(model, data, model.ee_frame);
    let ep = p_d - pose.translation.vector;
    let er = (r_d * pose.rotation.inverse()).scaled_axis();
    DVector::from_column_slice(&[ep.x, ep.y, ep.z, er.x, er.y, er.z])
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
        let mut error = |data: &mut Data, q: &[f64]| pose_error(model, data, q, p_d, r_d);
        match lm_attempt(model, &start, options, 6, &mut error) {
            Ok(q) => return Ok(q),
            Err(stall) => best = best.min(stall.residual),
        }
    }
    Err(IkError::Unreachable {
        reason: format!(
            "damped least squares on the pose stalled {best:.3e} (m and rad) from the target (out of reach, outside the joint limits, or a local minimum)"
        ),
    })
}
