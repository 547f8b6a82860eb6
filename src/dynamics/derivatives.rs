//! Analytic first derivatives of the dynamics: ∂τ/∂q and ∂τ/∂q̇ of inverse dynamics
//! τ = RNEA(q, q̇, q̈) + F_v q̇, and ∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ of forward dynamics.
//!
//! The recursion is the exact forward-mode differentiation of armlab's own world-frame RNEA
//! ([`crate::dynamics::rnea()`]), one tangent sweep per coordinate, the structure of Carpentier and
//! Mansard (2018) without their closed-form column products: moving q_j by δ moves the subtree of
//! body j rigidly with the twist S_j δ, so every world-frame subspace and inertia of that subtree
//! changes as ∂S_i/∂q_j = S_j × S_i and ∂I_i/∂q_j = S_j ×* I_i − I_i S_j ×, while nothing outside
//! it moves. The tangents of the velocities, accelerations and forces then follow RNEA's own two
//! passes restricted to that subtree, and the ancestors of j only see the subtree's force. The
//! cost is O(n · subtree) per matrix, O(n²) on a chain, with no heap allocation after
//! [`DerivativeWorkspace::new`].
//!
//! Forward dynamics q̈ = M⁻¹(τ − c − g − F_v q̇) differentiates through the identity
//! τ = ID(q, q̇, FD(q, q̇, τ)): ∂q̈/∂q = −M⁻¹ ∂ID/∂q and ∂q̈/∂q̇ = −M⁻¹ ∂ID/∂q̇ evaluated at the
//! forward-dynamics q̈, and ∂q̈/∂τ = M⁻¹.

use super::{forward, rnea, Data};
use crate::multibody::spatial::{Force, Motion};
use crate::multibody::Model;
use nalgebra::{DMatrix, DVector};

/// Tangent buffers and the derivative matrices, sized once per model so that
/// [`rnea_derivatives`] and [`forward_dynamics_derivatives`] allocate nothing.
///
/// Every matrix is n × n with row i the derivative of output i (τᵢ or q̈ᵢ) and column j the
/// coordinate it is taken with respect to.
#[derive(Debug, Clone)]
pub struct DerivativeWorkspace {
    /// ∂τ/∂q of inverse dynamics (gravity included), after [`rnea_derivatives`] or
    /// [`forward_dynamics_derivatives`] (then at the forward-dynamics q̈).
    pub drnea_dq: DMatrix<f64>,
    /// ∂τ/∂q̇ of inverse dynamics, the viscous friction diag(F_v) included.
    pub drnea_dqd: DMatrix<f64>,
    /// ∂q̈/∂q of forward dynamics, after [`forward_dynamics_derivatives`].
    pub dfd_dq: DMatrix<f64>,
    /// ∂q̈/∂q̇ of forward dynamics (friction included).
    pub dfd_dqd: DMatrix<f64>,
    /// ∂q̈/∂τ = M(q)⁻¹.
    pub dfd_dtau: DMatrix<f64>,
    /// The forward-dynamics q̈ the derivatives were taken at.
    pub qdd: DVector<f64>,
    dv: Vec<Motion>,
    da: Vec<Motion>,
    df: Vec<Force>,
    in_subtree: Vec<bool>,
}

impl DerivativeWorkspace {
    /// Zeroed buffers for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            drnea_dq: DMatrix::zeros(n, n),
            drnea_dqd: DMatrix::zeros(n, n),
            dfd_dq: DMatrix::zeros(n, n),
            dfd_dqd: DMatrix::zeros(n, n),
            dfd_dtau: DMatrix::zeros(n, n),
            qdd: DVector::zeros(n),
            dv: vec![Motion::zero(); n],
            da: vec![Motion::zero(); n],
            df: vec![Force::zero(); n],
            in_subtree: vec![false; n],
        }
    }
}

/// The difference of two wrenches, `a − b`.
fn sub_force(a: &Force, b: &Force) -> Force {
    Force {
        angular: a.angular - b.angular,
        linear: a.linear - b.linear,
    }
}

/// Marks the subtree of body `j` (j included) in `flags`; parents come first in the order.
fn mark_subtree(model: &Model, j: usize, flags: &mut [bool]) {
    for &i in &model.topological_order {
        flags[i] = i == j || model.joints[i].parent.is_some_and(|p| flags[p]);
    }
}

