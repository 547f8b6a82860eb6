//! Eigenvalues of a state matrix as modes: the continuous s directly, a sampled z through
//! s = ln z / T.

use nalgebra::DMatrix;

/// One eigenvalue and the second-order mode it stands for.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Mode {
    /// Real part of the eigenvalue (s in 1/s, or z, dimensionless).
    pub re: f64,
    /// Imaginary part of the eigenvalue.
    pub im: f64,
    /// ζ = −Re s / |s| of the continuous eigenvalue s (for a sampled z, s = ln z / T); NaN at
    /// s = 0; 1 for z = 0 (s = −∞).
    pub damping_ratio: f64,
    /// ω_n = |s|, rad/s (infinite for z = 0).
    pub natural_frequency: f64,
}

impl Mode {
    /// The mode of a continuous eigenvalue s = re + i im.
    pub fn continuous(re: f64, im: f64) -> Self {
        let wn = re.hypot(im);
        Mode {
            re,
            im,
            damping_ratio: if wn > 0.0 { -re / wn } else { f64::NAN },
            natural_frequency: wn,
        }
    }

    /// The mode of a sampled eigenvalue z = re + i im at the period `period`.
    pub fn sampled(re: f64, im: f64, period: f64) -> Self {
        let r = re.hypot(im);
        if r == 0.0 {
            return Mode {
                re,
                im,
                damping_ratio: 1.0,
                natural_frequency: f64::INFINITY,
            };
        }
        let s = Mode::continuous(r.ln() / period, im.atan2(re) / period);
        Mode { re, im, ..s }
    }

    /// |eigenvalue|.
    pub fn magnitude(&self) -> f64 {
        self.re.hypot(self.im)
    }
}

/// The eigenvalues of `a`, sorted by decreasing real part then imaginary part; `None` when the
/// matrix is not finite or the Schur iteration does not converge.
pub fn eigenvalues(a: &DMatrix<f64>) -> Option<Vec<(f64, f64)>> {
    if a.nrows() == 0 {
        return Some(Vec::new());
    }
    if a.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let schur = nalgebra::linalg::Schur::try_new(a.clone(), f64::EPSILON, 10_000)?;
    let mut out: Vec<(f64, f64)> = schur
        .complex_eigenvalues()
        .iter()
        .map(|c| (c.re, c.im))
        .collect();
    out.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.total_cmp(&a.1)));
    Some(out)
}
