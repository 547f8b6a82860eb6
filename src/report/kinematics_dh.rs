//! Report section 1, the DH tables: each seed's table as the seed writes it (symbols and
//! constants) beside armlab's numeric table with its base offset, where and why they differ, and
//! two checks per robot: armlab's table against the URDF, and the seed's table (evaluated with the
//! seed's lengths, its joint variables mapped onto armlab's) against the URDF.

use super::document::{format_number, Basis, Cell, Document};
use super::{Context, SplitMix};
use crate::analytic::Family;
use crate::kinematics::dh::{DhConvention, DhJoint, DhRow, DhTable};
use crate::kinematics::ee_position;
use crate::kinematics::ik::num;
use crate::multibody::{Data, Model};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};

/// Both sides multiply at most six rigid transforms with O(1 m) entries: rounding stays ~1e-15 m,
/// so 1e-12 m leaves a margin of ~1000 and still catches any wrong length, sign or offset.
pub const DH_TOL: f64 = 1e-12;

/// A seed's DH table as the seed prints it, with the lengths it states and how its joint
/// variables and base frame map onto armlab's robot.
pub struct SeedTable {
    /// armlab's robot the table describes.
    pub robot: &'static str,
    /// Where the table is in the seeds.
    pub source: &'static str,
    /// The seed's column headings, in the seed's order.
    pub header: Vec<&'static str>,
    /// The seed's rows, cell by cell as printed (symbols, degrees or radians as the seed has them).
    pub rows: Vec<Vec<&'static str>>,
    /// The lengths the table is evaluated with, and where they come from.
    pub values: &'static str,
    /// The seed's joint variables in armlab's coordinates q.
    pub mapping: &'static str,
    /// Where the seed's table and armlab's differ, and why.
    pub differences: &'static str,
    /// The seed's rows as numbers (the seed's lengths), in the seed's own frame 0.
    pub table: DhTable,
    /// The seed's joint variables from armlab's q.
    pub to_seed: fn(&[f64]) -> Vec<f64>,
    /// The seed's frame 0 in armlab's base frame.
    pub seed_frame: Isometry3<f64>,
}

/// Seed 000's table (① D-H Parameter Table), Craig's form, L1 = L2 = 1 m.
pub fn seed_000_table() -> SeedTable {
    SeedTable {
        robot: "planar2",
        source: "seed 000, 1 Kinematics ②, D-H Parameter Table",
        header: vec!["i", "a_{i−1}", "α_{i−1}", "d_i", "θ_i"],
        rows: vec![
            vec!["1", "0", "0", "0", "θ1"],
            vec!["2", "L1", "0", "0", "θ2"],
            vec!["3", "L2", "0", "0", "0"],
        ],
        values: "L1 = L2 = 1 m (the seed's system parameters)",
        mapping: "θ1 = q1, θ2 = q2",
        differences: "The rows are the seed's (modified convention, row 3 the fixed tool offset L2). The seed's arm moves in its x–y plane; armlab's moves in the world x–z plane (gravity along −z, joints about −y), so armlab's table adds the base rotation Rx(90°): DH x → world x, DH y → world z, DH z → world −y. The check maps the seed's tool position through that rotation.",
        table: DhTable {
            name: "seed 000".into(),
            convention: DhConvention::Modified,
            base: Isometry3::identity(),
            rows: vec![
                DhRow::revolute(0.0, 0.0, 0.0, 0.0),
                DhRow::revolute(0.0, 0.0, 1.0, 0.0),
                DhRow::fixed(0.0, 0.0, 1.0, 0.0),
            ],
            tool: Isometry3::identity(),
        },
        to_seed: |q| q.to_vec(),
        seed_frame: rotation(Vector3::x_axis(), FRAC_PI_2),
    }
}

