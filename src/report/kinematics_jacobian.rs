//! Report section 1, the seeds' Jacobians: seed 001's geometric Jacobian of the SCARA (§2.4) and
//! why its analytical ZYZ Jacobian (§2.5) cannot be formed, and seed 002's Jacobian of the RPR arm
//! (II.2.e); each printed as the seed writes it, evaluated from the seed's expression and compared
//! with armlab's geometric Jacobian.

use super::document::{format_number, Basis, Cell, Document};
use super::kinematics_dh::seed_001_table;
use super::{Context, SplitMix};
use crate::kinematics::analytical::{ee_analytical_jacobian, AnalyticalError};
use crate::kinematics::{forward_kinematics, frame_jacobian, frame_pose};
use crate::multibody::{Data, Model};
use nalgebra::{DMatrix, Matrix3, Matrix6x3, Rotation3};
use std::f64::consts::FRAC_PI_2;

/// Both Jacobians are sums of products of sines, cosines and O(1 m) lengths: rounding stays
/// ~1e-16, so 1e-12 leaves a margin of ~1e4 and still catches any wrong length or sign.
pub const JACOBIAN_TOL: f64 = 1e-12;

/// Seed 001's J_g (§2.4) at (q1, q2) with lengths L1, L2 (its q3 enters nowhere).
pub fn seed_001_geometric(q: &[f64], l1: f64, l2: f64) -> Matrix6x3<f64> {
    let (s1, c1) = q[0].sin_cos();
    let (s2, c2) = q[1].sin_cos();
    Matrix6x3::new(
        -l1 * s1 - l2 * c1 * s2 - l2 * c2 * s1,
        -l2 * c1 * s2 - l2 * c2 * s1,
        0.0,
        l1 * c1 + l2 * c1 * c2 - l2 * s1 * s2,
        l2 * c1 * c2 - l2 * s1 * s2,
        0.0,
        0.0,
        0.0,
        1.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        1.0,
        1.0,
        0.0,
    )
}

/// Seed 002's J (II.2.e) at armlab's q = (θ1, d2, θ3) with l2, l3; the seed's c3, s3 are of its
/// θ3_seed = θ3 + 90° (its printed H_3^2 is Rz(θ3 − 90°) Tx(l3)).
pub fn seed_002_jacobian(q: &[f64], l2: f64, l3: f64) -> Matrix6x3<f64> {
    let (s1, c1) = q[0].sin_cos();
    let d2 = q[1];
    let (s3, c3) = (q[2] + FRAC_PI_2).sin_cos();
    Matrix6x3::new(
        c1 * c3 * l3 + c1 * (l2 + d2),
        s1,
        -s1 * s3 * l3,
        s1 * c3 * l3 + s1 * (l2 + d2),
        -c1,
        c1 * s3 * l3,
        0.0,
        0.0,
        c3 * l3,
        0.0,
        0.0,
        -c1,
        0.0,
        0.0,
        -s1,
        1.0,
        0.0,
        0.0,
    )
}

/// Largest entry of |J_armlab(q) − seed(q) · diag(col_sign)| over `n` random configurations
/// inside the limits, J_armlab the geometric Jacobian of `model`'s tool (linear rows first).
pub fn jacobian_gap(
    model: &Model,
    seed: impl Fn(&[f64]) -> Matrix6x3<f64>,
    col_sign: [f64; 3],
    n: usize,
) -> f64 {
    let mut rng = SplitMix::new(5);
    let mut data = Data::new(model);
    let mut worst: f64 = 0.0;
    for _ in 0..n {
        let q = rng.configuration(model);
        let j = frame_jacobian(model, &mut data, &q, model.ee_frame);
        if j.shape() != (6, 3) {
            return f64::NAN;
        }
        let s = seed(&q);
        for r in 0..6 {
            for c in 0..3 {
                worst = worst.max((j[(r, c)] - col_sign[c] * s[(r, c)]).abs());
            }
        }
    }
    worst
}

/// Seed 001's T_a(φ) (§2.5) at ZYZ angles (φ, ϑ): ω = T_a (φ̇, ϑ̇, ψ̇).
pub fn seed_001_ta(phi: f64, theta: f64) -> Matrix3<f64> {
    let (sp, cp) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    Matrix3::new(0.0, -sp, cp * st, 0.0, cp, sp * st, 1.0, 0.0, ct)
}

