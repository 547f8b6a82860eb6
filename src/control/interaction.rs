//! Interaction control of the ee position against an environment (seed 001, assignments 11–15).
//! docs/interaction_control.md derives the equilibria these laws are tested against.
//!
//! Sign conventions, used everywhere in this file:
//! - f is the contact force the environment exerts ON THE ROBOT, world axes, as the plants sense
//!   it (`Sensors::force`), after the optional low-pass ([`super::force_filter::ForceFilter`]);
//!   f_t is its task part.
//! - A contact surface has an outward unit normal n (from the surface into free space) and a rest
//!   point p. The force the tool exerts on the wall along the wall's inward normal −n is
//!   f_w = n · f (≥ 0 in contact), and `fd` is its desired value. Penetration below the rest
//!   surface is δ = (p − x) · n.
//! - x̃ = x_d − x. The robot obeys M q̈ + C q̇ + g + F_v q̇ = τ + Jᵀ f.
//!
//! The laws (diagonal gains per task axis; τ_ID(a) = M̃ y + ñ with y = J⁻¹ (a − J̇ q̇), so that with
//! an exact model the ee obeys ẍ = a plus the part of f that is not cancelled):
//! - `compliance`: the `os_pd_gravity` law ([`super::operational_space::OsPdGravity`]).
//! - [`Impedance`]: τ = τ_ID(a) − Jᵀ f_t, a = ẍ_d + M_d⁻¹ (K_D (ẋ_d − ẋ) + K_P x̃ + f_t), i.e. the
//!   closed loop M_d x̃̈ + K_D x̃̇ + K_P x̃ = −f_t (the force on the environment).
//! - [`Admittance`]: a compliant frame x_c with M_d z̈ + K_D ż + K_P z = −f_t, z = x_d − x_c,
//!   tracked by τ = τ_ID(ẍ_c + K_Di (ẋ_c − ẋ) + K_Pi (x_c − x)) − Jᵀ f_t.
//! - [`ForceControl`]: along n the inner position loop tracks the depth δ_F = C_F(fd − f_w)
//!   below the wall's rest surface, C_F = K_F (+ K_I/s); across n it follows x_d:
//!   τ = τ_ID(ẍ_d,t + K_Di (ẋ_d,t − ẋ) + K_Pi (x_F − x)) − Jᵀ n f_w with
//!   x_F = x_d + n ((p − x_d)·n − δ_F) and (·)_t the part across n.
//! - [`ParallelForcePosition`]: the position reference itself is pushed in by δ_F along −n:
//!   τ = τ_ID(ẍ_d + K_D (ẋ_d − ẋ) + K_P (x_d − n δ_F − x)) − Jᵀ n f_w.
//!
//! The two force laws cancel only the normal part of f ([`NormalForceLoop`]).
//! The integral of the force error runs only while the tool touches (n · f_raw above
//! `controller.contact_threshold`, 0 N by default), so the approach does not wind it up.
//!
//! Surviving an impact ([`NormalForceLoop`]; docs/interaction_control.md, "Impacts"): both
//! guards below are inactive while the torque stays within the effort limits and the contact,
//! once made, holds, so such runs are exactly the plain law's.
//! - Anti-windup by conditional integration: while the torque of the previous control instant
//!   exceeded the drive's effort limits ([`TaskLaw::saturated`]), the integral is held.
//! - Contact loss: once the tool has touched, a raw pressing force n · f_raw ≤ 0 with fd > 0
//!   means the tool has left the surface (a bounce). The force loop then stops reacting to the
//!   force it no longer feels: the integral is held, and the loop along n becomes a velocity
//!   servo that brings the tool in at the approach speed v_a: the reference depth below the rest
//!   surface h (x_F's for `force`, x_d − n δ_F's for the parallel law) is the tool's own depth
//!   plus the lead v_a K_D/K_P that makes `force`'s inner loop move at v_a (the parallel law
//!   instead takes −v_a as the reference velocity along n), never deeper than the depth the
//!   loop would command at zero force with a non-negative integral. The tool thus comes back at
//!   a bounded speed instead of the integral pulling it off (a negative integral left by the
//!   impact) or pushing ever harder. On re-contact the integral (if K_I ≠ 0) is re-initialised
//!   so that at zero force the PI would command the depth the approach reached, and the PI
//!   resumes.

use super::operational_space::{spring_energy, EeTask};
use super::task_law::TaskLaw;
use super::{ControlError, ControlInput, Controller};
use nalgebra::{DVector, Unit, Vector3};

/// A surface the force laws press on: rest point and outward unit normal, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSurface {
    /// A point of the surface at rest, world frame, m.
    pub point: Vector3<f64>,
    /// Outward unit normal, world frame.
    pub normal: Unit<Vector3<f64>>,
}

impl ContactSurface {
    /// Penetration δ = (p − x)·n of a world point below the rest surface (negative above it).
    pub fn depth(&self, x: &Vector3<f64>) -> f64 {
        (self.point - x).dot(&self.normal)
    }

    /// f_w = n · f: the force the tool exerts on the surface along its inward normal, from the
    /// force `f` on the robot.
    pub fn pressing_force(&self, f: &Vector3<f64>) -> f64 {
        self.normal.dot(f)
    }
}

/// `impedance`: M_d x̃̈ + K_D x̃̇ + K_P x̃ = −f through inverse dynamics with force feedback.
pub struct Impedance {
    law: TaskLaw,
    md: DVector<f64>,
    kd: DVector<f64>,
    kp: DVector<f64>,
}

impl Impedance {
    /// On the skeleton `law` (with its force filter), with M_d, K_D, K_P per task axis.
    pub fn new(law: TaskLaw, md: DVector<f64>, kd: DVector<f64>, kp: DVector<f64>) -> Self {
        Self { law, md, kd, kp }
    }
}

