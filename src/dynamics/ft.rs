//! What a six-axis force/torque sensor mounted at a joint reads: the wrench transmitted through
//! the joint of `body`, from the motion of the distal subtree (the body and every body beyond it)
//! and the contact forces on it, by RNEA.
//!
//! Sign convention: the wrench **the distal side exerts on the sensor**, in the body's frame
//! (the child link's frame, at the joint), moment about that frame's origin. Pressing a surface
//! at rest the sensor reads the contact force on the robot plus the distal bodies' weight
//! (f + Σ mᵢ g, with g = (0, 0, −9.81) m/s²: a tool hanging still reads its weight, downwards);
//! in free motion it reads −Σ mᵢ (aᵢ − g) with aᵢ the centres' accelerations, and the matching
//! moment. (The wrench the sensor exerts on the distal side is its negative.)
//!
//! ```
//! use armlab::dynamics::ft::{sensor_wrench, BodyForce};
//! use armlab::multibody::Data;
//!
//! // planar2 stretched out at rest: the sensor at joint 2 carries the outer 1 kg rod's weight.
//! let model = armlab::testing::model("planar2");
//! let mut data = Data::new(&model);
//! let w = sensor_wrench(&model, &mut data, &[0.0, 0.0], &[0.0; 2], &[0.0; 2], 1, &[]);
//! let world = data.body_pose[1].rotation * w.force;
//! assert!((world - nalgebra::Vector3::new(0.0, 0.0, -9.81)).norm() < 1e-9);
//! ```

use super::rnea::rnea_with;
use crate::multibody::{Data, Model};
use nalgebra::Vector3;

/// A force on one of the robot's bodies: where (world, m), how much (world, N, on the robot).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyForce {
    /// The body it acts on (index into `model.bodies`).
    pub body: usize,
    /// Point of application, world frame, m.
    pub point: Vector3<f64>,
    /// Force on the robot, world frame, N.
    pub force: Vector3<f64>,
}

/// A sensor's reading: force (N) and moment about the sensor frame's origin (N m), both in the
/// sensor frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench {
    /// Force, N, sensor frame.
    pub force: Vector3<f64>,
    /// Moment about the sensor frame's origin, N m, sensor frame.
    pub torque: Vector3<f64>,
}

/// True when `b` is `body` or lies beyond it.
fn is_distal(model: &Model, body: usize, b: usize) -> bool {
    model.chains[b].contains(&body)
}

/// The wrench the distal side of `body`'s joint exerts on a sensor there (module docs), at
/// (q, q̇, q̈) with the forces `on_robot` acting on the robot (those on bodies that are not distal
/// are ignored: the sensor does not carry them). Runs RNEA into `data`.
pub fn sensor_wrench(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    body: usize,
    on_robot: &[BodyForce],
) -> Wrench {
    rnea_with(model, data, q, qd, qdd, true);
    // RNEA's backward pass leaves in force[body] the spatial force (world axes, moment about the
    // world origin) the subtree needs, gravity included through the base's acceleration: what
    // the parent and the contacts together exert on it.
    let needed = data.force[body];
    let (mut moment, mut force) = (-needed.angular, -needed.linear);
    for f in on_robot.iter().filter(|f| is_distal(model, body, f.body)) {
        force += f.force;
        moment += f.point.cross(&f.force);
    }
    let pose = data.body_pose[body];
    let origin = pose.translation.vector;
    // About the sensor's origin, then into its frame.
    let moment_o = moment - origin.cross(&force);
    let to_sensor = pose.rotation.inverse();
    Wrench {
        force: to_sensor * force,
        torque: to_sensor * moment_o,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::forward_kinematics;
    use crate::testing::{model, random_q, Rng};

    /// The distal bodies' Σ mᵢ (aᵢ − g), the centres' accelerations by central second
    /// differences of their positions along q(s) = q + q̇ s + q̈ s²/2: independent of RNEA.
    fn distal_momentum_rate(
        m: &Model,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        body: usize,
    ) -> Vector3<f64> {
        let h = 1e-4;
        let centres = |s: f64| -> Vec<(f64, Vector3<f64>)> {
            let qs: Vec<f64> = (0..q.len())
                .map(|i| q[i] + qd[i] * s + 0.5 * qdd[i] * s * s)
                .collect();
            let mut data = Data::new(m);
            forward_kinematics(m, &mut data, &qs);
            (0..m.dof())
                .filter(|&b| is_distal(m, body, b))
                .map(|b| {
                    let pose = data.body_pose[b];
                    let c = pose.rotation * m.bodies[b].inertia.com + pose.translation.vector;
                    (m.bodies[b].inertia.mass, c)
                })
                .collect()
        };
        let (before, now, after) = (centres(-h), centres(0.0), centres(h));
        let mut f = Vector3::zeros();
        for ((b, n), a) in before.iter().zip(&now).zip(&after) {
            let acc = (a.1 - 2.0 * n.1 + b.1) / (h * h);
            f += n.0 * (acc - m.gravity);
        }
        f
    }

    #[test]
    fn in_free_motion_the_force_is_minus_the_distal_momentum_rate_under_gravity() {
        let mut rng = Rng::new(5);
        for name in ["scara3", "rpr3", "ur5", "panda"] {
            let m = model(name);
            let n = m.dof();
            for _ in 0..5 {
                let q = random_q(&m, &mut rng);
                let qd = rng.vec(n, -1.0, 1.0);
                let qdd = rng.vec(n, -1.0, 1.0);
                for body in 0..n {
                    let mut data = Data::new(&m);
                    let w = sensor_wrench(&m, &mut data, &q, &qd, &qdd, body, &[]);
                    let world = data.body_pose[body].rotation * w.force;
                    let expected = distal_momentum_rate(&m, &q, &qd, &qdd, body);
                    // Central second differences at h = 1e-4: truncation ~h² (1e-8) and rounding
                    // ~1e-16 / h² (1e-8) of the accelerations.
                    assert!(
                        (world + expected).norm() < 1e-6 * (1.0 + expected.norm()),
                        "{name} body {body}: {world:?} vs {:?}",
                        -expected
                    );
                }
            }
        }
    }

    #[test]
    fn at_rest_a_force_on_the_tool_adds_to_the_weight() {
        let m = model("scara3");
        let q = [0.3, 1.1, 0.2];
        let tool = m.dof() - 1;
        let mut data = Data::new(&m);
        forward_kinematics(&m, &mut data, &q);
        let point = data.body_pose[tool].translation.vector + Vector3::new(0.0, 0.0, -0.05);
        let push = BodyForce {
            body: tool,
            point,
            force: Vector3::new(1.0, -2.0, 5.0),
        };
        let zero = [0.0; 3];
        let w = sensor_wrench(&m, &mut data, &q, &zero, &zero, tool, &[push]);
        let weight = m.bodies[tool].inertia.mass * m.gravity;
        let rotation = data.body_pose[tool].rotation;
        assert!((rotation * w.force - (push.force + weight)).norm() < 1e-12);
        // The moment about the sensor origin: the push's lever plus the weight's at the centre.
        let origin = data.body_pose[tool].translation.vector;
        let com = rotation * m.bodies[tool].inertia.com + origin;
        let expected = (point - origin).cross(&push.force) + (com - origin).cross(&weight);
        assert!((rotation * w.torque - expected).norm() < 1e-12);
        // A force on a body before the sensor is not carried by it.
        let proximal = BodyForce { body: 0, ..push };
        let w0 = sensor_wrench(&m, &mut data, &q, &zero, &zero, tool, &[proximal]);
        assert!((rotation * w0.force - weight).norm() < 1e-12);
    }
}
