//! Kinematics: forward kinematics, Jacobians, inverse kinematics, DH tables, singularities.

pub mod analytical;
pub mod dh;
pub mod fk;
pub mod ik;
pub mod jacobian;
pub(crate) mod levenberg_marquardt;
pub mod pose_ik;
pub mod singularity;

pub use fk::{all_frame_poses, ee_position, forward_kinematics, frame_pose};
pub use jacobian::{
    frame_jacobian, frame_jacobian_at, frame_jacobian_dot_times_qd, frame_jacobian_dot_times_qd_at,
};