impl Controller for Impedance {
    fn name(&self) -> &'static str {
        "impedance"
    }

    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        let f = self.law.sense_force(input);
        self.law.start(self.name(), input)?;
        let TaskLaw {
            task,
            desired: d,
            error,
            f_t,
            a,
            ..
        } = &mut self.law;
        let state = task.state();
        task.select_into(&f, f_t);
        task.error_into(&d.pos, error);
        for i in 0..a.len() {
            let spring = self.kd[i] * (d.vel[i] - state.xd[i]) + self.kp[i] * error[i] + f_t[i];
            a[i] = d.acc[i] + spring / self.md[i];
        }
        self.law.resolve(input, true, tau)
    }

    fn port_gravity(&mut self, q: &[f64], gravity: &mut DVector<f64>) -> bool {
        self.law.gravity_into(q, gravity);
        true
    }

    /// The impedance's spring ½ Σ K_P x̃² (K_P in N/m: the closed loop is M_d x̃̈ + K_D x̃̇ + K_P x̃
    /// = −f).
    fn stored_energy(&mut self, _q: &[f64]) -> Option<f64> {
        Some(spring_energy(&self.kp, &self.law.error))
    }

    fn filtered_force(&self) -> Option<Vector3<f64>> {
        self.law.filtered_force()
    }

    fn state_len(&self) -> usize {
        self.law.filter_state_len()
    }

    fn state_names(&self) -> Vec<String> {
        self.law.filter_state_names()
    }

    fn state(&self, out: &mut [f64]) {
        self.law.filter_state(out)
    }

    fn set_state(&mut self, s: &[f64]) {
        self.law.set_filter_state(s)
    }

    fn info(&self) -> serde_json::Map<String, serde_json::Value> {
        self.law.info(
            "M_d (xdd_d - xdd) + K_D (xd_d - xd) + K_P (x_d - x) = -f (force on the robot f)",
            &[("md", &self.md), ("kd", &self.kd), ("kp", &self.kp)],
        )
    }
}

/// `admittance`: a compliant frame from M_d, K_D, K_P and the force, tracked by an inner
/// inverse-dynamics loop with its own gains.
pub struct Admittance {
    law: TaskLaw,
    md: DVector<f64>,
    kd: DVector<f64>,
    kp: DVector<f64>,
    inner_kp: DVector<f64>,
    inner_kd: DVector<f64>,
    /// Compliant frame position, velocity and acceleration, task axes; set from the ee at the
    /// first step (`frame_started`).
    xc: DVector<f64>,
    vc: DVector<f64>,
    ac: DVector<f64>,
    /// ω_d, α_d of the reference's orientation path on the angular rows (0 elsewhere).
    turn_vel: DVector<f64>,
    turn_acc: DVector<f64>,
    frame_started: bool,
    /// The compliant frame world position for the record.
    frame_world: Vector3<f64>,
}

impl Admittance {
    /// On the skeleton `law` (with its force filter): the frame's M_d, K_D, K_P and the inner
    /// loop's (K_Pi, K_Di), per task axis.
    pub fn new(
        law: TaskLaw,
        (md, kd, kp): (DVector<f64>, DVector<f64>, DVector<f64>),
        (inner_kp, inner_kd): (DVector<f64>, DVector<f64>),
    ) -> Self {
        let m = law.dim();
        Self {
            law,
            md,
            kd,
            kp,
            inner_kp,
            inner_kd,
            xc: DVector::zeros(m),
            vc: DVector::zeros(m),
            ac: DVector::zeros(m),
            turn_vel: DVector::zeros(m),
            turn_acc: DVector::zeros(m),
            frame_started: false,
            frame_world: Vector3::repeat(f64::NAN),
        }
    }

    /// One step of the compliant frame's dynamics, ẍ_c = ẍ_d + M_d⁻¹(K_D (ẋ_d − ẋ_c) +
    /// K_P (x_d − x_c) + f), by backward (implicit) Euler in the frame's own terms with the
    /// reference and the force held: unconditionally stable for any gains and dt, and at rest
    /// exactly on the continuous equilibrium K_P (x_d − x_c) = −f. Writes ẍ_c into `acc`.
    #[allow(clippy::too_many_arguments)]
    pub fn advance_frame(
        x: &mut DVector<f64>,
        v: &mut DVector<f64>,
        (md, kd, kp): (&DVector<f64>, &DVector<f64>, &DVector<f64>),
        (x_d, v_d, a_d): (&DVector<f64>, &DVector<f64>, &DVector<f64>),
        f: &DVector<f64>,
        dt: f64,
        acc: &mut DVector<f64>,
    ) {
        for i in 0..x.len() {
            // v' = v + dt a', x' = x + dt v', a' = a_d + (f + kd (v_d − v') + kp (x_d − x'))/md.
            let drive = a_d[i] + (f[i] + kd[i] * v_d[i] + kp[i] * (x_d[i] - x[i])) / md[i];
            let v_next = (v[i] + dt * drive) / (1.0 + dt * (kd[i] + kp[i] * dt) / md[i]);
            acc[i] = (v_next - v[i]) / dt;
            v[i] = v_next;
            x[i] += dt * v_next;
        }
    }
}

