//! Report part: seed 001 assignment 14 (Figure 15.3) at the seed's own integral gain K_I = 4,
//! scenes/scara3_force_pi_seed.toml, against the force loop linearised along the plate normal.
//!
//! The `force` law along the normal n (docs/interaction_control.md): with δ = (p − x) · n the
//! depth below the rest surface, f_w = K δ the plate's push, f̂ the low-passed force
//! (f̂' = ω_c (f_w − f̂)), I' = K_I (f_d − f̂) the integral term (m, as the run records it) and
//! δ_F = K_F (f_d − f̂) + I the commanded depth, the exact-model inner loop gives
//!   δ̈ = K_Pi (δ_F − δ) − K_Di δ̇ − (f_w − f̂)/Λ,
//! the last term being the part of the contact force the law does not cancel (it cancels the
//! filtered f̂ through Jᵀ n, the plate pushes with f_w; Λ the arm's inertia along n). In the
//! state (δ, δ̇, f̂, I) that is ẋ = A x + b, linear, exact on the analytic plant's spring plate
//! once the tool touches it (the controller's 1 ms hold aside). Its slowest eigenvalue sets how
//! fast f reaches f_d: for the seed's gains about −0.90 /s (not K_I K/(1 + K_F K) = 0.78 /s, the
//! rate an instantaneous inner loop would give).

use super::document::{format_number, Basis, Cell, Document};
use super::plot::{Figure, Panel, Series};
use super::runs::{plant_name, Job};
use super::series;
use super::Context;
use crate::analytic::closed_form;
use crate::config::PerAxis;
use crate::dynamics::opspace::OperationalSpace;
use crate::record::Trace;
use crate::scene::{ObjectConfig, PlantKind, Scene};
use nalgebra::{Matrix4, Vector3, Vector4};

/// The seed's variant: K_I = 4 m/(N s), 10 s.
pub const SEED_SCENE: &str = "scara3_force_pi_seed";
/// The instants at which the force is read, s (the end of the scene's run is the second).
pub const READ_AT: [f64; 2] = [4.0, 10.0];
/// How far the measured decay rate may be from the linear loop's slowest pole, relative: the
/// 1 ms hold and (on rapier) the plate's own mass shift the pole by a few 0.1 %.
pub const RATE_TOLERANCE: f64 = 0.02;
/// How far f − f_d at [`READ_AT`] may be from the linear loop's prediction, relative (analytic).
pub const TRANSIENT_TOLERANCE: f64 = 0.02;
/// The seed's "zero steady error" at the end of the 10 s run: |f − f_d| / f_d.
pub const FINAL_TOLERANCE: f64 = 1e-4;

/// The force loop of the `force` law along the plate normal, linearised (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct NormalLoop {
    /// Inner loop's K_Pi along n, 1/s².
    pub kp_inner: f64,
    /// Inner loop's K_Di along n, 1/s.
    pub kd_inner: f64,
    /// K_F, m/N.
    pub kf: f64,
    /// K_I, m/(N s).
    pub ki: f64,
    /// The plate's stiffness K, N/m.
    pub stiffness: f64,
    /// The force filter's cut-off as a rate, ω_c = 2π f_c, rad/s (∞ without a filter).
    pub filter_rate: f64,
    /// The arm's inertia along n, Λ, kg.
    pub inertia: f64,
    /// The desired force f_d, N.
    pub fd: f64,
}

/// A per-axis gain seen along the unit normal n (diagonal gains: Σ k_i n_i²).
fn along(gains: Option<&PerAxis>, n: &Vector3<f64>) -> Option<f64> {
    let k = gains?.resolve(3)?;
    Some((0..3).map(|i| k[i] * n[i] * n[i]).sum())
}

