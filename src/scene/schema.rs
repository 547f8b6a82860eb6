//! The scene schema: what a scene file may contain (docs/design.md "Scene files", issues 3, 4, 5).
//! Every table rejects unknown keys. Units are SI, angles radians.

use std::fmt;
use std::path::PathBuf;

use serde::Deserialize;

use crate::config::struct_keys;
pub use crate::config::PerAxis;
pub use crate::control::adaptive::AdaptiveMassConfig;
pub use crate::control::design::DesignConfig;
pub use crate::control::joint_space::{GravityMode, PidConfig};
pub use crate::control::open_loop::TorqueConfig;
pub use crate::control::slotine_li::SlotineLiConfig;
pub use crate::control::task_config::{
    NullSpaceConfig, SingularityConfig, SingularityPolicy, TaskChoice,
};
pub use crate::dynamics::ModelKind;
pub use crate::reference::{ReferenceConfig, ReferenceKind, Space};

/// `[robot]`.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotConfig {
    /// The URDF file: `robot.urdf` joined to the scene file's directory (absolute paths kept).
    pub urdf: PathBuf,
    /// Initial joint positions (rad or m), one per movable joint in URDF order.
    pub q0: Vec<f64>,
    /// Initial joint velocities; zeros of `q0`'s length when omitted.
    pub qd0: Vec<f64>,
    /// Position of the robot's root link in the world, m (default origin).
    pub base: [f64; 3],
    /// Orientation of the root link in the world, roll-pitch-yaw (URDF convention), rad.
    pub base_rpy: [f64; 3],
    /// Tool link name where the URDF has no `ee` link.
    pub ee: Option<String>,
}

/// `[robot]` as written (before the URDF path is resolved and `qd0` defaulted).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RobotFile {
    pub urdf: PathBuf,
    pub q0: Vec<f64>,
    pub qd0: Option<Vec<f64>>,
    #[serde(default)]
    pub base: [f64; 3],
    #[serde(default)]
    pub base_rpy: [f64; 3],
    pub ee: Option<String>,
}

/// `plant.kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantKind {
    Rapier,
    Analytic,
}

/// `[plant]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantConfig {
    pub kind: PlantKind,
    /// Control period = engine step, s (> 0, <= duration).
    pub dt: f64,
    /// Simulated time, s (> 0).
    pub duration: f64,
    /// Relative tolerance of the analytic plant's adaptive integrator (default 1e-10).
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    /// Absolute tolerance of the analytic plant's adaptive integrator (default 1e-12).
    #[serde(default = "default_atol")]
    pub atol: f64,
    /// Model the analytic plant integrates; `None` = closed form where one exists, else generic.
    pub model: Option<ModelKind>,
    /// `[plant.contact]`: rapier's world-wide solver and contact settings (the analytic plant
    /// ignores them). Every key left out keeps armlab's default (docs/contact.md).
    #[serde(default)]
    pub contact: ContactConfig,
}

/// `[plant.contact]`, rapier 0.36's `IntegrationParameters` that a scene may set.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactConfig {
    /// Contacts between two moving bodies (the tool on a spring plate or a cube).
    pub contact_softness: Option<SoftnessConfig>,
    /// Contacts against a fixed body (the rigid wall, the table).
    pub static_contact_softness: Option<SoftnessConfig>,
    /// Geometric slop, m (>= 0).
    pub allowed_linear_error: Option<f64>,
    /// Distance below which contacts are created ahead of touching, m (>= 0).
    pub prediction_distance: Option<f64>,
    /// Substeps per step (>= 1).
    pub num_solver_iterations: Option<usize>,
    /// PGS iterations per substep (>= 1).
    pub num_internal_pgs_iterations: Option<usize>,
}

/// A contact softness: the spring-damper rapier pulls a penetration out with.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SoftnessConfig {
    /// Hz (> 0); `None` keeps the default.
    pub natural_frequency: Option<f64>,
    /// Damping ratio (>= 0); `None` keeps the default.
    pub damping_ratio: Option<f64>,
}

fn default_rtol() -> f64 {
    1e-10
}

fn default_atol() -> f64 {
    1e-12
}

/// One `[[objects]]` entry, tagged by `kind`. World frame.
#[derive(Debug, Clone, PartialEq)]
pub enum ObjectConfig {
    Table(TableObject),
    Cube(CubeObject),
    Wall(WallObject),
}

impl ObjectConfig {
    /// The `kind` string of the entry.
    pub fn kind(&self) -> &'static str {
        match self {
            ObjectConfig::Table(_) => "table",
            ObjectConfig::Cube(_) => "cube",
            ObjectConfig::Wall(_) => "wall",
        }
    }
}

/// `kind = "table"`: a fixed box whose top face is centred at `top_center`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableObject {
    pub top_center: [f64; 3],
    /// Extent along x, y and height, m (each > 0).
    pub size: [f64; 3],
    /// Coulomb friction coefficient (>= 0); `None` = the engine's default.
    pub friction: Option<f64>,
}

