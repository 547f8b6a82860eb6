//! The `armlab` command line: a thin layer over the library (see docs/design.md, "Command line").
//! Exit codes: 0 success, 2 bad input (one line on stderr, nothing written), 1 anything else.
//!
//! It lives in the library so that a user crate gets the whole command line with its own laws
//! added to the registry ([`main_with`]); `src/bin/armlab.rs` is [`main`] with the built-in ones.

use crate::compare::compare_scene_recorded;
use crate::dynamics::ModelKind;
use crate::inspect::{build_dynamics, model_report};
use crate::multibody::Model;
use crate::record::interrupt;
use crate::robot::{ee_is_fallback, load_urdf_with_notes, LoadOptions};
use crate::run::{prepare, RrdOptions, RunBuilder, RunError};
use crate::scene::{PlantKind, Registry, Scene, SceneError};
use anyhow::{anyhow, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// Bad input: the user's files or arguments are wrong (exit code 2); the error keeps its
/// file, key, expected and got up to the one line printed.
#[derive(Debug, thiserror::Error)]
#[error(transparent)]
struct BadInput(SceneError);

fn bad(e: SceneError) -> anyhow::Error {
    anyhow::Error::new(BadInput(e))
}

/// Bad input about a command-line argument (`key`: the flag with its value, `--x 1,2`).
fn bad_arg(key: impl Into<String>, message: impl Into<String>) -> anyhow::Error {
    bad(SceneError::at(key, message))
}

#[derive(Parser)]
#[command(
    name = "armlab",
    version,
    about = "Robot-arm kinematics, dynamics and control against the rapier physics engine"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// How `model` and `ik` load their URDF.
#[derive(clap::Args)]
struct UrdfArgs {
    /// Tool link, where the URDF has no link named `ee`.
    #[arg(long)]
    ee: Option<String>,
    /// Refuse what is otherwise a warning (a link inertia that breaks the triangle inequality).
    #[arg(long)]
    strict: bool,
    /// Even out such an inertia as MuJoCo's balanceinertia does (every principal moment set to
    /// their mean), with a note naming the link.
    #[arg(long)]
    balance_inertia: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Mass matrix, Coriolis and gravity terms, inverse dynamics, ee pose and Jacobian at one state.
    Model {
        /// The robot's URDF file.
        urdf: PathBuf,
        /// Joint positions (rad or m), comma-separated, one per movable joint in URDF order.
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        /// Joint velocities (default zero).
        #[arg(long, allow_hyphen_values = true)]
        qd: Option<String>,
        /// Joint accelerations for the inverse dynamics and its derivatives (default zero).
        #[arg(long, allow_hyphen_values = true)]
        qdd: Option<String>,
        /// Joint torques (N m or N) for the forward-dynamics derivatives of --derivatives
        /// (default zero).
        #[arg(long, allow_hyphen_values = true)]
        tau: Option<String>,
        /// Also print the analytic derivatives of the generic dynamics on the URDF (viscous
        /// friction included): drnea_dq, drnea_dqd (∂τ/∂q, ∂τ/∂q̇ of inverse dynamics at q, q̇,
        /// q̈) and dfd_dq, dfd_dqd, dfd_dtau (∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ of forward dynamics at q, q̇,
        /// τ), each n × n with row i the derivative of output i.
        #[arg(long)]
        derivatives: bool,
        /// Closed-form (recognised from the robot name) or generic algorithms on the URDF.
        #[arg(long, value_enum, default_value = "generic")]
        model: ModelKind,
        /// Also print the operational-space model (Λ, μ = C_A ẋ, p) of this ee task.
        #[arg(long, value_enum)]
        task: Option<TaskArg>,
        #[command(flatten)]
        load: UrdfArgs,
        /// Print JSON (the default output is a readable summary).
        #[arg(long)]
        json: bool,
    },
    /// Every closed-form inverse-kinematics branch for an ee position (DLS for other robots).
    Ik {
        urdf: PathBuf,
        /// Target ee position X,Y,Z (m), in the world when --base is given, else in the robot's base frame.
        #[arg(long, allow_hyphen_values = true)]
        x: String,
        /// Where the robot's base stands in the world, X,Y,Z (m).
        #[arg(long, allow_hyphen_values = true)]
        base: Option<String>,
        /// Target tool orientation as roll, pitch, yaw (rad, URDF convention): a pose target.
        #[arg(long, allow_hyphen_values = true, conflicts_with = "quat")]
        rpy: Option<String>,
        /// Target tool orientation as a unit quaternion W,X,Y,Z: a pose target.
        #[arg(long, allow_hyphen_values = true)]
        quat: Option<String>,
        #[command(flatten)]
        load: UrdfArgs,
        #[arg(long)]
        json: bool,
    },
    /// Run a scene and record it (CSV, rerun .rrd, JSON summary).
    Run {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Override the scene's plant.kind.
        #[arg(long, value_enum)]
        plant: Option<PlantArg>,
        /// Write the samples as CSV here.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Write a rerun recording here.
        #[arg(long)]
        rrd: Option<PathBuf>,
        /// Open a rerun viewer (needs the `rerun` program on PATH).
        #[arg(long)]
        spawn: bool,
        /// Print the JSON summary on stdout.
        #[arg(long)]
        json: bool,
        /// Override a scene value: --set controller.kp=[50,50,50] (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Audit the run's energy (as `[record] energy = true`): `energy_*` columns and the
        /// summary's `energy` object.
        #[arg(long)]
        energy: bool,
    },
    /// Run a scene on both plants and report how far they diverge.
    Compare {
        scene: PathBuf,
        #[arg(long)]
        json: bool,
        /// Audit both runs' energy (as `[record] energy = true`).
        #[arg(long)]
        energy: bool,
        /// Record both runs into this .rrd: the analytic arm as a translucent ghost beside the
        /// rapier arm, their joint traces in shared plots.
        #[arg(long, value_name = "FILE")]
        rrd: Option<PathBuf>,
        /// Stream the same recording to a newly spawned rerun viewer.
        #[arg(long)]
        spawn: bool,
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// Linearise a scene's closed loop (analytic plant, law, spring plates, the law's states, the
    /// sensors' delays) about its equilibrium or a run's state: the eigenvalues, damping ratios
    /// and natural frequencies of the continuous loop and of the sampled one over the control
    /// period.
    Linearize {
        scene: PathBuf,
        /// Where: the closed loop's rest state for the scene's hold reference.
        #[arg(long, value_enum, default_value = "equilibrium", conflicts_with = "t")]
        at: AtArg,
        /// The analytic run's state at T seconds instead (the first control instant at or after
        /// it), with the law's states as the run left them.
        #[arg(long, value_name = "T", allow_hyphen_values = true)]
        t: Option<f64>,
        /// Print JSON: eigenvalues ([re, im] of the loop that runs, z), stable, margin,
        /// continuous, sampled, state_names, dropped_states, operating_point.
        #[arg(long)]
        json: bool,
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// Run a scene for every combination of --vary values, in parallel, one row of metrics per run.
    Sweep {
        /// The scene file (not with --merge).
        #[arg(required_unless_present = "merge", conflicts_with = "merge")]
        scene: Option<PathBuf>,
        /// KEY=V1,V2,.. (repeatable): the Cartesian product of all values is run.
        #[arg(
            long = "vary",
            value_name = "KEY=V1,V2,..",
            required_unless_present = "merge",
            allow_hyphen_values = true
        )]
        vary: Vec<String>,
        /// Run only the combinations i with i mod N = K and write them with a sidecar
        /// (CSV.json) for --merge; needs --csv.
        #[arg(long, value_name = "K/N", requires = "csv", allow_hyphen_values = true)]
        shard: Option<String>,
        /// Join the parts written by --shard (every K of one N) into --csv, the file the
        /// unsharded sweep writes.
        #[arg(long, value_name = "PART.csv", num_args = 1.., requires = "csv",
              conflicts_with_all = ["vary", "shard", "jobs", "plant", "set"])]
        merge: Vec<PathBuf>,
        /// Worker threads, 1 to 256 (default: the available cores).
        #[arg(long, value_name = "N", value_parser = parse_jobs, allow_hyphen_values = true)]
        jobs: Option<usize>,
        /// Write one CSV row per run here.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Run every combination on this plant (default: each scene's plant.kind).
        #[arg(long, value_enum)]
        plant: Option<PlantArg>,
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// Map a law's stability against a contact over two keys: the theory's margin and each
    /// plant's outcome per cell, written as stability.csv and stability.png.
    Stability {
        /// The scene file.
        scene: PathBuf,
        /// KEY=LO:HI:N, exactly twice: N evenly spaced values from LO to HI (first key slowest).
        #[arg(
            long = "vary",
            value_name = "KEY=LO:HI:N",
            required = true,
            allow_hyphen_values = true
        )]
        vary: Vec<String>,
        /// The plants each cell runs on.
        #[arg(long, value_enum, default_value = "analytic")]
        plant: ReportPlantArg,
        /// Output folder for stability.csv and stability.png (created if missing).
        #[arg(long, default_value = "stability")]
        out: PathBuf,
        /// Worker threads, 1 to 256 (default: the available cores).
        #[arg(long, value_name = "N", value_parser = parse_jobs, allow_hyphen_values = true)]
        jobs: Option<usize>,
        /// Run only the cells i with i mod N = K.
        #[arg(long, value_name = "K/N", allow_hyphen_values = true)]
        shard: Option<String>,
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// Re-run every scene and the seeds' experiments; write report.md and its PNG figures.
    Report {
        /// Output folder (replaced as a whole; refused if it holds files but no report.md).
        #[arg(long, default_value = "report")]
        out: PathBuf,
        /// Plants to run the scenes on (scenes the analytic plant cannot model run on rapier).
        #[arg(long, value_enum, default_value = "both")]
        plant: ReportPlantArg,
        /// Worker threads, 1 to 256 (default: the available cores).
        #[arg(long, value_name = "N", value_parser = parse_jobs, allow_hyphen_values = true)]
        jobs: Option<usize>,
        /// The scene folder: every .toml in it is run.
        #[arg(long, default_value = "scenes")]
        scenes: PathBuf,
        /// The URDF folder of the shipped robots.
        #[arg(long, default_value = "urdf")]
        urdf: PathBuf,
        /// Runs cut to a fraction of a second and fewer random states: checks the report's
        /// machinery, not its numbers.
        #[arg(long)]
        quick: bool,
        /// Values per axis of the stability maps (N × N cells each).
        #[arg(long, value_name = "N", default_value_t = crate::report::MAP_GRID, value_parser = parse_map_grid)]
        map_grid: usize,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum ReportPlantArg {
    Rapier,
    Analytic,
    Both,
}

#[derive(Clone, Copy, ValueEnum)]
enum AtArg {
    Equilibrium,
}

#[derive(Clone, Copy, ValueEnum)]
enum PlantArg {
    Rapier,
    Analytic,
}

/// Set once a write to stdout found the pipe closed (`armlab sweep .. | head`): the process
/// then finishes the files it was asked for and exits 141 (128 + SIGPIPE) without a message.
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// The exit code of a process whose stdout was closed, as a shell reports one ended by SIGPIPE.
const EXIT_STDOUT_CLOSED: u8 = 141;

/// The `armlab` command line with the built-in laws.
pub fn main() -> ExitCode {
    main_with(Registry::with_builtins())
}

/// The whole command line (`run`, `compare`, `sweep`, `report`, `model`, `ik`) with the laws of
/// `registry`: a user crate's `fn main() -> ExitCode { crate::cli::main_with(registry) }` runs
/// scenes naming its own laws (`[controller] kind = "my_law"`, `--set`, `sweep --vary
/// controller.my_law.k=..`) exactly like the built-in ones.
///
/// ```no_run
/// use armlab::scene::Registry;
/// use std::process::ExitCode;
///
/// fn main() -> ExitCode {
///     let registry = Registry::with_builtins(); // .register::<MyConfig>("my_law", ..) here
///     armlab::cli::main_with(registry)
/// }
/// ```
pub fn main_with(registry: Registry) -> ExitCode {
    // The process's laws, as fixed as its arguments: set once, before anything is loaded.
    let _ = REGISTRY.set(registry);
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_error(e),
    };
    // A run, a sweep, a comparison or a report stops on SIGINT/SIGTERM keeping what it
    // recorded; `model`, `ik` and `--merge` are short and keep the default action.
    let stoppable = match &cli.command {
        Command::Run { .. } | Command::Compare { .. } | Command::Report { .. } => true,
        Command::Sweep { merge, .. } => merge.is_empty(),
        Command::Stability { .. } => true,
        Command::Model { .. } | Command::Ik { .. } | Command::Linearize { .. } => false,
    };
    if stoppable {
        interrupt::install();
    }
    let result = dispatch(cli);
    if STDOUT_CLOSED.load(Ordering::SeqCst) {
        return ExitCode::from(EXIT_STDOUT_CLOSED);
    }
    if let Some(signal) = interrupt::requested() {
        let line = match &result {
            Err(e) => one_line(e),
            Ok(()) => interrupt::stop_reason(signal),
        };
        note(&format!("armlab: {line}"));
        return ExitCode::from(interrupt::exit_code(signal));
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let code = if e.downcast_ref::<BadInput>().is_some() {
                2
            } else {
                1
            };
            note(&format!("armlab: {}", one_line(&e)));
            ExitCode::from(code)
        }
    }
}

