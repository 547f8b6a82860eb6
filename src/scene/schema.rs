//! The scene schema: what a scene file may contain (docs/design.md "Scene files").
//! Every table rejects unknown keys. Units are SI, angles radians.

use std::path::PathBuf;

use serde::Deserialize;

pub use crate::config::PerAxis;
pub use crate::control::adaptive::AdaptiveMassConfig;
pub use crate::control::design::DesignConfig;
pub use crate::control::joint_space::{GravityMode, PidConfig};
pub use crate::control::open_loop::TorqueConfig;
pub use crate::control::passivity::PassivityConfig;
pub use crate::control::slotine_li::SlotineLiConfig;
pub use crate::control::task_config::{
    NullSpaceConfig, SingularityConfig, SingularityPolicy, TaskChoice,
};
pub use crate::dynamics::ModelKind;
pub use crate::reference::{ReferenceConfig, ReferenceKind, Space};
use std::collections::BTreeMap;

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
    /// `[robot.actuators]`: torque limits, rotor inertia and the velocity reflex.
    pub actuators: ActuatorsConfig,
}

/// `[robot.actuators]`: what stands between the law's torque and the joint. Every default leaves
/// the ideal actuator (no limit, no rotor inertia, no reflex).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorsConfig {
    /// Where the applied torque saturates (default `"none"`).
    #[serde(default)]
    pub effort_limit: EffortLimit,
    /// Reflected rotor inertia per joint, kg m² (revolute) or kg (prismatic), >= 0, added to the
    /// diagonal of the joint-space inertia M on both plants (and in the internal model when
    /// `[controller.model] armature = true`).
    pub armature: Option<Vec<f64>>,
    /// What happens when a joint moves faster than its URDF velocity limit (default `"none"`).
    #[serde(default)]
    pub velocity_limit: VelocityLimit,
}

/// `robot.actuators.effort_limit`: `"none"`, `"urdf"` (each joint's `<limit effort>`) or an
/// array of limits, N m or N, one per joint (each > 0).
#[derive(Debug, Clone, Default, PartialEq)]
pub enum EffortLimit {
    /// The torque is applied as the law asks.
    #[default]
    None,
    /// The URDF's `effort`, per joint (a joint without one has no limit).
    Urdf,
    /// These limits, one per joint.
    PerJoint(Vec<f64>),
}

impl EffortLimit {
    /// True when the torque saturates somewhere (the CSV then records `tau_cmd*`).
    pub fn is_on(&self) -> bool {
        !matches!(self, EffortLimit::None)
    }
}

impl<'de> Deserialize<'de> for EffortLimit {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct LimitVisitor;
        impl<'de> serde::de::Visitor<'de> for LimitVisitor {
            type Value = EffortLimit;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("\"urdf\", \"none\" or an array of limits (N m or N, one per joint)")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<EffortLimit, E> {
                match v {
                    "none" => Ok(EffortLimit::None),
                    "urdf" => Ok(EffortLimit::Urdf),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Str(v), &self)),
                }
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<EffortLimit, A::Error> {
                let mut limits = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    limits.push(v);
                }
                Ok(EffortLimit::PerJoint(limits))
            }
        }
        deserializer.deserialize_any(LimitVisitor)
    }
}

/// `robot.actuators.velocity_limit`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VelocityLimit {
    /// No check.
    #[default]
    None,
    /// Stop the run (keeping what was recorded) when a joint exceeds its URDF velocity limit, as
    /// a real arm's safety reflex does.
    Stop,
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
    #[serde(default)]
    pub actuators: ActuatorsConfig,
}

/// `plant.kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantKind {
    /// The rapier physics engine with its contacts and world objects.
    Rapier,
    /// The dynamic model integrated by Dormand–Prince, with spring walls only.
    Analytic,
}

/// `[plant]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantConfig {
    /// `plant.kind`: `rapier` or `analytic`.
    pub kind: PlantKind,
    /// The engine's (physics) step, s (> 0, <= duration).
    pub dt: f64,
    /// The control period, s: a whole multiple k ≥ 1 of `dt` (default `dt`). The law runs every
    /// k physics steps and its torque is held in between (zero-order hold).
    pub control_period: Option<f64>,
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