impl NormalLoop {
    /// The loop of a `force` scene against a spring plate, with Λ given; None if the scene is
    /// not one (another law, no plate stiffness, a gain missing).
    pub fn from_scene(scene: &Scene, inertia: f64) -> Option<(Self, Vector3<f64>, Vector3<f64>)> {
        let c = &scene.controller;
        if c.kind != "force" {
            return None;
        }
        let (point, n, k) = scene.objects.iter().find_map(|o| match o {
            ObjectConfig::Wall(w) => Some((
                Vector3::from(w.point),
                Vector3::from(w.normal).normalize(),
                w.stiffness?,
            )),
            _ => None,
        })?;
        let lp = NormalLoop {
            kp_inner: along(c.inner_kp.as_ref(), &n)?,
            kd_inner: along(c.inner_kd.as_ref(), &n)?,
            kf: along(c.kf.as_ref(), &n)?,
            ki: along(c.ki_f.as_ref(), &n).unwrap_or(0.0),
            stiffness: k,
            filter_rate: c
                .force_filter_hz
                .map_or(f64::INFINITY, |hz| 2.0 * std::f64::consts::PI * hz),
            inertia,
            fd: c.fd?,
        };
        Some((lp, point, n))
    }

    /// A and b of ẋ = A x + b, x = (δ, δ̇, f̂, I). Without a filter f̂ follows K δ within a
    /// microsecond (ω_c = 1e6 /s stands in for ∞).
    fn system(&self) -> (Matrix4<f64>, Vector4<f64>) {
        let (kp, kd, kf, ki, k, m) = (
            self.kp_inner,
            self.kd_inner,
            self.kf,
            self.ki,
            self.stiffness,
            self.inertia,
        );
        let wc = self.filter_rate.min(1e6);
        let a = Matrix4::new(
            0.0,
            1.0,
            0.0,
            0.0,
            -kp - k / m,
            -kd,
            -kp * kf + 1.0 / m,
            kp,
            wc * k,
            0.0,
            -wc,
            0.0,
            0.0,
            0.0,
            -ki,
            0.0,
        );
        let b = Vector4::new(0.0, kp * kf * self.fd, 0.0, ki * self.fd);
        (a, b)
    }

    /// The slowest decay rate of the loop, 1/s (minus the largest real part of A's eigenvalues).
    pub fn slowest_rate(&self) -> f64 {
        let (a, _) = self.system();
        -a.complex_eigenvalues()
            .iter()
            .map(|l| l.re)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The plate's push f_w = K δ at `t` from the state `x0` at `t0`:
    /// x(t) = x_eq + e^{A (t − t0)} (x0 − x_eq).
    pub fn force_at(&self, x0: &Vector4<f64>, t0: f64, t: f64) -> Option<f64> {
        let (a, b) = self.system();
        // Without an integral (K_I = 0) A is singular and the loop has no unique equilibrium.
        let x_eq = -a.lu().solve(&b)?;
        let x = x_eq + (a * (t - t0)).exp() * (x0 - x_eq);
        Some(self.stiffness * x[0])
    }
}

/// The force f_w = n · f of the sample nearest `t`.
fn force_near(trace: &Trace, n: &Vector3<f64>, t: f64) -> Option<(f64, f64)> {
    let s = trace
        .samples
        .iter()
        .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))?;
    Some((s.t, n.dot(&s.force)))
}

/// The decay rate of f − f_d between two readings, 1/s: ln((f1 − f_d)/(f2 − f_d)) / (t2 − t1).
pub fn measured_rate(fd: f64, (t1, f1): (f64, f64), (t2, f2): (f64, f64)) -> Option<f64> {
    let r = ((f1 - fd) / (f2 - fd)).ln() / (t2 - t1);
    r.is_finite().then_some(r)
}

/// The rate check: the run's measured decay rate against the loop's slowest pole, relative.
/// Returns (the gap, pass).
pub fn rate_check(lp: &NormalLoop, measured: f64) -> (f64, bool) {
    let theory = lp.slowest_rate();
    let gap = (measured - theory).abs() / theory;
    (gap, gap <= RATE_TOLERANCE)
}

/// The transient check: f − f_d at each reading against the loop's prediction from `x0` at
/// `t0`, the worst relative gap. Returns (the gap, pass).
pub fn transient_check(
    lp: &NormalLoop,
    x0: &Vector4<f64>,
    t0: f64,
    readings: &[(f64, f64)],
) -> Option<(f64, bool)> {
    let mut worst = 0.0f64;
    for (t, f) in readings {
        let predicted = lp.force_at(x0, t0, *t)?;
        worst = worst.max(((f - lp.fd) - (predicted - lp.fd)).abs() / (predicted - lp.fd).abs());
    }
    Some((worst, worst <= TRANSIENT_TOLERANCE))
}