/// A command-line error from clap as one line naming the argument (exit 2); help and version
/// are printed as clap prints them.
fn clap_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        let _ = e.print();
        return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
    }
    // clap's first paragraph says what is wrong and names the argument; the usage and the tips
    // after it are left out.
    let text = e.render().to_string();
    let first: Vec<&str> = text
        .lines()
        .map(str::trim)
        .take_while(|l| !l.is_empty())
        .collect();
    let line = first.join(" ");
    let line = line.strip_prefix("error: ").unwrap_or(&line);
    note(&format!("armlab: {line}"));
    ExitCode::from(2)
}

/// One line on stderr; a closed or full stderr is not worth a panic.
fn note(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// Writes `text` to stdout. A reader that closed the pipe early (`| head`) is remembered (the
/// process exits 141 once its files are written); any other failure names stdout.
fn say(text: &str) -> Result<()> {
    use std::io::Write;
    if STDOUT_CLOSED.load(Ordering::SeqCst) {
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            STDOUT_CLOSED.store(true, Ordering::SeqCst);
            Ok(())
        }
        Err(e) => Err(anyhow!("stdout: cannot write: {e}")),
    }
}

/// Prints a document on stdout, with a newline (see [`say`]).
fn emit(text: &str) -> Result<()> {
    say(&format!("{text}\n"))
}

