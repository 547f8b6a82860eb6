//! The tool orientation along a Cartesian reference: R_d(t), ω_d(t) and α_d(t) in world axes,
//! slerped between written orientations on the same timing as the position path (the blend of
//! `cubic`/`quintic` waypoints, the double-S profile s(t), the constant rate of a
//! `cartesian_line`, or a `hold`'s step at t = 0).
//!
//! On a segment from R_i to R_{i+1} with the world rotation vector θu = log(R_{i+1} R_iᵀ), the
//! path is R(t) = exp(b(t) \[θu\]) R_i, which is slerp(R_i, R_{i+1}, b) along the shorter arc. The
//! axis u is fixed in the world, so ω = ḃ θu and α = b̈ θu exactly; the laws feed them forward
//! on their angular rows.

use nalgebra::{UnitQuaternion, Vector3};

use super::double_s::DoubleSProfile;
use super::{blended_progress, RefSample, Reference};

/// R_d, ω_d, α_d at one instant (world axes, rad/s and rad/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientationSample {
    /// R_d, the tool orientation in the world.
    pub rotation: UnitQuaternion<f64>,
    /// ω_d, world axes, rad/s.
    pub angular_velocity: Vector3<f64>,
    /// α_d, world axes, rad/s².
    pub angular_acceleration: Vector3<f64>,
}

/// How the path parameter b of each segment moves in time.
#[derive(Debug, Clone)]
pub enum Timing {
    /// The last orientation from t = −∞ (a `hold`).
    Step,
    /// b = t / duration on [0, duration] (a `cartesian_line`: the rate steps like its velocity).
    Linear {
        /// How long the path moves, s.
        duration: f64,
    },
    /// One segment per pair of waypoint times, blended like the position (`cubic`, `quintic`).
    Waypoints {
        /// Time of each orientation, s, strictly increasing.
        times: Vec<f64>,
        /// The position's blend: normalised segment time → (b, db/du, d²b/du²).
        blend: fn(f64) -> (f64, f64, f64),
    },
    /// The unit double-S profile s(t) of a `double_s` (one segment).
    Profile(DoubleSProfile),
}

/// Orientations R_0 … R_k (world) and how the path moves between them.
#[derive(Debug, Clone)]
pub struct OrientationPath {
    rotations: Vec<UnitQuaternion<f64>>,
    /// θu of each segment, log(R_{i+1} R_iᵀ), world axes, |θ| ≤ π.
    turns: Vec<Vector3<f64>>,
    timing: Timing,
}

impl OrientationPath {
    /// `rotations` has one entry per waypoint time for [`Timing::Waypoints`], two (start, end)
    /// for the single-segment timings and at least one for [`Timing::Step`] (the last is held).
    pub fn new(rotations: Vec<UnitQuaternion<f64>>, timing: Timing) -> Self {
        let turns = rotations
            .windows(2)
            .map(|w| (w[1] * w[0].inverse()).scaled_axis())
            .collect();
        Self {
            rotations,
            turns,
            timing,
        }
    }

    /// The segment, and b, ḃ, b̈ on it, at time t.
    fn progress(&self, t: f64) -> (usize, f64, f64, f64) {
        match &self.timing {
            Timing::Step => (self.turns.len().saturating_sub(1), 1.0, 0.0, 0.0),
            Timing::Linear { duration } => {
                if t <= 0.0 {
                    (0, 0.0, 0.0, 0.0)
                } else if t >= *duration {
                    (0, 1.0, 0.0, 0.0)
                } else {
                    (0, t / duration, 1.0 / duration, 0.0)
                }
            }
            Timing::Waypoints { times, blend } => {
                let (i, (b, db, ddb), h) = blended_progress(times, t, *blend);
                (i, b, db / h, ddb / (h * h))
            }
            Timing::Profile(p) => {
                let (s, sd, sdd) = p.eval(t);
                (0, s, sd, sdd)
            }
        }
    }

    /// R_d, ω_d, α_d at time t.
    pub fn sample(&self, t: f64) -> OrientationSample {
        let Some(&last) = self.rotations.last() else {
            return OrientationSample {
                rotation: UnitQuaternion::identity(),
                angular_velocity: Vector3::zeros(),
                angular_acceleration: Vector3::zeros(),
            };
        };
        let (i, b, bd, bdd) = self.progress(t);
        let Some(&turn) = self.turns.get(i) else {
            // One rotation: nothing to interpolate.
            return OrientationSample {
                rotation: last,
                angular_velocity: Vector3::zeros(),
                angular_acceleration: Vector3::zeros(),
            };
        };
        // The ends are the written rotations exactly, as the position holds its end points.
        let rotation = if b <= 0.0 {
            self.rotations[i]
        } else if b >= 1.0 {
            self.rotations[i + 1]
        } else {
            UnitQuaternion::from_scaled_axis(turn * b) * self.rotations[i]
        };
        OrientationSample {
            rotation,
            angular_velocity: turn * bd,
            angular_acceleration: turn * bdd,
        }
    }