/// ZYZ φ and ϑ of a rotation, read off its third column (ϑ = atan2(√(r13² + r23²), r33)).
pub fn zyz_phi_theta(r: &Rotation3<f64>) -> (f64, f64) {
    let m = r.matrix();
    (
        m[(1, 2)].atan2(m[(0, 2)]),
        m[(0, 2)].hypot(m[(1, 2)]).atan2(m[(2, 2)]),
    )
}

/// What [`zyz_singularity`] measured over its configurations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZyzMeasure {
    /// Largest |det T_a| at the ZYZ angles of armlab's URDF tool frame.
    pub det_urdf: f64,
    /// Largest |det T_a| at the ZYZ angles of the seed's DH tool frame (§2.1 table).
    pub det_seed: f64,
    /// Largest σ_min/σ_max of T_a (the reciprocal condition number), both tool frames.
    pub rcond: f64,
    /// Share of configurations at which armlab's `ee_analytical_jacobian` refuses (0 … 1).
    pub refused: f64,
}

/// σ_min/σ_max of a 3×3 matrix.
fn rcond(m: &Matrix3<f64>) -> f64 {
    let sv = m.singular_values();
    sv.min() / sv.max()
}

/// The ZYZ representation at the tool of `model` (and of the seed's §2.1 table) over `n` random
/// configurations: T_a's determinant −sin ϑ and condition, and whether armlab refuses J_A.
pub fn zyz_singularity(model: &Model, n: usize) -> ZyzMeasure {
    let seed = seed_001_table();
    let mut rng = SplitMix::new(6);
    let mut data = Data::new(model);
    let mut out = ZyzMeasure {
        det_urdf: 0.0,
        det_seed: 0.0,
        rcond: 0.0,
        refused: 0.0,
    };
    let mut refused = 0usize;
    for _ in 0..n {
        let q = rng.configuration(model);
        forward_kinematics(model, &mut data, &q);
        let urdf = frame_pose(model, &data, model.ee_frame)
            .rotation
            .to_rotation_matrix();
        let (phi, theta) = zyz_phi_theta(&urdf);
        let t = seed_001_ta(phi, theta);
        out.det_urdf = out.det_urdf.max(t.determinant().abs());
        out.rcond = out.rcond.max(rcond(&t));
        if let Ok(pose) = seed.table.tool_pose(&(seed.to_seed)(&q)) {
            let (phi, theta) = zyz_phi_theta(&pose.rotation.to_rotation_matrix());
            let t = seed_001_ta(phi, theta);
            out.det_seed = out.det_seed.max(t.determinant().abs());
            out.rcond = out.rcond.max(rcond(&t));
        } else {
            out.det_seed = f64::NAN;
        }
        if matches!(
            ee_analytical_jacobian(model, &mut data, &q),
            Err(AnalyticalError::EulerSingular { .. })
        ) {
            refused += 1;
        }
    }
    out.refused = refused as f64 / n.max(1) as f64;
    out
}

/// A 6×3 matrix as table rows, each entry a number.
fn numeric_rows(m: &DMatrix<f64>) -> Vec<Vec<Cell>> {
    let names = ["v_x", "v_y", "v_z", "ω_x", "ω_y", "ω_z"];
    (0..m.nrows())
        .map(|r| {
            let mut row = vec![Cell::text(names.get(r).copied().unwrap_or(""))];
            row.extend((0..m.ncols()).map(|c| Cell::Num(m[(r, c)], 6)));
            row
        })
        .collect()
}

/// A matrix as printed by a seed, one string per entry.
fn symbolic_rows(rows: &[[&str; 3]]) -> Vec<Vec<Cell>> {
    let names = ["v_x", "v_y", "v_z", "ω_x", "ω_y", "ω_z"];
    rows.iter()
        .zip(names)
        .map(|(r, n)| {
            let mut row = vec![Cell::text(n)];
            row.extend(r.iter().map(|e| Cell::text(*e)));
            row
        })
        .collect()
}

fn to_dmatrix(m: &Matrix6x3<f64>) -> DMatrix<f64> {
    DMatrix::from_iterator(6, 3, m.iter().copied())
}

