//! `armlab report`: every seed experiment re-run and written up as one Markdown document with
//! PNG figures.
//!
//! Flow: plan the runs every section needs → run them all in parallel ([`runs`]) → each section
//! reads its runs and computes its own checks ([`kinematics`], [`dynamics`], [`joint_control`],
//! [`interaction`], [`contact`]) → the document and its figures are written into a fresh folder that then
//! replaces the old one, so a report is never half-written.

pub mod contact;
pub mod coverage;
pub mod document;
pub mod dynamics;
pub mod energy;
pub mod force_loop;
pub mod interaction;
pub mod joint_control;
pub mod kinematics;
pub mod kinematics_dh;
pub mod kinematics_jacobian;
pub mod kinematics_singular;
pub mod passivity;
pub mod plot;
pub mod real_arm;
pub mod reference_ode;
pub mod runs;
pub mod sampled;
pub mod sampled_force;
pub mod seed000_laws;
pub mod seed001_formulas;
pub mod seed001_variants;
pub mod seed002_control;
pub mod seed002_rp;
pub mod series;
pub mod slotine_li_square;
pub mod stability;
pub mod theory;

use crate::multibody::Model;
use crate::scene::{PlantKind, Scene, SceneError};
use document::{Cell, Document};
use rayon::prelude::*;
use runs::{Job, RunSet};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Longest simulated time of any run in `--quick` mode, s.
pub const QUICK_DURATION: f64 = 0.25;

/// Why `armlab report` wrote no report.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReportError {
    /// The user's options or files are wrong: which file, which key (or flag), what was expected.
    #[error(transparent)]
    BadInput(#[from] SceneError),
    /// The report could not be written.
    #[error("{0}")]
    Io(String),
    /// A figure could not be drawn: its file and why.
    #[error("{0}: cannot draw the figure: {1}")]
    Plot(String, String),
}

impl ReportError {
    /// Bad input about `key` (a flag with its value, `--out report/`), no file.
    pub fn bad_input(key: impl Into<String>, message: impl Into<String>) -> Self {
        ReportError::BadInput(SceneError::at(key, message))
    }

    /// A file of the report that could not be written.
    pub fn io(path: &Path, e: std::io::Error) -> Self {
        ReportError::Io(format!("{}: {e}", path.display()))
    }
}

/// What `armlab report` was asked for.
#[derive(Debug, Clone)]
pub struct ReportOptions {
    /// The report folder (`report.md` and its figures); replaced as a whole, so it must be new,
    /// empty or an earlier report.
    pub out: PathBuf,
    /// The folder of scene files; every scene in it is run.
    pub scenes: PathBuf,
    /// The folder of the robots' URDF files.
    pub urdf: PathBuf,
    /// The plants the scenes run on (where the analytic plant has no model of a scene's objects,
    /// the scene runs on rapier).
    pub plants: Vec<PlantKind>,
    /// Worker threads for the runs (1 ..= [`crate::batch::MAX_JOBS`]).
    pub jobs: usize,
    /// Cut every run to [`QUICK_DURATION`] and use fewer random states: for testing the report
    /// itself, not for its numbers.
    pub quick: bool,
    /// Draw a progress bar on stderr while the runs go (hidden anyway when stderr is not a
    /// terminal).
    pub progress: bool,
    /// Values per axis of the stability maps (10 for the report, 3 in the debug test).
    pub map_grid: usize,
}

/// The stability maps' default grid: 10 × 10.
pub const MAP_GRID: usize = 10;

/// What was written.
#[derive(Debug, Clone)]
pub struct ReportOutcome {
    /// The written document, `<out>/report.md`.
    pub path: PathBuf,
    /// PNG figures written beside it.
    pub figures: usize,
    /// Distinct runs made (every scene on its plants plus the sections' variants).
    pub runs: usize,
    /// Runs that errored or did not complete (stopped or interrupted).
    pub failed_runs: usize,
    /// Distinct checks in the document (by name).
    pub checks: usize,
    /// Distinct checks that failed.
    pub failed_checks: usize,
    /// Parts of the document that could not be produced (each also a failed check).
    pub not_produced: usize,
    /// Wall time of the whole report, from reading the scenes to the written folder.
    pub wall_time: Duration,
}

