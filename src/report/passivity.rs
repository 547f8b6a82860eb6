//! Report, "Energy and stability": the passivity observer and controller (`control::passivity`)
//! on hold references. The hold laws against their scenes (joint PD with gravity compensation,
//! compliance against a spring plate) are never flagged on either plant; the force loop with two
//! periods of force-sensor delay, its K_F above the critical gain `lti::sampled_force` predicts,
//! is flagged; with the passivity controller its contact force stays within the envelope the
//! observer guarantees (with g̃ = g the robot's kinetic energy plus the plate's spring energy
//! never exceeds their start plus E_c(0) − E_obs, so ½ f² / K ≤ ½ f₀² / K + E_c(0) − E_obs).
//!
//! The checks' computations ([`never_flagged`], [`force_envelope`]) take their inputs, so that the
//! unit tests below feed them a mutated input (a law's storage with the wrong K_P, a plate of the
//! wrong stiffness) and see the check fail.

use super::document::{format_number, Basis, Cell, Document};
use super::runs::plant_name;
use super::sampled::run_with;
use super::Context;
use crate::lti::sampled_force::SampledForceP;
use crate::run::Finished;
use crate::scene::PlantKind;

/// The hold scenes whose laws must never be flagged.
pub const HOLD_SCENES: [&str; 2] = ["scara3_pd_gravity", "scara3_compliance_equal"];
/// The force loop's scene.
pub const FORCE_SCENE: &str = "scara3_force_sampled";
/// What makes the force loop non-passive: two periods of force-sensor delay (K_F = 0.07 m/N is
/// above the two-period critical gain), started 0.05 mm below the one-period equilibrium.
pub const FORCE_SETS: [&str; 3] = [
    "sensors.force.delay=2",
    "robot.q0=[0.0, 1.2, 0.5049796]",
    "plant.duration=3.0",
];
const OBSERVE: &str = "controller.passivity.observe=true";
const ENABLED: &str = "controller.passivity.enabled=true";

/// What the observer said of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// The first time E_obs fell below −ε, s.
    pub flagged_at: Option<f64>,
    /// The smallest E_obs, J.
    pub energy_min: f64,
    /// ε at the end of the run, J.
    pub epsilon: f64,
    /// E_c(0), J.
    pub initial: f64,
}

/// The observer's verdict from a run's summary (`extra.passivity`).
pub fn verdict(out: &Finished) -> Result<Verdict, String> {
    let p = out
        .summary
        .extra
        .get("passivity")
        .ok_or("the run has no extra.passivity")?;
    let number = |key: &str| {
        p[key]
            .as_f64()
            .ok_or(format!("extra.passivity.{key} is not a number"))
    };
    Ok(Verdict {
        flagged_at: p["flagged_at"].as_f64(),
        energy_min: number("energy_min")?,
        epsilon: number("epsilon")?,
        initial: number("initial_energy")?,
    })
}

/// The hold check: E_obs never below −ε.
pub fn never_flagged(v: &Verdict) -> bool {
    v.flagged_at.is_none() && v.energy_min >= -v.epsilon
}

/// The envelope of a spring environment's force, N: √(f₀² + 2 K (E_c(0) − min(E_obs, 0) + ε)).
pub fn force_envelope(f0: f64, stiffness: f64, v: &Verdict) -> f64 {
    (f0 * f0 + 2.0 * stiffness * (v.initial - v.energy_min.min(0.0) + v.epsilon)).sqrt()
}

/// The largest contact force along z of a run, N, and its first.
fn force_z(out: &Finished) -> (f64, f64) {
    let s = &out.trace.samples;
    let peak = s.iter().map(|s| s.force.z).fold(f64::MIN, f64::max);
    (s.first().map_or(f64::NAN, |s| s.force.z), peak)
}

