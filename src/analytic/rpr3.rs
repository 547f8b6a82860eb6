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
//!
//! This file holds all of rpr3's closed forms: the Lagrangian dynamics, then the kinematics
//! (IK branches, singular sets, det J_v and seed 002's DH table).

use super::closed::{ClosedForm, Lagrangian};
use super::family::ClosedFormKinematics;
use super::structure::Structure;
use crate::dynamics::{Data, Dynamics, DynamicsError};
use crate::kinematics::dh::{DhConvention, DhRow, DhTable};
use crate::kinematics::ee_position;
use crate::kinematics::ik::{expect_dof, fit_to_limits, num, IkError};
use crate::kinematics::singularity::{
    multiple_of_pi_within, nearest_multiple_of_pi, sin_range, SingularCondition,
};
use crate::multibody::{JointKind, Model};
use nalgebra::{Isometry3, Rotation3, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};

/// Parameters of the RPR closed form (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct Rpr3Params {
    /// Mass of link 1, kg.
    pub m1: f64,
    /// Mass of link 2 (the slide), kg.
    pub m2: f64,
    /// Mass of link 3, kg.
    pub m3: f64,
    /// Horizontal offset of joint 2's slide at d2 = 0 (DH: L2).
    pub l2: f64,
    /// Link 1 COM x in its frame, m (the COM's height never enters).
    pub x1: f64,
    /// Link 1 COM y in its frame, m.
    pub y1: f64,
    /// Link 2 COM along the slide, from joint 3's axis (signed, link 2's z).
    pub c2: f64,
    /// Link 3 COM along its x axis.
    pub c3: f64,
    /// Link 1 inertia about its COM about its z axis (vertical), kg m².
    pub i1: f64,
    /// Link 2 inertia about its COM about its y axis (vertical), kg m².
    pub i2: f64,
    /// Link 3 principal inertias about its COM, link 3 axes.
    pub j3: [f64; 3],
    /// Gravity magnitude (acts along −z).
    pub g: f64,
    /// Viscous friction F_v per joint (N m s/rad, N s/m, N m s/rad).
    pub friction: [f64; 3],
}

