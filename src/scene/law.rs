//! The law registry: every control law a scene may name in `controller.kind`, built-in or a
//! user's, registered once with its keys, its config type, the reference spaces it accepts and
//! its constructor. Scene loading reads the registry to check `[controller]` (the kind, the
//! family keys the law takes at `[controller]` level, every law sub-table present), and the run
//! builds the law through the constructor the scene resolved at load time.
//!
//! The built-in laws are registered in `assemble` (their constructors live there), by
//! [`Registry::builtin`]; a user crate starts from [`Registry::with_builtins`] and adds its own:
//!
//! ```
//! use armlab::config::Check;
//! use armlab::control::{ControlError, ControlInput, Controller};
//! use armlab::scene::{LawConfig, ReferenceSpaces, Registry, Scene};
//! use serde::Deserialize;
//!
//! /// A joint-space damper: τ = −c q̇.
//! struct Damper { c: f64 }
//! impl Controller for Damper {
//!     fn name(&self) -> &'static str { "damper" }
//!     fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
//!         for (t, v) in tau.iter_mut().zip(input.sensors.qd) { *t = -self.c * v; }
//!         Ok(())
//!     }
//! }
//!
//! #[derive(Deserialize)]
//! #[serde(deny_unknown_fields)]
//! struct DamperConfig { c: f64 }
//! impl LawConfig for DamperConfig {
//!     fn check(&self, at: &str) -> Check { armlab::config::non_negative(&format!("{at}.c"), self.c) }
//! }
//!
//! let mut registry = Registry::with_builtins();
//! registry.register::<DamperConfig>("damper", &[], ReferenceSpaces::ANY, |_scene, _model, config| {
//!     let c = config.map_or(1.0, |cfg| cfg.c);
//!     Ok(Box::new(Damper { c }))
//! }).unwrap();
//! let text = "[robot]\nurdf = \"urdf/planar2.urdf\"\nq0 = [0.5, 0.0]\n\
//!             [plant]\nkind = \"analytic\"\ndt = 0.001\nduration = 0.01\n\
//!             [controller]\nkind = \"damper\"\n[controller.damper]\nc = 2.0\n";
//! let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scene.toml");
//! let scene = Scene::from_str_with(text, &path, &[], &registry).unwrap();
//! assert_eq!(scene.law.name(), "damper");
//! let bad = text.replace("c = 2.0", "c = -2.0");
//! let err = Scene::from_str_with(&bad, &path, &[], &registry).unwrap_err();
//! assert_eq!(err.key, "controller.damper.c");
//! ```

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

use serde::de::DeserializeOwned;
use toml::Value;

use super::{de, Scene, SceneError, Space};
use crate::config::{issue, struct_keys, Check, Issue};
pub use crate::config::{LawConfig, NoConfig};
use crate::control::Controller;
use crate::multibody::Model;

/// The reference spaces a law accepts; the scene's `reference.space` picks one of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReferenceSpaces {
    /// A joint-space reference (q_d, q̇_d, q̈_d).
    pub joint: bool,
    /// A Cartesian reference as written: the tool position in the world (x_d, ẋ_d, ẍ_d), with
    /// its orientation path if it has one.
    pub cartesian: bool,
    /// A Cartesian reference mapped to joints through the IK before it reaches the law (taken
    /// only when `cartesian` is not).
    pub cartesian_via_ik: bool,
}

impl ReferenceSpaces {
    /// Joint-space laws: a joint reference, or a Cartesian one through the IK.
    pub const JOINT: ReferenceSpaces = ReferenceSpaces {
        joint: true,
        cartesian: false,
        cartesian_via_ik: true,
    };
    /// Operational-space laws: the tool's Cartesian reference.
    pub const CARTESIAN: ReferenceSpaces = ReferenceSpaces {
        joint: false,
        cartesian: true,
        cartesian_via_ik: false,
    };
    /// Either space, as written (laws that ignore the reference, or read both).
    pub const ANY: ReferenceSpaces = ReferenceSpaces {
        joint: true,
        cartesian: true,
        cartesian_via_ik: false,
    };

