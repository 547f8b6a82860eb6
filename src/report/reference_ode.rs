//! A reference trajectory for the free fall, integrated independently of both plants: classical
//! fixed-step Runge–Kutta 4 on the closed-form model q̈ = M⁻¹(τ − c − g − F_v q̇). The seed compared
//! its ode45 run with a commercial multibody code; this stands in for that second code. The
//! analytic plant uses adaptive Dormand–Prince instead, and rapier its own multibody, so agreement
//! here is agreement between different integrators of the same equations.

use crate::dynamics::Dynamics;
use nalgebra::DVector;

/// One sample: (t, q, q̇).
pub type State = (f64, Vec<f64>, Vec<f64>);

/// The samples at t = 0, `sample_dt`, 2 `sample_dt`, … up to `duration`, each (t, q, q̇), from RK4
/// at `substeps` steps per sample (zero torque). `Err` if M stops being positive definite.
pub fn rk4_free_motion(
    model: &mut dyn Dynamics,
    q0: &[f64],
    qd0: &[f64],
    sample_dt: f64,
    substeps: usize,
    duration: f64,
) -> Result<Vec<State>, String> {
    let n = q0.len();
    let h = sample_dt / substeps as f64;
    let tau = vec![0.0; n];
    let mut acc = DVector::zeros(n);
    let mut f = |q: &[f64], qd: &[f64]| -> Result<Vec<f64>, String> {
        if model.forward_dynamics(q, qd, &tau, &mut acc) {
            Ok(acc.iter().copied().collect())
        } else {
            Err("the mass matrix is not positive definite".into())
        }
    };
    let samples = (duration / sample_dt).round() as usize;
    let (mut q, mut qd) = (q0.to_vec(), qd0.to_vec());
    let mut out = vec![(0.0, q.clone(), qd.clone())];
    let axpy = |x: &[f64], k: &[f64], a: f64| -> Vec<f64> {
        x.iter().zip(k).map(|(x, k)| x + a * k).collect()
    };
    for k in 1..=samples {
        for _ in 0..substeps {
            let a1 = f(&q, &qd)?;
            let v1 = qd.clone();
            let (q2, qd2) = (axpy(&q, &v1, h / 2.0), axpy(&qd, &a1, h / 2.0));
            let a2 = f(&q2, &qd2)?;
            let v2 = qd2;
            let (q3, qd3) = (axpy(&q, &v2, h / 2.0), axpy(&qd, &a2, h / 2.0));
            let a3 = f(&q3, &qd3)?;
            let v3 = qd3;
            let (q4, qd4) = (axpy(&q, &v3, h), axpy(&qd, &a3, h));
            let a4 = f(&q4, &qd4)?;
            let v4 = qd4;
            for i in 0..n {
                q[i] += h / 6.0 * (v1[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
                qd[i] += h / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
            }
        }
        out.push((k as f64 * sample_dt, q.clone(), qd.clone()));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analytic::closed_form;

    /// RK4's error falls as h⁴: halving the step cuts the gap to a finer run by about 16.
    #[test]
    fn rk4_converges_at_fourth_order_on_the_free_fall() {
        let model = crate::testing::model("planar2");
        let mut dynamics = closed_form(&model).unwrap();
        let run = |sub: usize, d: &mut dyn Dynamics| {
            rk4_free_motion(d, &[0.0, 0.0], &[0.0, 0.0], 0.01, sub, 1.0).unwrap()
        };
        let (a, b, fine) = (
            run(2, &mut *dynamics),
            run(4, &mut *dynamics),
            run(64, &mut *dynamics),
        );
        let gap = |x: &[State]| {
            x.iter()
                .zip(&fine)
                .flat_map(|(s, f)| s.1.iter().zip(&f.1).map(|(p, r)| (p - r).abs()))
                .fold(0.0, f64::max)
        };
        let ratio = gap(&a) / gap(&b);
        // h⁴ gives 16; the h⁵ term and the chaotic growth of the double pendulum move it a little.
        assert!((12.0..=20.0).contains(&ratio), "ratio {ratio}");
    }
}
