//! Inverse kinematics of the ee position: damped least squares for any URDF, and the generic half
//! of the closed forms (joint limits, duplicates, the check by forward kinematics). Each robot's
//! closed-form branches are in its file in [`crate::analytic`].
//!
//! The closed forms take their lengths from the model itself (measured by forward kinematics at a
//! few probe configurations), so they also serve scaled internal models; every solution is checked
//! by forward kinematics before it is returned ([`checked_branches`]), so a model whose layout
//! differs from the robot its name claims is reported as [`IkError::NoClosedForm`] instead of
//! giving wrong angles.

use super::levenberg_marquardt::{lm_attempt, restart_configuration};
use crate::kinematics::ee_position;
use crate::multibody::Data;
use crate::multibody::{Joint, JointKind, Model};
use nalgebra::{DVector, Vector3};
use std::f64::consts::PI;

/// Why IK failed. Messages are one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    /// No joint vector reaches the target (out of reach, or every branch outside the joint limits).
    #[error("target unreachable: {reason}")]
    Unreachable {
        /// What made the target unreachable.
        reason: String,
    },
    /// The robot has no closed-form solver, or the model differs from the robot its name claims.
    #[error("no closed-form IK for robot '{robot}': {reason}")]
    NoClosedForm {
        /// Name of the robot.
        robot: String,
        /// What does not match.
        reason: String,
    },
    /// The numerical solver ran out of iterations.
    #[error("IK did not converge in {iterations} iterations: residual {residual:.3e} m")]
    NotConverged {
        /// Error norm left at the end (m for the position IK).
        residual: f64,
        /// Iterations spent.
        iterations: usize,
    },
    /// Wrong-sized or non-finite input.
    #[error("bad IK input: {reason}")]
    BadInput {
        /// What is wrong with the input.
        reason: String,
    },
}

/// Joint values that differ by less than this (rad or m) are the same solution; branches meet at
/// singular configurations and their closed forms then agree to rounding (~1e-15), far below it.
const DEDUP_TOL: f64 = 1e-9;
/// Slack on joint limits: a solution exactly on a limit must not be lost to rounding.
pub(crate) const LIMIT_TOL: f64 = 1e-12;
/// A closed-form solution must reproduce the target this well through forward kinematics; the
/// formulas are exact, so only rounding (~1e-15 m) remains on a correctly identified robot.
const ROUND_TRIP_TOL: f64 = 1e-9;

/// The angle of `value` (rad) moved by whole turns into the joint's limits, if possible; prismatic
/// values are only checked. Continuous joints take the angle in (−π, π].
pub fn fit_to_limits(joint: &Joint, value: f64) -> Option<f64> {
    let inside = |v: f64| v >= joint.lower - LIMIT_TOL && v <= joint.upper + LIMIT_TOL;
    let clamp = |v: f64| v.clamp(joint.lower, joint.upper);
    match joint.kind {
        JointKind::Prismatic => inside(value).then(|| clamp(value)),
        JointKind::Revolute if joint.continuous || !joint.lower.is_finite() => {
            Some(value.sin().atan2(value.cos()))
        }
        JointKind::Revolute => {
            if inside(value) {
                return Some(clamp(value));
            }
            // Whole turns towards the limit interval, nearest first.
            let k_lo = ((joint.lower - value) / (2.0 * PI)).ceil();
            let k_hi = ((joint.upper - value) / (2.0 * PI)).floor();
            if !(k_lo.is_finite() && k_hi.is_finite()) || k_lo > k_hi {
                return None;
            }
            let k = if k_lo > 0.0 { k_lo } else { k_hi };
            let v = value + 2.0 * PI * k;
            inside(v).then(|| clamp(v))
        }
    }
}

/// A length or angle for a message: 6 decimals at most, trailing zeros dropped, so that values
/// measured from the model (0.19999999999999996) read as the user wrote them (0.2).
pub(crate) fn num(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// Refuses a target that is not three finite numbers.
pub fn finite_target(target: &Vector3<f64>) -> Result<(), IkError> {
    if target.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(IkError::BadInput {
            reason: format!(
                "target ({}, {}, {}) must be three finite numbers",
                target.x, target.y, target.z
            ),
        })
    }
}

