//! Operational-space motion control of the ee position (seed 001, assignments 9 and 10), and the
//! pieces the interaction laws (src/control/interaction.rs) share with it.
//!
//! The task is the ee position in WORLD axes: (x, y, z) for the 3-DoF robots, the two world axes
//! of the motion plane for planar2 (x, z). With the base at world pose (p_b, R_b), the ee is at
//! x = p_b + R_b p(q) and ẋ = J q̇ with J = S R_b J_v(q) (J_v the linear rows of the geometric
//! Jacobian, S the task's world rows). For a position the analytical Jacobian J_A equals J, and
//! J̇_A q̇ = S R_b (J̇_v q̇). Gains are diagonal, one value per task axis.
//!
//! - [`OsPdGravity`] (`os_pd_gravity`, and `compliance` against an environment):
//!   τ = g̃(q) + Jᵀ (K_P x̃ − K_D J q̇), x̃ = x_d − x.
//! - [`OsInverseDynamics`] (`os_inverse_dynamics`): τ = M̃(q) y + ñ(q, q̇),
//!   y = J⁻¹ (ẍ_d + K_D (ẋ_d − ẋ) + K_P x̃ − J̇ q̇), ñ = C̃ q̇ + g̃ + F̃_v q̇.
//!
//! Every law refuses to act at a (near) singular J: σ_min(J) < [`SINGULAR_SIGMA_MIN`] stops the
//! run with [`ControlError::Singular`] instead of commanding unbounded torques.

use super::{ControlError, ControlInput, Controller};
use crate::dynamics::{Data, Dynamics};
use crate::kinematics::analytical::position_task_rows;
use crate::kinematics::singularity::sigma_min;
use crate::kinematics::{
    forward_kinematics, frame_jacobian_at, frame_jacobian_dot_times_qd, frame_pose,
};
use crate::robot::Model;
use nalgebra::{DMatrix, DVector, Isometry3, Point3, Vector3};
use std::sync::Arc;

/// Smallest singular value of the task Jacobian (m/rad or m/m) at which the laws still act. Below
/// it |J⁻¹| exceeds 20: every m/s² of task acceleration (J̇ q̇ included, which grows with q̇²)
/// costs more than 20 rad/s² of joint acceleration, and resolved-acceleration torques grow
/// without bound towards the singularity; the transposed-Jacobian laws lose the equilibrium
/// analysis there too. For scara3 the threshold is the elbow within 14° of straight or 6° of
/// folded: the tool keeps its reach annulus except r > 0.893 m and r < 0.109 m (of 0.1 … 0.9 m).
pub const SINGULAR_SIGMA_MIN: f64 = 0.05;

/// Why the ee position task cannot be set up for a robot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TaskError {
    #[error("robot '{robot}': the ee position moves along {task} axes but the robot has {dof} joints; the operational-space laws need a square task Jacobian")]
    NotSquare {
        robot: String,
        task: usize,
        dof: usize,
    },
    #[error("robot '{robot}': with this base orientation the arm's plane of motion is not spanned by world axes; the planar operational-space task needs the base rotated by multiples of 90° about the plane's normal")]
    TiltedPlane { robot: String },
}

/// Kinematic state of the task at one instant, in world axes.
#[derive(Debug, Clone)]
pub struct TaskState {
    /// ee position (all three world axes).
    pub x_world: Vector3<f64>,
    /// ee velocity (all three world axes).
    pub xd_world: Vector3<f64>,
    /// ee position along the task axes.
    pub x: DVector<f64>,
    /// ẋ = J q̇ along the task axes.
    pub xd: DVector<f64>,
    /// J (m × n), task rows of S R_b J_v.
    pub jacobian: DMatrix<f64>,
    /// J̇ q̇ along the task axes.
    pub jdot_qd: DVector<f64>,
    pub sigma_min: f64,
}

/// The ee position task of one robot placed at `base` in the world.
#[derive(Debug, Clone)]
pub struct EeTask {
    model: Arc<Model>,
    data: Data,
    base: Isometry3<f64>,
    rows: Vec<usize>,
    jac6: DMatrix<f64>,
}