impl Controller for Admittance {
    fn name(&self) -> &'static str {
        "admittance"
    }

    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        let f = self.law.sense_force(input);
        self.law.start(self.name(), input)?;
        let TaskLaw {
            task,
            desired,
            error,
            f_t,
            a,
            ..
        } = &mut self.law;
        let state = task.state();
        task.select_into(&f, f_t);
        // The frame's angular rows are offsets from the moving R_d(t): the reference's turn
        // (ω_d, α_d) is fed around the frame, not through it (0 without an orientation path).
        for (i, &r) in task.rows().iter().enumerate() {
            let angular = r >= 3;
            self.turn_vel[i] = if angular { desired.vel[i] } else { 0.0 };
            self.turn_acc[i] = if angular { desired.acc[i] } else { 0.0 };
            if angular {
                desired.vel[i] = 0.0;
                desired.acc[i] = 0.0;
            }
        }
        if !self.frame_started {
            task.coordinates_into(&mut self.xc);
            self.vc.copy_from(&state.xd);
            self.vc -= &self.turn_vel;
            self.frame_started = true;
        }
        let d = &*desired;
        Self::advance_frame(
            &mut self.xc,
            &mut self.vc,
            (&self.md, &self.kd, &self.kp),
            (&d.pos, &d.vel, &d.acc),
            f_t,
            input.dt,
            &mut self.ac,
        );
        task.error_into(&self.xc, error);
        for i in 0..a.len() {
            a[i] = self.ac[i]
                + self.turn_acc[i]
                + self.inner_kd[i] * (self.vc[i] + self.turn_vel[i] - state.xd[i])
                + self.inner_kp[i] * error[i];
        }
        let mut world = state.x_world;
        for (i, &r) in task.rows().iter().enumerate() {
            if r < 3 {
                world[r] = self.xc[i];
            }
        }
        self.frame_world = world;
        self.law.resolve(input, true, tau)
    }

    fn port_gravity(&mut self, q: &[f64], gravity: &mut DVector<f64>) -> bool {
        self.law.gravity_into(q, gravity);
        true
    }

    /// The compliant frame's spring ½ Σ K_P (x_d − x_c)² on the position rows. The inner loop's
    /// spring on x_c − x is not counted: the frame starts at the tool, so it holds nothing at
    /// t = 0, when the observer asks.
    fn stored_energy(&mut self, _q: &[f64]) -> Option<f64> {
        let rows = self.law.task.rows();
        let d = &self.law.desired.pos;
        Some(
            (0..self.kp.len())
                .filter(|&i| rows[i] < 3)
                .map(|i| 0.5 * self.kp[i] * (d[i] - self.xc[i]).powi(2))
                .sum(),
        )
    }

    fn signal_names(&self) -> Vec<String> {
        ["xc_x", "xc_y", "xc_z"].map(String::from).to_vec()
    }

    fn signals(&self, out: &mut [f64]) {
        out.copy_from_slice(self.frame_world.as_slice());
    }

    /// The filter's f̂ (with a cut-off), then the compliant frame's x_c and ẋ_c per task axis.
    fn state_len(&self) -> usize {
        self.law.filter_state_len() + 2 * self.xc.len()
    }

    fn state_names(&self) -> Vec<String> {
        let mut names = self.law.filter_state_names();
        names.extend((0..self.xc.len()).map(|i| format!("xc{i}")));
        names.extend((0..self.vc.len()).map(|i| format!("vc{i}")));
        names
    }

    fn state(&self, out: &mut [f64]) {
        self.law.filter_state(out);
        let (m, first) = (self.xc.len(), self.law.filter_state_len());
        out[first..first + m].copy_from_slice(self.xc.as_slice());
        out[first + m..first + 2 * m].copy_from_slice(self.vc.as_slice());
    }

    fn set_state(&mut self, s: &[f64]) {
        self.law.set_filter_state(s);
        let (m, first) = (self.xc.len(), self.law.filter_state_len());
        self.xc.copy_from_slice(&s[first..first + m]);
        self.vc.copy_from_slice(&s[first + m..first + 2 * m]);
        // A frame set from outside is the frame: the first step must not re-seat it on the ee.
        self.frame_started = true;
    }

    fn filtered_force(&self) -> Option<Vector3<f64>> {
        self.law.filtered_force()
    }

    fn info(&self) -> serde_json::Map<String, serde_json::Value> {
        self.law.info(
            "compliant frame M_d z'' + K_D z' + K_P z = -f, z = x_d - x_c; inner a = xdd_c + K_Di (xd_c - xd) + K_Pi (x_c - x)",
            &[
                ("md", &self.md),
                ("kd", &self.kd),
                ("kp", &self.kp),
                ("inner_kp", &self.inner_kp),
                ("inner_kd", &self.inner_kd),
            ],
        )
    }
}

/// C_F = K_F + K_I/s on the normal force error e = fd − f_w, giving a depth command δ_F (m).
#[derive(Debug, Clone, PartialEq)]
pub struct NormalForcePi {
    /// K_F, m/N.
    pub kf: f64,
    /// K_I, m/(N s).
    pub ki: f64,
    /// f_d, the desired normal force, N.
    pub fd: f64,
    /// ∫ K_I e dt so far, m.
    pub integral: f64,
    /// The last force error e, N, for the record.
    pub error: f64,
    /// The last depth command δ_F, m, for the record.
    pub depth: f64,
}

impl NormalForcePi {
    /// A loop with gains K_F (m/N) and K_I (m/(N s)) and desired force `fd` (N), its integral at 0.
    pub fn new(kf: f64, ki: f64, fd: f64) -> Self {
        Self {
            kf,
            ki,
            fd,
            integral: 0.0,
            error: 0.0,
            depth: 0.0,
        }
    }

    /// δ_F from the filtered pressing force f_w; the integral advances only when `integrate`
    /// (in contact and not saturated).
    pub fn update(&mut self, f_w: f64, integrate: bool, dt: f64) -> f64 {
        self.error = self.fd - f_w;
        if integrate {
            self.integral += self.ki * self.error * dt;
        }
        self.depth = self.kf * self.error + self.integral;
        self.depth
    }
}

/// The approach speed v_a after a contact loss when the scene does not set
/// `controller.approach_speed`, m/s: slow enough that a 7-joint arm re-touching a stiff surface
/// at one control instant per ms stays on it (the impact force is about Λ v_a / dt).
pub const DEFAULT_APPROACH_SPEED: f64 = 0.005;

/// What the two force laws share: the surface they press on (its normal along the task axes),
/// the force loop C_F run on it each step, the normal force they cancel, their signals and
/// their summary facts, and the impact guards of the module documentation (anti-windup,
/// contact loss).
pub struct NormalForceLoop {
    surface: ContactSurface,
    pi: NormalForcePi,
    /// The surface normal along the task axes (it lies in the task space, checked by the
    /// builder).
    normal_t: DVector<f64>,
    /// v_a, the speed at which the reference re-approaches after a contact loss, m/s.
    approach_speed: f64,
    /// n · f above which the tool is taken to be in contact, N.
    contact_threshold: f64,
    /// Whether the tool has touched the surface yet (before that, no contact is no loss).
    touched: bool,
    /// While the contact is lost: the reference depth h below the rest surface this step, and
    /// its rate ḣ (v_a while the servo brings the tool in, 0 once h is the zero-force depth).
    approach: Option<f64>,
    approach_rate: f64,
    /// Contact losses after the first touch, and control instants with the integral held by
    /// saturation in contact, for the summary.
    losses: u64,
    held: u64,
}

const FORCE_SIGNALS: [&str; 3] = ["force_error", "depth_command", "force_integral"];

/// What a law tells its force loop each control instant besides the force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopState {
    /// Whether the law's previous torque exceeded the effort limits ([`TaskLaw::saturated`]).
    pub saturated: bool,
    /// The tool's depth below the rest surface, (p − x)·n, m.
    pub tool_depth: f64,
    /// b, the depth of the law's target below the rest surface at δ_F = 0, m (0 for `force`,
    /// (p − x_d)·n for the parallel law): the reference depth is h = b + δ_F.
    pub base_depth: f64,
    /// K_D / K_P of the law's loop along n when that loop has no velocity feed-forward along n
    /// (`force`), s; 0 when it takes the approach's velocity (the parallel law). A reference
    /// v_a times this ahead of the tool makes the loop move it at v_a.
    pub lead_time: f64,
}

impl NormalForceLoop {
    /// C_F on `surface`, for a law on `task`, re-approaching at [`DEFAULT_APPROACH_SPEED`].
    pub fn new(task: &EeTask, surface: ContactSurface, pi: NormalForcePi) -> Self {
        Self {
            normal_t: task.select(&surface.normal),
            surface,
            pi,
            approach_speed: DEFAULT_APPROACH_SPEED,
            contact_threshold: 0.0,
            touched: false,
            approach: None,
            approach_rate: 0.0,
            losses: 0,
            held: 0,
        }
    }

