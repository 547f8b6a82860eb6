//! [`ModelState`]: the controller's internal model evaluated at the current state, once per
//! control instant, owned by the run and borrowed by the law ([`super::ControlInput::model`]).
//!
//! It is what a law written outside armlab needs of the theory: M(q), c = C(q, q̇) q̇, g(q) of the
//! scene's `[controller.model]` (with its mass and length error), and the scene's tool in world
//! axes: its pose, its 6 × n geometric Jacobian (linear rows first), J̇ q̇, and on demand the
//! operational-space inertia Λ of the scene's task rows. Everything is preallocated; an update
//! allocates nothing.

use crate::dynamics::projection::{NotPositiveDefinite, TaskProjection};
use crate::dynamics::Dynamics;
use crate::multibody::Model;
use crate::task::{Task, TaskError, POSE_ROWS};
use nalgebra::{DMatrix, DVector, Isometry3, UnitQuaternion, Vector3, Vector6};
use std::sync::Arc;

/// What of the internal model a law reads each control instant, so that the run computes only
/// that (asked once, before the run).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ModelNeeds {
    /// M, c, g and the tool's kinematics ([`ModelState::update`]).
    pub dynamics: bool,
    /// Λ of the task rows as well ([`ModelState::compute_task_inertia`]).
    pub task_inertia: bool,
}

impl ModelNeeds {
    /// Nothing: the law keeps its own model, or needs none.
    pub const NONE: ModelNeeds = ModelNeeds {
        dynamics: false,
        task_inertia: false,
    };
    /// M, c, g, the tool's pose, J and J̇ q̇.
    pub const DYNAMICS: ModelNeeds = ModelNeeds {
        dynamics: true,
        task_inertia: false,
    };
    /// Also Λ.
    pub const ALL: ModelNeeds = ModelNeeds {
        dynamics: true,
        task_inertia: true,
    };
}

/// See the module documentation.
///
/// ```
/// use armlab::control::ModelState;
/// use armlab::dynamics::GenericDynamics;
/// use armlab::robot::{load_urdf, LoadOptions};
/// use nalgebra::Isometry3;
/// use std::sync::Arc;
///
/// let urdf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/planar2.urdf");
/// let model = Arc::new(load_urdf(&urdf, &LoadOptions::default()).unwrap());
/// let dynamics = Box::new(GenericDynamics::new(model.clone()));
/// // planar2 moves in the world's x-z plane: its task rows are x and z.
/// let mut state = ModelState::new(dynamics, model, Isometry3::identity(), &[0, 2]).unwrap();
/// state.update(&[0.3, -0.6], &[0.0, 0.0]);
/// assert_eq!(state.jacobian().shape(), (6, 2));
/// state.compute_task_inertia().unwrap();
/// assert_eq!(state.task_inertia().unwrap().shape(), (2, 2));
/// ```
pub struct ModelState {
    dynamics: Box<dyn Dynamics>,
    /// The tool, all six world rows.
    tool: Task,
    /// The rows of the world twist the task inertia is taken over.
    task_rows: Vec<usize>,
    mass: DMatrix<f64>,
    coriolis: DVector<f64>,
    gravity: DVector<f64>,
    jacobian: DMatrix<f64>,
    task_jacobian: DMatrix<f64>,
    projection: TaskProjection,
    /// Λ is current for the last update.
    has_task_inertia: bool,
}

impl ModelState {
    /// The internal model `dynamics` of a robot `model` placed at `base` in the world, with the
    /// task inertia taken over the world twist rows `task_rows` (0–2 linear, 3–5 angular,
    /// increasing). `model` gives the tool's kinematics (the internal model's lengths).
    pub fn new(
        dynamics: Box<dyn Dynamics>,
        model: Arc<Model>,
        base: Isometry3<f64>,
        task_rows: &[usize],
    ) -> Result<Self, TaskError> {
        if task_rows.windows(2).any(|w| w[0] >= w[1]) || task_rows.iter().any(|&r| r > 5) {
            return Err(TaskError::InvalidRows {
                robot: model.name.clone(),
                rows: task_rows.to_vec(),
            });
        }
        let n = model.dof();
        let m = task_rows.len();
        // The tool's kinematics and J̇ q̇; σ_min is not read.
        let tool = Task::in_world(model, &POSE_ROWS, base, 0.0)?.computing(false, true);
        Ok(Self {
            dynamics,
            tool,
            task_rows: task_rows.to_vec(),
            mass: DMatrix::zeros(n, n),
            coriolis: DVector::zeros(n),
            gravity: DVector::zeros(n),
            jacobian: DMatrix::zeros(6, n),
            task_jacobian: DMatrix::zeros(m, n),
            projection: TaskProjection::new(m, n),
            has_task_inertia: false,
        })
    }

