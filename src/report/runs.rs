//! Every simulation the report needs, run once through [`crate::batch`] before any section is
//! written.
//!
//! A run is a scene file, a list of `--set` overrides and a plant. Sections ask for runs by key;
//! a run that failed is kept as its error so that the section can say so instead of crashing.

use super::ReportError;
use crate::batch::{self, run_batch, BatchError, BatchOptions, Scheduler};
use crate::run::Finished as RunOutput;
use crate::scene::{ObjectConfig, PlantKind, Scene, SceneError};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// One requested run.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Scene file name without its folder and extension, e.g. `planar2_hold`.
    pub scene: String,
    /// `--set` overrides (`key=value`), applied in order.
    pub overrides: Vec<String>,
    /// The plant the run uses, whatever the scene's `plant.kind`.
    pub plant: PlantKind,
}

impl Job {
    /// Scene file `scene` as written, on `plant`.
    pub fn new(scene: &str, plant: PlantKind) -> Self {
        Self {
            scene: scene.to_string(),
            overrides: Vec::new(),
            plant,
        }
    }
    /// The job with one more `--set` override (`key=value`), applied after the earlier ones.
    pub fn with(mut self, set: &str) -> Self {
        self.overrides.push(set.to_string());
        self
    }
    /// The key sections look runs up by: `scene[set1;set2]@plant`.
    pub fn key(&self) -> String {
        run_key(&self.scene, &self.overrides, self.plant)
    }
}

/// The plant's name as scenes and run keys write it: `rapier` or `analytic`.
pub fn plant_name(p: PlantKind) -> &'static str {
    match p {
        PlantKind::Rapier => "rapier",
        PlantKind::Analytic => "analytic",
    }
}

/// The key of a run (see [`Job::key`]): `scene@plant`, or `scene[set1;set2]@plant` with
/// overrides.
pub fn run_key(scene: &str, overrides: &[String], plant: PlantKind) -> String {
    if overrides.is_empty() {
        format!("{scene}@{}", plant_name(plant))
    } else {
        format!("{scene}[{}]@{}", overrides.join(";"), plant_name(plant))
    }
}

/// What became of one run.
pub struct Finished {
    /// The run asked for.
    pub job: Job,
    /// The run's output (summary and trace), or why there is none: the scene's error, the run's
    /// error, or the panic's message.
    pub outcome: Result<RunOutput, String>,
    /// Wall time of the run on its worker thread; zero for a run that never started.
    pub wall_time: Duration,
}

/// All finished runs, by key.
#[derive(Default)]
pub struct RunSet {
    runs: BTreeMap<String, Finished>,
    /// Wall time of the parallel section.
    pub wall_time: Duration,
}

impl RunSet {
    /// The run's output, or why there is none.
    pub fn get(&self, job: &Job) -> Result<&RunOutput, String> {
        match self.runs.get(&job.key()) {
            Some(f) => f.outcome.as_ref().map_err(Clone::clone),
            None => Err(format!("{} was not run", job.key())),
        }
    }
    /// Every finished run, sorted by key.
    pub fn all(&self) -> impl Iterator<Item = &Finished> {
        self.runs.values()
    }
    /// Number of distinct runs made.
    pub fn len(&self) -> usize {
        self.runs.len()
    }
    /// True when no run was made.
    pub fn is_empty(&self) -> bool {
        self.runs.is_empty()
    }
}

/// True when the analytic plant has a model of every object of the scene (spring walls only).
pub fn analytic_supports(scene: &Scene) -> bool {
    scene
        .objects
        .iter()
        .all(|o| matches!(o, ObjectConfig::Wall(w) if w.stiffness.is_some()))
}

