//! `armlab sweep`: one scene run for every combination of `--vary key=v1,v2,..` values (their
//! Cartesian product), in parallel, one row of figures per run.
//!
//! Each value is applied to the scene text exactly like `--set key=value`, so a combination is
//! checked like a scene file. Combination i is numbered with the first `--vary` varying slowest
//! (nested loops, first key outermost); rows come back in that order whatever the number of
//! threads, and nothing in a row depends on timing, so `--jobs 1` and `--jobs 2` give the same
//! rows. Only the order in which the runs start depends on timing: longest expected first, see
//! [`crate::batch::Scheduler`]; the runs go through [`crate::batch`].
//!
//! Every combination is checked before any run starts ([`validate_combinations`]): a key that is
//! not one of the scene's or its law's, a value that does not parse or is out of range, a robot
//! that does not load, a run too large for memory refuse the whole sweep (bad input, exit code 2,
//! nothing written). What only a run can tell (a blow-up, a gain design with no solution, an
//! unreachable target, even a panic) is a row with its error.

use crate::assemble::BuildError;
use crate::batch::{self, run_batch, BatchOptions, RobotCache, Scheduler};
use crate::multibody::JointKind;
use crate::record::{format_number, Metrics};
use crate::run::RunError;
use crate::scene::{PlantKind, Registry, Scene, SceneError};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Why a sweep could not run at all (bad command line or unreadable scene): exit code 2.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// The command line or the scene is wrong: which file, which key (or flag), what was expected.
    #[error(transparent)]
    BadInput(#[from] SceneError),
    /// A file could not be written or formatted.
    #[error("{0}")]
    Io(String),
}

impl SweepError {
    /// Bad input about `key` (a flag with its value, `--vary kp`, or a key path), no file.
    pub fn bad_input(key: impl Into<String>, message: impl Into<String>) -> Self {
        SweepError::BadInput(SceneError::at(key, message))
    }
}

/// One `--vary key=v1,v2,..`.
#[derive(Debug, Clone, PartialEq)]
pub struct Vary {
    /// The TOML key path, as for `--set`.
    pub key: String,
    /// The values as written (TOML values, or bare strings).
    pub values: Vec<String>,
}

/// Splits at commas outside brackets, braces and quotes, so `kp=[1,2],[3,4]` gives two values.
fn split_top_level(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut depth = 0i32;
    let mut quote: Option<char> = None;
    let mut current = String::new();
    for c in text.chars() {
        match (quote, c) {
            (Some(q), _) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                out.push(std::mem::take(&mut current).trim().to_string());
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    out.push(current.trim().to_string());
    out
}

impl Vary {
    /// Parses `key=v1,v2,..` (commas inside `[..]` or quotes belong to a value).
    pub fn parse(arg: &str) -> Result<Self, SweepError> {
        let (key, values) = arg.split_once('=').ok_or_else(|| {
            SweepError::bad_input(format!("--vary {arg}"), "expected KEY=V1,V2,..")
        })?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(|s| s.trim().is_empty()) {
            return Err(SweepError::bad_input(
                format!("--vary {arg}"),
                "the key path is empty or has an empty segment",
            ));
        }
        let values = split_top_level(values);
        if let Some(i) = values.iter().position(|v| v.is_empty()) {
            return Err(SweepError::bad_input(
                format!("--vary {arg}"),
                format!("value {} is empty", i + 1),
            ));
        }
        Ok(Vary {
            key: key.to_string(),
            values,
        })
    }
}

/// How to run a sweep.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// Worker threads (≥ 1).
    pub jobs: usize,
    /// Plant for every run; `None` = each combination's `plant.kind`.
    pub plant: Option<PlantKind>,
    /// `--set` overrides applied before the varied values.
    pub overrides: Vec<String>,
    /// Draw a progress bar on stderr (hidden anyway when stderr is not a terminal).
    pub progress: bool,
    /// The laws a combination's `controller.kind` may name.
    pub registry: Registry,
    /// Once set, the running combinations stop at their next step (status "interrupted", as on
    /// SIGINT) and the others do not start (their rows' error is [`batch::NOT_RUN`]): how a
    /// caller ends a sweep early without the process's signal handler (Python's Ctrl-C).
    pub cancel: Option<Arc<AtomicBool>>,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            jobs: 1,
            plant: None,
            overrides: Vec::new(),
            progress: false,
            registry: Registry::with_builtins(),
            cancel: None,
        }
    }
}