/// One table of the seed's evaluated Jacobian (left) beside armlab's (right), columns named by
/// the joint variables `q`.
fn seed_beside_armlab(
    doc: &mut Document,
    seed: &DMatrix<f64>,
    armlab: &DMatrix<f64>,
    q: [&str; 3],
) {
    let rows: Vec<Vec<Cell>> = numeric_rows(seed)
        .into_iter()
        .zip(numeric_rows(armlab))
        .map(|(mut a, b)| {
            a.extend(b.into_iter().skip(1));
            a
        })
        .collect();
    let header: Vec<String> = std::iter::once("row".to_string())
        .chain(q.iter().map(|v| format!("seed {v}")))
        .chain(q.iter().map(|v| format!("armlab {v}")))
        .collect();
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    doc.table(&header, &rows);
}

/// Writes the Jacobian subsections of section 1.
pub fn write(ctx: &Context, doc: &mut Document) {
    let part = scara3_jacobians(ctx, doc);
    doc.produced("Seed 001's geometric and analytical Jacobians", part);
    let part = rpr3_jacobian(ctx, doc);
    doc.produced("Seed 002's Jacobian", part);
}

fn scara3_jacobians(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(3, "scara3: seed 001's geometric Jacobian (§2.4)");
    doc.source("seed 001 §2.4 (geometric Jacobian)");
    let model = ctx.plan.robot("scara3")?;
    let n = ctx.plan.samples(1000);
    doc.paragraph("The seed's J_g as printed (its q1, q2; rows v then ω, base axes):");
    doc.table(
        &["row", "q1", "q2", "q3"],
        &symbolic_rows(&[
            ["−L1 s1 − L2 c1 s2 − L2 c2 s1", "−L2 c1 s2 − L2 c2 s1", "0"],
            ["L1 c1 + L2 c1 c2 − L2 s1 s2", "L2 c1 c2 − L2 s1 s2", "0"],
            ["0", "0", "1"],
            ["0", "0", "0"],
            ["0", "0", "0"],
            ["1", "1", "0"],
        ]),
    );
    let (l1, l2) = (0.5, 0.4);
    let q = [0.4, 1.2, 0.1];
    let mut data = Data::new(&model);
    let armlab = frame_jacobian(&model, &mut data, &q, model.ee_frame);
    let seed = to_dmatrix(&seed_001_geometric(&q, l1, l2));
    doc.paragraph(&format!("At q = ({}, {}, {}) with L1 = 0.5 m, L2 = 0.4 m (armlab's; the seed states no lengths), the seed's expression (left three columns) and armlab's geometric Jacobian of the tool (right):", q[0], q[1], q[2]));
    seed_beside_armlab(doc, &seed, &armlab, ["q1", "q2", "q3"]);
    let signed = jacobian_gap(
        &model,
        |q| seed_001_geometric(q, l1, l2),
        [1.0, 1.0, -1.0],
        n,
    );
    let unsigned = jacobian_gap(&model, |q| seed_001_geometric(q, l1, l2), [1.0; 3], n);
    doc.paragraph(&format!("They differ in one entry, ∂z/∂q3: +1 in the seed, −1 in armlab. The seed's quill coordinate moves the tool up (its tool height L0 − L3/2 + q3), armlab's moves it down (0.75 − q3), so q3_seed = −q3 and the seed's third column enters armlab's with the sign flipped: J_armlab = J_g,seed · diag(1, 1, −1). Over {n} random configurations the largest entry of |J_armlab − J_g,seed · diag(1, 1, −1)| is {} (without the sign flip: {}).", format_number(signed, 2), format_number(unsigned, 3)));
    doc.check_at_most(
        &format!("scara3: seed 001 §2.4 geometric Jacobian (q3 sign flipped) = armlab's ({n} configurations)"),
        Basis::Seed,
        signed,
        "",
        JACOBIAN_TOL,
    );

    doc.heading(
        3,
        "scara3: seed 001's analytical (ZYZ) Jacobian (§2.5) cannot be formed",
    );
    doc.source("seed 001 §2.5 (analytical Jacobian, ZYZ Euler angles)");
    doc.paragraph("The seed forms J_A = T⁻¹ J with T = diag(I₃, T_a) and T_a(φ) = [0, −sφ, cφ sϑ; 0, cφ, sφ sϑ; 1, 0, cϑ], det T_a = −sin ϑ. Both revolute axes and the slide are vertical, so the tool's z axis stays parallel to the base z at every configuration: r33 = −1 for the seed's tool frame (its §2.1 table, ϑ = π) and r33 = +1 for armlab's URDF tool frame (ϑ = 0). Then sin ϑ = 0, T_a's first and third columns are both ±z (rank 2), T_a has no inverse and J_A = T⁻¹ J cannot be formed at any configuration. The 5-row J_A the seed prints is therefore not T⁻¹ J; its rows 4 and 5, (1, 1, 0) and (0, 0, 0), are the rates of q1 + q2 (the tool's angle about z, the only orientation that changes) and of a constant angle.");
    let seed = seed_001_table();
    let rows: Vec<Vec<Cell>> = [[0.4, 1.2, 0.1], [0.0, 0.0, 0.0], [2.0, -1.0, 0.3]]
        .iter()
        .map(|q| {
            forward_kinematics(&model, &mut data, q);
            let r = frame_pose(&model, &data, model.ee_frame)
                .rotation
                .to_rotation_matrix();
            let (phi, theta) = zyz_phi_theta(&r);
            let t = seed_001_ta(phi, theta);
            let sv = t.singular_values();
            let seed_r33 = seed
                .table
                .tool_pose(&(seed.to_seed)(q))
                .map_or(f64::NAN, |p| {
                    p.rotation.to_rotation_matrix().matrix()[(2, 2)]
                });
            vec![
                Cell::text(format!("({}, {}, {})", q[0], q[1], q[2])),
                Cell::Num(seed_r33, 6),
                Cell::Num(r.matrix()[(2, 2)], 6),
                Cell::Num(theta, 3),
                Cell::Num(t.determinant(), 3),
                Cell::Num(sv.max(), 4),
                Cell::Num(sv.min(), 3),
            ]
        })
        .collect();
    doc.table(
        &[
            "q",
            "r33 (URDF tool)",
            "ϑ (rad)",
            "det T_a",
            "σ_max(T_a)",
            "σ_min(T_a)",
        ],
        &rows,
    );
    let m = zyz_singularity(&model, n);
    doc.paragraph(&format!("Over {n} random configurations: largest |det T_a| {} at the URDF tool's angles and {} at the seed's tool's; largest σ_min/σ_max of T_a {}; armlab's `ee_analytical_jacobian` refuses (ZYZ singular) at {} % of them. The operational-space model of assignment 5 uses only the position rows, where J_A equals J's linear rows.", format_number(m.det_urdf, 2), format_number(m.det_seed, 2), format_number(m.rcond, 2), format_number(100.0 * m.refused, 4)));
    doc.check_at_most(
        &format!("scara3: seed 001 §2.5 det T_a(φ) = −sin ϑ at the tool's ZYZ angles, URDF and seed tool frames ({n} configurations)"),
        Basis::Seed,
        m.det_urdf.max(m.det_seed),
        "",
        JACOBIAN_TOL,
    );
    doc.check_at_most(
        &format!("scara3: reciprocal condition number σ_min/σ_max of T_a ({n} configurations)"),
        Basis::Theory,
        m.rcond,
        "",
        JACOBIAN_TOL,
    );
    doc.check(
        &format!("scara3: analytical Jacobian refused as ZYZ-singular ({n} configurations)"),
        Basis::Theory,
        100.0 * m.refused,
        "%",
        "= 100 %",
        m.refused == 1.0,
    );
    Ok(())
}