/// The scene files of `dir`, sorted by name (stems).
pub fn scene_names(dir: &Path) -> Result<Vec<String>, ReportError> {
    let entries = std::fs::read_dir(dir).map_err(|e| {
        ReportError::bad_input(
            format!("--scenes {}", dir.display()),
            format!("cannot read the folder: {e}"),
        )
    })?;
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect();
    names.sort();
    if names.is_empty() {
        return Err(ReportError::bad_input(
            format!("--scenes {}", dir.display()),
            "no .toml scene files in the folder",
        ));
    }
    Ok(names)
}

/// Reads a scene file through the input bound ([`crate::files::read_input`]: no device, no
/// endless FIFO) and loads it with `overrides`.
pub fn read_scene(path: &Path, overrides: &[String]) -> Result<Scene, SceneError> {
    let text = crate::files::read_input(path)
        .map_err(|e| SceneError::at("", format!("cannot read the scene file: {e}")))?;
    Scene::from_str(&text, path, overrides)
}

/// Loads a job's scene, with the report's duration cap (quick mode) applied last.
pub fn load_scene(dir: &Path, job: &Job, max_duration: Option<f64>) -> Result<Scene, SceneError> {
    let path = scene_path(dir, &job.scene);
    let scene = read_scene(&path, &job.overrides)?;
    match max_duration {
        Some(cap) if scene.plant.duration > cap => {
            let mut set = job.overrides.clone();
            set.push(format!("plant.duration={cap}"));
            read_scene(&path, &set)
        }
        _ => Ok(scene),
    }
}

/// The file of scene `name` (a stem) in the scenes folder `dir`: `dir/name.toml`.
pub fn scene_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!("{name}.toml"))
}

/// Runs every job (duplicates once) through the batch runner, longest first by a-priori cost.
pub fn run_all(
    dir: &Path,
    requested: &[Job],
    jobs: usize,
    max_duration: Option<f64>,
    progress: bool,
) -> Result<RunSet, ReportError> {
    let mut unique: Vec<Job> = Vec::new();
    for j in requested {
        if !unique.iter().any(|u| u.key() == j.key()) {
            unique.push(j.clone());
        }
    }
    // Scenes are parsed up front (cheap) so that the longest runs can start first.
    let loaded: Vec<(Job, Result<Scene, SceneError>)> = unique
        .into_iter()
        .map(|j| {
            let s = load_scene(dir, &j, max_duration);
            (j, s)
        })
        .collect();
    let mut order: Vec<usize> = (0..loaded.len()).collect();
    order.sort_by(|&a, &b| cost(&loaded[b]).total_cmp(&cost(&loaded[a])));
    let options = BatchOptions { jobs, progress };
    let out = run_batch(
        &options,
        Scheduler::in_order(order),
        |i, robots| {
            let (job, scene) = &loaded[i];
            let scene = scene.as_ref().map_err(|e| e.to_string())?;
            batch::run_scene(scene, job.plant, robots).map_err(|e| e.to_string())
        },
        |i| loaded[i].0.scene.clone(),
    )
    .map_err(|e| match e {
        BatchError::NoWorkers | BatchError::TooManyWorkers(_) => {
            ReportError::BadInput(e.input_error())
        }
        BatchError::Threads { .. } => ReportError::Io(format!("report: {e}")),
    })?;
    let mut set = RunSet {
        wall_time: out.wall_time,
        ..RunSet::default()
    };
    for ((job, _), f) in loaded.into_iter().zip(out.runs) {
        let finished = Finished {
            job,
            outcome: f.outcome,
            wall_time: f.wall_time,
        };
        set.runs.insert(finished.job.key(), finished);
    }
    Ok(set)
}

/// Rough cost of a run (control steps, rapier steps weigh more), to schedule the longest first.
fn cost((job, scene): &(Job, Result<Scene, SceneError>)) -> f64 {
    match scene {
        Ok(s) => {
            let steps = s.plant.duration / s.plant.dt;
            match job.plant {
                PlantKind::Rapier => 3.0 * steps,
                PlantKind::Analytic => steps,
            }
        }
        Err(_) => 0.0,
    }
}