/// Seed 001's table (§2.1), standard convention. The seed states no lengths: armlab's L0, L1, L2,
/// and the L3 that puts the seed's tool at armlab's height.
pub fn seed_001_table() -> SeedTable {
    SeedTable {
        robot: "scara3",
        source: "seed 001, §2.1 DH table",
        header: vec!["Σ_i", "a_i", "α_i", "d_i", "θ_i"],
        rows: vec![
            vec!["0", "0", "0", "L_0", "0"],
            vec!["1", "L_1", "0", "0", "q_1"],
            vec!["2", "L_2", "0", "0", "q_2"],
            vec!["3", "0", "−π", "−L_3/2 + q_3", "π"],
            vec!["e", "0", "0", "0", "0"],
        ],
        values: "the seed states no lengths (\"L_0, L_1, L_2, L_3 are constants\"); armlab's L0 = 0.8 m (column), L1 = 0.5 m, L2 = 0.4 m, and L3 = 0.1 m, the value for which the seed's tool height L0 − L3/2 + q3 at q3 = 0 is armlab's 0.75 m",
        mapping: "q1, q2 as armlab's; q3_seed = −q3 (the seed's quill coordinate points up, armlab's down, as in the rest of this report)",
        differences: "armlab's table is its own parametrisation of the same arm, not the seed's rows: the seed's fixed row 0 (d = L0) is armlab's base offset z = 0.8 m; the seed turns the tool frame over in row 3 (θ = π, α = −π) and slides up along it with d = −L3/2 + q3, armlab turns frame 2 over with α2 = π on row 2 (so z2 points down) and slides down it with d3 = 0.05 + q3 (0.05 m from the arm plane to the tool at q3 = 0). Both tool frames point z down; the URDF's tool frame keeps z up (the position is what is compared).",
        table: DhTable {
            name: "seed 001".into(),
            convention: DhConvention::Standard,
            base: Isometry3::identity(),
            rows: vec![
                DhRow::fixed(0.0, 0.8, 0.0, 0.0),
                DhRow::revolute(0.0, 0.0, 0.5, 0.0),
                DhRow::revolute(0.0, 0.0, 0.4, 0.0),
                DhRow::prismatic(PI, -0.1 / 2.0, 0.0, -PI),
                DhRow::fixed(0.0, 0.0, 0.0, 0.0),
            ],
            tool: Isometry3::identity(),
        },
        to_seed: |q| vec![q[0], q[1], -q[2]],
        seed_frame: Isometry3::identity(),
    }
}

/// Seed 002's Table 1 (II.2.a): columns Rz, Tz, Tx, Rx (standard convention, degrees).
pub fn seed_002_table() -> SeedTable {
    SeedTable {
        robot: "rpr3",
        source: "seed 002, II.2.a, Table 1",
        header: vec!["No", "Rz", "Tz", "Tx", "Rx"],
        rows: vec![
            vec!["1", "theta1", "L1", "0", "90"],
            vec!["2", "90", "L2 + d2", "0", "-90"],
            vec!["3", "theta3", "0", "L3", "0"],
        ],
        values: "l1 = 1.0 m, l2 = 0.3 m, l3 = 0.2 m (II.1.a)",
        mapping: "θ1 = q1, d2 = q2, θ3 = q3",
        differences: "armlab's rows are the seed's: row 2's Tz = L2 + d2 is d = 0.3 m plus the slide q2. The seed's base O_B = (2.5, 2.5, 0) m is the scene's placement (scenes/rpr3_world.toml), not part of the table. The seed's printed H_3^2 (II.2.b) is Rz(θ3 − 90°) Tx(L3), not its own row 3, so its H_3^0, J and det J_v read θ3_seed = θ3 + 90° (checked below by evaluating them).",
        table: DhTable {
            name: "seed 002".into(),
            convention: DhConvention::Standard,
            base: Isometry3::identity(),
            rows: vec![
                DhRow::revolute(0.0, 1.0, 0.0, FRAC_PI_2),
                DhRow::prismatic(FRAC_PI_2, 0.3, 0.0, -FRAC_PI_2),
                DhRow::revolute(0.0, 0.0, 0.2, 0.0),
            ],
            tool: Isometry3::identity(),
        },
        to_seed: |q| q.to_vec(),
        seed_frame: Isometry3::identity(),
    }
}

