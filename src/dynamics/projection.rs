//! Khatib's dynamically consistent task quantities for a task with m ≤ n rows, without
//! allocating: the task-space inertia Λ = (J M⁻¹ Jᵀ)⁻¹, the dynamically consistent inverse
//! J̄ = M⁻¹ Jᵀ Λ and the torque null-space projector N = I − Jᵀ J̄ᵀ (O. Khatib, "A unified
//! approach for motion and force control of robot manipulators: the operational space
//! formulation", IEEE J. Robotics and Automation 3(1), 1987).
//!
//! Identities (tests/any_arm.rs checks them on random states): J J̄ = I, N² = N, J M⁻¹ N = 0, so a
//! torque N τ₀ produces no task acceleration, and J̄ᵀ N = 0, so at rest the task equilibrium of a
//! law is that of its task force alone, whatever the posture torque.
//!
//! With damping δ > 0 (the laws' `damp` singularity policy, docs/interaction_control.md) Λ is
//! (J M⁻¹ Jᵀ + δ I)⁻¹: bounded near a singularity, the identities then hold only to O(δ).

use super::forward::cholesky_in_place;
use nalgebra::{DMatrix, DVector};

/// The matrix is not (numerically) positive definite: M at a bad state, or J M⁻¹ Jᵀ of a
/// rank-deficient J without damping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{0} is not positive definite")]
pub struct NotPositiveDefinite(pub &'static str);

/// Solves L Lᵀ x = b in place for column `c` of `b`, with L the lower triangle of `l`.
fn cholesky_solve_column(l: &DMatrix<f64>, b: &mut DMatrix<f64>, c: usize) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = b[(i, c)];
        for k in 0..i {
            s -= l[(i, k)] * b[(k, c)];
        }
        b[(i, c)] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[(i, c)];
        for k in i + 1..n {
            s -= l[(k, i)] * b[(k, c)];
        }
        b[(i, c)] = s / l[(i, i)];
    }
}

/// `out` = a b (n × m times m × m) without allocating: nalgebra's product of dynamic matrices goes
/// through matrixmultiply, which allocates its packing buffers at every call. The sums run over k
/// from zero in order, fused multiply-adds where the CPU has them, as matrixmultiply's kernels
/// do, so J̄ (and every law using it) keeps its rounding.
fn jbar_product(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("fma") && std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU was just checked to have FMA and AVX.
        unsafe { product_fma(a, b, out) };
        return;
    }
    for r in 0..a.nrows() {
        for c in 0..b.ncols() {
            let mut s = 0.0;
            for k in 0..a.ncols() {
                s += a[(r, k)] * b[(k, c)];
            }
            out[(r, c)] = s;
        }
    }
}

/// [`jbar_product`] with fused multiply-adds (matrixmultiply's FMA kernel).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma,avx")]
fn product_fma(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    for r in 0..a.nrows() {
        for c in 0..b.ncols() {
            let mut s = 0.0f64;
            for k in 0..a.ncols() {
                s = a[(r, k)].mul_add(b[(k, c)], s);
            }
            out[(r, c)] = s;
        }
    }
}

/// Λ, J̄, N for an m-row task of an n-joint robot, reused from step to step.
#[derive(Debug, Clone)]
pub struct TaskProjection {
    /// Cholesky factor of M (lower triangle).
    chol_m: DMatrix<f64>,
    /// M⁻¹ Jᵀ (n × m).
    minv_jt: DMatrix<f64>,
    /// Cholesky factor of J M⁻¹ Jᵀ + δ I (lower triangle).
    chol_a: DMatrix<f64>,
    /// Λ (m × m).
    pub lambda: DMatrix<f64>,
    /// J̄ = M⁻¹ Jᵀ Λ (n × m).
    pub jbar: DMatrix<f64>,
    /// N = I − Jᵀ J̄ᵀ (n × n).
    pub null: DMatrix<f64>,
    /// Scratch column for M⁻¹ v.
    column: DMatrix<f64>,
}

impl TaskProjection {
    /// A workspace for an m-row task of an n-joint robot.
    pub fn new(m: usize, n: usize) -> Self {
        Self {
            chol_m: DMatrix::zeros(n, n),
            minv_jt: DMatrix::zeros(n, m),
            chol_a: DMatrix::zeros(m, m),
            lambda: DMatrix::zeros(m, m),
            jbar: DMatrix::zeros(n, m),
            null: DMatrix::zeros(n, n),
            column: DMatrix::zeros(n, 1),
        }
    }

