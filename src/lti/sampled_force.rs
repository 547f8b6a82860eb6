//! The `force` law's loop along the surface normal, sampled: scara3's quill (task mass m) on a
//! spring plate (K, c), force P (`ki_f = 0`, no force filter) through the inner position loop
//! (K_Pi, K_Di), computed every period T with an exact internal model and the contact force
//! sensed `delay` = d periods late, possibly with Gaussian noise of standard deviation σ.
//!
//! In deviations w from the equilibrium (along the normal, outwards) the law asks the
//! acceleration a = K_Pi (K_F φ − w) − K_Di ẇ, φ the sensed force's deviation, and cancels the
//! sensed force, so that within period k
//!
//! m ẅ + c ẇ + K w = u_k,  u_k = −m K_Pi w_k − m K_Di ẇ_k + (m K_Pi K_F − 1) φ_k,
//! φ_k = −K w_{k−d} − c ẇ_{k−d} + ν_k,
//!
//! with u_k held (zero-order hold) and ν_k the sensor's noise. The closed loop over one period is
//! linear in (s_k, s_{k−1}, …, s_{k−d}), s = (w, ẇ): its spectral radius gives the critical K_F,
//! and the discrete Lyapunov equation P = A P Aᵀ + σ² b bᵀ the contact force's stationary
//! variance (K, c) P₀ (K, c)ᵀ at the control instants.
//!
//! ```
//! use armlab::lti::sampled::SpringMass;
//! use armlab::lti::sampled_force::SampledForceP;
//!
//! let plate = SpringMass { mass: 0.1, damping: 0.0, stiffness: 1e3 };
//! let loop_ = SampledForceP { inner_kp: 400.0, inner_kd: 40.0, kf: 0.0, period: 1e-3, delay: 1 };
//! let kc = loop_.critical_kf(&plate).unwrap();
//! assert!(SampledForceP { kf: 0.99 * kc, ..loop_ }.spectral_radius(&plate) < 1.0);
//! assert!(SampledForceP { kf: 1.01 * kc, ..loop_ }.spectral_radius(&plate) > 1.0);
//! ```

use super::sampled::{stability_limit, SpringMass};
use nalgebra::{DMatrix, DVector};

/// The sampled force-P loop's gains, period and sensing delay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledForceP {
    /// The inner loop's position gain along the normal, 1/s².
    pub inner_kp: f64,
    /// The inner loop's velocity gain along the normal, 1/s.
    pub inner_kd: f64,
    /// The force gain K_F, m/N.
    pub kf: f64,
    /// Control period T, s.
    pub period: f64,
    /// Delay of the sensed force, whole control periods.
    pub delay: usize,
}

/// Why no critical K_F could be found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ForceLoopError {
    /// The loop is unstable already without force feedback (K_F = 0).
    #[error("the sampled force loop is unstable already at K_F = 0")]
    UnstableAtZero,
    /// No instability up to an absurd gain.
    #[error("the sampled force loop stays stable up to K_F = {kf:e} m/N")]
    NoLimit {
        /// The largest gain tried, m/N.
        kf: f64,
    },
    /// The loop is unstable, so it has no stationary variance.
    #[error(
        "the sampled force loop is unstable (spectral radius {radius}): no stationary variance"
    )]
    Unstable {
        /// The closed loop's spectral radius.
        radius: f64,
    },
}

impl SampledForceP {
    /// The closed loop over one period and the noise's input vector, on the state
    /// (s_k, s_{k−1}, …, s_{k−d}) of size 2 (d + 1).
    pub fn closed_loop(&self, plate: &SpringMass) -> (DMatrix<f64>, DVector<f64>) {
        let (phi, gamma) = plate.discretise(self.period);
        let (m, k, c) = (plate.mass, plate.stiffness, plate.damping);
        let d = self.delay;
        let n = 2 * (d + 1);
        let force_gain = m * self.inner_kp * self.kf - 1.0;
        // u_k = −L₀ s_k − L_d s_{k−d} (+ force_gain ν_k).
        let now = [m * self.inner_kp, m * self.inner_kd];
        let late = [force_gain * k, force_gain * c];
        let mut a = DMatrix::zeros(n, n);
        for r in 0..2 {
            for col in 0..2 {
                a[(r, col)] = phi[(r, col)] - gamma[r] * now[col];
                a[(r, 2 * d + col)] -= gamma[r] * late[col];
            }
        }
        // The history moves down one block.
        for i in 2..n {
            a[(i, i - 2)] = 1.0;
        }
        let mut b = DVector::zeros(n);
        b[0] = gamma[0] * force_gain;
        b[1] = gamma[1] * force_gain;
        (a, b)
    }