    /// With the approach speed v_a (m/s, > 0) after a contact loss.
    pub fn with_approach_speed(mut self, v_a: f64) -> Self {
        self.approach_speed = v_a;
        self
    }

    /// Taking the tool to be in contact only while n · f exceeds `threshold` (N, >= 0), as a
    /// controller reading a noisy or biased sensor must.
    pub fn with_contact_threshold(mut self, threshold: f64) -> Self {
        self.contact_threshold = threshold;
        self
    }

    /// The force loop's PI (gains, integral, last error and depth command).
    pub fn pi(&self) -> &NormalForcePi {
        &self.pi
    }

    /// ḣ, the rate of the reference depth below the rest surface, while the contact is lost
    /// (the approach's speed along −n); `None` in contact or before the first touch.
    pub fn approach_rate(&self) -> Option<f64> {
        self.approach.map(|_| self.approach_rate)
    }

    /// Contact losses after the first touch so far.
    pub fn losses(&self) -> u64 {
        self.losses
    }

    /// One step of C_F on the filtered force `f`: δ_F into the PI's `depth`. In contact
    /// (n · f_raw above the contact threshold) or before the first touch, the plain PI, its integral running only in
    /// contact and not `saturated`; after a loss, the bounded-speed approach of the module
    /// documentation. True while the contact is lost: the law then drops its filter's memory
    /// of the contact and cancels no force (a stale filtered force, cancelled, would push the
    /// tool back onto the surface at whatever speed that force gives it).
    fn update(&mut self, f: &Vector3<f64>, input: &ControlInput, at: LoopState) -> bool {
        let in_contact = self.surface.pressing_force(&input.sensors.force) > self.contact_threshold;
        let f_w = self.surface.pressing_force(f);
        let pi = &mut self.pi;
        if in_contact {
            self.touched = true;
            if let Some(h) = self.approach.take() {
                // The PI takes over from the depth the approach reached: at zero force it would
                // command that depth, and the contact force itself acts through K_F only (an
                // impact's force in the integral would carry the impact into the next approach).
                // A P law has no integral to carry it: its depth command is K_F e again.
                if pi.ki != 0.0 {
                    pi.integral = h - at.base_depth - pi.kf * pi.fd;
                }
            }
            if at.saturated {
                self.held += 1;
            }
            pi.update(f_w, !at.saturated, input.dt);
            false
        } else if !self.touched || pi.fd <= 0.0 {
            pi.update(f_w, false, input.dt);
            false
        } else {
            if self.approach.is_none() {
                self.losses += 1;
            }
            let free = at.base_depth + pi.kf * pi.fd + pi.integral.max(0.0);
            let servo = at.tool_depth + self.approach_speed * at.lead_time;
            let (h, rate) = if servo <= free {
                (servo, self.approach_speed)
            } else {
                (free, 0.0)
            };
            self.approach = Some(h);
            self.approach_rate = rate;
            pi.error = pi.fd - f_w;
            pi.depth = h - at.base_depth;
            true
        }
    }

    /// The normal part n (n · f) of the force, along the task axes, into `out`: what the force
    /// laws cancel. Only the normal part: cancelling measured friction as well would turn
    /// static friction into positive feedback (each step the tool pushes against whatever
    /// friction it just measured) until the contact slips at the friction cone; the tangential
    /// position loop treats friction as the disturbance it is.
    fn normal_part_into(&self, task: &EeTask, f: &Vector3<f64>, out: &mut DVector<f64>) {
        task.select_into(
            &(self.surface.normal.into_inner() * self.surface.pressing_force(f)),
            out,
        );
    }

    fn signal_names() -> Vec<String> {
        FORCE_SIGNALS.map(String::from).to_vec()
    }

    fn signals(&self, out: &mut [f64]) {
        out.copy_from_slice(&[self.pi.error, self.pi.depth, self.pi.integral]);
    }

    /// The loop's facts added to a law's: its gains, fd and the surface normal.
    fn info(
        &self,
        mut m: serde_json::Map<String, serde_json::Value>,
    ) -> serde_json::Map<String, serde_json::Value> {
        m.insert("kf".into(), self.pi.kf.into());
        m.insert("ki_f".into(), self.pi.ki.into());
        m.insert("fd".into(), self.pi.fd.into());
        m.insert(
            "surface_normal".into(),
            serde_json::Value::from(self.surface.normal.as_slice().to_vec()),
        );
        // Only when a guard acted, so that a run that needs neither keeps its summary.
        if self.losses > 0 {
            m.insert("contact_losses".into(), self.losses.into());
            m.insert("approach_speed".into(), self.approach_speed.into());
        }
        if self.contact_threshold > 0.0 {
            m.insert("contact_threshold".into(), self.contact_threshold.into());
        }
        if self.held > 0 {
            m.insert("integral_held_instants".into(), self.held.into());
        }
        m
    }
}

/// The state a law with a force filter (in its task law) and a normal force loop exposes for
/// linearisation: the filter's f̂, then the loop's integral (shared by the force and parallel laws).
fn force_loop_state_len(law: &TaskLaw) -> usize {
    law.filter_state_len() + 1
}

/// The names of [`force_loop_state_len`]'s states.
fn force_loop_state_names(law: &TaskLaw) -> Vec<String> {
    let mut names = law.filter_state_names();
    names.push("force_integral".into());
    names
}

/// Writes the states of [`force_loop_state_len`] into `out`.
fn force_loop_state(law: &TaskLaw, force: &NormalForceLoop, out: &mut [f64]) {
    law.filter_state(out);
    out[law.filter_state_len()] = force.pi.integral;
}

/// Sets the states of [`force_loop_state_len`] from `s`.
fn set_force_loop_state(law: &mut TaskLaw, force: &mut NormalForceLoop, s: &[f64]) {
    law.set_filter_state(s);
    force.pi.integral = s[law.filter_state_len()];
}

/// `force`: force control with an inner position loop.
pub struct ForceControl {
    law: TaskLaw,
    force: NormalForceLoop,
    inner_kp: DVector<f64>,
    inner_kd: DVector<f64>,
    /// The surface's rest point along the task axes.
    point_t: DVector<f64>,
    /// x_F, the position target, and p − x_d (scratch).
    x_f: DVector<f64>,
    offset: DVector<f64>,
    /// K_Di / K_Pi along n, s ([`LoopState::lead_time`]).
    lead_time: f64,
}

