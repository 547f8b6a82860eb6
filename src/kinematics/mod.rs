//! Kinematics: forward kinematics, Jacobians, inverse kinematics, DH tables, singularities.

pub mod fk;
pub mod jacobian;

pub use fk::{all_frame_poses, ee_position, forward_kinematics, frame_pose};
pub use jacobian::{frame_jacobian, frame_jacobian_at, frame_jacobian_dot_times_qd};
