//! The run's momentum observer (`[observer] gain`): the estimate of the external joint torque
//! (`tau_ext_hat0..`) and of the contact force on the tool in world axes (`f_hat_x/y/z`), from
//! the sensed q, q̇, the torque the plant applied and the internal model (`[controller.model]`),
//! as `control::observer` computes it. It is updated at control instants, before the law, and
//! held in between; with `controller.force_source = "observer"` the law reads f̂ as its contact
//! force (sensorless force control).
//!
//! f̂ = (J_v J_vᵀ)⁻¹ J_v r with J_v the tool's position Jacobian in world axes: the force at the
//! tool point that explains r.

use crate::control::observer::MomentumObserver;
use crate::dynamics::Dynamics;
use crate::kinematics::{forward_kinematics, frame_jacobian_at};
use crate::multibody::{Data, Model};
use nalgebra::{DMatrix, DVector, Isometry3, Vector3};
use std::sync::Arc;

/// The trace columns of the estimated external joint torques (`tau_ext_hat0..`).
pub const TAU_EXT_HAT_PREFIX: &str = "tau_ext_hat";
/// The trace columns of the estimated contact force on the tool, world axes, N.
pub const F_HAT_NAMES: [&str; 3] = ["f_hat_x", "f_hat_y", "f_hat_z"];

/// The observer, its kinematics workspace and the torque held over the current period.
pub(super) struct MomentumStage {
    observer: MomentumObserver,
    model: Arc<Model>,
    base: Isometry3<f64>,
    data: Data,
    jacobian: DMatrix<f64>,
    jv: DMatrix<f64>,
    f_base: DVector<f64>,
    /// f̂, world axes, N.
    force: Vector3<f64>,
    /// The torque the plant applies over the current control period.
    applied: Vec<f64>,
}

impl MomentumStage {
    /// An observer of gain `gain` (1/s) over `dynamics`, updated every `period` (s).
    pub(super) fn new(
        dynamics: Box<dyn Dynamics>,
        gain: f64,
        period: f64,
        model: Arc<Model>,
        base: Isometry3<f64>,
    ) -> Result<Self, crate::control::observer::ObserverError> {
        let n = model.dof();
        Ok(Self {
            observer: MomentumObserver::new(dynamics, gain, period)?,
            data: Data::new(&model),
            jacobian: DMatrix::zeros(6, n),
            jv: DMatrix::zeros(3, n),
            f_base: DVector::zeros(3),
            force: Vector3::zeros(),
            applied: vec![0.0; n],
            model,
            base,
        })
    }

    /// The columns it adds: one estimated external torque per joint, then f̂.
    pub(super) fn column_names(n: usize) -> Vec<String> {
        (0..n)
            .map(|i| format!("{TAU_EXT_HAT_PREFIX}{i}"))
            .chain(F_HAT_NAMES.iter().map(|s| s.to_string()))
            .collect()
    }

    /// At a control instant: the observer's update from the sensed state and the torque applied
    /// over the period that ends now, then f̂ at the sensed q.
    pub(super) fn update(&mut self, q: &[f64], qd: &[f64]) {
        self.observer.update(q, qd, &self.applied);
        forward_kinematics(&self.model, &mut self.data, q);
        frame_jacobian_at(
            &self.model,
            &self.data,
            self.model.ee_frame,
            &mut self.jacobian,
        );
        self.jv.copy_from(&self.jacobian.rows(0, 3));
        // The model's Jacobian is in the base's axes; f̂ is reported in the world's.
        if self.observer.force_estimate(&self.jv, &mut self.f_base) {
            self.force =
                self.base.rotation * Vector3::new(self.f_base[0], self.f_base[1], self.f_base[2]);
        }
    }

    /// The torque the plant applies from this control instant on (after the actuators).
    pub(super) fn hold(&mut self, tau: &[f64]) {
        self.applied.copy_from_slice(tau);
    }

    /// f̂, world axes, N.
    pub(super) fn force(&self) -> Vector3<f64> {
        self.force
    }

    /// Writes the columns into `extras` (from its first slot); returns how many it wrote.
    pub(super) fn fill(&self, extras: &mut [(String, f64)]) -> usize {
        let r = self.observer.residual();
        let n = r.len();
        for (slot, v) in extras.iter_mut().zip(r.iter()) {
            slot.1 = *v;
        }
        for (k, slot) in extras[n..n + 3].iter_mut().enumerate() {
            slot.1 = self.force[k];
        }
        n + 3
    }
}