/// The figures of one run that completed or stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFigures {
    /// "rapier" or "analytic".
    pub plant: String,
    /// "completed", "stopped" or "interrupted".
    pub status: String,
    /// Why a stopped run stopped; `None` when it completed.
    pub stop_reason: Option<String>,
    /// Movable joint names, in coordinate order.
    pub joints: Vec<String>,
    /// Revolute or prismatic, per joint (the unit of its figures: rad or m).
    pub joint_kinds: Vec<JointKind>,
    /// The run's tracking figures per joint, peak torques and final contact force (SI units).
    pub metrics: Metrics,
    /// The controller's recorded signals at the last sample (parameter estimates, ...).
    pub final_extras: Vec<(String, f64)>,
}

/// One combination and what became of it.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// Combination index (first `--vary` slowest).
    pub index: usize,
    /// The value of every varied key, as written.
    pub values: Vec<String>,
    /// The figures, or why the run did not happen.
    pub outcome: Result<RunFigures, String>,
}

impl SweepRow {
    /// True when the run completed.
    pub fn succeeded(&self) -> bool {
        matches!(&self.outcome, Ok(f) if f.status == "completed")
    }

    /// The error or stop reason, if any.
    pub fn problem(&self) -> Option<String> {
        match &self.outcome {
            Err(e) => Some(e.clone()),
            Ok(f) => f.stop_reason.clone(),
        }
    }
}

/// A finished sweep.
#[derive(Debug, Clone)]
pub struct SweepResult {
    /// The scene file swept, as given.
    pub scene: PathBuf,
    /// The varied keys, in `--vary` order.
    pub keys: Vec<String>,
    /// One row per combination run (a shard's only), in combination order.
    pub rows: Vec<SweepRow>,
    /// Wall time of all runs (not part of any row).
    pub wall_time: Duration,
}

/// Every combination of the values, first key slowest.
pub fn combinations(varies: &[Vary]) -> Vec<Vec<String>> {
    let mut out: Vec<Vec<String>> = vec![Vec::new()];
    for v in varies {
        out = out
            .into_iter()
            .flat_map(|prefix| {
                v.values.iter().map(move |value| {
                    let mut c = prefix.clone();
                    c.push(value.clone());
                    c
                })
            })
            .collect();
    }
    out
}

/// The sweep's scheduler: each varied key is a feature, a combination's value of it the index of
/// the key's (first equal) value, so that runs sharing a value inform each other's estimates.
fn scheduler(varies: &[Vary], combos: &[Vec<String>]) -> Scheduler {
    let value_of = combos
        .iter()
        .map(|values| {
            values
                .iter()
                .zip(varies)
                .map(|(value, vary)| vary.values.iter().position(|v| v == value).unwrap_or(0))
                .collect()
        })
        .collect();
    let values: Vec<usize> = varies.iter().map(|v| v.values.len()).collect();
    Scheduler::learning(value_of, &values)
}

/// Runs one combination; every failure becomes the row's error text.
fn run_combination(
    text: &str,
    path: &Path,
    options: &SweepOptions,
    robots: &RobotCache,
    keys: &[String],
    values: &[String],
) -> Result<RunFigures, String> {
    if options
        .cancel
        .as_ref()
        .is_some_and(|c| c.load(Ordering::Relaxed))
    {
        return Err(batch::NOT_RUN.into());
    }
    let mut sets = options.overrides.clone();
    sets.extend(keys.iter().zip(values).map(|(k, v)| format!("{k}={v}")));
    let scene =
        Scene::from_str_with(text, path, &sets, &options.registry).map_err(|e| e.to_string())?;
    let kind = options.plant.unwrap_or(scene.plant.kind);
    // No trace: a row needs the summary and the last sample only, and memory stays flat.
    let out = batch::run_scene_summary_until(&scene, kind, robots, options.cancel.as_ref())
        .map_err(|e| e.to_string())?;
    let s = &out.summary;
    Ok(RunFigures {
        plant: s.plant.clone(),
        status: s.status.clone(),
        stop_reason: s.stop_reason.clone(),
        joints: s.joints.clone(),
        joint_kinds: out.model.joints.iter().map(|j| j.kind).collect(),
        metrics: s.metrics.clone(),
        final_extras: out.last.extras.clone(),
    })
}

