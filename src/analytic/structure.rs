//! Checks that a URDF [`Model`] has the structure a closed-form formula was derived for, so that a
//! closed form never silently computes the dynamics of a different robot. Every failure names the
//! file, the element and what the formula expects.

use crate::dynamics::DynamicsError;
use crate::multibody::{JointKind, Model};
use nalgebra::{Matrix3, Rotation3, Vector3};

/// Tolerance on quantities a formula takes to be exactly zero or exactly a given unit vector or
/// rotation: a deviation this small changes the dynamics by less than the 1e-12 to which the closed
/// forms reproduce the generic algorithms (lengths in metres, the robots are of metre size).
pub const STRUCTURE_TOL: f64 = 1e-12;

/// A structure checker for one model and one closed form.
pub struct Structure<'a> {
    /// The model being checked.
    pub model: &'a Model,
    robot: &'static str,
}

impl<'a> Structure<'a> {
    /// A checker of `model` against the closed form of `robot` (named in its messages).
    pub fn new(model: &'a Model, robot: &'static str) -> Self {
        Self { model, robot }
    }

    /// A mismatch error naming `element`.
    pub fn mismatch(&self, element: &str, reason: String) -> DynamicsError {
        DynamicsError::Unsupported(format!(
            "{}: {element}: {reason} (the closed-form {} model assumes this; use --model generic)",
            self.model.source.display(),
            self.robot
        ))
    }

    fn joint_element(&self, i: usize) -> String {
        format!("joint '{}'", self.model.joints[i].name)
    }

    /// The URDF's link (body) element for body `i`.
    pub fn body_element(&self, i: usize) -> String {
        format!("link '{}'", self.model.bodies[i].name)
    }

    /// The chain: joint `i` has kind `kinds[i]` and hangs from body `i − 1` (the first from the base).
    pub fn serial_chain(&self, kinds: &[JointKind]) -> Result<(), DynamicsError> {
        if self.model.dof() != kinds.len() {
            return Err(self.mismatch(
                "robot",
                format!(
                    "expected {} movable joints, found {}",
                    kinds.len(),
                    self.model.dof()
                ),
            ));
        }
        for (i, &kind) in kinds.iter().enumerate() {
            let j = &self.model.joints[i];
            if j.kind != kind {
                return Err(self.mismatch(
                    &self.joint_element(i),
                    format!(
                        "expected a {} joint, found {}",
                        kind_name(kind),
                        kind_name(j.kind)
                    ),
                ));
            }
            let parent = i.checked_sub(1);
            if j.parent != parent {
                let name = |p: Option<usize>| {
                    p.map_or("the base".to_string(), |b| {
                        format!("link '{}'", self.model.bodies[b].name)
                    })
                };
                return Err(self.mismatch(
                    &self.joint_element(i),
                    format!("expected parent {}, found {}", name(parent), name(j.parent)),
                ));
            }
        }
        Ok(())
    }

    /// Joint `i` moves along / about `axis` in its joint frame.
    pub fn axis(&self, i: usize, axis: [f64; 3]) -> Result<(), DynamicsError> {
        let got = self.model.joints[i].axis.into_inner();
        if (got - Vector3::from(axis)).amax() > STRUCTURE_TOL {
            return Err(self.mismatch(
                &self.joint_element(i),
                format!(
                    "axis must be {}, got {}",
                    fmt3(&Vector3::from(axis)),
                    fmt3(&got)
                ),
            ));
        }
        Ok(())
    }

    /// The `<origin>` rotation of joint `i` equals `expected` (`what` describes it for messages).
    pub fn rotation(
        &self,
        i: usize,
        expected: &Rotation3<f64>,
        what: &str,
    ) -> Result<(), DynamicsError> {
        let got = self.model.joints[i].placement.rotation.to_rotation_matrix();
        if (got.matrix() - expected.matrix()).amax() > STRUCTURE_TOL {
            let (r, p, y) = got.euler_angles();
            return Err(self.mismatch(
                &self.joint_element(i),
                format!("origin rotation must be {what}, got rpy ({r}, {p}, {y})"),
            ));
        }
        Ok(())
    }

    /// The `<origin>` translation of joint `i` (in the parent link frame).
    pub fn offset(&self, i: usize) -> Vector3<f64> {
        self.model.joints[i].placement.translation.vector
    }

    /// Components `zero` (0 = x, 1 = y, 2 = z) of joint `i`'s origin translation are zero.
    pub fn offset_zero(&self, i: usize, zero: &[usize]) -> Result<(), DynamicsError> {
        let t = self.offset(i);
        for &k in zero {
            if t[k].abs() > STRUCTURE_TOL {
                return Err(self.mismatch(
                    &self.joint_element(i),
                    format!("origin {} must be 0, got {}", AXES[k], t[k]),
                ));
            }
        }
        Ok(())
    }

    /// Components `zero` of body `i`'s centre of mass (body frame) are zero.
    pub fn com_zero(&self, i: usize, zero: &[usize]) -> Result<(), DynamicsError> {
        let c = self.model.bodies[i].inertia.com;
        for &k in zero {
            if c[k].abs() > STRUCTURE_TOL {
                return Err(self.mismatch(
                    &self.body_element(i),
                    format!("centre of mass {} must be 0, got {}", AXES[k], c[k]),
                ));
            }
        }
        Ok(())
    }

    /// Body `i`'s rotational inertia about its COM is diagonal in the body frame.
    pub fn inertia_diagonal(&self, i: usize) -> Result<(), DynamicsError> {
        let m: Matrix3<f64> = self.model.bodies[i].inertia.inertia_com;
        let scale = m.diagonal().amax().max(f64::MIN_POSITIVE);
        for (r, c) in [(0, 1), (0, 2), (1, 2)] {
            if m[(r, c)].abs() > STRUCTURE_TOL * scale {
                return Err(self.mismatch(
                    &self.body_element(i),
                    format!(
                        "inertia must be diagonal in the link frame, got i{}{} = {}",
                        AXES[r],
                        AXES[c],
                        m[(r, c)]
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Gravity is vertical (along −z); returns its magnitude g.
    pub fn vertical_gravity(&self) -> Result<f64, DynamicsError> {
        let g = self.model.gravity;
        if g.x.abs() > STRUCTURE_TOL || g.y.abs() > STRUCTURE_TOL || !g.z.is_finite() {
            return Err(self.mismatch("gravity", format!("must be along z, got {}", fmt3(&g))));
        }
        Ok(-g.z)
    }

    /// Viscous friction of every joint.
    pub fn friction<const N: usize>(&self) -> [f64; N] {
        std::array::from_fn(|i| self.model.joints[i].damping)
    }
}

const AXES: [&str; 3] = ["x", "y", "z"];

fn kind_name(kind: JointKind) -> &'static str {
    match kind {
        JointKind::Revolute => "revolute",
        JointKind::Prismatic => "prismatic",
    }
}

fn fmt3(v: &Vector3<f64>) -> String {
    format!("({}, {}, {})", v.x, v.y, v.z)
}
