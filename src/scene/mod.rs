//! Scene files: the TOML schema of docs/design.md, `--set` overrides, and validation.
//!
//! Loading is one pipeline, so that a value from the command line is checked exactly like one from
//! the file: parse TOML → apply `--set` overrides to the parsed value → deserialise against the
//! schema (unknown keys and wrong types are errors naming their key path) → check every number is
//! finite → check signs, ranges and the lengths knowable without the robot → check the URDF exists.
//! Lengths that depend on the robot are checked by [`Scene::validate_against_dof`] once the caller
//! has loaded the URDF.
//!
//! Every error is a [`SceneError`] whose `Display` is one line:
//! `<file>: <key path>: <what was expected>`.
//!
//! Conventions the schema fixes:
//! - Gains and limits ([`PerAxis`]) are a list with one value per joint (or Cartesian axis), or
//!   one number meaning the same value for all.
//! - Cartesian lists (operational-space gains, Cartesian reference points) have 3 values (x, y, z),
//!   or 2 for a planar arm; all of them in one scene must agree.

mod de;
mod error;
pub mod law;
pub mod overrides;
pub mod schema;
mod validate;

use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Value;

pub use error::SceneError;
pub use law::{
    BuildLaw, Law, LawConfig, NoConfig, ReferenceSpaces, ReferenceUse, Registry, RegistryError,
};
pub use overrides::{apply_override, override_path};
pub use schema::{
    ActuatorsConfig, AdaptiveMassConfig, ChannelConfig, ContactConfig, ControllerConfig,
    CubeObject, DesignConfig, EffortLimit, ForceSource, FtConfig, GravityMode, LawTable,
    ModelConfig, ModelKind, ObjectConfig, ObserverConfig, PerAxis, PidConfig, PlantConfig,
    PlantKind, RecordConfig, ReferenceConfig, ReferenceKind, RobotConfig, SensorsConfig,
    SlotineLiConfig, SoftnessConfig, Space, TableObject, TorqueConfig, VelocityLimit,
    VelocitySource, WallObject, MAX_SENSOR_DELAY,
};

use crate::config::{issue, Issue};
use schema::RobotFile;
use std::sync::Arc;

/// A loaded, validated scene. Built only by [`Scene::load`], [`Scene::from_str`] and
/// [`Scene::from_value`], which check everything knowable without the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The scene file as given (used in error messages and to resolve relative paths).
    pub path: PathBuf,
    /// `name`, or the file stem when omitted.
    pub name: String,
    /// `description`, free text, if given.
    pub description: Option<String>,
    /// `[robot]`: the URDF, its placement and initial state.
    pub robot: RobotConfig,
    /// `[plant]`: the plant kind, time steps, duration and contact settings.
    pub plant: PlantConfig,
    /// `[[objects]]`: the world objects, in file order.
    pub objects: Vec<ObjectConfig>,
    /// Omitted `[controller]` = kind "none" (zero torque).
    pub controller: ControllerConfig,
    /// The registered law `controller.kind` names, resolved when the scene was loaded: its keys,
    /// the reference spaces it accepts and its constructor.
    pub law: Arc<Law>,
    /// Omitted `[reference]` = hold the start (q0) in joint space.
    pub reference: ReferenceConfig,
    /// `[sensors]`: what the law measures; omitted = the true state.
    pub sensors: SensorsConfig,
    /// `[observer]`: the momentum observer the run keeps beside the law, if any.
    pub observer: Option<ObserverConfig>,
    /// `[record]`: what the run records beyond the default columns (the energy audit).
    pub record: RecordConfig,
}

/// The top level as written; `objects` is deserialised entry by entry (see [`objects_from`]).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    name: Option<String>,
    description: Option<String>,
    robot: RobotFile,
    plant: PlantConfig,
    #[serde(default)]
    controller: ControllerConfig,
    #[serde(default)]
    reference: ReferenceConfig,
    #[serde(default)]
    sensors: SensorsConfig,
    observer: Option<ObserverConfig>,
    #[serde(default)]
    record: RecordConfig,
    #[serde(default)]
    #[allow(dead_code)]
    objects: Option<serde::de::IgnoredAny>,
}

impl Scene {
    /// Reads, overrides (`path=value` strings, applied in order) and validates a scene file whose
    /// `controller.kind` is a law of `registry`. ([`Scene::load`], in `assemble`, is this with
    /// the built-in laws.)
    pub fn load_with(
        path: &Path,
        overrides: &[String],
        registry: &Registry,
    ) -> Result<Scene, SceneError> {
        // The one bounded reader of inputs: a FIFO or a device cannot make this read without end.
        let text = crate::files::read_input(path)
            .map_err(|e| SceneError::new(path, "", format!("cannot read the scene file: {e}")))?;
        Scene::from_str_with(&text, path, overrides, registry)
    }

