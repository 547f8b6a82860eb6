//! Kinematic singularities of the ee position: where det J_v vanishes, as explicit conditions per
//! robot, and the generic measures (manipulability, smallest singular value).
//!
//! det J_v, derived by hand from the DH forward kinematics (J_v = ∂p/∂q, the task rows of the
//! geometric Jacobian) and checked numerically (against `task::det_jv`) in tests/kinematics.rs:
//! - planar2, task (x, z): p = (L1 c1 + L2 c12, L1 s1 + L2 s12) → det = L1 L2 sin q2;
//! - scara3: the quill column is (0, 0, −1) → det = −L1 L2 sin q2;
//! - rpr3: p = (s1 ρ, −c1 ρ, zc + l3 c3), ρ = l2 + d2 − l3 s3, columns (c1 ρ, s1 ρ, 0),
//!   (s1, −c1, 0), (−s1 l3 c3, c1 l3 c3, −l3 s3) → det = l3 sin θ3 (l2 + d2 − l3 sin θ3).

use super::ik::{IkError, Planar2Geometry, Rpr3Geometry, Scara3Geometry};
use crate::robot::{Joint, Model};
use nalgebra::DMatrix;
use std::f64::consts::PI;
use std::sync::Arc;

type ConditionFn = Arc<dyn Fn(&[f64]) -> f64 + Send + Sync>;
type ProjectFn = Arc<dyn Fn(&[f64]) -> Vec<f64> + Send + Sync>;

/// One family of singular configurations: `residual(q) = 0` on it.
#[derive(Clone)]
pub struct SingularCondition {
    /// What happens there, in words, with the equation.
    pub description: String,
    /// The equation alone, e.g. "sin(q2) = 0".
    pub equation: String,
    /// Joint coordinates the condition involves.
    pub joints: Vec<usize>,
    /// Whether some configuration inside the joint limits meets it.
    pub within_limits: bool,
    residual: ConditionFn,
    project: ProjectFn,
}

impl std::fmt::Debug for SingularCondition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SingularCondition")
            .field("description", &self.description)
            .field("equation", &self.equation)
            .field("joints", &self.joints)
            .field("within_limits", &self.within_limits)
            .finish()
    }
}

impl SingularCondition {
    /// The condition's function at `q` (zero on the singular set; a factor of det J_v).
    pub fn residual(&self, q: &[f64]) -> f64 {
        (self.residual)(q)
    }
    /// A configuration on the condition near `q` (only the joints of the condition change).
    pub fn project(&self, q: &[f64]) -> Vec<f64> {
        (self.project)(q)
    }
}

/// Is some multiple of π inside [lo, hi]?
fn multiple_of_pi_within(j: &Joint) -> bool {
    if !j.lower.is_finite() || !j.upper.is_finite() {
        return true;
    }
    (j.upper / PI).floor() >= (j.lower / PI).ceil()
}

/// Range of sin over the joint's interval.
fn sin_range(j: &Joint) -> (f64, f64) {
    if !j.lower.is_finite() || !j.upper.is_finite() || j.upper - j.lower >= 2.0 * PI {
        return (-1.0, 1.0);
    }
    let (mut lo, mut hi) = {
        let (a, b) = (j.lower.sin(), j.upper.sin());
        (a.min(b), a.max(b))
    };
    let contains =
        |x: f64| ((j.upper - x) / (2.0 * PI)).floor() >= ((j.lower - x) / (2.0 * PI)).ceil();
    if contains(PI / 2.0) {
        hi = 1.0;
    }
    if contains(-PI / 2.0) {
        lo = -1.0;
    }
    (lo, hi)
}

fn nearest_multiple_of_pi(x: f64) -> f64 {
    (x / PI).round() * PI
}

fn sin_q2_condition(model: &Model, what: &str) -> SingularCondition {
    SingularCondition {
        description: format!(
            "sin(q2) = 0: {what} stretched (q2 = 0, outer reach boundary) or folded (q2 = pi, inner boundary); the two links are aligned and the tip cannot move along them"
        ),
        equation: "sin(q2) = 0".into(),
        joints: vec![1],
        within_limits: multiple_of_pi_within(&model.joints[1]),
        residual: Arc::new(|q: &[f64]| q[1].sin()),
        project: Arc::new(|q: &[f64]| {
            let mut p = q.to_vec();
            p[1] = nearest_multiple_of_pi(q[1]);
            p
        }),
    }
}

