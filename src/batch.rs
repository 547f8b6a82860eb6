//! One runner for many independent scene runs, used by `armlab sweep` (one run per combination)
//! and `armlab report` (one run per job): a pool of `--jobs` worker threads, a progress bar on
//! stderr, the robots' URDFs parsed once for the whole batch ([`RobotCache`]), a panic in one
//! run caught and kept as that run's error, and the runs started longest expected first
//! ([`Scheduler`]).
//!
//! The caller numbers its runs 0..n and says how to do run i; results come back in that order
//! whatever the number of threads, so only the order in which runs start depends on timing.

use crate::multibody::Model;
use crate::run::{load_robot, prepare_loaded, Finished as RunFinished, RunBuilder, RunError};
use crate::scene::{PlantKind, Scene, SceneError};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// Why a batch could not start at all.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BatchError {
    /// `--jobs 0`: a batch needs at least one worker thread.
    #[error("--jobs: expected at least 1")]
    NoWorkers,
    /// More worker threads were asked for (the count given) than [`MAX_JOBS`].
    #[error("--jobs: expected at most {MAX_JOBS} worker threads, got {0}")]
    TooManyWorkers(usize),
    /// The operating system refused to start the worker threads.
    #[error("cannot start {jobs} threads: {reason}")]
    Threads {
        /// The number of threads asked for.
        jobs: usize,
        /// The thread pool's error message.
        reason: String,
    },
}

impl BatchError {
    /// The error as bad input about `--jobs` (the worker count is the user's to choose).
    pub fn input_error(&self) -> SceneError {
        match self {
            BatchError::NoWorkers => SceneError::at("--jobs", "expected at least 1"),
            BatchError::TooManyWorkers(n) => SceneError::at(
                "--jobs",
                format!("expected at most {MAX_JOBS} worker threads, got {n}"),
            ),
            other => SceneError::at("--jobs", other.to_string()),
        }
    }
}

/// The error of a run that a batch did not start because the process was asked to stop
/// (SIGINT, SIGTERM; see [`crate::record::interrupt`]).
pub const NOT_RUN: &str = "not run: interrupted before it started";

/// The most worker threads a batch starts: each has its own stack and workspace, and a typo
/// (`--jobs 1000000`) must be an error, not an attempt to start them.
pub const MAX_JOBS: usize = 256;

/// `jobs` is a usable number of worker threads (1 ..= [`MAX_JOBS`]).
pub fn check_jobs(jobs: usize) -> Result<(), BatchError> {
    match jobs {
        0 => Err(BatchError::NoWorkers),
        n if n > MAX_JOBS => Err(BatchError::TooManyWorkers(n)),
        _ => Ok(()),
    }
}

/// How to run a batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BatchOptions {
    /// Worker threads (≥ 1).
    pub jobs: usize,
    /// Draw a progress bar on stderr (hidden anyway when stderr is not a terminal).
    pub progress: bool,
}

/// What became of one run.
#[derive(Debug, Clone)]
pub struct Finished<T> {
    /// The run's result, or why there is none (its error, or the panic's message).
    pub outcome: Result<T, String>,
    /// Wall time of the run on its worker thread; zero for a run that never started.
    pub wall_time: Duration,
}

/// A finished batch: run i's outcome at index i.
#[derive(Debug, Clone)]
pub struct BatchOutput<T> {
    /// One entry per run, in run order (not the order they finished in).
    pub runs: Vec<Finished<T>>,
    /// Wall time of all runs.
    pub wall_time: Duration,
}

/// Locks the batch's shared state. Runs panic (and are caught) outside every lock, and each
/// update under a lock is a single step, so a poisoned lock still guards consistent data.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Hands out the runs to the workers longest expected run first, learning run times as runs
/// finish (list scheduling in LPT order with online estimates).
///
/// A batch's runs can differ a lot in length (a law that evaluates the generic dynamics every
/// step, a smaller dt, the rapier plant), and with few runs per worker the wall time is set by
/// the run that starts last: started in order, a long last run leaves the other workers idle
/// while it finishes. Each run has features (for a sweep: which value of each varied key it has);
/// its expected time is the largest, over its features, of the mean time of the finished runs
/// that share that feature's value. A run none of whose values has been timed yet is unknown
/// and goes first (it might be long, and timing it informs the others). Ties, and runs without
/// features, go in the order given (for the report: its a-priori cost, longest first).
pub struct Scheduler {
    /// Runs not started yet, in the order given.
    pending: Vec<usize>,
    /// Per run, per feature: which of the feature's values it has.
    value_of: Vec<Vec<usize>>,
    /// Per feature, per value: (total seconds, runs) of the finished runs.
    times: Vec<Vec<(f64, u32)>>,
}