    /// The largest modulus of the closed loop's eigenvalues: below 1, the loop is stable.
    pub fn spectral_radius(&self, plate: &SpringMass) -> f64 {
        self.closed_loop(plate)
            .0
            .complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max)
    }

    /// The K_F at which the spectral radius reaches 1 for these inner gains, period and delay
    /// (the loop is stable below it), by doubling then bisection to a relative
    /// [`super::sampled::CRITICAL_GAIN_RESOLUTION`].
    pub fn critical_kf(&self, plate: &SpringMass) -> Result<f64, ForceLoopError> {
        let stable = |kf: f64| SampledForceP { kf, ..*self }.spectral_radius(plate) < 1.0;
        if !stable(0.0) {
            return Err(ForceLoopError::UnstableAtZero);
        }
        stability_limit(1.0 / plate.stiffness.max(1e-12), 1e12, stable)
            .ok_or(ForceLoopError::NoLimit { kf: 1e12 })
    }

    /// The stationary standard deviation of the contact force at the control instants (N) for a
    /// force sensor with white Gaussian noise of standard deviation `sigma` (N) per sample, from
    /// the discrete Lyapunov equation P = A P Aᵀ + σ² b bᵀ solved by vectorisation.
    pub fn force_std(&self, plate: &SpringMass, sigma: f64) -> Result<f64, ForceLoopError> {
        let radius = self.spectral_radius(plate);
        if radius >= 1.0 {
            return Err(ForceLoopError::Unstable { radius });
        }
        let (a, b) = self.closed_loop(plate);
        let n = a.nrows();
        // vec(P) = (I − A ⊗ A)⁻¹ vec(σ² b bᵀ).
        let system = DMatrix::identity(n * n, n * n) - a.kronecker(&a);
        let q = &b * b.transpose() * (sigma * sigma);
        let vec_q = DVector::from_column_slice(q.as_slice());
        let vec_p = system
            .lu()
            .solve(&vec_q)
            .ok_or(ForceLoopError::Unstable { radius })?;
        let p = DMatrix::from_column_slice(n, n, vec_p.as_slice());
        let (k, c) = (plate.stiffness, plate.damping);
        let variance = k * k * p[(0, 0)] + 2.0 * k * c * p[(0, 1)] + c * c * p[(1, 1)];
        Ok(variance.max(0.0).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PLATE: SpringMass = SpringMass {
        mass: 0.1,
        damping: 0.0,
        stiffness: 1e3,
    };
    const LOOP: SampledForceP = SampledForceP {
        inner_kp: 400.0,
        inner_kd: 40.0,
        kf: 0.01,
        period: 1e-3,
        delay: 1,
    };

    #[test]
    fn the_equilibrium_stiffness_matches_the_p_law() {
        // Static: u = 0 at rest means (m K_Pi (1 + K_F K) + K − K) w = 0 — the history blocks
        // repeat the state, so A has the fixed point only at w = 0 and the DC gain from ν to w
        // is (m K_Pi K_F − 1) / (m K_Pi (1 + K_F K)).
        let (a, b) = LOOP.closed_loop(&PLATE);
        let n = a.nrows();
        let steady = (DMatrix::identity(n, n) - &a).lu().solve(&b).unwrap();
        let (m, k) = (PLATE.mass, PLATE.stiffness);
        let want = (m * LOOP.inner_kp * LOOP.kf - 1.0) / (m * LOOP.inner_kp * (1.0 + LOOP.kf * k));
        assert!(
            (steady[0] - want).abs() < 1e-12 * want.abs(),
            "{} {want}",
            steady[0]
        );
        assert!(steady[1].abs() < 1e-12);
    }

    #[test]
    fn delay_lowers_the_critical_force_gain() {
        let kc: Vec<f64> = (0..3)
            .map(|d| {
                SampledForceP { delay: d, ..LOOP }
                    .critical_kf(&PLATE)
                    .unwrap()
            })
            .collect();
        assert!(kc[2] < kc[1] && kc[1] < kc[0], "{kc:?}");
    }

    #[test]
    fn the_lyapunov_variance_equals_the_sum_of_the_impulse_response_squares() {
        // σ² Σ_j (L A^j b)² with L = (K, c, 0, …): the series the Lyapunov equation sums.
        let (a, b) = LOOP.closed_loop(&PLATE);
        let mut x = b.clone();
        let mut sum = 0.0;
        for _ in 0..200_000 {
            let f = PLATE.stiffness * x[0] + PLATE.damping * x[1];
            sum += f * f;
            x = &a * x;
        }
        let std = LOOP.force_std(&PLATE, 0.5).unwrap();
        assert!(
            (std - 0.5 * sum.sqrt()).abs() < 1e-9 * std,
            "{std} {}",
            0.5 * sum.sqrt()
        );
    }
}