    /// What reaches the law for a scene reference in `space`, or None when it accepts none.
    pub fn resolve(self, space: Space) -> Option<ReferenceUse> {
        match space {
            Space::Joint => self.joint.then_some(ReferenceUse::Joint),
            Space::Cartesian if self.cartesian => Some(ReferenceUse::Cartesian),
            Space::Cartesian => self
                .cartesian_via_ik
                .then_some(ReferenceUse::CartesianViaIk),
        }
    }

    /// "joint or cartesian (through the IK)", for messages.
    pub fn describe(self) -> String {
        let mut parts = Vec::new();
        if self.joint {
            parts.push("joint");
        }
        if self.cartesian {
            parts.push("cartesian");
        }
        if self.cartesian_via_ik {
            parts.push("cartesian (mapped to joints through the IK)");
        }
        parts.join(" or ")
    }
}

/// What reference a law receives in one scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceUse {
    /// A joint-space reference, as written.
    Joint,
    /// A Cartesian (ee position) reference, as written.
    Cartesian,
    /// A Cartesian reference mapped to joints through the IK ([`crate::reference::JointMap`]).
    CartesianViaIk,
}

/// A law's constructor: the loaded scene, the true robot (gravity in its base frame, as
/// `assemble::prepare` leaves it) and the law's typed sub-table if the scene has one.
pub type BuildLaw<C> = dyn Fn(&Scene, &Arc<Model>, Option<&C>) -> Result<Box<dyn Controller>, SceneError>
    + Send
    + Sync;

type ErasedBuild =
    dyn Fn(&Scene, &Arc<Model>) -> Result<Box<dyn Controller>, SceneError> + Send + Sync;
type ErasedCheck = dyn Fn(&Value, &str) -> Check + Send + Sync;
type ErasedDofCheck = dyn Fn(&Value, &str, usize) -> Check + Send + Sync;

/// One registered law. Built by [`Registry::register`].
pub struct Law {
    name: String,
    family_keys: Vec<String>,
    table_keys: &'static [&'static str],
    has_table: bool,
    /// A scene without the sub-table is checked as if it had an empty one.
    required: bool,
    spaces: ReferenceSpaces,
    check_table: Arc<ErasedCheck>,
    check_table_dof: Arc<ErasedDofCheck>,
    build: Arc<ErasedBuild>,
}

impl Law {
    /// The name scenes write in `controller.kind`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The family keys the law takes at `[controller]` level (besides `kind` and `model`).
    pub fn family_keys(&self) -> &[String] {
        &self.family_keys
    }

    /// True when the law takes `key` at `[controller]` level.
    pub fn takes(&self, key: &str) -> bool {
        self.family_keys.iter().any(|k| k == key)
    }

    /// The keys of its own sub-table `[controller.<name>]`, if it has one.
    pub fn table_keys(&self) -> Option<&'static [&'static str]> {
        self.has_table.then_some(self.table_keys)
    }

    /// A scene selecting this law without its sub-table is checked as if it had an empty one.
    pub fn requires_table(&self) -> bool {
        self.required
    }

    /// The reference spaces it accepts.
    pub fn reference_spaces(&self) -> ReferenceSpaces {
        self.spaces
    }

    /// Its gains (`kp`, `kd`, `md`, `inner_kp`, `inner_kd`) are per task axis, not per joint:
    /// the operational-space laws, which take `task` or accept only a Cartesian reference.
    pub fn gains_per_task_axis(&self) -> bool {
        self.takes("task") || (self.spaces.cartesian && !self.spaces.joint)
    }

    /// Builds the law for a loaded scene (whose `controller.kind` is this law).
    pub fn build(
        &self,
        scene: &Scene,
        model: &Arc<Model>,
    ) -> Result<Box<dyn Controller>, SceneError> {
        (self.build)(scene, model)
    }

    /// Checks the law's sub-table (its types, values and ranges) at key path `at`.
    pub fn check_table(&self, table: &Value, at: &str) -> Check {
        (self.check_table)(table, at)
    }

    /// Checks the sub-table's per-joint lengths for a robot of `dof` joints.
    pub fn check_table_dof(&self, table: &Value, at: &str, dof: usize) -> Check {
        (self.check_table_dof)(table, at, dof)
    }

    /// "kp, kd, gravity, passivity, model" (and "[controller.pid] ki, anti_windup"), for messages.
    pub fn describe_keys(&self) -> String {
        let mut keys: Vec<&str> = self.family_keys.iter().map(String::as_str).collect();
        if !matches!(self.name.as_str(), "none" | "torque") {
            keys.push("model");
        }
        let mut text = keys.join(", ");
        if let Some(table) = self.table_keys() {
            if !text.is_empty() {
                text.push_str("; ");
            }
            text.push_str(&format!("[controller.{}] {}", self.name, table.join(", ")));
        }
        if text.is_empty() {
            text.push_str("none");
        }
        text
    }
}