/// What every section may read before the runs (to ask for them).
pub struct Plan {
    /// The plants asked for ([`ReportOptions::plants`]); see [`Plan::plants_for`].
    pub plants: Vec<PlantKind>,
    /// Quick mode ([`ReportOptions::quick`]): shorter runs, fewer random states.
    pub quick: bool,
    /// Every scene of the scenes folder, as written (no overrides).
    pub scenes: BTreeMap<String, Scene>,
    /// The shipped robots (`planar2`, `scara3`, `rpr3`, `pendulum1`), each loaded once.
    robots: BTreeMap<String, Result<Arc<Model>, String>>,
}

impl Plan {
    /// The plants scene `name` runs on: the requested ones it supports, else rapier.
    pub fn plants_for(&self, name: &str) -> Vec<PlantKind> {
        let supported = |p: &PlantKind| match p {
            PlantKind::Rapier => true,
            PlantKind::Analytic => self.scenes.get(name).is_some_and(runs::analytic_supports),
        };
        let ps: Vec<PlantKind> = self.plants.iter().copied().filter(supported).collect();
        if ps.is_empty() {
            vec![PlantKind::Rapier]
        } else {
            ps
        }
    }

    /// The number of random states a consistency check uses.
    pub fn samples(&self, full: usize) -> usize {
        if self.quick {
            (full / 10).max(10)
        } else {
            full
        }
    }

    /// A scene of the scenes folder, by file stem.
    pub fn scene(&self, name: &str) -> Result<&Scene, String> {
        self.scenes
            .get(name)
            .ok_or_else(|| format!("the scenes folder has no {name}.toml"))
    }

    /// A robot of the shipped set (`planar2`, `scara3`, `rpr3`, `pendulum1`).
    pub fn robot(&self, name: &str) -> Result<Arc<Model>, String> {
        self.robots
            .get(name)
            .cloned()
            .unwrap_or_else(|| Err(format!("{name} is not one of the shipped robots")))
    }
}

/// What a section reads after the runs.
pub struct Context<'a> {
    /// What the sections planned with.
    pub plan: &'a Plan,
    /// Every run made, by job.
    pub runs: &'a RunSet,
}

/// Writes the report (see the module docs).
pub fn generate(options: &ReportOptions) -> Result<ReportOutcome, ReportError> {
    let start = Instant::now();
    crate::batch::check_jobs(options.jobs).map_err(|e| ReportError::BadInput(e.input_error()))?;
    check_out_dir(&options.out, &[&options.scenes, &options.urdf])?;
    let mut scenes = BTreeMap::new();
    for name in runs::scene_names(&options.scenes)? {
        let path = runs::scene_path(&options.scenes, &name);
        let scene = runs::read_scene(&path, &[])?;
        scenes.insert(name, scene);
    }
    let plan = Plan {
        plants: options.plants.clone(),
        quick: options.quick,
        scenes,
        robots: ["planar2", "scara3", "rpr3", "pendulum1"]
            .into_iter()
            .map(|name| {
                let path = options.urdf.join(format!("{name}.urdf"));
                let model = crate::robot::load_urdf(&path, &crate::robot::LoadOptions::default())
                    .map(Arc::new)
                    .map_err(|e| e.to_string());
                (name.to_string(), model)
            })
            .collect(),
    };
    let mut jobs: Vec<Job> = Vec::new();
    for name in plan.scenes.keys() {
        for p in plan.plants_for(name) {
            jobs.push(Job::new(name, p));
        }
    }
    jobs.extend(dynamics::jobs(&plan));
    jobs.extend(joint_control::jobs(&plan));
    jobs.extend(contact::jobs(&plan));
    jobs.extend(seed000_laws::jobs(&plan));
    jobs.extend(seed001_variants::jobs(&plan));
    jobs.extend(energy::jobs(&plan));
    let max_duration = options.quick.then_some(QUICK_DURATION);
    let runs = runs::run_all(
        &options.scenes,
        &jobs,
        options.jobs,
        max_duration,
        options.progress,
    )?;
    let ctx = Context {
        plan: &plan,
        runs: &runs,
    };

    let mut doc = Document::default();
    introduction(&mut doc, options);
    coverage::write(&mut doc);
    kinematics::write(&ctx, &mut doc);
    dynamics::write(&ctx, &mut doc);
    joint_control::write(&ctx, &mut doc);
    seed000_laws::write(&ctx, &mut doc);
    seed002_control::write(&ctx, &mut doc);
    interaction::write(&ctx, &mut doc);
    seed001_variants::write(&ctx, &mut doc);
    real_arm::write(&ctx, &mut doc);
    contact::write(&ctx, &mut doc);
    sampled::write(&ctx, &mut doc);
    sampled_force::write(&ctx, &mut doc);
    doc.heading(2, "Energy and stability");
    energy::energy_part(&ctx, &mut doc);
    passivity::passivity_part(&mut doc, &ctx);
    stability::stability_part(&mut doc, options);
    coverage::check(&mut doc);
    runs_table(&ctx, &mut doc);
    doc.closing_table();
    let failed_runs = runs
        .all()
        .filter(|f| match &f.outcome {
            Ok(o) => o.trace.status != crate::record::RunStatus::Completed,
            Err(_) => true,
        })
        .count();
    write_out(&options.out, &doc)?;
    Ok(ReportOutcome {
        path: options.out.join("report.md"),
        figures: doc.figures.len(),
        runs: runs.len(),
        failed_runs,
        checks: doc.distinct_checks(),
        failed_checks: doc.failed_checks(),
        not_produced: doc.not_produced_count(),
        wall_time: start.elapsed(),
    })
}

