//! The smallest singular value of a task Jacobian without allocating: one-sided Jacobi (Hestenes)
//! on a preallocated copy. A task Jacobian has at most six rows, so the rotations act on at most
//! six vectors; the method has high relative accuracy, and at an exact singularity it returns
//! rounding-level values (~1e-16 ‖J‖), where σ from the eigenvalues of J Jᵀ would be ~1e-8 ‖J‖.

use nalgebra::DMatrix;

/// Sweeps before giving up; a handful suffice for the ≤ 6 vectors of a task (quadratic convergence).
const MAX_SWEEPS: usize = 60;

/// Workspace for σ_min of m × n matrices.
#[derive(Debug, Clone, Default)]
pub struct SigmaMin {
    /// The min(m, n) vectors of length max(m, n) being orthogonalised, one after the other.
    vectors: Vec<f64>,
}

impl SigmaMin {
    /// A workspace sized for m × n matrices (other sizes work too, allocating once).
    pub fn new(rows: usize, cols: usize) -> Self {
        Self {
            vectors: Vec::with_capacity(rows * cols),
        }
    }

    /// Whether σ_min(J) > `threshold` is proven by a Cholesky factor of G − s² I, G the Gram
    /// matrix of J's shorter side (J Jᵀ when m ≤ n) and s² = `threshold`² plus a margin that
    /// covers the rounding of forming and factoring G (a few hundred ulps of ‖J‖²_F), so a
    /// `true` is never wrong and agrees with [`Self::compute`]'s value; `false` says nothing (σ_min
    /// may still be above, by less than the margin, or J may have more than six rows and
    /// columns, or a non-finite entry). G − s² I is positive definite exactly when every
    /// singular value exceeds s, and the test costs one m × m product and factor instead of
    /// Jacobi sweeps.
    pub fn exceeds(j: &DMatrix<f64>, threshold: f64) -> bool {
        let (m, n) = j.shape();
        let (count, len) = (m.min(n), m.max(n));
        if count == 0 || count > 6 || !threshold.is_finite() {
            return false;
        }
        // J is column-major: a[l * m + i] = J[(i, l)].
        let a = j.as_slice();
        let mut g = [[0.0f64; 6]; 6];
        if m <= n {
            // J Jᵀ as the sum of the columns' outer products (each column contiguous).
            for col in a.chunks_exact(m) {
                for i in 0..m {
                    for k in 0..=i {
                        g[i][k] += col[i] * col[k];
                    }
                }
            }
        } else {
            // Jᵀ J: dot products of the (contiguous) columns.
            for i in 0..n {
                for k in 0..=i {
                    let (ci, ck) = (&a[i * m..(i + 1) * m], &a[k * m..(k + 1) * m]);
                    g[i][k] = ci.iter().zip(ck).map(|(x, y)| x * y).sum();
                }
            }
        }
        let trace: f64 = (0..count).map(|i| g[i][i]).sum();
        if !trace.is_finite() {
            return false;
        }
        // Forming G and factoring it perturb it by at most (len + count + 2) ε ‖J‖²_F in the
        // 2-norm (first order); four times that keeps σ_min proven above the threshold even
        // after the one-sided Jacobi's own rounding of σ_min.
        let margin = 4.0 * (len + count + 2) as f64 * f64::EPSILON * trace;
        let shift = threshold * threshold * (1.0 + 4.0 * f64::EPSILON) + margin;
        for (i, row) in g.iter_mut().enumerate().take(count) {
            row[i] -= shift;
        }
        // Cholesky in place on the lower triangle; a pivot that is not positive: not proven.
        for c in 0..count {
            let mut d = g[c][c];
            for x in &g[c][..c] {
                d -= x * x;
            }
            if d.is_nan() || d <= 0.0 {
                return false;
            }
            let d = d.sqrt();
            g[c][c] = d;
            for r in c + 1..count {
                let mut s = g[r][c];
                for (x, y) in g[r][..c].iter().zip(&g[c][..c]) {
                    s -= x * y;
                }
                g[r][c] = s / d;
            }
        }
        true
    }

