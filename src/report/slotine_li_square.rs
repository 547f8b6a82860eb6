//! Seed 001 assignment 8 under the seed's own excitation: q_d = A sin(ω t) with q̈_d a square wave
//! of amplitude A, which no scene reference produces. armlab's `slotine_li` law is driven here by
//! that reference against the pendulum's exact dynamics I q̈ + F q̇ + G sin(q − φ) = τ (θ and φ
//! from pendulum1.urdf), integrated with RK4 over each control period with τ held.

use crate::control::slotine_li::{Parameterization, SlotineLi};
use crate::control::{ControlInput, Controller};
use crate::plant::Sensors;
use crate::reference::RefSample;
use nalgebra::{DVector, Matrix3, Vector3};

/// What q̈_d the law is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Excitation {
    /// The true second derivative, −A ω² sin(ω t) (armlab's `sine` reference).
    Exact,
    /// The seed's square_wave(±A), with the sign of the true q̈_d: −A sgn(sin ω t).
    Square,
}

impl Excitation {
    /// q̈_d at t for q_d = A sin(ω t).
    pub fn acceleration(self, a: f64, w: f64, t: f64) -> f64 {
        let s = (w * t).sin();
        match self {
            Excitation::Exact => -a * w * w * s,
            Excitation::Square => -a * if s >= 0.0 { 1.0 } else { -1.0 },
        }
    }
}

/// The law's gains and the reference.
#[derive(Debug, Clone, Copy)]
pub struct Setup {
    /// K_D.
    pub kd: f64,
    /// Λ.
    pub lambda: f64,
    /// K_θ⁻¹ = diag(·) for [I, F, G].
    pub k_theta_inv: [f64; 3],
    /// A (rad) and ω (rad/s) of q_d = A sin(ω t).
    pub amplitude: f64,
    /// ω, rad/s.
    pub omega: f64,
    /// Control period, s.
    pub dt: f64,
    /// Simulated time, s.
    pub duration: f64,
}

/// A run's record, one row per recorded instant.
#[derive(Debug, Clone, Default)]
pub struct PendulumRun {
    /// (t, e = q_d − q), rad.
    pub error: Vec<(f64, f64)>,
    /// (t, θ̂ = [I, F, G]).
    pub estimates: Vec<(f64, [f64; 3])>,
    /// When |q| passed 100 rad or became non-finite (the run stops there).
    pub diverged_at: Option<f64>,
    /// RMS of e over the run, rad.
    pub rms_error: f64,
}

impl PendulumRun {
    /// The last recorded θ̂.
    pub fn last(&self) -> [f64; 3] {
        self.estimates.last().map_or([f64::NAN; 3], |e| e.1)
    }
    /// max − min of estimate `k` over the run.
    pub fn range(&self, k: usize) -> f64 {
        let (lo, hi) = self
            .estimates
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), e| {
                (lo.min(e.1[k]), hi.max(e.1[k]))
            });
        hi - lo
    }
}

/// Runs the law from q = 0, q̇ = A ω (on the reference) with θ̂(0) = `theta0` on the plant `truth`
/// = [I, F, G] with gravity G sin(q − φ); records every 10 ms.
pub fn simulate(
    setup: &Setup,
    truth: [f64; 3],
    phi: f64,
    theta0: [f64; 3],
    excitation: Excitation,
) -> Result<PendulumRun, String> {
    let mut law = SlotineLi::new(
        vec![setup.kd],
        vec![setup.lambda],
        setup.k_theta_inv.to_vec(),
        Parameterization::Reduced { phi },
        DVector::from_row_slice(&theta0),
    );
    let (a, w) = (setup.amplitude, setup.omega);
    let [i, f, g] = truth;
    let accel = |q: f64, qd: f64, tau: f64| (tau - f * qd - g * (q - phi).sin()) / i;
    let (mut q, mut qd) = (0.0, a * w);
    let steps = (setup.duration / setup.dt).round() as usize;
    let every = ((0.01 / setup.dt).round() as usize).max(1);
    let mut reference = RefSample::zeros(1);
    let mut tau = [0.0];
    let mut run = PendulumRun::default();
    let mut sum_sq = 0.0;
    for k in 0..=steps {
        let t = k as f64 * setup.dt;
        reference.pos[0] = a * (w * t).sin();
        reference.vel[0] = a * w * (w * t).cos();
        reference.acc[0] = excitation.acceleration(a, w, t);
        let e = reference.pos[0] - q;
        sum_sq += e * e;
        if k % every == 0 {
            let th = law.estimate();
            run.error.push((t, e));
            run.estimates.push((t, [th[0], th[1], th[2]]));
        }
        if k == steps {
            break;
        }
        let sensors = Sensors {
            t,
            q: &[q],
            qd: &[qd],
            force: Vector3::zeros(),
        };
        let input = ControlInput {
            t,
            dt: setup.dt,
            sensors: &sensors,
            reference: &reference,
            model: None,
        };
        law.compute(&input, &mut tau)
            .map_err(|e| format!("slotine_li at t = {t} s: {e}"))?;
        // RK4 over the period with τ held (the controller's zero-order hold).
        let h = setup.dt;
        let k1 = (qd, accel(q, qd, tau[0]));
        let k2 = (
            qd + h / 2.0 * k1.1,
            accel(q + h / 2.0 * k1.0, qd + h / 2.0 * k1.1, tau[0]),
        );
        let k3 = (
            qd + h / 2.0 * k2.1,
            accel(q + h / 2.0 * k2.0, qd + h / 2.0 * k2.1, tau[0]),
        );
        let k4 = (qd + h * k3.1, accel(q + h * k3.0, qd + h * k3.1, tau[0]));
        q += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
        qd += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        if !q.is_finite() || q.abs() > 100.0 {
            run.diverged_at = Some(t + h);
            break;
        }
    }
    run.rms_error = (sum_sq / (steps + 1) as f64).sqrt();
    Ok(run)
}