/// `--jobs N`: a whole number of worker threads from 1 to `batch::MAX_JOBS`.
fn parse_jobs(text: &str) -> std::result::Result<usize, String> {
    let max = crate::batch::MAX_JOBS;
    match text.trim().parse::<usize>() {
        Ok(n) if (1..=max).contains(&n) => Ok(n),
        _ => Err(format!(
            "expected a whole number of worker threads from 1 to {max}"
        )),
    }
}

/// `--map-grid N`: at least 2 values per axis (a boundary needs two cells), at most 300.
fn parse_map_grid(text: &str) -> std::result::Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if (2..=300).contains(&n) => Ok(n),
        _ => Err("expected a whole number of values per axis from 2 to 300".into()),
    }
}

/// The whole error chain on one line.
fn one_line(e: &anyhow::Error) -> String {
    e.chain()
        .map(|c| c.to_string())
        .collect::<Vec<_>>()
        .join(": ")
        .replace('\n', " ")
}

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Model {
            urdf,
            q,
            qd,
            qdd,
            tau,
            derivatives,
            model,
            task,
            load,
            json,
        } => cmd_model(
            &urdf,
            &q,
            (qd.as_deref(), qdd.as_deref(), tau.as_deref()),
            model,
            (task, derivatives),
            load,
            json,
        ),
        Command::Ik {
            urdf,
            x,
            base,
            rpy,
            quat,
            load,
            json,
        } => match (rpy, quat) {
            (None, None) => cmd_ik(&urdf, &x, base.as_deref(), load, json),
            (rpy, quat) => cmd_pose_ik(&urdf, &x, base.as_deref(), (rpy, quat), load, json),
        },
        Command::Run {
            scene,
            plant,
            csv,
            rrd,
            spawn,
            json,
            set,
            energy,
        } => cmd_run(
            &scene,
            plant,
            csv,
            rrd,
            spawn,
            json,
            &with_energy(set, energy),
        ),
        Command::Compare {
            scene,
            json,
            energy,
            rrd,
            spawn,
            set,
        } => cmd_compare(
            &scene,
            json,
            RrdOptions { path: rrd, spawn },
            &with_energy(set, energy),
        ),
        Command::Linearize {
            scene,
            at: AtArg::Equilibrium,
            t,
            json,
            set,
        } => cmd_linearize(&scene, t, json, &set),
        Command::Sweep {
            scene,
            vary,
            shard,
            merge,
            jobs,
            csv,
            plant,
            set,
        } => match (scene, csv) {
            (None, Some(csv)) => cmd_merge(&merge, &csv),
            (Some(scene), csv) => cmd_sweep(&scene, &vary, shard.as_deref(), jobs, csv, plant, set),
            // clap requires a scene unless --merge, and --csv with --merge.
            (None, None) => Err(bad_arg("sweep", "give a SCENE, or --merge PARTS --csv OUT")),
        },
        Command::Stability {
            scene,
            vary,
            plant,
            out,
            jobs,
            shard,
            set,
        } => cmd_stability(&scene, &vary, plant, out, jobs, shard.as_deref(), set),
        Command::Report {
            out,
            plant,
            jobs,
            scenes,
            urdf,
            quick,
            map_grid,
        } => cmd_report(out, plant, jobs, scenes, urdf, quick, map_grid),
    }
}

