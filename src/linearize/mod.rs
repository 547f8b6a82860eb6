//! The linearised closed loop of a scene: plant + law + spring plates (+ the law's filter,
//! integrator and virtual-dynamics states, + the sensors' whole-period delays) about an operating
//! point, as a continuous state matrix A and as the sampled-data map Φ over one control period,
//! with their eigenvalues as modes (`armlab linearize`).
//!
//! What is linearised:
//! - the plant: the analytic plant's right-hand side (the scene's `plant.model`, or
//!   [`LinearizeOptions::plant`], with the drives' armature), its rigid-body part by the analytic
//!   RNEA derivatives, the plates' force by central differences, the regularised Coulomb
//!   friction analytically ([`CONTACT_STEP`] for the differences' step and error);
//! - the law: central differences of its `compute` over the sensed q, q̇, contact force and its
//!   states (step and error bound at [`LAW_STEP`]). Its states are what
//!   `Controller::state` exposes; a law that keeps a memory it does not expose, asks the run for
//!   its internal model, or reads a force other than the contact sensor's is refused
//!   ([`LinearizeError::NotLinearizable`]), as is a scene with the passivity controller on (the
//!   observer alone changes no torque);
//! - the sensors: a whole-period delay of d on a channel adds d copies of that channel (the
//!   values of the past d control instants) to Φ's state; a differentiated velocity adds the
//!   previous sensed q. Noise, bias and quantisation are left out (the loop is linearised about
//!   the noise-free signal);
//! - the actuators: a torque beyond `robot.actuators.effort_limit` is applied at the limit and
//!   does not move with the state (such joints are listed in [`OperatingState::saturated`]).
//!
//! Φ is the loop the run executes: at instant k the law reads the (delayed) sensors and its
//! states, its torque is held for the period T = `plant.control_period` (zero-order hold,
//! Φ_p = e^{A_p T}, Γ = ∫₀ᵀ e^{A_p s} ds B_p from one exponential of the augmented matrix) and the
//! law's states step once. A exists only without delays (a delayed loop is sampled-only): its law
//! state rates are (z'(δ) − z)/δ of one law step of length δ, Richardson-extrapolated from
//! δ = [`RATE_STEP`] and δ/2 (error O(δ²) of the law's discretisation, plus rounding
//! ε |z| / (h δ) ≈ 4e-5 |z| in the rate's Jacobian).
//!
//! A law state that feeds nothing (neither the torque nor another state: a filtered force
//! component the law does not use), or that nothing moves and that keeps its value (the force
//! loop's integral at K_I = 0: a constant of the law), is dropped from both matrices and listed
//! in [`Linearization::dropped_states`]: its own eigenvalue (1 for such an integral) says
//! nothing about the loop's stability.
//!
//! The equilibrium ([`OperatingPoint::Equilibrium`]) is the state where q̇ = 0, q̈ = 0 and the
//! law's states are fixed, for a reference that holds still over the run's last quarter (its
//! value at the run's end is the one held): Newton's method on those equations
//! from the scene's start, and if that fails from the analytic run's final state. Unstable
//! equilibria are returned too (their modes say so); a moving reference or no rest state is
//! [`LinearizeError::NoEquilibrium`].

mod equilibrium;
mod json;
mod law;
mod modes;
mod plant;

pub use law::LAW_STEP;
pub use modes::{eigenvalues, Mode};
pub use plant::CONTACT_STEP;

use nalgebra::{DMatrix, Vector3};
use std::collections::VecDeque;

use crate::assemble::model::with_armature;
use crate::assemble::{
    analytic_walls, build_controller, build_controller_reference, dynamics_for, prepare, BuildError,
};
use crate::dynamics::ModelKind;
use crate::reference::{RefSample, Reference};
use crate::run::RunBuilder;
use crate::scene::{ForceSource, ObjectConfig, PlantKind, Scene, SceneError, VelocitySource};
use law::{LawFailure, LawModel};
use plant::PlantModel;

/// δ of the continuous law-state rates (s): the first of the two law steps
/// [`Linearization::a`]'s Richardson extrapolation uses.
pub const RATE_STEP: f64 = 1e-5;

