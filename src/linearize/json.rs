//! The JSON form of a [`Linearization`] (`armlab linearize --json`, Python's
//! `armlab.linearize`).

use serde_json::{json, Value};

use super::{Linearization, Mode};

fn pairs(modes: &[Mode]) -> Vec<[f64; 2]> {
    modes.iter().map(|m| [m.re, m.im]).collect()
}

impl Linearization {
    /// The keys of docs/design.md: `eigenvalues` ([re, im] of the loop that runs: z when
    /// `sampled`), `stable`, `margin`, `continuous` (null without a continuous loop), `sampled`,
    /// `state_names`, `dropped_states`, `operating_point`. Non-finite numbers are null.
    pub fn to_json(&self) -> Value {
        let running = if self.sampled {
            &self.sampled_modes
        } else {
            &self.modes
        };
        let continuous = self.a.as_ref().map(|_| {
            json!({
                "eigenvalues": pairs(&self.modes),
                "damping_ratios": self.modes.iter().map(|m| m.damping_ratio).collect::<Vec<_>>(),
                "natural_frequencies": self.modes.iter().map(|m| m.natural_frequency).collect::<Vec<_>>(),
                "stable": self.continuous_stable,
                "margin": self.continuous_margin,
            })
        });
        json!({
            "eigenvalues": pairs(running),
            "stable": self.stable,
            "margin": self.margin,
            "loop": if self.sampled { "sampled" } else { "continuous" },
            "continuous": continuous,
            "sampled": {
                "period": self.period,
                "eigenvalues": pairs(&self.sampled_modes),
                "magnitudes": self.sampled_modes.iter().map(Mode::magnitude).collect::<Vec<_>>(),
                "damping_ratios": self.sampled_modes.iter().map(|m| m.damping_ratio).collect::<Vec<_>>(),
                "natural_frequencies": self.sampled_modes.iter().map(|m| m.natural_frequency).collect::<Vec<_>>(),
            },
            "state_names": self.state_names,
            "dropped_states": self.dropped_states,
            "operating_point": self.operating_point,
        })
    }
}