fn cmd_report(
    out: PathBuf,
    plant: ReportPlantArg,
    jobs: Option<usize>,
    scenes: PathBuf,
    urdf: PathBuf,
    quick: bool,
    map_grid: usize,
) -> Result<()> {
    use crate::report::{generate, ReportError, ReportOptions};
    let plants = match plant {
        ReportPlantArg::Rapier => vec![PlantKind::Rapier],
        ReportPlantArg::Analytic => vec![PlantKind::Analytic],
        ReportPlantArg::Both => vec![PlantKind::Rapier, PlantKind::Analytic],
    };
    let options = ReportOptions {
        out,
        scenes,
        urdf,
        plants,
        jobs: jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        quick,
        progress: true,
        map_grid,
    };
    let outcome = generate(&options).map_err(|e| match e {
        ReportError::BadInput(m) => bad(m),
        other => anyhow!(other.to_string()),
    })?;
    note(&format!(
        "armlab: wrote {} ({} figures, {} runs, {} of {} distinct checks pass) in {:.1} s",
        outcome.path.display(),
        outcome.figures,
        outcome.runs,
        outcome.checks - outcome.failed_checks,
        outcome.checks,
        outcome.wall_time.as_secs_f64()
    ));
    match (outcome.failed_runs, outcome.not_produced) {
        (0, 0) => Ok(()),
        (0, k) => Err(anyhow!(
            "{k} part(s) of the report could not be produced; the Checks table lists them"
        )),
        (k, _) => Err(anyhow!(
            "{k} run(s) did not complete; the report's Runs table says which and why"
        )),
    }
}

fn report_plants(plant: ReportPlantArg) -> Vec<PlantKind> {
    match plant {
        ReportPlantArg::Rapier => vec![PlantKind::Rapier],
        ReportPlantArg::Analytic => vec![PlantKind::Analytic],
        ReportPlantArg::Both => vec![PlantKind::Analytic, PlantKind::Rapier],
    }
}

fn cmd_stability(
    scene: &Path,
    vary: &[String],
    plant: ReportPlantArg,
    out: PathBuf,
    jobs: Option<usize>,
    shard: Option<&str>,
    set: Vec<String>,
) -> Result<()> {
    use crate::stability::{run_map, Axis, StabilityOptions};
    let axes = vary
        .iter()
        .map(|v| Axis::parse(v))
        .collect::<Result<Vec<_>, _>>()
        .map_err(sweep_error)?;
    if out.exists() && !out.is_dir() {
        return Err(bad_arg(
            format!("--out {}", out.display()),
            "expected a folder, got a file",
        ));
    }
    for file in ["stability.csv", "stability.png"] {
        let path = out.join(file);
        if path.exists() {
            check_output("out", &path)?;
        }
        check_not_input("out", &path, &[scene])?;
    }
    let shard = shard
        .map(crate::shard::Shard::parse)
        .transpose()
        .map_err(sweep_error)?;
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let options_shard = shard.is_some();
    let options = StabilityOptions {
        jobs,
        plants: report_plants(plant),
        overrides: set,
        progress: true,
        registry: registry().clone(),
        shard,
    };
    let map = run_map(scene, &axes, &options).map_err(sweep_error)?;
    if let Some(signal) = interrupt::requested() {
        return Err(anyhow!(
            "{}: nothing written to {}",
            interrupt::stop_reason(signal),
            out.display()
        ));
    }
    std::fs::create_dir_all(&out).map_err(|e| anyhow!("--out {}: {e}", out.display()))?;
    map.write_csv(&out).map_err(|e| anyhow!("--out {e}"))?;
    crate::report::stability::write_map_png(&map, &out)
        .map_err(|e| anyhow!("--out {}: {e}", out.display()))?;
    // A shard's cells lack their neighbours: "beside the boundary" needs the whole grid.
    let plants = if options_shard { 0 } else { map.plants.len() };
    for (p, &kind) in map.plants.iter().enumerate().take(plants) {
        let a = map.agreement(p);
        note(&format!(
            "armlab: {}: prediction and outcome agree on {} of {} cells away from the predicted \
             boundary, {} of {} beside it{}",
            crate::stability::plant_name(kind),
            a.agreed,
            a.compared,
            a.adjacent_agreed,
            a.adjacent,
            if a.failed > 0 {
                format!(", {} runs failed", a.failed)
            } else {
                String::new()
            }
        ));
    }
    note(&format!(
        "armlab: {} cells × {} plant(s) in {:.3} s with {jobs} job(s); wrote {}",
        map.cells.len(),
        map.plants.len(),
        map.wall_time.as_secs_f64(),
        out.join("stability.csv").display()
    ));
    Ok(())
}

fn sweep_error(e: crate::sweep::SweepError) -> anyhow::Error {
    match e {
        crate::sweep::SweepError::BadInput(m) => bad(m),
        crate::sweep::SweepError::Io(m) => anyhow!(m),
    }
}

fn cmd_merge(parts: &[PathBuf], csv: &Path) -> Result<()> {
    check_output("csv", csv)?;
    let (rows, warnings) = crate::shard::merge_files(parts, csv).map_err(|e| match e {
        crate::sweep::SweepError::Io(m) => anyhow!("--csv {m}"),
        other => sweep_error(other),
    })?;
    for w in &warnings {
        note(&format!("armlab: {w}"));
    }
    note(&format!(
        "armlab: merged {} part(s), {rows} rows, into {}",
        parts.len(),
        csv.display()
    ));
    Ok(())
}

