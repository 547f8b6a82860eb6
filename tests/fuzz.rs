//! A structured fuzzer on stable Rust: mutations of the shipped URDFs (urdf/*.urdf), the scenes
//! (scenes/*.toml) and `--set` strings, each fed through the loaders and, when it loads, a run of
//! at most 10 steps, in-process through the library; mutations of mesh files (COLLADA, STL, OBJ:
//! truncation, corrupt indices, huge counts, bytes) fed through the mesh reader and the convex
//! hull; and a capped share of inputs nested deep (URDF and COLLADA elements around the depth
//! bound and far past it, at most 30 000 levels). Zero panics (and no stack overflow): every
//! rejection must come back as an error value.
//!
//! - Default (CI): `ARMLAB_FUZZ_INPUTS` inputs (100 000) from a fixed seed, split over one thread
//!   per core (at most 4), each with its own seed (`seed + thread`).
//! - Long mode: `ARMLAB_FUZZ_SECONDS=3600` runs for that long from a seed taken from the clock
//!   (`ARMLAB_FUZZ_SEED` fixes it), printing its tally at the end.
//! - A panicking input is minimised (lines dropped while it still panics) and written to
//!   `tests/fuzz_regressions/` (`<hash>.urdf`, or `<hash>.toml` with its `--set` strings in
//!   `<hash>.set`); every file there is replayed first, so a fixed bug stays fixed.
//!
//! The mutator is a small deterministic one (the tests' `armlab::testing::Rng`, SplitMix64)
//! rather than proptest: the inputs are whole files, each mutation is one structured edit (a
//! number, a name, a joint type, a key's value, a line) and 100 000 of them must fit in well
//! under a minute.

mod common;

use armlab::dynamics::ModelKind;
use armlab::inspect::{build_dynamics, model_report};
use armlab::multibody::Model;
use armlab::robot::mesh::parse_mesh;
use armlab::robot::{parse_urdf_with_notes, LoadOptions};
use armlab::run::{memory, prepare_loaded, RunBuilder, StepOutcome};
use armlab::scene::Scene;
use armlab::sweep::Vary;
use armlab::testing::Rng;
use common::crate_path;
use nalgebra::Vector3;
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Numbers a hostile file would hold.
const NUMBERS: &[&str] = &[
    "nan",
    "NaN",
    "inf",
    "-inf",
    "-1",
    "0",
    "-0",
    "1e-300",
    "1e300",
    "1e400",
    "-1e308",
    "5e-324",
    "1e9",
    "-1e9",
    "3.5",
    "0.001",
    "1e-12",
    "2",
    "100000000",
    "18446744073709551616",
    "",
    "abc",
    "1 2",
    "0x10",
    "1,5",
    "--1",
    ".",
    "1e",
    "+inf",
];

/// A hostile TOML value.
fn toml_value(rng: &mut Rng) -> String {
    match rng.below(14) {
        0 => rng
            .pick(&["nan", "inf", "-inf", "-0.0", "1e-300", "1e300", "-1.0"])
            .to_string(),
        1 => rng
            .pick(&[
                "0",
                "-1",
                "9223372036854775807",
                "-9223372036854775808",
                "1",
            ])
            .to_string(),
        2 => format!("\"{}\"", rng.pick(KIND_NAMES)),
        3 => rng
            .pick(&["\"\"", "\"bogus\"", "\"../urdf/none.urdf\"", "\"é\\u0000\""])
            .to_string(),
        4 => "[]".to_string(),
        5 => format!(
            "[{}]",
            (0..rng.below(8))
                .map(|_| number(rng))
                .collect::<Vec<_>>()
                .join(",")
        ),
        6 => "[[1.0],[2.0, 3.0]]".to_string(),
        7 => "{}".to_string(),
        8 => "{ kind = \"wall\" }".to_string(),
        9 => "true".to_string(),
        10 => format!("[{}]", vec!["0.5"; 1 + rng.below(12)].join(",")),
        11 => "1979-05-27T07:32:00Z".to_string(),
        _ => number(rng),
    }
}

fn number(rng: &mut Rng) -> String {
    match rng.below(4) {
        0 => rng
            .pick(&["nan", "inf", "-inf", "-1.0", "0.0", "1e300", "1e-300"])
            .to_string(),
        1 => format!("{}", (rng.next_u64() % 2001) as f64 / 100.0 - 10.0),
        2 => format!("{}", rng.next_u64() % 7),
        _ => format!("{:e}", 10f64.powi(rng.below(40) as i32 - 20)),
    }
}

/// Kinds, law and reference names, model kinds: the strings the schema recognises.
const KIND_NAMES: &[&str] = &[
    "rapier",
    "analytic",
    "closed_form",
    "generic",
    "none",
    "torque",
    "pd",
    "pid",
    "inertia_pd",
    "computed_torque",
    "adaptive_mass",
    "slotine_li",
    "os_pd_gravity",
    "compliance",
    "os_inverse_dynamics",
    "impedance",
    "admittance",
    "force",
    "parallel_force_position",
    "hold",
    "cubic",
    "quintic",
    "double_s",
    "sine",
    "cartesian_line",
    "joint",
    "cartesian",
    "table",
    "cube",
    "wall",
    "model",
    "desired",
    "ee",
    "link1",
];

