//! The contact law of the analytic plant at one contact point: the normal force (Hunt–Crossley
//! on rigid objects, the spring-damper of a spring-mounted plate) and regularised Coulomb
//! friction. Pure functions of the point's depth, its rate and its slip velocity.

use nalgebra::Vector3;

/// Default `contact_stiffness` of a rigid object (wall, table, cube), N/m: a tool pressed with
/// 5 N sinks 0.5 µm, which moves the seeds' rigid-wall equilibria (0.25 m, 5 N) by 2e-6
/// relative, and keeps the contact's period (about 2π √(m/k) = 0.6 ms on scara3's 0.1 kg quill)
/// resolvable by the adaptive integrator at a few substeps per millisecond.
pub const DEFAULT_CONTACT_STIFFNESS: f64 = 1e7;

/// Default Hunt–Crossley `dissipation`, s/m: a contact struck at v₀ restitutes about
/// 1 − (2/3) d v₀ of it at low speed (Hunt and Crossley 1975), 0.93 at 1 cm/s, and a pressed
/// contact's oscillation decays at d f / (2 m) (250 /s for 5 N on 0.1 kg).
pub const DEFAULT_DISSIPATION: f64 = 10.0;

/// Default `stiction_velocity` v_s of the regularised friction, m/s: the slip speed at which the
/// friction reaches μ f_n; below it a tangential force F_t < μ f_n makes the contact creep at
/// v_s F_t / (μ f_n).
pub const DEFAULT_STICTION_VELOCITY: f64 = 1e-3;

/// The normal law of a pair. `stiffness` is the pair's: a manifold of n points gives each point
/// stiffness / n (and damping / n), so a face pressed with f sinks by f / stiffness whatever n.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalLaw {
    /// f_n = k δ (1 + d δ̇), clipped at zero: a rigid object's declared compliance.
    HuntCrossley {
        /// k, N/m.
        stiffness: f64,
        /// d, s/m.
        dissipation: f64,
    },
    /// f_n = k δ + c δ̇, clipped at zero: a massless plate on a spring of stiffness k and damping
    /// c along its normal (the plate pushes but cannot pull), δ the compression.
    Spring {
        /// k, N/m.
        stiffness: f64,
        /// c, N s/m.
        damping: f64,
    },
}

impl NormalLaw {
    /// The pair's stiffness k, N/m.
    pub fn stiffness(&self) -> f64 {
        match *self {
            NormalLaw::HuntCrossley { stiffness, .. } | NormalLaw::Spring { stiffness, .. } => {
                stiffness
            }
        }
    }

    /// The normal force (N, ≥ 0) at one of `points` contact points of a manifold, at depth
    /// `depth` (m, > 0 inside) growing at `depth_rate` (m/s).
    pub fn point_force(&self, points: usize, depth: f64, depth_rate: f64) -> f64 {
        if depth <= 0.0 || points == 0 {
            return 0.0;
        }
        let share = 1.0 / points as f64;
        let f = match *self {
            NormalLaw::HuntCrossley {
                stiffness,
                dissipation,
            } => stiffness * share * depth * (1.0 + dissipation * depth_rate),
            NormalLaw::Spring { stiffness, damping } => {
                share * (stiffness * depth + damping * depth_rate)
            }
        };
        f.max(0.0)
    }
}

/// Everything the analytic plant needs to know of a pair's contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw {
    /// The normal force law.
    pub normal: NormalLaw,
    /// Coulomb coefficient μ of the pair (the object's `friction`, as on rapier).
    pub friction: f64,
    /// Stiction velocity v_s, m/s (> 0).
    pub stiction_velocity: f64,
}

