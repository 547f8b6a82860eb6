//! Spatial (6-D) vectors referred to a frame's origin, as (angular, linear): the world frame in
//! RNEA, each body's own frame in CRBA. Motion vectors: (ω, v_O); force vectors: (n_O, f). Kept as
//! plain pairs of 3-vectors so the hot loops do no allocation and no 6×6 products.

use super::{Inertia, Joint, JointKind};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// A motion vector (twist, acceleration, motion subspace) referred to a frame's origin O.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Angular part ω, rad/s (rad/s² for an acceleration).
    pub angular: Vector3<f64>,
    /// Linear part: the velocity v_O of the body point at the origin, m/s (m/s² for an
    /// acceleration).
    pub linear: Vector3<f64>,
}

/// A force vector (wrench) referred to a frame's origin O.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// Moment n_O about the origin, N m.
    pub angular: Vector3<f64>,
    /// Force f, N.
    pub linear: Vector3<f64>,
}

impl Motion {
    /// The zero vector.
    pub fn zero() -> Self {
        Self::default()
    }
    /// A motion vector from its angular and linear parts.
    pub fn new(angular: Vector3<f64>, linear: Vector3<f64>) -> Self {
        Self { angular, linear }
    }
    /// Both parts multiplied by `s`.
    pub fn scale(&self, s: f64) -> Self {
        Self::new(self.angular * s, self.linear * s)
    }
    /// The sum `self + o`.
    pub fn add(&self, o: &Self) -> Self {
        Self::new(self.angular + o.angular, self.linear + o.linear)
    }
    /// Motion cross product v × m (the derivative of m moving with velocity v).
    pub fn cross(&self, m: &Self) -> Self {
        Self::new(
            self.angular.cross(&m.angular),
            self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
        )
    }
    /// Force cross product v ×* f.
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            angular: self.angular.cross(&f.angular) + self.linear.cross(&f.linear),
            linear: self.angular.cross(&f.linear),
        }
    }
    /// The power pairing m · f.
    pub fn dot(&self, f: &Force) -> f64 {
        self.angular.dot(&f.angular) + self.linear.dot(&f.linear)
    }
    /// Linear velocity of the world point `p` moving with this twist.
    pub fn point_velocity(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.linear + self.angular.cross(p)
    }
    /// As a 6-vector (angular; linear).
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.angular.x,
            self.angular.y,
            self.angular.z,
            self.linear.x,
            self.linear.y,
            self.linear.z,
        )
    }
}

impl Force {
    /// The zero wrench.
    pub fn zero() -> Self {
        Self::default()
    }
    /// Adds `o` to this wrench in place.
    pub fn add_assign(&mut self, o: &Self) {
        self.angular += o.angular;
        self.linear += o.linear;
    }
    /// As a 6-vector (moment; force).
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.angular.x,
            self.angular.y,
            self.angular.z,
            self.linear.x,
            self.linear.y,
            self.linear.z,
        )
    }
}

/// A rigid body's inertia in the world frame, about the world origin: mass m, first moment
/// h = m c and rotational inertia I_O about the origin. In this form composites are plain sums
/// and applying it to a twist needs no COM shift, which keeps CRBA and RNEA cheap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialInertia {
    /// Mass m, kg.
    pub mass: f64,
    /// First moment h = m c about the origin, kg m.
    pub first_moment: Vector3<f64>,
    /// Rotational inertia I_O about the origin, kg m².
    pub inertia_origin: Matrix3<f64>,
}

