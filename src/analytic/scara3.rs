//! scara3: revolute about +z, revolute about +z, prismatic along −z (seed 001's RRP arm).
//!
//! Derivation. Joints 1 and 2 turn horizontal links; joint 2 sits at l1 on link 1, joint 3 (the
//! quill) at l2 on link 2, and q3 lowers the quill. With the COMs of links 1, 2 on their x axes at
//! c1, c2 (any height), the quill's COM on its axis, and I1, I2, I3 the inertias about the COMs
//! about z (izz):
//!   horizontal COM positions p1 = c1 e(q1), p2 = l1 e(q1) + c2 e(q12), p3 = l1 e(q1) + l2 e(q12),
//!   quill height z3 = const − q3; ω1 = q̇1, ω2 = ω3 = q̇1 + q̇2 (about z);
//!   T = ½ (I1 + m1 c1²) q̇1² + ½ (I2 + I3)(q̇1 + q̇2)²
//!       + ½ m2 [l1² q̇1² + c2² q̇12² + 2 l1 c2 C2 q̇1 q̇12] + ½ m3 [l1² q̇1² + l2² q̇12² + 2 l1 l2 C2 q̇1 q̇12 + q̇3²]
//!   U = m3 g z3  (links 1 and 2 never change height).
//! Hence, with k = m2 c2 + m3 l2,
//!   M11 = I1 + m1 c1² + I2 + I3 + m2 (l1² + c2²) + m3 (l1² + l2²) + 2 l1 k C2,
//!   M12 = I2 + I3 + m2 c2² + m3 l2² + l1 k C2,  M22 = I2 + I3 + m2 c2² + m3 l2²,  M33 = m3,
//! and with h = l1 k S2 the Christoffel symbols give
//!   C = [[−h q̇2, −h (q̇1 + q̇2), 0], [h q̇1, 0, 0], [0, 0, 0]],  c = (−h (2 q̇1 q̇2 + q̇2²), h q̇1², 0),
//!   g = (0, 0, −m3 g).
//! Seed 001 gets 7/12 l² where this has 1/3 l² per link (docs/seed_errors_dynamics.md).
//!
//! This file holds all of scara3's closed forms: the Lagrangian dynamics, then the kinematics
//! (IK branches, singular sets, det J_v and seed 001's DH table).

use super::closed::{ClosedForm, Lagrangian};
use super::family::ClosedFormKinematics;
use super::structure::Structure;
use super::two_link::{sin_q2_condition, two_link};
use crate::dynamics::{Data, Dynamics, DynamicsError};
use crate::kinematics::dh::{DhConvention, DhRow, DhTable};
use crate::kinematics::ee_position;
use crate::kinematics::ik::{expect_dof, num, IkError, LIMIT_TOL};
use crate::kinematics::singularity::SingularCondition;
use crate::multibody::{JointKind, Model};
use nalgebra::{Isometry3, Rotation3, Vector3};
use std::f64::consts::PI;

/// Parameters of the SCARA closed form (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct Scara3Params {
    /// Mass of link 1, kg.
    pub m1: f64,
    /// Mass of link 2, kg.
    pub m2: f64,
    /// Mass of the quill, kg.
    pub m3: f64,
    /// Length from joint 1 to joint 2, m.
    pub l1: f64,
    /// Length from joint 2 to the quill axis, m.
    pub l2: f64,
    /// COM distance of link 1 from joint 1 along the link, m.
    pub c1: f64,
    /// COM distance of link 2 from joint 2 along the link, m.
    pub c2: f64,
    /// Inertia of link 1 about its COM, about z, kg m².
    pub i1: f64,
    /// Inertia of link 2 about its COM, about z, kg m².
    pub i2: f64,
    /// Inertia of the quill about its COM, about z, kg m².
    pub i3: f64,
    /// Gravity magnitude (acts along −z).
    pub g: f64,
    /// Viscous friction F_v per joint (N m s/rad, N m s/rad, N s/m).
    pub friction: [f64; 3],
}

