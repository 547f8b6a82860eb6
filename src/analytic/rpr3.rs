//! rpr3: revolute about the vertical, prismatic horizontal, revolute about a horizontal axis
//! (seed 002's RPR arm, all three joints; the seed only derived the reduced R-P arm).
//!
//! Derivation, in the frame A of link 1 (a_x, a_y, a_z; turning with ω = q̇1 a_z), q = (θ1, d2, θ3):
//!   joint 2 slides along −a_y from L2 (r = L2 + d2); link 2's frame has x = a_x, y = a_z, z = −a_y;
//!   joint 3 turns about −a_x at the end of link 2, and link 3's x axis is C3 a_z + S3 a_y (standard
//!   DH: straight up at θ3 = 0), its y axis C3 a_y − S3 a_z, its z axis −a_x.
//!   COMs: link 1 at (x1, y1, ·) in A; link 2 at distance ρ2 = r + c2 from the column along −a_y
//!   (c2 = its COM z in its frame, −0.15 for our bar); link 3 at c3 along its x axis, so at
//!   horizontal distance ρ3 = r − c3 S3 and height const + c3 C3.
//!   Velocities: v2 = q̇1 ρ2 a_x − ḋ2 a_y; v3 = q̇1 ρ3 a_x − (ḋ2 − c3 C3 θ̇3) a_y − c3 S3 θ̇3 a_z.
//!   Angular velocities: link 1 q̇1 about its z; link 2 q̇1 about its y; link 3 in its own axes
//!   (C3 q̇1, −S3 q̇1, θ̇3), with principal inertias J = diag(Jx, Jy, Jz) about its COM.
//!   T = ½ q̇1² [I1 + m1 (x1² + y1²) + I2 + m2 ρ2² + m3 ρ3² + Jx C3² + Jy S3²]
//!       + ½ (m2 + m3) ḋ2² − m3 c3 C3 ḋ2 θ̇3 + ½ (Jz + m3 c3²) θ̇3²
//!   U = m3 g c3 C3 + const  (links 1 and 2 never change height).
//! Hence M = [[M11, 0, 0], [0, m2 + m3, −m3 c3 C3], [0, −m3 c3 C3, Jz + m3 c3²]] with M11 the
//! bracket above. With A = m2 ρ2 + m3 ρ3 = ½ ∂M11/∂d2 and B = ½ ∂M11/∂θ3 = −m3 c3 C3 ρ3 + (Jy − Jx) S3 C3,
//! the only non-zero Christoffel symbols are c112 = c121 = A, c113 = c131 = B, c211 = −A,
//! c233 = ∂M23/∂θ3 = m3 c3 S3, c311 = −B, so
//!   C = [[A ḋ2 + B θ̇3, A q̇1, B q̇1], [−A q̇1, 0, m3 c3 S3 θ̇3], [−B q̇1, 0, 0]],
//!   c = (2 q̇1 (A ḋ2 + B θ̇3), −A q̇1² + m3 c3 S3 θ̇3², −B q̇1²),  g = (0, 0, −m3 g c3 S3).
//! Dropping link 3 and taking link 2 as a point at r gives the seed's corrected R-P model
//! diag(I1z + m2 r², m2), c = (2 m2 r ṙ θ̇1, −m2 r θ̇1²).

use super::closed::Lagrangian;
use super::structure::Structure;
use crate::dynamics::DynamicsError;
use crate::robot::{JointKind, Model};
use nalgebra::{Rotation3, Vector3};
use std::f64::consts::FRAC_PI_2;

/// Parameters of the RPR closed form (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct Rpr3Params {
    pub m1: f64,
    pub m2: f64,
    pub m3: f64,
    /// Horizontal offset of joint 2's slide at d2 = 0 (DH: L2).
    pub l2: f64,
    /// Link 1 COM x, y in its frame (horizontal; the height never enters).
    pub x1: f64,
    pub y1: f64,
    /// Link 2 COM along the slide, from joint 3's axis (signed, link 2's z).
    pub c2: f64,
    /// Link 3 COM along its x axis.
    pub c3: f64,
    /// Link 1 inertia about its COM about z, link 2's about its y (both vertical).
    pub i1: f64,
    pub i2: f64,
    /// Link 3 principal inertias about its COM, link 3 axes.
    pub j3: [f64; 3],
    /// Gravity magnitude (acts along −z).
    pub g: f64,
    pub friction: [f64; 3],
}