impl fmt::Debug for Law {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Law")
            .field("name", &self.name)
            .field("family_keys", &self.family_keys)
            .field("table_keys", &self.table_keys())
            .field("spaces", &self.spaces)
            .finish_non_exhaustive()
    }
}

impl PartialEq for Law {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

/// Why a law cannot be registered.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RegistryError {
    /// A law of this name is registered already.
    #[error("a law named \"{0}\" is registered already")]
    Duplicate(String),
    /// The name is not a valid law name.
    #[error("\"{name}\" is not a law name: {why}")]
    BadName {
        /// The name given.
        name: String,
        /// What makes it invalid.
        why: &'static str,
    },
    /// The law lists a family key armlab does not read at `[controller]` level.
    #[error("law \"{law}\": \"{key}\" is not a [controller]-level key armlab reads (the family keys: {known})")]
    UnknownFamilyKey {
        /// Name of the law.
        law: String,
        /// The unknown key.
        key: String,
        /// The family keys armlab reads, for the message.
        known: String,
    },
}

/// The `[controller]`-level keys armlab reads ([`super::ControllerConfig`]'s family fields); a law
/// may take any of them.
pub fn family_keys() -> &'static [&'static str] {
    static KEYS: std::sync::OnceLock<Vec<&'static str>> = std::sync::OnceLock::new();
    KEYS.get_or_init(|| {
        struct_keys::<super::ControllerConfig>()
            .iter()
            .copied()
            .filter(|k| !super::schema::RESERVED_CONTROLLER_KEYS.contains(k))
            .collect()
    })
}

/// See the module documentation. Cheap to clone (the laws are shared).
#[derive(Clone, Default)]
pub struct Registry {
    laws: Vec<Arc<Law>>,
    by_name: BTreeMap<String, usize>,
}

impl fmt::Debug for Registry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.names()).finish()
    }
}

impl Registry {
    /// A registry with no laws (the built-in ones: [`Registry::with_builtins`]).
    pub fn empty() -> Self {
        Self::default()
    }

    /// Registers the law `name` with the `[controller]`-level family keys it takes, its config
    /// type `C` (its sub-table `[controller.<name>]`: `NoConfig` for none), the reference
    /// spaces it accepts and its constructor. The sub-table is checked at load time whichever
    /// law a scene selects, so that a sweep over `controller.kind` can carry several.
    pub fn register<C: LawConfig>(
        &mut self,
        name: &str,
        family: &[&str],
        spaces: ReferenceSpaces,
        build: impl Fn(&Scene, &Arc<Model>, Option<&C>) -> Result<Box<dyn Controller>, SceneError>
            + Send
            + Sync
            + 'static,
    ) -> Result<&mut Self, RegistryError> {
        self.register_law::<C>(name, family, spaces, false, build)
    }

    /// [`Registry::register`] for a law whose sub-table is required: a scene without it is
    /// checked as if it had an empty one (the `torque` law's `tau` or `schedule`).
    pub fn register_with_required_table<C: LawConfig + Default>(
        &mut self,
        name: &str,
        family: &[&str],
        spaces: ReferenceSpaces,
        build: impl Fn(&Scene, &Arc<Model>, Option<&C>) -> Result<Box<dyn Controller>, SceneError>
            + Send
            + Sync
            + 'static,
    ) -> Result<&mut Self, RegistryError> {
        self.register_law::<C>(name, family, spaces, true, build)
    }