fn rotation(axis: nalgebra::Unit<Vector3<f64>>, angle: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&axis, angle),
    )
}

/// Largest distance (m) between the tool position of `table` (frame 0 at `seed_frame`, joint
/// variables `to_seed(q)`) and `model`'s URDF forward kinematics over `n` random configurations
/// inside the limits; NaN if the table does not take the model's coordinates.
pub fn table_vs_urdf(
    model: &Model,
    table: &DhTable,
    to_seed: fn(&[f64]) -> Vec<f64>,
    seed_frame: &Isometry3<f64>,
    n: usize,
) -> f64 {
    let mut rng = SplitMix::new(2);
    let mut data = Data::new(model);
    let mut worst: f64 = 0.0;
    for _ in 0..n {
        let q = rng.configuration(model);
        let urdf = ee_position(model, &mut data, &q);
        match table.tool_position(&to_seed(&q)) {
            Ok(p) => worst = worst.max(((seed_frame * Point3::from(p)).coords - urdf).norm()),
            Err(_) => return f64::NAN,
        }
    }
    worst
}

/// Seed 002's printed H_3^0 (II.2.b), its tool position column, with the seed's θ3_seed = θ3 + 90°
/// and l1 = 1.0, l2 = `l2`, l3 = 0.2 m: (s1 c3 l3 + s1 (l2 + d2), −c1 c3 l3 − c1 (l2 + d2), s3 l3 + l1).
pub fn seed_002_h30_position(q: &[f64], l2: f64) -> Vector3<f64> {
    let (l1, l3) = (1.0, 0.2);
    let (s1, c1) = q[0].sin_cos();
    let (s3, c3) = (q[2] + FRAC_PI_2).sin_cos();
    let d2 = q[1];
    Vector3::new(
        s1 * c3 * l3 + s1 * (l2 + d2),
        -c1 * c3 * l3 - c1 * (l2 + d2),
        s3 * l3 + l1,
    )
}

/// Largest distance (m) between [`seed_002_h30_position`] (with `l2`) and `model`'s URDF FK.
pub fn h30_vs_urdf(model: &Model, l2: f64, n: usize) -> f64 {
    let mut rng = SplitMix::new(2);
    let mut data = Data::new(model);
    (0..n)
        .map(|_| {
            let q = rng.configuration(model);
            (seed_002_h30_position(&q, l2) - ee_position(model, &mut data, &q)).norm()
        })
        .fold(0.0, f64::max)
}

