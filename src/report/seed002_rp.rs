//! Report part (section 2): seed 002 §II.4, the reduced R-P arm (rpr3 without its last link),
//! its energies (eqs. 6, 13) and its Euler–Lagrange model (eq. 18) as the seed writes them, the
//! corrected model, and armlab's generic algorithms on the same reduced arm.

use super::document::{format_number, Basis, Cell, Document};
use super::{Context, SplitMix};
use crate::dynamics::energy::{kinetic_energy, potential_energy};
use crate::dynamics::{Dynamics, GenericDynamics};
use crate::multibody::{Inertia, Model};
use nalgebra::{Matrix2, Vector2};
use std::sync::Arc;

/// The parameters of the seed's R-P model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RpParams {
    /// I1z, link 1's inertia about the joint 1 axis, kg m².
    pub i1z: f64,
    /// m1, kg (only in the potential energy).
    pub m1: f64,
    /// m2, the slide, taken as a point at l* = l2 + d2, kg.
    pub m2: f64,
    /// l1, the column's height, m.
    pub l1: f64,
    /// l2, the slide's length at d2 = 0, m (seed 002: 0.3).
    pub l2: f64,
    /// Gravity, m/s².
    pub g: f64,
}

/// Seed 002's l1 = 1.0 m, l2 = 0.3 m, with urdf/rpr3.urdf's masses: the 0.08 m square column of
/// 1 kg (I1z = m (a² + b²)/12) and the 0.5 kg slide.
pub const RPR3: RpParams = RpParams {
    i1z: 1.0 * (0.08 * 0.08 + 0.08 * 0.08) / 12.0,
    m1: 1.0,
    m2: 0.5,
    l1: 1.0,
    l2: 0.3,
    g: 9.81,
};

/// One state of the R-P arm: (θ1, d2) and (θ̇1, ḋ2).
pub type RpState = ([f64; 2], [f64; 2]);

/// The R-P model at one state: M, c = C q̇, the kinetic and the potential energy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RpTerms {
    /// Mass matrix, (kg m², kg m, kg).
    pub m: Matrix2<f64>,
    /// Coriolis and centrifugal vector, (N m, N).
    pub c: Vector2<f64>,
    /// Kinetic energy, J.
    pub kinetic: f64,
    /// Potential energy, J.
    pub potential: f64,
}

impl RpParams {
    /// The seed's eq. (18) as printed: M = [[I1z, m2], [m2 l*², 0]], C q̇ with its C =
    /// [[2 m2 l* l̇*, 0], [−m2 l* θ̇1, 0]]; K from eq. (13), P from eq. (6).
    pub fn as_written(&self, (q, qd): &RpState) -> RpTerms {
        let ls = self.l2 + q[1];
        let c = Matrix2::new(2.0 * self.m2 * ls * qd[1], 0.0, -self.m2 * ls * qd[0], 0.0)
            * Vector2::new(qd[0], qd[1]);
        RpTerms {
            m: Matrix2::new(self.i1z, self.m2, self.m2 * ls * ls, 0.0),
            c,
            kinetic: self.kinetic(ls, qd),
            potential: self.potential(),
        }
    }

    /// Corrected: the two equations printed just above eq. (18), τ1 = (I1z + m2 l*²) θ̈1 +
    /// 2 m2 l* l̇* θ̇1 and f2 = m2 l̈* − m2 l* θ̇1², i.e. M = diag(I1z + m2 l*², m2).
    pub fn corrected(&self, (q, qd): &RpState) -> RpTerms {
        let ls = self.l2 + q[1];
        RpTerms {
            m: Matrix2::new(self.i1z + self.m2 * ls * ls, 0.0, 0.0, self.m2),
            c: Vector2::new(
                2.0 * self.m2 * ls * qd[1] * qd[0],
                -self.m2 * ls * qd[0] * qd[0],
            ),
            kinetic: self.kinetic(ls, qd),
            potential: self.potential(),
        }
    }

    /// Eq. (13): K = ½ [(I1z + m2 l*²) θ̇1² + m2 l̇*²].
    fn kinetic(&self, ls: f64, qd: &[f64; 2]) -> f64 {
        0.5 * ((self.i1z + self.m2 * ls * ls) * qd[0] * qd[0] + self.m2 * qd[1] * qd[1])
    }

    /// Eq. (6): P = m1 g l1/2 + m2 g l1 (neither link changes height).
    fn potential(&self) -> f64 {
        self.m1 * self.g * self.l1 / 2.0 + self.m2 * self.g * self.l1
    }
}

/// rpr3 without link 3, and link 2 either a point mass at its far end (joint 3's axis, l* from
/// the column: the seed's model) or the uniform bar of the URDF.
pub fn reduced_rpr3(rpr3: &Model, point_mass: bool) -> Result<Model, String> {
    let mut m = rpr3.clone();
    let index = |name: &str| {
        m.bodies
            .iter()
            .position(|b| b.name == name)
            .ok_or(format!("rpr3 has no body {name}"))
    };
    let (link2, link3) = (index("link2")?, index("link3")?);
    m.bodies[link3].inertia = Inertia::zero();
    if point_mass {
        let mass = m.bodies[link2].inertia.mass;
        m.bodies[link2].inertia = Inertia {
            mass,
            ..Inertia::zero()
        };
    }
    Ok(m)
}