    fn register_law<C: LawConfig>(
        &mut self,
        name: &str,
        family: &[&str],
        spaces: ReferenceSpaces,
        required: bool,
        build: impl Fn(&Scene, &Arc<Model>, Option<&C>) -> Result<Box<dyn Controller>, SceneError>
            + Send
            + Sync
            + 'static,
    ) -> Result<&mut Self, RegistryError> {
        check_name(name)?;
        if self.by_name.contains_key(name) {
            return Err(RegistryError::Duplicate(name.to_string()));
        }
        if super::schema::RESERVED_CONTROLLER_KEYS.contains(&name) || family_keys().contains(&name)
        {
            return Err(RegistryError::BadName {
                name: name.to_string(),
                why: "it is a [controller]-level key",
            });
        }
        for key in family {
            if !family_keys().contains(key) {
                return Err(RegistryError::UnknownFamilyKey {
                    law: name.to_string(),
                    key: key.to_string(),
                    known: family_keys().join(", "),
                });
            }
        }
        let table_keys = struct_keys::<C>();
        let has_table = std::any::TypeId::of::<C>() != std::any::TypeId::of::<NoConfig>();
        let law_name = name.to_string();
        let check_table = move |table: &Value, at: &str| -> Check {
            let config: C = parse_table(table, at)?;
            config.check(at)
        };
        let check_table_dof = move |table: &Value, at: &str, dof: usize| -> Check {
            let config: C = parse_table(table, at)?;
            config.check_dof(at, dof)
        };
        let build = move |scene: &Scene, model: &Arc<Model>| {
            let key = format!("controller.{law_name}");
            let config = match scene.controller.tables.get(&law_name) {
                Some(table) => Some(
                    parse_table::<C>(&table.value, &key)
                        .map_err(|e| scene.error(e.key, e.message))?,
                ),
                None if required => Some(
                    parse_table::<C>(&Value::Table(Default::default()), &key)
                        .map_err(|e| scene.error(e.key, e.message))?,
                ),
                None => None,
            };
            build(scene, model, config.as_ref())
        };
        self.by_name.insert(name.to_string(), self.laws.len());
        self.laws.push(Arc::new(Law {
            name: name.to_string(),
            family_keys: family.iter().map(|k| k.to_string()).collect(),
            table_keys: if has_table { table_keys } else { &[] },
            has_table,
            spaces,
            required,
            check_table: Arc::new(check_table),
            check_table_dof: Arc::new(check_table_dof),
            build: Arc::new(build),
        }));
        Ok(self)
    }

    /// The law registered as `name`.
    pub fn get(&self, name: &str) -> Option<&Arc<Law>> {
        self.by_name.get(name).map(|&i| &self.laws[i])
    }

    /// Every law, in registration order.
    pub fn laws(&self) -> impl Iterator<Item = &Arc<Law>> {
        self.laws.iter()
    }

    /// Every law's name, in registration order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.laws.iter().map(|l| l.name.as_str())
    }

    /// The law `controller.kind` names (`None`: the default, zero torque), or the one-line
    /// message listing the registered names.
    pub(crate) fn resolve(&self, kind: Option<&Value>) -> Result<Arc<Law>, Issue> {
        let name = match kind {
            None => "none",
            Some(Value::String(s)) => s.as_str(),
            Some(other) => {
                return Err(issue(
                    "controller.kind",
                    format!(
                        "expected a law name (a string), got {}",
                        de::describe(other)
                    ),
                ))
            }
        };
        self.get(name).cloned().ok_or_else(|| {
            let names: Vec<String> = self.names().map(|n| format!("\"{n}\"")).collect();
            issue(
                "controller.kind",
                format!("expected one of {}, got \"{name}\"", names.join(", ")),
            )
        })
    }

    /// True when `key` under `[controller]` is some law's sub-table.
    pub(crate) fn is_law_table(&self, key: &str) -> bool {
        self.get(key).is_some_and(|l| l.has_table)
    }
}

fn check_name(name: &str) -> Result<(), RegistryError> {
    let bad = |why| {
        Err(RegistryError::BadName {
            name: name.to_string(),
            why,
        })
    };
    if name.is_empty() {
        return bad("it is empty");
    }
    if !name
        .chars()
        .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
    {
        return bad("use lowercase letters, digits and '_' (it is a TOML key and a --set path)");
    }
    Ok(())
}

/// The typed sub-table at key path `at`, with the schema's path-naming errors.
fn parse_table<C: DeserializeOwned>(table: &Value, at: &str) -> Result<C, Issue> {
    de::from_value::<C>(table, at)
        .map_err(|e| issue(e.path.unwrap_or_else(|| at.to_string()), e.message))
}
