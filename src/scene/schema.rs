//! The scene schema: what a scene file may contain (DESIGN.md "Scene files", issues 3, 4, 5).
//! Every table rejects unknown keys. Units are SI, angles radians.

use std::fmt;
use std::path::PathBuf;

use serde::de::{self, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer};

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

/// Which dynamic model: `plant.model`, `controller.model.kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelChoice {
    /// The hand-derived Lagrangian model of one of armlab's robots.
    ClosedForm,
    /// Generic algorithms on the URDF; `"urdf"` is accepted as an alias.
    #[serde(alias = "urdf")]
    Generic,
}

impl From<ModelChoice> for crate::dynamics::ModelKind {
    fn from(choice: ModelChoice) -> Self {
        match choice {
            ModelChoice::ClosedForm => crate::dynamics::ModelKind::ClosedForm,
            ModelChoice::Generic => crate::dynamics::ModelKind::Generic,
        }
    }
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
    pub model: Option<ModelChoice>,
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

/// A number for every joint/axis, or one number for all of them (`kp = 50` means 50 on every
/// joint; `kp = [50, 80]` gives each its own). The length is checked once the robot is known
/// ([`crate::scene::Scene::validate_against_dof`]).
#[derive(Debug, Clone, PartialEq)]
pub enum PerAxis {
    Scalar(f64),
    List(Vec<f64>),
}

impl PerAxis {
    /// The values for `n` axes: a scalar repeated, or the list if it has exactly `n` entries.
    pub fn resolve(&self, n: usize) -> Option<Vec<f64>> {
        match self {
            PerAxis::Scalar(x) => Some(vec![*x; n]),
            PerAxis::List(v) if v.len() == n => Some(v.clone()),
            PerAxis::List(_) => None,
        }
    }

    /// The numbers as written (a scalar is one value).
    pub fn values(&self) -> &[f64] {
        match self {
            PerAxis::Scalar(x) => std::slice::from_ref(x),
            PerAxis::List(v) => v,
        }
    }

    /// The list length; `None` for a scalar (which fits any length).
    pub fn list_len(&self) -> Option<usize> {
        match self {
            PerAxis::Scalar(_) => None,
            PerAxis::List(v) => Some(v.len()),
        }
    }
}

impl<'de> Deserialize<'de> for PerAxis {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct PerAxisVisitor;

        impl<'de> Visitor<'de> for PerAxisVisitor {
            type Value = PerAxis;

            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of numbers")
            }

            fn visit_f64<E: de::Error>(self, x: f64) -> Result<PerAxis, E> {
                Ok(PerAxis::Scalar(x))
            }

            fn visit_i64<E: de::Error>(self, x: i64) -> Result<PerAxis, E> {
                Ok(PerAxis::Scalar(x as f64))
            }

            fn visit_u64<E: de::Error>(self, x: u64) -> Result<PerAxis, E> {
                Ok(PerAxis::Scalar(x as f64))
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<PerAxis, A::Error> {
                let mut values = Vec::with_capacity(seq.size_hint().unwrap_or(0));
                while let Some(x) = seq.next_element::<f64>()? {
                    values.push(x);
                }
                Ok(PerAxis::List(values))
            }
        }

        deserializer.deserialize_any(PerAxisVisitor)
    }
}

/// `controller.kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// Zero torque (also what an omitted `[controller]` means).
    #[default]
    None,
    /// Constant `tau` or a piecewise-constant `schedule`.
    Torque,
    Pd,
    Pid,
    InertiaPd,
    ComputedTorque,
    AdaptiveMass,
    SlotineLi,
    OsPdGravity,
    OsInverseDynamics,
    Compliance,
    Impedance,
    Admittance,
    Force,
    ParallelForcePosition,
}

impl ControllerKind {
    /// The name as written in scene files.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::None => "none",
            ControllerKind::Torque => "torque",
            ControllerKind::Pd => "pd",
            ControllerKind::Pid => "pid",
            ControllerKind::InertiaPd => "inertia_pd",
            ControllerKind::ComputedTorque => "computed_torque",
            ControllerKind::AdaptiveMass => "adaptive_mass",
            ControllerKind::SlotineLi => "slotine_li",
            ControllerKind::OsPdGravity => "os_pd_gravity",
            ControllerKind::OsInverseDynamics => "os_inverse_dynamics",
            ControllerKind::Compliance => "compliance",
            ControllerKind::Impedance => "impedance",
            ControllerKind::Admittance => "admittance",
            ControllerKind::Force => "force",
            ControllerKind::ParallelForcePosition => "parallel_force_position",
        }
    }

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