fn introduction(doc: &mut Document, options: &ReportOptions) {
    doc.heading(1, "armlab report: the seed experiments, re-run");
    let plants: Vec<&str> = options
        .plants
        .iter()
        .map(|p| runs::plant_name(*p))
        .collect();
    doc.paragraph(&format!(
        "Generated by `armlab report` (armlab {}) from the scenes in `{}` on the {} plant(s). Every figure, table and number below comes from a run or a computation made while writing this report; the seeds' printed values appear beside armlab's where they differ, with the reason. The seeds are three course reports, cited by file name: 000 (`000_1fd0024398228263.txt`, planar two-link arm), 001 (`001_eadf4acd5413fb69.txt`, SCARA-like RRP arm and a 1-DoF pendulum), 002 (`002_e48cbd1780167d92.txt`, RPR arm).",
        env!("CARGO_PKG_VERSION"),
        options.scenes.display(),
        plants.join(" and ")
    ));
    if options.quick {
        doc.paragraph(&format!(
            "**Quick mode:** every run is cut to {QUICK_DURATION} s and the random checks use a tenth of their states. The figures show the first instants only and checks about settled values are not meaningful; run `armlab report` without `--quick` for the real document."
        ));
    }
}

/// Every run the report made, with its wall time.
fn runs_table(ctx: &Context, doc: &mut Document) {
    doc.heading(2, "Runs");
    doc.paragraph(&format!(
        "{} runs (every scene on its plants, plus the variants the sections ask for) took {:.1} s of wall time in parallel.",
        ctx.runs.len(),
        ctx.runs.wall_time.as_secs_f64()
    ));
    let rows: Vec<Vec<Cell>> = ctx
        .runs
        .all()
        .map(|f| {
            let (status, sim, steps) = match &f.outcome {
                Ok(o) => (
                    match (&o.summary.stop_reason, o.summary.stopped_at) {
                        (Some(why), Some(at)) => format!("stopped at t = {at} s: {why}"),
                        _ => o.summary.status.clone(),
                    },
                    o.summary.duration,
                    o.summary.steps,
                ),
                Err(e) => (format!("error: {e}"), 0.0, 0),
            };
            let overrides = if f.job.overrides.is_empty() {
                "".to_string()
            } else {
                format!("`{}`", f.job.overrides.join("`, `"))
            };
            vec![
                Cell::text(&f.job.scene),
                Cell::text(overrides),
                Cell::text(runs::plant_name(f.job.plant)),
                Cell::text(status),
                Cell::Num(sim, 4),
                Cell::Text(format!("{steps}")),
                Cell::Num(f.wall_time.as_secs_f64() * 1e3, 3),
            ]
        })
        .collect();
    doc.table(
        &[
            "scene",
            "overrides",
            "plant",
            "status",
            "simulated (s)",
            "steps",
            "wall time (ms)",
        ],
        &rows,
    );
}