/// armlab's R-P model at a state: RNEA/CRBA on the reduced arm, joints 1 and 2 (joint 3 at rest
/// at 0; its link has no mass).
pub fn armlab_terms(model: &Arc<Model>, (q, qd): &RpState) -> RpTerms {
    let mut d = GenericDynamics::new(model.clone());
    let (q3, qd3) = ([q[0], q[1], 0.0], [qd[0], qd[1], 0.0]);
    let mut mm = nalgebra::DMatrix::zeros(3, 3);
    let mut c = nalgebra::DVector::zeros(3);
    d.mass_matrix(&q3, &mut mm);
    d.coriolis_vector(&q3, &qd3, &mut c);
    RpTerms {
        m: Matrix2::new(mm[(0, 0)], mm[(0, 1)], mm[(1, 0)], mm[(1, 1)]),
        c: Vector2::new(c[0], c[1]),
        kinetic: kinetic_energy(model, &q3, &qd3),
        potential: potential_energy(model, &q3),
    }
}

/// Largest |a − b| / max(|b|, 1) over M, c, K and P.
fn terms_gap(a: &RpTerms, b: &RpTerms) -> f64 {
    let rel = |x: f64, y: f64| (x - y).abs() / y.abs().max(1.0);
    let mut worst = rel(a.kinetic, b.kinetic).max(rel(a.potential, b.potential));
    for (x, y) in a.m.iter().zip(b.m.iter()).chain(a.c.iter().zip(b.c.iter())) {
        worst = worst.max(rel(*x, *y));
    }
    worst
}

/// The worst gap (M, c, K, P) over `states` between `formula` and armlab's model of the reduced
/// arm `model` (see [`reduced_rpr3`]).
pub fn rp_gap(
    model: &Arc<Model>,
    formula: impl Fn(&RpState) -> RpTerms,
    states: &[RpState],
) -> f64 {
    states
        .iter()
        .map(|s| terms_gap(&formula(s), &armlab_terms(model, s)))
        .fold(0.0, f64::max)
}

/// The corrected model against armlab's: rounding only.
pub const RP_TOLERANCE: f64 = 1e-12;
/// The seed's eq. (18) as printed is shown wrong when it is further than this from armlab's.
pub const AS_WRITTEN_GAP: f64 = 0.1;

/// States inside rpr3's slide range: θ1 ∈ [−π, π], d2 ∈ [0, 0.6] m, |θ̇1| < 3, |ḋ2| < 1.
fn states(n: usize) -> Vec<RpState> {
    let mut rng = SplitMix::new(18);
    let pi = std::f64::consts::PI;
    (0..n)
        .map(|_| {
            (
                [rng.uniform(-pi, pi), rng.uniform(0.0, 0.6)],
                [rng.uniform(-3.0, 3.0), rng.uniform(-1.0, 1.0)],
            )
        })
        .collect()
}

