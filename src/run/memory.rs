//! What a run will hold in memory beyond its fixed buffers, estimated from the scene before
//! anything sized by the step count is allocated: the in-memory trace (when kept) and the joint
//! table of a Cartesian reference mapped to joints. The CSV and rerun outputs stream, and the
//! metrics are online, so they add nothing that grows with the run.

use crate::assemble::maps_reference_to_joints;
use crate::config::{heap_f64s, memory_within_budget};
use crate::record::Sample;
use crate::reference::JointMap;
use crate::scene::{Scene, SceneError};

/// The parts of a run's memory that grow with its step count, in bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemoryEstimate {
    /// Samples the run records (planned steps + 1).
    pub samples: u64,
    /// The in-memory trace, 0 when none is kept.
    pub trace: u64,
    /// The joint table of a Cartesian reference mapped to joints, 0 without one.
    pub joint_table: u64,
}

impl MemoryEstimate {
    /// The sum of the parts, bytes (saturating).
    pub fn total(&self) -> u64 {
        self.trace.saturating_add(self.joint_table)
    }
}

/// The planned step count of a scene (duration / dt, rounded; the scene bounds it).
pub fn planned_steps(scene: &Scene) -> usize {
    (scene.plant.duration / scene.plant.dt).round() as usize
}

/// Bytes one recorded sample holds: the struct, its four per-joint vectors and its extras
/// (each a name and a value).
pub fn sample_bytes(dof: usize, extras: &[String]) -> u64 {
    let names: u64 = extras.iter().map(|n| n.len() as u64 + 16).sum();
    std::mem::size_of::<Sample>() as u64
        + 4 * heap_f64s(dof)
        + 16
        + extras.len() as u64 * std::mem::size_of::<(String, f64)>() as u64
        + names
}

/// The estimate for `scene` on a `dof`-joint robot whose samples carry `extras`, keeping a
/// trace or not.
pub fn estimate(scene: &Scene, dof: usize, extras: &[String], keep_trace: bool) -> MemoryEstimate {
    let steps = planned_steps(scene);
    let samples = steps as u64 + 1;
    MemoryEstimate {
        samples,
        trace: if keep_trace {
            samples.saturating_mul(sample_bytes(dof, extras))
        } else {
            0
        },
        joint_table: if maps_reference_to_joints(scene) {
            JointMap::table_bytes(steps, dof)
        } else {
            0
        },
    }
}

/// The estimate fits the memory budget ([`crate::config::MEMORY_BUDGET_BYTES`]); else a bad
/// input naming `plant.duration`.
pub fn check(scene: &Scene, e: &MemoryEstimate) -> Result<(), SceneError> {
    let mut parts = Vec::new();
    if e.trace > 0 {
        parts.push(format!("a trace of {} samples", e.samples));
    }
    if e.joint_table > 0 {
        parts.push("the joint table of the Cartesian reference".to_string());
    }
    memory_within_budget("plant.duration", &parts.join(" and "), e.total())
        .map_err(|i| scene.error(i.key, i.message))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn scene(name: &str, sets: &[&str]) -> Scene {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(name);
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Scene::load(&path, &sets).unwrap()
    }

    #[test]
    fn the_estimate_grows_with_the_steps_and_refuses_past_the_budget() {
        // planar2_hold: 3 s at 1 ms, a joint reference: a trace only when kept.
        let s = scene("planar2_hold.toml", &[]);
        let kept = estimate(&s, 2, &["m_hat.link1".into()], true);
        assert_eq!(kept.samples, 3001);
        assert_eq!(kept.joint_table, 0);
        assert_eq!(kept.trace, 3001 * sample_bytes(2, &["m_hat.link1".into()]));
        assert_eq!(estimate(&s, 2, &[], false).total(), 0);
        assert!(check(&s, &kept).is_ok());
        // 1e8 steps of a few hundred bytes each: tens of GB, refused naming the key.
        let long = scene("planar2_hold.toml", &["plant.dt=3e-8"]);
        let e = estimate(&long, 2, &[], true);
        let err = check(&long, &e).unwrap_err().to_string();
        assert!(
            err.contains("plant.duration") && err.contains("GiB"),
            "{err}"
        );
        // A Cartesian line followed by a joint-space law carries a joint table, trace or not.
        let line = scene("planar2_line.toml", &[]);
        assert!(estimate(&line, 2, &[], false).joint_table > 2000 * 48);
    }
}
