//! The analytic plant's linearisation: q̈ = M̄(q)⁻¹ (τ + τ_e(q, q̇) + τ_f(q̇) − b(q, q̇)), with
//! M̄ = M + diag(armature), b the rigid-body bias (Coriolis, gravity, viscous F_v q̇), τ_e the
//! spring plates' generalised force J_vᵀ f and τ_f the regularised Coulomb friction — the
//! right-hand side the analytic plant integrates.
//!
//! - ∂b/∂q, ∂b/∂q̇ (with the ∂(M q̈)/∂q term at the plant's q̈): the analytic RNEA derivatives of
//!   `dynamics::derivatives` on the URDF's generic model (the closed forms are the same
//!   equations); M̄ from the plant's own model, armature included.
//! - ∂τ_e/∂q, ∂τ_e/∂q̇: central differences of J_vᵀ f over q and q̇ (step [`CONTACT_STEP`]): they
//!   hold the stiffness and damping terms Jᵀ n K nᵀ J and Jᵀ n D nᵀ J and the geometric term
//!   (∂Jᵀ/∂q) f, which an equilibrium in contact carries.
//! - ∂τ_f/∂q̇ = −F_c / v_s below the stiction velocity, 0 above it (analytic).
//! - The actuators: a torque beyond the effort limit is applied at the limit, as the run's
//!   actuator stage does ([`PlantModel::applied`]); its derivative is zero.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector, Isometry3, Vector3};

use crate::dynamics::derivatives::{rnea_derivatives, DerivativeWorkspace};
use crate::dynamics::{Data, Dynamics};
use crate::kinematics::{forward_kinematics, frame_jacobian_at, frame_pose};
use crate::multibody::Model;
use crate::plant::analytic::{coulomb_friction, STICTION_VELOCITY};
use crate::plant::SpringWall;

/// The central-difference step of the contact force's Jacobian, relative to max(1, |x|): the
/// truncation error h²/6 · |∂³τ_e| is then below 2e-13 of the kinematics' third derivatives,
/// the rounding error about ε |τ_e| / h ≈ 2e-10 |τ_e|.
pub const CONTACT_STEP: f64 = 1e-6;

/// The plant's model and workspaces, for evaluating and differentiating its right-hand side.
pub(super) struct PlantModel {
    pub model: Arc<Model>,
    base: Isometry3<f64>,
    dynamics: Box<dyn Dynamics>,
    walls: Vec<SpringWall>,
    data: Data,
    jac: DMatrix<f64>,
    ws: DerivativeWorkspace,
    coulomb: Vec<f64>,
    /// The drives' effort limits (`robot.actuators.effort_limit`), where the run saturates.
    pub effort_limits: Option<Vec<f64>>,
}

/// The plant's Jacobians at one state and torque: ẋ = A x + B τ for x = (q, q̇), and the
/// contact force's f = F_q q + F_q̇ q̇ (world, 3 × n each).
pub(super) struct PlantJacobians {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub force_q: DMatrix<f64>,
    pub force_qd: DMatrix<f64>,
}

impl PlantModel {
    pub fn new(
        model: Arc<Model>,
        base: Isometry3<f64>,
        dynamics: Box<dyn Dynamics>,
        walls: Vec<SpringWall>,
    ) -> Self {
        let n = model.dof();
        Self {
            data: Data::new(&model),
            jac: DMatrix::zeros(6, n),
            ws: DerivativeWorkspace::new(&model),
            coulomb: model.joints.iter().map(|j| j.friction).collect(),
            effort_limits: None,
            model,
            base,
            dynamics,
            walls,
        }
    }

    pub fn dof(&self) -> usize {
        self.model.dof()
    }

    /// The plates' total force on the robot (world) at (q, q̇).
    pub fn contact_force(&mut self, q: &[f64], qd: &[f64]) -> Vector3<f64> {
        if self.walls.is_empty() {
            return Vector3::zeros();
        }
        self.kinematics(q);
        let (x, xd) = self.tool(qd);
        self.walls.iter().map(|w| w.force(&x, &xd)).sum()
    }

    /// FK and the tool's Jacobian at q into the workspace.
    fn kinematics(&mut self, q: &[f64]) {
        forward_kinematics(&self.model, &mut self.data, q);
        frame_jacobian_at(&self.model, &self.data, self.model.ee_frame, &mut self.jac);
    }

    /// The tool's world position and velocity from the workspace's kinematics.
    fn tool(&self, qd: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        let local = frame_pose(&self.model, &self.data, self.model.ee_frame)
            .translation
            .vector;
        let x = (self.base * nalgebra::Point3::from(local)).coords;
        let mut xd_base = Vector3::zeros();
        for (i, v) in qd.iter().enumerate() {
            for r in 0..3 {
                xd_base[r] += self.jac[(r, i)] * v;
            }
        }
        (x, self.base.rotation * xd_base)
    }

