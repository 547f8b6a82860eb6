//! The damped-least-squares (Levenberg–Marquardt) iteration both numerical IKs run: the position
//! IK ([`super::ik::dls_ik`], 3 rows) and the pose IK ([`super::pose_ik::dls_pose_ik`], 6 rows).
//! They differ only in the error they drive to zero and the rows of the ee's geometric Jacobian
//! that map q̇ to its rate; the damping, the joint limits and the restarts are this file's.
//!
//! Δq = (JᵀJ + λ²I)⁻¹ Jᵀ e, λ adapted (÷10 after a step that reduces |e|, ×10 otherwise). Joints
//! whose range spans a full turn wrap around; the others are clamped, and a joint held on its
//! limit is removed from the step (active set) so the others keep moving.

use super::ik::{fit_to_limits, DlsOptions, LIMIT_TOL};
use super::{forward_kinematics, frame_jacobian_at};
use crate::multibody::Data;
use crate::multibody::{Joint, JointKind, Model};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// Damping beyond which no step can decrease the error any more: the iteration has stalled at a
/// closest point (target out of reach or outside the limits) or a singular configuration.
const MAX_DAMPING: f64 = 1e6;
const MIN_DAMPING: f64 = 1e-12;

/// How an attempt that did not reach the tolerance ended.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Stall {
    /// |e| at the best q found.
    pub residual: f64,
    /// Iterations made.
    pub iterations: usize,
    /// Joints held on a limit at the last step.
    pub held: Vec<usize>,
    /// The iterations ran out (rather than no step reducing |e|).
    pub exhausted: bool,
}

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
    e: &DVector<f64>,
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
    let grad = j.transpose() * e;
    let a = j.transpose() * &j + DMatrix::identity(n, n) * (lambda * lambda);
    Some(a.cholesky()?.solve(&grad))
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

/// One Levenberg–Marquardt run from `q_init` on the error `error(data, q)` (its `rows` entries
/// are the first `rows` of the ee twist: 3 = position, 6 = position and rotation), whose rate is
/// the first `rows` rows of the ee's geometric Jacobian. Ok(q) once |e| ≤ `options.tolerance`.
pub(crate) fn lm_attempt(
    model: &Model,
    q_init: &[f64],
    options: &DlsOptions,
    rows: usize,
    error: &mut dyn FnMut(&mut Data, &[f64]) -> DVector<f64>,
) -> Result<Vec<f64>, Stall> {
    let n = model.dof();
    let mut data = Data::new(model);
    let mut q = q_init.to_vec();
    project_to_limits(model, &mut q);
    let mut e = error(&mut data, &q);
    let mut err = e.norm();
    let mut lambda = options.damping.max(MIN_DAMPING);
    let mut jac = DMatrix::zeros(6, n);
    for iteration in 0..options.max_iterations {
        if err <= options.tolerance {
            return Ok(q);
        }
        forward_kinematics(model, &mut data, &q);
        frame_jacobian_at(model, &data, model.ee_frame, &mut jac);
        let jv = jac.rows(0, rows).into_owned();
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
            let e_new = error(&mut data, &q_new);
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
            return Err(Stall {
                residual: err,
                iterations: iteration,
                held: (0..n).filter(|&i| held[i]).collect(),
                exhausted: false,
            });
        }
    }
    if err <= options.tolerance {
        return Ok(q);
    }
    Err(Stall {
        residual: err,
        iterations: options.max_iterations,
        held: Vec::new(),
        exhausted: true,
    })
}
