//! A control law written outside armlab, as a user would: a Cartesian spring on the tool with
//! gravity compensation, τ = g̃(q) + Jᵀ (K_P (x_d − x) − D ẋ), whose damping D is either given
//! (`kd`, one per axis, as the built-in `compliance` takes it) or designed from the task inertia
//! for a damping ratio ζ: D_i = 2 ζ √(Λ_ii K_P,i), recomputed every step as Λ(q) changes.
//!
//! It reads everything it needs of the theory from the run's internal model
//! ([`ModelState`]: g̃, the tool's world Jacobian, its position and twist, Λ), so it keeps no
//! model of its own. Shared by `examples/custom_controller.rs` and `tests/user_law.rs`.

use armlab::config::{positive, Check, LawConfig, PerAxis};
use armlab::control::{ControlError, ControlInput, Controller, ModelNeeds, ModelState};
use armlab::scene::{ReferenceSpaces, Registry, RegistryError, Scene, SceneError};
use serde::Deserialize;

/// The law's name in scene files.
pub const NAME: &str = "cartesian_spring";

/// `[controller.cartesian_spring]`: the damping design. `kp` (and `kd` when `zeta` is not
/// given) are the family keys at `[controller]` level.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CartesianSpringConfig {
    /// ζ of D_i = 2 ζ √(Λ_ii K_P,i); without it, `controller.kd` is the damping.
    pub zeta: Option<f64>,
}

impl LawConfig for CartesianSpringConfig {
    fn check(&self, at: &str) -> Check {
        match self.zeta {
            Some(z) => positive(&format!("{at}.zeta"), z),
            None => Ok(()),
        }
    }
}

/// How the damping is chosen.
#[derive(Debug, Clone, Copy)]
pub enum Damping {
    /// D per axis, N s/m.
    Given([f64; 3]),
    /// D from Λ(q) for this damping ratio.
    Ratio(f64),
}

/// See the module documentation.
pub struct CartesianSpring {
    kp: [f64; 3],
    damping: Damping,
    /// The damping of the last step, recorded as signals.
    d: [f64; 3],
}

impl CartesianSpring {
    pub fn new(kp: [f64; 3], damping: Damping) -> Self {
        let d = match damping {
            Damping::Given(d) => d,
            Damping::Ratio(_) => [0.0; 3],
        };
        Self { kp, damping, d }
    }
}

fn model<'a>(input: &ControlInput<'a>) -> Result<&'a ModelState, ControlError> {
    input.model.ok_or_else(|| ControlError::Law {
        law: NAME.into(),
        reason: "the run gave no internal model".into(),
    })
}

impl Controller for CartesianSpring {
    fn name(&self) -> &'static str {
        NAME
    }

    fn model_needs(&self) -> ModelNeeds {
        match self.damping {
            Damping::Given(_) => ModelNeeds::DYNAMICS,
            Damping::Ratio(_) => ModelNeeds::ALL,
        }
    }

    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        let m = model(input)?;
        if let Damping::Ratio(zeta) = self.damping {
            let lambda = m.task_inertia().ok_or_else(|| ControlError::Law {
                law: NAME.into(),
                reason: "no task inertia".into(),
            })?;
            for i in 0..3 {
                self.d[i] = 2.0 * zeta * (lambda[(i, i)] * self.kp[i]).sqrt();
            }
        }
        let (x, v) = (m.tool_position(), m.tool_twist());
        let x_d = &input.reference.pos;
        let mut f = [0.0; 3];
        for i in 0..3 {
            f[i] = self.kp[i] * (x_d[i] - x[i]) - self.d[i] * v[i];
        }
        // τ = Jᵀ f + g̃, the sum over the task rows in order.
        let (j, g) = (m.jacobian(), m.gravity());
        for (c, t) in tau.iter_mut().enumerate() {
            let mut sum = 0.0;
            for (r, fr) in f.iter().enumerate() {
                let term = j[(r, c)] * fr;
                sum = if r == 0 { term } else { term + sum };
            }
            *t = sum + g[c];
        }
        Ok(())
    }

    fn signal_names(&self) -> Vec<String> {
        ["damping_x", "damping_y", "damping_z"]
            .map(String::from)
            .to_vec()
    }

    fn signals(&self, out: &mut [f64]) {
        out.copy_from_slice(&self.d);
    }

    fn info(&self) -> serde_json::Map<String, serde_json::Value> {
        let mut m = serde_json::Map::new();
        m.insert(
            "law".into(),
            "tau = g(q) + J^T (K_P (x_d - x) - D xd)".into(),
        );
        m.insert("kp".into(), self.kp.to_vec().into());
        match self.damping {
            Damping::Given(d) => m.insert("kd".into(), d.to_vec().into()),
            Damping::Ratio(z) => m.insert("zeta".into(), z.into()),
        };
        m
    }
}

/// Three values from a per-axis key (one number for all, or x, y, z).
fn axes(scene: &Scene, key: &str, value: &Option<PerAxis>) -> Result<[f64; 3], SceneError> {
    let v = value
        .as_ref()
        .ok_or_else(|| scene.error(key, format!("missing; kind \"{NAME}\" needs it")))?
        .resolve(3)
        .ok_or_else(|| scene.error(key, "expected one number or 3 (x, y, z)"))?;
    Ok([v[0], v[1], v[2]])
}

/// Adds the law to `registry`: it takes `kp` and `kd` at `[controller]` level, its own
/// `[controller.cartesian_spring] zeta`, and the tool's Cartesian reference.
pub fn register(registry: &mut Registry) -> Result<&mut Registry, RegistryError> {
    registry.register::<CartesianSpringConfig>(
        NAME,
        &["kp", "kd"],
        ReferenceSpaces::CARTESIAN,
        |scene, _model, config| {
            let c = &scene.controller;
            let kp = axes(scene, "controller.kp", &c.kp)?;
            let damping = match (config.and_then(|cfg| cfg.zeta), &c.kd) {
                (Some(_), Some(_)) => {
                    return Err(scene.error(
                        "controller.kd",
                        format!("give either kd or [controller.{NAME}] zeta, not both"),
                    ))
                }
                (Some(zeta), None) => Damping::Ratio(zeta),
                (None, kd) => Damping::Given(axes(scene, "controller.kd", kd)?),
            };
            Ok(Box::new(CartesianSpring::new(kp, damping)))
        },
    )
}
