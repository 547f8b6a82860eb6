//! A Cartesian ee reference (x, ẋ, ẍ) seen through the robot's inverse kinematics, for the
//! joint-space laws: q from the closed-form IK on one elbow branch, q̇ = J⁻¹ ẋ,
//! q̈ = J⁻¹ (ẍ − J̇ q̇), with J the rows of the ee's linear Jacobian the robot can move along
//! (planar2: x and z; see [`position_task_rows`]), from the task layer ([`crate::task`]).
//!
//! The branch is fixed at t = 0 as the one nearest q0 and followed by continuity (each instant
//! takes the solution nearest the previous one, angles unwrapped by whole turns), so the arm never
//! flips elbow mid-motion. Every control instant k·dt of the run is solved when the map is built:
//! an unreachable point or a singular Jacobian anywhere on the run is an error before the run
//! starts, and the loop only reads the table.

use super::{RefSample, Reference};
use crate::analytic::closed_form_ik;
use crate::multibody::{JointKind, Model};
use crate::task::{position_task_rows, SquareSolver, Task, TaskError, SIGMA_MIN_JOINT_MAP};
use nalgebra::{DVector, Isometry3, Vector3};
use std::f64::consts::PI;
use std::sync::{Arc, Mutex};

/// Why a Cartesian reference cannot be mapped to joints.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JointMapError {
    /// The reference is not three-dimensional.
    #[error("the reference is in {dim} coordinates; the ee position has 3 (x, y, z)")]
    Dimension {
        /// Dimension of the reference.
        dim: usize,
    },
    /// The ee moves along fewer or more axes than the robot has joints.
    #[error("robot '{robot}' moves its ee along {rows} axes with {dof} joints; mapping needs as many axes as joints")]
    NotSquare {
        /// Name of the robot.
        robot: String,
        /// Number of axes the ee moves along.
        rows: usize,
        /// Number of joints.
        dof: usize,
    },
    /// A reference point has no IK solution on the followed branch.
    #[error("at t = {t} s the point ({x:.4}, {y:.4}, {z:.4}) m: {reason}")]
    Ik {
        /// Time of the point, s.
        t: f64,
        /// x of the point, world frame, m.
        x: f64,
        /// y of the point, world frame, m.
        y: f64,
        /// z of the point, world frame, m.
        z: f64,
        /// Why the IK failed.
        reason: String,
    },
    /// The task Jacobian is singular along the followed branch.
    #[error("at t = {t} s the arm is singular on this branch (smallest singular value {sigma_min:.2e} of the task Jacobian at q = {q:?})")]
    Singular {
        /// Time of the point, s.
        t: f64,
        /// Smallest singular value of the task Jacobian, m/rad.
        sigma_min: f64,
        /// Joint configuration at that point.
        q: Vec<f64>,
    },
    /// The position task could not be set up.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// The table of joint samples would not fit in memory (or dt, duration give no step count).
    #[error("{0}")]
    TooLarge(crate::config::Issue),
}

/// The number of control periods of the table, checked against the memory budget before the
/// table is allocated (the scene bounds the step count; a direct caller may pass anything).
fn table_steps(dt: f64, duration: f64, dof: usize) -> Result<usize, JointMapError> {
    let steps = (duration / dt).round();
    if !(steps.is_finite() && steps >= 0.0 && steps <= crate::config::MEMORY_BUDGET_BYTES as f64) {
        return Err(JointMapError::TooLarge(crate::config::issue(
            "plant.duration",
            format!("expected a finite, positive duration {duration} s and step {dt} s"),
        )));
    }
    let steps = steps as usize;
    crate::config::memory_within_budget(
        "plant.duration",
        &format!(
            "the joint table of the Cartesian reference, {} samples of {dof} joints",
            steps + 1
        ),
        JointMap::table_bytes(steps, dof),
    )
    .map_err(JointMapError::TooLarge)?;
    Ok(steps)
}

/// The position task (base frame) and the LU factor of its Jacobian, reused point after point.
#[derive(Debug, Clone)]
struct Workspace {
    task: Task,
    solver: SquareSolver,
}

/// A Cartesian reference mapped to a joint reference.
pub struct JointMap {
    inner: Box<dyn Reference>,
    model: Arc<Model>,
    /// World pose of the robot's base: the reference is in the world, IK in the base frame.
    base: Isometry3<f64>,
    rows: Vec<usize>,
    dt: f64,
    /// The joint reference at every control instant k·dt, k = 0..=steps.
    table: Vec<RefSample>,
    /// For points between the solved instants.
    work: Mutex<Workspace>,
}