/// Key paths a `--set` may aim at (some valid, some not).
const KEYS: &[&str] = &[
    "plant.dt",
    "plant.duration",
    "plant.kind",
    "plant.model",
    "plant.rtol",
    "robot.q0",
    "robot.q0.0",
    "robot.q0.7",
    "robot.qd0",
    "robot.base",
    "robot.base_rpy",
    "robot.ee",
    "robot.urdf",
    "controller.kind",
    "controller.kp",
    "controller.kd",
    "controller.kp.0",
    "controller.gravity",
    "controller.md",
    "controller.kf",
    "controller.fd",
    "controller.ki_f",
    "controller.force_filter_hz",
    "controller.approach_speed",
    "controller.inner_kp",
    "controller.model.kind",
    "controller.model.mass_scale",
    "controller.model.length_scale",
    "controller.design",
    "controller.design.settling_time",
    "controller.design.overshoot",
    "controller.pid.ki",
    "controller.pid.anti_windup",
    "controller.adaptive_mass.gamma",
    "controller.adaptive_mass.psi",
    "controller.slotine_li.lambda",
    "controller.torque.tau",
    "controller.torque.schedule",
    "reference.kind",
    "reference.space",
    "reference.target",
    "reference.velocity",
    "reference.duration",
    "reference.waypoints",
    "reference.amplitude",
    "reference.omega",
    "reference.center",
    "objects",
    "objects.0",
    "objects.0.kind",
    "objects.0.size",
    "objects.0.stiffness",
    "objects.0.normal",
    "objects.0.point",
    "objects.0.mass",
    "objects.0.friction",
    "objects.0.damping",
    "objects.0.contact_stiffness",
    "objects.0.dissipation",
    "objects.0.stiction_velocity",
    "objects.9",
    "name",
    "bogus",
    "a..b",
    "",
    "controller.kp.99999999999999999999",
    "robot.q0.-1",
    "objects.0.size.1",
    "objects.1.velocity",
    "objects.1.velocity.0",
    "objects.1.angular_velocity",
    "objects.1.angular_velocity.2",
    "objects.0.velocity",
];

fn set_string(rng: &mut Rng) -> String {
    let key = rng.pick(KEYS);
    match rng.below(10) {
        0 => key.to_string(),
        1 => format!("{key}="),
        2 => format!("{key}={}", rng.pick(NUMBERS)),
        4 | 5 => format!("{key}={}", plausible(rng)),
        3 => format!("{key}=[{}", number(rng)),
        _ => format!("{key}={}", toml_value(rng)),
    }
}

// ---------------------------------------------------------------------------------------------
// Mutations.

/// Byte ranges of the numbers in `text` (digits with sign, point and exponent).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        if starts && (i == 0 || !b[i - 1].is_ascii_alphanumeric()) {
            let s = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit() || matches!(b[i], b'.' | b'e' | b'E' | b'-' | b'+'))
            {
                i += 1;
            }
            spans.push((s, i));
        } else {
            i += 1;
        }
    }
    spans
}

/// Byte ranges of the values of `attr="..."` in `text`.
fn attribute_spans(text: &str, attr: &str) -> Vec<(usize, usize)> {
    let needle = format!("{attr}=\"");
    let mut spans = Vec::new();
    let mut from = 0;
    while let Some(at) = text[from..].find(&needle) {
        let s = from + at + needle.len();
        let Some(len) = text[s..].find('"') else {
            break;
        };
        spans.push((s, s + len));
        from = s + len;
    }
    spans
}

fn replace(text: &str, (s, e): (usize, usize), with: &str) -> String {
    format!("{}{}{}", &text[..s], with, &text[e..])
}

/// A char boundary at or before `i`.
fn boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn mutate_lines(text: &str, rng: &mut Rng) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    if lines.is_empty() {
        return text.to_string();
    }
    let i = rng.below(lines.len());
    match rng.below(3) {
        0 => {
            lines.remove(i);
        }
        1 => {
            let j = rng.below(lines.len());
            lines.insert(j, lines[i]);
        }
        _ => {
            let j = rng.below(lines.len());
            lines.swap(i, j);
        }
    }
    lines.join("\n")
}

/// With `percent` % chance (and a number in the text), the text with one number replaced by a
/// plausible value: the edit most likely to load and reach the engine.
fn plausible_number_edit(text: &str, rng: &mut Rng, percent: u64) -> Option<String> {
    if rng.chance(percent) {
        let spans = number_spans(text);
        if !spans.is_empty() {
            return Some(replace(text, rng.pick(&spans), &plausible(rng)));
        }
    }
    None
}