/// Writes the part.
pub fn passivity_part(doc: &mut Document, ctx: &Context) {
    doc.heading(3, "The passivity observer and controller");
    doc.paragraph(
        "Hannaford and Ryu's passivity observer at the law's port (τ_c = τ − g̃(q) against q̇; docs/design.md, *The passivity observer*): E_obs(t_k) = E_c(0) − Σ_j τ_c,jᵀ (q_(j+1) − q_j), exact under the zero-order hold, with E_c(0) the law's virtual spring energy at t = 0; a run is flagged when E_obs < −ε, ε = 1e-6 of the gross port energy + 1e-9 J. The hold laws must never be flagged; the force loop made non-passive by two periods of force-sensor delay must be, and with the passivity controller (the joint damping α = −E / (T q̇ᵀq̇) that keeps E_obs ≥ 0) its force must stay within the energy envelope √(f₀² + 2 K (E_c(0) − min E_obs + ε)).",
    );
    let mut rows = Vec::new();
    for name in HOLD_SCENES {
        let scene = match ctx.plan.scene(name) {
            Ok(s) => s,
            Err(e) => {
                doc.not_produced(&format!("passivity: {name}"), &e);
                continue;
            }
        };
        for plant in ctx.plan.plants_for(name) {
            let tag = plant_name(plant);
            let mut sets = vec![OBSERVE.to_string()];
            if ctx.plan.quick {
                sets.push(format!("plant.duration={}", super::QUICK_DURATION));
            }
            let v = match run_with(scene, &sets, plant).and_then(|out| verdict(&out)) {
                Ok(v) => v,
                Err(e) => {
                    doc.not_produced(&format!("passivity: {name} on {tag}"), &e);
                    continue;
                }
            };
            doc.check(
                &format!("passivity: {name} on {tag}: never flagged (E_obs ≥ −ε)"),
                Basis::Theory,
                v.energy_min,
                "J",
                &format!("≥ −{}", format_number(v.epsilon, 2)),
                never_flagged(&v),
            );
            rows.push(vec![
                Cell::text(name),
                Cell::text(tag),
                Cell::text("observer"),
                Cell::Num(v.initial, 4),
                Cell::Num(v.energy_min, 4),
                Cell::text(flag_text(&v)),
                Cell::text("—"),
            ]);
        }
    }
    force_rows(doc, ctx, &mut rows);
    doc.table(
        &[
            "scene",
            "plant",
            "run",
            "E_c(0) (J)",
            "min E_obs (J)",
            "flagged",
            "peak f_z (N)",
        ],
        &rows,
    );
}

fn flag_text(v: &Verdict) -> String {
    match v.flagged_at {
        Some(t) => format!("at {} s", format_number(t, 3)),
        None => "no".into(),
    }
}

