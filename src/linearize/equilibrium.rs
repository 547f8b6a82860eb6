//! The closed loop's rest state: q̇ = 0, q̈ = 0 and the law's states fixed, for a reference that
//! holds still, by Newton's method on those equations (their Jacobian by central differences,
//! the step by least squares so that a state the equations do not fix leaves the solve
//! well posed, halved while it does not reduce the residual).

use nalgebra::DMatrix;

use super::law::LawModel;
use super::plant::PlantModel;
use super::LinearizeError;
use crate::reference::{RefSample, Reference};
use crate::scene::Scene;

/// The residual below which the equations hold (q̈ in rad/s² or m/s², the law's state rates
/// in their units per second).
const TOLERANCE: f64 = 1e-9;
/// The weight of the law's states against q in the least-squares step.
const STATE_WEIGHT: f64 = 1e-3;
/// Newton iterations before giving up.
const ITERATIONS: usize = 100;

/// The time from which the reference is taken to rest: the last quarter of the run.
pub(super) fn rest_time(scene: &Scene) -> f64 {
    0.75 * scene.plant.duration
}

/// The reference over the run's last quarter (nine times): refused unless it holds still there
/// (a hold reference, or a move that has ended). Its value at the run's end is the equilibrium's.
pub(super) fn check_hold(scene: &Scene, reference: &dyn Reference) -> Result<(), LinearizeError> {
    let end = scene.plant.duration;
    let mut last = RefSample::zeros(reference.dim());
    let mut r = last.clone();
    reference.sample_into(end, &mut last);
    for k in 0..=8 {
        let t = rest_time(scene) + (end - rest_time(scene)) * k as f64 / 8.0;
        reference.sample_into(t, &mut r);
        let moved = (&r.pos - &last.pos).amax() > 1e-12 * (1.0 + last.pos.amax())
            || r.vel.amax() > 0.0
            || r.acc.amax() > 0.0
            || r.orientation != last.orientation;
        if moved {
            return Err(super::no_equilibrium(
                scene,
                &format!(
                    "a reference that still moves at t = {t} s (an equilibrium needs one at rest over the run's last quarter)"
                ),
            ));
        }
    }
    Ok(())
}

/// The residual (q̈, (z' − z)/T) at q̇ = 0; `None` where the law or the plant fails.
fn residual(
    plant: &mut PlantModel,
    law: &mut LawModel,
    y: &[f64],
    period: f64,
) -> Option<Vec<f64>> {
    let n = plant.dof();
    let (q, z) = y.split_at(n);
    let qd = vec![0.0; n];
    let f = plant.contact_force(q, &qd);
    let mut u = q.to_vec();
    u.extend_from_slice(&qd);
    u.extend_from_slice(f.as_slice());
    let mut tau = vec![0.0; n];
    let mut z_next = vec![0.0; z.len()];
    law.eval(&u, z, period, &mut tau, &mut z_next).ok()?;
    let (applied, _) = plant.applied(&tau);
    let qdd = plant.acceleration(q, &qd, &applied)?;
    let mut r: Vec<f64> = qdd.iter().copied().collect();
    r.extend(z_next.iter().zip(z).map(|(a, b)| (a - b) / period));
    r.iter().all(|v| v.is_finite()).then_some(r)
}

fn norm(r: &[f64]) -> f64 {
    r.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// (q, z) at rest from (q0, z0); the reason otherwise.
pub(super) fn newton(
    plant: &mut PlantModel,
    law: &mut LawModel,
    q0: &[f64],
    z0: &[f64],
    period: f64,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let n = plant.dof();
    let mut y = q0.to_vec();
    y.extend_from_slice(z0);
    let dim = y.len();
    let fail = |why: &str| why.to_string();
    let mut r = residual(plant, law, &y, period)
        .ok_or_else(|| fail("a law or plant that fails at the start"))?;
    for _ in 0..ITERATIONS {
        if norm(&r) < TOLERANCE {
            break;
        }
        let mut jac = DMatrix::zeros(dim, dim);
        for j in 0..dim {
            let h = 1e-7 * y[j].abs().max(1.0);
            let (mut yp, mut ym) = (y.clone(), y.clone());
            yp[j] += h;
            ym[j] -= h;
            let (Some(rp), Some(rm)) = (
                residual(plant, law, &yp, period),
                residual(plant, law, &ym, period),
            ) else {
                return Err(fail("a law or plant that fails near the search's state"));
            };
            for i in 0..dim {
                jac[(i, j)] = (rp[i] - rm[i]) / (2.0 * h);
            }
        }
        // Where the equations leave a direction free, the least-squares step moves q rather than
        // the law's states (their columns weigh 1e-3): a state the present regime does not fix
        // (an integral held out of contact) keeps the value the law's own steps gave it.
        for j in n..dim {
            jac.column_mut(j).scale_mut(STATE_WEIGHT);
        }
        let rhs = nalgebra::DVector::from_column_slice(&r);
        let svd = jac.svd(true, true);
        let tol = 1e-12 * svd.singular_values.max().max(f64::MIN_POSITIVE);
        let Ok(mut step) = svd.solve(&rhs, tol) else {
            return Err(fail("a singular search"));
        };
        for j in n..dim {
            step[j] *= STATE_WEIGHT;
        }
        // Halve the step until the residual falls.
        let mut scale = 1.0;
        let mut accepted = false;
        for _ in 0..30 {
            let trial: Vec<f64> = y
                .iter()
                .zip(step.iter())
                .map(|(a, d)| a - scale * d)
                .collect();
            if let Some(rt) = residual(plant, law, &trial, period) {
                if norm(&rt) < norm(&r) {
                    y = trial;
                    r = rt;
                    accepted = true;
                    break;
                }
            }
            scale *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    let left = norm(&r);
    if left < 1e3 * TOLERANCE {
        Ok((y[..n].to_vec(), y[n..].to_vec()))
    } else {
        let (worst, value) =
            r.iter().enumerate().fold(
                (0, 0.0),
                |(wi, wv), (i, v)| if v.abs() > wv { (i, v.abs()) } else { (wi, wv) },
            );
        let what = if worst < n {
            format!("joint {worst}'s acceleration {value:.3e} at the nearest rest state found")
        } else {
            format!(
                "the law's state {} moving at {value:.3e}/s at the nearest rest state found",
                worst - n
            )
        };
        Err(what)
    }
}