/// Where the loop is linearised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OperatingPoint {
    /// The closed loop's rest state for the scene's hold reference (`--at equilibrium`).
    Equilibrium,
    /// The analytic run's state at this time, s (`--t T`; the first control instant at or after it),
    /// with the law's states and the sensors' past values as the run left them.
    Time(f64),
}

/// What [`linearize`] linearises about and with which plant model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearizeOptions {
    /// The operating point.
    pub at: OperatingPoint,
    /// The analytic plant's model (closed form or generic; `None`: the scene's `plant.model`,
    /// i.e. the closed form where one exists). Whatever it is, the rigid-body derivatives are
    /// the URDF's generic ones (the same equations), its mass matrix (armature included) the
    /// model's own.
    pub plant: Option<ModelKind>,
}

impl Default for LinearizeOptions {
    fn default() -> Self {
        Self {
            at: OperatingPoint::Equilibrium,
            plant: None,
        }
    }
}

/// The state the loop was linearised about.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OperatingState {
    /// "equilibrium" or "time".
    pub kind: &'static str,
    /// The time of the state (the control instant), s; at an equilibrium the run's end, where
    /// the reference is sampled.
    pub t: f64,
    /// Joint positions.
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qd: Vec<f64>,
    /// The law's states (all of them, dropped ones included), in [`crate::control::Controller::state`] order.
    pub law_state: Vec<f64>,
    /// The law's torque at the state (as the law asks it; see `saturated`).
    pub tau: Vec<f64>,
    /// The joints whose drive saturates there (`robot.actuators.effort_limit`): they apply their
    /// limit, which does not move with the state.
    pub saturated: Vec<usize>,
    /// The contact force on the robot, world, N.
    pub force: [f64; 3],
}

/// The linearised loop.
#[derive(Debug, Clone)]
pub struct Linearization {
    /// Names of Φ's states: `q0..`, `qd0..`, the law's states, then the sensors' past values
    /// (`q0@k-1`, `qd0@k-2`, `f_z@k-1`, ...). A's states are the first of them (without the
    /// sensors' past values).
    pub state_names: Vec<String>,
    /// The continuous-time state matrix, when the loop has one (no sensor delay, no
    /// differentiated velocity).
    pub a: Option<DMatrix<f64>>,
    /// The eigenvalues of `a` as modes (empty without `a`), by decreasing real part.
    pub modes: Vec<Mode>,
    /// The control period T, s.
    pub period: f64,
    /// The sampled-data loop over one control period.
    pub phi: DMatrix<f64>,
    /// The eigenvalues z of `phi` as modes (s = ln z / T), by decreasing real part.
    pub sampled_modes: Vec<Mode>,
    /// Whether the loop that runs is stable: every |z| < 1 when `sampled`, every Re s < 0
    /// otherwise.
    pub stable: bool,
    /// The largest |z| when `sampled`, else the largest Re s: the number a stability map colours.
    pub margin: f64,
    /// Which loop `stable` and `margin` describe: the sampled one (always, for a scene: every
    /// run holds its torque over T > 0).
    pub sampled: bool,
    /// The continuous loop's verdict (every Re s < 0), when it has one.
    pub continuous_stable: Option<bool>,
    /// The continuous loop's largest Re s, when it has one.
    pub continuous_margin: Option<f64>,
    /// The law's states that feed nothing, left out of `a` and `phi`.
    pub dropped_states: Vec<String>,
    /// The state linearised about.
    pub operating_point: OperatingState,
}

/// Why a scene could not be linearised.
#[derive(Debug, thiserror::Error)]
pub enum LinearizeError {
    /// The scene or its files are wrong (exit code 2).
    #[error(transparent)]
    BadInput(SceneError),
    /// The loop has no equilibrium to linearise about: a moving reference, or no rest state
    /// (exit code 2, one line naming the scene).
    #[error(transparent)]
    NoEquilibrium(SceneError),
    /// The law (or where it reads its force) cannot be linearised (exit code 2).
    #[error(transparent)]
    NotLinearizable(SceneError),
    /// Something else failed (exit code 1).
    #[error("{0}")]
    Failed(String),
}

