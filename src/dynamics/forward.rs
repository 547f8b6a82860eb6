//! Forward dynamics: q̈ = M⁻¹(τ − c − g − F_v q̇), by CRBA, RNEA and an in-place Cholesky solve.

use super::{crba, rnea, Data};
use crate::multibody::Model;
use nalgebra::{DMatrix, DVector};

/// In-place Cholesky factor A = L Lᵀ into the lower triangle of `a` (the upper is left as is).
/// Returns false if `a` is not (numerically) positive definite.
pub fn cholesky_in_place(a: &mut DMatrix<f64>) -> bool {
    let n = a.nrows();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        // NaN fails `d > 0.0` as well as a non-positive pivot.
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    true
}

/// Solves `a x = b` for symmetric positive-definite `a`, overwriting `a` with its Cholesky factor
/// and `b` with `x`. Returns false if `a` is not positive definite.
pub fn cholesky_solve_in_place(a: &mut DMatrix<f64>, b: &mut DVector<f64>) -> bool {
    if !cholesky_in_place(a) {
        return false;
    }
    cholesky_substitute(a, b.as_mut_slice());
    true
}

/// Solves L Lᵀ x = b in place, `l` holding the factor in its lower triangle as
/// [`cholesky_in_place`] leaves it: forward then back substitution.
pub fn cholesky_substitute(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

/// q̈ for torque `tau` (friction included), into `qdd`. False if M(q) is not positive definite.
pub fn forward_dynamics(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    qdd: &mut DVector<f64>,
) -> bool {
    let n = model.dof();
    // Bias torques c + g: RNEA at q̈ = 0 (c = C q̇ and g together).
    rnea::bias_and_gravity(model, data, q, qd);
    for i in 0..n {
        qdd[i] = tau[i] - data.tau[i] - model.joints[i].damping * qd[i];
    }
    crba::crba(model, data, q);
    // Factor a copy so that data.mass_matrix still holds M afterwards.
    data.factor.copy_from(&data.mass_matrix);
    cholesky_solve_in_place(&mut data.factor, qdd)
}