impl SpatialInertia {
    /// No mass and no inertia (the neutral element of composite sums).
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            first_moment: Vector3::zeros(),
            inertia_origin: Matrix3::zeros(),
        }
    }

    /// A body given by mass, COM and rotational inertia about the COM, all in the same frame.
    #[inline]
    pub fn from_com(mass: f64, com: &Vector3<f64>, inertia_com: &Matrix3<f64>) -> Self {
        // I_c + m (|c|² 1 − c cᵀ), entry by entry (the same roundings as the matrix expression
        // without its products by zero).
        let d = com.dot(com);
        let inertia_origin = Matrix3::from_fn(|k, l| {
            let shift = if k == l {
                d - com[k] * com[l]
            } else {
                -(com[k] * com[l])
            };
            inertia_com[(k, l)] + mass * shift
        });
        Self {
            mass,
            first_moment: com * mass,
            inertia_origin,
        }
    }

    /// The spatial inertia of `i`, in the frame `i` is expressed in.
    #[inline]
    pub fn from_inertia(i: &Inertia) -> Self {
        Self::from_com(i.mass, &i.com, &i.inertia_com)
    }

    /// Momentum (force vector) of the body moving with twist `v`:
    /// n = I_O ω + h × v_O, f = m v_O − h × ω.
    pub fn apply(&self, v: &Motion) -> Force {
        Force {
            angular: self.inertia_origin * v.angular + self.first_moment.cross(&v.linear),
            linear: v.linear * self.mass - self.first_moment.cross(&v.angular),
        }
    }

    /// Composite of two inertias in the same frame.
    #[inline]
    pub fn combined(&self, o: &Self) -> Self {
        Self {
            mass: self.mass + o.mass,
            first_moment: self.first_moment + o.first_moment,
            inertia_origin: self.inertia_origin + o.inertia_origin,
        }
    }

    /// The 6×6 matrix of [`Self::apply`], in (angular, linear) order.
    pub fn matrix(&self) -> Matrix6<f64> {
        let hx = skew(&self.first_moment);
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&self.inertia_origin);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&hx);
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-hx));
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * self.mass));
        out
    }
}

/// An articulated-body inertia (Featherstone's I^A) about a frame's origin: a symmetric 6×6
/// matrix taking motion to force, kept as its 3×3 blocks [A B; Bᵀ C] in (angular, linear) order.
/// Unlike [`SpatialInertia`] it is not the inertia of one rigid body (a rank-one update per
/// joint makes C differ from m 1 and B from \[h\]×), so all three blocks are stored.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArticulatedInertia {
    /// Angular–angular block A (symmetric), kg m².
    pub angular: Matrix3<f64>,
    /// Coupling block B: the moment per unit linear velocity, kg m.
    pub coupling: Matrix3<f64>,
    /// Linear–linear block C (symmetric), kg.
    pub linear: Matrix3<f64>,
}

impl Default for ArticulatedInertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl ArticulatedInertia {
    /// The zero inertia.
    pub fn zero() -> Self {
        Self {
            angular: Matrix3::zeros(),
            coupling: Matrix3::zeros(),
            linear: Matrix3::zeros(),
        }
    }

    /// A rigid body's inertia as an articulated one: A = I_O, B = \[h\]×, C = m 1.
    #[inline]
    pub fn from_rigid(i: &SpatialInertia) -> Self {
        Self {
            angular: i.inertia_origin,
            coupling: skew(&i.first_moment),
            linear: Matrix3::identity() * i.mass,
        }
    }

    /// The force I^A m.
    #[inline]
    pub fn apply(&self, m: &Motion) -> Force {
        Force {
            angular: self.angular * m.angular + self.coupling * m.linear,
            linear: self.coupling.tr_mul(&m.angular) + self.linear * m.linear,
        }
    }

    /// I^A − u uᵀ / d for a force vector u (the joint's share removed from an articulated
    /// inertia before it is passed to the parent).
    #[inline]
    pub fn minus_rank_one(&self, u: &Force, d: f64) -> Self {
        let (ua, ul) = (u.angular / d, u.linear / d);
        Self {
            angular: self.angular - ua * u.angular.transpose(),
            coupling: self.coupling - ua * u.linear.transpose(),
            linear: self.linear - ul * u.linear.transpose(),
        }
    }

    /// In-place sum with `o` (same frame).
    #[inline]
    pub fn add_assign(&mut self, o: &Self) {
        self.angular += o.angular;
        self.coupling += o.coupling;
        self.linear += o.linear;
    }
}

