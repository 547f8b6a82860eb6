//! The joint-space laws from a scene: `pd`, `pid`, `inertia_pd`, `computed_torque`,
//! `adaptive_mass`, `slotine_li` (their gains, internal models and summary facts).

use std::sync::Arc;

use nalgebra::DVector;
use serde_json::{json, Value};

use super::internal_model::{internal_dynamics, internal_robot};
use crate::config::NoConfig;
use crate::config::PerAxis;
use crate::control::adaptive::AdaptiveMass;
use crate::control::adaptive::AdaptiveMassConfig;
use crate::control::design::design_gains;
use crate::control::joint_space::PidConfig;
use crate::control::joint_space::{ComputedTorque, GravityMode, InertiaPd, JointGains, Pd, Pid};
use crate::control::slotine_li::SlotineLiConfig;
use crate::control::slotine_li::{Parameterization, SlotineLi};
use crate::control::Controller;
use crate::dynamics::regressor::{inertial_parameters, regressor_columns};
use crate::dynamics::ModelKind;
use crate::multibody::Model;
use crate::scene::{Scene, SceneError};

/// The internal model as summary facts.
pub(crate) fn model_info(scene: &Scene, kind: Option<ModelKind>) -> Value {
    let m = &scene.controller.model;
    json!({
        "kind": kind.map(ModelKind::name),
        "mass_scale": m.mass_scale,
        "length_scale": m.length_scale,
    })
}

/// Resolves a per-joint key (its full path, `controller.kp`, `controller.pid.ki`): required
/// (`None` → error naming the law).
fn per_joint(
    scene: &Scene,
    key: &str,
    value: Option<&PerAxis>,
    n: usize,
) -> Result<Vec<f64>, SceneError> {
    let law = &scene.controller.kind;
    let v = value.ok_or_else(|| {
        scene.error(
            key,
            format!("missing; kind \"{law}\" needs it (one number, or one per joint)"),
        )
    })?;
    v.resolve(n)
        .ok_or_else(|| scene.error(key, format!("expected one number or {n} (one per joint)")))
}

/// `kp` and `kd`, or `[controller.design]` (scene loading refused both, and a design for a law
/// that does not take one).
fn resolve_gains(scene: &Scene, n: usize) -> Result<JointGains, SceneError> {
    let c = &scene.controller;
    match &c.design {
        Some(spec) => {
            let d = design_gains(spec.settling_time, spec.overshoot)
                .map_err(|e| scene.error("controller.design", e.to_string()))?;
            Ok(JointGains {
                kp: vec![d.kp; n],
                kd: vec![d.kd; n],
                design: Some(d),
            })
        }
        None => Ok(JointGains {
            kp: per_joint(scene, "controller.kp", c.kp.as_ref(), n)?,
            kd: per_joint(scene, "controller.kd", c.kd.as_ref(), n)?,
            design: None,
        }),
    }
}

/// What every PD-family law starts from: its gains, its internal model, its summary facts.
struct PdFamily {
    gains: JointGains,
    dynamics: Box<dyn crate::dynamics::Dynamics>,
    info: serde_json::Map<String, Value>,
}

fn pd_family(scene: &Scene, model: &Arc<Model>) -> Result<PdFamily, SceneError> {
    let gains = resolve_gains(scene, model.dof())?;
    let dynamics = internal_dynamics(scene, model)?;
    let mut info = gains.to_info();
    info.insert("model".into(), model_info(scene, Some(dynamics.kind())));
    Ok(PdFamily {
        gains,
        dynamics,
        info,
    })
}

/// The `pd` law of the scene (also the proportional-derivative part of `pid`).
fn pd_law(scene: &Scene, model: &Arc<Model>) -> Result<Pd, SceneError> {
    let PdFamily {
        gains,
        dynamics,
        mut info,
    } = pd_family(scene, model)?;
    let gravity = scene.controller.gravity.unwrap_or(GravityMode::Model);
    info.insert(
        "gravity".into(),
        json!(match gravity {
            GravityMode::None => "none",
            GravityMode::Model => "model",
            GravityMode::Desired => "desired",
        }),
    );
    let mut pd = Pd::new(gains.kp, gains.kd, gravity, dynamics);
    pd.info = info;
    Ok(pd)
}

/// Builds `pd`: `kp`, `kd`, `gravity` (default "model").
pub fn pd(
    scene: &Scene,
    model: &Arc<Model>,
    _: Option<&NoConfig>,
) -> Result<Box<dyn Controller>, SceneError> {
    Ok(Box::new(pd_law(scene, model)?))
}

/// Builds `pid`: `pd`'s keys and `[controller.pid]` `ki` (required), `anti_windup`.
pub fn pid(
    scene: &Scene,
    model: &Arc<Model>,
    config: Option<&PidConfig>,
) -> Result<Box<dyn Controller>, SceneError> {
    let n = model.dof();
    let pd = pd_law(scene, model)?;
    let pid = config.cloned().unwrap_or_default();
    let ki = per_joint(scene, "controller.pid.ki", pid.ki.as_ref(), n)?;
    let limit = match &pid.anti_windup {
        None => vec![f64::INFINITY; n],
        Some(v) => v.resolve(n).ok_or_else(|| {
            scene.error(
                "controller.pid.anti_windup",
                format!("expected one number or {n} (one per joint)"),
            )
        })?,
    };
    Ok(Box::new(Pid::new(pd, ki, limit)))
}

/// Builds `inertia_pd`: `kp`, `kd` or `[controller.design]`.
pub fn inertia_pd(
    scene: &Scene,
    model: &Arc<Model>,
    _: Option<&NoConfig>,
) -> Result<Box<dyn Controller>, SceneError> {
    let family = pd_family(scene, model)?;
    let mut law = InertiaPd::new(family.gains.kp, family.gains.kd, family.dynamics);
    law.info = family.info;
    Ok(Box::new(law))
}