/// The output folder may be new, empty, or an earlier report (it has a report.md); anything else
/// is refused so that a typo cannot delete someone's files. Checked before any run, like the
/// outputs of `armlab run`: its parent folder exists and takes a new folder, and it is not one
/// of the input folders (`inputs`) nor holds one (it is replaced as a whole).
fn check_out_dir(out: &Path, inputs: &[&Path]) -> Result<(), ReportError> {
    let refuse = |why: String| {
        Err(ReportError::bad_input(
            format!("--out {}", out.display()),
            why,
        ))
    };
    if out.as_os_str().is_empty() || out.file_name().is_none() {
        return refuse("expected a folder name (the folder is replaced as a whole)".into());
    }
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !parent.is_dir() {
        return refuse(format!("the folder {} does not exist", parent.display()));
    }
    if let Ok(out_abs) = std::path::absolute(out) {
        for input in inputs {
            let Ok(input_abs) = std::path::absolute(input) else {
                continue;
            };
            let input_abs = input_abs.canonicalize().unwrap_or(input_abs);
            let out_real = out_abs.canonicalize().unwrap_or_else(|_| out_abs.clone());
            if input_abs.starts_with(&out_real) {
                return refuse(format!(
                    "expected a folder apart from the inputs, it holds {}",
                    input.display()
                ));
            }
        }
    }
    // The document is written into a sibling folder and swapped in after every run: find out
    // now, not after the runs, that the parent takes one.
    let probe = parent.join(format!(".armlab-report-probe-{}", std::process::id()));
    match std::fs::create_dir(&probe) {
        Ok(()) => {
            let _ = std::fs::remove_dir(&probe);
        }
        Err(e) => {
            return refuse(format!(
                "cannot create a folder in {}: {e}",
                parent.display()
            ))
        }
    }
    if !out.exists() {
        return Ok(());
    }
    if !out.is_dir() {
        return Err(ReportError::bad_input(
            format!("--out {}", out.display()),
            "exists and is not a folder",
        ));
    }
    let empty = std::fs::read_dir(out)
        .map_err(|e| ReportError::io(out, e))?
        .next()
        .is_none();
    if empty || out.join("report.md").is_file() {
        Ok(())
    } else {
        Err(ReportError::bad_input(
            format!("--out {}", out.display()),
            "the folder is not empty and holds no report.md; refusing to replace it",
        ))
    }
}

/// Writes the document and its figures into a sibling folder, then swaps it in for `out`.
fn write_out(out: &Path, doc: &Document) -> Result<(), ReportError> {
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "report".into());
    let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
    // SIGINT/SIGTERM: the runs stopped early, so the document would be wrong; the previous
    // report stays as it was.
    let interrupted = || {
        crate::record::interrupt::requested().map(|signal| {
            ReportError::Io(format!(
                "{}, {} is left as it was",
                crate::record::interrupt::stop_reason(signal),
                out.display()
            ))
        })
    };
    if let Some(e) = interrupted() {
        return Err(e);
    }
    if staging.exists() {
        std::fs::remove_dir_all(&staging).map_err(|e| ReportError::io(&staging, e))?;
    }
    std::fs::create_dir_all(&staging).map_err(|e| ReportError::io(&staging, e))?;
    let written = (|| {
        doc.figures
            .par_iter()
            .try_for_each(|(figure, _)| plot::render(figure, &staging))?;
        let md = staging.join("report.md");
        std::fs::write(&md, doc.markdown()).map_err(|e| ReportError::io(&md, e))
    })();
    if let Err(e) = written.and_then(|()| interrupted().map_or(Ok(()), Err)) {
        let _ = std::fs::remove_dir_all(&staging);
        return Err(e);
    }
    if out.exists() {
        std::fs::remove_dir_all(out).map_err(|e| ReportError::io(out, e))?;
    }
    std::fs::rename(&staging, out).map_err(|e| ReportError::io(out, e))
}

