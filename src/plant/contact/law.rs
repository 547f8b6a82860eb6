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
    /// A massless rigid plate on a spring of stiffness k and damping c along its normal, its
    /// surface touched with the stiffness `surface` (spread over the points on the plate): the
    /// plate sits at the compression x where the points' surface forces balance the spring
    /// ([`plate_compression`]), and pushes with (k x + c ẋ)⁺ shared as those forces are.
    Spring {
        /// k, N/m.
        stiffness: f64,
        /// c, N s/m.
        damping: f64,
        /// Stiffness of the plate's surface, N/m (in series with the spring).
        surface: f64,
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

    /// The Hunt–Crossley normal force (N, ≥ 0) at one of `points` contact points of a manifold,
    /// at depth `depth` (m, > 0 inside) growing at `depth_rate` (m/s). A spring plate's points
    /// share the plate's force instead ([`plate_compression`]): zero here.
    pub fn point_force(&self, points: usize, depth: f64, depth_rate: f64) -> f64 {
        if depth <= 0.0 || points == 0 {
            return 0.0;
        }
        match *self {
            NormalLaw::HuntCrossley {
                stiffness,
                dissipation,
            } => (stiffness / points as f64 * depth * (1.0 + dissipation * depth_rate)).max(0.0),
            NormalLaw::Spring { .. } => 0.0,
        }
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
    /// The force on the robot at one of `points` points of a rigid object: normal `normal`
    /// (unit, pointing from the object into the robot), depth `depth`, and the robot point's
    /// velocity `velocity` relative to the object (world frame).
    pub fn point_force(
        &self,
        points: usize,
        normal: &Vector3<f64>,
        depth: f64,
        velocity: &Vector3<f64>,
    ) -> Vector3<f64> {
        let v_n = velocity.dot(normal);
        self.with_friction(
            self.normal.point_force(points, depth, -v_n),
            normal,
            velocity,
        )
    }

    /// The normal force `f_n` along `normal` plus the friction it gives a point moving at
    /// `velocity` (world frame).
    pub fn with_friction(
        &self,
        f_n: f64,
        normal: &Vector3<f64>,
        velocity: &Vector3<f64>,
    ) -> Vector3<f64> {
        if f_n <= 0.0 {
            return Vector3::zeros();
        }
        let slip = velocity - normal * velocity.dot(normal);
        normal * f_n + friction_force(self.friction, f_n, &slip, self.stiction_velocity)
    }
}

/// The compression x of a massless plate on a spring of stiffness `k` pressed by points at
/// depths `depths` (behind its rest surface, m) through a surface of stiffness `a` per point:
/// the x ≥ 0 at which Σ a (δᵢ − x)⁺ = k x. The points deeper than x carry the plate; each
/// carries a (δᵢ − x), and the spring k x, so for n points of one face at depth δ the tool sits
/// at δ = f/k + f/(n a). Found by water-filling (the active set only shrinks), no allocation.
pub fn plate_compression<I>(k: f64, a: f64, depths: I) -> f64
where
    I: Iterator<Item = f64> + Clone,
{
    let mut x = 0.0;
    loop {
        let (mut sum, mut count) = (0.0, 0usize);
        for d in depths.clone().filter(|d| *d > x) {
            sum += d;
            count += 1;
        }
        if count == 0 {
            return x;
        }
        let next = a * sum / (k + a * count as f64);
        // Points shallower than the new x drop out and x can only grow; stop when it does not.
        if next <= x {
            return x;
        }
        x = next;
        if !depths.clone().any(|d| d > 0.0 && d <= x) {
            return x;
        }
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
    fn a_plate_balances_its_spring_against_the_surface_of_its_deepest_points() {
        // One face of four points at equal depth: the springs in series, x = a n δ / (k + a n).
        let (k, a, depth) = (100.0, 1e6, 0.01);
        let x = plate_compression(k, a, [depth; 4].into_iter());
        assert!((x - 4.0 * a * depth / (k + 4.0 * a)).abs() < 1e-15, "{x}");
        let f = k * x;
        assert!((depth - (f / k + f / (4.0 * a))).abs() < 1e-15);
        // A shallow point the plate has left behind carries nothing: x is that of the deep one.
        let two = plate_compression(k, a, [0.01, 1e-9].into_iter());
        assert!((two - a * 0.01 / (k + a)).abs() < 1e-15, "{two}");
        assert_eq!(plate_compression(k, a, [-1e-3].into_iter()), 0.0);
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
