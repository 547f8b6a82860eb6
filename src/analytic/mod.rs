//! armlab's closed-form robots (planar2, scara3, rpr3, pendulum1), one file each holding its
//! Lagrangian dynamics (M, C, g derived by hand, parameters read from the URDF model so that they
//! stay consistent with it and with [`Model::scaled`]), its closed-form IK, its singular sets and
//! its seed's DH table. Which robot a model is gets decided once, by name, as a [`Family`]; the
//! functions below dispatch through it. The generic machinery these files use (DLS IK, the
//! singular-condition type, DH tables) is in [`crate::kinematics`].
//!
//! Adding a closed-form robot: a file `<name>.rs` with its parameters type implementing
//! [`Lagrangian`] (its `from_model` checks the structure with [`structure::Structure`]), a
//! `dynamics(&Model)` function, and, if it has closed-form kinematics, a unit struct implementing
//! [`ClosedFormKinematics`]; then one variant in [`Family`] and one arm in each of its matches.

pub mod closed;
pub mod family;
pub mod pendulum1;
pub mod planar2;
pub mod rpr3;
pub mod scara3;
mod small;
pub mod structure;
mod two_link;

pub use closed::{ClosedForm, Lagrangian};
pub use family::{ClosedFormKinematics, Family};
pub use pendulum1::Pendulum1Params;
pub use planar2::Planar2Params;
pub use rpr3::Rpr3Params;
pub use scara3::Scara3Params;

use crate::dynamics::{Dynamics, DynamicsError};
use crate::kinematics::dh::DhTable;
use crate::kinematics::ik::{checked_branches, finite_target, IkError};
use crate::kinematics::singularity::SingularCondition;
use crate::multibody::Model;
use nalgebra::Vector3;

/// The closed-form model of `model`, recognised by its robot name; an error if the robot has no
/// closed form or its structure differs from the one the formulas assume.
pub fn closed_form(model: &Model) -> Result<Box<dyn Dynamics>, DynamicsError> {
    match Family::of(model) {
        Some(family) => family.dynamics(model),
        None => Err(DynamicsError::Unsupported(format!(
            "no closed-form model for robot '{}' (closed forms exist for {}); use --model generic",
            model.name,
            Family::ALL.map(Family::name).join(", ")
        ))),
    }
}

/// The closed-form kinematics of `model`'s family, or NoClosedForm with `reason(list)`, where
/// list names the families that have them.
fn kinematics_of(
    model: &Model,
    reason: impl FnOnce(&str) -> String,
) -> Result<&'static dyn ClosedFormKinematics, IkError> {
    Family::of(model)
        .and_then(Family::kinematics)
        .ok_or_else(|| {
            let with: Vec<&str> = Family::ALL
                .into_iter()
                .filter(|f| f.kinematics().is_some())
                .map(Family::name)
                .collect();
            IkError::NoClosedForm {
                robot: model.name.clone(),
                reason: reason(&family::listed(&with)),
            }
        })
}

/// Every closed-form IK branch of armlab's robots (by family) for the ee position `target`,
/// inside the joint limits and without duplicates, each verified by forward kinematics. Order:
/// planar2 and scara3 elbow down (q2 ≥ 0) then elbow up; rpr3 (ρ > 0, s3 ≥ 0), (ρ > 0, s3 < 0),
/// (ρ < 0, s3 ≥ 0), (ρ < 0, s3 < 0).
pub fn closed_form_ik(model: &Model, target: &Vector3<f64>) -> Result<Vec<Vec<f64>>, IkError> {
    finite_target(target)?;
    let kinematics = kinematics_of(model, |with| {
        format!("closed forms exist for {with}; use dls_ik")
    })?;
    let raw = kinematics.ik_branches(model, target)?;
    checked_branches(model, target, &raw)
}

/// The singular conditions of armlab's robots (by family): det J_v = 0 exactly on their union.
/// Other robots: NoClosedForm (use [`crate::kinematics::singularity::manipulability`] or
/// [`crate::kinematics::singularity::is_near_singular`] numerically).
pub fn singularities(model: &Model) -> Result<Vec<SingularCondition>, IkError> {
    kinematics_of(model, |with| {
        format!("singular conditions are derived for {with}")
    })?
    .singular_conditions(model)
}