/// The cross-product matrix \[a\]× with \[a\]× b = a × b.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// 6×6 matrix of the motion cross product v × (·).
pub fn motion_cross_matrix(v: &Motion) -> Matrix6<f64> {
    let mut out = Matrix6::zeros();
    let w = skew(&v.angular);
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&skew(&v.linear));
    out
}

/// 6×6 matrix of the force cross product v ×* (·) = −(v ×)ᵀ.
pub fn force_cross_matrix(v: &Motion) -> Matrix6<f64> {
    -motion_cross_matrix(v).transpose()
}

/// 6×6 matrix X(f) with X(f) u = u ×* f, for the Coriolis factorisation.
pub fn force_cross_bar_matrix(f: &Force) -> Matrix6<f64> {
    // u ×* f = (ω × n + v × f_lin, ω × f_lin) = (−[n]× ω − [f]× v, −[f]× ω).
    let mut out = Matrix6::zeros();
    let n = skew(&f.angular);
    let fl = skew(&f.linear);
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-n));
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-fl));
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-fl));
    out
}

/// A rigid transform of a child frame in its parent: `rotation` takes child-frame vectors to the
/// parent frame and `translation` is the child origin in the parent frame. Kept as a rotation
/// matrix (not a quaternion) because the local-frame algorithms apply it many times per call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Rotation taking child-frame vectors to the parent frame.
    pub rotation: Matrix3<f64>,
    /// Child origin in the parent frame, m.
    pub translation: Vector3<f64>,
}

impl Default for Transform {
    fn default() -> Self {
        Self::identity()
    }
}

impl Transform {
    /// The identity transform (child frame = parent frame).
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// Pose of body `joint`'s frame in its parent body frame at joint value `q`: the placement
    /// followed by the joint motion, as [`crate::multibody::Joint::placement`] ∘
    /// [`crate::multibody::Joint::motion`] but without quaternions.
    #[inline]
    pub fn of_joint(joint: &Joint, q: f64) -> Self {
        let placement = &joint.placement;
        let t = placement.translation.vector;
        let axis = joint.axis.into_inner();
        // URDF origins are very often pure translations: skip the product with the identity.
        let quat = placement.rotation.quaternion();
        let pure_translation = quat.i == 0.0 && quat.j == 0.0 && quat.k == 0.0;
        match joint.kind {
            JointKind::Revolute => {
                let motion = axis_rotation(&axis, q);
                let rotation = if pure_translation {
                    motion
                } else {
                    placement.rotation.to_rotation_matrix().into_inner() * motion
                };
                Self {
                    rotation,
                    translation: t,
                }
            }
            JointKind::Prismatic => {
                if pure_translation {
                    Self {
                        rotation: Matrix3::identity(),
                        translation: t + axis * q,
                    }
                } else {
                    let rotation = placement.rotation.to_rotation_matrix().into_inner();
                    Self {
                        rotation,
                        translation: t + rotation * (axis * q),
                    }
                }
            }
        }
    }

    /// A motion given in the parent frame (about the parent origin), in the child frame (about
    /// the child origin): ω' = Eᵀ ω, v' = Eᵀ (v + ω × r).
    #[inline]
    pub fn motion_to_child(&self, m: &Motion) -> Motion {
        Motion {
            angular: self.rotation.tr_mul(&m.angular),
            linear: self
                .rotation
                .tr_mul(&(m.linear + m.angular.cross(&self.translation))),
        }
    }

