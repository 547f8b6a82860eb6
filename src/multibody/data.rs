//! The mutable workspace of the generic algorithms (Pinocchio's `Data`): allocated once per model,
//! reused by every call so the hot paths do no heap allocation.

use super::spatial::{ArticulatedInertia, Force, Motion, SpatialInertia, Transform};
use super::Model;
use nalgebra::{DMatrix, DVector, Isometry3};

/// Workspace of the generic algorithms for one [`Model`]: per-body kinematic and dynamic
/// quantities and the algorithms' outputs, sized once by [`Data::new`].
#[derive(Debug, Clone)]
pub struct Data {
    /// World pose of every body frame.
    pub body_pose: Vec<Isometry3<f64>>,
    /// Joint motion subspace S_i of every body, world frame.
    pub motion_subspace: Vec<Motion>,
    /// Body inertias in the world frame.
    pub inertia_world: Vec<SpatialInertia>,
    /// Spatial velocity (twist) of every body, world frame (RNEA, Coriolis matrix).
    pub velocity: Vec<Motion>,
    /// Spatial acceleration of every body, world frame, including the base's −g when gravity is on
    /// (RNEA).
    pub acceleration: Vec<Motion>,
    /// After RNEA, the spatial force joint `i` transmits to body `i`'s subtree, world frame
    /// (the body's own net force plus its children's).
    pub force: Vec<Force>,
    /// Ṡ_i = v_i × S_i.
    pub motion_subspace_dot: Vec<Motion>,
    /// Composite (subtree) inertias of the last CRBA: each in its own body frame about the body
    /// origin after [`crate::dynamics::crba()`].
    pub composite: Vec<SpatialInertia>,
    /// Pose of every body frame in its parent body frame (CRBA, ABA).
    pub local_transform: Vec<Transform>,
    /// Output of RNEA.
    pub tau: DVector<f64>,
    /// Output of CRBA (full symmetric matrix).
    pub mass_matrix: DMatrix<f64>,
    /// Output of the Coriolis-matrix algorithm.
    pub coriolis: DMatrix<f64>,
    /// Cholesky factor of M (forward dynamics), kept apart so `mass_matrix` stays M.
    pub factor: DMatrix<f64>,
    /// Scratch for forward dynamics.
    pub scratch: DVector<f64>,
    /// Spatial velocity of every body in its own frame (ABA).
    pub local_velocity: Vec<Motion>,
    /// Spatial acceleration of every body in its own frame, with the base's −g (ABA).
    pub local_acceleration: Vec<Motion>,
    /// Velocity-product acceleration c_i = v_i × S_i q̇_i, body frame (ABA).
    pub velocity_product: Vec<Motion>,
    /// Articulated-body inertia I^A_i of every body's subtree, body frame (ABA).
    pub articulated_inertia: Vec<ArticulatedInertia>,
    /// Articulated bias force p^A_i, body frame (ABA).
    pub articulated_bias: Vec<Force>,
    /// U_i = I^A_i S_i, body frame (ABA).
    pub articulated_subspace: Vec<Force>,
    /// 1 / D_i with D_i = S_iᵀ I^A_i S_i, the inertia the joint sees (ABA).
    pub articulated_inverse: Vec<f64>,
    /// u_i = τ_i − F_v q̇_i − S_iᵀ p^A_i, the joint force left for the joint's own body (ABA).
    pub articulated_torque: Vec<f64>,
}

impl Data {
    /// A zeroed workspace sized for `model` (one entry per body, n × n matrices).
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            body_pose: vec![Isometry3::identity(); n],
            motion_subspace: vec![Motion::zero(); n],
            inertia_world: vec![SpatialInertia::zero(); n],
            velocity: vec![Motion::zero(); n],
            acceleration: vec![Motion::zero(); n],
            force: vec![Force::zero(); n],
            motion_subspace_dot: vec![Motion::zero(); n],
            composite: vec![SpatialInertia::zero(); n],
            local_transform: vec![Transform::identity(); n],
            tau: DVector::zeros(n),
            mass_matrix: DMatrix::zeros(n, n),
            coriolis: DMatrix::zeros(n, n),
            factor: DMatrix::zeros(n, n),
            scratch: DVector::zeros(n),
            local_velocity: vec![Motion::zero(); n],
            local_acceleration: vec![Motion::zero(); n],
            velocity_product: vec![Motion::zero(); n],
            articulated_inertia: vec![ArticulatedInertia::zero(); n],
            articulated_bias: vec![Force::zero(); n],
            articulated_subspace: vec![Force::zero(); n],
            articulated_inverse: vec![0.0; n],
            articulated_torque: vec![0.0; n],
        }
    }
}
