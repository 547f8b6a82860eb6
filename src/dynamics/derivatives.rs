//! Analytic first derivatives of the dynamics: ∂τ/∂q and ∂τ/∂q̇ of inverse dynamics
//! τ = RNEA(q, q̇, q̈) + F_v q̇, and ∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ of forward dynamics.
//!
//! The recursion is Carpentier and Mansard's (2018) in armlab's world-frame RNEA
//! ([`crate::dynamics::rnea()`]): moving q_j by δ turns the subtree of body j rigidly with the
//! twist S_j δ, so every world-frame subspace, inertia, velocity, acceleration and force of that
//! subtree turns with it (a rotation that leaves each τᵢ = Sᵢ · Fᵢ unchanged), and what remains
//! is a change common to the whole subtree: δv = u_j = v_λ × S_j and δa = c_j + u_j × v with
//! c_j = a_λ × S_j − u_j × v_λ (λ the parent of j). Each body's force then changes by
//! I (c_j) + B u_j, with B u = I (u × v) + u ×* (I v) + v ×* (I u) the body's Coriolis-like
//! operator. Both I and B add up over a subtree, so one backward pass gives the composites Y_i and
//! B_i and every entry is a pair of 6-vector products:
//!
//! - i in the subtree of j: ∂τᵢ/∂q_j = (Y_i S_i) · c_j + (B_iᵀ S_i) · u_j and, with δq̇_j moving
//!   every subtree velocity by S_j and every acceleration by 2 u_j + S_j × v,
//!   ∂τᵢ/∂q̇_j = (Y_i S_i) · 2u_j + (B_iᵀ S_i) · S_j;
//! - i a strict ancestor of j: Sᵢ · (S_j ×* F_j + Y_j c_j + B_j u_j) and Sᵢ · (2 Y_j u_j + B_j S_j);
//! - zero elsewhere.
//!
//! B needs no 6×6 product: for a body with twist v = (ω, ν), momentum I v = (n, p) and inertia
//! blocks (A about the origin, h = m c), B = [[W A − A W − N H − H N − \[n\]×, 0], [−2 \[p\]×, 0]]
//! with W, N, H the cross-product matrices of ω, ν, h (the two right blocks vanish by the Jacobi
//! identity), so only u's angular part enters B u. The cost is O(n) 3×3 products and O(n · depth)
//! 6-vector products, with no heap allocation after [`DerivativeWorkspace::new`].
//!
//! Forward dynamics q̈ = M⁻¹(τ − c − g − F_v q̇) differentiates through the identity
//! τ = ID(q, q̇, FD(q, q̇, τ)): ∂q̈/∂q = −M⁻¹ ∂ID/∂q and ∂q̈/∂q̇ = −M⁻¹ ∂ID/∂q̇ evaluated at the
//! forward-dynamics q̈, and ∂q̈/∂τ = M⁻¹.

use super::{forward, rnea, Data};
use crate::multibody::spatial::{skew, Force, Motion, SpatialInertia};
use crate::multibody::Model;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// The recursion's per-joint buffers and the derivative matrices, sized once per model so that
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
    /// Per joint: the subtree's composite inertia Y, its B operator (angular–angular block and
    /// the linear momentum p of its −2 \[p\]× block), Y S and Bᵀ S (angular part; the linear
    /// part is zero), and the common changes u, c.
    composite: Vec<SpatialInertia>,
    b_angular: Vec<Matrix3<f64>>,
    momentum: Vec<Vector3<f64>>,
    ys: Vec<Force>,
    bs: Vec<Vector3<f64>>,
    u: Vec<Motion>,
    c: Vec<Motion>,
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
            composite: vec![SpatialInertia::zero(); n],
            b_angular: vec![Matrix3::zeros(); n],
            momentum: vec![Vector3::zeros(); n],
            ys: vec![Force::zero(); n],
            bs: vec![Vector3::zeros(); n],
            u: vec![Motion::zero(); n],
            c: vec![Motion::zero(); n],
        }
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
    derivatives_after_rnea(model, data, ws);
}