impl EeTask {
    /// The task of `model` (the controller's kinematic model) with its root at `base`.
    pub fn new(model: Arc<Model>, base: Isometry3<f64>) -> Result<Self, TaskError> {
        let n = model.dof();
        let base_rows = position_task_rows(&model);
        if base_rows.len() != n {
            return Err(TaskError::NotSquare {
                robot: model.name.clone(),
                task: base_rows.len(),
                dof: n,
            });
        }
        let rows = if base_rows.len() == 3 {
            vec![0, 1, 2]
        } else {
            // Each base axis of the motion plane must land on a world axis.
            let r = base.rotation.to_rotation_matrix();
            let mut rows = Vec::with_capacity(base_rows.len());
            for &b in &base_rows {
                let w = r.matrix().column(b);
                match (0..3).find(|&i| w[i].abs() > 1.0 - 1e-9) {
                    Some(i) => rows.push(i),
                    None => {
                        return Err(TaskError::TiltedPlane {
                            robot: model.name.clone(),
                        })
                    }
                }
            }
            rows.sort_unstable();
            rows
        };
        Ok(Self {
            data: Data::new(&model),
            jac6: DMatrix::zeros(6, n),
            model,
            base,
            rows,
        })
    }

    /// World axes of the task (0 = x, 1 = y, 2 = z), increasing.
    pub fn rows(&self) -> &[usize] {
        &self.rows
    }

    pub fn dim(&self) -> usize {
        self.rows.len()
    }

    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The task components of a world vector.
    pub fn select(&self, v: &Vector3<f64>) -> DVector<f64> {
        DVector::from_iterator(self.rows.len(), self.rows.iter().map(|&r| v[r]))
    }

    /// A reference vector (3 world components, or already one per task axis) along the task axes.
    pub fn reference(&self, v: &DVector<f64>) -> Result<DVector<f64>, ControlError> {
        match v.len() {
            3 => Ok(self.select(&Vector3::new(v[0], v[1], v[2]))),
            m if m == self.dim() => Ok(v.clone()),
            m => Err(ControlError::Config(format!(
                "the Cartesian reference has {m} values, the ee task {} (world axes {:?})",
                self.dim(),
                self.rows
            ))),
        }
    }

    /// The desired position, velocity and acceleration along the task axes, from the reference.
    pub fn desired(&self, input: &ControlInput) -> Result<Desired, ControlError> {
        let r = input.reference;
        Ok((
            self.reference(&r.pos)?,
            self.reference(&r.vel)?,
            self.reference(&r.acc)?,
        ))
    }

    /// x, ẋ, J, J̇ q̇ at (q, q̇), with σ_min(J); no singularity check (see [`Self::checked`]).
    pub fn eval(&mut self, q: &[f64], qd: &[f64]) -> TaskState {
        let model = &*self.model;
        let n = model.dof();
        forward_kinematics(model, &mut self.data, q);
        frame_jacobian_at(model, &self.data, model.ee_frame, &mut self.jac6);
        let p = frame_pose(model, &self.data, model.ee_frame)
            .translation
            .vector;
        let x_world = (self.base * Point3::from(p)).coords;
        let r = self.base.rotation.to_rotation_matrix();
        let jv = r.matrix() * self.jac6.fixed_rows::<3>(0);
        let jacobian = DMatrix::from_fn(self.rows.len(), n, |i, c| jv[(self.rows[i], c)]);
        let qd_v = DVector::from_column_slice(qd);
        let xd_world: Vector3<f64> = &jv * &qd_v;
        let jdq6 = frame_jacobian_dot_times_qd(model, &mut self.data, q, qd, model.ee_frame);
        let jdq = r * Vector3::new(jdq6[0], jdq6[1], jdq6[2]);
        TaskState {
            x: self.select(&x_world),
            xd: self.select(&xd_world),
            x_world,
            xd_world,
            sigma_min: sigma_min(&jacobian),
            jacobian,
            jdot_qd: self.select(&jdq),
        }
    }

    /// [`Self::eval`], refusing a (near) singular J with [`ControlError::Singular`].
    pub fn checked(
        &mut self,
        law: &str,
        t: f64,
        q: &[f64],
        qd: &[f64],
    ) -> Result<TaskState, ControlError> {
        let state = self.eval(q, qd);
        if state.sigma_min.is_nan() || state.sigma_min < SINGULAR_SIGMA_MIN {
            return Err(ControlError::Singular {
                t,
                sigma_min: state.sigma_min,
                what: format!(
                    "{law} stops: the ee position Jacobian is below the threshold {SINGULAR_SIGMA_MIN} m/rad at q = {q:?}"
                ),
            });
        }
        Ok(state)
    }
}

