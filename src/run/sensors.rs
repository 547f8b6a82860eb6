//! The sensor stage of a run (`[sensors]`): what the controller measures instead of the true
//! state. The laws (and a caller reading [`super::Run::observation`] or
//! [`super::Run::model_state`]) see only the sensed values; the trace keeps the true ones in
//! `q*`, `qd*`, `f_*` and adds `q_sensed*`, `qd_sensed*`, `f_sensed_*` for each channel that has
//! a model.
//!
//! Sensing happens at control instants (every k physics steps) and its value is held in between,
//! as a sampled drive's is. Each sample of a channel, axis by axis, is made in this order:
//!
//! 1. delay: the true value `delay` control periods ago (a ring of `delay + 1` samples allocated
//!    when the run is built; before the run has that many, the oldest is the first sample, as
//!    a sensor that read the initial state while the arm rested);
//! 2. `+ bias + noise_std · z`, z a standard normal draw;
//! 3. quantisation: rounded to the nearest multiple of `resolution` (when > 0).
//!
//! The velocity may instead be `source = "differentiated"`: `(q_s[k] − q_s[k−1]) / T` of the
//! sensed q (the true q where `[sensors.q]` has no model) over one control period T, as an
//! encoder-based drive estimates it; it is 0 at the first instant, which has no sample before it.
//!
//! The noise is a SplitMix64 stream (`crate::random`) turned Gaussian by Box–Muller:
//! small, exact to reproduce on every platform, and one independent stream per channel (seeded by
//! `sensors.seed` and the channel), so adding a force model does not change the joints' noise.

use crate::plant::Sensors;
use crate::random::SplitMix64;
use crate::scene::{ChannelConfig, PerAxis, SensorsConfig, VelocitySource};
use nalgebra::Vector3;

/// The trace columns of the sensed joint positions (`q_sensed0..`), with a `[sensors.q]` model.
pub const Q_SENSED_PREFIX: &str = "q_sensed";
/// The trace columns of the sensed joint velocities (`qd_sensed0..`), with a `[sensors.qd]` model.
pub const QD_SENSED_PREFIX: &str = "qd_sensed";
/// The trace columns of the sensed contact force, with a `[sensors.force]` model.
pub const F_SENSED_NAMES: [&str; 3] = ["f_sensed_x", "f_sensed_y", "f_sensed_z"];

/// Standard normal draws from a seeded SplitMix64 stream by the Box–Muller transform (each pair
/// of uniforms gives two draws; the second is kept for the next call).
#[derive(Debug, Clone)]
pub struct Gaussian {
    bits: SplitMix64,
    spare: Option<f64>,
}

impl Gaussian {
    /// Stream `stream` of `seed`: distinct streams of one seed are independent.
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut mixing = SplitMix64::new(seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
        // One draw mixes the stream number into the whole state before the first sample.
        Gaussian {
            bits: SplitMix64::new(mixing.next_u64()),
            spare: None,
        }
    }

    /// Uniform on (0, 1], 53 random bits (never 0, so that ln u is finite).
    fn uniform(&mut self) -> f64 {
        ((self.bits.next_u64() >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64)
    }

    /// One standard normal draw.
    pub fn sample(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let r = (-2.0 * self.uniform().ln()).sqrt();
        let (sin, cos) = (std::f64::consts::TAU * self.uniform()).sin_cos();
        self.spare = Some(r * sin);
        r * cos
    }
}

/// One channel's model over any number of axes (joints; 3 for the force, 6 for a wrench).
#[derive(Debug, Clone)]
pub(super) struct Channel {
    noise_std: Vec<f64>,
    bias: Vec<f64>,
    resolution: Vec<f64>,
    /// The latest `delay + 1` true samples, `slots` blocks of one value per axis.
    ring: Vec<f64>,
    slots: usize,
    /// The block the next true sample overwrites.
    head: usize,
    primed: bool,
    noise: Gaussian,
    /// The latest sensed sample.
    pub(super) out: Vec<f64>,
}

impl Channel {
    /// The model of `config` for `n` axes (lengths and ranges were checked when the scene was
    /// loaded).
    pub(super) fn new(config: &ChannelConfig, n: usize, noise: Gaussian) -> Self {
        let per_axis = |v: &Option<PerAxis>| {
            v.as_ref()
                .and_then(|v| v.resolve(n))
                .unwrap_or_else(|| vec![0.0; n])
        };
        let slots = config.delay.map_or(0, |d| d as usize) + 1;
        Channel {
            noise_std: per_axis(&config.noise_std),
            bias: per_axis(&config.bias),
            resolution: per_axis(&config.resolution),
            ring: vec![0.0; slots * n],
            slots,
            head: 0,
            primed: false,
            noise,
            out: vec![0.0; n],
        }
    }

