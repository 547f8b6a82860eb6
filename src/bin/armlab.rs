//! The `armlab` command line: a thin layer over the library (see DESIGN.md, "Command line").
//! Exit codes: 0 success, 2 bad input (one line on stderr, nothing written), 1 anything else.

use anyhow::{anyhow, Context, Result};
use armlab::inspect::{build_dynamics, model_report, ModelChoice};
use armlab::robot::{ee_is_fallback, load_urdf, LoadOptions, Model};
use clap::{Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

/// Bad input: the user's files or arguments are wrong (exit code 2).
#[derive(Debug)]
struct BadInput(String);
impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for BadInput {}

fn bad(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(BadInput(msg.into()))
}

#[derive(Parser)]
#[command(name = "armlab", version, about = "Robot-arm kinematics, dynamics and control against the rapier physics engine")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum ModelArg {
    ClosedForm,
    Generic,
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
        /// Joint accelerations for the inverse dynamics (default zero).
        #[arg(long, allow_hyphen_values = true)]
        qdd: Option<String>,
        /// Closed-form (recognised from the robot name) or generic algorithms on the URDF.
        #[arg(long, value_enum, default_value = "generic")]
        model: ModelArg,
        /// Tool link, where the URDF has no link named `ee`.
        #[arg(long)]
        ee: Option<String>,
        /// Print JSON (the default output is a readable summary).
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let code = if e.downcast_ref::<BadInput>().is_some() {
                2
            } else {
                1
            };
            eprintln!("armlab: {}", one_line(&e));
            ExitCode::from(code)
        }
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
            model,
            ee,
            json,
        } => cmd_model(&urdf, &q, qd.as_deref(), qdd.as_deref(), model, ee, json),
    }
}

fn load_model(urdf: &Path, ee: Option<String>) -> Result<Arc<Model>> {
    let options = LoadOptions { ee };
    let model = load_urdf(urdf, &options).map_err(|e| bad(e.to_string()))?;
    if ee_is_fallback(&model, &options) {
        eprintln!(
            "armlab: {}: no link named 'ee' and no --ee: using the chain's last link '{}' as the tool",
            urdf.display(),
            model.frames[model.ee_frame].name
        );
    }
    Ok(Arc::new(model))
}

/// Parses `A,B,..` into exactly `n` finite numbers.
fn parse_values(flag: &str, text: &str, n: usize, joints: &[String]) -> Result<Vec<f64>> {
    let values: Vec<&str> = text.split(',').map(str::trim).collect();
    if values.len() != n {
        return Err(bad(format!(
            "--{flag}: expected {n} values (one per joint: {}), got {}",
            joints.join(", "),
            values.len()
        )));
    }
    values
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let x: f64 = v
                .parse()
                .map_err(|_| bad(format!("--{flag}: value {} '{v}' is not a number", i + 1)))?;
            if !x.is_finite() {
                return Err(bad(format!(
                    "--{flag}: value {} must be finite, got {v}",
                    i + 1
                )));
            }
            Ok(x)
        })
        .collect()
}

fn cmd_model(
    urdf: &Path,
    q: &str,
    qd: Option<&str>,
    qdd: Option<&str>,
    choice: ModelArg,
    ee: Option<String>,
    json: bool,
) -> Result<()> {
    let model = load_model(urdf, ee)?;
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
        None => zeros,
    };
    let choice = match choice {
        ModelArg::ClosedForm => ModelChoice::ClosedForm,
        ModelArg::Generic => ModelChoice::Generic,
    };
    let mut dynamics = build_dynamics(&model, choice)
        .map_err(|e| bad(format!("{}: --model closed-form: {e}", urdf.display())))?;
    let report = model_report(&model, dynamics.as_mut(), &q, &qd, &qdd);
    if json {
        println!("{}", serde_json::to_string_pretty(&report).context("JSON")?);
    } else {
        print_model_human(&report).ok_or_else(|| anyhow!("malformed report"))?;
    }
    Ok(())
}

fn print_model_human(r: &serde_json::Value) -> Option<()> {
    println!(
        "robot {} ({} dof, {} model), tool link {}",
        r["robot"].as_str()?,
        r["dof"],
        r["model"].as_str()?,
        r["ee_link"].as_str()?
    );
    println!("q   = {}", r["q"]);
    println!("M   = {}", r["M"]);
    println!("c   = {}", r["c"]);
    println!("g   = {}", r["g"]);
    println!("tau = {}", r["tau"]);
    println!("ee  = {}", r["ee"]["position"]);
    println!("J   = {}", r["jacobian"]);
    Some(())
}