/// det J_v in closed form, for armlab's robots (each family's file has the derivation).
pub fn det_jv_closed_form(model: &Model, q: &[f64]) -> Result<f64, IkError> {
    kinematics_of(model, |with| format!("det J_v is derived for {with}"))?.det_jv(model, q)
}

/// The seed's DH table for a robot of armlab's, by family.
pub fn dh_table(model: &Model) -> Option<DhTable> {
    Family::of(model)
        .and_then(Family::kinematics)
        .map(|k| k.dh_table())
}

#[cfg(test)]
mod urdf_tests {
    use crate::kinematics::{forward_kinematics, frame_pose};
    use crate::multibody::Data;
    use crate::multibody::{JointKind, Model};
    use crate::robot::LoadOptions;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
    use std::path::Path;

    use crate::testing::model as load;

    #[test]
    fn seed_robots_load() {
        use JointKind::*;
        for (name, kinds, masses) in [
            ("planar2", vec![Revolute, Revolute], vec![1.0, 1.0]),
            (
                "scara3",
                vec![Revolute, Revolute, Prismatic],
                vec![1.0, 0.8, 0.1],
            ),
            (
                "rpr3",
                vec![Revolute, Prismatic, Revolute],
                vec![1.0, 0.5, 0.2],
            ),
            ("pendulum1", vec![Revolute], vec![1.0]),
        ] {
            let m = load(name);
            assert_eq!(m.name, name);
            assert_eq!(
                m.joints.iter().map(|j| j.kind).collect::<Vec<_>>(),
                kinds,
                "{name}"
            );
            let got: Vec<f64> = m.bodies.iter().map(|b| b.inertia.mass).collect();
            assert_eq!(got, masses, "{name}");
            assert_eq!(m.frames[m.ee_frame].name, "ee", "{name}");
        }
    }

    #[test]
    fn scara3_tool_tip_height() {
        let m = load("scara3");
        let mut data = Data::new(&m);
        for q3 in [0.0, 0.1, 0.35, 0.6] {
            let p = crate::kinematics::ee_position(&m, &mut data, &[0.3, -1.1, q3]);
            // Same float operations up to a few roundings: 1e-15 m.
            assert!((p.z - (0.75 - q3)).abs() < 1e-15, "q3 = {q3}: z = {}", p.z);
        }
        assert_eq!(m.damping(), vec![0.0; 3]);
    }

    #[test]
    fn pendulum1_parameters() {
        let m = load("pendulum1");
        let b = &m.bodies[0].inertia;
        assert_eq!((b.mass, b.inertia_com[(1, 1)]), (1.0, 0.21));
        assert_eq!(m.damping(), vec![0.1]);
    }

    /// The `<inertial><origin>` is the centre of mass in the link frame. Fails while
    /// `Inertia::transformed` (src/robot/model.rs) applies only the rotation of the pose to the COM.
    #[test]
    fn inertial_origin_is_the_com() {
        for (name, coms) in [
            ("planar2", vec![[0.5, 0.0, 0.0], [0.5, 0.0, 0.0]]),
            (
                "scara3",
                vec![[0.25, 0.0, 0.0], [0.2, 0.0, 0.0], [0.0, 0.0, -0.15]],
            ),
            (
                "rpr3",
                vec![[0.0, 0.0, 0.5], [0.0, 0.0, -0.15], [0.1, 0.0, 0.0]],
            ),
            ("pendulum1", vec![[0.0, 0.0, -0.3]]),
        ] {
            let m = load(name);
            for (b, c) in m.bodies.iter().zip(coms) {
                // Exact up to the merge's (m c) / m rounding.
                let err = (b.inertia.com - Vector3::from(c)).norm();
                assert!(
                    err < 1e-15,
                    "{name} body '{}': COM {:?}, expected {c:?}",
                    b.name,
                    b.inertia.com
                );
            }
        }
        // Hence I about the pendulum joint = 0.21 + 1 * 0.3^2 and G = m g lc.
        let b = load("pendulum1").bodies[0].inertia;
        assert!((b.inertia_origin()[(1, 1)] - 0.3).abs() < 1e-15);
        assert!((b.mass * 9.81 * -b.com.z - 2.943).abs() < 1e-15);
    }

