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
//!
//! This file holds all of planar2's closed forms: the Lagrangian dynamics, then the kinematics
//! (IK branches, singular sets, det J_v and seed 000's DH table).

use super::closed::{ClosedForm, Lagrangian};
use super::family::ClosedFormKinematics;
use super::structure::Structure;
use super::two_link::{sin_q2_condition, two_link};
use crate::dynamics::{Data, Dynamics, DynamicsError};
use crate::kinematics::dh::{DhConvention, DhRow, DhTable};
use crate::kinematics::ee_position;
use crate::kinematics::ik::{expect_dof, num, IkError};
use crate::kinematics::singularity::SingularCondition;
use crate::multibody::{JointKind, Model};
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::FRAC_PI_2;

/// Parameters of the planar two-link closed form (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct Planar2Params {
    /// Mass of link 1, kg.
    pub m1: f64,
    /// Mass of link 2, kg.
    pub m2: f64,
    /// Length of link 1 (joint 1 to joint 2).
    pub l1: f64,
    /// COM distance of link 1 from joint 1, along the link, m.
    pub c1: f64,
    /// COM distance of link 2 from joint 2, along the link, m.
    pub c2: f64,
    /// Inertia of link 1 about its COM, about the joint axis, kg m².
    pub i1: f64,
    /// Inertia of link 2 about its COM, about the joint axis, kg m².
    pub i2: f64,
    /// Gravity magnitude (acts along −z).
    pub g: f64,
    /// Viscous friction F_v per joint, N m s/rad.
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

/// The closed-form dynamics, after checking the model's structure.
pub fn dynamics(model: &Model) -> Result<Box<dyn Dynamics>, DynamicsError> {
    Ok(Box::new(ClosedForm::new(
        "planar2",
        Planar2Params::from_model(model)?,
    )))
}

// ---------------------------------------------------------------------------------------------
// Kinematics.

/// Planar2's geometry measured from the model: shoulder position, link lengths, arm plane y.
#[derive(Debug, Clone, Copy)]
pub struct Planar2Geometry {
    /// World position of joint 1 (the shoulder), m; the arm moves in the plane y = `shoulder.y`.
    pub shoulder: Vector3<f64>,
    /// Length from joint 1 to joint 2, m.
    pub l1: f64,
    /// Length from joint 2 to the tool tip, m.
    pub l2: f64,
}

impl Planar2Geometry {
    /// Measures the geometry by forward kinematics at q = 0; fails unless the model has two joints.
    pub fn from_model(model: &Model) -> Result<Self, IkError> {
        expect_dof(model, 2)?;
        let mut data = Data::new(model);
        let ee = ee_position(model, &mut data, &[0.0, 0.0]);
        let shoulder = data.body_pose[0].translation.vector;
        let elbow = data.body_pose[1].translation.vector;
        Ok(Self {
            shoulder,
            l1: (elbow - shoulder).norm(),
            l2: (ee - elbow).norm(),
        })
    }
}

fn branches(model: &Model, t: &Vector3<f64>) -> Result<Vec<Vec<f64>>, IkError> {
    let g = Planar2Geometry::from_model(model)?;
    let off_plane = t.y - g.shoulder.y;
    // 1e-9 m: the arm's plane is exact in the model, so only a user's rounding is tolerated.
    if off_plane.abs() > 1e-9 {
        return Err(IkError::Unreachable {
            reason: format!(
                "target y = {} m is off the arm's x-z plane y = {} m",
                t.y,
                num(g.shoulder.y)
            ),
        });
    }
    let u = t.x - g.shoulder.x;
    let w = t.z - g.shoulder.z;
    let branches = two_link(u, w, g.l1, g.l2).map_err(|reason| IkError::Unreachable { reason })?;
    Ok(branches.iter().map(|&(a, b)| vec![a, b]).collect())
}

/// The closed-form kinematics of planar2.
pub struct Kinematics;

impl ClosedFormKinematics for Kinematics {
    fn ik_branches(&self, model: &Model, target: &Vector3<f64>) -> Result<Vec<Vec<f64>>, IkError> {
        branches(model, target)
    }

    fn singular_conditions(&self, model: &Model) -> Result<Vec<SingularCondition>, IkError> {
        Planar2Geometry::from_model(model)?;
        Ok(vec![sin_q2_condition(model, "the arm is")])
    }

    /// Task (x, z): p = (L1 c1 + L2 c12, L1 s1 + L2 s12), so det J_v = L1 L2 sin q2.
    fn det_jv(&self, model: &Model, q: &[f64]) -> Result<f64, IkError> {
        let g = Planar2Geometry::from_model(model)?;
        Ok(g.l1 * g.l2 * q[1].sin())
    }

    fn dh_table(&self) -> DhTable {
        dh_table()
    }
}

/// Seed 000's table in Craig's form, rows (a_{i−1}, α_{i−1}, d_i, θ_i) = (0, 0, 0, θ1), (L1, 0, 0,
/// θ2), (L2, 0, 0, 0), L1 = L2 = 1 m. The seed's arm moves in its x-y plane; ours in the world x-z
/// plane with joints about −y, so the base is Rx(+90°): DH x → world x, DH y → world z, DH z →
/// world −y.
pub fn dh_table() -> DhTable {
    DhTable {
        name: "planar2".into(),
        convention: DhConvention::Modified,
        base: Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2),
        ),
        rows: vec![
            DhRow::revolute(0.0, 0.0, 0.0, 0.0),
            DhRow::revolute(0.0, 0.0, 1.0, 0.0),
            DhRow::fixed(0.0, 0.0, 1.0, 0.0),
        ],
        tool: Isometry3::identity(),
    }
}
