//! `armlab stability`: a map of a law's stability against a contact over a grid of two scene
//! keys, each cell with the theory's prediction (the linearised closed loop's margin, see
//! [`predict`]) and the engine's outcome on each chosen plant (see [`classify`]).
//!
//! The grid is two `--vary KEY=LO:HI:N` ([`grid::Axis`]); its cells are the sweep's
//! combinations of the two keys (first key slowest), checked as the sweep checks them
//! ([`crate::sweep::validate_combinations`]) before anything runs, and run through the one
//! batch runner ([`crate::batch`]); `--shard K/N` keeps the cells i with i mod N = K as the
//! sweep's shards do. A bad key or value, a grid of more than
//! [`crate::sweep::MAX_COMBINATIONS`] cells, or a cell the theory cannot linearise (no
//! equilibrium, a law without a linearisation) refuse the whole map: bad input, nothing run,
//! nothing written.

pub mod boundary;
pub mod classify;
pub mod grid;
pub mod predict;

use crate::batch::{self, run_batch, BatchOptions, Scheduler};
use crate::linearize::LinearizeError;
use crate::scene::{PlantKind, Registry, Scene, SceneError};
use crate::shard::Shard;
use crate::sweep::{
    combinations, csv_document, validate_combinations, write_whole, SweepError, SweepOptions,
};
pub use classify::Outcome;
pub use grid::Axis;
pub use predict::Prediction;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// How to run a map.
#[derive(Debug, Clone)]
pub struct StabilityOptions {
    /// Worker threads (≥ 1).
    pub jobs: usize,
    /// The plants every cell runs on, in column order (at least one).
    pub plants: Vec<PlantKind>,
    /// `--set` overrides applied before the grid's values.
    pub overrides: Vec<String>,
    /// Draw a progress bar on stderr.
    pub progress: bool,
    /// The laws the scene may name.
    pub registry: Registry,
    /// Only the cells of this shard.
    pub shard: Option<Shard>,
}

impl Default for StabilityOptions {
    fn default() -> Self {
        StabilityOptions {
            jobs: 1,
            plants: vec![PlantKind::Analytic],
            overrides: Vec::new(),
            progress: false,
            registry: Registry::with_builtins(),
            shard: None,
        }
    }
}

/// One cell of the map.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// The cell's index in the whole grid (first key slowest).
    pub index: usize,
    /// (row, column): the first key's value index and the second's.
    pub at: (usize, usize),
    /// The two keys' values.
    pub values: [f64; 2],
    /// The theory's prediction.
    pub prediction: Prediction,
    /// Per plant of [`StabilityMap::plants`], the engine's outcome or why the run failed.
    pub outcomes: Vec<Result<Outcome, String>>,
}

/// A finished map.
#[derive(Debug, Clone)]
pub struct StabilityMap {
    /// The scene file, as given.
    pub scene: PathBuf,
    /// The two axes, first slowest.
    pub axes: [Axis; 2],
    /// The plants, in column order.
    pub plants: Vec<PlantKind>,
    /// The cells run (all, or a shard's), in index order.
    pub cells: Vec<Cell>,
    /// Wall time of all runs.
    pub wall_time: Duration,
}

/// A plant's name in the CSV's columns.
pub fn plant_name(kind: PlantKind) -> &'static str {
    match kind {
        PlantKind::Rapier => "rapier",
        PlantKind::Analytic => "analytic",
    }
}

/// The cell's scene: the file's text with the overrides and the cell's two values.
fn cell_scene(
    text: &str,
    path: &Path,
    options: &StabilityOptions,
    axes: &[Axis; 2],
    values: &[String],
) -> Result<Scene, SceneError> {
    let mut sets = options.overrides.clone();
    sets.extend(
        axes.iter()
            .zip(values)
            .map(|(a, v)| format!("{}={v}", a.key)),
    );
    Scene::from_str_with(text, path, &sets, &options.registry)
}

