//! The built-in laws, each registered once: its name, the `[controller]`-level family keys it
//! takes, its config type, the reference spaces it accepts and its constructor (in
//! `joint_laws`, `interaction` or its own file). Adding a built-in law is its own file plus one
//! line here (docs/design.md, "Adding a control law").
//!
//! Scene loading with these laws ([`Scene::load`], [`Scene::from_str`], [`Scene::from_value`])
//! is defined here rather than in `scene` because the constructors live in this layer.

use std::path::Path;
use std::sync::OnceLock;

use toml::Value;

use super::{interaction as os, joint_laws as joint};
use crate::config::NoConfig;
use crate::control::adaptive::AdaptiveMassConfig;
use crate::control::joint_space::PidConfig;
use crate::control::open_loop::TorqueConfig;
use crate::control::slotine_li::SlotineLiConfig;
use crate::control::ZeroTorque;
use crate::scene::{ReferenceSpaces as Spaces, Registry, RegistryError, Scene, SceneError};

/// The task keys every operational-space law takes besides its gains.
macro_rules! task_keys {
    ($($key:literal),*) => {
        &[$($key,)* "task", "orientation", "orientation_rpy", "nullspace", "singularity"]
    };
}

fn register_builtins(r: &mut Registry) -> Result<(), RegistryError> {
    use Spaces as S;
    r.register::<NoConfig>("none", &[], S::ANY, |_, _, _| Ok(Box::new(ZeroTorque)))?;
    r.register_with_required_table::<TorqueConfig>("torque", &[], S::ANY, |_, _, c| {
        Ok(c.cloned().unwrap_or_default().build())
    })?;
    r.register::<NoConfig>(
        "pd",
        &["kp", "kd", "gravity", "passivity"],
        S::JOINT,
        joint::pd,
    )?;
    r.register::<PidConfig>(
        "pid",
        &["kp", "kd", "gravity", "passivity"],
        S::JOINT,
        joint::pid,
    )?;
    r.register::<NoConfig>(
        "inertia_pd",
        &["kp", "kd", "design"],
        S::JOINT,
        joint::inertia_pd,
    )?;
    r.register::<NoConfig>(
        "computed_torque",
        &["kp", "kd", "design"],
        S::JOINT,
        joint::computed_torque,
    )?;
    r.register::<AdaptiveMassConfig>(
        "adaptive_mass",
        &["kp", "kd", "design"],
        S::JOINT,
        joint::adaptive_mass,
    )?;
    r.register::<SlotineLiConfig>("slotine_li", &["kd"], S::JOINT, joint::slotine_li)?;
    r.register::<NoConfig>(
        "os_pd_gravity",
        task_keys!("kp", "kd", "gravity", "passivity"),
        S::CARTESIAN,
        os::os_pd_gravity,
    )?;
    r.register::<NoConfig>(
        "os_inverse_dynamics",
        task_keys!("kp", "kd"),
        S::CARTESIAN,
        os::os_inverse_dynamics,
    )?;
    r.register::<NoConfig>(
        "compliance",
        task_keys!("kp", "kd", "gravity", "passivity"),
        S::CARTESIAN,
        os::compliance,
    )?;
    r.register::<NoConfig>(
        "impedance",
        task_keys!(
            "kp",
            "kd",
            "md",
            "force_filter_hz",
            "force_source",
            "passivity"
        ),
        S::CARTESIAN,
        os::impedance,
    )?;
    r.register::<NoConfig>(
        "admittance",
        task_keys!(
            "kp",
            "kd",
            "md",
            "inner_kp",
            "inner_kd",
            "force_filter_hz",
            "force_source",
            "passivity"
        ),
        S::CARTESIAN,
        os::admittance,
    )?;
    r.register::<NoConfig>(
        "force",
        task_keys!(
            "kf",
            "ki_f",
            "fd",
            "inner_kp",
            "inner_kd",
            "force_filter_hz",
            "force_source",
            "approach_speed",
            "contact_threshold",
            "passivity"
        ),
        S::CARTESIAN,
        os::force,
    )?;
    r.register::<NoConfig>(
        "parallel_force_position",
        task_keys!(
            "kp",
            "kd",
            "kf",
            "ki_f",
            "fd",
            "force_filter_hz",
            "force_source",
            "approach_speed",
            "contact_threshold",
            "passivity"
        ),
        S::CARTESIAN,
        os::parallel_force_position,
    )?;
    Ok(())
}

impl Registry {
    /// The built-in laws (made once per process).
    pub fn builtin() -> &'static Registry {
        static BUILTIN: OnceLock<Registry> = OnceLock::new();
        BUILTIN.get_or_init(|| {
            let mut r = Registry::empty();
            // The built-in names and keys are fixed: a failure here is a bug, caught by every test.
            register_builtins(&mut r).expect("the built-in laws register");
            r
        })
    }

    /// A registry holding the built-in laws, to which a user crate adds its own.
    pub fn with_builtins() -> Registry {
        Registry::builtin().clone()
    }
}

impl Scene {
    /// [`Scene::load_with`] with the built-in laws: reads, overrides (`path=value` strings,
    /// applied in order) and validates a scene file.
    ///
    /// ```
    /// use armlab::scene::Scene;
    ///
    /// let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/planar2_hold.toml");
    /// let scene = Scene::load(&path, &["controller.kind=computed_torque".to_string()]).unwrap();
    /// assert_eq!(scene.law.name(), "computed_torque");
    /// ```
    pub fn load(path: &Path, overrides: &[String]) -> Result<Scene, SceneError> {
        Scene::load_with(path, overrides, Registry::builtin())
    }

    /// [`Scene::from_str_with`] with the built-in laws.
    #[allow(clippy::should_implement_trait)]
    pub fn from_str(text: &str, path: &Path, overrides: &[String]) -> Result<Scene, SceneError> {
        Scene::from_str_with(text, path, overrides, Registry::builtin())
    }

    /// [`Scene::from_value_with`] with the built-in laws.
    pub fn from_value(
        value: Value,
        path: &Path,
        overrides: &[String],
    ) -> Result<Scene, SceneError> {
        Scene::from_value_with(value, path, overrides, Registry::builtin())
    }
}
