//! The task layer: the kinematics of an end-effector task, written into a preallocated workspace.
//!
//! A [`Task`] is a selection of rows of the ee's 6-D twist (v, ω) in the task's axes: the world
//! when the robot's base pose is given, else the robot's base frame. Each update at (q, q̇) writes
//! into its [`TaskState`] the ee pose, x along the task rows, the m × n task Jacobian J, ẋ = J q̇,
//! J̇ q̇ and σ_min(J), without allocating. The position task ([`Task::position`]) has the rows the
//! ee can move along (x, y, z for the 3-DoF arms; x, z for planar2); the pose task
//! ([`Task::pose`]) has all six, its orientation error the rotation vector
//! ([`Task::pose_error_into`]). Tasks with fewer rows than joints are supported; the laws
//! that need a square J check [`Task::is_square`] themselves.
//!
//! Everything that needs the ee task uses this layer: the operational-space and interaction laws
//! (`control::operational_space`, `control::interaction`), the operational-space model
//! (`dynamics::opspace`) and the Cartesian reference mapping (`reference::joint_map`).
//!
//! # Singularity thresholds
//!
//! Each user passes its own threshold on σ_min(J) (m/rad or m/m for a position task); these are
//! all of them, with their reasons. Below its threshold a user refuses the state with an error.
//! A user that needs σ_min's value only below its threshold (the laws) builds its task with
//! [`Task::testing_sigma`]: a Cholesky factor of J Jᵀ − σ² I proves σ_min above the threshold
//! for a few percent of the Jacobi sweeps' cost, which then run only when it cannot.
//!
//! | constant | value | used by | why |
//! |---|---|---|---|
//! | [`SIGMA_MIN_LAWS`] | 0.05 | operational-space and interaction laws, and their start and path checks | below it ‖J⁻¹‖ > 20: each m/s² of task acceleration (J̇ q̇ included, growing with q̇²) costs more than 20 rad/s² of joint acceleration, and resolved-acceleration torques grow without bound; the transposed-Jacobian laws lose their equilibrium analysis too. For scara3 it excludes the elbow within 14° of straight or 6° of folded (reach r > 0.893 m or r < 0.109 m of 0.1 … 0.9 m) |
//! | [`SIGMA_MIN_MODEL`] | 1e-3 | operational-space model Λ, μ, p (default; `OperationalSpace::with_sigma_threshold` overrides) | at 1e-3 Λ ~ M / σ² already exceeds M by ~1e6, the most a controller can sensibly use |
//! | [`SIGMA_MIN_JOINT_MAP`] | 1e-6 | Cartesian reference mapped to joints through IK | q̇ = J⁻¹ ẋ would need unbounded joint speeds; 1e-6 m/rad is far below any real lever arm, so only true singular points on the path are refused |

mod axes;
mod frame_task;
pub mod orientation;
mod sigma;
mod solve;
#[cfg(test)]
mod tests;

pub use axes::{position_task_rows, world_rows, POSE_ROWS};
pub use frame_task::{det_jv, Singular, Task, TaskError, TaskState};
pub use sigma::SigmaMin;
pub use solve::SquareSolver;

/// σ_min below which the operational-space and interaction laws refuse to act (see the table).
pub const SIGMA_MIN_LAWS: f64 = 0.05;
/// σ_min below which the operational-space model is refused by default (see the table).
pub const SIGMA_MIN_MODEL: f64 = 1e-3;
/// σ_min below which a Cartesian reference point is not mapped to joints (see the table).
pub const SIGMA_MIN_JOINT_MAP: f64 = 1e-6;