impl ForceControl {
    /// On the skeleton `law` (with its force filter), the force loop `force` and the inner
    /// loop's gains per task axis.
    pub fn new(
        law: TaskLaw,
        force: NormalForceLoop,
        inner_kp: DVector<f64>,
        inner_kd: DVector<f64>,
    ) -> Self {
        let m = law.dim();
        let along = |k: &DVector<f64>| force.normal_t.component_mul(&force.normal_t).dot(k);
        let (kp_n, kd_n) = (along(&inner_kp), along(&inner_kd));
        Self {
            point_t: law.task.select(&force.surface.point),
            // Without a position gain along n no lead moves the tool: h is then the tool's depth.
            lead_time: if kp_n > 0.0 { kd_n / kp_n } else { 0.0 },
            law,
            force,
            inner_kp,
            inner_kd,
            x_f: DVector::zeros(m),
            offset: DVector::zeros(m),
        }
    }

    /// P only on a plate of stiffness K with an exact model: δ = K_F fd / (1 + K_F K), so the
    /// force settles at fd K_F K / (1 + K_F K) (docs/interaction_control.md).
    pub fn p_equilibrium_force(kf: f64, fd: f64, k: f64) -> f64 {
        fd * kf * k / (1.0 + kf * k)
    }

    /// x_F into `self.x_f`: x_d across n; along n, δ_F below the rest surface.
    fn position_target(&mut self) {
        let (n, x_d) = (&self.force.normal_t, &self.law.desired.pos);
        self.offset.copy_from(&self.point_t);
        self.offset -= x_d;
        let along = self.offset.dot(n) - self.force.pi.depth;
        for i in 0..self.x_f.len() {
            self.x_f[i] = x_d[i] + n[i] * along;
        }
    }
}

impl Controller for ForceControl {
    fn name(&self) -> &'static str {
        "force"
    }

    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        let mut f = self.law.sense_force(input);
        self.law.start(self.name(), input)?;
        let at = LoopState {
            saturated: self.law.saturated(),
            tool_depth: self.force.surface.depth(&self.law.task.state().x_world),
            base_depth: 0.0,
            lead_time: self.lead_time,
        };
        if self.force.update(&f, input, at) {
            f = self.law.restart_force(input);
        }
        self.position_target();
        let TaskLaw {
            task,
            desired: d,
            error,
            f_t,
            a,
            ..
        } = &mut self.law;
        task.error_into(&self.x_f, error);
        let state = task.state();
        // Across n the reference's own motion is fed forward; along n only damping (−K_Di ẋ).
        let n = &self.force.normal_t;
        let (n_v, n_a) = (n.dot(&d.vel), n.dot(&d.acc));
        for i in 0..a.len() {
            let v_t = d.vel[i] - n[i] * n_v;
            let a_t = d.acc[i] - n[i] * n_a;
            a[i] = a_t + self.inner_kd[i] * (v_t - state.xd[i]) + self.inner_kp[i] * error[i];
        }
        self.force.normal_part_into(task, &f, f_t);
        self.law.resolve(input, true, tau)
    }

    fn port_gravity(&mut self, q: &[f64], gravity: &mut DVector<f64>) -> bool {
        self.law.gravity_into(q, gravity);
        true
    }

    /// The inner loop's spring ½ eᵀ Λ̃ K_Pi e on e = x_F − x (K_Pi in 1/s², acting on the tool as
    /// the stiffness Λ̃ K_Pi through the internal model's task inertia Λ̃), with x_F where the force
    /// loop put it; the force error's own path (K_F, K_I) stores nothing of its own.
    fn stored_energy(&mut self, q: &[f64]) -> Option<f64> {
        self.law.inner_spring_energy(q, &self.inner_kp)
    }

    fn signal_names(&self) -> Vec<String> {
        NormalForceLoop::signal_names()
    }

    fn signals(&self, out: &mut [f64]) {
        self.force.signals(out)
    }

    /// The filter's f̂ (with a cut-off), then the force loop's integral.
    fn state_len(&self) -> usize {
        force_loop_state_len(&self.law)
    }

    fn state_names(&self) -> Vec<String> {
        force_loop_state_names(&self.law)
    }

    fn state(&self, out: &mut [f64]) {
        force_loop_state(&self.law, &self.force, out)
    }

    fn set_state(&mut self, s: &[f64]) {
        set_force_loop_state(&mut self.law, &mut self.force, s)
    }

    fn filtered_force(&self) -> Option<Vector3<f64>> {
        self.law.filtered_force()
    }

    fn info(&self) -> serde_json::Map<String, serde_json::Value> {
        self.force.info(self.law.info(
            "inner a = K_Pi (x_F - x) - K_Di xd, x_F = x_d across n and depth_F = K_F e + K_I int(e) below the surface along n, e = fd - n.f",
            &[("inner_kp", &self.inner_kp), ("inner_kd", &self.inner_kd)],
        ))
    }
}

/// `parallel_force_position`: position control with the force loop's depth added to the
/// reference along the surface normal; with K_I > 0 the force loop dominates along n.
pub struct ParallelForcePosition {
    law: TaskLaw,
    force: NormalForceLoop,
    kp: DVector<f64>,
    kd: DVector<f64>,
    /// x_d − n δ_F, the position reference pushed in along the normal.
    x_ref: DVector<f64>,
    /// The surface's rest point along the task axes, and p − x_d (scratch).
    point_t: DVector<f64>,
    offset: DVector<f64>,
}

impl ParallelForcePosition {
    /// On the skeleton `law` (with its force filter), the force loop `force` and the position
    /// loop's gains per task axis.
    pub fn new(law: TaskLaw, force: NormalForceLoop, kp: DVector<f64>, kd: DVector<f64>) -> Self {
        let m = law.dim();
        Self {
            point_t: law.task.select(&force.surface.point),
            law,
            force,
            kp,
            kd,
            x_ref: DVector::zeros(m),
            offset: DVector::zeros(m),
        }
    }

    /// P only on a plate of stiffness K with an exact model: δ = (δ_d + K_F fd)/(1 + K_F K),
    /// δ_d the target's depth below the rest surface; returns the settled pressing force K δ.
    pub fn p_equilibrium_force(kf: f64, fd: f64, k: f64, target_depth: f64) -> f64 {
        k * (target_depth + kf * fd) / (1.0 + kf * k)
    }
}