    /// Like [`Scene::load_with`] for scene text already read; `path` names it in errors and
    /// anchors relative paths (`robot.urdf`).
    pub fn from_str_with(
        text: &str,
        path: &Path,
        overrides: &[String],
        registry: &Registry,
    ) -> Result<Scene, SceneError> {
        let table: toml::Table = toml::from_str(text).map_err(|e| syntax_error(&e, text, path))?;
        Scene::from_value_with(Value::Table(table), path, overrides, registry)
    }

    /// Like [`Scene::from_str_with`] for a parsed TOML document (the sweep edits values, then
    /// builds).
    pub fn from_value_with(
        mut value: Value,
        path: &Path,
        overrides: &[String],
        registry: &Registry,
    ) -> Result<Scene, SceneError> {
        if !value.is_table() {
            return Err(SceneError::new(
                path,
                "",
                "expected a TOML document (a table)",
            ));
        }
        for assignment in overrides {
            overrides::apply(&mut value, assignment)
                .map_err(|e| SceneError::new(path, e.key, e.message))?;
        }
        let fail = |e: Issue| {
            let culprit = override_culprit(&e.key, overrides);
            let error = SceneError::new(path, e.key, e.message);
            match culprit {
                Some(assignment) => error.noting(&format!("from --set {assignment}")),
                None => error,
            }
        };
        default_reference_space(&mut value);
        let mut file: SceneFile = de::from_value(&value, "")
            .map_err(|e| fail(issue(e.path.unwrap_or_default(), e.message)))?;
        let law = registry
            .resolve(value.get("controller").and_then(|c| c.get("kind")))
            .map_err(fail)?;
        if let Some(Value::Table(controller)) = value.get("controller") {
            for (key, table) in controller {
                if let Some(owner) = registry.get(key).filter(|l| l.table_keys().is_some()) {
                    file.controller.tables.insert(
                        key.clone(),
                        schema::LawTable {
                            law: owner.clone(),
                            value: table.clone(),
                        },
                    );
                }
            }
        }
        let mut objects = objects_from(&value).map_err(fail)?;
        validate::check_finite(&value, "").map_err(fail)?;

        let robot = resolve_robot(file.robot, path);
        let scene_name = file.name.unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        });
        validate::check_plant(&file.plant).map_err(fail)?;
        for (i, object) in objects.iter_mut().enumerate() {
            validate::check_object(object, i).map_err(fail)?;
        }
        validate::check_controller(&file.controller, &law).map_err(fail)?;
        check_controller_keys(&value, &law, registry).map_err(fail)?;
        crate::reference::check_reference(&file.reference).map_err(fail)?;
        check_reference_space(&law, &file.reference).map_err(fail)?;
        validate::check_reference_orientation(&file.controller, &law, &file.reference)
            .map_err(fail)?;
        validate::check_robot(&robot).map_err(fail)?;
        validate::check_model_armature(&file.controller, &robot).map_err(fail)?;
        validate::check_sensors(&file.sensors).map_err(fail)?;
        validate::check_observer(&file.controller, file.observer.as_ref(), &file.sensors)
            .map_err(fail)?;

        Ok(Scene {
            path: path.to_path_buf(),
            name: scene_name,
            description: file.description,
            robot,
            plant: file.plant,
            objects,
            controller: file.controller,
            law,
            reference: file.reference,
            sensors: file.sensors,
            observer: file.observer,
            record: file.record,
        })
    }

    /// What reference the scene's law receives: `reference.space` as the law accepts it (scene
    /// loading has refused a space it does not).
    pub fn reference_use(&self) -> ReferenceUse {
        self.law
            .reference_spaces()
            .resolve(self.reference.space)
            .unwrap_or(match self.reference.space {
                Space::Joint => ReferenceUse::Joint,
                Space::Cartesian => ReferenceUse::Cartesian,
            })
    }

    /// Checks every length that depends on the robot: `robot.q0`, `robot.qd0`, `controller.tau`,
    /// `controller.schedule` rows (1 + dof), the joint-space gains (`kp`, `kd`, `ki`, `lambda` of
    /// the joint-space laws) and a joint-space reference (target, waypoints, center, amplitude,
    /// omega, limits) and the `[sensors.q]` and `[sensors.qd]` lists against `dof`; Cartesian
    /// gains and a Cartesian reference against 2 or 3 (all alike). Scalars fit any length.
    pub fn validate_against_dof(&self, dof: usize) -> Result<(), SceneError> {
        validate::check_dof(
            &self.robot,
            &self.controller,
            &self.law,
            &self.reference,
            &self.sensors,
            dof,
        )
        .map_err(|e| SceneError::new(&self.path, e.key, e.message))
    }

    /// An error about `key` of this scene (for checks made by callers, e.g. reachability).
    pub fn error(&self, key: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::new(&self.path, key, message)
    }
}

/// The last `--set` that wrote `key` (or a table around it, or a key inside it), if one did.
fn override_culprit<'a>(key: &str, overrides: &'a [String]) -> Option<&'a String> {
    overrides.iter().rev().find(|a| {
        override_path(a).is_some_and(|p| {
            key == p || key.starts_with(&format!("{p}.")) || p.starts_with(&format!("{key}."))
        })
    })
}

