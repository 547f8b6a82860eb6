//! Solving a square task system J y = b without allocating: LU with partial pivoting into a
//! preallocated factor. The factorisation performs exactly the operations of nalgebra's
//! `LU::new` and the solve those of `LU::solve_mut`, so results are bit-identical to
//! `j.clone().lu().solve(&b)` (which allocates the copy, its permutation and the result).

use nalgebra::linalg::{gauss_step, gauss_step_swap};
use nalgebra::{DMatrix, DVector};

/// LU factor of one n × n matrix, reused from step to step.
#[derive(Debug, Clone)]
pub struct SquareSolver {
    lu: DMatrix<f64>,
    /// Row swaps (i, pivot) in the order they were made.
    swaps: Vec<(usize, usize)>,
}

impl SquareSolver {
    /// A solver for n × n systems, its factor allocated once.
    pub fn new(n: usize) -> Self {
        Self {
            lu: DMatrix::zeros(n, n),
            swaps: Vec::with_capacity(n),
        }
    }

    /// Factors `a` (n × n, the size given to [`Self::new`]).
    pub fn factor(&mut self, a: &DMatrix<f64>) {
        self.lu.copy_from(a);
        self.swaps.clear();
        let n = self.lu.nrows();
        for i in 0..n {
            let piv = self.lu.view_range(i.., i).icamax() + i;
            let diag = self.lu[(piv, i)];
            if diag == 0.0 {
                // No non-zero entry left in this column: singular, and the solve says so.
                continue;
            }
            if piv != i {
                self.swaps.push((i, piv));
                self.lu.columns_range_mut(..i).swap_rows(i, piv);
                gauss_step_swap(&mut self.lu, diag, i, piv);
            } else {
                gauss_step(&mut self.lu, diag, i);
            }
        }
    }

    /// Overwrites `b` with the solution y of A y = b for the factored A; false if A is singular
    /// (a zero pivot), `b` then holding garbage.
    pub fn solve_in_place(&self, b: &mut DVector<f64>) -> bool {
        for &(i, piv) in &self.swaps {
            b.swap_rows(i, piv);
        }
        let _ = self.lu.solve_lower_triangular_with_diag_mut(b, 1.0);
        self.lu.solve_upper_triangular_mut(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bit_identical_to_nalgebra_lu() {
        let mut s = 7u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        for n in 1..=6 {
            let mut solver = SquareSolver::new(n);
            for _ in 0..50 {
                let a = DMatrix::from_fn(n, n, |_, _| next());
                let b = DVector::from_fn(n, |_, _| next());
                solver.factor(&a);
                let mut y = b.clone();
                assert!(solver.solve_in_place(&mut y));
                let want = a.clone().lu().solve(&b).unwrap();
                assert_eq!(y, want);
            }
        }
        // A zero column is singular, as for nalgebra.
        let mut solver = SquareSolver::new(2);
        solver.factor(&DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 2.0, 0.0]));
        assert!(!solver.solve_in_place(&mut DVector::from_vec(vec![1.0, 1.0])));
    }
}
