//! [`WithArmature`]: any [`Dynamics`] with the drives' reflected rotor inertia (armature) added to
//! the diagonal of M: (M(q) + diag(a)) q̈ + C(q, q̇) q̇ + g(q) + F_v q̇ = τ.
//!
//! A motor of rotor inertia I_r behind a gear of ratio r adds r² I_r to its joint's diagonal of
//! M, and nothing else: the rotor spins about an axis fixed in the link before it, so it adds no
//! Coriolis term in this (usual) approximation. diag(a) is constant, so C stays the one of M and
//! Ṁ − 2C stays skew-symmetric. Adding the rotor to the link's inertia instead is not the same:
//! it would couple into the other joints' rows of M and scale with the link's motion, not the
//! joint's.

use super::forward::cholesky_solve_in_place;
use super::traits::{Dynamics, DynamicsError, ModelKind};
use nalgebra::{DMatrix, DVector};

/// A model with armature. Buffers for the forward dynamics are made once.
pub struct WithArmature {
    inner: Box<dyn Dynamics>,
    armature: Vec<f64>,
    m: DMatrix<f64>,
    bias: DVector<f64>,
    zeros: Vec<f64>,
}

impl WithArmature {
    /// `inner` with `armature` (one per joint, kg m² or kg, each >= 0) on M's diagonal.
    pub fn new(inner: Box<dyn Dynamics>, armature: &[f64]) -> Result<Self, DynamicsError> {
        let n = inner.dof();
        if armature.len() != n {
            return Err(DynamicsError::Unsupported(format!(
                "armature: expected {n} values (one per joint), got {}",
                armature.len()
            )));
        }
        if let Some(a) = armature.iter().find(|a| !(a.is_finite() && **a >= 0.0)) {
            return Err(DynamicsError::Unsupported(format!(
                "armature: expected finite values >= 0, got {a}"
            )));
        }
        Ok(Self {
            inner,
            armature: armature.to_vec(),
            m: DMatrix::zeros(n, n),
            bias: DVector::zeros(n),
            zeros: vec![0.0; n],
        })
    }

    /// The armature, one per joint.
    pub fn armature(&self) -> &[f64] {
        &self.armature
    }
}

impl Dynamics for WithArmature {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn kind(&self) -> ModelKind {
        self.inner.kind()
    }
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn mass_matrix(&mut self, q: &[f64], out: &mut DMatrix<f64>) {
        self.inner.mass_matrix(q, out);
        for (i, a) in self.armature.iter().enumerate() {
            out[(i, i)] += a;
        }
    }
    fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], out: &mut DMatrix<f64>) {
        self.inner.coriolis_matrix(q, qd, out);
    }
    fn coriolis_vector(&mut self, q: &[f64], qd: &[f64], out: &mut DVector<f64>) {
        self.inner.coriolis_vector(q, qd, out);
    }
    fn gravity(&mut self, q: &[f64], out: &mut DVector<f64>) {
        self.inner.gravity(q, out);
    }
    fn friction(&self) -> &[f64] {
        self.inner.friction()
    }
    fn inverse_dynamics(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut DVector<f64>) {
        self.inner.inverse_dynamics(q, qd, qdd, out);
        for (i, a) in self.armature.iter().enumerate() {
            out[i] += a * qdd[i];
        }
    }
    fn forward_dynamics(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        out: &mut DVector<f64>,
    ) -> bool {
        // c + g + F_v q̇ is the inverse dynamics at q̈ = 0 (where the armature adds nothing).
        self.inner
            .inverse_dynamics(q, qd, &self.zeros, &mut self.bias);
        self.inner.mass_matrix(q, &mut self.m);
        for (i, a) in self.armature.iter().enumerate() {
            self.m[(i, i)] += a;
        }
        for i in 0..out.len() {
            out[i] = tau[i] - self.bias[i];
        }
        cholesky_solve_in_place(&mut self.m, out)
    }
    fn scaled(
        &self,
        mass_scale: f64,
        length_scale: f64,
    ) -> Result<Box<dyn Dynamics>, DynamicsError> {
        // The rotors are the drives', not the links': a scaled robot keeps them.
        let inner = self.inner.scaled(mass_scale, length_scale)?;
        Ok(Box::new(WithArmature::new(inner, &self.armature)?))
    }
    fn boxed_clone(&self) -> Box<dyn Dynamics> {
        Box::new(Self {
            inner: self.inner.boxed_clone(),
            armature: self.armature.clone(),
            m: self.m.clone(),
            bias: self.bias.clone(),
            zeros: self.zeros.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{crba, rnea, Data, GenericDynamics};

    #[test]
    fn forward_dynamics_solves_m_plus_armature() {
        // Against CRBA + diag(a) and RNEA at q̈ = 0, solved by nalgebra's LU: round-off only.
        let model = crate::testing::robot("ur5");
        let n = model.dof();
        let armature: Vec<f64> = (0..n).map(|i| 0.05 + 0.1 * i as f64).collect();
        let mut dynamics =
            WithArmature::new(Box::new(GenericDynamics::new(model.clone())), &armature).unwrap();
        let q: Vec<f64> = (0..n).map(|i| 0.3 - 0.2 * i as f64).collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.5 * (i as f64 - 2.0)).collect();
        let tau: Vec<f64> = (0..n).map(|i| 3.0 - i as f64).collect();
        let mut qdd = DVector::zeros(n);
        assert!(dynamics.forward_dynamics(&q, &qd, &tau, &mut qdd));

        let mut data = Data::new(&model);
        crba(&model, &mut data, &q);
        let mut m = data.mass_matrix.clone();
        for i in 0..n {
            m[(i, i)] += armature[i];
        }
        rnea(&model, &mut data, &q, &qd, &vec![0.0; n]);
        let rhs = DVector::from_fn(n, |i, _| {
            tau[i] - data.tau[i] - model.joints[i].damping * qd[i]
        });
        let expected = m.clone().lu().solve(&rhs).unwrap();
        assert!((&qdd - &expected).amax() < 1e-12, "{qdd} vs {expected}");
        // And the inverse dynamics inverts it.
        let mut back = DVector::zeros(n);
        dynamics.inverse_dynamics(&q, &qd, qdd.as_slice(), &mut back);
        assert!((back - DVector::from_column_slice(&tau)).amax() < 1e-12);
        assert!(WithArmature::new(Box::new(GenericDynamics::new(model)), &[1.0]).is_err());
    }
}
