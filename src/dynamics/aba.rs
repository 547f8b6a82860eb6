//! Featherstone's articulated-body algorithm, local-frame form (as in Pinocchio): forward dynamics
//! q̈ = M⁻¹(τ − c − g − F_v q̇) in three passes over the tree, without forming M. Every quantity
//! lives in its own body frame, where the motion subspace S is the constant joint axis; the
//! articulated inertias are carried into the parent frame on the backward pass.
//!
//! Writes only the ABA fields of [`Data`] (`local_velocity`, `local_acceleration`,
//! `velocity_product`, `articulated_*`) and `local_transform`: neither the world poses nor M are
//! updated.

use super::crba::subspace_dot;
use super::Data;
use crate::multibody::spatial::{ArticulatedInertia, Force, Motion, SpatialInertia, Transform};
use crate::multibody::{Joint, JointKind, Model};
use nalgebra::{DVector, Vector3};

/// The local motion subspace S of `joint` (its axis in its own body frame) as a motion vector.
#[inline]
fn local_subspace(joint: &Joint) -> Motion {
    let a = joint.axis.into_inner();
    match joint.kind {
        JointKind::Revolute => Motion::new(a, Vector3::zeros()),
        JointKind::Prismatic => Motion::new(Vector3::zeros(), a),
    }
}

/// I^A S for the local subspace of `joint`, without the products by S's zero half:
/// (A a, Bᵀ a) for a revolute joint, (B a, C a) for a prismatic one.
#[inline]
fn articulated_times_subspace(inertia: &ArticulatedInertia, joint: &Joint) -> Force {
    let a = joint.axis.into_inner();
    match joint.kind {
        JointKind::Revolute => Force {
            angular: inertia.angular * a,
            linear: inertia.coupling.tr_mul(&a),
        },
        JointKind::Prismatic => Force {
            angular: inertia.coupling * a,
            linear: inertia.linear * a,
        },
    }
}

