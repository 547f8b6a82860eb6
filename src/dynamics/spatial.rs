//! Spatial (6-D) vectors in the world frame, referred to the world origin, as (angular, linear).
//! Motion vectors: (ω, v_O); force vectors: (n_O, f). Kept as plain pairs of 3-vectors so the hot
//! loops do no allocation and no 6×6 products.

use crate::robot::Inertia;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    pub angular: Vector3<f64>,
    pub linear: Vector3<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    pub angular: Vector3<f64>,
    pub linear: Vector3<f64>,
}

impl Motion {
    pub fn zero() -> Self {
        Self::default()
    }
    pub fn new(angular: Vector3<f64>, linear: Vector3<f64>) -> Self {
        Self { angular, linear }
    }
    pub fn scale(&self, s: f64) -> Self {
        Self::new(self.angular * s, self.linear * s)
    }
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
    pub fn zero() -> Self {
        Self::default()
    }
    pub fn add_assign(&mut self, o: &Self) {
        self.angular += o.angular;
        self.linear += o.linear;
    }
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
    pub mass: f64,
    pub first_moment: Vector3<f64>,
    pub inertia_origin: Matrix3<f64>,
}

impl SpatialInertia {
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            first_moment: Vector3::zeros(),
            inertia_origin: Matrix3::zeros(),
        }
    }

    /// A body given by mass, COM and rotational inertia about the COM, all in the same frame.
    pub fn from_com(mass: f64, com: &Vector3<f64>, inertia_com: &Matrix3<f64>) -> Self {
        Self {
            mass,
            first_moment: com * mass,
            inertia_origin: inertia_com
                + mass * (Matrix3::identity() * com.dot(com) - com * com.transpose()),
        }
    }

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

/// The cross-product matrix [a]× with [a]× b = a × b.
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