/// NoClosedForm unless the model has `n` joints.
pub(crate) fn expect_dof(model: &Model, n: usize) -> Result<(), IkError> {
    if model.dof() == n {
        Ok(())
    } else {
        Err(IkError::NoClosedForm {
            robot: model.name.clone(),
            reason: format!("expected {n} joints, the model has {}", model.dof()),
        })
    }
}

/// Keeps the branches inside the joint limits (angles moved by whole turns where needed), drops
/// duplicates (branches that meet at a singular configuration) and records why branches fell.
fn admit(model: &Model, raw: &[Vec<f64>]) -> (Vec<Vec<f64>>, Vec<String>) {
    let mut out: Vec<Vec<f64>> = Vec::new();
    let mut dropped = Vec::new();
    'branch: for q in raw {
        let mut fitted = Vec::with_capacity(q.len());
        for (joint, &v) in model.joints.iter().zip(q) {
            match fit_to_limits(joint, v) {
                Some(f) => fitted.push(f),
                None => {
                    dropped.push(format!(
                        "{} = {v:.4} outside [{}, {}]",
                        joint.name,
                        num(joint.lower),
                        num(joint.upper)
                    ));
                    continue 'branch;
                }
            }
        }
        let duplicate = out.iter().any(|s| same_configuration(model, s, &fitted));
        if !duplicate {
            out.push(fitted);
        }
    }
    (out, dropped)
}

/// Whether two joint vectors are one configuration: every joint value equal within
/// [`DEDUP_TOL`], revolute angles modulo 2π (θ = π and θ = −π are one pose, and the branches of a
/// closed form meet there with opposite signs, e.g. rpr3's θ3 = ±π at the lowest tool height).
fn same_configuration(model: &Model, a: &[f64], b: &[f64]) -> bool {
    model
        .joints
        .iter()
        .zip(a.iter().zip(b))
        .all(|(joint, (x, y))| {
            let d = (x - y).abs();
            match joint.kind {
                JointKind::Revolute => {
                    let wrapped = d.rem_euclid(2.0 * PI);
                    wrapped.min(2.0 * PI - wrapped) < DEDUP_TOL
                }
                JointKind::Prismatic => d < DEDUP_TOL,
            }
        })
}

fn all_dropped(dropped: &[String]) -> IkError {
    IkError::Unreachable {
        reason: format!(
            "every closed-form branch violates a joint limit ({})",
            dropped.join("; ")
        ),
    }
}

/// The closed-form branches `raw` of a robot's family (see [`crate::analytic::closed_form_ik`])
/// kept inside the joint limits and without duplicates, each verified by forward kinematics: a
/// solution that misses the target means the model's layout is not the one its name claims.
pub fn checked_branches(
    model: &Model,
    target: &Vector3<f64>,
    raw: &[Vec<f64>],
) -> Result<Vec<Vec<f64>>, IkError> {
    let (solutions, dropped) = admit(model, raw);
    if solutions.is_empty() {
        return Err(all_dropped(&dropped));
    }
    let mut data = Data::new(model);
    for q in &solutions {
        let miss = (ee_position(model, &mut data, q) - target).norm();
        if miss.is_nan() || miss > ROUND_TRIP_TOL {
            return Err(IkError::NoClosedForm {
                robot: model.name.clone(),
                reason: format!(
                    "the model's layout differs from armlab's {} (a closed-form solution misses the target by {miss:.3e} m)",
                    model.name
                ),
            });
        }
    }
    Ok(solutions)
}

