//! Closed-form Lagrangian models of armlab's own robots (planar2, scara3, rpr3, pendulum1).

use crate::dynamics::{Dynamics, DynamicsError};
use crate::robot::Model;

/// Placeholder until the closed forms land from the models branch.
pub fn closed_form(model: &Model) -> Result<Box<dyn Dynamics>, DynamicsError> {
    Err(DynamicsError::Unsupported(format!(
        "no closed-form model for robot '{}'",
        model.name
    )))
}
#[cfg(test)]
mod urdf_tests {
    use crate::dynamics::Data;
    use crate::kinematics::{forward_kinematics, frame_pose};
    use crate::robot::{load_urdf, JointKind, LoadOptions, Model};
    use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
    use std::path::Path;

    fn load(name: &str) -> Model {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("urdf")
            .join(format!("{name}.urdf"));
        load_urdf(&path, &LoadOptions::default()).unwrap()
    }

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
}