/// The derivative recursion over what RNEA at (q, q̇, q̈) left in `data`.
fn derivatives_after_rnea(model: &Model, data: &Data, ws: &mut DerivativeWorkspace) {
    let n = model.dof();
    let base_acc = Motion::new(Vector3::zeros(), -model.gravity);
    for &i in &model.topological_order {
        let (vp, ap) = match model.joints[i].parent {
            Some(p) => (data.velocity[p], data.acceleration[p]),
            None => (Motion::zero(), base_acc),
        };
        let s = data.motion_subspace[i];
        let u = vp.cross(&s);
        ws.c[i] = ap.cross(&s).add(&u.cross(&vp).scale(-1.0));
        ws.u[i] = u;
        // The body's own B blocks; the composites are summed below.
        let inertia = &data.inertia_world[i];
        let v = data.velocity[i];
        let momentum = inertia.apply(&v);
        let (w, nu, h) = (
            skew(&v.angular),
            skew(&v.linear),
            skew(&inertia.first_moment),
        );
        let a = &inertia.inertia_origin;
        ws.b_angular[i] = w * a - a * w - nu * h - h * nu - skew(&momentum.angular);
        ws.momentum[i] = momentum.linear;
        ws.composite[i] = *inertia;
    }
    for &i in model.topological_order.iter().rev() {
        let s = data.motion_subspace[i];
        ws.ys[i] = ws.composite[i].apply(&s);
        // Bᵀ S: the angular block's transpose on S's angular part, and (−2 [p]×)ᵀ = 2 [p]× on
        // its linear part.
        ws.bs[i] = ws.b_angular[i].tr_mul(&s.angular) + ws.momentum[i].cross(&s.linear) * 2.0;
        if let Some(p) = model.joints[i].parent {
            let (y, b, m) = (ws.composite[i], ws.b_angular[i], ws.momentum[i]);
            ws.composite[p] = ws.composite[p].combined(&y);
            ws.b_angular[p] += b;
            ws.momentum[p] += m;
        }
    }
    ws.drnea_dq.fill(0.0);
    ws.drnea_dqd.fill(0.0);
    for i in 0..n {
        let (ys, bs) = (ws.ys[i], ws.bs[i]);
        let s = data.motion_subspace[i];
        // The subtree's force change along q_i and q̇_i, which every strict ancestor sees.
        let y = &ws.composite[i];
        let (u, c) = (ws.u[i], ws.c[i]);
        let mut along_q = s.cross_force(&data.force[i]);
        along_q.add_assign(&y.apply(&c));
        along_q.add_assign(&b_apply(&ws.b_angular[i], &ws.momentum[i], &u));
        let mut along_qd = y.apply(&u.scale(2.0));
        along_qd.add_assign(&b_apply(&ws.b_angular[i], &ws.momentum[i], &s));
        // Row i over the joints it hangs from (itself included), column i over the ancestors.
        let mut j = Some(i);
        while let Some(a) = j {
            let (ua, ca, sa) = (ws.u[a], ws.c[a], data.motion_subspace[a]);
            ws.drnea_dq[(i, a)] = ca.dot(&ys) + ua.angular.dot(&bs);
            ws.drnea_dqd[(i, a)] = ua.scale(2.0).dot(&ys) + sa.angular.dot(&bs);
            if a != i {
                ws.drnea_dq[(a, i)] = sa.dot(&along_q);
                ws.drnea_dqd[(a, i)] = sa.dot(&along_qd);
            }
            j = model.joints[a].parent;
        }
    }
    for i in 0..n {
        ws.drnea_dqd[(i, i)] += model.joints[i].damping;
    }
}

/// B u for a composite with angular block `b` and linear momentum `p`: only u's angular part
/// enters, (b ω_u, −2 p × ω_u).
fn b_apply(b: &Matrix3<f64>, p: &Vector3<f64>, u: &Motion) -> Force {
    Force {
        angular: b * u.angular,
        linear: p.cross(&u.angular) * -2.0,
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
    // Forward dynamics left the kinematics at q in data: only RNEA's passes at the new q̈ remain.
    rnea::rnea_passes(model, data, qd, ws.qdd.as_slice(), true);
    derivatives_after_rnea(model, data, ws);
    neg_product(&ws.dfd_dtau, &ws.drnea_dq, &mut ws.dfd_dq);
    neg_product(&ws.dfd_dtau, &ws.drnea_dqd, &mut ws.dfd_dqd);
    true
}

/// out = −a b for square matrices, by plain loops: nalgebra's product of dynamic matrices goes
/// through a kernel that allocates its packing buffers.
fn neg_product(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let n = a.nrows();
    out.fill(0.0);
    // Column by column, so that the inner loop runs down contiguous columns (column-major).
    for j in 0..n {
        for k in 0..n {
            let bkj = b[(k, j)];
            let (col_a, col_out) = (a.column(k), &mut out.column_mut(j));
            for i in 0..n {
                col_out[i] -= col_a[i] * bkj;
            }
        }
    }
}