    /// Takes the true value of this instant and makes the sensed one (delay, then bias and
    /// noise, then quantisation).
    pub(super) fn sample(&mut self, truth: &[f64]) {
        let n = truth.len();
        if !self.primed {
            for block in self.ring.chunks_exact_mut(n) {
                block.copy_from_slice(truth);
            }
            self.primed = true;
        }
        self.ring[self.head * n..(self.head + 1) * n].copy_from_slice(truth);
        // The oldest block is the one `delay` instants back (this one when delay = 0).
        let oldest = (self.head + 1) % self.slots;
        let delayed = &self.ring[oldest * n..(oldest + 1) * n];
        for (i, out) in self.out.iter_mut().enumerate() {
            let mut x = delayed[i] + self.bias[i];
            if self.noise_std[i] > 0.0 {
                x += self.noise_std[i] * self.noise.sample();
            }
            *out = quantise(x, self.resolution[i]);
        }
        self.head = oldest;
    }
}

/// `x` rounded to the nearest multiple of `step` (unchanged for step 0).
fn quantise(x: f64, step: f64) -> f64 {
    if step > 0.0 {
        (x / step).round() * step
    } else {
        x
    }
}

/// Where the sensed velocity comes from.
#[derive(Debug, Clone)]
enum Velocity {
    /// No model: the true q̇.
    True,
    /// The channel's model applied to the true q̇.
    Measured(Channel),
    /// The backward difference of the sensed q.
    Differentiated {
        previous: Vec<f64>,
        primed: bool,
        out: Vec<f64>,
    },
}

/// The stage's state for one run; buffers made once.
pub(super) struct SensorStage {
    q: Option<Channel>,
    qd: Velocity,
    force: Option<Channel>,
    /// The sensed force as the laws read it.
    force_out: Vector3<f64>,
    /// The control period T, s.
    period: f64,
    /// The step of the latest sample.
    at: Option<usize>,
}

impl SensorStage {
    /// The stage `config` describes for `n` joints sampled every `period` seconds.
    pub fn new(config: &SensorsConfig, n: usize, period: f64) -> Self {
        let seed = config.seed;
        let qd = match &config.qd {
            None => Velocity::True,
            Some(c) if c.source == Some(VelocitySource::Differentiated) => {
                Velocity::Differentiated {
                    previous: vec![0.0; n],
                    primed: false,
                    out: vec![0.0; n],
                }
            }
            Some(c) => Velocity::Measured(Channel::new(c, n, Gaussian::new(seed, 2))),
        };
        SensorStage {
            q: config
                .q
                .as_ref()
                .map(|c| Channel::new(c, n, Gaussian::new(seed, 1))),
            qd,
            force: config
                .force
                .as_ref()
                .map(|c| Channel::new(c, 3, Gaussian::new(seed, 3))),
            force_out: Vector3::zeros(),
            period,
            at: None,
        }
    }

    /// Samples the true state of step `k` (a control instant), once however often it is asked.
    pub fn sample(&mut self, k: usize, truth: &Sensors) {
        if self.at == Some(k) {
            return;
        }
        self.at = Some(k);
        if let Some(q) = &mut self.q {
            q.sample(truth.q);
        }
        let q_sensed = self.q.as_ref().map_or(truth.q, |q| &q.out);
        match &mut self.qd {
            Velocity::True => {}
            Velocity::Measured(qd) => qd.sample(truth.qd),
            Velocity::Differentiated {
                previous,
                primed,
                out,
            } => {
                if !*primed {
                    previous.copy_from_slice(q_sensed);
                    *primed = true;
                }
                for ((v, now), before) in out.iter_mut().zip(q_sensed).zip(previous.iter()) {
                    *v = (now - before) / self.period;
                }
                previous.copy_from_slice(q_sensed);
            }
        }
        if let Some(force) = &mut self.force {
            force.sample(truth.force.as_slice());
            self.force_out = Vector3::from_column_slice(&force.out);
        }
    }

    /// What the controller reads: the latest sensed value of each modelled channel, the true
    /// value of the others.
    pub fn view<'a>(&'a self, truth: Sensors<'a>) -> Sensors<'a> {
        Sensors {
            t: truth.t,
            q: self.q.as_ref().map_or(truth.q, |q| &q.out),
            qd: match &self.qd {
                Velocity::True => truth.qd,
                Velocity::Measured(qd) => &qd.out,
                Velocity::Differentiated { out, .. } => out,
            },
            force: if self.force.is_some() {
                self.force_out
            } else {
                truth.force
            },
        }
    }