fn rpr3_conditions(model: &Model, g: Rpr3Geometry) -> Vec<SingularCondition> {
    let (l2, l3) = (g.l2, g.l3);
    let slide = &model.joints[1];
    let (s_lo, s_hi) = sin_range(&model.joints[2]);
    // ρ = 0 needs d2 = l3 s3 − l2 for some reachable s3.
    let axis_within = slide.lower <= l3 * s_hi - l2 && slide.upper >= l3 * s_lo - l2;
    vec![
        SingularCondition {
            description: "sin(theta3) = 0: the last link is vertical, so theta3 and the slide d2 both move the tip horizontally along the arm".into(),
            equation: "sin(theta3) = 0".into(),
            joints: vec![2],
            within_limits: multiple_of_pi_within(&model.joints[2]),
            residual: Arc::new(|q: &[f64]| q[2].sin()),
            project: Arc::new(|q: &[f64]| {
                let mut p = q.to_vec();
                p[2] = nearest_multiple_of_pi(q[2]);
                p
            }),
        },
        SingularCondition {
            description: format!(
                "l2 + d2 - l3 sin(theta3) = 0 (l2 = {l2}, l3 = {l3}): the tip is on the theta1 axis, so theta1 moves nothing; seed 002 missed this case (its l2 + d2 + l3 cos(theta3) = 0, its theta3 being ours + 90 deg)"
            ),
            equation: "l2 + d2 - l3 sin(theta3) = 0".into(),
            joints: vec![1, 2],
            within_limits: axis_within,
            residual: Arc::new(move |q: &[f64]| l2 + q[1] - l3 * q[2].sin()),
            project: Arc::new(move |q: &[f64]| {
                let mut p = q.to_vec();
                p[1] = l3 * q[2].sin() - l2;
                p
            }),
        },
    ]
}

/// The singular conditions of armlab's robots (by `model.name`): det J_v = 0 exactly on their
/// union. Other robots: NoClosedForm (use [`manipulability`] / [`is_near_singular`] numerically).
pub fn singularities(model: &Model) -> Result<Vec<SingularCondition>, IkError> {
    match model.name.as_str() {
        "planar2" => {
            Planar2Geometry::from_model(model)?;
            Ok(vec![sin_q2_condition(model, "the arm is")])
        }
        "scara3" => {
            Scara3Geometry::from_model(model)?;
            Ok(vec![sin_q2_condition(model, "the horizontal arm is")])
        }
        "rpr3" => Ok(rpr3_conditions(model, Rpr3Geometry::from_model(model)?)),
        other => Err(IkError::NoClosedForm {
            robot: other.to_string(),
            reason: "singular conditions are derived for planar2, scara3 and rpr3".into(),
        }),
    }
}

/// det J_v in closed form (the derivation in this file's header), for armlab's robots.
pub fn det_jv_closed_form(model: &Model, q: &[f64]) -> Result<f64, IkError> {
    match model.name.as_str() {
        "planar2" => {
            let g = Planar2Geometry::from_model(model)?;
            Ok(g.l1 * g.l2 * q[1].sin())
        }
        "scara3" => {
            let g = Scara3Geometry::from_model(model)?;
            Ok(-g.l1 * g.l2 * q[1].sin())
        }
        "rpr3" => {
            let g = Rpr3Geometry::from_model(model)?;
            let s3 = q[2].sin();
            Ok(g.l3 * s3 * (g.l2 + q[1] - g.l3 * s3))
        }
        other => Err(IkError::NoClosedForm {
            robot: other.to_string(),
            reason: "det J_v is derived for planar2, scara3 and rpr3".into(),
        }),
    }
}

/// Singular values of J, largest first.
fn singular_values(j: &DMatrix<f64>) -> Vec<f64> {
    if j.is_empty() {
        return Vec::new();
    }
    let mut s: Vec<f64> = j
        .clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    s.sort_by(|a, b| b.total_cmp(a));
    s
}

/// Yoshikawa's manipulability sqrt(det(J Jᵀ)) (for a wide or square J; sqrt(det(JᵀJ)) for a tall
/// one), computed as the product of the singular values.
pub fn manipulability(j: &DMatrix<f64>) -> f64 {
    singular_values(j).iter().product()
}

/// The smallest singular value of J (0 for an empty matrix).
pub fn sigma_min(j: &DMatrix<f64>) -> f64 {
    singular_values(j).last().copied().unwrap_or(0.0)
}

/// Is J's smallest singular value below `threshold` (units of J: m/rad or m/m)?
pub fn is_near_singular(j: &DMatrix<f64>, threshold: f64) -> bool {
    sigma_min(j) < threshold
}