    /// σ_min(J): the smallest of its min(m, n) singular values; 0 for an empty matrix, NaN if
    /// an entry is not finite.
    pub fn compute(&mut self, j: &DMatrix<f64>) -> f64 {
        let (m, n) = j.shape();
        let (count, len) = (m.min(n), m.max(n));
        if count == 0 {
            return 0.0;
        }
        if j.iter().any(|v| !v.is_finite()) {
            return f64::NAN;
        }
        // The shorter side's vectors: J's rows when m ≤ n, its columns otherwise. Their Gram
        // matrix has the squared singular values as eigenvalues either way.
        self.vectors.clear();
        for i in 0..count {
            for l in 0..len {
                self.vectors
                    .push(if m <= n { j[(i, l)] } else { j[(l, i)] });
            }
        }
        let v = &mut self.vectors;
        for _ in 0..MAX_SWEEPS {
            let mut rotated = false;
            for p in 0..count {
                for q in p + 1..count {
                    let (mut alpha, mut beta, mut gamma) = (0.0, 0.0, 0.0);
                    for l in 0..len {
                        let (a, b) = (v[p * len + l], v[q * len + l]);
                        alpha += a * a;
                        beta += b * b;
                        gamma += a * b;
                    }
                    if gamma.abs() <= f64::EPSILON * (alpha * beta).sqrt() {
                        continue;
                    }
                    rotated = true;
                    // The rotation that makes vectors p and q orthogonal (the smaller angle).
                    let zeta = (beta - alpha) / (2.0 * gamma);
                    let t = zeta.signum() / (zeta.abs() + zeta.hypot(1.0));
                    let c = 1.0 / t.hypot(1.0);
                    let s = c * t;
                    for l in 0..len {
                        let (a, b) = (v[p * len + l], v[q * len + l]);
                        v[p * len + l] = c * a - s * b;
                        v[q * len + l] = s * a + c * b;
                    }
                }
            }
            if !rotated {
                break;
            }
        }
        (0..count)
            .map(|i| {
                v[i * len..(i + 1) * len]
                    .iter()
                    .map(|x| x * x)
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reproducible pseudo-random matrix with entries in [−1, 1).
    fn matrix(m: usize, n: usize, seed: u64) -> DMatrix<f64> {
        let mut s = seed;
        DMatrix::from_fn(m, n, |_, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
    }

    #[test]
    fn agrees_with_the_svd_on_square_wide_and_tall_matrices() {
        let mut w = SigmaMin::new(6, 7);
        for (k, (m, n)) in [
            (1, 1),
            (2, 2),
            (3, 3),
            (2, 3),
            (3, 4),
            (6, 7),
            (6, 6),
            (4, 2),
        ]
        .into_iter()
        .enumerate()
        {
            for seed in 0..20 {
                let j = matrix(m, n, 100 * k as u64 + seed);
                let want = j.clone().svd(false, false).singular_values.min();
                let got = w.compute(&j);
                // Both are backward stable: they agree to a few ulps of ‖J‖ (~1).
                assert!((got - want).abs() < 1e-13, "{m}x{n}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn the_threshold_test_agrees_with_the_exact_value_and_is_never_wrong() {
        let mut w = SigmaMin::default();
        let mut proven = 0;
        for (k, (m, n)) in [
            (1, 1),
            (2, 2),
            (3, 3),
            (2, 3),
            (3, 6),
            (6, 7),
            (6, 6),
            (4, 2),
        ]
        .into_iter()
        .enumerate()
        {
            for seed in 0..40 {
                let j = matrix(m, n, 1000 + 100 * k as u64 + seed);
                let sigma = w.compute(&j);
                for t in [0.0, 1e-6, 1e-3, 0.05, 0.2, 0.5] {
                    if SigmaMin::exceeds(&j, t) {
                        proven += 1;
                        assert!(sigma > t, "{m}x{n}: proven above {t}, σ_min {sigma}");
                    } else {
                        // Refused only within the margin (~1e-13 in σ²) of the threshold or
                        // below it.
                        assert!(
                            sigma * sigma < t * t + 1e-11,
                            "{m}x{n}: σ_min {sigma} not proven above {t}"
                        );
                    }
                }
                // Right at σ_min the test must not claim more.
                assert!(!SigmaMin::exceeds(&j, sigma));
            }
        }
        assert!(proven > 500, "{proven}");
        // Singular, non-finite, too many rows: not proven.
        let j = DMatrix::from_row_slice(3, 3, &[0.3, -0.7, 0.2, 0.5, 0.1, -0.4, 0.8, -0.6, -0.2]);
        assert!(!SigmaMin::exceeds(&j, 0.0));
        let mut bad = matrix(3, 3, 5);
        bad[(2, 0)] = f64::NAN;
        assert!(!SigmaMin::exceeds(&bad, 0.0));
        assert!(!SigmaMin::exceeds(&matrix(7, 7, 3), 0.0));
    }

    #[test]
    fn exact_singularity_gives_rounding_level_values_and_nan_is_nan() {
        let mut w = SigmaMin::default();
        // Rank 2: the third row is the sum of the first two.
        let j = DMatrix::from_row_slice(3, 3, &[0.3, -0.7, 0.2, 0.5, 0.1, -0.4, 0.8, -0.6, -0.2]);
        assert!(w.compute(&j) < 1e-15);
        let mut bad = j.clone();
        bad[(1, 1)] = f64::NAN;
        assert!(w.compute(&bad).is_nan());
        assert_eq!(w.compute(&DMatrix::zeros(0, 3)), 0.0);
    }
}