fn syntax_error(e: &toml::de::Error, text: &str, path: &Path) -> SceneError {
    let key = match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("line {line}, column {column}")
        }
        None => String::new(),
    };
    SceneError::new(path, key, format!("invalid TOML: {}", e.message()))
}

/// The `[controller]`-level keys must be ones the selected law takes (its family keys, `kind`,
/// `model`) or a law's sub-table (`[controller.pid]`, any law's, so a sweep over `kind` can carry
/// several).
fn check_controller_keys(root: &Value, law: &Law, registry: &Registry) -> Result<(), Issue> {
    let Some(Value::Table(controller)) = root.get("controller") else {
        return Ok(());
    };
    for key in controller.keys() {
        let known = schema::RESERVED_CONTROLLER_KEYS.contains(&key.as_str())
            || registry.is_law_table(key)
            || law.takes(key);
        if !known {
            return Err(issue(
                format!("controller.{key}"),
                format!(
                    "not a key of `{}` (its keys: {})",
                    law.name(),
                    law.describe_keys()
                ),
            ));
        }
    }
    Ok(())
}

/// The reference's space must be one the law accepts.
fn check_reference_space(law: &Law, reference: &ReferenceConfig) -> Result<(), Issue> {
    let spaces = law.reference_spaces();
    if spaces.resolve(reference.space).is_some() {
        return Ok(());
    }
    let space = match reference.space {
        Space::Joint => "joint",
        Space::Cartesian => "cartesian",
    };
    let accepted: Vec<&str> = [
        ("\"joint\"", spaces.joint),
        ("\"cartesian\"", spaces.cartesian || spaces.cartesian_via_ik),
    ]
    .iter()
    .filter_map(|(name, ok)| ok.then_some(*name))
    .collect();
    Err(issue(
        "reference.space",
        format!(
            "expected {}: the \"{}\" law takes a {} reference, not \"{space}\"",
            accepted.join(" or "),
            law.name(),
            spaces.describe()
        ),
    ))
}

/// A `cartesian_line` is an ee path, so its `space` defaults to cartesian.
fn default_reference_space(root: &mut Value) {
    if let Some(Value::Table(reference)) = root.get_mut("reference") {
        let is_line = reference.get("kind").and_then(Value::as_str) == Some("cartesian_line");
        if is_line && !reference.contains_key("space") {
            reference.insert("space".into(), Value::String("cartesian".into()));
        }
    }
}

/// `[[objects]]`, each deserialised as the struct its `kind` names, so that errors inside an
/// object keep their full path (`objects.1.mass`), which serde's internally tagged enums lose.
fn objects_from(root: &Value) -> Result<Vec<ObjectConfig>, Issue> {
    let Some(list) = root.get("objects") else {
        return Ok(Vec::new());
    };
    let Some(list) = list.as_array() else {
        return Err(issue(
            "objects",
            "expected an array of tables ([[objects]])",
        ));
    };
    let mut objects = Vec::with_capacity(list.len());
    for (i, entry) in list.iter().enumerate() {
        let at = format!("objects.{i}");
        let Some(table) = entry.as_table() else {
            return Err(issue(at, "expected a table with a kind"));
        };
        let kind = match table.get("kind") {
            Some(Value::String(kind)) => kind.as_str(),
            Some(other) => {
                return Err(issue(
                    format!("{at}.kind"),
                    format!("expected a string, got {}", de::describe(other)),
                ))
            }
            None => return Err(issue(format!("{at}.kind"), "missing required key")),
        };
        let mut fields = table.clone();
        fields.remove("kind");
        let fields = Value::Table(fields);
        let schema_error = |e: de::DeError| issue(e.path.unwrap_or_else(|| at.clone()), e.message);
        let object = match kind {
            "table" => ObjectConfig::Table(de::from_value(&fields, &at).map_err(schema_error)?),
            "cube" => ObjectConfig::Cube(de::from_value(&fields, &at).map_err(schema_error)?),
            "wall" => ObjectConfig::Wall(de::from_value(&fields, &at).map_err(schema_error)?),
            other => {
                return Err(issue(
                    format!("{at}.kind"),
                    format!("expected one of \"table\", \"cube\", \"wall\", got \"{other}\""),
                ))
            }
        };
        objects.push(object);
    }
    Ok(objects)
}

/// `robot.urdf` relative to the scene file's directory; `qd0` defaults to zeros.
fn resolve_robot(robot: RobotFile, scene_path: &Path) -> RobotConfig {
    let urdf = if robot.urdf.is_absolute() {
        robot.urdf
    } else {
        scene_path
            .parent()
            .map_or_else(|| robot.urdf.clone(), |dir| dir.join(&robot.urdf))
    };
    let qd0 = robot.qd0.unwrap_or_else(|| vec![0.0; robot.q0.len()]);
    RobotConfig {
        urdf,
        q0: robot.q0,
        qd0,
        base: robot.base,
        base_rpy: robot.base_rpy,
        ee: robot.ee,
        actuators: robot.actuators,
    }
}
