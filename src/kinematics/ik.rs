//! Inverse kinematics of the ee position: damped least squares for any URDF, and the generic half
//! of the closed forms (joint limits, duplicates, the check by forward kinematics). Each robot's
//! closed-form branches are in its file in [`crate::analytic`].
//!
//! The closed forms take their lengths from the model itself (measured by forward kinematics at a
//! few probe configurations), so they also serve scaled internal models; every solution is checked
//! by forward kinematics before it is returned ([`checked_branches`]), so a model whose layout
//! differs from the robot its name claims is reported as [`IkError::NoClosedForm`] instead of
//! giving wrong angles.

use crate::kinematics::{ee_position, forward_kinematics, frame_jacobian_at};
use crate::multibody::Data;
use crate::robot::{Joint, JointKind, Model};
use nalgebra::{DMatrix, DVector, Vector3};
use std::f64::consts::PI;

/// Why IK failed. Messages are one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    #[error("target unreachable: {reason}")]
    Unreachable { reason: String },
    #[error("no closed-form IK for robot '{robot}': {reason}")]
    NoClosedForm { robot: String, reason: String },
    #[error("IK did not converge in {iterations} iterations: residual {residual:.3e} m")]
    NotConverged { residual: f64, iterations: usize },
    #[error("bad IK input: {reason}")]
    BadInput { reason: String },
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
        let duplicate = out.iter().any(|s| {
            s.iter()
                .zip(&fitted)
                .all(|(a, b)| (a - b).abs() < DEDUP_TOL)
        });
        if !duplicate {
            out.push(fitted);
        }
    }
    (out, dropped)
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

/// Damping beyond which no step can decrease the error any more: the iteration has stalled at a
/// closest point (target out of reach or outside the limits) or a singular configuration.
const MAX_DAMPING: f64 = 1e6;
const MIN_DAMPING: f64 = 1e-12;

/// A revolute joint whose limits span a full turn: its limits are one physical angle, so the
/// iteration may wrap across them instead of stopping there.
fn full_turn(j: &Joint) -> bool {
    j.kind == JointKind::Revolute && (j.upper - j.lower >= 2.0 * PI || !j.lower.is_finite())
}

/// Projects q onto the joint limits: full-turn joints wrap, the others are clamped.
pub(crate) fn project_to_limits(model: &Model, q: &mut [f64]) {
    for (v, j) in q.iter_mut().zip(&model.joints) {
        if full_turn(j) {
            if let Some(w) = fit_to_limits(j, *v) {
                *v = w;
            }
        } else if j.lower.is_finite() && j.upper.is_finite() {
            *v = v.clamp(j.lower, j.upper);
        }
    }
}

/// Joints sitting on a limit that `step` would push further out.
fn blocked(model: &Model, q: &[f64], step: &DVector<f64>) -> Vec<usize> {
    (0..model.dof())
        .filter(|&i| {
            let j = &model.joints[i];
            !full_turn(j)
                && ((q[i] <= j.lower + LIMIT_TOL && step[i] < 0.0)
                    || (q[i] >= j.upper - LIMIT_TOL && step[i] > 0.0))
        })
        .collect()
}

/// The damped step (JᵀJ + λ²I)⁻¹ Jᵀ e over the joints not in `fixed` (their step is zero).
fn damped_step(
    jv: &DMatrix<f64>,
    e: &Vector3<f64>,
    lambda: f64,
    fixed: &[bool],
) -> Option<DVector<f64>> {
    let n = jv.ncols();
    let mut j = jv.clone();
    for (c, &f) in fixed.iter().enumerate() {
        if f {
            j.column_mut(c).fill(0.0);
        }
    }
    let grad = j.transpose() * DVector::from_column_slice(e.as_slice());
    let a = j.transpose() * &j + DMatrix::identity(n, n) * (lambda * lambda);
    Some(a.cholesky()?.solve(&grad))
}