impl Scara3Params {
    /// Reads the parameters from a model, checking that it is built as the formula assumes; a
    /// [`DynamicsError::Unsupported`] names the first element that is not.
    pub fn from_model(model: &Model) -> Result<Self, DynamicsError> {
        use JointKind::*;
        let s = Structure::new(model, "scara3");
        s.serial_chain(&[Revolute, Revolute, Prismatic])?;
        s.axis(0, [0.0, 0.0, 1.0])?;
        s.axis(1, [0.0, 0.0, 1.0])?;
        s.axis(2, [0.0, 0.0, -1.0])?;
        for i in 0..3 {
            s.rotation(i, &Rotation3::identity(), "identity")?;
        }
        // Heights are free (they never enter); joints 2, 3 and the COMs lie on the link x axes.
        s.offset_zero(1, &[1])?;
        s.offset_zero(2, &[1])?;
        s.com_zero(0, &[1])?;
        s.com_zero(1, &[1])?;
        s.com_zero(2, &[0, 1])?;
        let g = s.vertical_gravity()?;
        let b = |i: usize| &model.bodies[i].inertia;
        Ok(Self {
            m1: b(0).mass,
            m2: b(1).mass,
            m3: b(2).mass,
            l1: s.offset(1).x,
            l2: s.offset(2).x,
            c1: b(0).com.x,
            c2: b(1).com.x,
            i1: b(0).inertia_com[(2, 2)],
            i2: b(1).inertia_com[(2, 2)],
            i3: b(2).inertia_com[(2, 2)],
            g,
            friction: s.friction(),
        })
    }

    /// h(q2) = l1 (m2 c2 + m3 l2) sin q2, the one Coriolis coefficient.
    fn h(&self, q2: f64) -> f64 {
        self.l1 * (self.m2 * self.c2 + self.m3 * self.l2) * q2.sin()
    }
}

impl Lagrangian<3> for Scara3Params {
    fn mass(&self, q: &[f64; 3]) -> [[f64; 3]; 3] {
        let k = self.l1 * (self.m2 * self.c2 + self.m3 * self.l2) * q[1].cos();
        let m22 = self.i2 + self.i3 + self.m2 * self.c2 * self.c2 + self.m3 * self.l2 * self.l2;
        let m11 = self.i1
            + self.m1 * self.c1 * self.c1
            + (self.m2 + self.m3) * self.l1 * self.l1
            + m22
            + 2.0 * k;
        let m12 = m22 + k;
        [[m11, m12, 0.0], [m12, m22, 0.0], [0.0, 0.0, self.m3]]
    }

    fn coriolis(&self, q: &[f64; 3], qd: &[f64; 3]) -> [[f64; 3]; 3] {
        let h = self.h(q[1]);
        [
            [-h * qd[1], -h * (qd[0] + qd[1]), 0.0],
            [h * qd[0], 0.0, 0.0],
            [0.0, 0.0, 0.0],
        ]
    }

    fn bias(&self, q: &[f64; 3], qd: &[f64; 3]) -> [f64; 3] {
        let h = self.h(q[1]);
        [
            -h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]),
            h * qd[0] * qd[0],
            0.0,
        ]
    }

    fn gravity(&self, _q: &[f64; 3]) -> [f64; 3] {
        [0.0, 0.0, -self.m3 * self.g]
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
            l1: self.l1 * l,
            l2: self.l2 * l,
            c1: self.c1 * l,
            c2: self.c2 * l,
            i1: self.i1 * inertia,
            i2: self.i2 * inertia,
            i3: self.i3 * inertia,
            g: self.g,
            friction: self.friction,
        }
    }
}

/// The closed-form dynamics, after checking the model's structure.
pub fn dynamics(model: &Model) -> Result<Box<dyn Dynamics>, DynamicsError> {
    Ok(Box::new(ClosedForm::new(
        "scara3",
        Scara3Params::from_model(model)?,
    )))
}

// ---------------------------------------------------------------------------------------------
// Kinematics.

/// Scara3's geometry: shoulder (x, y), link lengths (horizontal), tool height at q3 = 0.
#[derive(Debug, Clone, Copy)]
pub struct Scara3Geometry {
    /// World position of joint 1 (the shoulder), m.
    pub shoulder: Vector3<f64>,
    /// Horizontal length from joint 1 to joint 2, m.
    pub l1: f64,
    /// Horizontal length from joint 2 to the quill axis, m.
    pub l2: f64,
    /// Tool z at q3 = 0; the quill moves down: z = z0 − q3.
    pub z0: f64,
}