impl PlantConfig {
    /// k, the physics steps per control period (1 without `control_period`).
    pub fn control_every(&self) -> usize {
        self.control_period
            .map_or(1, |period| (period / self.dt).round().max(1.0) as usize)
    }

    /// The control period, s: k · dt.
    pub fn control_dt(&self) -> f64 {
        self.control_every() as f64 * self.dt
    }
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
    /// `kind = "table"`.
    Table(TableObject),
    /// `kind = "cube"`.
    Cube(CubeObject),
    /// `kind = "wall"`.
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
    /// Centre of the top face, world frame, m.
    pub top_center: [f64; 3],
    /// Extent along x, y and height, m (each > 0).
    pub size: [f64; 3],
    /// Coulomb friction coefficient (>= 0); `None` = the engine's default.
    pub friction: Option<f64>,
    /// Contact stiffness of the analytic plant's contact with this object, N/m (> 0); `None` =
    /// [`crate::plant::contact::DEFAULT_CONTACT_STIFFNESS`]. rapier's contact is `[plant.contact]`.
    pub contact_stiffness: Option<f64>,
    /// Hunt–Crossley dissipation of that contact, s/m (>= 0); `None` =
    /// [`crate::plant::contact::DEFAULT_DISSIPATION`].
    pub dissipation: Option<f64>,
    /// Stiction velocity of the analytic plant's regularised friction, m/s (> 0); `None` =
    /// [`crate::plant::contact::DEFAULT_STICTION_VELOCITY`].
    pub stiction_velocity: Option<f64>,
}

/// `kind = "cube"`: a dynamic box placed at `center`, at rest unless given a `velocity` or an
/// `angular_velocity`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CubeObject {
    /// Centre of the cube, world frame, m.
    pub center: [f64; 3],
    /// Initial velocity of the centre, world frame, m/s (zero by default).
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Initial angular velocity, world frame, rad/s (zero by default).
    #[serde(default)]
    pub angular_velocity: [f64; 3],
    /// Edge length, m (> 0).
    pub size: f64,
    /// kg (> 0).
    pub mass: f64,
    /// Coulomb friction coefficient (>= 0); `None` = the engine's default.
    pub friction: Option<f64>,
    /// Contact stiffness of the analytic plant's contact with this object, N/m (> 0); `None` =
    /// [`crate::plant::contact::DEFAULT_CONTACT_STIFFNESS`]. rapier's contact is `[plant.contact]`.
    pub contact_stiffness: Option<f64>,
    /// Hunt–Crossley dissipation of that contact, s/m (>= 0); `None` =
    /// [`crate::plant::contact::DEFAULT_DISSIPATION`].
    pub dissipation: Option<f64>,
    /// Stiction velocity of the analytic plant's regularised friction, m/s (> 0); `None` =
    /// [`crate::plant::contact::DEFAULT_STICTION_VELOCITY`].
    pub stiction_velocity: Option<f64>,
}

/// `kind = "wall"`: a plate through `point` with outward unit `normal` (normalised on load).
/// Rigid and fixed without `stiffness`; with it, a plate on a spring along the normal.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallObject {
    /// A point of the contact surface (at rest, for a spring plate), world frame, m.
    pub point: [f64; 3],
    /// Outward normal, world frame (any non-zero length; normalised on load).
    pub normal: [f64; 3],
    /// Width and height of the plate, m (each > 0).
    pub size: [f64; 2],
    /// Spring stiffness along the normal, N/m (> 0).
    pub stiffness: Option<f64>,
    /// Spring damping, N s/m (>= 0); only with `stiffness`.
    pub damping: Option<f64>,
    /// Coulomb friction coefficient (>= 0); `None` = the engine's default.
    pub friction: Option<f64>,
    /// Contact stiffness of the analytic plant's contact with this object, N/m (> 0); `None` =
    /// [`crate::plant::contact::DEFAULT_CONTACT_STIFFNESS`]. rapier's contact is `[plant.contact]`.
    pub contact_stiffness: Option<f64>,
    /// Hunt–Crossley dissipation of that contact, s/m (>= 0); `None` =
    /// [`crate::plant::contact::DEFAULT_DISSIPATION`].
    pub dissipation: Option<f64>,
    /// Stiction velocity of the analytic plant's regularised friction, m/s (> 0); `None` =
    /// [`crate::plant::contact::DEFAULT_STICTION_VELOCITY`].
    pub stiction_velocity: Option<f64>,
}