/// Writes the part.
pub fn write(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(3, "Seed 002 §II.4: the reduced R-P arm");
    doc.source("seed 002 §II.4 (the R-P arm without its last link: energies, eqs. 6, 13, 14, and the Euler–Lagrange model, eq. 18)");
    let rpr3 = ctx.plan.robot("rpr3")?;
    let point = Arc::new(reduced_rpr3(&rpr3, true)?);
    let bar = Arc::new(reduced_rpr3(&rpr3, false)?);
    let sample: RpState = ([0.3, 0.2], [1.0, 0.5]);
    doc.paragraph(&format!(
        "The seed removes link 3, takes the slide (link 2) as a point mass m2 at l* = l2 + d2 from the column, writes P = m1 g l1/2 + m2 g l1 (eq. 6, constant) and K = ½ [(I1z + m2 l*²) θ̇1² + m2 l̇*²] (eq. 13), and from L (eq. 14, with the sign of P flipped: no effect, P is constant) derives τ1 = (I1z + m2 l*²) θ̈1 + 2 m2 l* l̇* θ̇1 and f2 = m2 l̈* − m2 l* θ̇1². Eq. (18) then prints M = [[I1z, m2], [m2 l*², 0]], mixing the rows; its C q̇ = (2 m2 l* l̇* θ̇1, −m2 l* θ̇1²) is right. The corrected model is M = diag(I1z + m2 l*², m2) with that C q̇ (src/report/seed002_rp.rs, plain functions of the state, with seed 002's l1 = 1.0 m, l2 = 0.3 m and rpr3's masses: I1z = {} kg m², m1 = {} kg, m2 = {} kg). armlab's model of the same arm is rpr3's URDF with link 3's mass removed and link 2's mass moved to its far end (joint 3's axis) with no rotational inertia, through the generic RNEA/CRBA and the energy functions. The last column keeps link 2 the uniform bar rpr3 has: the seed's point mass drops the bar's own inertia about the vertical, ½ I2 θ̇1², and puts its mass 0.15 m too far out. At θ1 = {}, d2 = {} m (l* = {} m), θ̇1 = {} rad/s, ḋ2 = {} m/s:",
        format_number(RPR3.i1z, 5),
        RPR3.m1,
        RPR3.m2,
        sample.0[0],
        sample.0[1],
        RPR3.l2 + sample.0[1],
        sample.1[0],
        sample.1[1],
    ));
    let seeds = [RPR3.as_written(&sample), RPR3.corrected(&sample)];
    let armlab = [armlab_terms(&point, &sample), armlab_terms(&bar, &sample)];
    let all = [seeds[0], seeds[1], armlab[0], armlab[1]];
    let row = |what: &str, f: &dyn Fn(&RpTerms) -> f64| {
        let mut r = vec![Cell::text(what)];
        r.extend(all.iter().map(|t| Cell::Num(f(t), 6)));
        r
    };
    let rows = vec![
        row("M11 (kg m²)", &|t| t.m[(0, 0)]),
        row("M12 (kg m)", &|t| t.m[(0, 1)]),
        row("M21 (kg m)", &|t| t.m[(1, 0)]),
        row("M22 (kg)", &|t| t.m[(1, 1)]),
        row("c1 (N m)", &|t| t.c[0]),
        row("c2 (N)", &|t| t.c[1]),
        row("K (J)", &|t| t.kinetic),
        row("P (J)", &|t| t.potential),
    ];
    doc.table(
        &[
            "term",
            "seed eq. (18), (13), (6) as written",
            "corrected",
            "armlab, link 2 a point mass",
            "armlab, link 2 the uniform bar",
        ],
        &rows,
    );
    let n = ctx.plan.samples(200);
    let states = states(n);
    let corrected = rp_gap(&point, |s| RPR3.corrected(s), &states);
    let written = rp_gap(&point, |s| RPR3.as_written(s), &states);
    let uniform = rp_gap(&bar, |s| RPR3.corrected(s), &states);
    doc.paragraph(&format!(
        "Over {n} random states (θ1 ∈ [−π, π], d2 ∈ [0, 0.6] m, |θ̇1| < 3 rad/s, |ḋ2| < 1 m/s) the worst gap max |a − b| / max(|b|, 1) over M, C q̇, K and P between armlab's point-mass R-P arm and the corrected model is {}; eq. (18) as printed is off by {} (its M; K and P are right, its ½ q̇ᵀ M q̇ is not its own K); the corrected point-mass model against the uniform bar, {}.",
        format_number(corrected, 2),
        format_number(written, 3),
        format_number(uniform, 3),
    ));
    doc.check_at_most(
        &format!("seed 002 R-P arm, corrected eq. (18) (the seed's τ1, f2: M = diag(I1z + m2 l*², m2), C q̇), K (eq. 13) and P (eq. 6) = armlab's RNEA/CRBA on rpr3 without link 3, link 2 a point mass, at {n} random states"),
        Basis::Seed,
        corrected,
        "rel.",
        RP_TOLERANCE,
    );
    doc.check(
        &format!("seed 002 R-P arm, eq. (18) as printed: its M differs from armlab's R-P model at {n} random states"),
        Basis::Seed,
        written,
        "rel.",
        &format!("≥ {AS_WRITTEN_GAP}"),
        written >= AS_WRITTEN_GAP,
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_r_p_check_passes_on_rpr3_and_fails_on_a_wrong_mass_or_length() {
        let rpr3 = crate::testing::model("rpr3");
        let point = Arc::new(reduced_rpr3(&rpr3, true).unwrap());
        let s = states(50);
        assert!(rp_gap(&point, |x| RPR3.corrected(x), &s) <= RP_TOLERANCE);
        let heavy = RpParams { m2: 0.6, ..RPR3 };
        assert!(rp_gap(&point, |x| heavy.corrected(x), &s) > RP_TOLERANCE);
        let long = RpParams { l2: 0.35, ..RPR3 };
        assert!(rp_gap(&point, |x| long.corrected(x), &s) > RP_TOLERANCE);
        // The uniform bar is not the seed's point mass.
        let bar = Arc::new(reduced_rpr3(&rpr3, false).unwrap());
        assert!(rp_gap(&bar, |x| RPR3.corrected(x), &s) > RP_TOLERANCE);
    }

    #[test]
    fn the_printed_eq_18_is_told_apart_and_the_corrected_one_is_not() {
        let rpr3 = crate::testing::model("rpr3");
        let point = Arc::new(reduced_rpr3(&rpr3, true).unwrap());
        let s = states(50);
        assert!(rp_gap(&point, |x| RPR3.as_written(x), &s) >= AS_WRITTEN_GAP);
        assert!(rp_gap(&point, |x| RPR3.corrected(x), &s) < AS_WRITTEN_GAP);
    }
}
