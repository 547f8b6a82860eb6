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
