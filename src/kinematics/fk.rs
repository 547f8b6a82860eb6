//! Forward kinematics: world poses of bodies and link frames, and the world-frame joint axes.

use crate::multibody::{spatial::Motion, Data};
use crate::multibody::{JointKind, Model};
use nalgebra::{Isometry3, Vector3};

/// Fills `data.body_pose` and `data.motion_subspace` for configuration `q`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    debug_assert_eq!(q.len(), model.dof());
    for &i in &model.topological_order {
        let j = &model.joints[i];
        // URDF origins are very often pure translations: composing with an identity rotation is
        // exact, so skip it (the same pose, bit for bit).
        let placement_rotation = j.placement.rotation.quaternion();
        let local = if placement_rotation.i == 0.0
            && placement_rotation.j == 0.0
            && placement_rotation.k == 0.0
            && placement_rotation.w == 1.0
        {
            let motion = j.motion(q[i]);
            Isometry3::from_parts(
                (j.placement.translation.vector + motion.translation.vector).into(),
                motion.rotation,
            )
        } else {
            j.placement * j.motion(q[i])
        };
        let pose = match j.parent {
            Some(p) => data.body_pose[p] * local,
            None => local,
        };
        data.body_pose[i] = pose;
        let axis = pose.rotation * j.axis.into_inner();
        data.motion_subspace[i] = match j.kind {
            // Rotation about an axis through the body origin p: v_O = p × ω.
            JointKind::Revolute => Motion::new(axis, pose.translation.vector.cross(&axis)),
            JointKind::Prismatic => Motion::new(Vector3::zeros(), axis),
        };
    }
}

/// World pose of a frame after [`forward_kinematics`].
pub fn frame_pose(model: &Model, data: &Data, frame: usize) -> Isometry3<f64> {
    let f = &model.frames[frame];
    match f.body {
        Some(b) => data.body_pose[b] * f.placement,
        None => f.placement,
    }
}

/// World pose of every link frame for configuration `q` (in `model.frames` order).
pub fn all_frame_poses(model: &Model, data: &mut Data, q: &[f64]) -> Vec<Isometry3<f64>> {
    forward_kinematics(model, data, q);
    (0..model.frames.len())
        .map(|f| frame_pose(model, data, f))
        .collect()
}

/// World position of the end effector for configuration `q`.
pub fn ee_position(model: &Model, data: &mut Data, q: &[f64]) -> Vector3<f64> {
    forward_kinematics(model, data, q);
    frame_pose(model, data, model.ee_frame).translation.vector
}