/// `kind = "cube"`: a dynamic box resting where placed.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CubeObject {
    pub center: [f64; 3],
    /// Edge length, m (> 0).
    pub size: f64,
    /// kg (> 0).
    pub mass: f64,
    pub friction: Option<f64>,
}

/// `kind = "wall"`: a plate through `point` with outward unit `normal` (normalised on load).
/// Rigid and fixed without `stiffness`; with it, a plate on a spring along the normal.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallObject {
    pub point: [f64; 3],
    pub normal: [f64; 3],
    /// Width and height of the plate, m (each > 0).
    pub size: [f64; 2],
    /// Spring stiffness along the normal, N/m (> 0).
    pub stiffness: Option<f64>,
    /// Spring damping, N s/m (>= 0); only with `stiffness`.
    pub damping: Option<f64>,
    pub friction: Option<f64>,
}

impl WallObject {
    /// True for a spring-mounted plate, false for a rigid wall.
    pub fn is_compliant(&self) -> bool {
        self.stiffness.is_some()
    }
}

/// The controller schema from one table: for every law its variant, its name in scene files, the
/// family keys it takes at `[controller]` level and, if it has keys of its own, its sub-table
/// field and config type (defined beside the law in `src/control`). Generates [`ControllerKind`]
/// (`name`, `ALL`, `shared_keys`, `table_keys`) and [`ControllerConfig`] (the shared keys and one
/// `Option` per sub-table, each checked by [`ControllerConfig::check_tables`]).
macro_rules! controller_schema {
    (
        shared { $( $(#[$fmeta:meta])* $field:ident : $fty:ty, )* }
        kinds { $(
            $(#[$vmeta:meta])*
            $variant:ident = $name:literal : [ $($key:literal),* ] $(, table $table:ident : $config:ty)? ;
        )* }
    ) => {
        /// `controller.kind`.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum ControllerKind {
            $( $(#[$vmeta])* $variant, )*
        }

        impl ControllerKind {
            /// Every kind, in the order of the table.
            pub const ALL: &'static [ControllerKind] = &[$(ControllerKind::$variant),*];

            /// The name as written in scene files.
            pub fn name(self) -> &'static str {
                match self { $( ControllerKind::$variant => $name, )* }
            }

            /// The family keys this law takes at `[controller]` level (besides `kind`, `model`).
            pub fn shared_keys(self) -> &'static [&'static str] {
                match self { $( ControllerKind::$variant => &[$($key),*], )* }
            }

            /// The keys of the law's own sub-table `[controller.<name>]`, if it has one.
            pub fn table_keys(self) -> Option<&'static [&'static str]> {
                match self { $( ControllerKind::$variant => controller_schema!(@keys $($config)?), )* }
            }
        }

        /// `[controller]`: `kind`, the internal `model`, the gains the laws of a family share (written at
        /// `[controller]` level), and one optional sub-table per law with keys of its own
        /// (`[controller.adaptive_mass]`, ...), each the law's config type. Every sub-table present is
        /// checked, whichever law runs, so a sweep over `kind` can carry the parameters of several laws;
        /// a `[controller]`-level key the selected law does not take is refused
        /// ([`ControllerKind::shared_keys`]).
        ///
        /// Generated with [`ControllerKind`] by `controller_schema!` from one table of laws. No
        /// `deny_unknown_fields` here: which `[controller]`-level keys are valid depends on `kind`, so
        /// scene loading checks them itself (after the values, as a sweep's error rows expect) with a
        /// message that lists the selected law's keys. Every sub-table does deny unknown keys.
        #[derive(Debug, Clone, PartialEq, Default, Deserialize)]
        pub struct ControllerConfig {
            pub kind: ControllerKind,
            #[serde(default)]
            pub model: ModelConfig,
            $( $(#[$fmeta])* pub $field: $fty, )*
            $( $( pub $table: Option<$config>, )? )*
        }

        impl ControllerConfig {
            /// Checks every law sub-table present, whichever law runs.
            pub fn check_tables(&self) -> crate::config::Check {
                $( $(
                    if let Some(table) = &self.$table {
                        table.check(concat!("controller.", stringify!($table)))?;
                    }
                )? )*
                Ok(())
            }
        }
    };
    (@keys $config:ty) => { Some(struct_keys::<$config>()) };
    (@keys) => { None };
}

controller_schema! {
    shared {
        /// K_p: per joint (joint-space laws) or per Cartesian axis (operational-space laws).
        kp: Option<PerAxis>,
        /// K_d, per joint or per Cartesian axis.
        kd: Option<PerAxis>,
        /// `pd`, `pid`, `os_pd_gravity`, `compliance`; `None` = the law's own default.
        gravity: Option<GravityMode>,
        /// `kp`, `kd` from a time-domain spec (the inertia-weighted laws).
        design: Option<DesignConfig>,
        /// Desired mass M_d (impedance, admittance), per Cartesian axis.
        md: Option<PerAxis>,
        /// Inner position loop of admittance and force control.
        inner_kp: Option<PerAxis>,
        inner_kd: Option<PerAxis>,
        /// Force gain K_F (force, parallel_force_position).
        kf: Option<PerAxis>,
        /// Force integral gain K_I.
        ki_f: Option<PerAxis>,
        /// Desired force magnitude the tool exerts on the wall along its inward normal, N.
        fd: Option<f64>,
        /// Cut-off of the first-order low-pass on the measured force, Hz (> 0).
        force_filter_hz: Option<f64>,
        /// The operational-space task: "position" (default), "pose" or twist rows.
        task: Option<TaskChoice>,
        /// The tool orientation the angular rows hold, unit quaternion [w, x, y, z], world.
        orientation: Option<[f64; 4]>,
        /// The same as roll-pitch-yaw, rad (URDF convention).
        orientation_rpy: Option<[f64; 3]>,
        /// `[controller.nullspace]`: the joint posture of a redundant arm.
        nullspace: Option<NullSpaceConfig>,
        /// `[controller.singularity]`: threshold and policy.
        singularity: Option<SingularityConfig>,
    }
    kinds {
    // kind (variant = name): the family keys it takes at [controller] level; its own sub-table.
    /// Zero torque (also what an omitted `[controller]` means).
    #[default]
    None = "none": [];
    /// Constant `tau` or a piecewise-constant `schedule`.
    Torque = "torque": [], table torque: TorqueConfig;
    Pd = "pd": ["kp", "kd", "gravity"];
    Pid = "pid": ["kp", "kd", "gravity"], table pid: PidConfig;
    InertiaPd = "inertia_pd": ["kp", "kd", "design"];
    ComputedTorque = "computed_torque": ["kp", "kd", "design"];
    AdaptiveMass = "adaptive_mass": ["kp", "kd", "design"], table adaptive_mass: AdaptiveMassConfig;
    SlotineLi = "slotine_li": ["kd"], table slotine_li: SlotineLiConfig;
    OsPdGravity = "os_pd_gravity": ["kp", "kd", "gravity", "task", "orientation", "orientation_rpy", "nullspace", "singularity"];
    OsInverseDynamics = "os_inverse_dynamics": ["kp", "kd", "task", "orientation", "orientation_rpy", "nullspace", "singularity"];
    Compliance = "compliance": ["kp", "kd", "gravity", "task", "orientation", "orientation_rpy", "nullspace", "singularity"];
    Impedance = "impedance": ["kp", "kd", "md", "force_filter_hz", "task", "orientation", "orientation_rpy", "nullspace", "singularity"];
    Admittance = "admittance": ["kp", "kd", "md", "inner_kp", "inner_kd", "force_filter_hz", "task", "orientation", "orientation_rpy", "nullspace", "singularity"];
    Force = "force": ["kf", "ki_f", "fd", "inner_kp", "inner_kd", "force_filter_hz", "task", "orientation", "orientation_rpy", "nullspace", "singularity"];
    ParallelForcePosition = "parallel_force_position": ["kp", "kd", "kf", "ki_f", "fd", "force_filter_hz", "task", "orientation", "orientation_rpy", "nullspace", "singularity"];
    }
}

impl ControllerKind {
    /// True for the laws whose `kp`, `kd`, `md`, `inner_kp`, `inner_kd` are per Cartesian axis
    /// of the ee position (issue 5); the joint-space laws have them per joint.
    pub fn is_operational_space(self) -> bool {
        matches!(
            self,
            ControllerKind::OsPdGravity
                | ControllerKind::OsInverseDynamics
                | ControllerKind::Compliance
                | ControllerKind::Impedance
                | ControllerKind::Admittance
                | ControllerKind::Force
                | ControllerKind::ParallelForcePosition
        )
    }
}

impl ControllerKind {
    /// "kp, kd, gravity, model" (and "[controller.pid] ki, anti_windup"), for messages.
    pub fn describe_keys(self) -> String {
        let mut keys: Vec<&str> = self.shared_keys().to_vec();
        if !matches!(self, ControllerKind::None | ControllerKind::Torque) {
            keys.push("model");
        }
        let mut text = keys.join(", ");
        if let Some(table) = self.table_keys() {
            if !text.is_empty() {
                text.push_str("; ");
            }
            text.push_str(&format!(
                "[controller.{}] {}",
                self.name(),
                table.join(", ")
            ));
        }
        if text.is_empty() {
            text.push_str("none");
        }
        text
    }
}

impl fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// `[controller.model]`: the controller's internal model.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// `None` = closed form where one exists, else generic.
    pub kind: Option<ModelKind>,
    /// Multiplies every link mass and inertia (> 0).
    #[serde(default = "one")]
    pub mass_scale: f64,
    /// Multiplies every length (> 0).
    #[serde(default = "one")]
    pub length_scale: f64,
}

impl Default for ModelConfig {
    fn default() -> Self {
        ModelConfig {
            kind: None,
            mass_scale: 1.0,
            length_scale: 1.0,
        }
    }
}

fn one() -> f64 {
    1.0
}