/// Forward dynamics by the articulated-body algorithm: q̈ for torque `tau` at (q, q̇), gravity
/// and viscous friction F_v q̇ included, into `qdd`; the same q̈ as
/// [`crate::dynamics::forward_dynamics`] (CRBA + Cholesky) in O(n) instead of O(n³).
/// Returns false if a joint sees no inertia (D_i = Sᵀ I^A S not positive, or not finite), where
/// M(q) is singular too. Allocates nothing: the workspace is `data`.
///
/// ```
/// use armlab::dynamics::{aba, forward_dynamics, Data};
/// use armlab::robot::{load_urdf, LoadOptions};
/// use nalgebra::DVector;
///
/// let urdf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/planar2.urdf");
/// let model = load_urdf(&urdf, &LoadOptions::default()).unwrap();
/// let mut data = Data::new(&model);
/// let (q, qd, tau) = ([0.3, -0.7], [0.5, -1.0], [1.0, 2.0]);
/// let mut qdd = DVector::zeros(2);
/// assert!(aba(&model, &mut data, &q, &qd, &tau, &mut qdd));
/// // The same accelerations as CRBA + Cholesky.
/// let mut reference = DVector::zeros(2);
/// assert!(forward_dynamics(&model, &mut data, &q, &qd, &tau, &mut reference));
/// assert!((&qdd - &reference).amax() < 1e-10 * reference.amax());
/// ```
pub fn aba(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    qdd: &mut DVector<f64>,
) -> bool {
    let n = model.dof();
    debug_assert_eq!(q.len(), n);
    debug_assert_eq!(qd.len(), n);
    debug_assert_eq!(tau.len(), n);
    debug_assert_eq!(qdd.len(), n);
    // Outward: velocities, velocity products and each body's own inertia and bias force. Body
    // inertias are read from the model on every call, as CRBA reads them (callers change them in
    // place).
    for &i in &model.topological_order {
        let joint = &model.joints[i];
        let x = Transform::of_joint(joint, q[i]);
        let vj = local_subspace(joint).scale(qd[i]);
        let v = match joint.parent {
            Some(p) => x.motion_to_child(&data.local_velocity[p]).add(&vj),
            None => vj,
        };
        let inertia = SpatialInertia::from_inertia(&model.bodies[i].inertia);
        data.local_transform[i] = x;
        data.local_velocity[i] = v;
        data.velocity_product[i] = v.cross(&vj);
        data.articulated_inertia[i] = ArticulatedInertia::from_rigid(&inertia);
        data.articulated_bias[i] = v.cross_force(&inertia.apply(&v));
    }
    // Inward: each joint takes its share of its subtree's articulated inertia and passes the rest,
    // with the bias force, to its parent.
    for &i in model.topological_order.iter().rev() {
        let joint = &model.joints[i];
        let u_vec = articulated_times_subspace(&data.articulated_inertia[i], joint);
        let d = subspace_dot(joint, &u_vec);
        // NaN fails `d > 0.0` too.
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let u = tau[i] - joint.damping * qd[i] - subspace_dot(joint, &data.articulated_bias[i]);
        data.articulated_subspace[i] = u_vec;
        data.articulated_inverse[i] = 1.0 / d;
        data.articulated_torque[i] = u;
        if let Some(p) = joint.parent {
            let ia = data.articulated_inertia[i].minus_rank_one(&u_vec, d);
            let mut pa = data.articulated_bias[i];
            pa.add_assign(&ia.apply(&data.velocity_product[i]));
            let s = u / d;
            pa.add_assign(&Force {
                angular: u_vec.angular * s,
                linear: u_vec.linear * s,
            });
            let x = &data.local_transform[i];
            let ia_parent = x.articulated_to_parent(&ia);
            let pa_parent = x.force_to_parent(&pa);
            data.articulated_inertia[p].add_assign(&ia_parent);
            data.articulated_bias[p].add_assign(&pa_parent);
        }
    }
    // Outward: accelerations; the base accelerates upwards at −g instead of applying gravity to
    // every body, as in RNEA.
    let base_acc = Motion::new(Vector3::zeros(), -model.gravity);
    for &i in &model.topological_order {
        let joint = &model.joints[i];
        let ap = match joint.parent {
            Some(p) => data.local_acceleration[p],
            None => base_acc,
        };
        let a = data.local_transform[i]
            .motion_to_child(&ap)
            .add(&data.velocity_product[i]);
        let u_vec = &data.articulated_subspace[i];
        let qddi = (data.articulated_torque[i] - a.dot(u_vec)) * data.articulated_inverse[i];
        qdd[i] = qddi;
        data.local_acceleration[i] = a.add(&local_subspace(joint).scale(qddi));
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::crba::tests::random_tree;
    use crate::dynamics::forward_dynamics;
    use crate::testing::Rng;

    /// Branching trees with prismatic joints, rotated placements and a massless body (not a
    /// leaf-only check: the shipped robots are all chains).
    #[test]
    fn aba_matches_crba_cholesky_on_random_trees() {
        let mut rng = Rng::new(11);
        let (mut worst, mut compared) = (0.0f64, 0);
        for _ in 0..50 {
            let mut model = random_tree(&mut rng, 7);
            for j in &mut model.joints {
                j.damping = rng.uniform(0.0, 2.0);
            }
            let n = model.dof();
            let mut data = Data::new(&model);
            let (mut qdd, mut reference) = (DVector::zeros(n), DVector::zeros(n));
            for _ in 0..20 {
                let q: Vec<f64> = (0..n).map(|_| rng.uniform(-3.0, 3.0)).collect();
                let qd: Vec<f64> = (0..n).map(|_| rng.uniform(-2.0, 2.0)).collect();
                let tau: Vec<f64> = (0..n).map(|_| rng.uniform(-20.0, 20.0)).collect();
                // A massless leaf makes M singular: both must refuse it, or both agree.
                let ok = forward_dynamics(&model, &mut data, &q, &qd, &tau, &mut reference);
                assert_eq!(aba(&model, &mut data, &q, &qd, &tau, &mut qdd), ok);
                if ok {
                    worst = worst.max((&qdd - &reference).amax() / reference.amax());
                    compared += 1;
                }
            }
        }
        assert!(compared > 500, "only {compared} regular states");
        assert!(worst <= 1e-10, "q̈ differs by {worst:e} relative");
    }
}