impl Controller for ParallelForcePosition {
    fn name(&self) -> &'static str {
        "parallel_force_position"
    }

    fn compute(&mut self, input: &ControlInput, tau: &mut [f64]) -> Result<(), ControlError> {
        let mut f = self.law.sense_force(input);
        self.law.start(self.name(), input)?;
        self.offset.copy_from(&self.point_t);
        self.offset -= &self.law.desired.pos;
        let at = LoopState {
            saturated: self.law.saturated(),
            tool_depth: self.force.surface.depth(&self.law.task.state().x_world),
            base_depth: self.offset.dot(&self.force.normal_t),
            lead_time: 0.0,
        };
        if self.force.update(&f, input, at) {
            f = self.law.restart_force(input);
        }
        let TaskLaw {
            task,
            desired: d,
            error,
            f_t,
            a,
            ..
        } = &mut self.law;
        let state = task.state();
        let (n, depth) = (&self.force.normal_t, self.force.pi.depth);
        for i in 0..self.x_ref.len() {
            self.x_ref[i] = d.pos[i] - n[i] * depth;
        }
        task.error_into(&self.x_ref, error);
        if let Some(rate) = self.force.approach_rate() {
            // Contact lost: along n the reference moves as the approach does (ẋ_ref · n = −ḣ),
            // not as x_d does, so that the tool comes back at the approach's speed.
            let (n_v, n_a) = (n.dot(&d.vel), n.dot(&d.acc));
            for i in 0..a.len() {
                d.vel[i] -= n[i] * (n_v + rate);
                d.acc[i] -= n[i] * n_a;
            }
        }
        for i in 0..a.len() {
            a[i] = d.acc[i] + self.kd[i] * (d.vel[i] - state.xd[i]) + self.kp[i] * error[i];
        }
        self.force.normal_part_into(task, &f, f_t);
        self.law.resolve(input, true, tau)
    }

    fn port_gravity(&mut self, q: &[f64], gravity: &mut DVector<f64>) -> bool {
        self.law.gravity_into(q, gravity);
        true
    }

    /// The position loop's spring ½ eᵀ Λ̃ K_P e on e = x_d − n δ_F − x (K_P in 1/s², acting on
    /// the tool as Λ̃ K_P through the internal model's task inertia Λ̃).
    fn stored_energy(&mut self, q: &[f64]) -> Option<f64> {
        self.law.inner_spring_energy(q, &self.kp)
    }

    fn signal_names(&self) -> Vec<String> {
        NormalForceLoop::signal_names()
    }

    fn signals(&self, out: &mut [f64]) {
        self.force.signals(out)
    }

    /// The filter's f̂ (with a cut-off), then the force loop's integral.
    fn state_len(&self) -> usize {
        force_loop_state_len(&self.law)
    }

    fn state_names(&self) -> Vec<String> {
        force_loop_state_names(&self.law)
    }

    fn state(&self, out: &mut [f64]) {
        force_loop_state(&self.law, &self.force, out)
    }

    fn set_state(&mut self, s: &[f64]) {
        set_force_loop_state(&mut self.law, &mut self.force, s)
    }

    fn filtered_force(&self) -> Option<Vector3<f64>> {
        self.law.filtered_force()
    }

    fn info(&self) -> serde_json::Map<String, serde_json::Value> {
        self.force.info(self.law.info(
            "a = xdd_d + K_D (xd_d - xd) + K_P (x_d - n depth_F - x), depth_F = K_F e + K_I int(e), e = fd - n.f",
            &[("kp", &self.kp), ("kd", &self.kd)],
        ))
    }
}

#[cfg(test)]
mod tests {
    //! Static checks without a plant: at the equilibrium docs/interaction_control.md predicts,
    //! each law's torque balances gravity and the contact force exactly (q̈ = 0 with q̇ = 0).
    use super::*;
    use crate::control::force_filter::ForceFilter;
    use crate::dynamics::{Dynamics, GenericDynamics};
    use crate::multibody::Model;
    use crate::plant::Sensors;
    use crate::reference::RefSample;
    use nalgebra::Isometry3;
    use std::sync::Arc;

    const Z_REST: f64 = 0.25;

    fn scara() -> Arc<Model> {
        crate::testing::robot("scara3")
    }

    fn task(m: &Arc<Model>) -> EeTask {
        EeTask::new(m.clone(), Isometry3::identity()).unwrap()
    }

    /// The skeleton on the scara's position task with the exact generic model, filtering at
    /// `cutoff_hz` (None: the filter passes the force through).
    fn skeleton(m: &Arc<Model>, cutoff_hz: Option<f64>) -> TaskLaw {
        TaskLaw::new(task(m), Box::new(GenericDynamics::new(m.clone())))
            .with_filter(ForceFilter::new(cutoff_hz))
    }

    fn plate() -> ContactSurface {
        ContactSurface {
            point: Vector3::new(0.645, 0.373, Z_REST),
            normal: Vector3::z_axis(),
        }
    }

    /// q with the ee at (x, y from q1 = 0, q2 = 1.2) and height z: scara3's tip is at 0.75 − q3.
    fn q_at(z: f64) -> [f64; 3] {
        [0.0, 1.2, 0.75 - z]
    }

    /// τ + Jᵀ f − g(q): zero when the law holds the robot at rest against the force f.
    fn static_residual(m: &Arc<Model>, q: &[f64], tau: &[f64], f: &Vector3<f64>) -> f64 {
        let mut t = task(m);
        let f_t = t.select(f);
        let s = t.eval(q, &[0.0; 3]);
        let mut g = DVector::zeros(3);
        GenericDynamics::new(m.clone()).gravity(q, &mut g);
        let r = DVector::from_column_slice(tau) + s.jacobian.transpose() * f_t - g;
        r.amax()
    }

    /// 20 steps at the plate's rest surface feeling 6 N, more than any law's f_d here: the force
    /// integral winds negative.
    fn press_too_hard(c: &mut dyn Controller, x: f64, y: f64) {
        for _ in 0..20 {
            compute(c, &q_at(Z_REST), Vector3::new(0.0, 0.0, 6.0), [x, y, 0.2]);
        }
    }

    fn compute(c: &mut dyn Controller, q: &[f64], f: Vector3<f64>, x_d: [f64; 3]) -> [f64; 3] {
        let sensors = Sensors {
            t: 0.0,
            q,
            qd: &[0.0; 3],
            force: f,
        };
        let reference = RefSample::at_rest(&DVector::from_row_slice(&x_d));
        let input = ControlInput {
            t: 0.0,
            dt: 1e-3,
            sensors: &sensors,
            reference: &reference,
            model: None,
        };
        let mut tau = [0.0; 3];
        c.compute(&input, &mut tau).unwrap();
        tau
    }