impl Scheduler {
    /// Runs `order` in that order (every run in it once), learning nothing: for runs whose
    /// lengths are estimated up front.
    pub fn in_order(order: Vec<usize>) -> Self {
        let n = order.iter().max().map_or(0, |m| m + 1);
        Scheduler {
            pending: order,
            value_of: vec![Vec::new(); n],
            times: Vec::new(),
        }
    }

    /// Runs 0..n with learned estimates: `value_of[i][f]` is run i's value of feature f, which
    /// has `values[f]` values.
    pub fn learning(value_of: Vec<Vec<usize>>, values: &[usize]) -> Self {
        Scheduler {
            pending: (0..value_of.len()).collect(),
            value_of,
            times: values.iter().map(|&n| vec![(0.0, 0); n]).collect(),
        }
    }

    /// Number of runs not started yet.
    pub fn len(&self) -> usize {
        self.pending.len()
    }

    /// True when every run has been handed out.
    pub fn is_empty(&self) -> bool {
        self.pending.is_empty()
    }

    /// The expected time of run `i`; `None` when none of its values was timed yet.
    pub fn expected(&self, i: usize) -> Option<f64> {
        self.value_of[i]
            .iter()
            .zip(&self.times)
            .filter_map(|(&v, times)| {
                let (total, runs) = times[v];
                (runs > 0).then(|| total / f64::from(runs))
            })
            .reduce(f64::max)
    }

    /// The next run to start, removed from the pending ones.
    pub fn next_run(&mut self) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for (slot, &i) in self.pending.iter().enumerate() {
            let expected = self.expected(i).unwrap_or(f64::INFINITY);
            if best.is_none_or(|(_, e)| expected > e) {
                best = Some((slot, expected));
                if expected == f64::INFINITY {
                    break;
                }
            }
        }
        best.map(|(slot, _)| self.pending.remove(slot))
    }

    /// Records that run `i` took `seconds`.
    pub fn finished(&mut self, i: usize, seconds: f64) {
        for (&v, times) in self.value_of[i].iter().zip(&mut self.times) {
            times[v].0 += seconds;
            times[v].1 += 1;
        }
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs every run the scheduler hands out on `options.jobs` threads: `run(i, robots)` does run
/// i, `label(i)` names it beside the progress bar. A run that panics is that run's error.
pub fn run_batch<T, R, L>(
    options: &BatchOptions,
    scheduler: Scheduler,
    run: R,
    label: L,
) -> Result<BatchOutput<T>, BatchError>
where
    T: Send,
    R: Fn(usize, &RobotCache) -> Result<T, String> + Sync,
    L: Fn(usize) -> String + Sync,
{
    check_jobs(options.jobs)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.jobs)
        .build()
        .map_err(|e| BatchError::Threads {
            jobs: options.jobs,
            reason: e.to_string(),
        })?;
    let n = scheduler.value_of.len();
    let bar = if options.progress {
        ProgressBar::with_draw_target(Some(scheduler.len() as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) =
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs  {elapsed} (eta {eta}) {msg}")
    {
        bar.set_style(style);
    }
    let robots = RobotCache::default();
    let scheduler = Mutex::new(scheduler);
    let outcomes: Mutex<Vec<Option<Finished<T>>>> =
        Mutex::new(std::iter::repeat_with(|| None).take(n).collect());
    let start = Instant::now();
    // Every worker takes the next run from the scheduler until none is left.
    pool.broadcast(|_| loop {
        // SIGINT/SIGTERM: start nothing more (the runs under way stop at their next step).
        if crate::record::interrupt::requested().is_some() {
            break;
        }
        let Some(index) = lock(&scheduler).next_run() else {
            break;
        };
        let began = Instant::now();
        let outcome =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run(index, &robots)))
                .unwrap_or_else(|p| {
                    Err(format!("the run panicked: {}", panic_message(p.as_ref())))
                });
        let wall_time = began.elapsed();
        lock(&scheduler).finished(index, wall_time.as_secs_f64());
        lock(&outcomes)[index] = Some(Finished { outcome, wall_time });
        bar.set_message(label(index));
        bar.inc(1);
    });
    bar.finish_and_clear();
    let runs = outcomes
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|f| {
            f.unwrap_or_else(|| Finished {
                outcome: Err(if crate::record::interrupt::requested().is_some() {
                    NOT_RUN.into()
                } else {
                    "the run did not happen".into()
                }),
                wall_time: Duration::ZERO,
            })
        })
        .collect();
    Ok(BatchOutput {
        runs,
        wall_time: start.elapsed(),
    })
}

