//! Report part "Energy audit" of the section "Energy and stability": the energy balance of every
//! shipped scene on both plants (the analytic plant where it has a model of the scene's
//! objects), from runs with the audit on (`[record] energy`, `run::energy`) cut to
//! [`DURATION`].
//!
//! The check is the analytic plant's bound: R = ΔT + ΔV − W_c − W_e + D within 1e-6 × max
//! |T + V| + 1e-9 J. [`balance`] recomputes R from the trace on its own (T and V from the
//! plant's model at each sample's q, q̇, W_c from the recorded torques, τ_kᵀ (q_{k+1} − q_k),
//! and the plant's W_e and D columns), so a wrong model, a torque the plant did not receive or a
//! lost flow shows as a residual far above the bound. rapier's residual (the engine's energy
//! error, split into free-motion and contact shares) is reported, not checked.

use super::document::{format_number, Basis, Cell, Document};
use super::runs::{analytic_supports, Job};
use super::{Context, Plan};
use crate::dynamics::energy::{kinetic_energy_of, potential_energy_in};
use crate::dynamics::Dynamics;
use crate::multibody::{Data, Model};
use crate::record::Trace;
use crate::scene::PlantKind;
use nalgebra::DMatrix;

/// The override that turns the audit on.
pub const AUDIT: &str = "record.energy=true";
/// The length of the audited runs, s (a scene shorter than this runs whole).
pub const DURATION: f64 = 1.0;

/// The relative part of the analytic bound (of max |T + V|).
pub const RELATIVE_BOUND: f64 = 1e-6;
/// The absolute part of the analytic bound, J.
pub const ABSOLUTE_BOUND: f64 = 1e-9;

/// The audited run of `scene` on `plant`.
fn job(plan: &Plan, scene: &str, plant: PlantKind) -> Job {
    let mut job = Job::new(scene, plant).with(AUDIT);
    let long = plan
        .scenes
        .get(scene)
        .is_some_and(|s| s.plant.duration > DURATION);
    if long {
        job = job.with(&format!("plant.duration={DURATION}"));
    }
    job
}

/// The plants of `scene` this part audits: the requested ones it runs on.
fn plants(plan: &Plan, scene: &str) -> Vec<PlantKind> {
    plan.plants
        .iter()
        .copied()
        .filter(|p| match p {
            PlantKind::Rapier => true,
            PlantKind::Analytic => plan.scenes.get(scene).is_some_and(analytic_supports),
        })
        .collect()
}

/// Every scene on its plants with the audit on.
pub fn jobs(plan: &Plan) -> Vec<Job> {
    plan.scenes
        .keys()
        .flat_map(|name| {
            plants(plan, name)
                .into_iter()
                .map(move |p| job(plan, name, p))
        })
        .collect()
}

/// The balance of a trace, recomputed from its samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Balance {
    /// max |R| over the samples, J.
    pub residual_max: f64,
    /// R at the last sample, J.
    pub residual_final: f64,
    /// max |T + V|, J.
    pub total_max: f64,
}

impl Balance {
    /// The analytic plant's bound for this run, J.
    pub fn bound(&self) -> f64 {
        RELATIVE_BOUND * self.total_max + ABSOLUTE_BOUND
    }
    /// Whether the residual is within [`Balance::bound`].
    pub fn within_bound(&self) -> bool {
        self.residual_max <= self.bound()
    }
}

/// R over `trace` (a run with the audit's columns) with T from `dynamics` and V from `model`:
/// W_c summed from the samples' torques, W_e and D read from the plant's columns.
pub fn balance(
    trace: &Trace,
    model: &Model,
    dynamics: &mut dyn Dynamics,
) -> Result<Balance, String> {
    let column = |name: &str| {
        trace
            .samples
            .first()
            .and_then(|s| s.extras.iter().position(|(n, _)| n == name))
            .ok_or_else(|| format!("the trace has no {name} column"))
    };
    let (contact, friction) = (column("energy_contact")?, column("energy_friction")?);
    let n = model.dof();
    let mut data = Data::new(model);
    let mut mass = DMatrix::zeros(n, n);
    let mut energy = |q: &[f64], qd: &[f64]| {
        kinetic_energy_of(dynamics, q, qd, &mut mass) + potential_energy_in(model, &mut data, q)
    };
    let first = trace.samples.first().ok_or("the trace has no samples")?;
    let start = energy(&first.q, &first.qd);
    let mut out = Balance {
        residual_max: 0.0,
        residual_final: 0.0,
        total_max: start.abs(),
    };
    let mut work = 0.0;
    for pair in trace.samples.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        // The torque recorded with a sample is the one held over the step after it.
        work += a
            .tau
            .iter()
            .zip(b.q.iter().zip(&a.q))
            .map(|(t, (x1, x0))| t * (x1 - x0))
            .sum::<f64>();
        let total = energy(&b.q, &b.qd);
        let r = total - start - work - b.extras[contact].1 + b.extras[friction].1;
        out.total_max = out.total_max.max(total.abs());
        out.residual_max = out.residual_max.max(r.abs());
        out.residual_final = r;
        if !r.is_finite() {
            out.residual_max = f64::NAN;
        }
    }
    Ok(out)
}

/// The summary's `energy` value `key`, J.
fn summary_value(out: &crate::run::Finished, key: &str) -> f64 {
    out.summary
        .energy
        .as_ref()
        .and_then(|e| e.get(key))
        .and_then(serde_json::Value::as_f64)
        .unwrap_or(f64::NAN)
}