/// τ = M̃ y + ñ with y = J⁻¹ (a − J̇ q̇): the joint torque that gives the ee the task acceleration
/// `a` under the internal model (the inverse-dynamics realisation every law but the PD shares).
/// `compensate`: a task force, on the robot, to cancel (τ −= Jᵀ f), or None.
pub fn resolved_torque(
    dynamics: &mut dyn Dynamics,
    state: &TaskState,
    input: &ControlInput,
    a: &DVector<f64>,
    compensate: Option<&DVector<f64>>,
    tau: &mut [f64],
) -> Result<(), ControlError> {
    let (q, qd, t) = (&input.sensors.q, &input.sensors.qd, input.t);
    let rhs = a - &state.jdot_qd;
    let y = state
        .jacobian
        .clone()
        .lu()
        .solve(&rhs)
        .ok_or_else(|| ControlError::Singular {
            t,
            sigma_min: state.sigma_min,
            what: "the ee position Jacobian cannot be inverted".into(),
        })?;
    let mut out = DVector::zeros(q.len());
    dynamics.inverse_dynamics(q, qd, y.as_slice(), &mut out);
    if let Some(f) = compensate {
        out -= state.jacobian.transpose() * f;
    }
    tau.copy_from_slice(out.as_slice());
    Ok(())
}

/// Component-wise product of two task vectors (diagonal gain times error).
pub(crate) fn diag(gain: &DVector<f64>, v: &DVector<f64>) -> DVector<f64> {
    gain.component_mul(v)
}

/// x_d, ẋ_d, ẍ_d along the task axes.
pub type Desired = (DVector<f64>, DVector<f64>, DVector<f64>);

pub(super) fn gains_info(
    map: &mut serde_json::Map<String, serde_json::Value>,
    key: &str,
    v: &DVector<f64>,
) {
    map.insert(key.into(), serde_json::Value::from(v.as_slice().to_vec()));
}

/// `os_pd_gravity` / `compliance`: τ = g̃(q) + Jᵀ (K_P x̃ − K_D J q̇).
pub struct OsPdGravity {
    name: &'static str,
    task: EeTask,
    /// None: no gravity compensation (`controller.gravity = "none"`).
    dynamics: Option<Box<dyn Dynamics>>,
    kp: DVector<f64>,
    kd: DVector<f64>,
    g: DVector<f64>,
}

impl OsPdGravity {
    /// `name` is the scene kind ("os_pd_gravity" or "compliance"); gains per task axis.
    pub fn new(
        name: &'static str,
        task: EeTask,
        dynamics: Option<Box<dyn Dynamics>>,
        kp: DVector<f64>,
        kd: DVector<f64>,
    ) -> Self {
        let n = task.model().dof();
        Self {
            name,
            task,
            dynamics,
            kp,
            kd,
            g: DVector::zeros(n),
        }
    }
}

impl Controller for OsPdGravity {
    fn name(&self) -> &'static str {
        self.name
    }

    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        let s = input.sensors;
        let state = self.task.checked(self.name, input.t, s.q, s.qd)?;
        let x_d = self.task.reference(&input.reference.pos)?;
        let f = diag(&self.kp, &(x_d - &state.x)) - diag(&self.kd, &state.xd);
        let mut out = state.jacobian.transpose() * f;
        if let Some(d) = self.dynamics.as_deref_mut() {
            d.gravity(s.q, &mut self.g);
            out += &self.g;
        }
        tau.copy_from_slice(out.as_slice());
        Ok(())
    }

    fn info(&self) -> serde_json::Map<String, serde_json::Value> {
        let mut m = serde_json::Map::new();
        m.insert(
            "law".into(),
            "tau = g(q) + J^T (K_P (x_d - x) - K_D J qd)".into(),
        );
        m.insert(
            "task_axes".into(),
            serde_json::Value::from(self.task.rows().to_vec()),
        );
        gains_info(&mut m, "kp", &self.kp);
        gains_info(&mut m, "kd", &self.kd);
        m.insert(
            "gravity_compensation".into(),
            self.dynamics.is_some().into(),
        );
        m
    }
}

/// `os_inverse_dynamics`: τ = M̃ y + ñ, y = J⁻¹ (ẍ_d + K_D (ẋ_d − ẋ) + K_P x̃ − J̇ q̇).
pub struct OsInverseDynamics {
    task: EeTask,
    dynamics: Box<dyn Dynamics>,
    kp: DVector<f64>,
    kd: DVector<f64>,
}