/// The most runs one sweep may have (the product of the `--vary` value counts): checked before
/// the combinations are listed, so that a product like 1000³ is an error, not an allocation.
pub const MAX_COMBINATIONS: usize = 100_000;

/// The number of combinations, if at most [`MAX_COMBINATIONS`].
pub fn combination_count(varies: &[Vary]) -> Result<usize, SweepError> {
    let count = varies
        .iter()
        .try_fold(1usize, |n, v| n.checked_mul(v.values.len()))
        .filter(|&n| n <= MAX_COMBINATIONS);
    count.ok_or_else(|| {
        let sizes: Vec<String> = varies.iter().map(|v| v.values.len().to_string()).collect();
        SweepError::bad_input(
            "--vary",
            format!(
                "expected at most {MAX_COMBINATIONS} combinations, got {} ({})",
                sizes.join(" × "),
                varies
                    .iter()
                    .map(|v| v.key.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )
    })
}

/// Checks every combination before any run starts, as `armlab run` would check its scene: the
/// scene with the `--set` overrides and the combination's values loads (every key exists for
/// the scene and its law, every value parses and is in range), its robot loads, the per-joint
/// lengths fit the robot, the plant can model the scene's objects, and the run fits the memory
/// budget. The first bad combination is the
/// error (exit code 2, nothing run, nothing written). What only a run can tell (a blow-up, a
/// gain design with no solution, an unreachable Cartesian target) is left to the runs, whose
/// failures are rows.
pub fn validate_combinations(
    text: &str,
    scene_path: &Path,
    options: &SweepOptions,
    keys: &[String],
    combos: &[Vec<String>],
    robots: &RobotCache,
) -> Result<(), SweepError> {
    for (index, values) in combos.iter().enumerate() {
        let assignments: Vec<String> = keys
            .iter()
            .zip(values)
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        let bad = |e: SceneError| {
            SweepError::BadInput(e.within(format!(
                "sweep combination {} of {} ({})",
                index + 1,
                combos.len(),
                assignments.join(", ")
            )))
        };
        let mut sets = options.overrides.clone();
        sets.extend(assignments.iter().cloned());
        let scene =
            Scene::from_str_with(text, scene_path, &sets, &options.registry).map_err(bad)?;
        let model = robots.get(&scene).map_err(|e| match e {
            RunError::BadInput(e) => bad(e),
            RunError::Failed(m) => bad(SceneError::at("", m)),
        })?;
        scene.validate_against_dof(model.dof()).map_err(bad)?;
        // The analytic plant has no cube: known from the scene.
        if options.plant.unwrap_or(scene.plant.kind) == PlantKind::Analytic {
            crate::assemble::analytic_objects(&scene).map_err(|e| match e {
                BuildError::BadInput(e) => bad(e),
                BuildError::Failed(m) => bad(SceneError::at("", m)),
            })?;
        }
        let memory = crate::run::memory::estimate(&scene, model.dof(), &[], false);
        crate::run::memory::check(&scene, &memory).map_err(bad)?;
    }
    Ok(())
}

/// Runs every combination of `varies` on the scene at `scene_path`.
pub fn run_sweep(
    scene_path: &Path,
    varies: &[Vary],
    options: &SweepOptions,
) -> Result<SweepResult, SweepError> {
    run_sweep_where(scene_path, varies, options, |_| true)
}

/// [`run_sweep`] on the combinations whose index `keep` accepts (a shard, see
/// [`crate::shard`]); rows keep their index in the whole sweep.
pub fn run_sweep_where(
    scene_path: &Path,
    varies: &[Vary],
    options: &SweepOptions,
    keep: impl Fn(usize) -> bool,
) -> Result<SweepResult, SweepError> {
    if varies.is_empty() {
        return Err(SweepError::bad_input(
            "sweep",
            "give at least one --vary KEY=V1,V2,..",
        ));
    }
    let mut keys: Vec<String> = Vec::new();
    for v in varies {
        if keys.contains(&v.key) {
            return Err(SweepError::bad_input(
                format!("--vary {}", v.key),
                "the key is varied twice",
            ));
        }
        keys.push(v.key.clone());
    }
    batch::check_jobs(options.jobs).map_err(|e| SweepError::BadInput(e.input_error()))?;
    let text = crate::files::read_input(scene_path)
        .map_err(|e| SweepError::bad_input("", format!("cannot read the scene file: {e}")))?;
    // A scene that is not even TOML fails every combination the same way: say so once.
    if let Err(e) = text.parse::<toml::Table>() {
        return Err(SweepError::BadInput(SceneError::new(
            scene_path,
            "",
            format!("invalid TOML: {}", e.message()),
        )));
    }
    combination_count(varies)?;
    let all = combinations(varies);
    // Every combination, also those of other shards: a bad one refuses every shard alike.
    validate_combinations(
        &text,
        scene_path,
        options,
        &keys,
        &all,
        &RobotCache::default(),
    )?;
    let (indices, combos): (Vec<usize>, Vec<Vec<String>>) = all
        .into_iter()
        .enumerate()
        .filter(|(i, _)| keep(*i))
        .unzip();
    let batch_options = BatchOptions {
        jobs: options.jobs,
        progress: options.progress,
    };
    let out = run_batch(
        &batch_options,
        scheduler(varies, &combos),
        |index, robots| run_combination(&text, scene_path, options, robots, &keys, &combos[index]),
        |index| combos[index].join(", "),
    )
    .map_err(|e| SweepError::Io(format!("sweep: {e}")))?;
    let rows = out
        .runs
        .into_iter()
        .zip(combos)
        .zip(indices)
        .map(|((finished, values), index)| SweepRow {
            index,
            values,
            outcome: finished.outcome,
        })
        .collect();
    Ok(SweepResult {
        scene: scene_path.to_path_buf(),
        keys,
        rows,
        wall_time: out.wall_time,
    })
}

// ---------------------------------------------------------------------------------------------
// Output.

/// A CSV document from its header and records (the one writer sweeps and merged shards share,
/// so that both quote alike).
pub fn csv_document(header: &[String], records: &[Vec<String>]) -> Result<Vec<u8>, String> {
    let mut buffer = Vec::new();
    {
        let mut w = csv::Writer::from_writer(&mut buffer);
        w.write_record(header).map_err(|e| e.to_string())?;
        for rec in records {
            w.write_record(rec).map_err(|e| e.to_string())?;
        }
        w.flush().map_err(|e| e.to_string())?;
    }
    Ok(buffer)
}

/// Writes `bytes` to `path`, whole or not at all (temporary sibling, then rename; a device or
/// FIFO in place: [`crate::record::write_bytes`]).
pub fn write_whole(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    crate::record::write_bytes(path, bytes).map_err(|e| SweepError::Io(e.to_string()))
}

/// The stems of the per-joint columns, in column order (`steady_state_error.joint1`, ...).
pub const METRIC_STEMS: [&str; 5] = [
    "steady_state_error",
    "rms_error",
    "overshoot",
    "settling_time",
    "peak_tau",
];

/// The per-joint figures a row carries, in column order: (column stem, values per joint).
fn joint_columns(m: &Metrics) -> [(&'static str, Vec<Option<f64>>); 5] {
    let some = |v: &[f64]| v.iter().map(|x| Some(*x)).collect::<Vec<_>>();
    [
        ("steady_state_error", some(&m.steady_state_error)),
        ("rms_error", some(&m.rms_error)),
        ("overshoot", some(&m.overshoot)),
        ("settling_time", m.settling_time.clone()),
        ("peak_tau", some(&m.peak_tau)),
    ]
}

impl SweepResult {
    /// The CSV columns: index, the varied keys, plant, status, error, then per joint each figure
    /// (`steady_state_error.joint1`, ...) in SI units (rad, m, s, N m), then the final recorded
    /// signals. Joints and signals are the union over the rows, in order of first appearance.
    pub fn csv_header(&self) -> Vec<String> {
        let mut header = vec!["index".to_string()];
        header.extend(self.keys.iter().cloned());
        header.extend(["plant", "status", "error"].map(String::from));
        header.extend(self.metric_columns());
        header
    }

    fn metric_columns(&self) -> Vec<String> {
        let mut joints: Vec<String> = Vec::new();
        let mut extras: Vec<String> = Vec::new();
        for row in &self.rows {
            if let Ok(f) = &row.outcome {
                for j in &f.joints {
                    if !joints.contains(j) {
                        joints.push(j.clone());
                    }
                }
                for (name, _) in &f.final_extras {
                    if !extras.contains(name) {
                        extras.push(name.clone());
                    }
                }
            }
        }
        let mut cols: Vec<String> = METRIC_STEMS
            .iter()
            .flat_map(|s| joints.iter().map(move |j| format!("{s}.{j}")))
            .collect();
        cols.extend(extras);
        cols
    }

    /// The CSV records (same order as [`SweepResult::csv_header`]).
    pub fn csv_records(&self) -> Vec<Vec<String>> {
        let header = self.csv_header();
        let fixed = 4 + self.keys.len();
        self.rows
            .iter()
            .map(|row| {
                let mut rec = vec![row.index.to_string()];
                rec.extend(row.values.iter().cloned());
                let (plant, status) = match &row.outcome {
                    Ok(f) => (f.plant.clone(), f.status.clone()),
                    Err(e) if e == batch::NOT_RUN => (String::new(), "not_run".to_string()),
                    Err(_) => (String::new(), "error".to_string()),
                };
                rec.push(plant);
                rec.push(status);
                rec.push(row.problem().unwrap_or_default());
                let mut cells = vec![String::new(); header.len() - fixed];
                if let Ok(f) = &row.outcome {
                    for (stem, values) in joint_columns(&f.metrics) {
                        for (j, v) in f.joints.iter().zip(values) {
                            let name = format!("{stem}.{j}");
                            if let Some(c) = header[fixed..].iter().position(|h| *h == name) {
                                cells[c] = v.map(format_number).unwrap_or_default();
                            }
                        }
                    }
                    for (name, v) in &f.final_extras {
                        if let Some(c) = header[fixed..].iter().position(|h| h == name) {
                            cells[c] = format_number(*v);
                        }
                    }
                }
                rec.extend(cells);
                rec
            })
            .collect()
    }

    /// The whole CSV document (header, then one record per row).
    pub fn csv_bytes(&self) -> Result<Vec<u8>, String> {
        csv_document(&self.csv_header(), &self.csv_records())
    }

    /// Writes the CSV to `path`, whole or not at all (temporary sibling, then rename).
    pub fn write_csv(&self, path: &Path) -> Result<(), SweepError> {
        let buffer = self
            .csv_bytes()
            .map_err(|e| SweepError::Io(format!("{}: cannot format: {e}", path.display())))?;
        write_whole(path, &buffer)
    }

    /// A readable table: the varied values, then per joint the steady-state and RMS errors
    /// (degrees for revolute joints, millimetres for prismatic ones) and the peak |τ|, then the
    /// status or error.
    pub fn table(&self) -> String {
        let first_ok = self.rows.iter().find_map(|r| r.outcome.as_ref().ok());
        let (joints, kinds): (Vec<String>, Vec<JointKind>) = match first_ok {
            Some(f) => (f.joints.clone(), f.joint_kinds.clone()),
            None => (Vec::new(), Vec::new()),
        };
        let unit = |k: JointKind| match k {
            JointKind::Revolute => ("deg", 180.0 / std::f64::consts::PI),
            JointKind::Prismatic => ("mm", 1e3),
        };
        let mut header: Vec<String> = vec!["#".into()];
        header.extend(self.keys.iter().cloned());
        for (j, k) in joints.iter().zip(&kinds) {
            header.push(format!("e_ss {j} [{}]", unit(*k).0));
        }
        for (j, k) in joints.iter().zip(&kinds) {
            header.push(format!("rms {j} [{}]", unit(*k).0));
        }
        for j in &joints {
            header.push(format!("peak|tau| {j}"));
        }
        header.push("status".into());
        let mut lines: Vec<Vec<String>> = Vec::new();
        for row in &self.rows {
            let mut cells = vec![row.index.to_string()];
            cells.extend(row.values.iter().cloned());
            match &row.outcome {
                Ok(f) if f.joints == joints => {
                    for (i, k) in kinds.iter().enumerate() {
                        cells.push(format!(
                            "{:.5}",
                            f.metrics.steady_state_error[i] * unit(*k).1
                        ));
                    }
                    for (i, k) in kinds.iter().enumerate() {
                        cells.push(format!("{:.5}", f.metrics.rms_error[i] * unit(*k).1));
                    }
                    for v in &f.metrics.peak_tau {
                        cells.push(format!("{v:.4}"));
                    }
                    cells.push(match &f.stop_reason {
                        Some(r) => format!("stopped: {r}"),
                        None => f.status.clone(),
                    });
                }
                Ok(f) => {
                    cells.extend(std::iter::repeat_n(String::new(), 3 * joints.len()));
                    cells.push(format!(
                        "{} (other joints: {})",
                        f.status,
                        f.joints.join(", ")
                    ));
                }
                Err(e) => {
                    cells.extend(std::iter::repeat_n(String::new(), 3 * joints.len()));
                    cells.push(format!("error: {e}"));
                }
            }
            lines.push(cells);
        }
        let columns = header.len();
        let widths: Vec<usize> = (0..columns)
            .map(|c| {
                std::iter::once(&header)
                    .chain(&lines)
                    .map(|l| {
                        if c + 1 == columns {
                            0
                        } else {
                            l[c].chars().count()
                        }
                    })
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let render = |cells: &[String]| -> String {
            cells
                .iter()
                .enumerate()
                .map(|(c, s)| {
                    if c + 1 == columns {
                        s.clone()
                    } else {
                        format!("{s:>w$}", w = widths[c])
                    }
                })
                .collect::<Vec<_>>()
                .join("  ")
        };
        let mut out = render(&header);
        out.push('\n');
        for l in &lines {
            out.push_str(&render(l));
            out.push('\n');
        }
        out
    }

    /// Number of rows that did not complete.
    pub fn failures(&self) -> usize {
        self.rows.iter().filter(|r| !r.succeeded()).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vary_values_split_at_top_level_commas() {
        let v = Vary::parse("controller.kp=[1, 2],[3,4], 5,\"a,b\"").unwrap();
        assert_eq!(v.key, "controller.kp");
        assert_eq!(v.values, vec!["[1, 2]", "[3,4]", "5", "\"a,b\""]);
        assert!(Vary::parse("controller.kp").is_err());
        assert!(Vary::parse("=1,2").is_err());
        assert!(Vary::parse("a..b=1").is_err());
        assert!(Vary::parse("a=1,,2").is_err());
    }

    #[test]
    fn scheduler_runs_unknown_then_longest_expected_first() {
        let varies = [
            Vary::parse("m=1,2,3").unwrap(),
            Vary::parse("law=fast,slow").unwrap(),
        ];
        let combos = combinations(&varies);
        let mut s = scheduler(&varies, &combos);
        // Nothing timed: combination order.
        assert_eq!(s.next_run(), Some(0)); // (1, fast)
        assert_eq!(s.next_run(), Some(1)); // (1, slow)
        s.finished(0, 1.0);
        // (1, slow) is still running. A run is unknown only when none of its values was timed:
        // (2, fast) is expected to take what law=fast took, (2, slow) is unknown and goes first.
        assert_eq!(s.expected(2), Some(1.0));
        assert_eq!(s.expected(3), None);
        assert_eq!(s.next_run(), Some(3));
        s.finished(1, 4.0);
        // law=slow took 4 s: (3, slow) goes before (2, fast) and (3, fast), which tie at 1 s.
        assert_eq!(s.expected(5), Some(4.0));
        assert_eq!(s.next_run(), Some(5));
        assert_eq!(s.next_run(), Some(2));
        assert_eq!(s.next_run(), Some(4));
        assert_eq!(s.next_run(), None);
    }

    #[test]
    fn combinations_first_key_slowest() {
        let a = Vary::parse("a=1,2").unwrap();
        let b = Vary::parse("b=x,y,z").unwrap();
        let c = combinations(&[a, b]);
        assert_eq!(c.len(), 6);
        assert_eq!(c[0], vec!["1", "x"]);
        assert_eq!(c[2], vec!["1", "z"]);
        assert_eq!(c[3], vec!["2", "x"]);
    }
}