impl LinearizeError {
    /// True for the errors of bad input (exit code 2): everything but [`LinearizeError::Failed`].
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, LinearizeError::Failed(_))
    }
}

impl From<BuildError> for LinearizeError {
    fn from(e: BuildError) -> Self {
        match e {
            BuildError::BadInput(s) => LinearizeError::BadInput(s),
            BuildError::Failed(s) => LinearizeError::Failed(s),
        }
    }
}

impl From<crate::run::RunError> for LinearizeError {
    fn from(e: crate::run::RunError) -> Self {
        match e {
            crate::run::RunError::BadInput(s) => LinearizeError::BadInput(s),
            crate::run::RunError::Failed(s) => LinearizeError::Failed(s),
        }
    }
}

/// The sensors' whole-period delays and the velocity's source, as Φ's state needs them.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Delays {
    q: usize,
    qd: usize,
    force: usize,
    /// q̇ is the backward difference of the sensed q.
    differentiated: bool,
}

impl Delays {
    fn of(scene: &Scene) -> Self {
        let d = |c: &Option<crate::scene::ChannelConfig>| {
            c.as_ref().and_then(|c| c.delay).map_or(0, |d| d as usize)
        };
        let differentiated = scene
            .sensors
            .qd
            .as_ref()
            .is_some_and(|c| c.source == Some(VelocitySource::Differentiated));
        Delays {
            q: d(&scene.sensors.q),
            qd: if differentiated {
                0
            } else {
                d(&scene.sensors.qd)
            },
            force: d(&scene.sensors.force),
            differentiated,
        }
    }

    /// Past q values Φ keeps: the delay's, plus the one before the sensed q for a differentiated q̇.
    fn q_slots(&self) -> usize {
        self.q + usize::from(self.differentiated)
    }

    /// True when the loop has a continuous-time counterpart.
    fn continuous(&self) -> bool {
        self.q_slots() == 0 && self.qd == 0 && self.force == 0
    }

    /// The most past values of any channel.
    fn longest(&self) -> usize {
        self.q_slots().max(self.qd).max(self.force)
    }
}

/// The true sensor values of one control instant.
#[derive(Debug, Clone)]
struct Instant {
    q: Vec<f64>,
    qd: Vec<f64>,
    force: Vector3<f64>,
}