    /// The ee's (x, y) at q_at(·).
    fn xy(m: &Arc<Model>) -> (f64, f64) {
        let x = task(m).eval(&q_at(0.3), &[0.0; 3]).x_world;
        (x.x, x.y)
    }

    #[test]
    fn impedance_holds_the_compliance_equilibrium() {
        let m = scara();
        let (x, y) = xy(&m);
        let (kp, k, z_d) = (50.0, 10.0, 0.2);
        let z = (kp * z_d + k * Z_REST) / (kp + k);
        let f = Vector3::new(0.0, 0.0, k * (Z_REST - z));
        let gains = |v: f64| DVector::from_element(3, v);
        let mut c = Impedance::new(skeleton(&m, None), gains(1.0), gains(15.0), gains(kp));
        let q = q_at(z);
        let tau = compute(&mut c, &q, f, [x, y, z_d]);
        // Exact arithmetic up to O(1) matrix solves: 1e-12.
        assert!(static_residual(&m, &q, &tau, &f) < 1e-12, "{tau:?}");
        // 1 mm higher with the same force the law is not at rest.
        let q = q_at(z + 1e-3);
        let tau = compute(&mut c, &q, f, [x, y, z_d]);
        assert!(static_residual(&m, &q, &tau, &f) > 1e-3);
    }

    #[test]
    fn admittance_frame_settles_at_xd_plus_f_over_kp_and_is_stable_for_any_gain() {
        let (md, kd, kp) = (
            DVector::from_element(1, 1.0),
            DVector::from_element(1, 15.0),
            DVector::from_element(1, 50.0),
        );
        let (x_d, zero) = (DVector::from_element(1, 0.2), DVector::zeros(1));
        let f = DVector::from_element(1, 0.5);
        let (mut x, mut v) = (DVector::from_element(1, 0.4), DVector::zeros(1));
        let mut acc = DVector::zeros(1);
        for _ in 0..20_000 {
            Admittance::advance_frame(
                &mut x,
                &mut v,
                (&md, &kd, &kp),
                (&x_d, &zero, &zero),
                &f,
                1e-3,
                &mut acc,
            );
        }
        // K_P (x_d − x_c) = −f: x_c = 0.2 + 0.5 / 50; 20 s of a ζ ≈ 1 mode leave rounding only.
        assert!((x[0] - 0.21).abs() < 1e-12, "{}", x[0]);
        // Backward Euler: gains that would make explicit Euler explode (k dt² / m = 1e4) stay bounded.
        let stiff = (
            DVector::from_element(1, 1e-3),
            DVector::from_element(1, 1e3),
            DVector::from_element(1, 1e7),
        );
        let (mut x, mut v) = (DVector::from_element(1, 0.4), DVector::zeros(1));
        for _ in 0..1000 {
            Admittance::advance_frame(
                &mut x,
                &mut v,
                (&stiff.0, &stiff.1, &stiff.2),
                (&x_d, &zero, &zero),
                &f,
                1e-3,
                &mut acc,
            );
            assert!(x[0].abs() < 1.0);
        }
        assert!((x[0] - (0.2 + 0.5 / 1e7)).abs() < 1e-9);
    }

    #[test]
    fn admittance_at_rest_on_its_frame_balances_the_force() {
        let m = scara();
        let (x, y) = xy(&m);
        let (kp, z_d) = (50.0, 0.2);
        let f = Vector3::new(0.0, 0.0, 0.4);
        // Frame equilibrium x_c = x_d + f / K_P, and the robot sits on it.
        let z = z_d + f.z / kp;
        let gains = |v: f64| DVector::from_element(3, v);
        let mut c = Admittance::new(
            skeleton(&m, Some(20.0)),
            (gains(1.0), gains(15.0), gains(kp)),
            (gains(2500.0), gains(100.0)),
        );
        let q = q_at(z);
        // The frame starts on the ee (at rest); with x_d + f/K_P = x it never moves.
        let mut tau = [0.0; 3];
        for _ in 0..10 {
            tau = compute(&mut c, &q, f, [x, y, z_d]);
        }
        assert!(static_residual(&m, &q, &tau, &f) < 1e-9, "{tau:?}");
        assert_eq!(c.filtered_force(), Some(f));
        let mut signals = [0.0; 3];
        c.signals(&mut signals);
        assert_eq!(c.signal_names()[2], "xc_z");
        assert!((signals[2] - z).abs() < 1e-12, "{signals:?}");
    }

    #[test]
    fn force_p_law_holds_its_closed_form_depth() {
        let m = scara();
        let (x, y) = xy(&m);
        let (kf, fd, k) = (5.0, 0.5, 10.0);
        let f_eq = ForceControl::p_equilibrium_force(kf, fd, k);
        let z = Z_REST - f_eq / k;
        let gains = |v: f64| DVector::from_element(3, v);
        let mut c = ForceControl::new(
            skeleton(&m, None),
            NormalForceLoop::new(&task(&m), plate(), NormalForcePi::new(kf, 0.0, fd)),
            gains(40.0),
            gains(300.0),
        );
        let f = Vector3::new(0.0, 0.0, f_eq);
        let q = q_at(z);
        // The reference's z is irrelevant to the force law: only its x, y count.
        let tau = compute(&mut c, &q, f, [x, y, 0.123]);
        assert!(static_residual(&m, &q, &tau, &f) < 1e-12, "{tau:?}");
        assert!((c.force.pi.depth - f_eq / k).abs() < 1e-15);
    }

    #[test]
    fn parallel_p_law_holds_its_closed_form_depth() {
        let m = scara();
        let (x, y) = xy(&m);
        let (kf, fd, k, z_d) = (0.05, 0.3, 10.0, 0.2);
        let f_eq = ParallelForcePosition::p_equilibrium_force(kf, fd, k, Z_REST - z_d);
        let z = Z_REST - f_eq / k;
        let gains = |v: f64| DVector::from_element(3, v);
        let mut c = ParallelForcePosition::new(
            skeleton(&m, None),
            NormalForceLoop::new(&task(&m), plate(), NormalForcePi::new(kf, 0.0, fd)),
            gains(400.0),
            gains(40.0),
        );
        let f = Vector3::new(0.0, 0.0, f_eq);
        let q = q_at(z);
        let tau = compute(&mut c, &q, f, [x, y, z_d]);
        assert!(static_residual(&m, &q, &tau, &f) < 1e-11, "{tau:?}");
    }