/// Runs the map of `scene_path` over the two `axes`.
pub fn run_map(
    scene_path: &Path,
    axes: &[Axis],
    options: &StabilityOptions,
) -> Result<StabilityMap, SweepError> {
    let [a, b] = axes else {
        return Err(SweepError::bad_input(
            "--vary",
            format!(
                "expected exactly two --vary KEY=LO:HI:N, got {}",
                axes.len()
            ),
        ));
    };
    if a.key == b.key {
        return Err(SweepError::bad_input(
            format!("--vary {}", a.key),
            "the key is varied twice",
        ));
    }
    if options.plants.is_empty() {
        return Err(SweepError::bad_input(
            "--plant",
            "expected at least one plant",
        ));
    }
    let axes = [a.clone(), b.clone()];
    batch::check_jobs(options.jobs).map_err(|e| SweepError::BadInput(e.input_error()))?;
    grid::cell_count(&axes)?;
    let text = crate::files::read_input(scene_path)
        .map_err(|e| SweepError::bad_input("", format!("cannot read the scene file: {e}")))?;
    if let Err(e) = text.parse::<toml::Table>() {
        return Err(SweepError::BadInput(SceneError::new(
            scene_path,
            "",
            format!("invalid TOML: {}", e.message()),
        )));
    }
    let varies = [axes[0].vary(), axes[1].vary()];
    let keys: Vec<String> = axes.iter().map(|a| a.key.clone()).collect();
    let all = combinations(&varies);
    for &plant in &options.plants {
        let sweep_options = SweepOptions {
            jobs: options.jobs,
            plant: Some(plant),
            overrides: options.overrides.clone(),
            progress: false,
            registry: options.registry.clone(),
            cancel: None,
        };
        validate_combinations(
            &text,
            scene_path,
            &sweep_options,
            &keys,
            &all,
            &batch::RobotCache::default(),
        )
        .map_err(|e| match e {
            // The sweep names its combinations; a map's are its cells.
            SweepError::BadInput(mut e) => {
                e.context = e
                    .context
                    .replace("sweep combination", "stability cell")
                    .into();
                SweepError::BadInput(e)
            }
            other => other,
        })?;
    }
    let kept: Vec<usize> = (0..all.len())
        .filter(|&i| options.shard.is_none_or(|s| s.contains(i)))
        .collect();
    let context = |i: usize| {
        let assignments: Vec<String> = keys
            .iter()
            .zip(&all[i])
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        format!(
            "stability cell {} of {} ({})",
            i + 1,
            all.len(),
            assignments.join(", ")
        )
    };
    let batch_options = BatchOptions {
        jobs: options.jobs,
        progress: options.progress,
    };
    // The theory first: a cell it cannot predict refuses the map before any run.
    let predicted = run_batch(
        &batch_options,
        Scheduler::in_order((0..kept.len()).collect()),
        |k, _| {
            let scene = cell_scene(&text, scene_path, options, &axes, &all[kept[k]])
                .map_err(|e| e.to_string())?;
            Ok(predict::predict(&scene))
        },
        |k| context(kept[k]),
    )
    .map_err(|e| SweepError::Io(format!("stability: {e}")))?;
    let mut predictions = Vec::with_capacity(kept.len());
    for (k, p) in predicted.runs.into_iter().enumerate() {
        match p.outcome {
            Ok(Ok(p)) => predictions.push(p),
            Ok(Err(LinearizeError::BadInput(e)))
            | Ok(Err(LinearizeError::NoEquilibrium(e)))
            | Ok(Err(LinearizeError::NotLinearizable(e))) => {
                return Err(SweepError::BadInput(e.within(context(kept[k]))))
            }
            Ok(Err(LinearizeError::Failed(e))) => {
                return Err(SweepError::Io(format!("{}: {e}", context(kept[k]))))
            }
            Err(e) => {
                return Err(SweepError::BadInput(
                    SceneError::new(scene_path, "", e).within(context(kept[k])),
                ))
            }
        }
    }
    let plants = options.plants.clone();
    let runs = kept.len() * plants.len();
    let out = run_batch(
        &batch_options,
        Scheduler::in_order((0..runs).collect()),
        |r, robots| {
            let (k, p) = (r / plants.len(), r % plants.len());
            let scene = cell_scene(&text, scene_path, options, &axes, &all[kept[k]])
                .map_err(|e| e.to_string())?;
            let finished =
                batch::run_scene(&scene, plants[p], robots).map_err(|e| e.to_string())?;
            Ok(classify::classify(&finished.trace, scene.plant.duration))
        },
        |r| {
            format!(
                "{} on {}",
                context(kept[r / plants.len()]),
                plant_name(plants[r % plants.len()])
            )
        },
    )
    .map_err(|e| SweepError::Io(format!("stability: {e}")))?;
    let mut outcomes = out.runs.into_iter().map(|f| f.outcome);
    let n2 = axes[1].count;
    let cells = kept
        .iter()
        .zip(predictions)
        .map(|(&i, prediction)| Cell {
            index: i,
            at: (i / n2, i % n2),
            values: [axes[0].value(i / n2), axes[1].value(i % n2)],
            prediction,
            outcomes: (0..plants.len())
                .map(|_| outcomes.next().unwrap_or_else(|| Err("not run".into())))
                .collect(),
        })
        .collect();
    Ok(StabilityMap {
        scene: scene_path.to_path_buf(),
        axes,
        plants,
        cells,
        wall_time: out.wall_time,
    })
}