/// Linearises the scene's closed loop about `opts.at` (see the module documentation).
pub fn linearize(scene: &Scene, opts: &LinearizeOptions) -> Result<Linearization, LinearizeError> {
    let refuse = |key: &str, msg: String| LinearizeError::NotLinearizable(scene.error(key, msg));
    match scene.controller.force_source.unwrap_or_default() {
        ForceSource::Contact => {}
        other => {
            return Err(refuse(
                "controller.force_source",
                format!(
                    "expected the contact force sensor (\"contact\") for a linearisation, got {:?} (its estimator's dynamics are not modelled)",
                    format!("{other:?}").to_lowercase()
                ),
            ))
        }
    }
    if scene
        .controller
        .passivity
        .as_ref()
        .is_some_and(|p| p.enabled)
    {
        return Err(refuse(
            "controller.passivity.enabled",
            "expected the law alone for a linearisation, got the passivity controller on (its injected damping switches with the observed energy and is not modelled)".into(),
        ));
    }
    let prepared = prepare(scene)?;
    let model = prepared.model.clone();
    let n = model.dof();
    // Only the spring plates have an analytic model (the one the linearisation differentiates).
    for (i, o) in scene.objects.iter().enumerate() {
        let kind = match o {
            ObjectConfig::Wall(w) if w.stiffness.is_some() => continue,
            ObjectConfig::Wall(_) => "rigid wall",
            ObjectConfig::Table(_) => "table",
            ObjectConfig::Cube(_) => "cube",
        };
        return Err(LinearizeError::BadInput(scene.error(
            format!("objects.{i}"),
            format!(
                "expected a spring-mounted wall (`stiffness`), the only object the linearised plant models, got a {kind}"
            ),
        )));
    }
    let walls = analytic_walls(scene)?;
    let kind = opts.plant.or(scene.plant.model);
    let dynamics = dynamics_for(&model, kind, 1.0, 1.0)
        .map_err(|e| LinearizeError::BadInput(scene.error("plant.model", e.to_string())))?;
    let dynamics =
        with_armature(dynamics, scene.robot.actuators.armature.as_deref()).map_err(|e| {
            LinearizeError::BadInput(scene.error("robot.actuators.armature", e.to_string()))
        })?;
    let mut plant = PlantModel::new(model.clone(), prepared.base, dynamics, walls);
    plant.effort_limits =
        crate::assemble::effort_limits(&scene.robot.actuators.effort_limit, &model);
    let law = build_controller(scene, &model).map_err(LinearizeError::BadInput)?;
    if law.model_needs().dynamics {
        return Err(refuse(
            "controller.kind",
            format!(
                "expected a law that keeps its own model, got {:?}, which asks the run for its internal model (not linearised)",
                law.name()
            ),
        ));
    }
    let reference = build_controller_reference(scene, &prepared)?;
    let period = scene.plant.control_dt();
    let delays = Delays::of(scene);
    let mut r = RefSample::zeros(reference.dim());
    reference.sample_into(0.0, &mut r);
    let mut law = LawModel::new(law, r, n);
    let make = || build_controller(scene, &model).map_err(|e| e.to_string());
    // The search for the rest state evaluates a law with memory from a fresh copy each time
    // (a law without states has no modes to carry from one evaluation to the next).
    if opts.at == OperatingPoint::Equilibrium && law.m > 0 {
        law.fresh = Some(Box::new(make));
    }
    let law_name = law.law.name();
    let hidden = || {
        refuse(
            "controller.kind",
            format!(
                "expected a law whose memory is its exposed state (Controller::state_len), got {law_name:?}, which keeps one it does not expose"
            ),
        )
    };
    let failure = |e: LawFailure, at: &str| match e {
        LawFailure::Refused(why) => LinearizeError::NotLinearizable(scene.error(
            "controller.kind",
            format!("expected a law that gives a torque {at}, got {law_name:?} refusing: {why}"),
        )),
        LawFailure::NonFinite => LinearizeError::NotLinearizable(scene.error(
            "controller.kind",
            format!("expected a finite torque {at}, got a non-finite one from {law_name:?}"),
        )),
    };

    // The operating point: (q, q̇), the law's states, the past sensor values (newest first).
    let (t_op, q, qd, z, past) = match opts.at {
        OperatingPoint::Equilibrium => {
            equilibrium::check_hold(scene, reference.as_ref())?;
            let t_rest = scene.plant.duration;
            law.t = t_rest;
            reference.sample_into(t_rest, &mut law.reference);
            let q0 = scene.robot.q0.clone();
            let qd0 = scene.robot.qd0.clone();
            // The law's first step sets its memory up (the filter's first sample, the
            // compliant frame on the tool) as the run's first step does.
            let f0 = plant.contact_force(&q0, &qd0);
            let mut tau = vec![0.0; n];
            law.law
                .compute(
                    &crate::control::ControlInput {
                        t: t_rest,
                        dt: period,
                        sensors: &crate::plant::Sensors {
                            t: t_rest,
                            q: &q0,
                            qd: &qd0,
                            force: f0,
                        },
                        reference: &law.reference,
                        model: None,
                    },
                    &mut tau,
                )
                .map_err(|e| failure(LawFailure::Refused(e.to_string()), "at the scene's start"))?;
            let z0 = law.state();
            let mut u0 = q0.clone();
            u0.extend_from_slice(&qd0);
            u0.extend_from_slice(f0.as_slice());
            // Before the search, whose evaluations such a law would not survive.
            if law
                .hides_state(&u0, &z0, period)
                .map_err(|e| failure(e, "at the scene's start"))?
            {
                return Err(hidden());
            }
            let found = match equilibrium::newton(&mut plant, &mut law, &q0, &z0, period) {
                Ok(found) => Ok(found),
                Err(first) => {
                    // From the analytic run's end instead, with the law as the run leaves it.
                    law.law = make().map_err(LinearizeError::Failed)?;
                    let (state, z_end, _) =
                        drive(scene, &mut law, reference.as_ref(), f64::INFINITY, 0).map_err(
                            |e| match e {
                                LinearizeError::Failed(why) => no_equilibrium(scene, &why),
                                other => other,
                            },
                        )?;
                    equilibrium::newton(&mut plant, &mut law, &state.q, &z_end, period)
                        .map_err(|second| format!("{first}; from the run's end, {second}"))
                }
            };
            let (q, z) = found.map_err(|why| no_equilibrium(scene, &why))?;
            let qd = vec![0.0; n];
            let f = plant.contact_force(&q, &qd);
            let rest = Instant {
                q: q.clone(),
                qd: qd.clone(),
                force: f,
            };
            (t_rest, q, qd, z, vec![rest; delays.longest()])
        }
        OperatingPoint::Time(t) => {
            if !(t.is_finite() && t >= 0.0 && t <= scene.plant.duration) {
                return Err(LinearizeError::BadInput(scene.error(
                    "--t",
                    format!(
                        "expected a time within the run, 0 to {} s, got {t}",
                        scene.plant.duration
                    ),
                )));
            }
            let (state, z, past) = drive(scene, &mut law, reference.as_ref(), t, delays.longest())?;
            let t_op = state.t;
            (t_op, state.q, state.qd, z, past)
        }
    };
    law.t = t_op;
    reference.sample_into(t_op, &mut law.reference);
    // About the rest state, one fresh law whose modes are those of its first step there.
    if law.fresh.take().is_some() {
        law.law = make().map_err(LinearizeError::Failed)?;
    }
    assemble(
        &mut plant, &mut law, &delays, period, t_op, opts.at, &q, &qd, &z, &past,
    )
    .map_err(|e| match e {
        Assembly::Law(e) => failure(e, "at the operating point"),
        Assembly::Hidden => hidden(),
        Assembly::Singular => LinearizeError::Failed(format!(
            "{}: the plant's mass matrix is not positive definite at the operating point",
            scene.path.display()
        )),
        Assembly::Eigen => LinearizeError::Failed(format!(
            "{}: the eigenvalues of the linearised loop did not converge",
            scene.path.display()
        )),
    })
}