/// One structured edit of URDF text.
fn mutate_urdf(text: &str, rng: &mut Rng) -> String {
    if let Some(edited) = plausible_number_edit(text, rng, 30) {
        return edited;
    }
    match rng.below(12) {
        0..=2 => {
            let spans = number_spans(text);
            if spans.is_empty() {
                return text.to_string();
            }
            replace(text, rng.pick(&spans), rng.pick(NUMBERS))
        }
        3 => {
            let spans = attribute_spans(text, "type");
            if spans.is_empty() {
                return text.to_string();
            }
            let types = [
                "revolute",
                "continuous",
                "prismatic",
                "fixed",
                "floating",
                "planar",
                "bogus",
                "",
            ];
            replace(text, rng.pick(&spans), rng.pick(&types))
        }
        4 => {
            // A name (link, joint, parent, child) becomes another one: duplicates, loops, orphans.
            let attr = rng.pick(&["name", "link"]);
            let spans = attribute_spans(text, attr);
            if spans.len() < 2 {
                return text.to_string();
            }
            let from = rng.pick(&spans);
            let to = rng.pick(&spans);
            let name = text[from.0..from.1].to_string();
            replace(text, to, &name)
        }
        5 => mutate_lines(text, rng),
        6 => {
            // A geometry the engine or the loader must read.
            let geometry = rng.pick(&[
                "<mesh filename=\"missing.stl\"/>",
                "<mesh filename=\"planar2.urdf\"/>",
                "<mesh filename=\"../scenes/planar2_hold.toml\" scale=\"1 1 1\"/>",
                "<mesh filename=\"package://none/m.dae\"/>",
                "<mesh filename=\"\" scale=\"0 1 1\"/>",
                "<box size=\"nan 1 1\"/>",
                "<box size=\"-1 1 1\"/>",
                "<sphere radius=\"0\"/>",
                "<cylinder radius=\"1e300\" length=\"1\"/>",
                "<capsule radius=\"0.1\" length=\"-1\"/>",
            ]);
            let spans: Vec<usize> = text
                .match_indices("<geometry>")
                .map(|(i, _)| i + 10)
                .collect();
            match spans.as_slice() {
                [] => text.to_string(),
                s => {
                    let at = rng.pick(s);
                    format!("{}{geometry}{}", &text[..at], &text[at..])
                }
            }
        }
        7 => {
            let extras = [
                "<material name=\"m\"><texture/></material>",
                "<mimic joint=\"joint1\" multiplier=\"2\"/>",
                "<safety_controller k_velocity=\"nan\"/>",
                "<!-- ",
                "<link name=\"orphan\"/>",
                "<joint name=\"j\" type=\"fixed\"><parent link=\"base\"/><child link=\"base\"/></joint>",
                "&bogus;",
                "<?xml version=\"1.0\"?>",
            ];
            let at = boundary(text, rng.below(text.len() + 1));
            let at = text[..at].rfind('>').map_or(0, |i| i + 1);
            format!("{}{}{}", &text[..at], rng.pick(&extras), &text[at..])
        }
        8 => {
            let at = boundary(text, rng.below(text.len() + 1));
            text[..at].to_string()
        }
        9 => {
            // An axis or origin vector of the wrong length or values.
            let spans = attribute_spans(text, rng.pick(&["xyz", "rpy"]));
            if spans.is_empty() {
                return text.to_string();
            }
            let v = rng.pick(&[
                "0 0 0",
                "1 0",
                "1 0 0 0",
                "nan 0 1",
                "",
                "1e308 1e308 1e308",
                "a b c",
            ]);
            replace(text, rng.pick(&spans), v)
        }
        10 => {
            let spans = attribute_spans(
                text,
                rng.pick(&["lower", "upper", "effort", "velocity", "value", "damping"]),
            );
            if spans.is_empty() {
                return text.to_string();
            }
            replace(text, rng.pick(&spans), rng.pick(NUMBERS))
        }
        _ => {
            // A byte-level edit (still valid UTF-8).
            let at = boundary(text, rng.below(text.len() + 1));
            let junk = rng.pick(&["<", ">", "\"", "/", "&", "\u{0}", "é", "\n"]);
            format!("{}{}{}", &text[..at], junk, &text[at..])
        }
    }
}

/// Every key path of a TOML value (tables and arrays walked).
fn key_paths(v: &toml::Value, at: &str, out: &mut Vec<String>) {
    let join = |k: &str| {
        if at.is_empty() {
            k.to_string()
        } else {
            format!("{at}.{k}")
        }
    };
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                out.push(join(k));
                key_paths(v, &join(k), out);
            }
        }
        toml::Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                out.push(join(&i.to_string()));
                key_paths(v, &join(&i.to_string()), out);
            }
        }
        _ => {}
    }
}

/// A number that keeps most files loadable but pushes the physics: gains, steps, masses and
/// angles from tiny to huge, either sign.
fn plausible(rng: &mut Rng) -> String {
    let magnitude = 10f64.powf(rng.below(1300) as f64 / 100.0 - 6.0);
    let sign = if rng.chance(20) { -1.0 } else { 1.0 };
    format!("{:?}", sign * magnitude)
}

