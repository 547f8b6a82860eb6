//! First-order low-pass on the measured contact force (`[controller] force_filter_hz`).
//!
//! τ_f ḟ̂ + f̂ = f with τ_f = 1 / (2π f_c), discretised exactly for an input held over the control
//! period (zero-order hold): f̂ₖ = f̂ₖ₋₁ + α (fₖ − f̂ₖ₋₁), α = 1 − exp(−2π f_c dt). The exact form
//! keeps the filter stable and its cut-off right for any dt, even f_c dt ≫ 1 (then α → 1).

use nalgebra::Vector3;

/// The filter's state; without a cut-off it passes the force through unchanged.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceFilter {
    cutoff_hz: Option<f64>,
    state: Option<Vector3<f64>>,
}

impl ForceFilter {
    /// A low-pass at `cutoff_hz` (> 0), or a pass-through for `None`.
    pub fn new(cutoff_hz: Option<f64>) -> Self {
        Self {
            cutoff_hz,
            state: None,
        }
    }

    /// The cut-off frequency, Hz, if the filter filters.
    pub fn cutoff_hz(&self) -> Option<f64> {
        self.cutoff_hz
    }

    /// α of one step of length `dt` (1 = no filtering).
    pub fn alpha(&self, dt: f64) -> f64 {
        match self.cutoff_hz {
            Some(fc) => 1.0 - (-2.0 * std::f64::consts::PI * fc * dt).exp(),
            None => 1.0,
        }
    }

    /// Feeds the raw force measured now and returns the filtered one. The first sample
    /// initialises the state, so there is no start-up transient from zero.
    pub fn update(&mut self, raw: &Vector3<f64>, dt: f64) -> Vector3<f64> {
        let alpha = self.alpha(dt);
        let next = match self.state {
            Some(prev) => prev + (raw - prev) * alpha,
            None => *raw,
        };
        self.state = Some(next);
        next
    }

    /// Starts again from `raw`, as at the first sample: the memory of a force that no longer
    /// acts (a contact just lost) is dropped.
    pub fn restart(&mut self, raw: &Vector3<f64>) {
        self.state = Some(*raw);
    }

    /// The last filtered value, when a cut-off is set and a sample has been seen (what the
    /// recorder stores beside the raw force).
    pub fn filtered(&self) -> Option<Vector3<f64>> {
        self.cutoff_hz.and(self.state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pass_through_without_cutoff() {
        let mut f = ForceFilter::new(None);
        let x = Vector3::new(1.0, -2.0, 3.0);
        assert_eq!(f.update(&Vector3::zeros(), 1e-3), Vector3::zeros());
        assert_eq!(f.update(&x, 1e-3), x);
        assert_eq!(f.filtered(), None);
    }

    #[test]
    fn step_response_is_the_first_order_exponential() {
        let (fc, dt) = (5.0, 1e-3);
        let mut f = ForceFilter::new(Some(fc));
        f.update(&Vector3::zeros(), dt);
        let step = Vector3::new(0.0, 0.0, 2.0);
        let tau = 1.0 / (2.0 * std::f64::consts::PI * fc);
        let mut y = Vector3::zeros();
        for k in 1..=200 {
            y = f.update(&step, dt);
            let t = k as f64 * dt;
            // The ZOH discretisation is exact at the samples: only rounding remains (1e-12).
            let want = 2.0 * (1.0 - (-t / tau).exp());
            assert!((y.z - want).abs() < 1e-12, "k = {k}: {} vs {want}", y.z);
        }
        assert_eq!(f.filtered(), Some(y));
        assert_eq!((y.x, y.y), (0.0, 0.0));
    }

    #[test]
    fn first_sample_initialises_and_huge_cutoff_passes_through() {
        let mut f = ForceFilter::new(Some(1.0));
        let x = Vector3::new(0.5, 0.0, 4.0);
        assert_eq!(f.update(&x, 1e-3), x);
        let mut g = ForceFilter::new(Some(1e9));
        g.update(&Vector3::zeros(), 1e-3);
        // exp(−2π·1e6) underflows to 0: α = 1 exactly.
        assert_eq!(g.update(&x, 1e-3), x);
    }
}