    /// The time after which the orientation stands still.
    pub fn end_time(&self) -> f64 {
        match &self.timing {
            Timing::Step => 0.0,
            Timing::Linear { duration } => *duration,
            Timing::Waypoints { times, .. } => times.last().copied().unwrap_or(0.0),
            Timing::Profile(p) => p.duration(),
        }
    }
}

/// A Cartesian position reference with an orientation path: samples carry
/// [`RefSample::orientation`], which the pose tasks' angular rows follow.
pub struct PoseReference {
    position: Box<dyn Reference>,
    orientation: OrientationPath,
}

impl PoseReference {
    /// The reference `position` with the tool orientation `orientation` along its timing.
    pub fn new(position: Box<dyn Reference>, orientation: OrientationPath) -> Self {
        Self {
            position,
            orientation,
        }
    }
}

impl Reference for PoseReference {
    fn dim(&self) -> usize {
        self.position.dim()
    }

    fn sample_into(&self, t: f64, out: &mut RefSample) {
        self.position.sample_into(t, out);
        out.orientation = Some(self.orientation.sample(t));
    }

    fn end_time(&self) -> Option<f64> {
        self.position
            .end_time()
            .map(|end| end.max(self.orientation.end_time()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::orientation::{from_rpy, slerp};

    fn quintic_path() -> OrientationPath {
        let rotations = vec![
            from_rpy([0.0, 0.0, 0.0]).unwrap(),
            from_rpy([0.4, -0.3, 0.9]).unwrap(),
            from_rpy([-0.2, 0.5, 2.5]).unwrap(),
        ];
        OrientationPath::new(
            rotations,
            Timing::Waypoints {
                times: vec![0.5, 1.5, 2.0],
                blend: super::super::quintic::blend,
            },
        )
    }

    #[test]
    fn the_path_is_slerp_and_its_rates_are_the_derivatives() {
        let path = quintic_path();
        let a = path.rotations[0];
        let b = path.rotations[1];
        // The first segment, [0.5, 1.5) s.
        for k in 0..20 {
            let t = 0.5 + k as f64 / 20.0;
            let (_, s, _, _) = path.progress(t);
            // R(t) is slerp(R_0, R_1, b(t)) on the first segment.
            assert!(path.sample(t).rotation.angle_to(&slerp(&a, &b, s)) < 1e-12);
        }
        // ω and α against central differences of R and ω (h = 1e-5 s: truncation ~h² |R'''|,
        // rounding ~1e-16/h, both below 1e-7 for these rates of a few rad/s).
        let h = 1e-5;
        for &t in &[0.7, 1.0, 1.3, 1.6, 1.9] {
            let before = path.sample(t - h);
            let after = path.sample(t + h);
            let here = path.sample(t);
            let omega_fd = (after.rotation * before.rotation.inverse()).scaled_axis() / (2.0 * h);
            assert!(
                (omega_fd - here.angular_velocity).norm() < 1e-7,
                "t = {t}: {omega_fd} vs {}",
                here.angular_velocity
            );
            let alpha_fd = (after.angular_velocity - before.angular_velocity) / (2.0 * h);
            assert!((alpha_fd - here.angular_acceleration).norm() < 1e-5);
        }
    }

    #[test]
    fn the_ends_hold_the_written_rotations_at_rest() {
        let path = quintic_path();
        for (t, r) in [(0.0, path.rotations[0]), (3.0, path.rotations[2])] {
            let s = path.sample(t);
            assert_eq!(s.rotation, r);
            assert_eq!(s.angular_velocity, Vector3::zeros());
            assert_eq!(s.angular_acceleration, Vector3::zeros());
        }
        // Through the interior waypoint at rest (quintic: zero rate and acceleration there).
        let mid = path.sample(1.5);
        assert!(mid.rotation.angle_to(&path.rotations[1]) < 1e-12);
        assert!(mid.angular_velocity.norm() < 1e-12);
        assert_eq!(path.end_time(), 2.0);
    }

    #[test]
    fn a_line_turns_at_a_constant_rate_and_a_hold_steps() {
        let a = from_rpy([0.0, 0.0, 0.0]).unwrap();
        let b = from_rpy([0.0, 0.0, 1.0]).unwrap();
        let line = OrientationPath::new(vec![a, b], Timing::Linear { duration: 2.0 });
        let s = line.sample(0.5);
        assert!((s.angular_velocity - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-15);
        assert!(s.rotation.angle_to(&from_rpy([0.0, 0.0, 0.25]).unwrap()) < 1e-15);
        assert_eq!(line.sample(5.0).angular_velocity, Vector3::zeros());
        let hold = OrientationPath::new(vec![a, b], Timing::Step);
        assert_eq!(hold.sample(-1.0).rotation, b);
        assert_eq!(hold.end_time(), 0.0);
    }
}