impl WallObject {
    /// True for a spring-mounted plate, false for a rigid wall.
    pub fn is_compliant(&self) -> bool {
        self.stiffness.is_some()
    }
}

/// `[controller]`: `kind` (a law of the [`super::Registry`]), the internal `model`, the family
/// keys the laws share (written at `[controller]` level; which a law takes is its registration's
/// `family` list), and every law sub-table present (`[controller.pid]`, a user law's
/// `[controller.my_law]`), kept as parsed TOML and checked at load time by the law it belongs
/// to, whichever law runs, so that a sweep over `kind` can carry the parameters of several.
///
/// No `deny_unknown_fields` here: which `[controller]`-level keys are valid depends on `kind`, so
/// scene loading checks them itself (after the values, as a sweep's error rows expect) with a
/// message that lists the selected law's keys. Every sub-table does deny unknown keys.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ControllerConfig {
    /// The law's registered name.
    #[serde(default = "none_kind")]
    pub kind: String,
    /// `[controller.model]`: the internal model (default: closed form where one exists, unscaled).
    #[serde(default)]
    pub model: ModelConfig,
    /// K_p: per joint (joint-space laws) or per task axis (operational-space laws).
    pub kp: Option<PerAxis>,
    /// K_d, per joint or per task axis.
    pub kd: Option<PerAxis>,
    /// `pd`, `pid`, `os_pd_gravity`, `compliance`; `None` = the law's own default.
    pub gravity: Option<GravityMode>,
    /// `kp`, `kd` from a time-domain spec (the inertia-weighted laws).
    pub design: Option<DesignConfig>,
    /// Desired mass M_d (impedance, admittance), per task axis.
    pub md: Option<PerAxis>,
    /// Inner position loop's K_P (admittance, force control), per task axis, 1/s².
    pub inner_kp: Option<PerAxis>,
    /// Inner loop's K_D (admittance, force control), per task axis, 1/s.
    pub inner_kd: Option<PerAxis>,
    /// Force gain K_F (force, parallel_force_position).
    pub kf: Option<PerAxis>,
    /// Force integral gain K_I.
    pub ki_f: Option<PerAxis>,
    /// Desired force magnitude the tool exerts on the wall along its inward normal, N.
    pub fd: Option<f64>,
    /// Cut-off of the first-order low-pass on the measured force, Hz (> 0).
    pub force_filter_hz: Option<f64>,
    /// Where the force laws read the contact force: the plant's contact force as sensed
    /// (default) or the momentum observer's estimate (`[observer]`).
    pub force_source: Option<ForceSource>,
    /// Speed at which the force laws' reference re-approaches the surface after a contact
    /// loss, m/s (> 0; default `control::interaction::DEFAULT_APPROACH_SPEED`).
    pub approach_speed: Option<f64>,
    /// The normal force above which the force laws take the tool to be in contact, N (>= 0;
    /// default 0): a noisy or biased sensor needs a few of its σ above its bias.
    pub contact_threshold: Option<f64>,
    /// The operational-space task: "position" (default), "pose" or twist rows.
    pub task: Option<TaskChoice>,
    /// The tool orientation the angular rows hold, unit quaternion [w, x, y, z], world.
    pub orientation: Option<[f64; 4]>,
    /// The same as roll-pitch-yaw, rad (URDF convention).
    pub orientation_rpy: Option<[f64; 3]>,
    /// `[controller.nullspace]`: the joint posture of a redundant arm.
    pub nullspace: Option<NullSpaceConfig>,
    /// `[controller.singularity]`: threshold and policy.
    pub singularity: Option<SingularityConfig>,
    /// `[controller.passivity]`: the passivity observer at the law's port, and its controller.
    pub passivity: Option<PassivityConfig>,
    /// Every law sub-table present, by law name, as parsed (checked at load time).
    #[serde(skip)]
    pub tables: BTreeMap<String, LawTable>,
}

