//! planar2: two revolute joints about −y, the arm in the vertical x-z plane, angles from +x towards
//! +z (seed 000).
//!
//! Derivation. In the (x, z) plane a body turned by θ about −y has x axis (cos θ, sin θ). With
//! COMs on the link x axes at c1, c2 and joint 2 at l1 on link 1:
//!   p1 = c1 (C1, S1),  p2 = l1 (C1, S1) + c2 (C12, S12),  ω1 = q̇1,  ω2 = q̇1 + q̇2 (about −y),
//!   T = ½ (I1 + m1 c1²) q̇1² + ½ I2 (q̇1 + q̇2)² + ½ m2 [l1² q̇1² + c2² (q̇1 + q̇2)² + 2 l1 c2 C2 q̇1 (q̇1 + q̇2)]
//!   U = g [m1 c1 S1 + m2 (l1 S1 + c2 S12)]
//! where I1, I2 are the inertias about the COMs about the joint axis (iyy). Hence
//!   M11 = I1 + m1 c1² + I2 + m2 (l1² + c2² + 2 l1 c2 C2),  M12 = I2 + m2 (c2² + l1 c2 C2),
//!   M22 = I2 + m2 c2²,
//! and with h = m2 l1 c2 S2 = −½ ∂M11/∂q2 = −∂M12/∂q2 the Christoffel symbols give
//!   C = [[−h q̇2, −h (q̇1 + q̇2)], [h q̇1, 0]],  c = (−h (2 q̇1 q̇2 + q̇2²), h q̇1²),
//!   g = ((m1 c1 + m2 l1) g C1 + m2 c2 g C12,  m2 c2 g C12).
//! Offsets along the joint axis (y) do not enter planar dynamics and are allowed; the inertia
//! entries other than iyy never couple to a rotation about y.

use super::closed::Lagrangian;
use super::structure::Structure;
use crate::dynamics::DynamicsError;
use crate::robot::{JointKind, Model};
use nalgebra::Rotation3;

/// Parameters of the planar two-link closed form (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct Planar2Params {
    /// Link masses.
    pub m1: f64,
    pub m2: f64,
    /// Length of link 1 (joint 1 to joint 2).
    pub l1: f64,
    /// COM distances from each link's joint, along the link.
    pub c1: f64,
    pub c2: f64,
    /// Inertias about the COMs, about the joint axis.
    pub i1: f64,
    pub i2: f64,
    /// Gravity magnitude (acts along −z).
    pub g: f64,
    /// Viscous friction F_v.
    pub friction: [f64; 2],
}

impl Planar2Params {
    /// Reads the parameters from a model, checking that it is built as the formula assumes.
    pub fn from_model(model: &Model) -> Result<Self, DynamicsError> {
        let s = Structure::new(model, "planar2");
        s.serial_chain(&[JointKind::Revolute, JointKind::Revolute])?;
        for i in 0..2 {
            s.axis(i, [0.0, -1.0, 0.0])?;
            s.rotation(i, &Rotation3::identity(), "identity")?;
            s.com_zero(i, &[2])?;
        }
        // Joint 2 sits on link 1's x axis (z offset would change the geometry of the plane).
        s.offset_zero(1, &[2])?;
        let g = s.vertical_gravity()?;
        let b = |i: usize| &model.bodies[i].inertia;
        Ok(Self {
            m1: b(0).mass,
            m2: b(1).mass,
            l1: s.offset(1).x,
            c1: b(0).com.x,
            c2: b(1).com.x,
            i1: b(0).inertia_com[(1, 1)],
            i2: b(1).inertia_com[(1, 1)],
            g,
            friction: s.friction(),
        })
    }
}

impl Lagrangian<2> for Planar2Params {
    fn mass(&self, q: &[f64; 2]) -> [[f64; 2]; 2] {
        let c2 = q[1].cos();
        let m12 = self.i2 + self.m2 * (self.c2 * self.c2 + self.l1 * self.c2 * c2);
        let m22 = self.i2 + self.m2 * self.c2 * self.c2;
        let m11 = self.i1
            + self.m1 * self.c1 * self.c1
            + self.i2
            + self.m2 * (self.l1 * self.l1 + self.c2 * self.c2 + 2.0 * self.l1 * self.c2 * c2);
        [[m11, m12], [m12, m22]]
    }

    fn coriolis(&self, q: &[f64; 2], qd: &[f64; 2]) -> [[f64; 2]; 2] {
        let h = self.m2 * self.l1 * self.c2 * q[1].sin();
        [[-h * qd[1], -h * (qd[0] + qd[1])], [h * qd[0], 0.0]]
    }

    fn bias(&self, q: &[f64; 2], qd: &[f64; 2]) -> [f64; 2] {
        let h = self.m2 * self.l1 * self.c2 * q[1].sin();
        [
            -h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]),
            h * qd[0] * qd[0],
        ]
    }

    fn gravity(&self, q: &[f64; 2]) -> [f64; 2] {
        let c12 = (q[0] + q[1]).cos();
        let g2 = self.m2 * self.c2 * self.g * c12;
        [
            (self.m1 * self.c1 + self.m2 * self.l1) * self.g * q[0].cos() + g2,
            g2,
        ]
    }

    fn friction(&self) -> &[f64; 2] {
        &self.friction
    }

    fn scaled(&self, s: f64, l: f64) -> Self {
        let inertia = s * l * l;
        Self {
            m1: self.m1 * s,
            m2: self.m2 * s,
            l1: self.l1 * l,
            c1: self.c1 * l,
            c2: self.c2 * l,
            i1: self.i1 * inertia,
            i2: self.i2 * inertia,
            g: self.g,
            friction: self.friction,
        }
    }
}