    /// Evaluates M, c, g and the tool's kinematics at (q, q̇); Λ is then stale until
    /// [`Self::compute_task_inertia`].
    pub fn update(&mut self, q: &[f64], qd: &[f64]) {
        self.dynamics.mass_matrix(q, &mut self.mass);
        self.dynamics.coriolis_vector(q, qd, &mut self.coriolis);
        self.dynamics.gravity(q, &mut self.gravity);
        let state = self.tool.update(q, qd);
        self.jacobian.copy_from(&state.jacobian);
        self.has_task_inertia = false;
    }

    /// Λ = (J M⁻¹ Jᵀ)⁻¹ over the task rows at the last update (Khatib's for fewer rows than
    /// joints); an error where J M⁻¹ Jᵀ is singular.
    pub fn compute_task_inertia(&mut self) -> Result<(), NotPositiveDefinite> {
        if self.has_task_inertia {
            return Ok(());
        }
        for (i, &r) in self.task_rows.iter().enumerate() {
            for c in 0..self.jacobian.ncols() {
                self.task_jacobian[(i, c)] = self.jacobian[(r, c)];
            }
        }
        self.projection
            .update(&self.mass, &self.task_jacobian, 0.0)?;
        self.has_task_inertia = true;
        Ok(())
    }

    /// Λ of the last [`Self::compute_task_inertia`], if it is current.
    pub fn task_inertia(&self) -> Option<&DMatrix<f64>> {
        self.has_task_inertia.then_some(&self.projection.lambda)
    }

    /// M(q), n × n.
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.mass
    }

    /// c = C(q, q̇) q̇.
    pub fn coriolis(&self) -> &DVector<f64> {
        &self.coriolis
    }

    /// g(q).
    pub fn gravity(&self) -> &DVector<f64> {
        &self.gravity
    }

    /// Viscous friction F_v per joint (the URDF's `<dynamics damping>`).
    pub fn friction(&self) -> &[f64] {
        self.dynamics.friction()
    }

    /// The tool's 6 × n geometric Jacobian in world axes, linear rows first.
    pub fn jacobian(&self) -> &DMatrix<f64> {
        &self.jacobian
    }

    /// J̇ q̇ of the tool (world, linear first): its acceleration at q̈ = 0.
    pub fn jdot_qd(&self) -> &Vector6<f64> {
        &self.tool.state().bias
    }

    /// The tool's position in the world.
    pub fn tool_position(&self) -> &Vector3<f64> {
        &self.tool.state().x_world
    }

    /// The tool's orientation in the world.
    pub fn tool_rotation(&self) -> &UnitQuaternion<f64> {
        &self.tool.state().rotation
    }

    /// The tool's twist J q̇ (world, linear first).
    pub fn tool_twist(&self) -> &Vector6<f64> {
        &self.tool.state().twist
    }

    /// The world twist rows Λ is taken over.
    pub fn task_rows(&self) -> &[usize] {
        &self.task_rows
    }

    /// The number of joints.
    pub fn dof(&self) -> usize {
        self.mass.nrows()
    }
}

impl std::fmt::Debug for ModelState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModelState")
            .field("model", &self.dynamics.name())
            .field("task_rows", &self.task_rows)
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_support::robot;
    use crate::dynamics::GenericDynamics;

    #[test]
    fn task_inertia_inverts_the_mobility() {
        // Λ (J M⁻¹ Jᵀ) = I on the task rows: round-off of a 2 × 2 solve.
        let model = robot("planar2");
        let dynamics = Box::new(GenericDynamics::new(model.clone()));
        let mut s = ModelState::new(dynamics, model, Isometry3::identity(), &[0, 2]).unwrap();
        s.update(&[0.4, -1.1], &[0.3, 0.2]);
        assert!(s.task_inertia().is_none());
        s.compute_task_inertia().unwrap();
        let j = s.jacobian().select_rows(&[0, 2]);
        let minv = s.mass_matrix().clone().try_inverse().unwrap();
        let product = s.task_inertia().unwrap() * (&j * minv * j.transpose());
        assert!((product - DMatrix::identity(2, 2)).amax() < 1e-12);
        // The angular row about y carries the two joint rates (about −y).
        assert!((s.jacobian()[(4, 0)] + 1.0).abs() < 1e-12);
    }
}
