//! Kinematic singularities of the ee position: the type of an explicit singular condition (each
//! closed-form robot's conditions, where det J_v vanishes, are in its file in [`crate::analytic`],
//! with det J_v derived by hand and checked numerically in tests/kinematics.rs against the task
//! layer's `task::det_jv`), and the generic measures (manipulability, smallest singular value).

use crate::multibody::Joint;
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
    /// A condition `residual(q) = 0` on `joints`; `project(q)` moves q onto it (changing only
    /// those joints).
    pub fn new(
        description: String,
        equation: &str,
        joints: Vec<usize>,
        within_limits: bool,
        residual: impl Fn(&[f64]) -> f64 + Send + Sync + 'static,
        project: impl Fn(&[f64]) -> Vec<f64> + Send + Sync + 'static,
    ) -> Self {
        SingularCondition {
            description,
            equation: equation.to_string(),
            joints,
            within_limits,
            residual: Arc::new(residual),
            project: Arc::new(project),
        }
    }

    /// The condition's function at `q` (zero on the singular set; a factor of det J_v).
    pub fn residual(&self, q: &[f64]) -> f64 {
        (self.residual)(q)
    }
    /// A configuration on the condition near `q` (only the joints of the condition change).
    pub fn project(&self, q: &[f64]) -> Vec<f64> {
        (self.project)(q)
    }
}

/// Is some multiple of π inside the joint's [lower, upper]?
pub fn multiple_of_pi_within(j: &Joint) -> bool {
    if !j.lower.is_finite() || !j.upper.is_finite() {
        return true;
    }
    (j.upper / PI).floor() >= (j.lower / PI).ceil()
}

/// Range of sin over the joint's interval.
pub fn sin_range(j: &Joint) -> (f64, f64) {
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

/// The multiple of π nearest to x.
pub fn nearest_multiple_of_pi(x: f64) -> f64 {
    (x / PI).round() * PI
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