/// The delayed force loop without and with the passivity controller, on the analytic plant
/// (its plate is the massless spring the envelope assumes).
fn force_rows(doc: &mut Document, ctx: &Context, rows: &mut Vec<Vec<Cell>>) {
    let what = format!("passivity: {FORCE_SCENE}, d = 2");
    if ctx.plan.quick {
        doc.paragraph(&format!("{what}: quick mode: not run."));
        return;
    }
    let scene = match ctx.plan.scene(FORCE_SCENE) {
        Ok(s) => s,
        Err(e) => return doc.not_produced(&what, &e),
    };
    let fl = match super::sampled_force::force_loop(scene) {
        Ok(f) => f,
        Err(e) => return doc.not_produced(&what, &e),
    };
    let critical = |delay| {
        SampledForceP {
            delay,
            kf: 0.0,
            ..fl.law
        }
        .critical_kf(&fl.plate)
        .map_err(|e| e.to_string())
    };
    let kc2 = match critical(2) {
        Ok(k) => k,
        Err(e) => return doc.not_produced(&what, &e),
    };
    doc.check(
        &format!("{what}: the scene's K_F is above the two-period critical K_F"),
        Basis::Theory,
        fl.law.kf / kc2,
        "× critical",
        "> 1",
        fl.law.kf > kc2,
    );
    let run = |extra: &str| {
        let mut sets: Vec<String> = FORCE_SETS.iter().map(|s| s.to_string()).collect();
        sets.push(extra.to_string());
        let out = run_with(scene, &sets, PlantKind::Analytic)?;
        Ok::<_, String>((verdict(&out)?, force_z(&out)))
    };
    let (off, (_, peak_off)) = match run(OBSERVE) {
        Ok(r) => r,
        Err(e) => return doc.not_produced(&format!("{what} without the controller"), &e),
    };
    let (on, (f0, peak_on)) = match run(ENABLED) {
        Ok(r) => r,
        Err(e) => return doc.not_produced(&format!("{what} with the controller"), &e),
    };
    let envelope = force_envelope(f0, fl.plate.stiffness, &on);
    doc.check(
        &format!("{what}, K_F = {} m/N: flagged", format_number(fl.law.kf, 3)),
        Basis::Theory,
        off.energy_min,
        "J",
        &format!("< −{}", format_number(off.epsilon, 2)),
        !never_flagged(&off),
    );
    doc.check(
        &format!("{what}, with the passivity controller: peak f_z within the energy envelope"),
        Basis::Theory,
        peak_on,
        "N",
        &format!("≤ {}", format_number(envelope, 5)),
        peak_on <= envelope,
    );
    doc.check(
        &format!("{what}, without the controller: peak f_z leaves the envelope"),
        Basis::Theory,
        peak_off,
        "N",
        &format!("> {}", format_number(envelope, 5)),
        peak_off > envelope,
    );
    for (label, v, peak) in [
        ("observer", &off, peak_off),
        ("observer + controller", &on, peak_on),
    ] {
        rows.push(vec![
            Cell::Text(format!("{FORCE_SCENE}, d = 2")),
            Cell::text(plant_name(PlantKind::Analytic)),
            Cell::text(label),
            Cell::Num(v.initial, 4),
            Cell::Num(v.energy_min, 4),
            Cell::text(flag_text(v)),
            Cell::Num(peak, 4),
        ]);
    }
    doc.paragraph(&format!(
        "The two-period critical K_F of the loop is {} m/N (the scene's {} m/N is stable with one period); without the controller the force grows into a limit cycle that loses the contact, with it the force peaks at {} N, within the envelope's {} N.",
        format_number(kc2, 4),
        format_number(fl.law.kf, 3),
        format_number(peak_on, 5),
        format_number(envelope, 5),
    ));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::passivity::{PassivityConfig, PassivityObserver};

    /// A PD hold on a 1-DoF free mass, integrated exactly, observed with E_c(0) = ½ k_model q0².
    fn hold(k_model: f64) -> Verdict {
        let (m, k, b, t) = (2.0, 100.0, 5.0, 1e-3);
        let mut o = PassivityObserver::new(1, t, &PassivityConfig::default());
        let (mut q, mut v) = (0.1, 0.0);
        for step in 0..3000 {
            o.observe(step as f64 * t, &[q]);
            let mut tau = [-k * q - b * v];
            o.inject(0.5 * k_model * 0.01, &[0.0], &[v], &mut tau);
            o.hold(&tau);
            let a = tau[0] / m;
            q += v * t + 0.5 * a * t * t;
            v += a * t;
        }
        Verdict {
            flagged_at: o.flagged_at(),
            energy_min: o.energy_min(),
            epsilon: o.epsilon(),
            initial: o.initial(),
        }
    }

    #[test]
    fn the_hold_check_fails_on_a_law_whose_storage_is_mistaken() {
        assert!(never_flagged(&hold(100.0)));
        // The storage of a spring half as stiff as the law's: the energy released exceeds it.
        assert!(!never_flagged(&hold(50.0)));
    }

    #[test]
    fn the_envelope_check_fails_on_a_plate_of_the_wrong_stiffness() {
        // tests/passivity.rs's run: f0 = 4.9796 N, E_c(0) = 2.52e-4 J, peak 5.0287 N.
        let v = Verdict {
            flagged_at: None,
            energy_min: 5.3e-6,
            epsilon: 1.0e-9,
            initial: 2.5228e-4,
        };
        let (f0, peak) = (4.9796, 5.0287);
        assert!(peak <= force_envelope(f0, 1000.0, &v));
        assert!(peak > force_envelope(f0, 100.0, &v));
    }
}