/// ∂τ/∂q and ∂τ/∂q̇ of τ = RNEA(q, q̇, q̈) + F_v q̇ (gravity and viscous friction included, as
/// [`crate::dynamics::Dynamics::inverse_dynamics`] of the generic model), into
/// `ws.drnea_dq` and `ws.drnea_dqd`. Also leaves RNEA's τ (without friction) in `data.tau`.
///
/// ```
/// use armlab::dynamics::derivatives::{rnea_derivatives, DerivativeWorkspace};
/// use armlab::dynamics::Data;
/// use armlab::testing::model;
///
/// let pendulum = model("pendulum1");
/// let mut data = Data::new(&pendulum);
/// let mut ws = DerivativeWorkspace::new(&pendulum);
/// // At rest, ∂τ/∂q̇ is the viscous friction F_v = 0.1 N m s/rad of the URDF.
/// rnea_derivatives(&pendulum, &mut data, &mut ws, &[0.3], &[0.0], &[0.0]);
/// assert!((ws.drnea_dqd[(0, 0)] - 0.1).abs() < 1e-15);
/// // and ∂τ/∂q is ∂g/∂q = G cos q with G = m g l_c = 2.943 N m.
/// assert!((ws.drnea_dq[(0, 0)] - 2.943 * 0.3f64.cos()).abs() < 1e-9);
/// ```
pub fn rnea_derivatives(
    model: &Model,
    data: &mut Data,
    ws: &mut DerivativeWorkspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) {
    let n = model.dof();
    debug_assert_eq!(q.len(), n);
    debug_assert_eq!(qd.len(), n);
    debug_assert_eq!(qdd.len(), n);
    // Leaves poses, world subspaces and inertias, v_i, a_i and the subtree forces F_i in data.
    rnea::rnea(model, data, q, qd, qdd);
    for j in 0..n {
        position_column(model, data, ws, j, qd, qdd);
        velocity_column(model, data, ws, j, qd);
    }
    for i in 0..n {
        ws.drnea_dqd[(i, i)] += model.joints[i].damping;
    }
}

/// Column j of ∂τ/∂q: the tangent of RNEA along q_j.
fn position_column(
    model: &Model,
    data: &Data,
    ws: &mut DerivativeWorkspace,
    j: usize,
    qd: &[f64],
    qdd: &[f64],
) {
    mark_subtree(model, j, &mut ws.in_subtree);
    let sj = data.motion_subspace[j];
    for &i in &model.topological_order {
        if !ws.in_subtree[i] {
            continue;
        }
        let s = data.motion_subspace[i];
        let ds = sj.cross(&s);
        let (dvp, dap) = if i == j {
            (Motion::zero(), Motion::zero())
        } else {
            let p = model.joints[i].parent.expect("a body below j has a parent");
            (ws.dv[p], ws.da[p])
        };
        let v = data.velocity[i];
        let a = data.acceleration[i];
        let sq = s.scale(qd[i]);
        let dsq = ds.scale(qd[i]);
        // v = v_p + S q̇, a = a_p + S q̈ + v × S q̇.
        let dv = dvp.add(&dsq);
        let da = dap
            .add(&ds.scale(qdd[i]))
            .add(&dv.cross(&sq))
            .add(&v.cross(&dsq));
        // f = I a + v ×* I v, with δ(I x) = S_j ×* (I x) − I (S_j × x) + I δx.
        let inertia = &data.inertia_world[i];
        let h = inertia.apply(&v);
        let ia = inertia.apply(&a);
        let mut dh = sj.cross_force(&h);
        dh = sub_force(&dh, &inertia.apply(&sj.cross(&v)));
        dh.add_assign(&inertia.apply(&dv));
        let mut dia = sj.cross_force(&ia);
        dia = sub_force(&dia, &inertia.apply(&sj.cross(&a)));
        dia.add_assign(&inertia.apply(&da));
        let mut df = dia;
        df.add_assign(&dv.cross_force(&h));
        df.add_assign(&v.cross_force(&dh));
        ws.dv[i] = dv;
        ws.da[i] = da;
        ws.df[i] = df;
    }
    for &i in model.topological_order.iter().rev() {
        if !ws.in_subtree[i] {
            continue;
        }
        let s = data.motion_subspace[i];
        let ds = sj.cross(&s);
        ws.drnea_dq[(i, j)] = ds.dot(&data.force[i]) + s.dot(&ws.df[i]);
        if i != j {
            if let Some(p) = model.joints[i].parent {
                let f = ws.df[i];
                ws.df[p].add_assign(&f);
            }
        }
    }
    fill_ancestors(model, data, ws, j, true);
}