/// One run of a batch: the scene's robot from the cache, placed in the scene, run on `plant`.
pub fn run_scene(
    scene: &Scene,
    plant: PlantKind,
    robots: &RobotCache,
) -> Result<RunFinished, RunError> {
    let prepared = prepare_loaded(scene, robots.get(scene)?)?;
    RunBuilder::new(scene)
        .prepared(prepared)
        .plant(plant)
        .trace(true)
        .build()?
        .finish()
}

/// [`run_scene`] keeping no samples, only the summary and the last sample, so that memory stays
/// flat in the run's length (the sweep's rows need no more).
pub fn run_scene_summary(
    scene: &Scene,
    plant: PlantKind,
    robots: &RobotCache,
) -> Result<RunFinished, RunError> {
    run_scene_summary_until(scene, plant, robots, None)
}

/// [`run_scene_summary`] that stops at its next step once `cancel` is set, as SIGINT stops a run
/// of the command line (status "interrupted"), so that a caller can end a batch within a step of
/// each running run.
pub fn run_scene_summary_until(
    scene: &Scene,
    plant: PlantKind,
    robots: &RobotCache,
    cancel: Option<&Arc<AtomicBool>>,
) -> Result<RunFinished, RunError> {
    let prepared = prepare_loaded(scene, robots.get(scene)?)?;
    let mut builder = RunBuilder::new(scene).plant(plant).prepared(prepared);
    if let Some(cancel) = cancel {
        builder = builder.cancel(cancel.clone());
    }
    builder.build()?.finish()
}

/// The robots a batch of runs uses, each parsed from its URDF once rather than once per run (the
/// parse costs about a tenth of a short analytic run). Keyed by what [`load_robot`] reads;
/// shared by the worker threads.
#[derive(Default)]
pub struct RobotCache {
    loaded: Mutex<Vec<RobotEntry>>,
}

/// (`robot.urdf`, `robot.ee`) and the model loaded from them.
type RobotEntry = ((PathBuf, Option<String>), Arc<Model>);

impl RobotCache {
    /// The scene's robot as [`load_robot`] gives it, from the cache when another run loaded it.
    pub fn get(&self, scene: &Scene) -> Result<Model, RunError> {
        let key = (scene.robot.urdf.clone(), scene.robot.ee.clone());
        let cached = |loaded: &[RobotEntry]| {
            loaded
                .iter()
                .find(|(k, _)| *k == key)
                .map(|(_, m)| m.clone())
        };
        if let Some(m) = cached(&lock(&self.loaded)) {
            return Ok((*m).clone());
        }
        // Parsed outside the lock so that the other workers do not wait; two workers that miss
        // at once both parse, and the first to finish is kept (the results are equal).
        let model = Arc::new(load_robot(scene)?);
        let mut loaded = lock(&self.loaded);
        let model = cached(&loaded).unwrap_or_else(|| {
            loaded.push((key, model.clone()));
            model
        });
        Ok((*model).clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_run_order_and_a_panic_is_that_runs_error() {
        let options = BatchOptions {
            jobs: 2,
            progress: false,
        };
        let out = run_batch(
            &options,
            Scheduler::in_order(vec![3, 1, 0, 2]),
            |i, _| {
                if i == 2 {
                    panic!("run {i} fell over");
                }
                Ok(i * 10)
            },
            |i| format!("run {i}"),
        )
        .unwrap();
        let got: Vec<Result<usize, String>> = out.runs.into_iter().map(|f| f.outcome).collect();
        assert_eq!(
            got,
            vec![
                Ok(0),
                Ok(10),
                Err("the run panicked: run 2 fell over".to_string()),
                Ok(30)
            ]
        );
        let none = BatchOptions {
            jobs: 0,
            progress: false,
        };
        assert_eq!(
            run_batch(
                &none,
                Scheduler::in_order(vec![0]),
                |_, _| Ok(()),
                |_| String::new()
            )
            .unwrap_err(),
            BatchError::NoWorkers
        );
    }

    #[test]
    fn in_order_hands_out_the_given_order() {
        let mut s = Scheduler::in_order(vec![2, 0, 1]);
        s.finished(2, 5.0);
        assert_eq!(
            (s.next_run(), s.next_run(), s.next_run(), s.next_run()),
            (Some(2), Some(0), Some(1), None)
        );
    }
}