/// Writes the DH subsection of section 1.
pub fn write(ctx: &Context, doc: &mut Document) {
    doc.heading(3, "DH tables against the URDF");
    doc.source("seed 000 §1 (D-H parameter table), seed 001 §2.1 (DH table of the RRP arm), seed 002 II.2.a (Table 1, DH of the RPR arm)");
    doc.paragraph("For each robot: the seed's table as the seed prints it (its symbols, constants and units), armlab's numeric table (standard: Rz(θ) Tz(d) Tx(a) Rx(α); modified, Craig's: Rx(α) Tx(a) Rz(θ) Tz(d); q_i is armlab's joint coordinate) with its base offset, and where the two differ. Two checks each: armlab's table against armlab's URDF forward kinematics, and the seed's table, evaluated with the seed's lengths and the seed's joint variables mapped from armlab's q, against the same URDF FK, both as the largest tool-position distance over random configurations inside the limits.");
    let n = ctx.plan.samples(1000);
    for seed in [seed_000_table(), seed_001_table(), seed_002_table()] {
        let name = seed.robot;
        let model = match ctx.plan.robot(name) {
            Ok(m) => m,
            Err(e) => {
                doc.not_produced(&format!("{name} DH table"), &e);
                continue;
            }
        };
        let Some(table) = Family::ALL
            .into_iter()
            .find(|f| f.name() == name)
            .and_then(|f| Some(f.kinematics()?.dh_table()))
        else {
            doc.not_produced(&format!("{name} DH table"), "no closed-form kinematics");
            continue;
        };
        doc.paragraph(&format!("**{name}**: {} (as printed).", seed.source));
        let rows: Vec<Vec<Cell>> = seed
            .rows
            .iter()
            .map(|r| r.iter().map(|c| Cell::text(*c)).collect())
            .collect();
        doc.table(&seed.header, &rows);
        doc.paragraph(&format!(
            "Lengths: {}. Joint variables: {}.",
            seed.values, seed.mapping
        ));
        let rows: Vec<Vec<Cell>> = armlab_rows(&table);
        doc.paragraph(&format!(
            "armlab's `dh_table()` ({:?} convention), base {}, tool {}:",
            table.convention,
            describe_pose(&table.base),
            describe_pose(&table.tool)
        ));
        doc.table(&["row", "θ (rad)", "d (m)", "a (m)", "α (rad)"], &rows);
        doc.paragraph(&format!("Where they differ: {}", seed.differences));
        let armlab = table_vs_urdf(&model, &table, |q| q.to_vec(), &Isometry3::identity(), n);
        let seeds = table_vs_urdf(&model, &seed.table, seed.to_seed, &seed.seed_frame, n);
        doc.paragraph(&format!(
            "Largest tool-position distance to the URDF FK over {n} configurations: armlab's table {} m, the seed's table {} m.",
            format_number(armlab, 2),
            format_number(seeds, 2)
        ));
        doc.check_at_most(
            &format!("{name}: DH tool position = URDF FK ({n} configurations)"),
            Basis::Theory,
            armlab,
            "m",
            DH_TOL,
        );
        doc.check_at_most(
            &format!("{name}: the seed's DH table as printed (seed's lengths and joint variables) = URDF FK ({n} configurations)"),
            Basis::Seed,
            seeds,
            "m",
            DH_TOL,
        );
        if name == "rpr3" {
            let h = h30_vs_urdf(&model, 0.3, n);
            doc.paragraph(&format!("Seed 002's printed H_3^0 (II.2.b) gives the tool at (s1 c3 l3 + s1 (l2 + d2), −c1 c3 l3 − c1 (l2 + d2), s3 l3 + l1) with its θ3_seed = θ3 + 90°: largest distance to the URDF FK {} m.", format_number(h, 2)));
            doc.check_at_most(
                &format!("rpr3: seed 002's H_3^0 (II.2.b, θ3_seed = θ3 + 90°) tool position = URDF FK ({n} configurations)"),
                Basis::Seed,
                h,
                "m",
                DH_TOL,
            );
        }
    }
}

/// armlab's rows with each joint's constant shown beside its coordinate ("0.3 + q2").
fn armlab_rows(table: &DhTable) -> Vec<Vec<Cell>> {
    let mut k = 0;
    table
        .rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            if r.joint != DhJoint::Fixed {
                k += 1;
            }
            dh_row(i, k, r)
        })
        .collect()
}

fn dh_row(i: usize, k: usize, r: &DhRow) -> Vec<Cell> {
    let var = |constant: f64| {
        if constant == 0.0 {
            format!("q{k}")
        } else {
            format!("{} + q{k}", num(constant))
        }
    };
    let (theta, d) = match r.joint {
        DhJoint::Revolute => (Cell::text(var(r.theta + r.offset)), Cell::num(r.d)),
        DhJoint::Prismatic => (Cell::num(r.theta), Cell::text(var(r.d + r.offset))),
        DhJoint::Fixed => (Cell::num(r.theta), Cell::num(r.d)),
    };
    let label = if r.joint == DhJoint::Fixed {
        format!("{} (fixed)", i + 1)
    } else {
        format!("{}", i + 1)
    };
    vec![
        Cell::text(label),
        theta,
        d,
        Cell::num(r.a),
        Cell::num(r.alpha),
    ]
}