/// `controller.force_source`: where the force laws read the contact force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForceSource {
    /// The plant's total contact force on the robot (through `[sensors.force]` when modelled).
    #[default]
    Contact,
    /// The wrist force/torque sensor's force (`[sensors.ft]`), rotated into the world.
    Ft,
    /// The momentum observer's estimate f̂ (`[observer]`): sensorless force control.
    Observer,
}

/// `[record]`: optional recordings of a run beyond the default columns.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordConfig {
    /// The energy audit (`run::energy`): T, V, the environment's spring energy, the work of the
    /// controller and of the contacts, the friction's loss and the balance residual as
    /// `energy_*` columns, and `energy` in the summary. Off by default.
    #[serde(default)]
    pub energy: bool,
}

/// `[observer]`: the generalised-momentum observer (`control::observer`), run at the control
/// period on the sensed state, the applied torque and the internal model (`[controller.model]`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserverConfig {
    /// K_O, 1/s (> 0): the estimate follows the external torque with time constant 1/K_O.
    pub gain: f64,
}

/// A law sub-table of `[controller]`: the law it belongs to and its parsed TOML.
#[derive(Debug, Clone, PartialEq)]
pub struct LawTable {
    /// The registered law the table belongs to.
    pub law: std::sync::Arc<super::Law>,
    /// The table as parsed, checked by that law's config type.
    pub value: toml::Value,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig {
            kind: none_kind(),
            model: ModelConfig::default(),
            kp: None,
            kd: None,
            gravity: None,
            design: None,
            md: None,
            inner_kp: None,
            inner_kd: None,
            kf: None,
            ki_f: None,
            fd: None,
            force_filter_hz: None,
            force_source: None,
            approach_speed: None,
            contact_threshold: None,
            task: None,
            orientation: None,
            orientation_rpy: None,
            nullspace: None,
            singularity: None,
            passivity: None,
            tables: BTreeMap::new(),
        }
    }
}

fn none_kind() -> String {
    "none".to_string()
}

/// The `[controller]`-level keys that are not family keys.
pub(crate) const RESERVED_CONTROLLER_KEYS: &[&str] = &["kind", "model"];

impl ControllerConfig {
    /// The sub-table `[controller.<law>]` as its config type, if the scene has it (scene loading
    /// has checked it; the error names its key path all the same).
    pub fn table<C: serde::de::DeserializeOwned>(
        &self,
        law: &str,
    ) -> Result<Option<C>, crate::config::Issue> {
        let Some(table) = self.tables.get(law) else {
            return Ok(None);
        };
        let at = format!("controller.{law}");
        super::de::from_value::<C>(&table.value, &at)
            .map(Some)
            .map_err(|e| crate::config::issue(e.path.unwrap_or(at), e.message))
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
    /// Whether the model adds `robot.actuators.armature` to its M (default false: the law's
    /// model is the URDF's rigid bodies only).
    #[serde(default)]
    pub armature: bool,
}

impl Default for ModelConfig {
    fn default() -> Self {
        ModelConfig {
            kind: None,
            mass_scale: 1.0,
            length_scale: 1.0,
            armature: false,
        }
    }
}

fn one() -> f64 {
    1.0
}

/// `[sensors]`: what the controller measures instead of the true state (`run::sensors`). Without
/// the table, or for a channel without its sub-table, the law reads the true values.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorsConfig {
    /// Seed of the sensors' Gaussian noise (default 0): identical seeds give identical runs.
    #[serde(default, deserialize_with = "seed")]
    pub seed: u64,
    /// `[sensors.q]`: the joint positions, one axis per joint.
    pub q: Option<ChannelConfig>,
    /// `[sensors.qd]`: the joint velocities, measured or differentiated from the sensed q.
    pub qd: Option<ChannelConfig>,
    /// `[sensors.force]`: the contact force the laws read (world frame, x, y, z).
    pub force: Option<ChannelConfig>,
    /// `[sensors.ft]`: a six-axis force/torque sensor at a link's joint.
    pub ft: Option<FtConfig>,
}