impl Rpr3Params {
    pub fn from_model(model: &Model) -> Result<Self, DynamicsError> {
        use JointKind::*;
        let s = Structure::new(model, "rpr3");
        s.serial_chain(&[Revolute, Prismatic, Revolute])?;
        for i in 0..3 {
            s.axis(i, [0.0, 0.0, 1.0])?;
        }
        s.rotation(0, &Rotation3::identity(), "identity")?;
        s.rotation(
            1,
            &Rotation3::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2),
            "Rx(90 deg), rpy (pi/2, 0, 0)",
        )?;
        let r3 = Rotation3::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), -FRAC_PI_2);
        s.rotation(2, &r3, "Rz(90 deg) Rx(-90 deg), rpy (-pi/2, 0, pi/2)")?;
        // Joint 2's height (L1) never enters; its sideways offset would.
        s.offset_zero(1, &[0])?;
        s.offset_zero(2, &[0, 1, 2])?;
        s.com_zero(1, &[0])?;
        s.com_zero(2, &[1, 2])?;
        s.inertia_diagonal(2)?;
        let g = s.vertical_gravity()?;
        let b = |i: usize| &model.bodies[i].inertia;
        let j3 = b(2).inertia_com;
        Ok(Self {
            m1: b(0).mass,
            m2: b(1).mass,
            m3: b(2).mass,
            l2: -s.offset(1).y,
            x1: b(0).com.x,
            y1: b(0).com.y,
            c2: b(1).com.z,
            c3: b(2).com.x,
            i1: b(0).inertia_com[(2, 2)],
            i2: b(1).inertia_com[(1, 1)],
            j3: [j3[(0, 0)], j3[(1, 1)], j3[(2, 2)]],
            g,
            friction: s.friction(),
        })
    }

    /// The terms every formula shares: (M11, A, B, S3, C3).
    fn terms(&self, q: &[f64; 3]) -> (f64, f64, f64, f64, f64) {
        let (s3, c3) = q[2].sin_cos();
        let r = self.l2 + q[1];
        let rho2 = r + self.c2;
        let rho3 = r - self.c3 * s3;
        let [jx, jy, _] = self.j3;
        let m11 = self.i1
            + self.m1 * (self.x1 * self.x1 + self.y1 * self.y1)
            + self.i2
            + self.m2 * rho2 * rho2
            + self.m3 * rho3 * rho3
            + jx * c3 * c3
            + jy * s3 * s3;
        let a = self.m2 * rho2 + self.m3 * rho3;
        let b = -self.m3 * self.c3 * c3 * rho3 + (jy - jx) * s3 * c3;
        (m11, a, b, s3, c3)
    }
}

impl Lagrangian<3> for Rpr3Params {
    fn mass(&self, q: &[f64; 3]) -> [[f64; 3]; 3] {
        let (m11, _, _, _, c3) = self.terms(q);
        let m23 = -self.m3 * self.c3 * c3;
        let m33 = self.j3[2] + self.m3 * self.c3 * self.c3;
        [
            [m11, 0.0, 0.0],
            [0.0, self.m2 + self.m3, m23],
            [0.0, m23, m33],
        ]
    }

    fn coriolis(&self, q: &[f64; 3], qd: &[f64; 3]) -> [[f64; 3]; 3] {
        let (_, a, b, s3, _) = self.terms(q);
        [
            [a * qd[1] + b * qd[2], a * qd[0], b * qd[0]],
            [-a * qd[0], 0.0, self.m3 * self.c3 * s3 * qd[2]],
            [-b * qd[0], 0.0, 0.0],
        ]
    }

    fn bias(&self, q: &[f64; 3], qd: &[f64; 3]) -> [f64; 3] {
        let (_, a, b, s3, _) = self.terms(q);
        [
            2.0 * qd[0] * (a * qd[1] + b * qd[2]),
            -a * qd[0] * qd[0] + self.m3 * self.c3 * s3 * qd[2] * qd[2],
            -b * qd[0] * qd[0],
        ]
    }

    fn gravity(&self, q: &[f64; 3]) -> [f64; 3] {
        [0.0, 0.0, -self.m3 * self.g * self.c3 * q[2].sin()]
    }

    fn friction(&self) -> &[f64; 3] {
        &self.friction
    }

    fn scaled(&self, s: f64, l: f64) -> Self {
        let inertia = s * l * l;
        Self {
            m1: self.m1 * s,
            m2: self.m2 * s,
            m3: self.m3 * s,
            l2: self.l2 * l,
            x1: self.x1 * l,
            y1: self.y1 * l,
            c2: self.c2 * l,
            c3: self.c3 * l,
            i1: self.i1 * inertia,
            i2: self.i2 * inertia,
            j3: self.j3.map(|j| j * inertia),
            g: self.g,
            friction: self.friction,
        }
    }
}
