//! `armlab model`: everything the models say about one state, as a JSON document.

use crate::dynamics::{Dynamics, ModelKind};
use crate::kinematics::{forward_kinematics, frame_jacobian_at, frame_pose};
use crate::multibody::Model;
use nalgebra::{DMatrix, DVector};
use serde_json::{json, Value};
use std::sync::Arc;

/// Builds the requested dynamics for `model` (closed-form is recognised from the robot name),
/// through the one choice every model goes through ([`crate::assemble::dynamics_for`]).
pub fn build_dynamics(
    model: &Arc<Model>,
    kind: ModelKind,
) -> Result<Box<dyn Dynamics>, crate::assemble::ModelError> {
    crate::assemble::dynamics_for(model, Some(kind), 1.0, 1.0)
}

fn matrix_rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
        .collect()
}

/// The `armlab model --json` document at (q, q̇, q̈).
pub fn model_report(
    model: &Model,
    dynamics: &mut dyn Dynamics,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Value {
    let n = model.dof();
    let mut m = DMatrix::zeros(n, n);
    let mut c = DVector::zeros(n);
    let mut g = DVector::zeros(n);
    let mut tau = DVector::zeros(n);
    dynamics.mass_matrix(q, &mut m);
    dynamics.coriolis_vector(q, qd, &mut c);
    dynamics.gravity(q, &mut g);
    dynamics.inverse_dynamics(q, qd, qdd, &mut tau);
    let mut data = crate::multibody::Data::new(model);
    forward_kinematics(model, &mut data, q);
    let ee = frame_pose(model, &data, model.ee_frame);
    let mut jac = DMatrix::zeros(6, n);
    frame_jacobian_at(model, &data, model.ee_frame, &mut jac);
    let rot = ee.rotation.to_rotation_matrix();
    let rotation: Vec<Vec<f64>> = (0..3)
        .map(|r| (0..3).map(|k| rot[(r, k)]).collect())
        .collect();
    json!({
        "robot": model.name,
        "model": match dynamics.kind() {
            crate::dynamics::ModelKind::ClosedForm => "closed-form",
            crate::dynamics::ModelKind::Generic => "generic",
        },
        "dof": n,
        "joints": model.joint_names(),
        "ee_link": model.frames[model.ee_frame].name,
        "q": q,
        "qd": qd,
        "qdd": qdd,
        "M": matrix_rows(&m),
        "c": c.as_slice(),
        "g": g.as_slice(),
        "friction": dynamics.friction(),
        "tau": tau.as_slice(),
        "ee": {
            "position": ee.translation.vector.as_slice(),
            "rotation": rotation,
        },
        "jacobian": matrix_rows(&jac),
    })
}

/// The `armlab model --derivatives` keys: the analytic derivatives of the generic dynamics on
/// the URDF (viscous friction included) — `drnea_dq`, `drnea_dqd` at (q, q̇, q̈) and `dfd_dq`,
/// `dfd_dqd`, `dfd_dtau` at (q, q̇, τ) — each n × n as rows. An error if M(q) is not positive
/// definite (forward dynamics has no solution there).
pub fn derivatives_report(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &[f64],
) -> Result<Value, String> {
    use crate::dynamics::derivatives::{
        forward_dynamics_derivatives, rnea_derivatives, DerivativeWorkspace,
    };
    let mut data = crate::multibody::Data::new(model);
    let mut ws = DerivativeWorkspace::new(model);
    if !forward_dynamics_derivatives(model, &mut data, &mut ws, q, qd, tau) {
        return Err("expected a positive-definite mass matrix at q, got a singular one".into());
    }
    let (dfd_dq, dfd_dqd, dfd_dtau) = (
        matrix_rows(&ws.dfd_dq),
        matrix_rows(&ws.dfd_dqd),
        matrix_rows(&ws.dfd_dtau),
    );
    rnea_derivatives(model, &mut data, &mut ws, q, qd, qdd);
    Ok(json!({
        "drnea_dq": matrix_rows(&ws.drnea_dq),
        "drnea_dqd": matrix_rows(&ws.drnea_dqd),
        "dfd_dq": dfd_dq,
        "dfd_dqd": dfd_dqd,
        "dfd_dtau": dfd_dtau,
    }))
}

/// `armlab ik`: every closed-form branch for an ee position in the robot's base frame, or, for a
/// robot without closed forms, one damped-least-squares solution started at q = 0. Returns the
/// solutions and the method's name ("closed-form" or "damped-least-squares").
pub fn ik_solutions(
    model: &Model,
    target: &nalgebra::Vector3<f64>,
) -> Result<(Vec<Vec<f64>>, &'static str), crate::kinematics::ik::IkError> {
    use crate::kinematics::ik::{dls_ik, DlsOptions, IkError};
    match crate::analytic::closed_form_ik(model, target) {
        Ok(s) => Ok((s, "closed-form")),
        Err(IkError::NoClosedForm { .. }) => {
            let start = vec![0.0; model.dof()];
            let q = dls_ik(model, target, &start, &DlsOptions::default())?;
            Ok((vec![q], "damped-least-squares"))
        }
        Err(e) => Err(e),
    }
}

/// The operational-space model of the ee task at (q, q̇) for `armlab model --task`: the ee
/// position task (`pose` = false; the axes the ee moves along) or the 6-D pose task, in the
/// robot's base frame, with Λ (seed 001's B_A), μ = C_A ẋ (seed 001's C_A ẋ, the Coriolis and
/// centrifugal force in task space), p (g_A), the friction at the ee and x, ẋ. For fewer rows than
/// joints these are Khatib's (docs/interaction_control.md).
pub fn operational_space_report(
    model: &Arc<Model>,
    dynamics: &mut dyn Dynamics,
    q: &[f64],
    qd: &[f64],
    pose: bool,
) -> Result<Value, crate::dynamics::opspace::OpSpaceError> {
    use crate::dynamics::opspace::OperationalSpace;
    let mut os = if pose {
        OperationalSpace::pose(model.clone())?
    } else {
        OperationalSpace::new(model.clone())?
    };
    let terms = os.compute(dynamics, q, qd)?;
    Ok(json!({
        "task": if pose { "pose" } else { "position" },
        "rows": terms.rows,
        "frame": "base",
        "x": terms.x.as_slice(),
        "xd": terms.xd.as_slice(),
        "lambda": matrix_rows(&terms.lambda),
        "mu": terms.mu.as_slice(),
        "p": terms.p.as_slice(),
        "friction": terms.friction.as_slice(),
    }))
}
