//! Report section 1, rpr3's singular curves checked in closed form: points on each factor's zero
//! set of det J_v (seed 002 II.2.f, in armlab's angle det J_v = l3 sin θ3 (l2 + d2 − l3 sin θ3)),
//! where armlab's Jacobian must be singular, and points off both, where its determinant must be
//! the seed's closed form and not zero.

use super::SplitMix;
use crate::kinematics::frame_jacobian;
use crate::multibody::{Data, Model};
use std::f64::consts::{FRAC_PI_2, PI};

/// On a singular curve det J_v is a product of a factor that is zero to rounding (~1e-16) with
/// O(0.1 m²) terms; relative to the typical |det J_v| (~0.03 m²) that is ~1e-14, so 1e-12 leaves
/// a margin of ~100 and is far below what a wrong length (a curve displaced by 1 cm) gives.
pub const SINGULAR_TOL: f64 = 1e-12;

/// Off both curves (|sin θ3| ≥ this and |ρ| ≥ this m) |det J_v| ≥ l3 · this², clearly not zero.
pub const OFF_CURVE: f64 = 0.1;

/// det J_v of `model`'s tool from armlab's geometric Jacobian (its three linear rows).
pub fn det_jv(model: &Model, data: &mut Data, q: &[f64]) -> f64 {
    let j = frame_jacobian(model, data, q, model.ee_frame);
    j.fixed_view::<3, 3>(0, 0).determinant()
}

/// Seed 002's closed form (II.2.f, last line) det J_v = −c3 l3 l2 − c3 l3 d2 − c3² l3², its
/// c3 = cos θ3_seed = cos(θ3 + 90°), at armlab's q = (θ1, d2, θ3).
pub fn seed_det_jv(q: &[f64], l2: f64, l3: f64) -> f64 {
    let c3 = (q[2] + FRAC_PI_2).cos();
    -c3 * l3 * l2 - c3 * l3 * q[1] - c3 * c3 * l3 * l3
}

/// The median |det J_v| over `n` random configurations inside the limits: the scale the
/// on-curve values are measured against.
pub fn typical_det(model: &Model, n: usize) -> f64 {
    let mut rng = SplitMix::new(8);
    let mut data = Data::new(model);
    let mut v: Vec<f64> = (0..n)
        .map(|_| det_jv(model, &mut data, &rng.configuration(model)).abs())
        .collect();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// What [`curves`] measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveMeasure {
    /// Largest |det J_v| / typical on the first curve, sin θ3 = 0 (the seed's c3 = 0).
    pub on_first: f64,
    /// Largest |det J_v| / typical on the second, d2 = l3 sin θ3 − l2 (the seed's dropped factor
    /// l2 + d2 + l3 c3 = 0).
    pub on_second: f64,
    /// Largest |det J_v − seed's closed form| / typical off both curves.
    pub off_closed_form: f64,
    /// Smallest |det J_v| / typical off both curves.
    pub off_smallest: f64,
    /// The typical |det J_v| (m²).
    pub typical: f64,
}

/// Evaluates armlab's det J_v on points of each singular curve, solved in closed form with the
/// seed's lengths `l2`, `l3` (θ1, d2 or θ3 drawn at random, the other coordinate from the
/// condition), and on random configurations off both curves.
pub fn curves(model: &Model, l2: f64, l3: f64, n: usize) -> CurveMeasure {
    let typical = typical_det(model, n);
    let mut rng = SplitMix::new(9);
    let mut data = Data::new(model);
    let (d_lo, d_hi) = (model.joints[1].lower, model.joints[1].upper);
    let (mut on_first, mut on_second) = (0.0f64, 0.0f64);
    for k in 0..n {
        let t1 = rng.uniform(-PI, PI);
        let d2 = rng.uniform(d_lo, d_hi);
        let t3 = if k % 2 == 0 { 0.0 } else { PI };
        on_first = on_first.max(det_jv(model, &mut data, &[t1, d2, t3]).abs() / typical);
        let t3 = rng.uniform(-PI, PI);
        let d2 = l3 * t3.sin() - l2;
        on_second = on_second.max(det_jv(model, &mut data, &[t1, d2, t3]).abs() / typical);
    }
    let (mut off_closed_form, mut off_smallest) = (0.0f64, f64::INFINITY);
    let mut taken = 0;
    while taken < n {
        let q = rng.configuration(model);
        let rho = l2 + q[1] - l3 * q[2].sin();
        if q[2].sin().abs() < OFF_CURVE || rho.abs() < OFF_CURVE {
            continue;
        }
        taken += 1;
        let det = det_jv(model, &mut data, &q);
        off_closed_form = off_closed_form.max((det - seed_det_jv(&q, l2, l3)).abs() / typical);
        off_smallest = off_smallest.min(det.abs() / typical);
    }
    CurveMeasure {
        on_first,
        on_second,
        off_closed_form,
        off_smallest,
        typical,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{load_urdf, LoadOptions};

    fn rpr3() -> Model {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/rpr3.urdf");
        load_urdf(&path, &LoadOptions::default()).expect("shipped URDF")
    }

    #[test]
    fn armlabs_det_jv_vanishes_on_both_curves_and_only_there() {
        let m = curves(&rpr3(), 0.3, 0.2, 100);
        assert!(
            m.on_first <= SINGULAR_TOL && m.on_second <= SINGULAR_TOL,
            "{m:?}"
        );
        assert!(m.off_closed_form <= SINGULAR_TOL, "{m:?}");
        assert!(
            m.off_smallest * m.typical >= 0.2 * OFF_CURVE * OFF_CURVE * 0.999,
            "{m:?}"
        );
    }

    #[test]
    fn a_wrong_link_length_moves_the_second_curve_and_fails_the_check() {
        // l2 = 0.35 m in the model: the points solved with the seed's l2 = 0.3 m are 5 cm off the
        // model's ρ = 0 curve, and its det J_v no longer equals the seed's closed form.
        let mut model = rpr3();
        model.joints[1].placement.translation.vector.y = -0.35;
        let m = curves(&model, 0.3, 0.2, 100);
        assert!(m.on_second > 1e-3, "{m:?}");
        assert!(m.off_closed_form > 1e-3, "{m:?}");
        // l3 = 0.25 m: both the second curve and the closed form move.
        let mut model = rpr3();
        let ee = model.ee_frame;
        model.frames[ee].placement.translation.vector.x = 0.25;
        let m = curves(&model, 0.3, 0.2, 100);
        assert!(m.on_second > 1e-3 && m.off_closed_form > 1e-3, "{m:?}");
    }
}