fn cmd_sweep(
    scene: &Path,
    vary: &[String],
    shard: Option<&str>,
    jobs: Option<usize>,
    csv: Option<PathBuf>,
    plant: Option<PlantArg>,
    set: Vec<String>,
) -> Result<()> {
    use crate::sweep::{run_sweep, SweepOptions, Vary};
    let varies = vary
        .iter()
        .map(|v| Vary::parse(v))
        .collect::<Result<Vec<_>, _>>()
        .map_err(sweep_error)?;
    if let Some(p) = &csv {
        check_output("csv", p)?;
        check_not_input("csv", p, &[scene])?;
    }
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let options = SweepOptions {
        jobs,
        plant: plant.map(|p| match p {
            PlantArg::Rapier => PlantKind::Rapier,
            PlantArg::Analytic => PlantKind::Analytic,
        }),
        overrides: set,
        progress: true,
        registry: registry().clone(),
        cancel: None,
    };
    let shard = shard
        .map(crate::shard::Shard::parse)
        .transpose()
        .map_err(sweep_error)?;
    if let (Some(_), Some(p)) = (&shard, &csv) {
        // A part's sidecar goes beside it: a device or FIFO has no "beside".
        if crate::record::writes_in_place(p) {
            return Err(bad_arg(
                format!("--csv {}", p.display()),
                format!(
                    "a shard part must be a regular file (its sidecar {} is written beside it)",
                    crate::shard::sidecar_path(p).display()
                ),
            ));
        }
        check_output("csv", &crate::shard::sidecar_path(p))?;
    }
    let result = match (shard, &csv) {
        (Some(shard), Some(p)) => {
            let part =
                crate::shard::run_shard(scene, &varies, &options, shard).map_err(sweep_error)?;
            say(&part.result.table())?;
            part.write(p).map_err(|e| anyhow!("--csv {e}"))?;
            part.result
        }
        _ => {
            let result = run_sweep(scene, &varies, &options).map_err(sweep_error)?;
            say(&result.table())?;
            if let Some(p) = &csv {
                result.write_csv(p).map_err(|e| anyhow!("--csv {e}"))?;
            }
            result
        }
    };
    if let Some(signal) = interrupt::requested() {
        let not_run = result
            .rows
            .iter()
            .filter(|r| matches!(&r.outcome, Err(e) if e == crate::batch::NOT_RUN))
            .count();
        let kept = match &csv {
            Some(p) => format!(
                ", all {} rows written to {}",
                result.rows.len(),
                p.display()
            ),
            None => String::new(),
        };
        return Err(anyhow!(
            "{}: {} of {} runs finished, {not_run} not run{kept}",
            interrupt::stop_reason(signal),
            result.rows.len() - not_run,
            result.rows.len()
        ));
    }
    if !STDOUT_CLOSED.load(Ordering::SeqCst) {
        note(&format!(
            "armlab: {} runs in {:.3} s with {jobs} job(s)",
            result.rows.len(),
            result.wall_time.as_secs_f64()
        ));
    }
    match result.failures() {
        0 => Ok(()),
        k => Err(anyhow!(
            "{k} of {} runs did not complete (see the status column)",
            result.rows.len()
        )),
    }
}

/// `--x` and `--base` of `armlab ik`: the world target, the base offset, and the target in the
/// base frame (the robot's own).
fn ik_target(x: &str, base: Option<&str>) -> Result<(Vec<f64>, Vec<f64>, nalgebra::Vector3<f64>)> {
    let axes = ["x".to_string(), "y".to_string(), "z".to_string()];
    let target = parse_values("x", x, 3, &axes)?;
    let offset = match base {
        Some(b) => parse_values("base", b, 3, &axes)?,
        None => vec![0.0; 3],
    };
    let local = nalgebra::Vector3::new(
        target[0] - offset[0],
        target[1] - offset[1],
        target[2] - offset[2],
    );
    Ok((target, offset, local))
}

fn cmd_ik(urdf: &Path, x: &str, base: Option<&str>, load: UrdfArgs, json: bool) -> Result<()> {
    let model = load_model(urdf, load)?;
    let (target, offset, local) = ik_target(x, base)?;
    let (solutions, method) = crate::inspect::ik_solutions(&model, &local)
        .map_err(|e| bad(SceneError::new(urdf, format!("--x {x}"), e.to_string())))?;
    if json {
        let doc = serde_json::json!({
            "robot": model.name,
            "target": target,
            "base": offset,
            "method": method,
            "solutions": solutions,
        });
        emit(&serde_json::to_string_pretty(&doc)?)?;
    } else {
        emit(&format!(
            "{} ({method}): {} solution(s) for {:?}",
            model.name,
            solutions.len(),
            target
        ))?;
        for s in &solutions {
            emit(&format!("  {s:?}"))?;
        }
    }
    Ok(())
}

/// The laws of this process ([`main_with`]'s registry).
static REGISTRY: OnceLock<Registry> = OnceLock::new();

fn registry() -> &'static Registry {
    REGISTRY.get().unwrap_or_else(|| Registry::builtin())
}

/// The `--set` list with `record.energy=true` first when `--energy` is given (a later `--set`
/// of the same key still wins).
fn with_energy(mut set: Vec<String>, energy: bool) -> Vec<String> {
    if energy {
        set.insert(0, "record.energy=true".to_string());
    }
    set
}

/// Reads a scene through the input bound (no device, no endless stream) and loads it.
fn load_scene(path: &Path, set: &[String]) -> Result<Scene> {
    Scene::load_with(path, set, registry()).map_err(bad)
}