    /// `parallel_force_position` on the scara with a P + I force loop, told `limits`.
    fn parallel_pi(m: &Arc<Model>, limits: Option<Vec<f64>>) -> ParallelForcePosition {
        let gains = |v: f64| DVector::from_element(3, v);
        ParallelForcePosition::new(
            skeleton(m, Some(50.0)).with_effort_limits(limits),
            NormalForceLoop::new(&task(m), plate(), NormalForcePi::new(0.01, 0.5, 2.0)),
            gains(400.0),
            gains(40.0),
        )
    }

    #[test]
    fn anti_windup_holds_the_integral_while_saturated_and_is_inert_otherwise() {
        let m = scara();
        let (x, y) = xy(&m);
        let q = q_at(Z_REST - 1e-3);
        let f = Vector3::new(0.0, 0.0, 0.5);
        let mut plain = parallel_pi(&m, None);
        let mut roomy = parallel_pi(&m, Some(vec![1e9; 3]));
        let mut tight = parallel_pi(&m, Some(vec![1e-3; 3]));
        let mut signals = ([0.0; 3], [0.0; 3]);
        for k in 0..50 {
            let tau = compute(&mut plain, &q, f, [x, y, 0.2]);
            // Limits that are never reached change nothing, bit for bit.
            assert_eq!(compute(&mut roomy, &q, f, [x, y, 0.2]), tau, "step {k}");
            plain.signals(&mut signals.0);
            roomy.signals(&mut signals.1);
            assert_eq!(signals.0, signals.1);
            assert!(!roomy.law.saturated());
            compute(&mut tight, &q, f, [x, y, 0.2]);
            assert!(tight.law.saturated());
        }
        // Too little force in contact: the plain integral grows every step, 0.5 · 1.5 · 1e-3 m;
        // the saturated one advanced once (at the first instant, before any saturation was
        // seen) and was held since.
        let step = 0.5 * 1.5 * 1e-3;
        assert!((plain.force.pi().integral - 50.0 * step).abs() < 1e-15);
        assert_eq!(tight.force.pi().integral, step);
        assert_eq!(tight.info()["integral_held_instants"], 49);
        assert!(plain.info().get("integral_held_instants").is_none());
    }

    #[test]
    fn after_a_contact_loss_the_reference_comes_back_at_the_approach_speed() {
        let m = scara();
        let (x, y) = xy(&m);
        let (kf, ki, fd, v_a) = (0.01, 0.5, 2.0, 0.02);
        let gains = |v: f64| DVector::from_element(3, v);
        let mut c = ForceControl::new(
            skeleton(&m, Some(50.0)),
            NormalForceLoop::new(&task(&m), plate(), NormalForcePi::new(kf, ki, fd))
                .with_approach_speed(v_a),
            gains(400.0),
            gains(40.0),
        );
        let free = Vector3::zeros();
        // Before the first touch no force is no loss: the plain P command K_F fd.
        let above = q_at(Z_REST + 0.01);
        compute(&mut c, &above, free, [x, y, 0.2]);
        assert_eq!((c.force.pi().depth, c.force.losses()), (kf * fd, 0));
        // Touching with too much force: the integral goes negative (it would pull the tool off).
        press_too_hard(&mut c, x, y);
        let held = c.force.pi().integral;
        assert!(held < 0.0);
        // The tool bounces 1 cm above the surface: the depth command leads it by v_a K_Di/K_Pi
        // (the inner loop then moves it at v_a), the integral held, no force cancelled.
        for k in 1..=10 {
            compute(&mut c, &above, free, [x, y, 0.2]);
            let want = -0.01 + v_a * 40.0 / 400.0;
            assert!((c.force.pi().depth - want).abs() < 1e-15, "step {k}");
            assert_eq!(c.force.approach_rate(), Some(v_a));
            assert_eq!(c.force.pi().integral, held);
        }
        assert_eq!(c.force.losses(), 1);
        assert_eq!(c.filtered_force(), Some(free));
        // Re-contact: the PI takes over where the approach stopped (at zero force it would
        // command that depth) and runs again.
        let h = c.force.pi().depth;
        let f = Vector3::new(0.0, 0.0, 0.1);
        compute(&mut c, &q_at(Z_REST), f, [x, y, 0.2]);
        let f_w = 0.1; // the filter restarted at 0; one step of it on 0.1 N
        let alpha = ForceFilter::new(Some(50.0)).alpha(1e-3);
        let e = fd - alpha * f_w;
        let integral = h - kf * fd + ki * e * 1e-3;
        assert!((c.force.pi().integral - integral).abs() < 1e-15);
        assert!((c.force.pi().depth - (kf * e + integral)).abs() < 1e-15);
        assert_eq!(c.force.approach_rate(), None);
        assert_eq!(c.info()["contact_losses"], 1);
    }

    #[test]
    fn the_parallel_law_servos_the_tool_back_at_the_approach_speed() {
        let m = scara();
        let (x, y) = xy(&m);
        let mut c = parallel_pi(&m, None);
        press_too_hard(&mut c, x, y);
        // 1 cm above the surface, no force: the reference sits on the tool along n and moves
        // in at v_a, so the commanded acceleration along z is K_D (−v_a − 0).
        compute(&mut c, &q_at(Z_REST + 0.01), Vector3::zeros(), [x, y, 0.2]);
        let base = Z_REST - 0.2;
        assert!((c.force.pi().depth - (-0.01 - base)).abs() < 1e-12);
        assert!(
            (c.law.a[2] + 40.0 * DEFAULT_APPROACH_SPEED).abs() < 1e-9,
            "{}",
            c.law.a[2]
        );
        assert_eq!(c.force.losses(), 1);
    }

    #[test]
    fn force_integral_runs_only_in_contact_and_pushes_deeper_when_force_is_low() {
        let mut pi = NormalForcePi::new(0.1, 2.0, 1.0);
        // Approach: no contact, no wind-up; the P part alone asks for K_F fd = 0.1 m depth.
        for _ in 0..100 {
            assert_eq!(pi.update(0.0, false, 1e-3), 0.1);
        }
        assert_eq!(pi.integral, 0.0);
        // Touching with too little force: the depth command grows.
        let d0 = pi.update(0.5, true, 1e-3);
        let d1 = pi.update(0.5, true, 1e-3);
        assert!(d1 > d0 && pi.integral > 0.0);
        // Too much force: it shrinks.
        let d2 = pi.update(2.0, true, 1e-3);
        assert!(d2 < d1);
        // The pressing force is n · f: a force on the robot along +n is a push on the wall.
        let s = plate();
        assert_eq!(s.pressing_force(&Vector3::new(1.0, 2.0, 3.0)), 3.0);
        assert!((s.depth(&Vector3::new(0.0, 0.0, 0.2)) - 0.05).abs() < 1e-15);
    }
}