/// Options of [`dls_ik`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DlsOptions {
    /// Largest number of iterations of each attempt.
    pub max_iterations: usize,
    /// Stop when |target − ee| ≤ this (m).
    pub tolerance: f64,
    /// Initial damping λ (m); adapted Levenberg–Marquardt style (÷10 on success, ×10 on failure).
    pub damping: f64,
    /// Largest joint step per iteration (rad or m, infinity norm).
    pub max_step: f64,
    /// Further attempts from deterministic, spread-out configurations when the first stalls (a
    /// local minimum held by a joint limit, e.g. rpr3's slide on the wrong θ3 branch).
    pub restarts: usize,
}

impl Default for DlsOptions {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            tolerance: 1e-12,
            damping: 1e-2,
            max_step: 0.5,
            restarts: 8,
        }
    }
}

/// Damped-least-squares (Levenberg–Marquardt, `kinematics::levenberg_marquardt`) position IK for any
/// model: Δq = (JᵀJ + λ²I)⁻¹ Jᵀ e with J the 3×n linear ee Jacobian and λ adapted (÷10 after a
/// step that reduces |e|, ×10 otherwise). Directions the ee cannot move in (y for a planar arm in x-z) are zero rows of J and
/// so have no influence on Δq; the damping keeps the system solvable at singular configurations.
/// Joint limits: joints whose range spans a full turn wrap around; the others are clamped, and a
/// joint held on its limit is removed from the step (active set) so the others keep moving.
/// If the attempt from `q_init` fails, up to `options.restarts` more start from configurations
/// spread over the joint ranges. Returns the joint vector; Unreachable when every attempt stalls
/// away from the target (the reason gives the smallest residual and any joint held on a limit);
/// NotConverged when iterations run out.
pub fn dls_ik(
    model: &Model,
    target: &Vector3<f64>,
    q_init: &[f64],
    options: &DlsOptions,
) -> Result<Vec<f64>, IkError> {
    finite_target(target)?;
    let n = model.dof();
    if q_init.len() != n {
        return Err(IkError::BadInput {
            reason: format!(
                "q_init has {} values, robot '{}' has {n} joints",
                q_init.len(),
                model.name
            ),
        });
    }
    if !q_init.iter().all(|v| v.is_finite()) {
        return Err(IkError::BadInput {
            reason: "q_init must be finite".into(),
        });
    }
    let mut best: Option<(f64, IkError)> = None;
    for attempt in 0..=options.restarts {
        let start = if attempt == 0 {
            q_init.to_vec()
        } else {
            restart_configuration(model, attempt)
        };
        match dls_attempt(model, target, &start, options) {
            Ok(q) => return Ok(q),
            Err((residual, e)) => {
                if best.as_ref().is_none_or(|(r, _)| residual < *r) {
                    best = Some((residual, e));
                }
            }
        }
    }
    Err(best.map(|(_, e)| e).unwrap_or(IkError::NotConverged {
        residual: f64::INFINITY,
        iterations: 0,
    }))
}

/// One LM run from `q_init` on the position error; on failure the residual and the error.
fn dls_attempt(
    model: &Model,
    target: &Vector3<f64>,
    q_init: &[f64],
    options: &DlsOptions,
) -> Result<Vec<f64>, (f64, IkError)> {
    let mut error = |data: &mut Data, q: &[f64]| {
        DVector::from_column_slice((target - ee_position(model, data, q)).as_slice())
    };
    lm_attempt(model, q_init, options, 3, &mut error).map_err(|stall| {
        let err = stall.residual;
        if stall.exhausted {
            return (
                err,
                IkError::NotConverged {
                    residual: err,
                    iterations: stall.iterations,
                },
            );
        }
        let at_limits: Vec<&str> = stall
            .held
            .iter()
            .map(|&i| model.joints[i].name.as_str())
            .collect();
        let limits = if at_limits.is_empty() {
            String::new()
        } else {
            format!(", with {} held at a joint limit", at_limits.join(", "))
        };
        (
            err,
            IkError::Unreachable {
                reason: format!(
                    "damped least squares stalled {err:.3e} m from the target after {} iterations{limits} (out of reach, outside the joint limits, or a singular/limit-bound local minimum)",
                    stall.iterations
                ),
            },
        )
    })
}