fn run_error(e: RunError) -> anyhow::Error {
    match e {
        RunError::BadInput(m) => bad(m),
        RunError::Failed(m) => anyhow!(m),
    }
}

/// Checks, before any run, that an output path can be written: it names a file (no trailing
/// `/`), its folder exists, a file can be made there, or it is a device or FIFO that may be
/// opened for writing (`record::check_writable`).
fn check_output(flag: &str, path: &Path) -> Result<()> {
    crate::record::check_writable(path)
        .map_err(|why| bad_arg(format!("--{flag} {}", path.display()), why))
}

/// An output must not be one of the run's inputs (the scene, its URDF): it would be overwritten.
fn check_not_input(flag: &str, path: &Path, inputs: &[&Path]) -> Result<()> {
    let same = |a: &Path, b: &Path| {
        a == b || matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
    };
    match inputs.iter().find(|input| same(path, input)) {
        Some(input) => Err(bad_arg(
            format!("--{flag} {}", path.display()),
            format!(
                "expected a new file, not an input of the run ({})",
                input.display()
            ),
        )),
        None => Ok(()),
    }
}

/// Two outputs of one run must not be the same file (the second would overwrite the first).
fn check_distinct(a: (&str, &Option<PathBuf>), b: (&str, &Option<PathBuf>)) -> Result<()> {
    if let ((fa, Some(pa)), (fb, Some(pb))) = (a, b) {
        let same =
            pa == pb || matches!((pa.canonicalize(), pb.canonicalize()), (Ok(x), Ok(y)) if x == y);
        if same {
            return Err(bad_arg(
                format!("--{fa} and --{fb}"),
                format!("expected two different files, both are {}", pa.display()),
            ));
        }
    }
    Ok(())
}

fn cmd_run(
    scene_path: &Path,
    plant: Option<PlantArg>,
    csv: Option<PathBuf>,
    rrd: Option<PathBuf>,
    spawn: bool,
    json: bool,
    set: &[String],
) -> Result<()> {
    let scene = load_scene(scene_path, set)?;
    let inputs = [scene_path, scene.robot.urdf.as_path()];
    if let Some(p) = &csv {
        check_output("csv", p)?;
        check_not_input("csv", p, &inputs)?;
    }
    if let Some(p) = &rrd {
        check_output("rrd", p)?;
        check_not_input("rrd", p, &inputs)?;
    }
    check_distinct(("csv", &csv), ("rrd", &rrd))?;
    let kind = match plant {
        Some(PlantArg::Rapier) => PlantKind::Rapier,
        Some(PlantArg::Analytic) => PlantKind::Analytic,
        None => scene.plant.kind,
    };
    // The CSV is written while the run goes (whole or not at all) and no trace is kept, so
    // memory stays flat however long the run.
    let prepared = prepare(&scene).map_err(|e| run_error(e.into()))?;
    // The flag of each output, for a run error that names its file.
    let named: Vec<(&str, PathBuf)> = [("csv", &csv), ("rrd", &rrd)]
        .into_iter()
        .filter_map(|(flag, p)| p.clone().map(|p| (flag, p)))
        .collect();
    let mut builder = RunBuilder::new(&scene)
        .prepared(prepared)
        .plant(kind)
        .rrd_options(RrdOptions { path: rrd, spawn });
    if let Some(csv) = csv {
        builder = builder.csv(csv);
    }
    let run = builder
        .build()
        .map_err(|e| run_error(name_output(e, &named)))?;
    // Geometry the recording cannot show (an unreadable visual mesh): one note each.
    for line in run.notes() {
        note(&format!("armlab: {line}"));
    }
    let out = run
        .finish()
        .map_err(|e| run_error(name_output(e, &named)))?;
    if json {
        emit(&crate::record::summary_json(&out.summary))?;
    } else {
        let s = &out.summary;
        emit(&format!(
            "{}: {} on {} for {} s ({} steps): {}",
            scene.name, s.robot, s.plant, s.duration, s.steps, s.status
        ))?;
        emit(&format!("  final q  = {:?}", s.final_state.q))?;
        emit(&format!("  final ee = {:?}", s.final_state.ee))?;
        emit(&format!("  final f  = {:?}", s.final_state.force))?;
        if let Some(c) = s
            .extra
            .get("controller")
            .filter(|c| c.as_object().is_some_and(|o| !o.is_empty()))
        {
            emit(&format!("  controller = {c}"))?;
        }
        if let Some(e) = s.energy.as_ref() {
            emit(&format!(
                "  energy residual: max {} J, final {} J (max |T + V| {} J)",
                e["residual_max"], e["residual_final"], e["total_max"]
            ))?;
        }
        if let Some(p) = s.extra.get("passivity") {
            emit(&format!("  passivity = {p}"))?;
        }
    }
    if let (Some(at), Some(reason), true) = (
        &out.summary.stopped_at,
        &out.summary.stop_reason,
        out.summary.status == "interrupted",
    ) {
        let files: Vec<String> = named.iter().map(|(_, p)| p.display().to_string()).collect();
        let kept = match files.len() {
            0 => String::new(),
            _ => format!(" in {}", files.join(" and ")),
        };
        return Err(anyhow!(
            "{reason} at t = {at} s: the {} samples recorded until then are kept{kept}",
            out.summary.steps
        ));
    }
    if let (Some(at), Some(reason)) = (&out.summary.stopped_at, &out.summary.stop_reason) {
        return Err(anyhow!(
            "run stopped at t = {at} s: {reason} (what was recorded until then is kept)"
        ));
    }
    Ok(())
}

/// A run's error about one of its output files, with the flag that named it (`--csv
/// /dev/full: cannot write: No space left on device`).
fn name_output(e: RunError, outputs: &[(&str, PathBuf)]) -> RunError {
    let RunError::Failed(message) = e else {
        return e;
    };
    for (flag, p) in outputs {
        if message.starts_with(&format!("{}: ", p.display())) {
            return RunError::Failed(format!("--{flag} {message}"));
        }
    }
    RunError::Failed(message)
}

