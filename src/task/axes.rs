//! Which rows of the ee twist a task has: the position axes the ee can move along, and how rows
//! in the robot's base frame land on world axes when the base is rotated.

use crate::kinematics::{forward_kinematics, frame_jacobian_at};
use crate::multibody::Data;
use crate::multibody::Model;
use nalgebra::{DMatrix, Rotation3};

/// All six rows of the twist (v, ω): the pose task.
pub const POSE_ROWS: [usize; 6] = [0, 1, 2, 3, 4, 5];

/// Position axes of the base frame (0 = x, 1 = y, 2 = z) the ee can move along: the rows of the
/// linear Jacobian that are not identically zero. Planar2 moves in x-z, so its task is (x, z) =
/// rows 0 and 2; a row counts as zero if it is below 1e-12 (far under any real lever arm) at every
/// one of a few fixed, generic configurations inside the joint limits.
pub fn position_task_rows(model: &Model) -> Vec<usize> {
    let n = model.dof();
    let mut data = Data::new(model);
    let mut j = DMatrix::zeros(6, n);
    let mut max_abs = [0.0f64; 3];
    // Irrational-looking fractions of each joint's range avoid special configurations.
    for sample in [0.137, 0.42, 0.731, 0.913] {
        let q: Vec<f64> = model
            .joints
            .iter()
            .enumerate()
            .map(|(i, jt)| {
                let f = (sample + 0.1618 * i as f64).fract();
                let (lo, hi) = if jt.lower.is_finite() && jt.upper.is_finite() {
                    (jt.lower, jt.upper)
                } else {
                    (-std::f64::consts::PI, std::f64::consts::PI)
                };
                lo + f * (hi - lo)
            })
            .collect();
        forward_kinematics(model, &mut data, &q);
        frame_jacobian_at(model, &data, model.ee_frame, &mut j);
        for (r, m) in max_abs.iter_mut().enumerate() {
            for c in 0..n {
                *m = m.max(j[(r, c)].abs());
            }
        }
    }
    (0..3).filter(|&r| max_abs[r] > 1e-12).collect()
}

/// The world rows of twist rows given in the base frame, for a base rotated by `rotation`
/// (increasing). A full group (all three linear or all three angular rows) stays full; a partial
/// group (a planar arm's plane) needs each of its base axes to land on a world axis, else None.
pub fn world_rows(base_rows: &[usize], rotation: &Rotation3<f64>) -> Option<Vec<usize>> {
    let mut rows = Vec::with_capacity(base_rows.len());
    for group in [0, 3] {
        let in_group: Vec<usize> = base_rows
            .iter()
            .copied()
            .filter(|r| (group..group + 3).contains(r))
            .collect();
        if in_group.len() == 3 {
            rows.extend(group..group + 3);
            continue;
        }
        for b in in_group {
            let w = rotation.matrix().column(b - group);
            let axis = (0..3).find(|&i| w[i].abs() > 1.0 - 1e-9)?;
            rows.push(group + axis);
        }
    }
    rows.sort_unstable();
    Some(rows)
}