/// One structured edit of scene text: a key's value, a key dropped or added, a line, or bytes.
fn mutate_scene(text: &str, rng: &mut Rng) -> String {
    if let Some(edited) = plausible_number_edit(text, rng, 40) {
        return edited;
    }
    match rng.below(10) {
        0..=4 => {
            let Ok(mut doc) = text.parse::<toml::Table>() else {
                return mutate_lines(text, rng);
            };
            let mut paths = Vec::new();
            key_paths(&toml::Value::Table(doc.clone()), "", &mut paths);
            if paths.is_empty() {
                return text.to_string();
            }
            let path = rng.pick_ref(&paths).clone();
            let value = toml_value(rng);
            let parsed: Option<toml::Value> = format!("v = {value}")
                .parse::<toml::Table>()
                .ok()
                .and_then(|mut t| t.remove("v"));
            let drop = rng.chance(25);
            edit_at(&mut doc, &path, parsed, drop);
            toml::to_string(&doc).unwrap_or_else(|_| text.to_string())
        }
        5 => {
            let extra = rng.pick(&[
                "\n[[objects]]\nkind = \"wall\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 0.0]\nsize = [1.0, 1.0]\n",
                "\n[[objects]]\nkind = \"cube\"\ncenter = [0.5, 0.0, 0.1]\nsize = 1e-300\nmass = 1e300\n",
                "\n[[objects]]\nkind = \"table\"\ntop_center = [0.5, 0.0, 0.2]\nsize = [1.0, 1.0, 0.2]\nfriction = nan\n",
                "\n[[objects]]\nkind = \"table\"\ntop_center = [0.5, 0.0, 0.2]\nsize = [1.0, 1.0, 0.2]\ncontact_stiffness = 1e-300\ndissipation = 1e300\nstiction_velocity = 1e-300\n",
                "\n[[objects]]\nkind = \"wall\"\npoint = [0.5, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nsize = [1.0, 1.0]\ncontact_stiffness = -1.0\n",
                "\n[controller.pid]\nki = [1.0]\n",
                "\n[controller.torque]\nschedule = [[0.0, 1.0], [0.0, 2.0]]\n",
                "\nbogus = 1\n",
                "\n[plant]\n",
            ]);
            format!("{text}{extra}")
        }
        6 => mutate_lines(text, rng),
        7 => {
            let spans = number_spans(text);
            if spans.is_empty() {
                return text.to_string();
            }
            replace(text, rng.pick(&spans), rng.pick(NUMBERS))
        }
        8 => {
            let at = boundary(text, rng.below(text.len() + 1));
            text[..at].to_string()
        }
        _ => {
            let at = boundary(text, rng.below(text.len() + 1));
            let junk = rng.pick(&["[", "]", "\"", "=", "\n", "é", "#", "'''", "\\"]);
            format!("{}{}{}", &text[..at], junk, &text[at..])
        }
    }
}

/// Sets (or drops) the value at a key path of a TOML table.
fn edit_at(doc: &mut toml::Table, path: &str, value: Option<toml::Value>, drop: bool) {
    let segments: Vec<&str> = path.split('.').collect();
    let mut root = toml::Value::Table(std::mem::take(doc));
    edit_value(&mut root, &segments, value, drop);
    if let toml::Value::Table(t) = root {
        *doc = t;
    }
}

fn edit_value(here: &mut toml::Value, segments: &[&str], value: Option<toml::Value>, drop: bool) {
    let Some((first, rest)) = segments.split_first() else {
        return;
    };
    match here {
        toml::Value::Table(t) => {
            if rest.is_empty() {
                if drop {
                    t.remove(*first);
                } else if let Some(v) = value {
                    t.insert(first.to_string(), v);
                }
            } else if let Some(next) = t.get_mut(*first) {
                edit_value(next, rest, value, drop);
            }
        }
        toml::Value::Array(items) => {
            let Ok(i) = first.parse::<usize>() else {
                return;
            };
            if i >= items.len() {
                return;
            }
            if rest.is_empty() {
                if drop {
                    items.remove(i);
                } else if let Some(v) = value {
                    items[i] = v;
                }
            } else {
                edit_value(&mut items[i], rest, value, drop);
            }
        }
        _ => {}
    }
}

// ---------------------------------------------------------------------------------------------
// What each input goes through.