/// The one-line error of a loop without an equilibrium.
fn no_equilibrium(scene: &Scene, why: &str) -> LinearizeError {
    LinearizeError::NoEquilibrium(scene.error(
        "reference",
        format!("expected a closed loop with an equilibrium (no equilibrium), got {why}"),
    ))
}

/// The true state of one instant of a run.
struct RunState {
    t: f64,
    q: Vec<f64>,
    qd: Vec<f64>,
}

/// Runs the scene on the analytic plant with `law` (reading the run's sensors, as the scene's
/// own run does) up to the first control instant at or after `t_stop` (or the run's end): the
/// true state there, the law's states before its step there, and the `keep` latest true sensor
/// values before it (newest first; the first instant's repeated before the run has that many).
fn drive(
    scene: &Scene,
    law: &mut LawModel,
    reference: &dyn Reference,
    t_stop: f64,
    keep: usize,
) -> Result<(RunState, Vec<f64>, Vec<Instant>), LinearizeError> {
    let mut run = RunBuilder::new(scene)
        .plant(PlantKind::Analytic)
        .external()
        .build()?;
    let n = run.dof();
    let dt = run.dt();
    let mut tau = vec![0.0; n];
    let control_dt = run.control_dt();
    let mut r = law.reference.clone();
    let mut past: VecDeque<Instant> = VecDeque::new();
    loop {
        let k = run.step_index();
        let t = k as f64 * dt;
        let truth = {
            let s = run.plant().sensors();
            Instant {
                q: s.q.to_vec(),
                qd: s.qd.to_vec(),
                force: s.force,
            }
        };
        if run.is_done() || t >= t_stop - 1e-9 * dt {
            let mut past: Vec<Instant> = past.into_iter().collect();
            while past.len() < keep {
                past.push(past.last().cloned().unwrap_or_else(|| truth.clone()));
            }
            let z = law.state();
            if let Some(crate::run::StepOutcome::Stopped { at, reason }) = run.outcome() {
                return Err(LinearizeError::Failed(format!(
                    "the run stopped at t = {at} s ({reason})"
                )));
            }
            return Ok((
                RunState {
                    t,
                    q: truth.q,
                    qd: truth.qd,
                },
                z,
                past,
            ));
        }
        reference.sample_into(t, &mut r);
        let o = run.observation();
        let sensors = crate::plant::Sensors {
            t,
            q: &o.q,
            qd: &o.qd,
            force: o.force,
        };
        let input = crate::control::ControlInput {
            t,
            dt: control_dt,
            sensors: &sensors,
            reference: &r,
            model: None,
        };
        law.law
            .compute(&input, &mut tau)
            .map_err(|e| LinearizeError::Failed(format!("the law stopped at t = {t} s: {e}")))?;
        past.push_front(truth);
        past.truncate(keep);
        run.step_with(&tau, &[])?;
    }
}

