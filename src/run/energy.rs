//! The run's energy audit (`[record] energy = true`, `armlab run --energy`): at every sample the
//! robot's kinetic energy T and gravity potential V, the environment's spring energy, the work
//! the controller did W_c, the work of the contacts on the robot W_e, the joint friction's loss
//! D, and the balance residual
//!
//! R(t) = (T − T₀) + (V − V₀) − W_c − W_e + D,
//!
//! what the plant itself put in (R > 0) or took out. W_c is summed here, exactly under the
//! zero-order hold: the torque τ the plant received after the actuators is constant over a
//! step, so its work is τᵀ(q(t+dt) − q(t)). W_e and D come from the plant
//! ([`crate::plant::Plant::energy_flows`]: states of its ODE on the analytic plant, estimates
//! on rapier); a plant without them leaves them NaN, and R with them. T and V are the dynamics
//! layer's ([`crate::dynamics::energy`]) over the plant's true model (its armature included).
//!
//! The summary's `energy` object: `residual_max` (max |R|), `residual_final` (R at the last
//! sample), `total_max` (max |T + V|, the scale the residual is judged against) and the split
//! of R into the steps with contacts and those without (`residual_contact`, `residual_free`).

use crate::dynamics::energy::{kinetic_energy_of, potential_energy_in};
use crate::dynamics::Dynamics;
use crate::multibody::{Data, Model};
use crate::plant::Plant;
use crate::scene::{ObjectConfig, Scene};
use nalgebra::DMatrix;
use std::sync::Arc;

/// The trace columns of the audit, J: T, V, the springs' energy, W_c, W_e, D, R.
pub const ENERGY_NAMES: [&str; 7] = [
    "energy_kinetic",
    "energy_potential",
    "energy_spring",
    "energy_controller",
    "energy_contact",
    "energy_friction",
    "energy_residual",
];

/// The audit's state for one run; buffers made once.
pub(super) struct EnergyStage {
    model: Arc<Model>,
    dynamics: Box<dyn Dynamics>,
    data: Data,
    mass: DMatrix<f64>,
    /// (object index, stiffness N/m) of each spring-mounted plate.
    springs: Vec<(usize, f64)>,
    /// q at the start of the step under way and the torque held over it.
    q_before: Vec<f64>,
    tau: Vec<f64>,
    /// T₀ + V₀, taken at the first sample.
    start: Option<f64>,
    work_controller: f64,
    /// Whether the step that ended at the current state had contacts.
    contact_step: bool,
    /// The latest sample's values, in [`ENERGY_NAMES`] order.
    values: [f64; 7],
    residual_max: f64,
    total_max: f64,
    residual_previous: f64,
    residual_free: f64,
    residual_contact: f64,
}

impl EnergyStage {
    /// The audit of a run of `scene` on `model`, T from `dynamics` (the plant's true model).
    pub(super) fn new(scene: &Scene, model: Arc<Model>, dynamics: Box<dyn Dynamics>) -> Self {
        let n = model.dof();
        let springs = scene
            .objects
            .iter()
            .enumerate()
            .filter_map(|(i, o)| match o {
                ObjectConfig::Wall(w) => w.stiffness.map(|k| (i, k)),
                _ => None,
            })
            .collect();
        Self {
            data: Data::new(&model),
            mass: DMatrix::zeros(n, n),
            model,
            dynamics,
            springs,
            q_before: vec![0.0; n],
            tau: vec![0.0; n],
            start: None,
            work_controller: 0.0,
            contact_step: false,
            values: [0.0; 7],
            residual_max: 0.0,
            total_max: 0.0,
            residual_previous: 0.0,
            residual_free: 0.0,
            residual_contact: 0.0,
        }
    }

    /// The columns it adds.
    pub(super) fn column_names() -> Vec<String> {
        ENERGY_NAMES.iter().map(|s| s.to_string()).collect()
    }

    /// Before the plant steps with `tau` held from the state `q`.
    pub(super) fn before_step(&mut self, q: &[f64], tau: &[f64]) {
        self.q_before.copy_from_slice(q);
        self.tau.copy_from_slice(tau);
    }

    /// After the step: the controller's work over it, τᵀ Δq; `contact` says whether the plant
    /// had contacts at its end.
    pub(super) fn after_step(&mut self, q: &[f64], contact: bool) {
        self.work_controller += self
            .tau
            .iter()
            .zip(q.iter().zip(&self.q_before))
            .map(|(t, (a, b))| t * (a - b))
            .sum::<f64>();
        self.contact_step = contact;
    }

    /// The audit at the plant's current state (a sample).
    pub(super) fn sample(&mut self, plant: &dyn Plant) {
        let sensors = plant.sensors();
        let kinetic = kinetic_energy_of(
            self.dynamics.as_mut(),
            sensors.q,
            sensors.qd,
            &mut self.mass,
        );
        let potential = potential_energy_in(&self.model, &mut self.data, sensors.q);
        let spring: f64 = self
            .springs
            .iter()
            .map(|&(i, k)| {
                let d = plant.plate_displacement(i).unwrap_or(0.0);
                0.5 * k * d * d
            })
            .sum();
        let (contact, friction) = plant
            .energy_flows()
            .map_or((f64::NAN, f64::NAN), |f| (f.contact_work, f.friction_loss));
        let total = kinetic + potential;
        let start = *self.start.get_or_insert(total);
        let residual = balance_residual(total - start, self.work_controller, contact, friction);
        self.values = [
            kinetic,
            potential,
            spring,
            self.work_controller,
            contact,
            friction,
            residual,
        ];
        self.total_max = self.total_max.max(total.abs());
        // NaN (a plant without flows, a state that blew up) is kept visible in the maximum.
        self.residual_max = if residual.is_nan() {
            f64::NAN
        } else {
            self.residual_max.max(residual.abs())
        };
        let increment = residual - self.residual_previous;
        if self.contact_step {
            self.residual_contact += increment;
        } else {
            self.residual_free += increment;
        }
        self.residual_previous = residual;
    }

    /// Writes the columns into `extras` (from its first slot); returns how many it wrote.
    pub(super) fn fill(&self, extras: &mut [(String, f64)]) -> usize {
        for (slot, v) in extras.iter_mut().zip(self.values) {
            slot.1 = v;
        }
        self.values.len()
    }

    /// The summary's `energy` object.
    pub(super) fn summary(&self) -> serde_json::Value {
        serde_json::json!({
            "residual_max": self.residual_max,
            "residual_final": self.values[6],
            "total_max": self.total_max,
            "residual_free": self.residual_free,
            "residual_contact": self.residual_contact,
        })
    }
}

/// R = ΔT + ΔV − W_c − W_e + D from the change of T + V since t = 0 and the three flows.
fn balance_residual(change: f64, controller: f64, contact: f64, friction: f64) -> f64 {
    change - controller - contact + friction
}