    /// Standard DH link transform A = Rz(theta) Tz(d) Tx(a) Rx(alpha).
    fn dh(theta: f64, d: f64, a: f64, alpha: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta),
        ) * Translation3::new(0.0, 0.0, d)
            * Translation3::new(a, 0.0, 0.0)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha)
    }

    #[test]
    fn rpr3_urdf_equals_dh_product() {
        let m = load("rpr3");
        let mut data = Data::new(&m);
        let (l1, l2, l3) = (1.0, 0.3, 0.2);
        let half_pi = std::f64::consts::FRAC_PI_2;
        // Deterministic LCG so failures reproduce.
        let mut state: u64 = 0x2545_F491_4F6C_DD1D;
        let mut uniform = |lo: f64, hi: f64| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((state >> 11) as f64 / (1u64 << 53) as f64)
        };
        for _ in 0..100 {
            let q = [uniform(-3.2, 3.2), uniform(0.0, 0.6), uniform(-3.2, 3.2)];
            let expected = dh(q[0], l1, 0.0, half_pi)
                * dh(half_pi, l2 + q[1], 0.0, -half_pi)
                * dh(q[2], 0.0, l3, 0.0);
            forward_kinematics(&m, &mut data, &q);
            let got = frame_pose(&m, &data, m.ee_frame);
            // Both are products of a handful of rotations of unit size: 1e-12 is ~1e4 ulps of slack.
            let dp = (got.translation.vector - expected.translation.vector).norm();
            let dr = (got.rotation.to_rotation_matrix().matrix()
                - expected.rotation.to_rotation_matrix().matrix())
            .abs()
            .max();
            assert!(
                dp < 1e-12 && dr < 1e-12,
                "q = {q:?}: position error {dp}, rotation error {dr}"
            );
            // And the closed form the URDF comment promises.
            let r = l2 + q[1] - l3 * q[2].sin();
            let closed = Vector3::new(r * q[0].sin(), -r * q[0].cos(), l1 + l3 * q[2].cos());
            assert!((got.translation.vector - closed).norm() < 1e-12);
        }
    }

    /// `text` with `from` replaced by `to` (exactly once) parsed as `name.urdf`.
    fn altered(name: &str, from: &str, to: &str) -> Model {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("urdf")
            .join(format!("{name}.urdf"));
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text.matches(from).count(),
            1,
            "'{from}' must occur once in {name}.urdf"
        );
        crate::robot::parse_urdf(&text.replacen(from, to, 1), &path, &LoadOptions::default())
            .unwrap()
    }

    fn closed_form_error(model: &Model) -> String {
        match super::closed_form(model) {
            Ok(_) => panic!("closed form accepted a model it was not derived for"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn closed_forms_exist_for_the_four_robots() {
        for family in super::Family::ALL {
            let name = family.name();
            let dynamics = super::closed_form(&load(name)).unwrap();
            assert_eq!(dynamics.name(), name);
            assert_eq!(dynamics.kind(), crate::dynamics::ModelKind::ClosedForm);
        }
    }

    #[test]
    fn unknown_robot_is_an_error() {
        let err = closed_form_error(&altered(
            "planar2",
            "<robot name=\"planar2\">",
            "<robot name=\"ur5\">",
        ));
        assert_eq!(
            err,
            "no closed-form model for robot 'ur5' (closed forms exist for planar2, scara3, rpr3, pendulum1); use --model generic"
        );
    }

    #[test]
    fn altered_structure_is_an_error_naming_the_element() {
        let cases = [
            (
                altered("planar2", "<axis xyz=\"0 -1 0\"/>\n    <limit lower=\"-6.283185307179586\" upper=\"6.283185307179586\" effort=\"1000\" velocity=\"100\"/>\n  </joint>\n  <link name=\"link1\">",
                    "<axis xyz=\"0 0 1\"/>\n    <limit lower=\"-6.283185307179586\" upper=\"6.283185307179586\" effort=\"1000\" velocity=\"100\"/>\n  </joint>\n  <link name=\"link1\">"),
                "joint 'joint1': axis must be (0, -1, 0), got (0, 0, 1)",
            ),
            (
                altered("planar2", "<joint name=\"joint2\" type=\"revolute\">", "<joint name=\"joint2\" type=\"prismatic\">"),
                "joint 'joint2': expected a revolute joint, found prismatic",
            ),
            (
                altered("planar2", "<origin xyz=\"1.0 0 0\" rpy=\"0 0 0\"/>\n    <axis", "<origin xyz=\"1.0 0 0.1\" rpy=\"0 0 0\"/>\n    <axis"),
                "joint 'joint2': origin z must be 0, got 0.1",
            ),
            (
                altered("planar2", "<robot name=\"planar2\">", "<robot name=\"pendulum1\">"),
                "robot: expected 1 movable joints, found 2",
            ),
            (
                altered("scara3", "<origin xyz=\"0.4 0 0.25\" rpy=\"0 0 0\"/>", "<origin xyz=\"0.4 0.01 0.25\" rpy=\"0 0 0\"/>"),
                "joint 'joint3': origin y must be 0, got 0.01",
            ),
            (
                altered("scara3", "<origin xyz=\"0 0 -0.15\" rpy=\"0 0 0\"/>\n      <mass", "<origin xyz=\"0.02 0 -0.15\" rpy=\"0 0 0\"/>\n      <mass"),
                "link 'quill': centre of mass x must be 0, got 0.02",
            ),
            (
                altered("rpr3", "ixx=\"0.000053333333333333333333\" ixy=\"0\"", "ixx=\"0.000053333333333333333333\" ixy=\"0.00001\""),
                "link 'link3': inertia must be diagonal in the link frame, got ixy = 0.00001",
            ),
            (
                altered("rpr3", "rpy=\"-1.5707963267948966 0 1.5707963267948966\"", "rpy=\"0 0 0\""),
                "joint 'joint3': origin rotation must be Rz(90 deg) Rx(-90 deg)",
            ),
            (
                altered("pendulum1", "<axis xyz=\"0 -1 0\"/>", "<axis xyz=\"1 0 0\"/>"),
                "joint 'joint1': axis must be (0, -1, 0), got (1, 0, 0)",
            ),
        ];
        for (model, expected) in cases {
            let err = closed_form_error(&model);
            assert!(err.contains(expected), "message '{err}' lacks '{expected}'");
            assert!(
                err.contains(".urdf: "),
                "message '{err}' does not name the file"
            );
            assert!(err.ends_with("use --model generic)"), "{err}");
        }
        // Sideways gravity is not what the formulas assume either.
        let mut model = load("planar2");
        model.gravity = Vector3::new(1.0, 0.0, -9.81);
        assert!(closed_form_error(&model).contains("gravity: must be along z"));
    }

    #[test]
    fn scaled_parameters_equal_parameters_of_the_scaled_model_exactly() {
        use super::Lagrangian;
        // Same float operations in the same order as Model::scaled: bit-for-bit equal.
        for (s, l) in [(1.1, 1.0), (1.0, 1.3), (1.3, 0.8), (0.8, 1.1)] {
            let m = load("planar2");
            let p = super::Planar2Params::from_model(&m).unwrap();
            assert_eq!(
                p.scaled(s, l),
                super::Planar2Params::from_model(&m.scaled(s, l)).unwrap()
            );
            let m = load("scara3");
            let p = super::Scara3Params::from_model(&m).unwrap();
            assert_eq!(
                p.scaled(s, l),
                super::Scara3Params::from_model(&m.scaled(s, l)).unwrap()
            );
            let m = load("rpr3");
            let p = super::Rpr3Params::from_model(&m).unwrap();
            assert_eq!(
                p.scaled(s, l),
                super::Rpr3Params::from_model(&m.scaled(s, l)).unwrap()
            );
            let m = load("pendulum1");
            let p = super::Pendulum1Params::from_model(&m).unwrap();
            assert_eq!(
                p.scaled(s, l),
                super::Pendulum1Params::from_model(&m.scaled(s, l)).unwrap()
            );
        }
    }
}