fn cmd_compare(scene_path: &Path, json: bool, rrd: RrdOptions, set: &[String]) -> Result<()> {
    if let Some(p) = &rrd.path {
        check_output("rrd", p)?;
    }
    let scene = load_scene(scene_path, set)?;
    if let Some(p) = &rrd.path {
        check_not_input("rrd", p, &[scene_path, scene.robot.urdf.as_path()])?;
    }
    let c = compare_scene_recorded(&scene, &rrd).map_err(run_error)?;
    if json {
        emit(&serde_json::to_string_pretty(&c)?)?;
    } else {
        emit(&format!("{}: rapier vs analytic", c.scene))?;
        emit(&format!(
            "  max |Δq| per joint = {:?}",
            c.divergence.max_abs
        ))?;
        emit(&format!("  RMS |Δq| per joint = {:?}", c.divergence.rms))?;
        for (plant, e) in &c.energy {
            emit(&format!(
                "  {plant}: energy drift {:.3e} J (torque-free: {})",
                e.drift, e.torque_free
            ))?;
        }
        for (plant, summary) in [("rapier", &c.rapier), ("analytic", &c.analytic)] {
            if let Some(e) = summary.energy.as_ref() {
                emit(&format!(
                    "  {plant}: energy residual max {} J, final {} J",
                    e["residual_max"], e["residual_final"]
                ))?;
            }
        }
    }
    Ok(())
}

fn cmd_linearize(scene_path: &Path, t: Option<f64>, json: bool, set: &[String]) -> Result<()> {
    use crate::linearize::{linearize, LinearizeError, LinearizeOptions, Mode, OperatingPoint};
    let scene = load_scene(scene_path, set)?;
    let options = LinearizeOptions {
        at: t.map_or(OperatingPoint::Equilibrium, OperatingPoint::Time),
        plant: None,
    };
    let l = linearize(&scene, &options).map_err(|e| match e {
        LinearizeError::BadInput(m)
        | LinearizeError::NoEquilibrium(m)
        | LinearizeError::NotLinearizable(m) => bad(m),
        LinearizeError::Failed(m) => anyhow!(m),
    })?;
    if json {
        return emit(&serde_json::to_string_pretty(&l.to_json())?);
    }
    let op = &l.operating_point;
    let verdict = |stable: bool| if stable { "stable" } else { "UNSTABLE" };
    let mut text = format!(
        "{}: linearised at the {} (t = {} s), control period T = {} s\n  states: {}\n",
        scene.name,
        if op.kind == "equilibrium" {
            "equilibrium"
        } else {
            "run's state"
        },
        op.t,
        l.period,
        l.state_names.join(" ")
    );
    if !l.dropped_states.is_empty() {
        text += &format!(
            "  law states that feed nothing, left out: {}\n",
            l.dropped_states.join(" ")
        );
    }
    text += &format!(
        "  sampled loop (what runs): {}, largest |z| = {:.6}\n",
        verdict(l.stable),
        l.margin
    );
    let row = |m: &Mode, z: bool| {
        let magnitude = if z {
            format!("{:>10.6}", m.magnitude())
        } else {
            String::new()
        };
        format!(
            "    {:>14.6} {:>+14.6}i {magnitude} {:>9.4} {:>12.4}\n",
            m.re, m.im, m.damping_ratio, m.natural_frequency
        )
    };
    text += &format!(
        "    {:>14} {:>15} {:>10} {:>9} {:>12}\n",
        "Re z", "Im z", "|z|", "ζ", "ω_n (rad/s)"
    );
    for m in &l.sampled_modes {
        text += &row(m, true);
    }
    match (l.continuous_stable, l.continuous_margin) {
        (Some(stable), Some(margin)) => {
            text += &format!(
                "  continuous loop: {}, largest Re s = {margin:.6} 1/s\n",
                verdict(stable)
            );
            text += &format!(
                "    {:>14} {:>15} {:>9} {:>12}\n",
                "Re s", "Im s", "ζ", "ω_n (rad/s)"
            );
            for m in &l.modes {
                text += &row(m, false);
            }
        }
        _ => text += "  no continuous loop (a sensor delay makes the loop sampled-only)\n",
    }
    say(&text)
}

fn load_model(urdf: &Path, load: UrdfArgs) -> Result<Arc<Model>> {
    let options = LoadOptions {
        ee: load.ee,
        strict: load.strict,
        balance_inertia: load.balance_inertia,
    };
    let loaded = load_urdf_with_notes(urdf, &options).map_err(|e| bad_arg("", e.to_string()))?;
    // The loader's warnings and remarks (a broken triangle inequality, a mimic joint, a missing
    // mesh), one line each, already naming the file and the element.
    for line in &loaded.notes {
        note(&format!("armlab: {line}"));
    }
    let model = loaded.model;
    if ee_is_fallback(&model, &options) {
        note(&format!(
            "armlab: {}: no link named 'ee' and no --ee: using the chain's last link '{}' as the tool",
            urdf.display(),
            model.frames[model.ee_frame].name
        ));
    }
    Ok(Arc::new(model))
}

/// Parses `A,B,..` into exactly `n` finite numbers.
fn parse_values(flag: &str, text: &str, n: usize, joints: &[String]) -> Result<Vec<f64>> {
    let values: Vec<&str> = text.split(',').map(str::trim).collect();
    if values.len() != n {
        return Err(bad_arg(
            format!("--{flag}"),
            format!(
                "expected {n} values (one per joint: {}), got {}",
                joints.join(", "),
                values.len()
            ),
        ));
    }
    values
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let x: f64 = v.parse().map_err(|_| {
                bad_arg(
                    format!("--{flag}"),
                    format!("value {} '{v}' is not a number", i + 1),
                )
            })?;
            if !x.is_finite() {
                return Err(bad_arg(
                    format!("--{flag}"),
                    format!("value {} must be finite, got {v}", i + 1),
                ));
            }
            Ok(x)
        })
        .collect()
}