/// Why the matrices could not be made.
enum Assembly {
    Law(LawFailure),
    Hidden,
    Singular,
    Eigen,
}

impl From<LawFailure> for Assembly {
    fn from(e: LawFailure) -> Self {
        Assembly::Law(e)
    }
}

/// Φ, A and their modes at the operating point.
#[allow(clippy::too_many_arguments)]
fn assemble(
    plant: &mut PlantModel,
    law: &mut LawModel,
    delays: &Delays,
    period: f64,
    t_op: f64,
    at: OperatingPoint,
    q: &[f64],
    qd: &[f64],
    z: &[f64],
    past: &[Instant],
) -> Result<Linearization, Assembly> {
    let n = plant.dof();
    let m = law.m;
    // What the law senses at the operating point.
    let sensed_q: &[f64] = if delays.q == 0 {
        q
    } else {
        &past[delays.q - 1].q
    };
    let sensed_qd: Vec<f64> = if delays.differentiated {
        let before = &past[delays.q].q;
        sensed_q
            .iter()
            .zip(before)
            .map(|(a, b)| (a - b) / period)
            .collect()
    } else if delays.qd == 0 {
        qd.to_vec()
    } else {
        past[delays.qd - 1].qd.clone()
    };
    let force_now = plant.contact_force(q, qd);
    let sensed_f = if delays.force == 0 {
        force_now
    } else {
        past[delays.force - 1].force
    };
    let mut u0 = sensed_q.to_vec();
    u0.extend_from_slice(&sensed_qd);
    u0.extend_from_slice(sensed_f.as_slice());
    if law.hides_state(&u0, z, period)? {
        return Err(Assembly::Hidden);
    }
    let mut tau = vec![0.0; n];
    let mut z_next = vec![0.0; m];
    law.eval(&u0, z, period, &mut tau, &mut z_next)?;
    law.law.set_state(z);
    let (applied, clipped) = plant.applied(&tau);
    let pj = plant.jacobians(q, qd, &applied).ok_or(Assembly::Singular)?;
    let mut lj = law.jacobians(&u0, z, period)?;
    // A saturated drive applies its limit whatever the law asks.
    for (i, _) in clipped.iter().enumerate().filter(|(_, c)| **c) {
        lj.tau.row_mut(i).fill(0.0);
    }

    // Φ's state: q, q̇, z, then the past q (q_slots × n), q̇ (qd × n), f (force × 3).
    let (iz, iq_past) = (2 * n, 2 * n + m);
    let iqd_past = iq_past + n * delays.q_slots();
    let if_past = iqd_past + n * delays.qd;
    let total = if_past + 3 * delays.force;
    let nu = 2 * n + 3;
    // u = S X.
    let mut s = DMatrix::zeros(nu, total);
    for i in 0..n {
        let col_q = if delays.q == 0 {
            i
        } else {
            iq_past + (delays.q - 1) * n + i
        };
        s[(i, col_q)] = 1.0;
        if delays.differentiated {
            s[(n + i, col_q)] += 1.0 / period;
            s[(n + i, iq_past + delays.q * n + i)] -= 1.0 / period;
        } else if delays.qd == 0 {
            s[(n + i, n + i)] = 1.0;
        } else {
            s[(n + i, iqd_past + (delays.qd - 1) * n + i)] = 1.0;
        }
    }
    for r in 0..3 {
        if delays.force == 0 {
            for j in 0..n {
                s[(2 * n + r, j)] = pj.force_q[(r, j)];
                s[(2 * n + r, n + j)] = pj.force_qd[(r, j)];
            }
        } else {
            s[(2 * n + r, if_past + (delays.force - 1) * 3 + r)] = 1.0;
        }
    }
    // The law's outputs on X: [∂/∂u S + ∂/∂z Z].
    let on_x = |j: &DMatrix<f64>| {
        let mut out = j.columns(0, nu) * &s;
        for c in 0..m {
            for row in 0..j.nrows() {
                out[(row, iz + c)] += j[(row, nu + c)];
            }
        }
        out
    };
    let tau_x = on_x(&lj.tau);
    let z_x = on_x(&lj.state);
    // Zero-order hold: exp([[A, B], [0, 0]] T) = [[Φ_p, Γ], [0, I]].
    let mut aug = DMatrix::zeros(3 * n, 3 * n);
    aug.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&pj.a);
    aug.view_mut((0, 2 * n), (2 * n, n)).copy_from(&pj.b);
    let e = (aug * period).exp();
    let phi_p = e.view((0, 0), (2 * n, 2 * n)).into_owned();
    let gamma = e.view((0, 2 * n), (2 * n, n)).into_owned();
    let mut phi = DMatrix::zeros(total, total);
    let plant_rows = &gamma * &tau_x;
    phi.view_mut((0, 0), (2 * n, total)).copy_from(&plant_rows);
    for i in 0..2 * n {
        for j in 0..2 * n {
            phi[(i, j)] += phi_p[(i, j)];
        }
    }
    phi.view_mut((iz, 0), (m, total)).copy_from(&z_x);
    // The past values shift by one instant.
    let shift = |phi: &mut DMatrix<f64>,
                 first: usize,
                 width: usize,
                 slots: usize,
                 now: &dyn Fn(&mut DMatrix<f64>, usize)| {
        for slot in (1..slots).rev() {
            for i in 0..width {
                phi[(first + slot * width + i, first + (slot - 1) * width + i)] = 1.0;
            }
        }
        if slots > 0 {
            now(phi, first);
        }
    };
    shift(&mut phi, iq_past, n, delays.q_slots(), &|phi, first| {
        for i in 0..n {
            phi[(first + i, i)] = 1.0;
        }
    });
    shift(&mut phi, iqd_past, n, delays.qd, &|phi, first| {
        for i in 0..n {
            phi[(first + i, n + i)] = 1.0;
        }
    });
    shift(&mut phi, if_past, 3, delays.force, &|phi, first| {
        for r in 0..3 {
            for j in 0..n {
                phi[(first + r, j)] = pj.force_q[(r, j)];
                phi[(first + r, n + j)] = pj.force_qd[(r, j)];
            }
        }
    });

    // Names.
    let state_names_law = law.law.state_names();
    let mut names: Vec<String> = (0..n).map(|i| format!("q{i}")).collect();
    names.extend((0..n).map(|i| format!("qd{i}")));
    names.extend(state_names_law.iter().cloned());
    for slot in 0..delays.q_slots() {
        names.extend((0..n).map(|i| format!("q{i}@k-{}", slot + 1)));
    }
    for slot in 0..delays.qd {
        names.extend((0..n).map(|i| format!("qd{i}@k-{}", slot + 1)));
    }
    for slot in 0..delays.force {
        names.extend(["x", "y", "z"].map(|a| format!("f_{a}@k-{}", slot + 1)));
    }

    // The law's states that feed nothing.
    let mut inert = vec![false; m];
    loop {
        let mut changed = false;
        for j in 0..m {
            if inert[j] {
                continue;
            }
            let feeds = (0..n).any(|i| lj.tau[(i, nu + j)] != 0.0)
                || (0..m).any(|i| i != j && !inert[i] && lj.state[(i, nu + j)] != 0.0);
            // A state nothing moves, which keeps its value: a constant of the law, not a mode.
            let constant = (0..nu + m).all(|c| {
                let v = lj.state[(j, c)];
                if c == nu + j {
                    (v - 1.0).abs() < 1e-9
                } else {
                    v == 0.0 || (c >= nu && inert[c - nu])
                }
            });
            if !feeds || constant {
                inert[j] = true;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    let keep: Vec<usize> = (0..total)
        .filter(|&i| !(iz..iz + m).contains(&i) || !inert[i - iz])
        .collect();
    let dropped_states: Vec<String> = (0..m)
        .filter(|&j| inert[j])
        .map(|j| state_names_law[j].clone())
        .collect();
    let phi = phi.select_rows(&keep).select_columns(&keep);
    let names: Vec<String> = keep.iter().map(|&i| names[i].clone()).collect();

    // The continuous loop, without delays.
    let a = if delays.continuous() {
        let mut rate = |dt: f64| -> Result<(DMatrix<f64>, DMatrix<f64>), LawFailure> {
            let mut j = law.jacobians(&u0, z, dt)?;
            for (i, _) in clipped.iter().enumerate().filter(|(_, c)| **c) {
                j.tau.row_mut(i).fill(0.0);
            }
            let tau_x = on_x(&j.tau).columns(0, 2 * n + m).into_owned();
            let mut z_x = on_x(&j.state).columns(0, 2 * n + m).into_owned();
            for c in 0..m {
                z_x[(c, iz + c)] -= 1.0;
            }
            Ok((tau_x, z_x / dt))
        };
        let (t1, r1) = rate(RATE_STEP)?;
        let (t2, r2) = rate(RATE_STEP / 2.0)?;
        let tau_c = &t2 * 2.0 - t1;
        let rate_c = &r2 * 2.0 - r1;
        let nc = 2 * n + m;
        let mut a = DMatrix::zeros(nc, nc);
        a.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&pj.a);
        let drive = &pj.b * tau_c;
        a.view_mut((0, 0), (2 * n, nc))
            .zip_apply(&drive, |x, d| *x += d);
        a.view_mut((iz, 0), (m, nc)).copy_from(&rate_c);
        let keep_c: Vec<usize> = keep.iter().copied().filter(|&i| i < nc).collect();
        Some(a.select_rows(&keep_c).select_columns(&keep_c))
    } else {
        None
    };
    law.law.set_state(z);

    let modes = match &a {
        Some(a) => eigenvalues(a)
            .ok_or(Assembly::Eigen)?
            .into_iter()
            .map(|(re, im)| Mode::continuous(re, im))
            .collect(),
        None => Vec::new(),
    };
    let sampled_modes: Vec<Mode> = eigenvalues(&phi)
        .ok_or(Assembly::Eigen)?
        .into_iter()
        .map(|(re, im)| Mode::sampled(re, im, period))
        .collect();
    let margin = sampled_modes
        .iter()
        .map(Mode::magnitude)
        .fold(0.0, f64::max);
    let continuous_margin = a
        .as_ref()
        .map(|_| modes.iter().map(|m| m.re).fold(f64::NEG_INFINITY, f64::max));
    Ok(Linearization {
        state_names: names,
        a,
        modes,
        period,
        phi,
        sampled_modes,
        stable: margin < 1.0,
        margin,
        sampled: true,
        continuous_stable: continuous_margin.map(|m| m < 0.0),
        continuous_margin,
        dropped_states,
        operating_point: OperatingState {
            kind: match at {
                OperatingPoint::Equilibrium => "equilibrium",
                OperatingPoint::Time(_) => "time",
            },
            t: t_op,
            q: q.to_vec(),
            qd: qd.to_vec(),
            law_state: z.to_vec(),
            tau,
            saturated: (0..n).filter(|&i| clipped[i]).collect(),
            force: [force_now.x, force_now.y, force_now.z],
        },
    })
}