/// A small deterministic generator for the random states of the checks (same report every run).
pub(crate) struct SplitMix(crate::random::SplitMix64);

impl SplitMix {
    pub(crate) fn new(seed: u64) -> Self {
        Self(crate::random::SplitMix64::new(seed))
    }
    /// Uniform in [lo, hi), rounded as the report's checks were measured with ((hi − lo) · b
    /// before the division by 2⁵³; `SplitMix64::uniform` divides first).
    pub(crate) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// A configuration inside the joint limits (±π where a joint has none).
    pub(crate) fn configuration(&mut self, model: &Model) -> Vec<f64> {
        model
            .joints
            .iter()
            .map(|j| {
                let lo = if j.lower.is_finite() {
                    j.lower
                } else {
                    -std::f64::consts::PI
                };
                let hi = if j.upper.is_finite() {
                    j.upper
                } else {
                    std::f64::consts::PI
                };
                self.uniform(lo, hi)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plan whose robots all fail to load and whose scenes folder is empty: every section
    /// that needs them says "not produced: <why>" and fails a check, none is dropped silently.
    #[test]
    fn sections_that_cannot_be_produced_say_so_and_fail_a_check() {
        let plan = Plan {
            plants: vec![PlantKind::Analytic],
            quick: true,
            scenes: BTreeMap::new(),
            robots: ["planar2", "scara3", "rpr3", "pendulum1"]
                .into_iter()
                .map(|n| {
                    (
                        n.to_string(),
                        Err(format!("{n}.urdf: cannot read the file")),
                    )
                })
                .collect(),
        };
        let runs = RunSet::default();
        let ctx = Context {
            plan: &plan,
            runs: &runs,
        };
        let mut doc = Document::default();
        kinematics::write(&ctx, &mut doc);
        dynamics::write(&ctx, &mut doc);
        joint_control::write(&ctx, &mut doc);
        seed000_laws::write(&ctx, &mut doc);
        seed002_control::write(&ctx, &mut doc);
        interaction::write(&ctx, &mut doc);
        contact::write(&ctx, &mut doc);
        seed001_variants::write(&ctx, &mut doc);
        let md = doc.markdown();
        for said in [
            "planar2 DH table: not produced: planar2.urdf: cannot read the file",
            "rpr3 IK round trips: not produced: rpr3.urdf: cannot read the file",
            "rpr3 workspace and singular configurations: not produced: rpr3.urdf: cannot read the file",
            "Seed 002's world: not produced: the scenes folder has no rpr3_world.toml",
            "scara3 closed form against generic: not produced: scara3.urdf: cannot read the file",
            "Seed 001 Lagrange against Newton–Euler: not produced: scara3.urdf: cannot read the file",
            "Seed 000 comparison: not produced: the scenes folder has no planar2_hold.toml",
            "Seed 001 assignment 8: not produced: pendulum1.urdf: cannot read the file",
            "scara3_impedance: not produced: the scenes folder has no scara3_impedance.toml",
            "Seed 000 computed torque under six cases: not produced: the scenes folder has no planar2_hold.toml",
            "Seed 001 assignment 5: not produced: scara3.urdf: cannot read the file",
            "Seed 002 joint control: not produced: the scenes folder has no rpr3_joint_pid.toml",
        ] {
            assert!(md.contains(said), "the document does not say {said:?}");
        }
        // 3 DH tables, 3 IK round trips, the seeds' Jacobians (seed 001's, seed 002's), rpr3
        // workspace, seed 002's world, 4 closed forms, Lagrange vs NE, seed 002's R-P arm, seed
        // 000 (comparison, line, nominal, two six-case sets, per-case comparison), 7 static
        // scenes, Slotine–Li, seed 002's joint control, 12 contact scenes, seed 001's K_I = 4
        // force loop, seed 001's variants (assignments 5, 7, 9, 10, 13, 15).
        assert_eq!(doc.not_produced_count(), 50);
        assert!(doc.failed_checks() >= doc.not_produced_count());
        doc.closing_table();
        assert!(doc
            .markdown()
            .contains("| rpr3 workspace and singular configurations: produced |  | produced | not produced | FAIL |"));
    }
}