/// A rigid transform in words: its translation's non-zero components and its rotation as an
/// axis and an angle in degrees ("identity" if neither).
fn describe_pose(pose: &Isometry3<f64>) -> String {
    let mut parts = Vec::new();
    let t = pose.translation.vector;
    for (axis, v) in ["x", "y", "z"].iter().zip(t.iter()) {
        if v.abs() > 1e-15 {
            parts.push(format!("{axis} = {} m", num(*v)));
        }
    }
    if let Some((axis, angle)) = pose.rotation.axis_angle() {
        let named = ["x", "y", "z"]
            .iter()
            .enumerate()
            .find(|(i, _)| (axis[*i].abs() - 1.0).abs() < 1e-12)
            .map(|(i, n)| (n, axis[i].signum()));
        let deg = angle.to_degrees();
        parts.push(match named {
            Some((n, s)) => format!("R{n}({}°)", num(s * deg)),
            None => format!("rotation {}° about {axis:?}", num(deg)),
        });
    }
    if parts.is_empty() {
        "identity".into()
    } else {
        parts.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::model as robot;

    #[test]
    fn the_seeds_tables_match_the_urdf() {
        for seed in [seed_000_table(), seed_001_table(), seed_002_table()] {
            let model = robot(seed.robot);
            let d = table_vs_urdf(&model, &seed.table, seed.to_seed, &seed.seed_frame, 50);
            assert!(d <= DH_TOL, "{}: {d}", seed.robot);
        }
        assert!(h30_vs_urdf(&robot("rpr3"), 0.3, 50) <= DH_TOL);
    }

    #[test]
    fn a_wrong_link_length_in_the_seed_table_fails_the_check() {
        // The seed's L1 read as 0.55 m instead of 0.5 m: tool positions move by up to 0.05 m.
        let mut seed = seed_001_table();
        seed.table.rows[1].a = 0.55;
        let model = robot("scara3");
        let d = table_vs_urdf(&model, &seed.table, seed.to_seed, &seed.seed_frame, 50);
        assert!(d > 0.01, "{d}");
        // Without the seed's sign of q3 the quill goes the wrong way.
        let seed = seed_001_table();
        let d = table_vs_urdf(&model, &seed.table, |q| q.to_vec(), &seed.seed_frame, 50);
        assert!(d > 0.01, "{d}");
    }

    #[test]
    fn a_wrong_link_length_in_the_model_fails_the_check() {
        // rpr3's l2 = 0.35 m in the model (joint2 placed 0.35 m out instead of 0.3 m).
        let mut model = robot("rpr3");
        model.joints[1].placement.translation.vector.y = -0.35;
        let seed = seed_002_table();
        let d = table_vs_urdf(&model, &seed.table, seed.to_seed, &seed.seed_frame, 50);
        assert!((d - 0.05).abs() < 1e-9, "{d}");
        assert!(h30_vs_urdf(&model, 0.3, 50) > 0.049);
        // The seed's H_3^0 read with θ3_seed = θ3 (no 90°) misses too.
        let model = robot("rpr3");
        let mut data = Data::new(&model);
        let q = [0.3, 0.2, 0.7];
        let wrong = seed_002_h30_position(&[q[0], q[1], q[2] - FRAC_PI_2], 0.3);
        assert!((wrong - ee_position(&model, &mut data, &q)).norm() > 0.01);
    }

    #[test]
    fn armlab_rows_show_each_joints_constant() {
        let rows = armlab_rows(&crate::analytic::rpr3::dh_table());
        assert_eq!(rows[1][2].render(), "0.3 + q2");
        let rows = armlab_rows(&crate::analytic::scara3::dh_table());
        assert_eq!(rows[2][2].render(), "0.05 + q3");
        let base = describe_pose(&crate::analytic::scara3::dh_table().base);
        assert_eq!(base, "z = 0.8 m");
        let base = describe_pose(&crate::analytic::planar2::dh_table().base);
        assert_eq!(base, "Rx(90°)");
    }
}