/// `armlab model --task`.
#[derive(Clone, Copy, ValueEnum)]
enum TaskArg {
    Position,
    Pose,
}

/// `armlab ik --rpy | --quat`: the pose target by damped least squares.
fn cmd_pose_ik(
    urdf: &Path,
    x: &str,
    base: Option<&str>,
    (rpy, quat): (Option<String>, Option<String>),
    load: UrdfArgs,
    json: bool,
) -> Result<()> {
    use crate::kinematics::ik::DlsOptions;
    use crate::kinematics::pose_ik::dls_pose_ik;
    use crate::task::orientation::{from_rpy, from_wxyz, to_wxyz};
    let model = load_model(urdf, load)?;
    let (target, offset, local) = ik_target(x, base)?;
    let rotation = match (rpy, quat) {
        (Some(r), _) => {
            let names = ["roll", "pitch", "yaw"].map(String::from);
            let v = parse_values("rpy", &r, 3, &names)?;
            from_rpy([v[0], v[1], v[2]])
                .map_err(|e| bad_arg(format!("--rpy {r}"), e.to_string()))?
        }
        (None, Some(q)) => {
            let names = ["w", "x", "y", "z"].map(String::from);
            let v = parse_values("quat", &q, 4, &names)?;
            from_wxyz([v[0], v[1], v[2], v[3]])
                .map_err(|e| bad_arg(format!("--quat {q}"), e.to_string()))?
        }
        (None, None) => unreachable!("dispatch sends a position target to cmd_ik"),
    };
    let options = DlsOptions {
        tolerance: 1e-10,
        ..DlsOptions::default()
    };
    let start = vec![0.0; model.dof()];
    let q = dls_pose_ik(&model, &local, &rotation, &start, &options)
        .map_err(|e| bad(SceneError::new(urdf, format!("--x {x}"), e.to_string())))?;
    if json {
        let doc = serde_json::json!({
            "robot": model.name,
            "target": target,
            "orientation_wxyz": to_wxyz(&rotation),
            "base": offset,
            "method": "damped-least-squares (pose)",
            "solutions": [q],
        });
        emit(&serde_json::to_string_pretty(&doc)?)?;
    } else {
        emit(&format!(
            "{} (damped least squares, pose): {q:?}",
            model.name
        ))?;
    }
    Ok(())
}

fn cmd_model(
    urdf: &Path,
    q: &str,
    (qd, qdd, tau): (Option<&str>, Option<&str>, Option<&str>),
    choice: ModelKind,
    (task, derivatives): (Option<TaskArg>, bool),
    load: UrdfArgs,
    json: bool,
) -> Result<()> {
    let model = load_model(urdf, load)?;
    let n = model.dof();
    let names = model.joint_names();
    let q = parse_values("q", q, n, &names)?;
    let zeros = vec![0.0; n];
    let qd = match qd {
        Some(t) => parse_values("qd", t, n, &names)?,
        None => zeros.clone(),
    };
    let qdd = match qdd {
        Some(t) => parse_values("qdd", t, n, &names)?,
        None => zeros.clone(),
    };
    let tau = match tau {
        Some(t) => parse_values("tau", t, n, &names)?,
        None => zeros,
    };
    let mut dynamics = build_dynamics(&model, choice).map_err(|e| {
        bad(SceneError::new(
            urdf,
            format!("--model {}", choice.name()),
            e.to_string(),
        ))
    })?;
    let mut report = model_report(&model, dynamics.as_mut(), &q, &qd, &qdd);
    if let Some(task) = task {
        let (name, pose) = match task {
            TaskArg::Position => ("position", false),
            TaskArg::Pose => ("pose", true),
        };
        let os = crate::inspect::operational_space_report(&model, dynamics.as_mut(), &q, &qd, pose)
            .map_err(|e| {
                bad(SceneError::new(
                    urdf,
                    format!("--task {name}"),
                    e.to_string(),
                ))
            })?;
        report["operational_space"] = os;
    }
    if derivatives {
        let d = crate::inspect::derivatives_report(&model, &q, &qd, &qdd, &tau)
            .map_err(|e| bad(SceneError::new(urdf, "--derivatives", e.to_string())))?;
        if let (Some(out), Some(d)) = (report.as_object_mut(), d.as_object()) {
            out.extend(d.clone());
        }
    }
    if json {
        emit(&serde_json::to_string_pretty(&report).context("JSON")?)?;
    } else {
        say(&model_human(&report).ok_or_else(|| anyhow!("malformed report"))?)?;
    }
    Ok(())
}

fn model_human(r: &serde_json::Value) -> Option<String> {
    use std::fmt::Write as _;
    let mut out = String::new();
    writeln!(
        out,
        "robot {} ({} dof, {} model), tool link {}",
        r["robot"].as_str()?,
        r["dof"],
        r["model"].as_str()?,
        r["ee_link"].as_str()?
    )
    .ok()?;
    writeln!(out, "q   = {}", r["q"]).ok()?;
    writeln!(out, "M   = {}", r["M"]).ok()?;
    writeln!(out, "c   = {}", r["c"]).ok()?;
    writeln!(out, "g   = {}", r["g"]).ok()?;
    writeln!(out, "tau = {}", r["tau"]).ok()?;
    writeln!(out, "ee  = {}", r["ee"]["position"]).ok()?;
    writeln!(out, "J   = {}", r["jacobian"]).ok()?;
    for key in ["drnea_dq", "drnea_dqd", "dfd_dq", "dfd_dqd", "dfd_dtau"] {
        if let Some(v) = r.get(key) {
            writeln!(out, "{key:<9} = {v}").ok()?;
        }
    }
    Some(out)
}