impl Scara3Geometry {
    /// Measures the geometry by forward kinematics at q = 0; fails unless the model has three
    /// joints.
    pub fn from_model(model: &Model) -> Result<Self, IkError> {
        expect_dof(model, 3)?;
        let mut data = Data::new(model);
        let ee = ee_position(model, &mut data, &[0.0, 0.0, 0.0]);
        let shoulder = data.body_pose[0].translation.vector;
        let elbow = data.body_pose[1].translation.vector;
        let horizontal = |v: Vector3<f64>| v.x.hypot(v.y);
        Ok(Self {
            shoulder,
            l1: horizontal(elbow - shoulder),
            l2: horizontal(ee - elbow),
            z0: ee.z,
        })
    }
}

fn branches(model: &Model, t: &Vector3<f64>) -> Result<Vec<Vec<f64>>, IkError> {
    let g = Scara3Geometry::from_model(model)?;
    let q3 = g.z0 - t.z;
    let j3 = &model.joints[2];
    if q3 < j3.lower - LIMIT_TOL {
        return Err(IkError::Unreachable {
            reason: format!(
                "target z = {} m is above the highest tool height {} m (quill q3 >= {} m)",
                t.z,
                num(g.z0 - j3.lower),
                num(j3.lower)
            ),
        });
    }
    if q3 > j3.upper + LIMIT_TOL {
        return Err(IkError::Unreachable {
            reason: format!(
                "target z = {} m is below the lowest tool height {} m (quill q3 <= {} m)",
                t.z,
                num(g.z0 - j3.upper),
                num(j3.upper)
            ),
        });
    }
    let branches = two_link(t.x - g.shoulder.x, t.y - g.shoulder.y, g.l1, g.l2)
        .map_err(|reason| IkError::Unreachable { reason })?;
    Ok(branches.iter().map(|&(a, b)| vec![a, b, q3]).collect())
}

/// The closed-form kinematics of scara3.
pub struct Kinematics;

impl ClosedFormKinematics for Kinematics {
    fn ik_branches(&self, model: &Model, target: &Vector3<f64>) -> Result<Vec<Vec<f64>>, IkError> {
        branches(model, target)
    }

    fn singular_conditions(&self, model: &Model) -> Result<Vec<SingularCondition>, IkError> {
        Scara3Geometry::from_model(model)?;
        Ok(vec![sin_q2_condition(model, "the horizontal arm is")])
    }

    /// The quill column of J_v is (0, 0, −1), so det J_v = −L1 L2 sin q2.
    fn det_jv(&self, model: &Model, q: &[f64]) -> Result<f64, IkError> {
        let g = Scara3Geometry::from_model(model)?;
        Ok(-g.l1 * g.l2 * q[1].sin())
    }

    fn dh_table(&self) -> DhTable {
        dh_table()
    }
}

/// Seed 001's SCARA in the standard convention with armlab's joint directions. The seed's table
/// is (a, α, d, θ) = (0, 0, L0, 0) fixed, (L1, 0, 0, q1), (L2, 0, 0, q2), (0, −π, −L3/2 + q3, π)
/// with its q3 moving the quill UP; armlab's q3 moves it down (tool z = 0.75 − q3), so row 2 gets
/// α = π (z2 points down) and the prismatic row slides along it. Column height L0 = 0.8 m is the
/// base transform; the 0.05 m in row 3 is the drop from the arm plane (z = 0.8) to the tool at q3 = 0.
pub fn dh_table() -> DhTable {
    DhTable {
        name: "scara3".into(),
        convention: DhConvention::Standard,
        base: Isometry3::translation(0.0, 0.0, 0.8),
        rows: vec![
            DhRow::revolute(0.0, 0.0, 0.5, 0.0),
            DhRow::revolute(0.0, 0.0, 0.4, PI),
            DhRow::prismatic(0.0, 0.05, 0.0, 0.0),
        ],
        tool: Isometry3::identity(),
    }
}