impl SensorsConfig {
    /// True when some channel has a model (the run then records its sensed columns).
    pub fn any(&self) -> bool {
        self.q.is_some() || self.qd.is_some() || self.force.is_some() || self.ft.is_some()
    }
}

/// `[sensors.ft]`: a wrist force/torque sensor mounted at the joint of `link`, reading the wrench
/// the distal side (that link and every link beyond it) exerts on it, in the link's frame:
/// force x, y, z (N) then moment x, y, z (N m) about the frame's origin. The per-axis keys take
/// one number or six; the model is that of [`ChannelConfig`] (`source` excepted).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FtConfig {
    /// The URDF link the sensor's distal side starts at (a link with a moving joint).
    pub link: String,
    /// Zero the sensor at t = 0 (the reading then subtracts the first sample), as a real sensor
    /// is tared (default false).
    #[serde(default)]
    pub tare: bool,
    /// Standard deviation of the additive Gaussian noise, per axis (>= 0; default 0).
    pub noise_std: Option<PerAxis>,
    /// Constant offset, per axis (default 0).
    pub bias: Option<PerAxis>,
    /// Quantisation step, per axis (>= 0; 0 or omitted: no quantisation).
    pub resolution: Option<PerAxis>,
    /// Delay in control periods, a whole number from 0 to [`MAX_SENSOR_DELAY`] (default 0).
    pub delay: Option<f64>,
}

impl FtConfig {
    /// The sensor's noise, bias, resolution and delay as a channel model.
    pub fn channel(&self) -> ChannelConfig {
        ChannelConfig {
            noise_std: self.noise_std.clone(),
            bias: self.bias.clone(),
            resolution: self.resolution.clone(),
            delay: self.delay,
            source: None,
        }
    }
}

/// A seed: a TOML integer >= 0 (TOML has none above 2^63 − 1).
fn seed<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<u64, D::Error> {
    struct SeedVisitor;
    impl serde::de::Visitor<'_> for SeedVisitor {
        type Value = u64;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a whole number >= 0")
        }
        fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<u64, E> {
            u64::try_from(v).map_err(|_| E::invalid_value(serde::de::Unexpected::Signed(v), &self))
        }
        fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<u64, E> {
            Ok(v)
        }
    }
    deserializer.deserialize_any(SeedVisitor)
}

/// One sensor channel's model. Each sample is the true value `delay` control periods ago, plus
/// `bias` and Gaussian noise of standard deviation `noise_std`, rounded to a multiple of
/// `resolution`. The per-axis keys take one number for every axis or one per axis.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelConfig {
    /// Standard deviation of the additive Gaussian noise, per axis (>= 0; default 0).
    pub noise_std: Option<PerAxis>,
    /// Constant offset, per axis (default 0).
    pub bias: Option<PerAxis>,
    /// Quantisation step, per axis (>= 0; 0 or omitted: no quantisation).
    pub resolution: Option<PerAxis>,
    /// Delay in control periods, a whole number from 0 to [`MAX_SENSOR_DELAY`] (default 0).
    pub delay: Option<f64>,
    /// `qd` only: `"measured"` (default: the model above applied to the true q̇) or
    /// `"differentiated"` (the backward difference of the sensed q over one control period).
    pub source: Option<VelocitySource>,
}

/// The largest `delay` of a sensor channel, in control periods: its ring buffer is allocated
/// when the run is built, so a typo (1e12) must not ask for terabytes.
pub const MAX_SENSOR_DELAY: f64 = 1e4;

/// `sensors.qd.source`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VelocitySource {
    /// The channel's model applied to the true joint velocity.
    #[default]
    Measured,
    /// `(q_sensed[k] − q_sensed[k−1]) / T`, as an encoder-based drive estimates velocity.
    Differentiated,
}