    /// The trace columns of the modelled channels, in the order [`SensorStage::fill`] writes.
    pub fn column_names(&self, n: usize) -> Vec<String> {
        let mut names = Vec::new();
        if self.q.is_some() {
            names.extend((0..n).map(|i| format!("{Q_SENSED_PREFIX}{i}")));
        }
        if !matches!(self.qd, Velocity::True) {
            names.extend((0..n).map(|i| format!("{QD_SENSED_PREFIX}{i}")));
        }
        if self.force.is_some() {
            names.extend(F_SENSED_NAMES.iter().map(|s| s.to_string()));
        }
        names
    }

    /// Writes the latest sensed values into the sample's extras from their first column; returns
    /// the number of columns written.
    pub fn fill(&self, extras: &mut [(String, f64)]) -> usize {
        let q = self.q.as_ref().map(|q| q.out.as_slice());
        let qd = match &self.qd {
            Velocity::True => None,
            Velocity::Measured(qd) => Some(qd.out.as_slice()),
            Velocity::Differentiated { out, .. } => Some(out.as_slice()),
        };
        let force = self.force.is_some().then(|| self.force_out.as_slice());
        let mut written = 0;
        for values in [q, qd, force].into_iter().flatten() {
            for (slot, v) in extras[written..].iter_mut().zip(values) {
                slot.1 = *v;
            }
            written += values.len();
        }
        written
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(text: &str, n: usize, seed: u64) -> Channel {
        let config: ChannelConfig = toml::from_str(text).unwrap();
        Channel::new(&config, n, Gaussian::new(seed, 1))
    }

    /// Mean and standard deviation of `samples` draws of one axis.
    fn moments(c: &mut Channel, truth: f64, samples: usize) -> (f64, f64) {
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..samples {
            c.sample(&[truth]);
            sum += c.out[0] - truth;
            sum2 += (c.out[0] - truth).powi(2);
        }
        let mean = sum / samples as f64;
        (mean, (sum2 / samples as f64 - mean * mean).sqrt())
    }

    #[test]
    fn the_noise_has_the_bias_for_mean_and_noise_std_for_deviation() {
        let mut c = channel("noise_std = 0.5\nbias = 0.2", 1, 7);
        let (mean, std) = moments(&mut c, 1.0, 100_000);
        assert!((mean - 0.2).abs() < 0.02 * 0.5, "mean {mean}");
        assert!((std - 0.5).abs() < 0.02 * 0.5, "std {std}");
    }

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let draws = |seed, stream| {
            let mut g = Gaussian::new(seed, stream);
            (0..8).map(|_| g.sample()).collect::<Vec<_>>()
        };
        assert_eq!(draws(3, 1), draws(3, 1));
        assert_ne!(draws(3, 1), draws(4, 1));
        assert_ne!(draws(3, 1), draws(3, 2));
    }

    #[test]
    fn quantised_values_are_multiples_within_half_a_step() {
        let mut c = channel("resolution = 0.01", 2, 0);
        for i in 0..1000 {
            let truth = [i as f64 * 0.001_234_5, -(i as f64) * 0.000_77];
            c.sample(&truth);
            for (out, t) in c.out.iter().zip(truth) {
                let m = out / 0.01;
                assert!((m - m.round()).abs() < 1e-9, "{out}");
                assert!((out - t).abs() <= 0.005 * (1.0 + 1e-12), "{out} {t}");
            }
        }
    }

    #[test]
    fn the_delay_shifts_by_whole_samples_and_starts_from_the_first() {
        let mut c = channel("delay = 3", 1, 0);
        let mut seen = Vec::new();
        for i in 0..10 {
            c.sample(&[i as f64]);
            seen.push(c.out[0]);
        }
        assert_eq!(seen, [0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    }

    #[test]
    fn the_differentiated_velocity_is_the_backward_difference_of_the_sensed_q() {
        let config: SensorsConfig =
            toml::from_str("[q]\nresolution = 0.001\n[qd]\nsource = \"differentiated\"").unwrap();
        let mut stage = SensorStage::new(&config, 1, 0.01);
        let mut previous = None;
        for k in 0..50 {
            let q = [(k as f64 * 0.1).sin()];
            let truth = Sensors {
                t: 0.0,
                q: &q,
                qd: &[0.0],
                force: Vector3::zeros(),
            };
            stage.sample(k, &truth);
            let seen = stage.view(truth);
            let expected = previous.map_or(0.0, |p| (seen.q[0] - p) / 0.01);
            assert_eq!(seen.qd[0], expected);
            previous = Some(seen.q[0]);
        }
    }
}