/// A number for the CSV: shortest round-trip text, empty for NaN.
fn number(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else {
        crate::record::format_number(v)
    }
}

impl StabilityMap {
    /// The CSV's header: the two keys, `predicted_margin`, `predicted_stable`, then per plant
    /// `<plant>_outcome`, `<plant>_envelope_ratio`, `<plant>_stopped`, `<plant>_contact_lost`.
    pub fn csv_header(&self) -> Vec<String> {
        let mut h: Vec<String> = self.axes.iter().map(|a| a.key.clone()).collect();
        h.push("predicted_margin".into());
        h.push("predicted_stable".into());
        for &p in &self.plants {
            let name = plant_name(p);
            h.push(format!("{name}_outcome"));
            h.push(format!("{name}_envelope_ratio"));
            h.push(format!("{name}_stopped"));
            h.push(format!("{name}_contact_lost"));
        }
        h
    }

    /// One record per cell; an outcome is `stable`, `unstable` or `error`.
    pub fn csv_records(&self) -> Vec<Vec<String>> {
        self.cells
            .iter()
            .map(|c| {
                let mut r = vec![
                    number(c.values[0]),
                    number(c.values[1]),
                    number(c.prediction.margin),
                    c.prediction.stable.to_string(),
                ];
                for o in &c.outcomes {
                    match o {
                        Ok(o) => {
                            r.push(if o.stable { "stable" } else { "unstable" }.into());
                            r.push(number(o.envelope_ratio));
                            r.push(o.stopped.to_string());
                            r.push(o.contact_lost.to_string());
                        }
                        Err(_) => {
                            r.extend(["error".into(), String::new(), String::new(), String::new()])
                        }
                    }
                }
                r
            })
            .collect()
    }

    /// The CSV document.
    pub fn csv_bytes(&self) -> Result<Vec<u8>, String> {
        csv_document(&self.csv_header(), &self.csv_records())
    }

    /// Writes `stability.csv` into `dir` (whole or not at all).
    pub fn write_csv(&self, dir: &Path) -> Result<(), SweepError> {
        let path = dir.join("stability.csv");
        let bytes = self
            .csv_bytes()
            .map_err(|e| SweepError::Io(format!("{}: cannot format: {e}", path.display())))?;
        write_whole(&path, &bytes)
    }

    /// The cell at (row, column), if it was run.
    pub fn cell_at(&self, at: (usize, usize)) -> Option<&Cell> {
        let i = at.0 * self.axes[1].count + at.1;
        self.cells
            .binary_search_by_key(&i, |c| c.index)
            .ok()
            .map(|k| &self.cells[k])
    }

    /// Whether the predicted boundary passes beside the cell: one of the cells sharing an edge
    /// with it has the other predicted flag.
    pub fn adjacent_to_boundary(&self, cell: &Cell) -> bool {
        let (r, c) = cell.at;
        let (nr, nc) = (self.axes[0].count, self.axes[1].count);
        let mut neighbours = Vec::with_capacity(4);
        if r > 0 {
            neighbours.push((r - 1, c));
        }
        if r + 1 < nr {
            neighbours.push((r + 1, c));
        }
        if c > 0 {
            neighbours.push((r, c - 1));
        }
        if c + 1 < nc {
            neighbours.push((r, c + 1));
        }
        neighbours
            .into_iter()
            .filter_map(|at| self.cell_at(at))
            .any(|n| n.prediction.stable != cell.prediction.stable)
    }

    /// How prediction and plant `p`'s outcome agree.
    pub fn agreement(&self, p: usize) -> Agreement {
        let mut a = Agreement::default();
        for cell in &self.cells {
            let Some(Ok(outcome)) = cell.outcomes.get(p) else {
                a.failed += 1;
                continue;
            };
            let same = outcome.stable == cell.prediction.stable;
            if self.adjacent_to_boundary(cell) {
                a.adjacent += 1;
                a.adjacent_agreed += usize::from(same);
            } else {
                a.compared += 1;
                a.agreed += usize::from(same);
            }
        }
        a
    }
}

/// Prediction against outcome over a map's cells, for one plant.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Agreement {
    /// Cells not adjacent to the predicted boundary.
    pub compared: usize,
    /// Of those, the cells whose outcome is the predicted one.
    pub agreed: usize,
    /// Cells adjacent to the boundary (not part of the check).
    pub adjacent: usize,
    /// Of those, the cells whose outcome is the predicted one.
    pub adjacent_agreed: usize,
    /// Cells whose run failed (no outcome).
    pub failed: usize,
}

impl Agreement {
    /// Every compared cell agreed and no run failed.
    pub fn holds(&self) -> bool {
        self.agreed == self.compared && self.failed == 0
    }
}