/// Column j of ∂τ/∂q̇ (without friction): the tangent of RNEA along q̇_j.
fn velocity_column(model: &Model, data: &Data, ws: &mut DerivativeWorkspace, j: usize, qd: &[f64]) {
    // The subtree flags are those position_column just set for the same j.
    for &i in &model.topological_order {
        if !ws.in_subtree[i] {
            continue;
        }
        let s = data.motion_subspace[i];
        let v = data.velocity[i];
        let (dv, da) = if i == j {
            // δv = S, δa = δv × S q̇ + v × S = v × S (S × S = 0).
            (s, v.cross(&s))
        } else {
            let p = model.joints[i].parent.expect("a body below j has a parent");
            let dv = ws.dv[p];
            (dv, ws.da[p].add(&dv.cross(&s.scale(qd[i]))))
        };
        let inertia = &data.inertia_world[i];
        let h = inertia.apply(&v);
        let mut df = inertia.apply(&da);
        df.add_assign(&dv.cross_force(&h));
        df.add_assign(&v.cross_force(&inertia.apply(&dv)));
        ws.dv[i] = dv;
        ws.da[i] = da;
        ws.df[i] = df;
    }
    for &i in model.topological_order.iter().rev() {
        if !ws.in_subtree[i] {
            continue;
        }
        ws.drnea_dqd[(i, j)] = data.motion_subspace[i].dot(&ws.df[i]);
        if i != j {
            if let Some(p) = model.joints[i].parent {
                let f = ws.df[i];
                ws.df[p].add_assign(&f);
            }
        }
    }
    fill_ancestors(model, data, ws, j, false);
}

/// The rows of column j outside the subtree of j: zero off the chain, and for a strict ancestor
/// a of j, S_a · δF_j (S_a does not move with q_j, and only the subtree's force does).
fn fill_ancestors(model: &Model, data: &Data, ws: &mut DerivativeWorkspace, j: usize, pos: bool) {
    let out = if pos {
        &mut ws.drnea_dq
    } else {
        &mut ws.drnea_dqd
    };
    for i in 0..model.dof() {
        if !ws.in_subtree[i] {
            out[(i, j)] = 0.0;
        }
    }
    let df = ws.df[j];
    let mut b = model.joints[j].parent;
    while let Some(a) = b {
        out[(a, j)] = data.motion_subspace[a].dot(&df);
        b = model.joints[a].parent;
    }
}

/// ∂q̈/∂q, ∂q̈/∂q̇ and ∂q̈/∂τ of forward dynamics q̈ = M⁻¹(τ − c − g − F_v q̇) (as
/// [`crate::dynamics::forward_dynamics`]), into `ws.dfd_dq`, `ws.dfd_dqd` and `ws.dfd_dtau`; the
/// q̈ itself goes to `ws.qdd` and the inverse-dynamics derivatives at that q̈ stay in
/// `ws.drnea_dq` / `ws.drnea_dqd`. False (and the outputs unspecified) if M(q) is not positive
/// definite.
///
/// ```
/// use armlab::dynamics::derivatives::{forward_dynamics_derivatives, DerivativeWorkspace};
/// use armlab::dynamics::Data;
/// use armlab::testing::model;
///
/// let pendulum = model("pendulum1");
/// let mut data = Data::new(&pendulum);
/// let mut ws = DerivativeWorkspace::new(&pendulum);
/// assert!(forward_dynamics_derivatives(&pendulum, &mut data, &mut ws, &[0.0], &[0.0], &[0.0]));
/// // I q̈ = τ − F q̇ − G sin q with I = 0.3 kg m², F = 0.1, G = 2.943 N m.
/// assert!((ws.dfd_dtau[(0, 0)] - 1.0 / 0.3).abs() < 1e-9);
/// assert!((ws.dfd_dqd[(0, 0)] + 0.1 / 0.3).abs() < 1e-9);
/// assert!((ws.dfd_dq[(0, 0)] + 2.943 / 0.3).abs() < 1e-9);
/// ```
pub fn forward_dynamics_derivatives(
    model: &Model,
    data: &mut Data,
    ws: &mut DerivativeWorkspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> bool {
    let n = model.dof();
    // Leaves M's Cholesky factor in data.factor.
    if !forward::forward_dynamics(model, data, q, qd, tau, &mut ws.qdd) {
        return false;
    }
    ws.dfd_dtau.fill_with_identity();
    for c in 0..n {
        let mut col = ws.dfd_dtau.column_mut(c);
        forward::cholesky_substitute(&data.factor, col.as_mut_slice());
    }
    // rnea_derivatives reads q̈ as a slice; the workspace's own vector is borrowed apart.
    let qdd = std::mem::replace(&mut ws.qdd, DVector::zeros(0));
    rnea_derivatives(model, data, ws, q, qd, qdd.as_slice());
    ws.qdd = qdd;
    neg_product(&ws.dfd_dtau, &ws.drnea_dq, &mut ws.dfd_dq);
    neg_product(&ws.dfd_dtau, &ws.drnea_dqd, &mut ws.dfd_dqd);
    true
}

/// out = −a b for square matrices, by plain loops: nalgebra's product of dynamic matrices goes
/// through a kernel that allocates its packing buffers.
fn neg_product(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let n = a.nrows();
    for j in 0..n {
        for i in 0..n {
            let mut s = 0.0;
            for k in 0..n {
                s += a[(i, k)] * b[(k, j)];
            }
            out[(i, j)] = -s;
        }
    }
}