/// Builds `computed_torque`: `kp`, `kd` or `[controller.design]`.
pub fn computed_torque(
    scene: &Scene,
    model: &Arc<Model>,
    _: Option<&NoConfig>,
) -> Result<Box<dyn Controller>, SceneError> {
    let family = pd_family(scene, model)?;
    let mut law = ComputedTorque::new(family.gains.kp, family.gains.kd, family.dynamics);
    law.info = family.info;
    Ok(Box::new(law))
}

/// Builds `adaptive_mass`: gains (or `[controller.design]`), `[controller.adaptive_mass]`: `gamma` (one per link
/// with mass, or one number), `psi` = Ψ per joint (default K_d / 2, inside the SPR range (0, K_d)). The law
/// needs the model per link, so it always evaluates the generic algorithms on the URDF scaled by
/// `[controller.model]` (equal to the closed forms to 1e-12); `controller.model.kind` is not used.
pub fn adaptive_mass(
    scene: &Scene,
    model: &Arc<Model>,
    config: Option<&AdaptiveMassConfig>,
) -> Result<Box<dyn Controller>, SceneError> {
    let n = model.dof();
    let c = config.cloned().unwrap_or_default();
    let gains = resolve_gains(scene, n)?;
    let robot = internal_robot(scene, model)?;
    let links = robot.bodies.iter().filter(|b| b.inertia.mass > 0.0).count();
    let gamma = c
        .gamma
        .as_ref()
        .ok_or_else(|| {
            scene.error(
                "controller.adaptive_mass.gamma",
                format!("missing; kind \"adaptive_mass\" needs the adaptation gains Γ (one number, or one per link with mass: {links})"),
            )
        })?
        .resolve(links)
        .ok_or_else(|| {
            scene.error(
                "controller.adaptive_mass.gamma",
                format!("expected one number or {links} (one per link with mass)"),
            )
        })?;
    let psi = match &c.psi {
        Some(psi) => per_joint(scene, "controller.adaptive_mass.psi", Some(psi), n)?,
        None => gains.kd.iter().map(|kd| kd / 2.0).collect(),
    };
    for (i, (&p, &kd)) in psi.iter().zip(&gains.kd).enumerate() {
        if !(p > 0.0 && p < kd) {
            return Err(scene.error(
                "controller.adaptive_mass.psi",
                format!(
                    "Ψ of joint {i} must lie strictly between 0 and K_d = {kd} for the update law's stability argument, got {p}"
                ),
            ));
        }
    }
    let mut law = AdaptiveMass::new(gains.kp.clone(), gains.kd.clone(), gamma, psi, robot)
        .map_err(|e| scene.error("controller.adaptive_mass.gamma", e))?;
    law.info = gains.to_info();
    law.info.insert(
        "model".into(),
        model_info(scene, Some(crate::dynamics::ModelKind::Generic)),
    );
    Ok(Box::new(law))
}

/// Builds `slotine_li`: `kd`, and from `[controller.slotine_li]` `lambda` (Λ) per
/// joint, `k_theta_inv` per parameter, `theta0` optional
/// (default: the internal model's own θ). A one-revolute-joint robot takes the reduced form unless
/// `theta0` has the full form's length. The regressor is the generic one on the URDF scaled by
/// `[controller.model]`; `controller.model.kind` is not used.
pub fn slotine_li(
    scene: &Scene,
    model: &Arc<Model>,
    config: Option<&SlotineLiConfig>,
) -> Result<Box<dyn Controller>, SceneError> {
    let n = model.dof();
    let kd = per_joint(scene, "controller.kd", scene.controller.kd.as_ref(), n)?;
    let c = config.cloned().unwrap_or_default();
    let lambda = per_joint(scene, "controller.slotine_li.lambda", c.lambda.as_ref(), n)?;
    let robot = internal_robot(scene, model)?;
    let full_len = regressor_columns(&robot);
    let wants_full = c.theta0.as_ref().is_some_and(|t| t.len() == full_len);
    let (form, model_theta) = match Parameterization::reduced_for(&robot) {
        Some(reduced) if !wants_full => reduced,
        _ => {
            let theta = inertial_parameters(&robot);
            (
                Parameterization::Full {
                    robot: Box::new(robot),
                },
                theta,
            )
        }
    };
    let p = form.len();
    let theta0 = match &c.theta0 {
        None => model_theta,
        Some(t) if t.len() == p => DVector::from_column_slice(t),
        Some(t) => {
            let expected = match form {
                Parameterization::Reduced { .. } => format!("3 ([I, F, G]) or {full_len} (the full form)"),
                Parameterization::Full { .. } => format!(
                    "{p} (10 inertial parameters per link, then one friction per joint; see armlab::dynamics::regressor)"
                ),
            };
            return Err(scene.error(
                "controller.slotine_li.theta0",
                format!("expected {expected} values, got {}", t.len()),
            ));
        }
    };
    let k_theta_inv = c
        .k_theta_inv
        .as_ref()
        .ok_or_else(|| {
            scene.error(
                "controller.slotine_li.k_theta_inv",
                format!("missing; kind \"slotine_li\" needs K_θ⁻¹ (one number, or one per parameter: {p})"),
            )
        })?
        .resolve(p)
        .ok_or_else(|| {
            scene.error(
                "controller.slotine_li.k_theta_inv",
                format!("expected one number or {p} (one per parameter)"),
            )
        })?;
    let mut law = SlotineLi::new(kd, lambda, k_theta_inv, form, theta0);
    law.info
        .insert("model".into(), model_info(scene, Some(ModelKind::Generic)));
    Ok(Box::new(law))
}