/// The shipped robots' files and texts, and the scenes.
struct Corpus {
    urdfs: Vec<(PathBuf, String)>,
    scenes: Vec<(PathBuf, String)>,
    meshes: Vec<(&'static str, Vec<u8>)>,
}

fn corpus() -> Corpus {
    let read = |dir: &str, ext: &str| -> Vec<(PathBuf, String)> {
        let mut files: Vec<PathBuf> = std::fs::read_dir(crate_path(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == ext))
            .collect();
        files.sort();
        files
            .into_iter()
            .map(|p| {
                let t = std::fs::read_to_string(&p).unwrap();
                (p, t)
            })
            .collect()
    };
    Corpus {
        urdfs: read("urdf", "urdf"),
        scenes: read("scenes", "toml"),
        meshes: mesh_corpus(),
    }
}

/// One input of the fuzzer.
#[derive(Clone, Debug)]
enum Input {
    /// URDF text, read as if it were the file at `path`.
    Urdf {
        path: PathBuf,
        text: String,
        strict: bool,
        balance: bool,
    },
    /// Scene text read as if at `path`, with `--set` strings.
    Scene {
        path: PathBuf,
        text: String,
        sets: Vec<String>,
    },
    /// The bytes of a mesh file of the format `ext` (dae, stl, obj).
    Mesh { ext: String, bytes: Vec<u8> },
}

/// What became of an input that did not panic.
#[derive(Default, Debug)]
struct Tally {
    inputs: u64,
    loaded: u64,
    ran: u64,
}

/// A scene that runs the robot it is given for 10 steps: `robot.urdf` names a shipped file (it
/// must exist), the model comes from the fuzzed text.
fn template_scene(urdf: &Path, dof: usize, kind: &str, law: &str) -> Option<Scene> {
    let text = format!(
        "[robot]\nurdf = {:?}\nq0 = [{}]\n[plant]\nkind = \"{kind}\"\ndt = 0.001\nduration = 0.01\n[controller]\nkind = \"{law}\"\nkp = 10.0\nkd = 1.0\n",
        urdf.display().to_string(),
        vec!["0.1"; dof].join(", ")
    );
    Scene::from_str(&text, &crate_path("scenes/fuzz.toml"), &[]).ok()
}

/// At most 10 steps of the scene on the model, through the library's run API.
fn run_ten_steps(scene: &mut Scene, model: Model, tally: &mut Tally) {
    let Ok(prepared) = prepare_loaded(scene, model) else {
        return;
    };
    // The estimate the run checks, on the planned length; then the run is cut to 10 steps so
    // that a long planned run (or its joint table) costs nothing here.
    let estimate = memory::estimate(scene, prepared.model.dof(), &[], false);
    let _ = memory::check(scene, &estimate);
    scene.plant.duration = scene.plant.duration.min(10.0 * scene.plant.dt);
    let Ok(mut run) = RunBuilder::new(scene).prepared(prepared).build() else {
        return;
    };
    tally.ran += 1;
    for _ in 0..10 {
        match run.step() {
            Ok(StepOutcome::Continue) => {}
            _ => break,
        }
    }
    let _ = run.finish();
}

/// (`robot.urdf`, `robot.ee`) and the model loaded from them, if it loads.
type RobotEntry = ((PathBuf, Option<String>), Option<Model>);

thread_local! {
    /// The robots scene inputs name (the shipped files, unchanged), each parsed once: the scene
    /// inputs fuzz the scene, and the URDF inputs the parser.
    static ROBOTS: RefCell<Vec<RobotEntry>> =
        const { RefCell::new(Vec::new()) };
}

fn load_cached(path: &Path, options: &LoadOptions) -> Option<Model> {
    let key = (path.to_path_buf(), options.ee.clone());
    ROBOTS.with(|r| {
        let mut robots = r.borrow_mut();
        if let Some((_, m)) = robots.iter().find(|(k, _)| *k == key) {
            return m.clone();
        }
        let m = armlab::robot::load_urdf(path, options).ok();
        robots.push((key, m.clone()));
        m
    })
}

fn exercise(input: &Input, tally: &mut Tally) {
    tally.inputs += 1;
    match input {
        Input::Urdf {
            path,
            text,
            strict,
            balance,
        } => {
            let options = LoadOptions {
                ee: None,
                strict: *strict,
                balance_inertia: *balance,
            };
            let Ok(loaded) = parse_urdf_with_notes(text, path, &options) else {
                return;
            };
            tally.loaded += 1;
            let model = Arc::new(loaded.model);
            let n = model.dof();
            if let Ok(mut dynamics) = build_dynamics(&model, ModelKind::Generic) {
                let q = vec![0.3; n];
                let _ = model_report(&model, dynamics.as_mut(), &q, &q, &q);
            }
            let (kind, law) = if text.len() % 2 == 0 {
                ("rapier", "pd")
            } else {
                ("analytic", "computed_torque")
            };
            if let Some(mut scene) = template_scene(path, n, kind, law) {
                run_ten_steps(&mut scene, (*model).clone(), tally);
            }
        }
        Input::Scene { path, text, sets } => {
            // The sweep's own parsing of the same strings as `--vary` values.
            for set in sets {
                if let Ok(vary) = Vary::parse(set) {
                    let _ = armlab::sweep::combination_count(&[vary.clone(), vary]);
                }
            }
            let Ok(mut scene) = Scene::from_str(text, path, sets) else {
                return;
            };
            tally.loaded += 1;
            let options = LoadOptions {
                ee: scene.robot.ee.clone(),
                ..LoadOptions::default()
            };
            let Some(model) = load_cached(&scene.robot.urdf, &options) else {
                return;
            };
            run_ten_steps(&mut scene, model, tally);
        }
        Input::Mesh { ext, bytes } => {
            let path = crate_path(&format!("tests/data/fuzz.{ext}"));
            let Ok(parts) = parse_mesh(bytes, &path, &Vector3::repeat(1.0)) else {
                return;
            };
            tally.loaded += 1;
            // What the engine makes of it: the convex hull of every vertex.
            let points: Vec<rapier3d_f64::math::Vector> = parts
                .iter()
                .flat_map(|p| &p.positions)
                .map(|v| rapier3d_f64::math::Vector::new(v[0] as f64, v[1] as f64, v[2] as f64))
                .collect();
            let _ = rapier3d_f64::geometry::SharedShape::convex_hull(&points);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Meshes and nesting depth.

/// The mesh files the mesh inputs start from: the COLLADA fixture, a binary and an ASCII STL,
/// an OBJ.
fn mesh_corpus() -> Vec<(&'static str, Vec<u8>)> {
    let v = [
        [0.0f32, 0.0, 0.0],
        [0.1, 0.0, 0.0],
        [0.0, 0.1, 0.0],
        [0.0, 0.0, 0.1],
    ];
    let faces = [[0usize, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    let mut stl = vec![b' '; 80];
    stl.extend_from_slice(&(faces.len() as u32).to_le_bytes());
    let mut ascii = String::from("solid t\n");
    for f in faces {
        stl.extend_from_slice(&[0u8; 12]);
        ascii.push_str("facet normal 0 0 1\nouter loop\n");
        for i in f {
            for c in v[i] {
                stl.extend_from_slice(&c.to_le_bytes());
            }
            ascii.push_str(&format!("vertex {} {} {}\n", v[i][0], v[i][1], v[i][2]));
        }
        stl.extend_from_slice(&[0u8; 2]);
        ascii.push_str("endloop\nendfacet\n");
    }
    ascii.push_str("endsolid t\n");
    let obj = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nvn 0 0 1\nf 1//1 3//1 2//1\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    vec![
        (
            "dae",
            std::fs::read(crate_path("tests/data/tetra.dae")).unwrap(),
        ),
        ("stl", stl),
        ("stl", ascii.into_bytes()),
        ("obj", obj.as_bytes().to_vec()),
    ]
}

/// Indices and counts a corrupt mesh would hold.
const MESH_NUMBERS: &[&str] = &[
    "99999",
    "4294967295",
    "4294967296",
    "-1",
    "0",
    "4000000000",
    "18446744073709551615",
    "nan",
    "1e39",
    "-0",
    "3",
    "",
];

/// One edit of a mesh file: truncation, a corrupt index or count, a huge STL triangle count,
/// bytes.
fn mutate_mesh(ext: &str, bytes: &[u8], rng: &mut Rng) -> Vec<u8> {
    let text = std::str::from_utf8(bytes).ok();
    match (rng.below(6), text) {
        (0, _) => bytes[..rng.below(bytes.len() + 1)].to_vec(),
        (1, _) if ext == "stl" && bytes.len() >= 84 && !bytes.starts_with(b"solid") => {
            // The binary header's triangle count.
            let count = rng.pick(&[0u32, 1, 3, 5, u32::MAX, 4_000_000_000, 1 << 31]);
            let mut b = bytes.to_vec();
            b[80..84].copy_from_slice(&count.to_le_bytes());
            b
        }
        (1 | 2, Some(t)) => {
            // A number: an index of `<p>` or `f`, a `count`, a coordinate.
            let spans = number_spans(t);
            if spans.is_empty() {
                return bytes.to_vec();
            }
            replace(t, rng.pick(&spans), rng.pick(MESH_NUMBERS)).into_bytes()
        }
        (3, Some(t)) if ext == "dae" => {
            let spans =
                attribute_spans(t, rng.pick(&["count", "stride", "offset", "source", "url"]));
            if spans.is_empty() {
                return bytes.to_vec();
            }
            let with = rng.pick(&["4000000000", "0", "-1", "#nowhere", "", "99999"]);
            replace(t, rng.pick(&spans), with).into_bytes()
        }
        (3, Some(t)) => mutate_lines(t, rng).into_bytes(),
        (4, Some(t)) if ext == "dae" => mutate_urdf(t, rng).into_bytes(),
        _ => {
            // A byte flipped, one dropped or one doubled.
            if bytes.is_empty() {
                return b"<".to_vec();
            }
            let mut b = bytes.to_vec();
            let i = rng.below(b.len());
            match rng.below(3) {
                0 => b[i] ^= 1 << rng.below(8),
                1 => {
                    b.remove(i);
                }
                _ => b.insert(i, b[i]),
            }
            b
        }
    }
}

/// Nesting depths tried: around the bound, and far past it (capped at 30 000 levels, about
/// 210 kB of tags).
fn nesting_depth(rng: &mut Rng) -> usize {
    let bound = armlab::files::MAX_XML_DEPTH;
    rng.pick(&[
        bound - 10,
        bound - 3,
        bound - 2,
        bound,
        bound + 1,
        1000,
        30_000,
    ])
}

/// `text` with `depth` levels of `<tag>` wrapped into it after the first `>` of `anchor`.
fn nested(text: &str, anchor: &str, tag: &str, depth: usize) -> String {
    let Some(at) = text
        .find(anchor)
        .and_then(|a| text[a..].find('>').map(|b| a + b + 1))
    else {
        return text.to_string();
    };
    format!(
        "{}{}{}{}",
        &text[..at],
        format!("<{tag}>").repeat(depth),
        format!("</{tag}>").repeat(depth),
        &text[at..]
    )
}

fn generate(corpus: &Corpus, rng: &mut Rng) -> Input {
    let edits = 1 + rng.below(3);
    // A capped share of deeply nested XML (each costs a scan of up to 210 kB).
    if rng.next_u64() % 1000 < 5 {
        let depth = nesting_depth(rng);
        if rng.chance(50) {
            let (path, text) = rng.pick_ref(&corpus.urdfs);
            let tag = rng.pick(&["a", "visual", "link"]);
            return Input::Urdf {
                path: path.clone(),
                text: nested(text, "<link ", tag, depth),
                strict: false,
                balance: false,
            };
        }
        let (_, dae) = &corpus.meshes[0];
        let text = String::from_utf8_lossy(dae);
        let tag = rng.pick(&["extra", "node"]);
        return Input::Mesh {
            ext: "dae".into(),
            bytes: nested(&text, "<visual_scene ", tag, depth).into_bytes(),
        };
    }
    if rng.chance(10) {
        let (ext, bytes) = rng.pick_ref(&corpus.meshes);
        let mut bytes = bytes.clone();
        for _ in 0..edits {
            bytes = mutate_mesh(ext, &bytes, rng);
        }
        return Input::Mesh {
            ext: ext.to_string(),
            bytes,
        };
    }
    if rng.chance(40) {
        let (path, text) = rng.pick_ref(&corpus.urdfs);
        let mut text = text.clone();
        for _ in 0..edits {
            text = mutate_urdf(&text, rng);
        }
        Input::Urdf {
            path: path.clone(),
            text,
            strict: rng.chance(30),
            balance: rng.chance(30),
        }
    } else {
        let (path, text) = rng.pick_ref(&corpus.scenes);
        let mut text = text.clone();
        let mut sets = Vec::new();
        for _ in 0..edits {
            if rng.chance(50) {
                text = mutate_scene(&text, rng);
            } else {
                sets.push(set_string(rng));
            }
        }
        Input::Scene {
            path: path.clone(),
            text,
            sets,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Panics: caught, described, minimised, kept.

thread_local! {
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// The panic's message and location, if `f` panics (with [`install_quiet_hook`] installed).
fn catch(f: impl FnOnce()) -> Option<String> {
    LAST_PANIC.with(|p| p.borrow_mut().take());
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    caught.err().map(|_| {
        LAST_PANIC
            .with(|p| p.borrow_mut().take())
            .unwrap_or_else(|| "a panic without a message".into())
    })
}

/// The panic's message and location, if `input` panics.
fn panics(input: &Input) -> Option<String> {
    catch(|| exercise(input, &mut Tally::default()))
}

/// Drops lines (and `--set` strings) while the input still panics the same way.
fn minimise(input: &Input, message: &str) -> Input {
    if let Input::Mesh { .. } = input {
        // Bytes, not lines: kept as found.
        return input.clone();
    }
    let same = |i: &Input| panics(i).is_some_and(|m| m == message);
    let mut best = input.clone();
    let text_of = |i: &Input| match i {
        Input::Urdf { text, .. } | Input::Scene { text, .. } => text.clone(),
        Input::Mesh { .. } => String::new(),
    };
    let with_text = |i: &Input, t: String| match i.clone() {
        Input::Urdf {
            path,
            strict,
            balance,
            ..
        } => Input::Urdf {
            path,
            text: t,
            strict,
            balance,
        },
        Input::Scene { path, sets, .. } => Input::Scene {
            path,
            text: t,
            sets,
        },
        mesh @ Input::Mesh { .. } => mesh,
    };
    let mut chunk = text_of(&best).lines().count().max(1) / 2;
    while chunk >= 1 {
        let mut i = 0;
        loop {
            let lines: Vec<String> = text_of(&best).lines().map(String::from).collect();
            if i >= lines.len() {
                break;
            }
            let end = (i + chunk).min(lines.len());
            let candidate = with_text(&best, [&lines[..i], &lines[end..]].concat().join("\n"));
            if same(&candidate) {
                best = candidate;
            } else {
                i += chunk;
            }
        }
        chunk /= 2;
    }
    if let Input::Scene { path, text, sets } = best.clone() {
        let mut sets = sets;
        let mut k = 0;
        while k < sets.len() {
            let mut fewer = sets.clone();
            fewer.remove(k);
            let candidate = Input::Scene {
                path: path.clone(),
                text: text.clone(),
                sets: fewer.clone(),
            };
            if same(&candidate) {
                sets = fewer;
            } else {
                k += 1;
            }
        }
        best = Input::Scene { path, text, sets };
    }
    best
}

fn regressions_dir() -> PathBuf {
    crate_path("tests/fuzz_regressions")
}

/// Writes a minimised input where the replay finds it; returns the file written.
fn keep(input: &Input) -> PathBuf {
    use std::hash::{Hash, Hasher};
    let dir = regressions_dir();
    let _ = std::fs::create_dir_all(&dir);
    let mut h = std::collections::hash_map::DefaultHasher::new();
    format!("{input:?}").hash(&mut h);
    let stem = format!("{:016x}", h.finish());
    match input {
        Input::Urdf {
            path,
            text,
            strict,
            balance,
        } => {
            // The name keeps what the replay needs: the shipped file it stood for and the options.
            let robot = path.file_stem().unwrap().to_string_lossy();
            let file = dir.join(format!(
                "{stem}.{robot}.{}{}.urdf",
                u8::from(*strict),
                u8::from(*balance)
            ));
            std::fs::write(&file, text).unwrap();
            file
        }
        Input::Scene { path, text, sets } => {
            let scene = path.file_stem().unwrap().to_string_lossy();
            let file = dir.join(format!("{stem}.{scene}.toml"));
            std::fs::write(&file, text).unwrap();
            std::fs::write(dir.join(format!("{stem}.{scene}.set")), sets.join("\n")).unwrap();
            file
        }
        Input::Mesh { ext, bytes } => {
            let file = dir.join(format!("{stem}.mesh.{ext}"));
            std::fs::write(&file, bytes).unwrap();
            file
        }
    }
}

/// The kept inputs, read back as the fuzzer made them.
fn regressions() -> Vec<(PathBuf, Input)> {
    let Ok(entries) = std::fs::read_dir(regressions_dir()) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries.map(|e| e.unwrap().path()).collect();
    files.sort();
    let mut out = Vec::new();
    for file in files {
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        let parts: Vec<&str> = name.split('.').collect();
        let text = || std::fs::read_to_string(&file).unwrap();
        match parts.as_slice() {
            [_, robot, flags, "urdf"] => {
                let flags = flags.as_bytes();
                out.push((
                    file.clone(),
                    Input::Urdf {
                        path: crate_path(&format!("urdf/{robot}.urdf")),
                        text: text(),
                        strict: flags.first() == Some(&b'1'),
                        balance: flags.get(1) == Some(&b'1'),
                    },
                ));
            }
            [_, "mesh", ext] => {
                out.push((
                    file.clone(),
                    Input::Mesh {
                        ext: ext.to_string(),
                        bytes: std::fs::read(&file).unwrap(),
                    },
                ));
            }
            [stem, scene, "toml"] => {
                let sets =
                    std::fs::read_to_string(regressions_dir().join(format!("{stem}.{scene}.set")))
                        .unwrap_or_default()
                        .lines()
                        .map(String::from)
                        .collect();
                out.push((
                    file.clone(),
                    Input::Scene {
                        path: crate_path(&format!("scenes/{scene}.toml")),
                        text: text(),
                        sets,
                    },
                ));
            }
            _ => {}
        }
    }
    out
}

/// CPU time of this thread, s (Linux; `None` elsewhere): on a shared machine the wall time
/// says more about the neighbours than about the fuzzer.
fn thread_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    // Fields after the command name in parentheses; utime and stime are the 14th and 15th of
    // the line, in clock ticks (100 a second on Linux).
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn env_number(name: &str) -> Option<u64> {
    std::env::var(name).ok().and_then(|v| v.trim().parse().ok())
}

fn install_quiet_hook() {
    std::panic::set_hook(Box::new(|info| {
        let message = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        let at = info
            .location()
            .map(|l| format!("{}:{}", l.file(), l.line()))
            .unwrap_or_default();
        LAST_PANIC.with(|p| *p.borrow_mut() = Some(format!("{message} at {at}")));
    }));
}

/// What one stream of the fuzzer did.
struct Worker {
    tally: Tally,
    /// Each distinct panic once: its message and the input.
    panics: Vec<(String, Input)>,
    cpu_seconds: Option<f64>,
}

/// `limit` inputs from `seed` (or until `deadline`), on this thread.
fn fuzz_stream(corpus: &Corpus, seed: u64, limit: u64, deadline: Option<Instant>) -> Worker {
    let cpu_start = thread_cpu_seconds();
    let mut rng = Rng::new(seed);
    let mut tally = Tally::default();
    let mut panics: Vec<(String, Input)> = Vec::new();
    while tally.inputs < limit && deadline.is_none_or(|d| Instant::now() < d) {
        let input = generate(corpus, &mut rng);
        if let Some(message) = catch(|| exercise(&input, &mut tally)) {
            if !panics.iter().any(|(m, _)| *m == message) {
                panics.push((message, input));
            }
        }
    }
    Worker {
        tally,
        panics,
        cpu_seconds: cpu_start.zip(thread_cpu_seconds()).map(|(a, b)| b - a),
    }
}

#[test]
fn fuzz_loaders_and_runs_without_a_panic() {
    install_quiet_hook();
    // The catcher itself sees a panic, with its message and place (else zero panics means
    // nothing).
    let seen = catch(|| panic!("a planted panic")).unwrap_or_default();
    assert!(
        seen.contains("a planted panic") && seen.contains("fuzz.rs"),
        "{seen}"
    );
    // Every kept input first: each was a panic once and must now be an error value or a run.
    let mut failures: Vec<String> = Vec::new();
    let kept = regressions();
    for (file, input) in &kept {
        if let Some(m) = panics(input) {
            failures.push(format!("{}: still panics: {m}", file.display()));
        }
    }

    let corpus = corpus();
    let seconds = env_number("ARMLAB_FUZZ_SECONDS");
    let limit = match seconds {
        Some(_) => u64::MAX,
        None => env_number("ARMLAB_FUZZ_INPUTS").unwrap_or(100_000),
    };
    let deadline = seconds.map(|s| Instant::now() + Duration::from_secs(s));
    let seed = env_number("ARMLAB_FUZZ_SEED").unwrap_or_else(|| match seconds {
        Some(_) => std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.as_nanos() as u64),
        None => 13,
    });
    // One stream of inputs per core (CI has two), each from its own seed.
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get().min(4)) as u64;
    let start = Instant::now();
    let results: Vec<Worker> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                let corpus = &corpus;
                let share = limit / workers + u64::from(w < limit % workers);
                scope.spawn(move || fuzz_stream(corpus, seed.wrapping_add(w), share, deadline))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let elapsed = start.elapsed().as_secs_f64();
    let mut tally = Tally::default();
    let mut cpu = Some(0.0);
    let mut seen: Vec<String> = Vec::new();
    for r in results {
        tally.inputs += r.tally.inputs;
        tally.loaded += r.tally.loaded;
        tally.ran += r.tally.ran;
        cpu = cpu.zip(r.cpu_seconds).map(|(a, b)| a + b);
        for (message, input) in r.panics {
            // One kept file per distinct panic site.
            if !seen.contains(&message) {
                seen.push(message.clone());
                let small = minimise(&input, &message);
                let file = keep(&small);
                failures.push(format!("{message} (minimised input: {})", file.display()));
            }
        }
    }
    let _ = std::panic::take_hook();
    let cpu = cpu.map_or("CPU time unknown".into(), |c| format!("{c:.1} s of CPU"));
    println!(
        "fuzz: seed {seed}, {workers} thread(s): {} inputs in {elapsed:.1} s ({cpu}; {:.0} per second), {} loaded, {} ran up to 10 steps, {} kept regressions replayed, {} distinct panics",
        tally.inputs,
        tally.inputs as f64 / elapsed.max(1e-9),
        tally.loaded,
        tally.ran,
        kept.len(),
        failures.len()
    );
    assert!(
        failures.is_empty(),
        "{} panic(s):\n{}",
        failures.len(),
        failures.join("\n")
    );
}