    /// τ_e = J_vᵀ f (f rotated into the base axes the Jacobian uses), into `out`.
    fn contact_torque(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        if self.walls.is_empty() {
            return;
        }
        self.kinematics(q);
        let (x, xd) = self.tool(qd);
        let f: Vector3<f64> = self.walls.iter().map(|w| w.force(&x, &xd)).sum();
        let f_base = self.base.rotation.inverse() * f;
        for (i, o) in out.iter_mut().enumerate() {
            *o = (0..3).map(|r| self.jac[(r, i)] * f_base[r]).sum();
        }
    }

    /// τ + τ_e + τ_f, the torque the dynamics sees.
    fn total_torque(&mut self, q: &[f64], qd: &[f64], tau: &[f64]) -> Vec<f64> {
        let mut total = vec![0.0; tau.len()];
        self.contact_torque(q, qd, &mut total);
        for (i, t) in total.iter_mut().enumerate() {
            *t += tau[i];
            if self.coulomb[i] > 0.0 {
                *t += coulomb_friction(self.coulomb[i], qd[i]);
            }
        }
        total
    }

    /// The torque the actuators apply for the law's `tau` (saturated at the effort limits, as
    /// the run's actuator stage does), and which joints it clipped: their torque does not move
    /// with the state, so the loop's derivative of it is zero.
    pub fn applied(&self, tau: &[f64]) -> (Vec<f64>, Vec<bool>) {
        let mut applied = tau.to_vec();
        let mut clipped = vec![false; tau.len()];
        if let Some(limits) = &self.effort_limits {
            for ((t, limit), c) in applied.iter_mut().zip(limits).zip(&mut clipped) {
                if t.abs() > *limit {
                    *t = t.clamp(-limit, *limit);
                    *c = true;
                }
            }
        }
        (applied, clipped)
    }

    /// q̈ at (q, q̇) under the held torque τ; `None` when M̄ is not positive definite.
    pub fn acceleration(&mut self, q: &[f64], qd: &[f64], tau: &[f64]) -> Option<DVector<f64>> {
        let total = self.total_torque(q, qd, tau);
        let mut qdd = DVector::zeros(tau.len());
        self.dynamics
            .forward_dynamics(q, qd, &total, &mut qdd)
            .then_some(qdd)
    }

    /// The Jacobians at (q, q̇, τ); `None` when M̄ is not positive definite.
    pub fn jacobians(&mut self, q: &[f64], qd: &[f64], tau: &[f64]) -> Option<PlantJacobians> {
        let n = self.dof();
        let qdd = self.acceleration(q, qd, tau)?;
        let mut m = DMatrix::zeros(n, n);
        self.dynamics.mass_matrix(q, &mut m);
        let m_inv = m.cholesky()?.inverse();
        rnea_derivatives(
            &self.model,
            &mut self.data,
            &mut self.ws,
            q,
            qd,
            qdd.as_slice(),
        );
        let (ext_q, ext_qd) = self.contact_torque_jacobians(q, qd);
        let (force_q, force_qd) = self.contact_force_jacobians(q, qd);
        let mut dtau_dq = ext_q - &self.ws.drnea_dq;
        let mut dtau_dqd = ext_qd - &self.ws.drnea_dqd;
        for i in 0..n {
            if self.coulomb[i] > 0.0 && qd[i].abs() < STICTION_VELOCITY {
                dtau_dqd[(i, i)] -= self.coulomb[i] / STICTION_VELOCITY;
            }
        }
        dtau_dq = &m_inv * dtau_dq;
        dtau_dqd = &m_inv * dtau_dqd;
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        let mut b = DMatrix::zeros(2 * n, n);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            for j in 0..n {
                a[(n + i, j)] = dtau_dq[(i, j)];
                a[(n + i, n + j)] = dtau_dqd[(i, j)];
                b[(n + i, j)] = m_inv[(i, j)];
            }
        }
        Some(PlantJacobians {
            a,
            b,
            force_q,
            force_qd,
        })
    }

    /// ∂τ_e/∂q and ∂τ_e/∂q̇ by central differences.
    fn contact_torque_jacobians(&mut self, q: &[f64], qd: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.dof();
        let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
        let mut columns = |this: &mut Self, wrt_q: bool| {
            let mut d = DMatrix::zeros(n, n);
            for j in 0..n {
                let (h, (qp, qdp), (qm, qdm)) = central_pair(q, qd, j, wrt_q);
                this.contact_torque(&qp, &qdp, &mut plus);
                this.contact_torque(&qm, &qdm, &mut minus);
                for i in 0..n {
                    d[(i, j)] = (plus[i] - minus[i]) / (2.0 * h);
                }
            }
            d
        };
        let dq = columns(self, true);
        let dqd = columns(self, false);
        (dq, dqd)
    }

    /// ∂f/∂q and ∂f/∂q̇ of the contact force (world, 3 × n) by central differences.
    fn contact_force_jacobians(&mut self, q: &[f64], qd: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.dof();
        let mut dq = DMatrix::zeros(3, n);
        let mut dqd = DMatrix::zeros(3, n);
        for j in 0..n {
            for wrt_q in [true, false] {
                let (h, (qp, qdp), (qm, qdm)) = central_pair(q, qd, j, wrt_q);
                let d = (self.contact_force(&qp, &qdp) - self.contact_force(&qm, &qdm)) / (2.0 * h);
                let out = if wrt_q { &mut dq } else { &mut dqd };
                for r in 0..3 {
                    out[(r, j)] = d[r];
                }
            }
        }
        (dq, dqd)
    }
}

