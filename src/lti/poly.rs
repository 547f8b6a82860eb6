//! Real polynomials in s, coefficients in ascending powers.

use nalgebra::{Complex, DMatrix};

/// p(s) = c₀ + c₁ s + … + cₙ sⁿ (`c[i]` the coefficient of sⁱ). Leading zeros are trimmed (exact zeros only: a tiny leading
/// coefficient is a modelling fact the caller should see, not noise to hide), so the zero
/// polynomial has no coefficients.
#[derive(Debug, Clone, PartialEq)]
pub struct Poly {
    coeffs: Vec<f64>,
}

impl Poly {
    /// From coefficients in ascending powers: `Poly::new(&[k, b, j])` is j s² + b s + k.
    pub fn new(ascending: &[f64]) -> Self {
        let mut coeffs = ascending.to_vec();
        while coeffs.last() == Some(&0.0) {
            coeffs.pop();
        }
        Self { coeffs }
    }

    /// From coefficients in descending powers, as MATLAB and the seeds write them.
    pub fn from_descending(descending: &[f64]) -> Self {
        let ascending: Vec<f64> = descending.iter().rev().copied().collect();
        Self::new(&ascending)
    }

    /// The constant polynomial c (the zero polynomial when c = 0).
    pub fn constant(c: f64) -> Self {
        Self::new(&[c])
    }

    /// The polynomial s.
    pub fn s() -> Self {
        Self::new(&[0.0, 1.0])
    }

    /// Coefficients in ascending powers (empty for the zero polynomial).
    pub fn coeffs(&self) -> &[f64] {
        &self.coeffs
    }

    /// Coefficient of sᵏ (0 above the degree).
    pub fn coeff(&self, k: usize) -> f64 {
        self.coeffs.get(k).copied().unwrap_or(0.0)
    }

    /// True for the zero polynomial (no coefficients).
    pub fn is_zero(&self) -> bool {
        self.coeffs.is_empty()
    }

    /// Degree; `None` for the zero polynomial.
    pub fn degree(&self) -> Option<usize> {
        self.coeffs.len().checked_sub(1)
    }

    /// Leading coefficient (0 for the zero polynomial).
    pub fn leading(&self) -> f64 {
        self.coeffs.last().copied().unwrap_or(0.0)
    }

    /// The sum `self + other`.
    pub fn add(&self, other: &Self) -> Self {
        let n = self.coeffs.len().max(other.coeffs.len());
        let sum: Vec<f64> = (0..n).map(|k| self.coeff(k) + other.coeff(k)).collect();
        Self::new(&sum)
    }

    /// The product `self · other`.
    pub fn mul(&self, other: &Self) -> Self {
        if self.is_zero() || other.is_zero() {
            return Self::new(&[]);
        }
        let mut prod = vec![0.0; self.coeffs.len() + other.coeffs.len() - 1];
        for (i, a) in self.coeffs.iter().enumerate() {
            for (j, b) in other.coeffs.iter().enumerate() {
                prod[i + j] += a * b;
            }
        }
        Self::new(&prod)
    }

    /// Every coefficient multiplied by `k`.
    pub fn scale(&self, k: f64) -> Self {
        let scaled: Vec<f64> = self.coeffs.iter().map(|c| c * k).collect();
        Self::new(&scaled)
    }

    /// p(s) by Horner's rule.
    pub fn eval(&self, s: Complex<f64>) -> Complex<f64> {
        self.coeffs
            .iter()
            .rev()
            .fold(Complex::new(0.0, 0.0), |acc, &c| acc * s + c)
    }

    /// p(x) for real x.
    pub fn eval_real(&self, x: f64) -> f64 {
        self.coeffs.iter().rev().fold(0.0, |acc, &c| acc * x + c)
    }

    /// The roots, as eigenvalues of the companion matrix of the monic polynomial (empty for
    /// constants and the zero polynomial). Simple roots come out to a few ulps of their size; an
    /// m-fold root is perturbed by about eps^(1/m) relative (≈ 1e-8 for a double root), the
    /// conditioning of the problem itself, not of the method.
    pub fn roots(&self) -> Vec<Complex<f64>> {
        let n = match self.degree() {
            Some(n) if n >= 1 => n,
            _ => return Vec::new(),
        };
        let lead = self.leading();
        // Companion matrix: ones on the subdiagonal, −a_k/a_n in the last column.
        let mut c = DMatrix::<f64>::zeros(n, n);
        for i in 1..n {
            c[(i, i - 1)] = 1.0;
        }
        for k in 0..n {
            c[(k, n - 1)] = -self.coeffs[k] / lead;
        }
        c.complex_eigenvalues().iter().copied().collect()
    }
}