    /// An articulated inertia given in the child frame, in the parent frame: X*ᵀ I X with X the
    /// parent-to-child motion transform. Rotated block by block (E A Eᵀ, E B Eᵀ, E C Eᵀ), then
    /// shifted to the parent origin with R = \[r\]×: A' = A − B R + R Bᵀ − R C R, B' = B + R C,
    /// C' = C.
    #[inline]
    pub fn articulated_to_parent(&self, i: &ArticulatedInertia) -> ArticulatedInertia {
        let e = &self.rotation;
        let a = rotate_symmetric(e, &i.angular);
        let b = e * i.coupling * e.transpose();
        let c = rotate_symmetric(e, &i.linear);
        let r = skew(&self.translation);
        let rc = r * c;
        let rbt = r * b.transpose();
        // −B R = (R Bᵀ)ᵀ because Rᵀ = −R; summing the pair keeps A' exactly symmetric.
        ArticulatedInertia {
            angular: a + rbt + rbt.transpose() - rc * r,
            coupling: b + rc,
            linear: c,
        }
    }

    /// A force given in the child frame (moment about the child origin), in the parent frame
    /// (moment about the parent origin).
    #[inline]
    pub fn force_to_parent(&self, f: &Force) -> Force {
        let linear = self.rotation * f.linear;
        Force {
            angular: self.rotation * f.angular + self.translation.cross(&linear),
            linear,
        }
    }

    /// An inertia given in the child frame (about the child origin), in the parent frame (about
    /// the parent origin): with h̃ = E h and r the child origin,
    /// h' = h̃ + m r and I' = E I Eᵀ + 2 (h̃·r) 1 − h̃ rᵀ − r h̃ᵀ + m (|r|² 1 − r rᵀ).
    #[inline]
    pub fn inertia_to_parent(&self, inertia: &SpatialInertia) -> SpatialInertia {
        let e = &self.rotation;
        let r = &self.translation;
        let m = inertia.mass;
        let h = e * inertia.first_moment;
        let rotated = rotate_symmetric(e, &inertia.inertia_origin);
        // The shift terms: d = 2 h̃·r + m |r|² on the diagonal, −(h̃_i r_j + r_i h̃_j + m r_i r_j).
        let mr = r * m;
        let d = 2.0 * h.dot(r) + mr.dot(r);
        let off = |i: usize, j: usize| -(h[i] * r[j] + r[i] * h[j] + mr[i] * r[j]);
        let i00 = rotated[(0, 0)] + d + off(0, 0);
        let i11 = rotated[(1, 1)] + d + off(1, 1);
        let i22 = rotated[(2, 2)] + d + off(2, 2);
        let i01 = rotated[(0, 1)] + off(0, 1);
        let i02 = rotated[(0, 2)] + off(0, 2);
        let i12 = rotated[(1, 2)] + off(1, 2);
        SpatialInertia {
            mass: m,
            first_moment: h + mr,
            inertia_origin: Matrix3::new(i00, i01, i02, i01, i11, i12, i02, i12, i22),
        }
    }
}

/// E S Eᵀ for a symmetric S (a rotated inertia tensor), from the upper triangle: exactly
/// symmetric, with 45 products instead of 54.
#[inline]
pub fn rotate_symmetric(e: &Matrix3<f64>, s: &Matrix3<f64>) -> Matrix3<f64> {
    let a = e * s;
    let dot =
        |i: usize, j: usize| a[(i, 0)] * e[(j, 0)] + a[(i, 1)] * e[(j, 1)] + a[(i, 2)] * e[(j, 2)];
    let (s00, s01, s02) = (dot(0, 0), dot(0, 1), dot(0, 2));
    let (s11, s12, s22) = (dot(1, 1), dot(1, 2), dot(2, 2));
    Matrix3::new(s00, s01, s02, s01, s11, s12, s02, s12, s22)
}

/// Rotation by angle `q` about the unit vector `axis` (Rodrigues' formula).
#[inline]
pub fn axis_rotation(axis: &Vector3<f64>, q: f64) -> Matrix3<f64> {
    let (s, c) = q.sin_cos();
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    let (tx, ty, tz) = (t * x, t * y, t * z);
    let (sx, sy, sz) = (s * x, s * y, s * z);
    Matrix3::new(
        tx * x + c,
        tx * y - sz,
        tx * z + sy,
        tx * y + sz,
        ty * y + c,
        ty * z - sx,
        tx * z - sy,
        ty * z + sx,
        tz * z + c,
    )
}