    /// Λ, J̄ and N from the joint-space inertia `mass` (n × n, SPD) and the task Jacobian `j`
    /// (m × n), with Λ⁻¹ = J M⁻¹ Jᵀ + `damping` I.
    pub fn update(
        &mut self,
        mass: &DMatrix<f64>,
        j: &DMatrix<f64>,
        damping: f64,
    ) -> Result<(), NotPositiveDefinite> {
        let (m, n) = j.shape();
        self.chol_m.copy_from(mass);
        if !cholesky_in_place(&mut self.chol_m) {
            return Err(NotPositiveDefinite("the joint-space inertia M"));
        }
        for r in 0..m {
            for c in 0..n {
                self.minv_jt[(c, r)] = j[(r, c)];
            }
            cholesky_solve_column(&self.chol_m, &mut self.minv_jt, r);
        }
        // A = J M⁻¹ Jᵀ, symmetric by construction; only the lower triangle is factored.
        for r in 0..m {
            for c in 0..=r {
                let mut s = 0.0;
                for k in 0..n {
                    s += j[(r, k)] * self.minv_jt[(k, c)];
                }
                self.chol_a[(r, c)] = s + if r == c { damping } else { 0.0 };
            }
        }
        if !cholesky_in_place(&mut self.chol_a) {
            return Err(NotPositiveDefinite("the task-space mobility J M⁻¹ Jᵀ"));
        }
        self.lambda.fill(0.0);
        self.lambda.fill_diagonal(1.0);
        for c in 0..m {
            cholesky_solve_column(&self.chol_a, &mut self.lambda, c);
        }
        // Symmetrise the rounding away (Λ is symmetric in exact arithmetic).
        for r in 0..m {
            for c in 0..r {
                let v = 0.5 * (self.lambda[(r, c)] + self.lambda[(c, r)]);
                self.lambda[(r, c)] = v;
                self.lambda[(c, r)] = v;
            }
        }
        jbar_product(&self.minv_jt, &self.lambda, &mut self.jbar);
        // N = I − Jᵀ J̄ᵀ: N[r][c] = δ_rc − Σ_k J[k][r] J̄[c][k].
        for r in 0..n {
            for c in 0..n {
                let mut s = 0.0;
                for k in 0..m {
                    s += j[(k, r)] * self.jbar[(c, k)];
                }
                self.null[(r, c)] = if r == c { 1.0 } else { 0.0 } - s;
            }
        }
        Ok(())
    }

    /// `out` = M⁻¹ v with the M of the last update.
    pub fn minv_into(&mut self, v: &DVector<f64>, out: &mut DVector<f64>) {
        self.column.column_mut(0).copy_from(v);
        cholesky_solve_column(&self.chol_m, &mut self.column, 0);
        out.copy_from(&self.column.column(0));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identities_on_a_random_redundant_system() {
        let mut s = 11u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        let (m, n) = (4, 7);
        let b = DMatrix::from_fn(n, n, |_, _| next());
        let mass = &b * b.transpose() + DMatrix::identity(n, n);
        let j = DMatrix::from_fn(m, n, |_, _| next());
        let mut p = TaskProjection::new(m, n);
        p.update(&mass, &j, 0.0).unwrap();
        let eye_m = DMatrix::<f64>::identity(m, m);
        // O(1) matrices, well conditioned: rounding ~1e-14.
        assert!((&j * &p.jbar - &eye_m).amax() < 1e-12);
        assert!((&p.null * &p.null - &p.null).amax() < 1e-12);
        let minv = mass.clone().try_inverse().unwrap();
        assert!((&j * &minv * &p.null).amax() < 1e-12);
        let want = (&j * &minv * j.transpose()).try_inverse().unwrap();
        assert!((&p.lambda - want).amax() < 1e-12);
        let v = DVector::from_fn(n, |_, _| next());
        let mut out = DVector::zeros(n);
        p.minv_into(&v, &mut out);
        assert!((out - &minv * v).amax() < 1e-12);
        // Not SPD: refused.
        assert!(p.update(&(-&mass), &j, 0.0).is_err());
    }
}