impl ContactLaw {
    /// The force on the robot at one of `points` points: normal `normal` (unit, pointing from
    /// the object into the robot), depth `depth`, and the robot point's velocity `velocity`
    /// relative to the object (world frame).
    pub fn point_force(
        &self,
        points: usize,
        normal: &Vector3<f64>,
        depth: f64,
        velocity: &Vector3<f64>,
    ) -> Vector3<f64> {
        let v_n = velocity.dot(normal);
        let f_n = self.normal.point_force(points, depth, -v_n);
        if f_n == 0.0 {
            return Vector3::zeros();
        }
        let slip = velocity - normal * v_n;
        normal * f_n + friction_force(self.friction, f_n, &slip, self.stiction_velocity)
    }
}

/// Regularised Coulomb friction on a point slipping at `slip` (tangential, m/s) under the normal
/// force `f_n`: −μ f_n sat(|v_t| / v_s) along the slip, i.e. linear (viscous, slope μ f_n / v_s)
/// below v_s and μ f_n above it.
pub fn friction_force(mu: f64, f_n: f64, slip: &Vector3<f64>, v_s: f64) -> Vector3<f64> {
    let speed = slip.norm();
    if speed == 0.0 || mu == 0.0 {
        return Vector3::zeros();
    }
    -slip * (mu * f_n / speed.max(v_s))
}

#[cfg(test)]
mod tests {
    use super::*;

    const HC: NormalLaw = NormalLaw::HuntCrossley {
        stiffness: 1e6,
        dissipation: 2.0,
    };

    #[test]
    fn a_face_sinks_by_f_over_k_whatever_its_point_count() {
        for n in [1, 3, 4, 8] {
            let depth = 5.0 / 1e6;
            let total: f64 = (0..n).map(|_| HC.point_force(n, depth, 0.0)).sum();
            assert!((total - 5.0).abs() < 1e-12, "{n} points: {total}");
        }
    }

    #[test]
    fn hunt_crossley_damps_compression_and_never_pulls() {
        let (depth, rate) = (1e-5, 0.1);
        let f = HC.point_force(1, depth, rate);
        assert!((f - 1e6 * depth * (1.0 + 2.0 * rate)).abs() < 1e-12);
        // Separating fast: k δ (1 + d δ̇) < 0 is clipped.
        assert_eq!(HC.point_force(1, depth, -1.0), 0.0);
        assert_eq!(HC.point_force(1, -1e-6, 0.0), 0.0);
    }

    #[test]
    fn the_spring_plate_is_a_pushing_spring_damper() {
        let plate = NormalLaw::Spring {
            stiffness: 100.0,
            damping: 5.0,
        };
        assert!((plate.point_force(2, 0.01, 0.02) - 0.5 * (1.0 + 0.1)).abs() < 1e-15);
        assert_eq!(plate.point_force(1, 0.01, -1.0), 0.0);
    }

    #[test]
    fn friction_is_mu_fn_above_the_stiction_velocity_and_creeps_below_it() {
        let (mu, f_n, v_s) = (0.3, 10.0, 1e-3);
        let fast = friction_force(mu, f_n, &Vector3::new(0.2, 0.0, 0.0), v_s);
        assert!((fast - Vector3::new(-3.0, 0.0, 0.0)).norm() < 1e-12);
        // A push F_t < μ f_n is balanced at the creep speed v_s F_t / (μ f_n).
        let push = 1.5;
        let creep = v_s * push / (mu * f_n);
        let slow = friction_force(mu, f_n, &Vector3::new(0.0, creep, 0.0), v_s);
        assert!((slow.y + push).abs() < 1e-12, "{slow}");
        assert_eq!(
            friction_force(mu, f_n, &Vector3::zeros(), v_s),
            Vector3::zeros()
        );
    }

    #[test]
    fn the_point_force_splits_normal_and_slip() {
        let law = ContactLaw {
            normal: HC,
            friction: 0.5,
            stiction_velocity: 1e-3,
        };
        let n = Vector3::z();
        let f = law.point_force(1, &n, 1e-5, &Vector3::new(1.0, 0.0, 0.0));
        assert!((f.z - 10.0).abs() < 1e-9);
        assert!((f.x + 5.0).abs() < 1e-9);
    }
}
