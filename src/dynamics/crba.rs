//! Composite-rigid-body algorithm, local-frame form (as in Pinocchio): every body inertia stays in
//! its own frame, where it is constant; composites are carried into the parent frame on the
//! backward pass, and M_ij = S_jᵀ (X_j* … X_i* I^c_i S_i) for j an ancestor of i, with the
//! constant local motion subspaces S. Rotations are matrices built once per joint per call.
//!
//! Only `data.mass_matrix`, `data.composite` and `data.local_transform` are written: the world
//! poses of [`crate::kinematics::forward_kinematics`] are not needed, so they are not updated.

use super::Data;
use crate::multibody::spatial::{Force, SpatialInertia, Transform};
use crate::multibody::{Joint, JointKind, Model};
/// I S for the local motion subspace S of `joint` (its axis in its own body frame: the joint
/// frame has the body's orientation and origin, and the joint motion leaves the axis fixed), with
/// the zero half of S left out: (I_O a, a × h) for a revolute joint, (h × a, m a) for a prismatic
/// one.
#[inline]
fn inertia_times_subspace(inertia: &SpatialInertia, joint: &Joint) -> Force {
    let a = joint.axis.into_inner();
    match joint.kind {
        JointKind::Revolute => Force {
            angular: inertia.inertia_origin * a,
            linear: a.cross(&inertia.first_moment),
        },
        JointKind::Prismatic => Force {
            angular: inertia.first_moment.cross(&a),
            linear: a * inertia.mass,
        },
    }
}

/// The power pairing S · f for the local subspace of `joint`, without the zero half.
#[inline]
pub(crate) fn subspace_dot(joint: &Joint, f: &Force) -> f64 {
    let axis = joint.axis.into_inner();
    match joint.kind {
        JointKind::Revolute => axis.dot(&f.angular),
        JointKind::Prismatic => axis.dot(&f.linear),
    }
}

/// The joint-space inertia matrix M(q), into `data.mass_matrix` (both triangles).
pub fn crba(model: &Model, data: &mut Data, q: &[f64]) {
    debug_assert_eq!(q.len(), model.dof());
    let n = model.dof();
    // Body inertias are read from the model on every call: callers (the adaptive laws, tests)
    // change them in place between calls.
    for (i, &qi) in q.iter().enumerate().take(n) {
        data.local_transform[i] = Transform::of_joint(&model.joints[i], qi);
        data.composite[i] = SpatialInertia::from_inertia(&model.bodies[i].inertia);
    }
    // Children before parents: accumulate subtree inertias, each carried into its parent frame.
    for &i in model.topological_order.iter().rev() {
        if let Some(p) = model.joints[i].parent {
            let c = data.local_transform[i].inertia_to_parent(&data.composite[i]);
            data.composite[p] = data.composite[p].combined(&c);
        }
    }
    // Entries of bodies on different branches stay zero.
    data.mass_matrix.as_mut_slice().fill(0.0);
    for i in 0..n {
        let joint = &model.joints[i];
        let mut f = inertia_times_subspace(&data.composite[i], joint);
        data.mass_matrix[(i, i)] = subspace_dot(joint, &f);
        // Walk up the ancestors of i, carrying I^c_i S_i into each one's frame.
        let mut k = i;
        while let Some(p) = model.joints[k].parent {
            f = data.local_transform[k].force_to_parent(&f);
            let v = subspace_dot(&model.joints[p], &f);
            data.mass_matrix[(i, p)] = v;
            data.mass_matrix[(p, i)] = v;
            k = p;
        }
    }
}