fn rpr3_jacobian(ctx: &Context, doc: &mut Document) -> Result<(), String> {
    doc.heading(3, "rpr3: seed 002's Jacobian (II.2.e)");
    doc.source("seed 002 II.2.e (Jacobian of the manipulator)");
    let model = ctx.plan.robot("rpr3")?;
    let n = ctx.plan.samples(1000);
    doc.paragraph("The seed's J = [J_v; J_ω] with J_v = [z0 × (O3 − O0), z1, z2 × (O3 − O2)] and J_ω = [z0, 0, z2], as printed (its c3, s3 are of θ3_seed = θ3 + 90°, see the DH tables above):");
    doc.table(
        &["row", "θ1", "d2", "θ3"],
        &symbolic_rows(&[
            ["c1 c3 l3 + c1 (l2 + d2)", "s1", "−s1 s3 l3"],
            ["s1 c3 l3 + s1 (l2 + d2)", "−c1", "c1 s3 l3"],
            ["0", "0", "c3 l3"],
            ["0", "0", "−c1"],
            ["0", "0", "−s1"],
            ["1", "0", "0"],
        ]),
    );
    let (l2, l3) = (0.3, 0.2);
    let q = [0.6, 0.3, 0.8];
    let mut data = Data::new(&model);
    let armlab = frame_jacobian(&model, &mut data, &q, model.ee_frame);
    let seed = to_dmatrix(&seed_002_jacobian(&q, l2, l3));
    doc.paragraph(&format!("At q = ({}, {} m, {}) with l2 = 0.3 m, l3 = 0.2 m: the seed's expression (θ3_seed = θ3 + 90°, left) and armlab's geometric Jacobian of the tool (right):", q[0], q[1], q[2]));
    seed_beside_armlab(doc, &seed, &armlab, ["θ1", "d2", "θ3"]);
    let gap = jacobian_gap(&model, |q| seed_002_jacobian(q, l2, l3), [1.0; 3], n);
    doc.paragraph(&format!(
        "Over {n} random configurations the largest entry of |J_armlab − J_seed| is {}.",
        format_number(gap, 2)
    ));
    doc.check_at_most(
        &format!(
            "rpr3: seed 002 II.2.e Jacobian (θ3_seed = θ3 + 90°) = armlab's ({n} configurations)"
        ),
        Basis::Seed,
        gap,
        "",
        JACOBIAN_TOL,
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::model as robot;
    use nalgebra::{Isometry3, UnitQuaternion, Vector3};

    #[test]
    fn the_seeds_jacobians_match_armlabs() {
        let scara = robot("scara3");
        let g = jacobian_gap(
            &scara,
            |q| seed_001_geometric(q, 0.5, 0.4),
            [1.0, 1.0, -1.0],
            50,
        );
        assert!(g <= JACOBIAN_TOL, "{g}");
        let rpr = robot("rpr3");
        let g = jacobian_gap(&rpr, |q| seed_002_jacobian(q, 0.3, 0.2), [1.0; 3], 50);
        assert!(g <= JACOBIAN_TOL, "{g}");
        let m = zyz_singularity(&scara, 50);
        assert!(
            m.det_urdf.max(m.det_seed) <= JACOBIAN_TOL && m.rcond <= JACOBIAN_TOL,
            "{m:?}"
        );
        assert_eq!(m.refused, 1.0);
    }

    #[test]
    fn a_wrong_link_length_or_sign_fails_the_jacobian_checks() {
        // scara3 with L1 = 0.55 m in the model: the q1 column moves by up to 0.05.
        let mut scara = robot("scara3");
        scara.joints[1].placement.translation.vector.x = 0.55;
        let g = jacobian_gap(
            &scara,
            |q| seed_001_geometric(q, 0.5, 0.4),
            [1.0, 1.0, -1.0],
            50,
        );
        assert!(g > 0.01, "{g}");
        // Without the q3 sign the entry ∂z/∂q3 differs by 2.
        let scara = robot("scara3");
        let g = jacobian_gap(&scara, |q| seed_001_geometric(q, 0.5, 0.4), [1.0; 3], 50);
        assert!((g - 2.0).abs() < 1e-12, "{g}");
        // rpr3 with l3 = 0.25 m in the model.
        let mut rpr = robot("rpr3");
        let ee = rpr.ee_frame;
        rpr.frames[ee].placement.translation.vector.x = 0.25;
        let g = jacobian_gap(&rpr, |q| seed_002_jacobian(q, 0.3, 0.2), [1.0; 3], 50);
        assert!(g > 0.01, "{g}");
    }

    #[test]
    fn a_tilted_tool_axis_makes_the_zyz_representation_regular() {
        // Joint 1's axis tilted by 0.1 rad about x: the tool z leaves the base z, sin ϑ ≈ 0.1.
        let mut scara = robot("scara3");
        let tilt = Isometry3::from_parts(
            nalgebra::Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.1),
        );
        scara.joints[0].placement *= tilt;
        let m = zyz_singularity(&scara, 50);
        assert!(m.det_urdf > 0.09 && m.rcond > 0.01, "{m:?}");
        assert!(m.refused < 1.0, "{m:?}");
    }

    #[test]
    fn both_dh_tool_frames_of_scara3_point_down() {
        let q = [0.4, 1.2, 0.1];
        let seed = seed_001_table();
        let s = seed.table.tool_pose(&(seed.to_seed)(&q)).unwrap();
        let a = crate::analytic::scara3::dh_table().tool_pose(&q).unwrap();
        for pose in [s, a] {
            let z = pose.rotation * Vector3::z();
            assert!((z + Vector3::z()).norm() < 1e-12, "{z}");
        }
    }
}
