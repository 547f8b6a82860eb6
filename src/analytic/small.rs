//! Dense linear algebra on fixed-size arrays for the closed forms (n ≤ 3): no allocation.

/// Solves `a x = b` for symmetric positive-definite `a` by Cholesky; `None` if `a` is not positive
/// definite (or not finite).
pub fn cholesky_solve<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    // a's lower triangle becomes L with a = L Lᵀ.
    for j in 0..N {
        let d = a[j][j] - a[j][..j].iter().map(|x| x * x).sum::<f64>();
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let d = d.sqrt();
        a[j][j] = d;
        for i in j + 1..N {
            let dot: f64 = a[i][..j].iter().zip(&a[j][..j]).map(|(x, y)| x * y).sum();
            a[i][j] = (a[i][j] - dot) / d;
        }
    }
    for i in 0..N {
        for k in 0..i {
            b[i] -= a[i][k] * b[k];
        }
        b[i] /= a[i][i];
    }
    for i in (0..N).rev() {
        for k in i + 1..N {
            b[i] -= a[k][i] * b[k];
        }
        b[i] /= a[i][i];
    }
    Some(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_and_rejects() {
        let a = [[4.0, 2.0, 0.0], [2.0, 3.0, 1.0], [0.0, 1.0, 2.0]];
        let x = [1.0, -2.0, 0.5];
        let b: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| a[i][j] * x[j]).sum());
        let got = cholesky_solve(a, b).unwrap();
        for i in 0..3 {
            // Well-conditioned 3×3 with O(1) entries: a few ulps.
            assert!((got[i] - x[i]).abs() < 1e-14);
        }
        assert!(cholesky_solve([[1.0, 2.0], [2.0, 1.0]], [1.0, 1.0]).is_none());
        assert!(cholesky_solve([[f64::NAN]], [1.0]).is_none());
    }
}