/// Writes the part: one row per scene and plant, one check per analytic run.
pub fn energy_part(ctx: &Context, doc: &mut Document) {
    doc.heading(3, "Energy audit of every scene");
    doc.paragraph(&format!(
        "Every scene with the energy audit on (`[record] energy = true`, docs/design.md *Energy audit*), cut to {DURATION} s: R = ΔT + ΔV − W_c − W_e + D is what the plant itself put in (R > 0) or took out, with W_c = Σ τ_kᵀ(q_{{k+1}} − q_k) exact under the zero-order hold, W_e the contacts' work and D the joint friction's loss. The analytic plant integrates W_e and D as states of its ODE, outside the step-size control, so its R is the integrator's error: each analytic run is checked against {} × max |T + V| + {} J, with R recomputed here from the trace (T and V of the plant's model at each sample, W_c from the recorded torques). On rapier R is the engine's energy error plus the estimate of W_e (contact forces at their points times the points' mean velocity over the step), split over the steps that ended without and with a contact.",
        format_number(RELATIVE_BOUND, 1),
        format_number(ABSOLUTE_BOUND, 1),
    ));
    let mut rows = Vec::new();
    for name in ctx.plan.scenes.keys() {
        for plant in plants(ctx.plan, name) {
            let job = job(ctx.plan, name, plant);
            let plant_name = super::runs::plant_name(plant);
            let what = format!("energy residual of {name} on {plant_name}");
            let out = match ctx.runs.get(&job) {
                Ok(out) => out,
                Err(e) => {
                    doc.not_produced(&what, &e);
                    continue;
                }
            };
            rows.push(vec![
                // One cell for the run, so that the Runs table keeps the rows that start with
                // the scene's name alone.
                Cell::text(format!("{name} on {plant_name}")),
                Cell::Num(out.summary.duration, 3),
                Cell::num(summary_value(out, "residual_max")),
                Cell::num(summary_value(out, "residual_final")),
                Cell::num(summary_value(out, "residual_free")),
                Cell::num(summary_value(out, "residual_contact")),
                Cell::num(summary_value(out, "total_max")),
            ]);
            if plant != PlantKind::Analytic {
                continue;
            }
            let checked = ctx
                .plan
                .scene(name)
                .and_then(|scene| {
                    crate::assemble::plant_dynamics(scene, &out.model).map_err(|e| e.to_string())
                })
                .and_then(|mut dynamics| balance(&out.trace, &out.model, dynamics.as_mut()));
            match checked {
                Ok(b) => doc.check_at_most(
                    &format!("{what}: max |R| within 1e-6 max |T+V| + 1e-9 J"),
                    Basis::Theory,
                    b.residual_max,
                    "J",
                    b.bound(),
                ),
                Err(e) => doc.not_produced(&what, &e),
            }
        }
    }
    doc.table(
        &[
            "run",
            "simulated (s)",
            "max \\|R\\| (J)",
            "R at the end (J)",
            "free share (J)",
            "contact share (J)",
            "max \\|T + V\\| (J)",
        ],
        &rows,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assemble::{plant_dynamics, prepare};
    use crate::run::RunBuilder;
    use crate::scene::Scene;

    fn audited(name: &str) -> (Scene, crate::run::Finished) {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenes/{name}.toml"));
        let scene = Scene::load(&path, &[AUDIT.into(), "plant.duration=0.3".into()]).unwrap();
        let prepared = prepare(&scene).unwrap();
        let out = RunBuilder::new(&scene)
            .prepared(prepared)
            .plant(PlantKind::Analytic)
            .trace(true)
            .build()
            .unwrap()
            .finish()
            .unwrap();
        (scene, out)
    }

    #[test]
    fn the_recomputed_balance_is_the_audits_and_within_the_bound() {
        let (scene, out) = audited("scara3_compliance_equal");
        let mut dynamics = plant_dynamics(&scene, &out.model).unwrap();
        let b = balance(&out.trace, &out.model, dynamics.as_mut()).unwrap();
        assert!(b.within_bound(), "{b:?}");
        assert!((b.total_max - summary_value(&out, "total_max")).abs() < 1e-12);
        assert!((b.residual_final - summary_value(&out, "residual_final")).abs() < 1e-9);
    }

    #[test]
    fn a_wrong_mass_or_a_lost_flow_fails_the_check() {
        // planar2 driven to its hold target: T + V changes by joules, so 1 % of the mass (in T
        // and V) leaves a residual of about 1 % of that change.
        let (scene, out) = audited("planar2_hold");
        let heavier = out.model.scaled(1.01, 1.0);
        let mut dynamics = plant_dynamics(&scene, &std::sync::Arc::new(heavier.clone())).unwrap();
        let b = balance(&out.trace, &heavier, dynamics.as_mut()).unwrap();
        assert!(!b.within_bound(), "{b:?}");
        // The plate's work dropped from the balance: the residual is −W_e.
        let (scene, mut out) = audited("scara3_compliance_equal");
        for s in &mut out.trace.samples {
            for (name, v) in &mut s.extras {
                if name == "energy_contact" {
                    *v = 0.0;
                }
            }
        }
        let mut dynamics = plant_dynamics(&scene, &out.model).unwrap();
        let b = balance(&out.trace, &out.model, dynamics.as_mut()).unwrap();
        assert!(!b.within_bound(), "{b:?}");
    }
}