/// Damped-least-squares (Levenberg–Marquardt) position IK for any model: Δq = (JᵀJ + λ²I)⁻¹ Jᵀ e
/// with J the 3×n linear ee Jacobian and λ adapted (÷10 after a step that reduces |e|, ×10
/// otherwise). Directions the ee cannot move in (y for a planar arm in x-z) are zero rows of J and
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

/// The k-th restart: each joint at fraction frac(0.5 + k·αᵢ) of its range (Kronecker sequence,
/// αᵢ irrational and distinct per joint), so restarts spread evenly and reproducibly.
pub(crate) fn restart_configuration(model: &Model, k: usize) -> Vec<f64> {
    const ALPHA: [f64; 6] = [
        0.618_033_988_749_894_9,
        0.414_213_562_373_095_1,
        0.732_050_807_568_877_3,
        0.236_067_977_499_789_7,
        0.645_751_311_064_590_6,
        0.162_277_660_168_379_5,
    ];
    model
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let f = (0.5 + k as f64 * ALPHA[i % ALPHA.len()] * (1.0 + (i / ALPHA.len()) as f64))
                .fract();
            let (lo, hi) = if j.lower.is_finite() && j.upper.is_finite() {
                (j.lower, j.upper)
            } else {
                (-PI, PI)
            };
            lo + f * (hi - lo)
        })
        .collect()
}

/// One LM run from `q_init`; on failure the residual and the error.
fn dls_attempt(
    model: &Model,
    target: &Vector3<f64>,
    q_init: &[f64],
    options: &DlsOptions,
) -> Result<Vec<f64>, (f64, IkError)> {
    let n = model.dof();
    let mut data = Data::new(model);
    let mut q = q_init.to_vec();
    project_to_limits(model, &mut q);
    let mut e = target - ee_position(model, &mut data, &q);
    let mut err = e.norm();
    let mut lambda = options.damping.max(MIN_DAMPING);
    let mut jac = DMatrix::zeros(6, n);
    for iteration in 0..options.max_iterations {
        if err <= options.tolerance {
            return Ok(q);
        }
        forward_kinematics(model, &mut data, &q);
        frame_jacobian_at(model, &data, model.ee_frame, &mut jac);
        let jv = jac.rows(0, 3).into_owned();
        let mut improved = false;
        let mut held = vec![false; n];
        while lambda <= MAX_DAMPING {
            // Active set: drop joints pushed against their limits and re-solve (at most n times).
            held.iter_mut().for_each(|h| *h = false);
            let mut step = None;
            for _ in 0..=n {
                let Some(s) = damped_step(&jv, &e, lambda, &held) else {
                    break;
                };
                let newly = blocked(model, &q, &s);
                if newly.iter().all(|&i| held[i]) {
                    step = Some(s);
                    break;
                }
                newly.iter().for_each(|&i| held[i] = true);
            }
            let Some(mut step) = step else {
                lambda *= 10.0;
                continue;
            };
            let big = step.amax();
            if big > options.max_step {
                step *= options.max_step / big;
            }
            let mut q_new: Vec<f64> = q.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            project_to_limits(model, &mut q_new);
            let e_new = target - ee_position(model, &mut data, &q_new);
            let err_new = e_new.norm();
            // A decrease below rounding (relative 1e-14) is no progress.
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
            if err <= options.tolerance {
                return Ok(q);
            }
            let at_limits: Vec<&str> = (0..n)
                .filter(|&i| held[i])
                .map(|i| model.joints[i].name.as_str())
                .collect();
            let limits = if at_limits.is_empty() {
                String::new()
            } else {
                format!(", with {} held at a joint limit", at_limits.join(", "))
            };
            return Err((
                err,
                IkError::Unreachable {
                    reason: format!(
                        "damped least squares stalled {err:.3e} m from the target after {iteration} iterations{limits} (out of reach, outside the joint limits, or a singular/limit-bound local minimum)"
                    ),
                },
            ));
        }
    }
    if err <= options.tolerance {
        return Ok(q);
    }
    Err((
        err,
        IkError::NotConverged {
            residual: err,
            iterations: options.max_iterations,
        },
    ))
}