/// The two states of a central difference along q_j (`wrt_q`) or q̇_j, with the step
/// [`CONTACT_STEP`] scaled by the coordinate's size: (h, (q⁺, q̇⁺), (q⁻, q̇⁻)).
#[allow(clippy::type_complexity)]
fn central_pair(
    q: &[f64],
    qd: &[f64],
    j: usize,
    wrt_q: bool,
) -> (f64, (Vec<f64>, Vec<f64>), (Vec<f64>, Vec<f64>)) {
    let (mut qp, mut qdp) = (q.to_vec(), qd.to_vec());
    let (mut qm, mut qdm) = (q.to_vec(), qd.to_vec());
    let x = if wrt_q { q[j] } else { qd[j] };
    let h = CONTACT_STEP * x.abs().max(1.0);
    let (plus, minus) = if wrt_q {
        (&mut qp, &mut qm)
    } else {
        (&mut qdp, &mut qdm)
    };
    plus[j] += h;
    minus[j] -= h;
    (h, (qp, qdp), (qm, qdm))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::GenericDynamics;
    use crate::testing::robot;
    use nalgebra::Unit;

    /// scara3's quill 5 mm into a plate of normal +z under its tool, K = 1000 N/m, D = 5 N s/m.
    fn quill_on_plate() -> (PlantModel, Vec<f64>, DMatrix<f64>) {
        let arm = robot("scara3");
        let q = vec![0.3, 1.1, 0.5];
        let mut data = Data::new(&arm);
        forward_kinematics(&arm, &mut data, &q);
        let x = frame_pose(&arm, &data, arm.ee_frame).translation.vector;
        let mut jac = DMatrix::zeros(6, 3);
        frame_jacobian_at(&arm, &data, arm.ee_frame, &mut jac);
        let wall = SpringWall {
            object: 0,
            point: x + Vector3::new(0.0, 0.0, 0.005),
            normal: Unit::new_normalize(Vector3::z()),
            stiffness: 1000.0,
            damping: 5.0,
        };
        let plant = PlantModel::new(
            arm.clone(),
            Isometry3::identity(),
            Box::new(GenericDynamics::new(arm.clone())),
            vec![wall],
        );
        (plant, q, jac)
    }

    #[test]
    fn the_plate_adds_its_stiffness_and_damping_through_the_jacobian() {
        // Along the SCARA's z, J_z = (0, 0, −1) does not depend on q, so the geometric term
        // (∂Jᵀ/∂q) f is zero and ∂τ_e/∂q = −K J_zᵀ J_z, ∂τ_e/∂q̇ = −D J_zᵀ J_z exactly.
        let (mut plant, q, jac) = quill_on_plate();
        let (dq, dqd) = plant.contact_torque_jacobians(&q, &[0.0; 3]);
        let mut worst: f64 = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                let jj = jac[(2, i)] * jac[(2, j)];
                worst = worst
                    .max((dq[(i, j)] + 1000.0 * jj).abs() / 1000.0)
                    .max((dqd[(i, j)] + 5.0 * jj).abs() / 5.0);
            }
        }
        assert!(worst < 1e-8, "{worst:e}");
        assert!((jac[(2, 2)] + 1.0).abs() < 1e-15);
    }

    #[test]
    fn the_plant_jacobian_moves_the_quill_by_its_mass_against_the_plate() {
        // q̈_3 = (τ_3 + τ_e,3 − b_3) / m_quill: ∂q̈_3/∂q_3 = −K / m, ∂q̈_3/∂τ_3 = 1 / m, m = 0.1 kg.
        let (mut plant, q, _) = quill_on_plate();
        let j = plant.jacobians(&q, &[0.0; 3], &[0.0; 3]).unwrap();
        assert!((j.a[(5, 2)] + 1000.0 / 0.1).abs() < 1e-5, "{}", j.a[(5, 2)]);
        assert!((j.a[(5, 5)] + 5.0 / 0.1).abs() < 1e-7, "{}", j.a[(5, 5)]);
        assert!((j.b[(5, 2)] - 1.0 / 0.1).abs() < 1e-9, "{}", j.b[(5, 2)]);
        // The sensed force: f_z = K depth − D ż with depth = z_r − z = z_r − (c − q_3).
        assert!(
            (j.force_q[(2, 2)] - 1000.0).abs() < 1e-5,
            "{}",
            j.force_q[(2, 2)]
        );
        assert!((j.force_qd[(2, 2)] - 5.0).abs() < 1e-7);
    }
}