/// M(q) into `data.mass_matrix` from the world-frame inertias and subspaces already in `data`
/// (as [`crate::dynamics::rnea_with`] leaves them at the same q): the world-frame CRBA without its
/// forward kinematics, M_ij = S_iᵀ (I^c_i S_j) for j an ancestor of i. For callers that have just
/// run RNEA at q (the adaptive laws); `data.composite` then holds world-frame composites.
pub(crate) fn crba_after_rnea(model: &Model, data: &mut Data) {
    let n = model.dof();
    data.composite[..n].copy_from_slice(&data.inertia_world[..n]);
    for &i in model.topological_order.iter().rev() {
        if let Some(p) = model.joints[i].parent {
            let c = data.composite[i];
            data.composite[p] = data.composite[p].combined(&c);
        }
    }
    data.mass_matrix.as_mut_slice().fill(0.0);
    for i in 0..n {
        let f = data.composite[i].apply(&data.motion_subspace[i]);
        let mut j = Some(i);
        while let Some(k) = j {
            let v = data.motion_subspace[k].dot(&f);
            data.mass_matrix[(i, k)] = v;
            data.mass_matrix[(k, i)] = v;
            j = model.joints[k].parent;
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::kinematics::forward_kinematics;
    use crate::multibody::{Body, Inertia};
    use crate::testing::Rng;
    use nalgebra::{DMatrix, Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

    /// The former world-frame CRBA, kept as an independent reference.
    fn crba_world(model: &Model, data: &mut Data, q: &[f64]) -> DMatrix<f64> {
        forward_kinematics(model, data, q);
        crate::dynamics::rnea::update_world_inertias(model, data);
        crba_after_rnea(model, data);
        data.mass_matrix.clone()
    }

    fn vec3(rng: &mut Rng, lo: f64, hi: f64) -> Vector3<f64> {
        Vector3::new(
            rng.uniform(lo, hi),
            rng.uniform(lo, hi),
            rng.uniform(lo, hi),
        )
    }

    /// A random tree: random parents, placements (half of them rotated), axes, joint kinds and
    /// inertias (one massless body).
    pub(crate) fn random_tree(rng: &mut Rng, n: usize) -> Model {
        let mut joints = Vec::new();
        let mut bodies = Vec::new();
        for i in 0..n {
            let parent = if i == 0 {
                None
            } else {
                Some((rng.next_f64() * i as f64) as usize)
            };
            let rotation = if rng.next_f64() < 0.5 {
                UnitQuaternion::identity()
            } else {
                UnitQuaternion::from_scaled_axis(vec3(rng, -2.0, 2.0))
            };
            let placement =
                Isometry3::from_parts(Translation3::from(vec3(rng, -0.5, 0.5)), rotation);
            let kind = if rng.next_f64() < 0.3 {
                JointKind::Prismatic
            } else {
                JointKind::Revolute
            };
            joints.push(Joint {
                name: format!("j{i}"),
                kind,
                parent,
                placement,
                axis: Unit::new_normalize(vec3(rng, -1.0, 1.0)),
                lower: f64::NEG_INFINITY,
                upper: f64::INFINITY,
                effort: f64::INFINITY,
                velocity: f64::INFINITY,
                damping: 0.0,
                friction: 0.0,
                continuous: true,
            });
            let a = Matrix3::from_fn(|_, _| rng.uniform(-0.3, 0.3));
            let inertia = if i == 2 {
                Inertia::zero()
            } else {
                Inertia {
                    mass: rng.uniform(0.1, 3.0),
                    com: vec3(rng, -0.3, 0.3),
                    inertia_com: a * a.transpose() + Matrix3::identity() * 0.01,
                }
            };
            bodies.push(Body {
                name: format!("b{i}"),
                inertia,
            });
        }
        Model {
            name: "random_tree".into(),
            source: "random".into(),
            joints,
            bodies,
            topological_order: (0..n).collect(),
            frames: Vec::new(),
            geometries: Vec::new(),
            ee_frame: 0,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            chains: Vec::new(),
        }
        .with_chains()
    }

    #[test]
    fn local_frame_crba_matches_the_world_frame_form_on_random_trees() {
        let mut rng = Rng::new(7);
        for _ in 0..50 {
            let model = random_tree(&mut rng, 7);
            let mut data = Data::new(&model);
            for _ in 0..10 {
                let q: Vec<f64> = (0..model.dof()).map(|_| rng.uniform(-3.0, 3.0)).collect();
                let reference = crba_world(&model, &mut data, &q);
                crba(&model, &mut data, &q);
                let err = (&data.mass_matrix - &reference).amax();
                assert!(
                    err <= 1e-12 * reference.amax(),
                    "error {err}:\n{}\nvs\n{reference}",
                    data.mass_matrix
                );
                assert_eq!(data.mass_matrix, data.mass_matrix.transpose());
            }
        }
    }
}