impl Rpr3Params {
    /// Reads the parameters from a model, checking that it is built as the formula assumes; a
    /// [`DynamicsError::Unsupported`] names the first element that is not.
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

/// The closed-form dynamics, after checking the model's structure.
pub fn dynamics(model: &Model) -> Result<Box<dyn Dynamics>, DynamicsError> {
    Ok(Box::new(ClosedForm::new(
        "rpr3",
        Rpr3Params::from_model(model)?,
    )))
}

// ---------------------------------------------------------------------------------------------
// Kinematics.

/// Rpr3's geometry in the DH form of seed 002 (armlab's convention): the tool tip is
/// (bx + s1 ρ, by − c1 ρ, zc + l3 c3) with ρ = l2 + d2 − l3 s3.
#[derive(Debug, Clone, Copy)]
pub struct Rpr3Geometry {
    /// Point of the θ1 axis at tool height zc (x, y used).
    pub axis: Vector3<f64>,
    /// Height of the θ3 axis (DH d1 = L1).
    pub zc: f64,
    /// Horizontal offset of the slide from the θ1 axis at d2 = 0, m.
    pub l2: f64,
    /// Length of link 3, from the θ3 axis to the tool tip, m.
    pub l3: f64,
}

impl Rpr3Geometry {
    /// Measures the geometry by forward kinematics at three configurations; fails unless the model
    /// has three joints.
    pub fn from_model(model: &Model) -> Result<Self, IkError> {
        expect_dof(model, 3)?;
        let mut data = Data::new(model);
        // p(0,0,0) = (bx, by − l2, zc + l3), p(π,0,0) = (bx, by + l2, zc + l3),
        // p(0,0,π) = (bx, by − l2, zc − l3).
        let p0 = ee_position(model, &mut data, &[0.0, 0.0, 0.0]);
        let pa = ee_position(model, &mut data, &[PI, 0.0, 0.0]);
        let pb = ee_position(model, &mut data, &[0.0, 0.0, PI]);
        Ok(Self {
            axis: Vector3::new(p0.x, 0.5 * (p0.y + pa.y), 0.5 * (p0.z + pb.z)),
            zc: 0.5 * (p0.z + pb.z),
            l2: 0.5 * (pa.y - p0.y),
            l3: 0.5 * (p0.z - pb.z),
        })
    }
}

/// Rpr3 from its DH FK: z − zc = l3 c3 fixes c3 (two θ3 branches ±s3); the horizontal distance r
/// from the θ1 axis is |ρ| with ρ = l2 + d2 − l3 s3, and ρ = ±r gives θ1 and θ1 + π; then
/// d2 = ρ − l2 + l3 s3. Up to four branches, filtered by the slide's limits.
fn branches(model: &Model, t: &Vector3<f64>) -> Result<Vec<Vec<f64>>, IkError> {
    let g = Rpr3Geometry::from_model(model)?;
    let c3 = (t.z - g.zc) / g.l3;
    if c3.abs() > 1.0 + 1e-12 {
        return Err(IkError::Unreachable {
            reason: format!(
                "target z = {} m is outside the tool's height range [{}, {}] m (z = {} + {} cos(theta3) for every theta1, d2)",
                t.z,
                num(g.zc - g.l3),
                num(g.zc + g.l3),
                num(g.zc),
                num(g.l3)
            ),
        });
    }
    let c3 = c3.clamp(-1.0, 1.0);
    let s3_abs = (1.0 - c3 * c3).max(0.0).sqrt();
    let x = t.x - g.axis.x;
    let y = t.y - g.axis.y;
    let r = x.hypot(y);
    let mut raw = Vec::new();
    for sigma in [1.0, -1.0] {
        let rho = sigma * r;
        // On the θ1 axis (r = 0) every θ1 works; atan2(0, 0) = 0 picks one.
        let q1 = (sigma * x).atan2(-sigma * y);
        for s3 in [s3_abs, -s3_abs] {
            raw.push(vec![q1, rho - g.l2 + g.l3 * s3, s3.atan2(c3)]);
        }
    }
    let slide = &model.joints[1];
    let slide_blocks_all = raw.iter().all(|q| fit_to_limits(slide, q[1]).is_none());
    if slide_blocks_all {
        let needed: Vec<String> = raw.iter().map(|q| format!("{:.4}", q[1])).collect();
        return Err(IkError::Unreachable {
            reason: format!(
                "target is {r:.4} m from the base axis; at z = {} m the slide would need d2 in {{{}}} m, outside its limits [{}, {}] m",
                t.z,
                needed.join(", "),
                num(slide.lower),
                num(slide.upper)
            ),
        });
    }
    Ok(raw)
}

/// The two singular sets of rpr3 (the derivation of det J_v is in this file's header).
fn conditions(model: &Model, g: Rpr3Geometry) -> Vec<SingularCondition> {
    let (l2, l3) = (g.l2, g.l3);
    let slide = &model.joints[1];
    let (s_lo, s_hi) = sin_range(&model.joints[2]);
    // ρ = 0 needs d2 = l3 s3 − l2 for some reachable s3.
    let axis_within = slide.lower <= l3 * s_hi - l2 && slide.upper >= l3 * s_lo - l2;
    vec![
        SingularCondition::new(
            "sin(theta3) = 0: the last link is vertical, so theta3 and the slide d2 both move the tip horizontally along the arm".into(),
            "sin(theta3) = 0",
            vec![2],
            multiple_of_pi_within(&model.joints[2]),
            |q: &[f64]| q[2].sin(),
            |q: &[f64]| {
                let mut p = q.to_vec();
                p[2] = nearest_multiple_of_pi(q[2]);
                p
            },
        ),
        SingularCondition::new(
            format!(
                "l2 + d2 - l3 sin(theta3) = 0 (l2 = {l2}, l3 = {l3}): the tip is on the theta1 axis, so theta1 moves nothing; seed 002 missed this case (its l2 + d2 + l3 cos(theta3) = 0, its theta3 being ours + 90 deg)"
            ),
            "l2 + d2 - l3 sin(theta3) = 0",
            vec![1, 2],
            axis_within,
            move |q: &[f64]| l2 + q[1] - l3 * q[2].sin(),
            move |q: &[f64]| {
                let mut p = q.to_vec();
                p[1] = l3 * q[2].sin() - l2;
                p
            },
        ),
    ]
}

/// The closed-form kinematics of rpr3.
pub struct Kinematics;

impl ClosedFormKinematics for Kinematics {
    fn ik_branches(&self, model: &Model, target: &Vector3<f64>) -> Result<Vec<Vec<f64>>, IkError> {
        branches(model, target)
    }

    fn singular_conditions(&self, model: &Model) -> Result<Vec<SingularCondition>, IkError> {
        Ok(conditions(model, Rpr3Geometry::from_model(model)?))
    }

    /// p = (s1 ρ, −c1 ρ, zc + l3 c3), ρ = l2 + d2 − l3 s3; columns (c1 ρ, s1 ρ, 0), (s1, −c1, 0),
    /// (−s1 l3 c3, c1 l3 c3, −l3 s3), so det J_v = l3 sin θ3 (l2 + d2 − l3 sin θ3).
    fn det_jv(&self, model: &Model, q: &[f64]) -> Result<f64, IkError> {
        let g = Rpr3Geometry::from_model(model)?;
        let s3 = q[2].sin();
        Ok(g.l3 * s3 * (g.l2 + q[1] - g.l3 * s3))
    }

    fn dh_table(&self) -> DhTable {
        dh_table()
    }
}

/// Seed 002's RPR table as printed (its text, not its listing): rows (θ, d, a, α) = (θ1, L1, 0,
/// 90°), (90°, L2 + d2, 0, −90°), (θ3, 0, L3, 0) with L1 = 1.0, L2 = 0.3, L3 = 0.2 m; the tool is
/// the origin of DH frame 3.
pub fn dh_table() -> DhTable {
    DhTable {
        name: "rpr3".into(),
        convention: DhConvention::Standard,
        base: Isometry3::identity(),
        rows: vec![
            DhRow::revolute(0.0, 1.0, 0.0, FRAC_PI_2),
            DhRow::prismatic(FRAC_PI_2, 0.3, 0.0, -FRAC_PI_2),
            DhRow::revolute(0.0, 0.0, 0.2, 0.0),
        ],
        tool: Isometry3::identity(),
    }
}