/// `value` moved by whole turns as close to `anchor` as possible (revolute joints only), if the
/// joint's limits allow it.
fn unwrap_near(model: &Model, q: &[f64], anchor: &[f64]) -> Vec<f64> {
    q.iter()
        .zip(anchor)
        .zip(&model.joints)
        .map(|((&v, &a), joint)| {
            if joint.kind != JointKind::Revolute {
                return v;
            }
            let moved = v + 2.0 * PI * ((a - v) / (2.0 * PI)).round();
            let inside = joint.continuous
                || !joint.lower.is_finite()
                || (moved >= joint.lower - 1e-12 && moved <= joint.upper + 1e-12);
            if inside {
                moved
            } else {
                v
            }
        })
        .collect()
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

impl JointMap {
    /// Maps `inner` (ee position in the world) for the robot `model` at `base`, starting from `q0`,
    /// solving every instant k·dt up to `duration`.
    pub fn new(
        inner: Box<dyn Reference>,
        model: Arc<Model>,
        base: Isometry3<f64>,
        q0: &[f64],
        dt: f64,
        duration: f64,
    ) -> Result<Self, JointMapError> {
        if inner.dim() != 3 {
            return Err(JointMapError::Dimension { dim: inner.dim() });
        }
        let rows = position_task_rows(&model);
        if rows.len() != model.dof() {
            return Err(JointMapError::NotSquare {
                robot: model.name.clone(),
                rows: rows.len(),
                dof: model.dof(),
            });
        }
        let mut work = Workspace {
            task: Task::new(model.clone(), &rows, None, SIGMA_MIN_JOINT_MAP)?,
            solver: SquareSolver::new(rows.len()),
        };
        let mut map = JointMap {
            work: Mutex::new(work.clone()),
            inner,
            model,
            base,
            rows,
            dt,
            table: Vec::new(),
        };
        let steps = table_steps(dt, duration, map.model.dof())?;
        let mut anchor = q0.to_vec();
        let mut table = Vec::with_capacity(steps + 1);
        for k in 0..=steps {
            let t = k as f64 * dt;
            let sample = map.solve(t, &anchor, &mut work)?;
            anchor = sample.pos.as_slice().to_vec();
            table.push(sample);
        }
        map.table = table;
        Ok(map)
    }

    /// Bytes the table of a map over `steps` control periods of a `dof`-joint robot holds.
    pub fn table_bytes(steps: usize, dof: usize) -> u64 {
        let per_sample =
            std::mem::size_of::<RefSample>() as u64 + 3 * crate::config::heap_f64s(dof);
        (steps as u64 + 1).saturating_mul(per_sample)
    }

    /// The joint sample at `t` on the branch nearest `anchor`.
    fn solve(
        &self,
        t: f64,
        anchor: &[f64],
        work: &mut Workspace,
    ) -> Result<RefSample, JointMapError> {
        let n = self.model.dof();
        let x = self.inner.sample(t);
        let to_base = self.base.inverse();
        let p = to_base * nalgebra::Point3::new(x.pos[0], x.pos[1], x.pos[2]);
        let v = to_base.rotation * Vector3::new(x.vel[0], x.vel[1], x.vel[2]);
        let a = to_base.rotation * Vector3::new(x.acc[0], x.acc[1], x.acc[2]);
        let ik_error = |reason: String| JointMapError::Ik {
            t,
            x: x.pos[0],
            y: x.pos[1],
            z: x.pos[2],
            reason,
        };
        let solutions =
            closed_form_ik(&self.model, &p.coords).map_err(|e| ik_error(e.to_string()))?;
        let q = solutions
            .iter()
            .map(|s| unwrap_near(&self.model, s, anchor))
            .min_by(|a, b| distance(a, anchor).total_cmp(&distance(b, anchor)))
            .ok_or_else(|| ik_error("no IK solution".into()))?;
        // J does not depend on q̇: evaluate at rest for J and σ_min, then at q̇ for J̇ q̇.
        let rest = vec![0.0; n];
        let state = match work.task.update_checked(&q, &rest) {
            Ok(state) => state,
            // NaN (a broken Jacobian) counts as singular.
            Err(e) => {
                return Err(JointMapError::Singular {
                    t,
                    sigma_min: e.sigma_min,
                    q,
                })
            }
        };
        let sigma_min = state.sigma_min;
        work.solver.factor(&state.jacobian);
        let pick = |w: &Vector3<f64>| DVector::from_fn(n, |r, _| w[self.rows[r]]);
        let singular = |q: &[f64]| JointMapError::Singular {
            t,
            sigma_min,
            q: q.to_vec(),
        };
        let mut qd = pick(&v);
        if !work.solver.solve_in_place(&mut qd) {
            return Err(singular(&q));
        }
        let bias = work.task.update(&q, qd.as_slice()).bias;
        let mut qdd = pick(&(a - bias.fixed_rows::<3>(0)));
        if !work.solver.solve_in_place(&mut qdd) {
            return Err(singular(&q));
        }
        Ok(RefSample {
            pos: DVector::from_vec(q),
            vel: qd,
            acc: qdd,
            orientation: None,
        })
    }

    /// The Cartesian reference being mapped.
    pub fn cartesian(&self) -> &dyn Reference {
        self.inner.as_ref()
    }
}

impl Reference for JointMap {
    fn dim(&self) -> usize {
        self.model.dof()
    }

    fn sample_into(&self, t: f64, out: &mut RefSample) {
        let last = self.table.len().saturating_sub(1);
        let k = (t / self.dt).round().clamp(0.0, last as f64) as usize;
        let on_grid = (t - k as f64 * self.dt).abs() <= 1e-9 * self.dt.max(1e-300);
        let nearest = &self.table[k];
        if on_grid {
            out.copy_from(nearest);
            return;
        }
        // Between (or past) the solved instants: solve afresh on the nearest instant's branch,
        // falling back to that instant if the point cannot be mapped.
        let solved = match self.work.lock() {
            Ok(mut work) => self.solve(t, nearest.pos.as_slice(), &mut work).ok(),
            Err(_) => None,
        };
        out.copy_from(solved.as_ref().unwrap_or(nearest));
    }

    fn end_time(&self) -> Option<f64> {
        self.inner.end_time()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::ee_position;
    use crate::multibody::Data;
    use crate::reference::CartesianLine;
    use crate::testing::robot;

    /// Seed 000's line: straight up at 0.8 m/s from θ = (30°, −60°). The mapped joints must put
    /// the ee on the line (FK), keep the starting branch (q2 < 0), and their derivatives must be
    /// the finite differences of the positions.
    #[test]
    fn planar2_line_round_trips() {
        let model = robot("planar2");
        let q0 = [30f64.to_radians(), -60f64.to_radians()];
        let mut data = Data::new(&model);
        let start = ee_position(&model, &mut data, &q0);
        let line = CartesianLine::new(
            DVector::from_column_slice(start.as_slice()),
            DVector::from_vec(vec![0.0, 0.0, 0.8]),
            1.0,
        );
        let dt = 1e-3;
        let map = JointMap::new(
            Box::new(line.clone()),
            model.clone(),
            Isometry3::identity(),
            &q0,
            dt,
            1.5,
        )
        .unwrap();
        // t = 0 is q0 itself (the branch nearest q0): IK round-off only.
        let s0 = map.sample(0.0);
        assert!(distance(s0.pos.as_slice(), &q0) < 1e-12, "{}", s0.pos);
        for k in [1, 250, 500, 999] {
            let t = k as f64 * dt;
            let s = map.sample(t);
            let x = line.sample(t);
            let p = ee_position(&model, &mut data, s.pos.as_slice());
            assert!((p - Vector3::new(x.pos[0], x.pos[1], x.pos[2])).norm() < 1e-12);
            assert!(s.pos[1] < 0.0);
            // Central differences over ±h: O(h²) error, with q''' of order 10 rad/s³ → ~1e-9.
            let h = 1e-5;
            let (a, b) = (map.sample(t - h), map.sample(t + h));
            for i in 0..2 {
                let v_fd = (b.pos[i] - a.pos[i]) / (2.0 * h);
                let a_fd = (b.vel[i] - a.vel[i]) / (2.0 * h);
                assert!(
                    (s.vel[i] - v_fd).abs() < 1e-6,
                    "t = {t}: q̇ {} vs {v_fd}",
                    s.vel[i]
                );
                assert!(
                    (s.acc[i] - a_fd).abs() < 1e-4,
                    "t = {t}: q̈ {} vs {a_fd}",
                    s.acc[i]
                );
            }
        }
        // After the line: at rest at its end.
        let s = map.sample(1.2);
        assert!(s.vel.norm() == 0.0 && s.acc.norm() == 0.0);
    }

    #[test]
    fn unreachable_line_is_an_error_naming_the_time() {
        let model = robot("planar2");
        let q0 = [30f64.to_radians(), -60f64.to_radians()];
        let line = CartesianLine::new(
            DVector::from_vec(vec![3f64.sqrt(), 0.0, 0.0]),
            DVector::from_vec(vec![0.0, 0.0, 0.8]),
            2.0,
        );
        // Reach is 2 m: z = 1 at t = 1.25 s is the boundary (singular), beyond it unreachable.
        let err = JointMap::new(Box::new(line), model, Isometry3::identity(), &q0, 1e-3, 2.0)
            .err()
            .unwrap();
        match err {
            JointMapError::Singular { t, .. } | JointMapError::Ik { t, .. } => {
                assert!((1.2..=1.26).contains(&t), "{t}")
            }
            other => panic!("{other}"),
        }
    }
}