/// The state (δ, δ̇, f̂, I) at the first sample in contact, and its time.
fn first_contact(
    trace: &Trace,
    point: &Vector3<f64>,
    n: &Vector3<f64>,
    model: &std::sync::Arc<crate::multibody::Model>,
) -> Result<(f64, Vector4<f64>), String> {
    let s = trace
        .samples
        .iter()
        .find(|s| n.dot(&s.force) > 0.0)
        .ok_or("the run never touches the plate")?;
    let mut dynamics = closed_form(model).map_err(|e| e.to_string())?;
    let mut os = OperationalSpace::new(model.clone()).map_err(|e| e.to_string())?;
    let terms = os
        .compute(&mut *dynamics, &s.q, &s.qd)
        .map_err(|e| e.to_string())?;
    let v = Vector3::from_column_slice(terms.xd.as_slice());
    let filtered = s.force_filtered.unwrap_or(s.force);
    let integral = s
        .extras
        .iter()
        .find(|(k, _)| k == "force_integral")
        .map_or(0.0, |(_, v)| *v);
    Ok((
        s.t,
        Vector4::new(
            n.dot(&(point - s.ee)),
            -n.dot(&v),
            n.dot(&filtered),
            integral,
        ),
    ))
}

/// Writes the part (section 4): the seed's K_I = 4 on both plants against the linear loop.
pub fn write(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(
        3,
        "Seed 001 assignment 14: force control with the seed's K_I = 4",
    );
    doc.source("seed 001 assignment 14 (Figure 15.3: C_F = K_F + K_I/s with K_F = 5, K_I = 4, \"zero steady error\")");
    let scene = ctx.plan.scene(SEED_SCENE)?;
    let model = ctx.plan.robot("scara3")?;
    // Λ along n at the start posture (scara3's quill: m3 in every posture).
    let mut dynamics = closed_form(&model).map_err(|e| e.to_string())?;
    let mut os = OperationalSpace::new(model.clone()).map_err(|e| e.to_string())?;
    let q0 = scene.robot.q0.clone();
    let terms = os
        .compute(&mut *dynamics, &q0, &vec![0.0; q0.len()])
        .map_err(|e| e.to_string())?;
    let (_, _, n) = NormalLoop::from_scene(scene, 1.0)
        .ok_or("scenes/scara3_force_pi_seed.toml is not a force law against a spring plate")?;
    let lambda_inv = terms
        .lambda
        .clone()
        .try_inverse()
        .ok_or("Λ is singular at the start posture")?;
    let nv = nalgebra::DVector::from_column_slice(n.as_slice());
    let inertia = 1.0 / (nv.transpose() * &lambda_inv * &nv)[(0, 0)];
    let (lp, point, n) = NormalLoop::from_scene(scene, inertia)
        .ok_or("scenes/scara3_force_pi_seed.toml lost its force law")?;
    let rate = lp.slowest_rate();
    let instant = lp.ki * lp.stiffness / (1.0 + lp.kf * lp.stiffness);
    doc.paragraph(&format!(
        "scenes/scara3_force_pi_seed.toml is scenes/scara3_force_pi.toml at the seed's gains, K_F = {} m/N and K_I = {} m/(N s), run for 10 s: it is the seed's Figure 15.3. scenes/scara3_force_pi.toml keeps K_I = 20 as the faster variant (it settles within its 4 s); the settled-values table below has both. Linearised along the plate normal (src/report/force_loop.rs: inner loop K_Pi = {}, K_Di = {}, plate K = {} N/m, force filter ω_c = {} rad/s, Λ = {} kg), the loop's slowest pole is −{} /s: f − f_d shrinks by e every {} s, slower than the {} /s an instantaneous inner loop would give (K_I K/(1 + K_F K)), because the overdamped inner loop follows the depth command at only K_Pi/K_Di = {} /s. The seed's claim, zero steady-state error, holds; it takes about 10 s to get within 1e-4 of f_d.",
        lp.kf,
        lp.ki,
        lp.kp_inner,
        lp.kd_inner,
        lp.stiffness,
        format_number(lp.filter_rate, 4),
        format_number(lp.inertia, 4),
        format_number(rate, 5),
        format_number(1.0 / rate, 3),
        format_number(instant, 3),
        format_number(lp.kp_inner / lp.kd_inner, 3),
    ));
    let mut rows = Vec::new();
    let mut panel = Panel::new("K_I = 4: f_w − f_d (log scale)", "t (s)", "|f_w − f_d| (N)");
    panel.log_y = true;
    for plant in ctx.plan.plants_for(SEED_SCENE) {
        let o = ctx.runs.get(&Job::new(SEED_SCENE, plant))?;
        let tr = &o.trace;
        let tag = plant_name(plant);
        let end = tr.samples.last().map_or(0.0, |s| s.t);
        if end < READ_AT[1] - 1e-9 {
            // A cut run (`--quick`) has no 4 s and 10 s readings: say so, as a failed check.
            doc.check(
                &format!(
                    "scara3_force_pi_seed (K_I = 4) on {tag}: the run reaches {} s",
                    READ_AT[1]
                ),
                Basis::Theory,
                end,
                "s",
                &format!("≥ {} s", READ_AT[1]),
                false,
            );
            continue;
        }
        let readings: Vec<(f64, f64)> = READ_AT
            .iter()
            .map(|t| force_near(tr, &n, *t))
            .collect::<Option<_>>()
            .ok_or("the run has no samples")?;
        let measured = measured_rate(lp.fd, readings[0], readings[1])
            .ok_or("f − f_d changes sign between the readings (the run is too short)")?;
        let (gap, pass) = rate_check(&lp, measured);
        doc.check(
            &format!(
                "scara3_force_pi_seed (K_I = 4) on {tag}: decay rate of f − f_d over {}–{} s = the linear loop's slowest pole ({} /s)",
                readings[0].0, readings[1].0,
                format_number(rate, 4)
            ),
            Basis::Theory,
            gap,
            "rel.",
            &format!("≤ {}", format_number(RATE_TOLERANCE, 1)),
            pass,
        );
        let final_gap = (readings[1].1 - lp.fd).abs() / lp.fd;
        doc.check(
            &format!(
                "scara3_force_pi_seed (K_I = 4) on {tag}: f at {} s = f_d (the seed's zero steady-state error)",
                readings[1].0
            ),
            Basis::Seed,
            final_gap,
            "rel.",
            &format!("≤ {}", format_number(FINAL_TOLERANCE, 1)),
            final_gap <= FINAL_TOLERANCE,
        );
        panel.series.push(Series::line(
            tag,
            series::curve(tr, |s| (n.dot(&s.force) - lp.fd).abs())
                .into_iter()
                .filter(|(t, v)| *t >= 1.0 && *v > 0.0)
                .collect(),
        ));
        let mut predicted = [f64::NAN; 2];
        if plant == PlantKind::Analytic {
            let (t0, x0) = first_contact(tr, &point, &n, &model)?;
            for (p, (t, _)) in predicted.iter_mut().zip(&readings) {
                *p = lp
                    .force_at(&x0, t0, *t)
                    .ok_or("the linear loop is singular")?;
            }
            let (gap, pass) =
                transient_check(&lp, &x0, t0, &readings).ok_or("the linear loop is singular")?;
            doc.check(
                &format!(
                    "scara3_force_pi_seed (K_I = 4) on {tag}: f − f_d at {} s and {} s = the linear loop's from the first contact",
                    readings[0].0, readings[1].0
                ),
                Basis::Theory,
                gap,
                "rel.",
                &format!("≤ {}", format_number(TRANSIENT_TOLERANCE, 1)),
                pass,
            );
            panel.series.push(Series::dashed(
                "linear loop from the first contact",
                (0..=200)
                    .map(|k| t0 + (readings[1].0 - t0) * k as f64 / 200.0)
                    .filter_map(|t| Some((t, (lp.force_at(&x0, t0, t)? - lp.fd).abs())))
                    .collect(),
            ));
        }
        let cell = |v: f64| {
            if v.is_finite() {
                Cell::Num(v, 6)
            } else {
                Cell::text("—")
            }
        };
        rows.push(vec![
            Cell::text(tag),
            Cell::Num(readings[0].1, 6),
            cell(predicted[0]),
            Cell::Num(readings[1].1, 7),
            cell(predicted[1]),
            Cell::Num(measured, 4),
            Cell::Num(rate, 4),
        ]);
    }
    doc.table(
        &[
            "plant",
            "f_w at 4 s (N)",
            "linear loop (N)",
            "f_w at 10 s (N)",
            "linear loop (N)",
            "decay rate 4–10 s (1/s)",
            "slowest pole (1/s)",
        ],
        &rows,
    );
    doc.paragraph("On the analytic plant the plate is the model's spring, and the linear loop started from the run's state at its first contact sample predicts the force to within the controller's 1 ms hold. On rapier the first touch kicks the 0.1 kg plate away (one contact loss; the integral is re-seeded on re-contact, docs/interaction_control.md), so the force starts its slow decay from a smaller error, and only its rate and end value are compared.");
    doc.figure(
        Figure::new("interaction_force_pi_seed_decay.png", vec![panel]),
        "scara3_force_pi_seed (K_I = 4): |f_w − f_d| on a log scale from t = 1 s on both plants, with the linear loop's prediction from the analytic run's first contact (dashed); the straight tail is the slowest pole.",
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// scenes/scara3_force_pi_seed.toml's loop (Λ = m3 = 0.1 kg).
    fn seed_loop() -> NormalLoop {
        NormalLoop {
            kp_inner: 40.0,
            kd_inner: 300.0,
            kf: 5.0,
            ki: 4.0,
            stiffness: 10.0,
            filter_rate: 2.0 * std::f64::consts::PI * 5.0,
            inertia: 0.1,
            fd: 0.5,
        }
    }

    /// The analytic plant's readings of the seed's scene at 4 s and 10 s.
    const READINGS: [(f64, f64); 2] = [(4.0, 0.502_847_5), (10.0, 0.500_012_744)];

    #[test]
    fn the_slowest_pole_is_the_dominant_real_root() {
        // With a fast filter and no uncancelled force the loop reduces to
        // s² + a (1 + K_F K) s + a K_I K = 0 (a = K_Pi/K_Di) for the slow pair.
        let r = seed_loop().slowest_rate();
        assert!((r - 0.90194).abs() < 1e-4, "{r}");
        let a: f64 = 40.0 / 300.0;
        let (p, q) = (a * 51.0, a * 40.0);
        let reduced = (p - (p * p - 4.0 * q).sqrt()) / 2.0;
        assert!((r - reduced).abs() < 0.01, "{r} against {reduced}");
    }

    #[test]
    fn the_rate_check_passes_on_the_run_and_fails_with_the_faster_gain() {
        let measured = measured_rate(0.5, READINGS[0], READINGS[1]).unwrap();
        assert!(rate_check(&seed_loop(), measured).1);
        // The loop of scenes/scara3_force_pi.toml (K_I = 20) against the K_I = 4 run.
        let fast = NormalLoop {
            ki: 20.0,
            ..seed_loop()
        };
        assert!(!rate_check(&fast, measured).1);
        // A plate 20 % stiffer than the scene's.
        let stiff = NormalLoop {
            stiffness: 12.0,
            ..seed_loop()
        };
        assert!(!rate_check(&stiff, measured).1);
    }

    #[test]
    fn the_transient_check_fails_with_a_wrong_inner_gain() {
        // The analytic run's first contact sample (t = 0.44 s).
        let x0 = Vector4::new(1.141_69e-4, 0.333_464, 3.531e-5, 1.999_86e-3);
        assert!(
            transient_check(&seed_loop(), &x0, 0.44, &READINGS)
                .unwrap()
                .1
        );
        let wrong = NormalLoop {
            kp_inner: 48.0,
            ..seed_loop()
        };
        assert!(!transient_check(&wrong, &x0, 0.44, &READINGS).unwrap().1);
    }
}
