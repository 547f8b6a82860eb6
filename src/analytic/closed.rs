//! The [`Dynamics`] trait for any hand-derived model: each robot file supplies M, C, c and g as
//! explicit formulas on fixed-size arrays (no heap allocation), this file does the plumbing.

use super::small::cholesky_solve;
use crate::dynamics::{check_scale, Dynamics, DynamicsError, ModelKind};
use nalgebra::{DMatrix, DVector};

/// A closed-form Lagrangian model with `N` coordinates.
pub trait Lagrangian<const N: usize>: Clone + Send + 'static {
    /// M(q).
    fn mass(&self, q: &[f64; N]) -> [[f64; N]; N];
    /// C(q, q̇) from the Christoffel symbols of M (so Ṁ − 2C is skew-symmetric).
    fn coriolis(&self, q: &[f64; N], qd: &[f64; N]) -> [[f64; N]; N];
    /// c = C(q, q̇) q̇, written out (cheaper than forming C).
    fn bias(&self, q: &[f64; N], qd: &[f64; N]) -> [f64; N];
    /// g(q) = ∂U/∂q.
    fn gravity(&self, q: &[f64; N]) -> [f64; N];
    /// Viscous friction F_v.
    fn friction(&self) -> &[f64; N];
    /// Masses and inertias × `mass_scale`, lengths × `length_scale`, inertias × its square too,
    /// in the same float operations as [`crate::multibody::Model::scaled`].
    fn scaled(&self, mass_scale: f64, length_scale: f64) -> Self;
}

/// A [`Lagrangian`] seen through the [`Dynamics`] trait.
#[derive(Debug, Clone)]
pub struct ClosedForm<L, const N: usize> {
    name: String,
    law: L,
}

impl<L: Lagrangian<N>, const N: usize> ClosedForm<L, N> {
    /// The model `law` under the robot name `name`.
    pub fn new(name: &str, law: L) -> Self {
        Self {
            name: name.to_string(),
            law,
        }
    }

    /// The formulas and their parameters.
    pub fn law(&self) -> &L {
        &self.law
    }
}

fn array<const N: usize>(v: &[f64]) -> [f64; N] {
    debug_assert_eq!(v.len(), N);
    std::array::from_fn(|i| v[i])
}

impl<L: Lagrangian<N> + std::fmt::Debug, const N: usize> Dynamics for ClosedForm<L, N> {
    fn name(&self) -> &str {
        &self.name
    }
    fn kind(&self) -> ModelKind {
        ModelKind::ClosedForm
    }
    fn dof(&self) -> usize {
        N
    }
    fn mass_matrix(&mut self, q: &[f64], out: &mut DMatrix<f64>) {
        let m = self.law.mass(&array(q));
        for (i, row) in m.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                out[(i, j)] = *v;
            }
        }
    }
    fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], out: &mut DMatrix<f64>) {
        let c = self.law.coriolis(&array(q), &array(qd));
        for (i, row) in c.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                out[(i, j)] = *v;
            }
        }
    }
    fn coriolis_vector(&mut self, q: &[f64], qd: &[f64], out: &mut DVector<f64>) {
        let c = self.law.bias(&array(q), &array(qd));
        for (i, v) in c.iter().enumerate() {
            out[i] = *v;
        }
    }
    fn gravity(&mut self, q: &[f64], out: &mut DVector<f64>) {
        let g = self.law.gravity(&array(q));
        for (i, v) in g.iter().enumerate() {
            out[i] = *v;
        }
    }
    fn friction(&self) -> &[f64] {
        self.law.friction()
    }
    fn inverse_dynamics(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut DVector<f64>) {
        let (q, qd, qdd) = (array::<N>(q), array::<N>(qd), array::<N>(qdd));
        let m = self.law.mass(&q);
        let c = self.law.bias(&q, &qd);
        let g = self.law.gravity(&q);
        let f = self.law.friction();
        for i in 0..N {
            let mut tau = c[i] + g[i] + f[i] * qd[i];
            for j in 0..N {
                tau += m[i][j] * qdd[j];
            }
            out[i] = tau;
        }
    }
    fn forward_dynamics(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        out: &mut DVector<f64>,
    ) -> bool {
        let (q, qd) = (array::<N>(q), array::<N>(qd));
        let c = self.law.bias(&q, &qd);
        let g = self.law.gravity(&q);
        let f = self.law.friction();
        let rhs: [f64; N] = std::array::from_fn(|i| tau[i] - c[i] - g[i] - f[i] * qd[i]);
        match cholesky_solve(self.law.mass(&q), rhs) {
            Some(qdd) => {
                for (i, v) in qdd.iter().enumerate() {
                    out[i] = *v;
                }
                true
            }
            None => false,
        }
    }
    fn scaled(
        &self,
        mass_scale: f64,
        length_scale: f64,
    ) -> Result<Box<dyn Dynamics>, DynamicsError> {
        check_scale("mass_scale", mass_scale)?;
        check_scale("length_scale", length_scale)?;
        Ok(Box::new(Self {
            name: self.name.clone(),
            law: self.law.scaled(mass_scale, length_scale),
        }))
    }
    fn boxed_clone(&self) -> Box<dyn Dynamics> {
        Box::new(self.clone())
    }
}