/// The θ that best explains the true torque along the reference with the law's regressor
/// [q̈_d, q̇_d, sin(q_d − φ)] (least squares over one period of q_d). With tracking near perfect
/// the update θ̂̇ = K_θ⁻¹ Yᵀ σ stops only where Y θ̂ matches the torque the plant needs, so this is
/// where the estimates head: θ itself for the exact q̈_d, elsewhere for the square wave.
pub fn least_squares_limit(
    truth: [f64; 3],
    phi: f64,
    amplitude: f64,
    omega: f64,
    excitation: Excitation,
) -> Option<[f64; 3]> {
    let n = 20_000;
    let period = std::f64::consts::TAU / omega;
    let (mut ata, mut atb) = (Matrix3::zeros(), Vector3::zeros());
    for k in 0..n {
        // Midpoints, so that no sample falls on the square wave's jumps.
        let t = (k as f64 + 0.5) * period / n as f64;
        let (q, qd) = (
            amplitude * (omega * t).sin(),
            amplitude * omega * (omega * t).cos(),
        );
        let qdd_true = Excitation::Exact.acceleration(amplitude, omega, t);
        let y = Vector3::new(
            excitation.acceleration(amplitude, omega, t),
            qd,
            (q - phi).sin(),
        );
        let tau = truth[0] * qdd_true + truth[1] * qd + truth[2] * (q - phi).sin();
        ata += y * y.transpose();
        atb += y * tau;
    }
    let x = ata.lu().solve(&atb)?;
    Some([x[0], x[1], x[2]])
}

#[cfg(test)]
mod tests {
    use super::*;

    const SETUP: Setup = Setup {
        kd: 40.0,
        lambda: 300.0,
        k_theta_inv: [1e4, 100.0, 100.0],
        amplitude: 1.0,
        omega: 2.0,
        dt: 1e-4,
        duration: 2.0,
    };
    const TRUTH: [f64; 3] = [0.3, 0.1, 2.943];

    #[test]
    fn the_exact_acceleration_leaves_theta_as_the_limit() {
        let x = least_squares_limit(TRUTH, 0.0, 1.0, 2.0, Excitation::Exact).unwrap();
        for (a, b) in x.iter().zip(TRUTH) {
            assert!((a - b).abs() < 1e-9, "{x:?}");
        }
    }

    /// The seed's printed Ĝ(0) = 0.2933 under the exact q̈_d diverges; under the square wave it
    /// does not, and Ĝ climbs toward the least-squares limit.
    #[test]
    fn the_seed_estimate_diverges_only_with_the_exact_acceleration() {
        let seed = [0.29, 0.09, 0.2933];
        let exact = simulate(&SETUP, TRUTH, 0.0, seed, Excitation::Exact).unwrap();
        assert!(exact.diverged_at.is_some_and(|t| t < 1.0));
        let square = simulate(&SETUP, TRUTH, 0.0, seed, Excitation::Square).unwrap();
        assert!(square.diverged_at.is_none());
        assert!(square.last()[2] > 1.0, "{:?}", square.last());
    }
}