impl OsInverseDynamics {
    pub fn new(
        task: EeTask,
        dynamics: Box<dyn Dynamics>,
        kp: DVector<f64>,
        kd: DVector<f64>,
    ) -> Self {
        Self {
            task,
            dynamics,
            kp,
            kd,
        }
    }
}

impl Controller for OsInverseDynamics {
    fn name(&self) -> &'static str {
        "os_inverse_dynamics"
    }

    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        let s = input.sensors;
        let state = self.task.checked(self.name(), input.t, s.q, s.qd)?;
        let (x_d, v_d, a_d) = self.task.desired(input)?;
        let a = a_d + diag(&self.kd, &(v_d - &state.xd)) + diag(&self.kp, &(x_d - &state.x));
        resolved_torque(self.dynamics.as_mut(), &state, input, &a, None, tau)
    }

    fn info(&self) -> serde_json::Map<String, serde_json::Value> {
        let mut m = serde_json::Map::new();
        m.insert(
            "law".into(),
            "tau = M y + n, y = J^-1 (xdd_d + K_D (xd_d - xd) + K_P (x_d - x) - Jdot qd)".into(),
        );
        m.insert(
            "task_axes".into(),
            serde_json::Value::from(self.task.rows().to_vec()),
        );
        gains_info(&mut m, "kp", &self.kp);
        gains_info(&mut m, "kd", &self.kd);
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_support::{robot, sensors};
    use crate::dynamics::opspace::OperationalSpace;
    use crate::dynamics::GenericDynamics;

    use crate::reference::RefSample;

    #[test]
    fn task_axes_and_world_jacobian() {
        let scara = robot("scara3");
        let base = Isometry3::translation(0.1, -0.2, 0.05);
        let mut task = EeTask::new(scara.clone(), base).unwrap();
        assert_eq!(task.rows(), &[0, 1, 2]);
        let (q, qd) = ([0.3, 1.1, 0.2], [0.4, -0.7, 0.1]);
        let s = task.eval(&q, &qd);
        let mut data = Data::new(&scara);
        let p = crate::kinematics::ee_position(&scara, &mut data, &q);
        // Same FK, shifted by the base: rounding only.
        assert!((s.x_world - (p + Vector3::new(0.1, -0.2, 0.05))).norm() < 1e-15);
        // J q̇ against a central difference of x along q̇ (h = 1e-6: error ~h² plus 1e-10 rounding).
        let h = 1e-6;
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
        let fd = (task.eval(&qp, &qd).x - task.eval(&qm, &qd).x) / (2.0 * h);
        assert!((&fd - &s.xd).norm() < 1e-8, "{fd} vs {}", s.xd);

        let planar = robot("planar2");
        let task = EeTask::new(planar.clone(), Isometry3::identity()).unwrap();
        assert_eq!(task.rows(), &[0, 2]);
        // Tilting planar2's plane out of the world axes is refused.
        let tilted = Isometry3::rotation(Vector3::new(0.0, 0.0, 0.3));
        assert!(matches!(
            EeTask::new(planar, tilted),
            Err(TaskError::TiltedPlane { .. })
        ));
        assert!(matches!(
            EeTask::new(robot("pendulum1"), Isometry3::identity()),
            Err(TaskError::NotSquare { .. })
        ));
    }

    #[test]
    fn pd_gravity_at_target_and_rest_is_pure_gravity() {
        let m = robot("scara3");
        let task = EeTask::new(m.clone(), Isometry3::identity()).unwrap();
        let dynamics = Box::new(GenericDynamics::new(m.clone()));
        let kp = DVector::from_vec(vec![100.0, 200.0, 300.0]);
        let kd = DVector::from_vec(vec![10.0, 20.0, 30.0]);
        let mut c = OsPdGravity::new("os_pd_gravity", task, Some(dynamics), kp, kd);
        let q = [0.2, 1.0, 0.3];
        let mut probe = EeTask::new(m.clone(), Isometry3::identity()).unwrap();
        let x = probe.eval(&q, &[0.0; 3]).x;
        let reference = RefSample::at_rest(&x);
        let s = sensors(&q, &[0.0; 3]);
        let mut tau = [0.0; 3];
        let input = ControlInput {
            t: 0.0,
            dt: 1e-3,
            sensors: &s,
            reference: &reference,
        };
        c.compute(&input, &mut tau).unwrap();
        // At the target and at rest only g̃ remains: scara3's g = (0, 0, −m3 g) = −0.981 N.
        assert!(tau[0].abs() < 1e-12 && tau[1].abs() < 1e-12, "{tau:?}");
        assert!((tau[2] + 0.981).abs() < 1e-12, "{tau:?}");

        // 1 cm below the target in z: the quill (−z axis) is pushed up by K_P,z · 0.01 = 3 N.
        let mut above = x.clone();
        above[2] += 0.01;
        let reference = RefSample::at_rest(&above);
        let input = ControlInput {
            t: 0.0,
            dt: 1e-3,
            sensors: &s,
            reference: &reference,
        };
        c.compute(&input, &mut tau).unwrap();
        assert!((tau[2] - (-0.981 - 3.0)).abs() < 1e-9, "{tau:?}");
    }

    #[test]
    fn inverse_dynamics_equals_the_operational_space_model() {
        // τ = M y + n with y = J⁻¹(a − J̇q̇) must equal Jᵀ(Λ a + μ + p) of the operational-space
        // model (identity base, so world and base axes agree), for planar2 and scara3.
        for (name, q, qd) in [
            ("scara3", vec![0.3, 1.2, 0.25], vec![0.5, -0.3, 0.2]),
            ("planar2", vec![0.4, -0.9], vec![0.7, 0.2]),
        ] {
            let m = robot(name);
            let task = EeTask::new(m.clone(), Isometry3::identity()).unwrap();
            let dim = task.dim();
            let kp = DVector::from_element(dim, 50.0);
            let kd = DVector::from_element(dim, 7.0);
            let mut c = OsInverseDynamics::new(
                task,
                Box::new(GenericDynamics::new(m.clone())),
                kp.clone(),
                kd.clone(),
            );
            let mut probe = EeTask::new(m.clone(), Isometry3::identity()).unwrap();
            let st = probe.eval(&q, &qd);
            let x_d = &st.x + DVector::from_element(dim, 0.01);
            let v_d = DVector::from_element(dim, 0.1);
            let a_d = DVector::from_element(dim, -0.5);
            let reference = RefSample {
                pos: x_d.clone(),
                vel: v_d.clone(),
                acc: a_d.clone(),
            };
            let s = sensors(&q, &qd);
            let mut tau = vec![0.0; m.dof()];
            let input = ControlInput {
                t: 0.0,
                dt: 1e-3,
                sensors: &s,
                reference: &reference,
            };
            c.compute(&input, &mut tau).unwrap();

            let a = a_d + kd.component_mul(&(v_d - &st.xd)) + kp.component_mul(&(x_d - &st.x));
            let mut os = OperationalSpace::new(m.clone()).unwrap();
            let mut dynamics = GenericDynamics::new(m.clone());
            let terms = os.compute(&mut dynamics, &q, &qd).unwrap();
            let want = terms.joint_torque(&a);
            // Two algebraically equal routes through SPD solves of O(1) matrices: 1e-10.
            let err = (DVector::from_vec(tau.clone()) - &want).amax();
            assert!(err < 1e-10, "{name}: {tau:?} vs {want}");
        }
    }

    #[test]
    fn singular_configuration_stops_with_an_error() {
        let m = robot("scara3");
        let task = EeTask::new(m.clone(), Isometry3::identity()).unwrap();
        let mut c = OsInverseDynamics::new(
            task,
            Box::new(GenericDynamics::new(m.clone())),
            DVector::from_element(3, 100.0),
            DVector::from_element(3, 20.0),
        );
        // q2 = 0: arm stretched out, det J_v = −l1 l2 sin q2 = 0.
        let s = sensors(&[0.0, 0.0, 0.3], &[0.0; 3]);
        let reference = RefSample::at_rest(&DVector::from_vec(vec![0.8, 0.1, 0.4]));
        let mut tau = [7.0; 3];
        let input = ControlInput {
            t: 0.25,
            dt: 1e-3,
            sensors: &s,
            reference: &reference,
        };
        match c.compute(&input, &mut tau) {
            Err(ControlError::Singular { t, sigma_min, .. }) => {
                assert_eq!(t, 0.25);
                assert!(sigma_min < 1e-12);
            }
            other => panic!("expected Singular, got {other:?}"),
        }
        // Near singular (sin q2 = 0.1 → σ_min ≈ 0.02): refused as well.
        let s = sensors(&[0.0, 0.1, 0.3], &[0.0; 3]);
        let input = ControlInput {
            t: 0.0,
            dt: 1e-3,
            sensors: &s,
            reference: &reference,
        };
        assert!(matches!(
            c.compute(&input, &mut tau),
            Err(ControlError::Singular { .. })
        ));
    }
}