impl fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// `controller.gravity` of the `pd` family: no gravity term, g̃(q), or g̃(q_ref).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GravityMode {
    None,
    Model,
    Desired,
}

/// `[controller.model]`: the controller's internal model.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// `None` = closed form where one exists, else generic.
    pub kind: Option<ModelChoice>,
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

/// `[controller.design]`: gains from a time-domain spec (issue 4).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignConfig {
    /// 2 % settling time, s (> 0).
    pub settling_time: f64,
    /// Fractional overshoot, 0 < overshoot < 1 (0.10 = 10 %).
    pub overshoot: f64,
}

/// `[controller]`. Which keys a law uses is the law's business; the scene checks types, signs and
/// (in [`crate::scene::Scene::validate_against_dof`]) lengths.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    pub kind: ControllerKind,
    /// `torque`: constant joint torques.
    pub tau: Option<Vec<f64>>,
    /// `torque`: rows `[t, τ0, τ1, ..]`, t strictly increasing; row i holds from its t on.
    pub schedule: Option<Vec<Vec<f64>>>,
    pub kp: Option<PerAxis>,
    pub kd: Option<PerAxis>,
    pub ki: Option<PerAxis>,
    /// `None` = the law's own default.
    pub gravity: Option<GravityMode>,
    /// Adaptive gains Γ (`adaptive_mass`).
    pub gamma: Option<PerAxis>,
    /// Λ (`slotine_li`), per joint.
    pub lambda: Option<PerAxis>,
    /// K_θ⁻¹ (`slotine_li`), per parameter.
    pub k_theta_inv: Option<PerAxis>,
    /// Initial parameter estimates θ̂(0) (`slotine_li`).
    pub theta0: Option<Vec<f64>>,
    /// Desired mass M_d (impedance, admittance), per Cartesian axis.
    pub md: Option<PerAxis>,
    /// Force gain K_F.
    pub kf: Option<PerAxis>,
    /// Force integral gain K_I.
    pub ki_f: Option<PerAxis>,
    /// Desired force magnitude the tool exerts on the wall along its inward normal, N.
    pub fd: Option<f64>,
    pub inner_kp: Option<PerAxis>,
    pub inner_kd: Option<PerAxis>,
    /// Cut-off of the first-order low-pass on the measured force, Hz (> 0).
    pub force_filter_hz: Option<f64>,
    /// Limit on the integral term (`pid`), >= 0; `None` = no limit.
    pub anti_windup: Option<PerAxis>,
    #[serde(default)]
    pub model: ModelConfig,
    pub design: Option<DesignConfig>,
}

/// `reference.kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceKind {
    #[default]
    Hold,
    Cubic,
    Quintic,
    DoubleS,
    Sine,
    CartesianLine,
}

impl ReferenceKind {
    pub fn name(self) -> &'static str {
        match self {
            ReferenceKind::Hold => "hold",
            ReferenceKind::Cubic => "cubic",
            ReferenceKind::Quintic => "quintic",
            ReferenceKind::DoubleS => "double_s",
            ReferenceKind::Sine => "sine",
            ReferenceKind::CartesianLine => "cartesian_line",
        }
    }
}

impl fmt::Display for ReferenceKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// `reference.space`: joint positions, or the ee position in the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Space {
    #[default]
    Joint,
    Cartesian,
}

/// `[reference]`; omitted = hold q0 in joint space. `space` defaults to `cartesian` for
/// `cartesian_line` and to `joint` otherwise.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceConfig {
    pub kind: ReferenceKind,
    #[serde(default)]
    pub space: Space,
    /// `hold` (default: the start) and `double_s` (required): the point to reach.
    pub target: Option<Vec<f64>>,
    /// `cubic`, `quintic`: the points, the first included, reached at `times`.
    pub waypoints: Option<Vec<Vec<f64>>>,
    /// `cubic`, `quintic`: strictly increasing, >= 0, one per waypoint.
    pub times: Option<Vec<f64>>,
    /// `sine`: center + amplitude ∘ sin(omega t).
    pub amplitude: Option<PerAxis>,
    /// `sine`: rad/s.
    pub omega: Option<PerAxis>,
    /// `sine`: default the start.
    pub center: Option<Vec<f64>>,
    /// `cartesian_line`: m/s, world axes.
    pub velocity: Option<Vec<f64>>,
    /// `cartesian_line`: how long the line runs before holding, s (> 0).
    pub duration: Option<f64>,
    /// `double_s` limits (> 0), per axis.
    pub v_max: Option<PerAxis>,
    pub a_max: Option<PerAxis>,
    pub j_max: Option<PerAxis>,
}
