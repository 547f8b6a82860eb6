//! What the two-link arms planar2 and scara3 share: the planar two-link IK and its singular set.

use crate::kinematics::singularity::{
    multiple_of_pi_within, nearest_multiple_of_pi, SingularCondition,
};
use crate::multibody::Model;
/// Two-link planar IK in local plane coordinates (u, w) from the shoulder, angles from u towards
/// w: (q1, q2) for elbow down (q2 ≥ 0) then elbow up. Seed 000's Cramer form: with
/// k1 = L1 + L2 c2, k2 = L2 s2, [k1 −k2; k2 k1] (c1, s1) = (u, w), so
/// θ1 = atan2(k1 w − k2 u, k1 u + k2 w).
pub fn two_link(u: f64, w: f64, l1: f64, l2: f64) -> Result<[(f64, f64); 2], String> {
    let d = u.hypot(w);
    let reach = l1 + l2;
    let inner = (l1 - l2).abs();
    let c2 = (d * d - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    // Rounding on the reach boundary can push |c2| a few ulps past 1.
    if c2 > 1.0 + 1e-12 {
        return Err(format!(
            "target is {d:.4} m from the shoulder, beyond the reach {reach:.4} m"
        ));
    }
    if c2 < -1.0 - 1e-12 {
        return Err(format!(
            "target is {d:.4} m from the shoulder, inside the inner radius |L1 - L2| = {inner:.4} m"
        ));
    }
    let c2 = c2.clamp(-1.0, 1.0);
    let s2_abs = (1.0 - c2 * c2).max(0.0).sqrt();
    let branch = |s2: f64| {
        let k1 = l1 + l2 * c2;
        let k2 = l2 * s2;
        // At the shoulder with L1 = L2 (k1 = k2 = 0) every θ1 works; atan2(0, 0) = 0 picks one.
        let q1 = (k1 * w - k2 * u).atan2(k1 * u + k2 * w);
        (q1, s2.atan2(c2))
    };
    Ok([branch(s2_abs), branch(-s2_abs)])
}

/// The two-link arm's one singular set: the links aligned (`what` names the arm in the text).
pub fn sin_q2_condition(model: &Model, what: &str) -> SingularCondition {
    SingularCondition::new(
        format!(
            "sin(q2) = 0: {what} stretched (q2 = 0, outer reach boundary) or folded (q2 = pi, inner boundary); the two links are aligned and the tip cannot move along them"
        ),
        "sin(q2) = 0",
        vec![1],
        multiple_of_pi_within(&model.joints[1]),
        |q: &[f64]| q[1].sin(),
        |q: &[f64]| {
            let mut p = q.to_vec();
            p[1] = nearest_multiple_of_pi(q[1]);
            p
        },
    )
}
