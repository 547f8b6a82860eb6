//! What theory says a run should settle on: the report draws these as lines and checks the runs
//! against them. Independent of the controllers' code: only the scene's numbers and the models.

use crate::dynamics::Dynamics;
use crate::scene::{ObjectConfig, Scene};
use nalgebra::{DMatrix, DVector, Vector3};

/// The static equilibrium of a joint-space law whose internal model is wrong (at rest, q̇ = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StaticLaw {
    /// τ = K_p e (+ K_d ė): K_p e = g(q).
    PdWithoutGravity,
    /// τ = K_p e + g̃(q): K_p e = g(q) − g̃(q).
    PdWithModelGravity,
    /// τ = B̃(q) K_p e: B̃(q) K_p e = g(q) (seed 000's "PD").
    InertiaPd,
    /// τ = B̃(q) K_p e + g̃(q): B̃(q) K_p e = g(q) − g̃(q).
    ComputedTorque,
}

/// Solves the law's equilibrium e at q = q_d − e by fixed-point iteration (e is small, so the
/// map is a contraction); `plant` is the true model, `model` the controller's.
pub fn static_error(
    law: StaticLaw,
    plant: &mut dyn Dynamics,
    model: &mut dyn Dynamics,
    kp: &[f64],
    q_d: &[f64],
) -> Vec<f64> {
    let n = q_d.len();
    let mut e = vec![0.0; n];
    let (mut g, mut g_model) = (DVector::zeros(n), DVector::zeros(n));
    let mut b = DMatrix::zeros(n, n);
    for _ in 0..200 {
        let q: Vec<f64> = q_d.iter().zip(&e).map(|(d, e)| d - e).collect();
        plant.gravity(&q, &mut g);
        let rhs = match law {
            StaticLaw::PdWithoutGravity | StaticLaw::InertiaPd => g.clone(),
            StaticLaw::PdWithModelGravity | StaticLaw::ComputedTorque => {
                model.gravity(&q, &mut g_model);
                &g - &g_model
            }
        };
        let next: Vec<f64> = match law {
            StaticLaw::PdWithoutGravity | StaticLaw::PdWithModelGravity => {
                (0..n).map(|i| rhs[i] / kp[i]).collect()
            }
            StaticLaw::InertiaPd | StaticLaw::ComputedTorque => {
                model.mass_matrix(&q, &mut b);
                for j in 0..n {
                    for i in 0..n {
                        b[(i, j)] *= kp[j];
                    }
                }
                match b.clone().lu().solve(&rhs) {
                    Some(x) => x.iter().copied().collect(),
                    None => return vec![f64::NAN; n],
                }
            }
        };
        let change = next
            .iter()
            .zip(&e)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        e = next;
        if change < 1e-15 {
            break;
        }
    }
    e
}

/// Where an interaction run should come to rest against its surface.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactEquilibrium {
    /// Outward normal of the surface.
    pub normal: Vector3<f64>,
    /// The tool's coordinate along the normal at rest, m.
    pub height: f64,
    /// f_w = n · f at rest, N.
    pub force: f64,
    /// The formula, for the report.
    pub formula: String,
}

/// The contact surface of a scene: the first wall (point, normal, stiffness; None = rigid), or
/// the top face of a cube (rigid).
fn surface(scene: &Scene) -> Option<(Vector3<f64>, Vector3<f64>, Option<f64>)> {
    scene.objects.iter().find_map(|o| match o {
        ObjectConfig::Wall(w) => {
            let n = Vector3::from(w.normal).normalize();
            Some((Vector3::from(w.point), n, w.stiffness))
        }
        ObjectConfig::Cube(c) => {
            let top = Vector3::from(c.center) + Vector3::z() * (0.5 * c.size);
            Some((top, Vector3::z(), None))
        }
        ObjectConfig::Table(_) => None,
    })
}

/// A per-axis gain seen along the unit normal n (diagonal gains: Σ k_i n_i²).
fn along(gains: Option<&crate::scene::PerAxis>, n: &Vector3<f64>) -> Option<f64> {
    // A pose task's gains list x, y, z first, then the three rotations.
    let k = match gains? {
        crate::scene::PerAxis::List(v) if v.len() == 6 => v[..3].to_vec(),
        g => g.resolve(3)?,
    };
    Some((0..3).map(|i| k[i] * n[i] * n[i]).sum())
}

/// The interaction laws' equilibria (docs/interaction_control.md, "Equilibria"), for a hold or
/// point-to-point Cartesian reference ending at `reference.target`.
pub fn contact_equilibrium(scene: &Scene) -> Option<ContactEquilibrium> {
    let (p, n, stiffness) = surface(scene)?;
    let c = &scene.controller;
    let z_r = p.dot(&n);
    let target = Vector3::from_column_slice(scene.reference.target.as_deref()?.get(..3)?);
    let z_d = target.dot(&n);
    let (height, force, formula) = match c.kind.as_str() {
        "compliance" | "impedance" | "admittance" => {
            let kp = along(c.kp.as_ref(), &n)?;
            match stiffness {
                Some(k) => {
                    let z = (kp * z_d + k * z_r) / (kp + k);
                    (
                        z,
                        k * (z_r - z),
                        "z = (K_P z_d + K z_r)/(K_P + K), f = K (z_r − z)",
                    )
                }
                None => (z_r, kp * (z_r - z_d), "z = z_r, f = K_P (z_r − z_d)"),
            }
        }
        "force" | "parallel_force_position" => {
            let fd = c.fd?;
            let kf = along(c.kf.as_ref(), &n)?;
            let ki = along(c.ki_f.as_ref(), &n);
            let parallel = c.kind == "parallel_force_position";
            match (ki.filter(|k| *k > 0.0), stiffness) {
                (Some(_), Some(k)) => (z_r - fd / k, fd, "f = f_d, z = z_r − f_d/K (PI)"),
                (Some(_), None) => (z_r, fd, "f = f_d, z = z_r (PI, rigid)"),
                (None, Some(k)) => {
                    let delta_d = if parallel { z_r - z_d } else { 0.0 };
                    let delta = (delta_d + kf * fd) / (1.0 + kf * k);
                    let formula = if parallel {
                        "δ = (δ_d + K_F f_d)/(1 + K_F K), f = K δ (P)"
                    } else {
                        "δ = K_F f_d/(1 + K_F K), f = K δ (P)"
                    };
                    (z_r - delta, k * delta, formula)
                }
                (None, None) => return None,
            }
        }
        _ => return None,
    };
    Some(ContactEquilibrium {
        normal: n,
        height,
        force,
        formula: formula.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analytic::closed_form;

    use std::path::Path;

    fn scene(name: &str) -> Scene {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenes/{name}.toml"));
        Scene::load(&path, &[]).unwrap()
    }

    #[test]
    fn plate_equilibria_are_the_documented_ones() {
        let soft = contact_equilibrium(&scene("scara3_compliance_soft")).unwrap();
        assert!((soft.height - (100.0 * 0.2 + 0.25) / 101.0).abs() < 1e-15);
        assert!(
            (soft.force - (0.25 - soft.height)).abs() < 1e-15
                && (soft.force - 0.049505).abs() < 1e-6
        );
        let p = contact_equilibrium(&scene("scara3_force_p")).unwrap();
        assert!((p.force - 0.5 * 50.0 / 51.0).abs() < 1e-12);
        let press = contact_equilibrium(&scene("scara3_cube_press")).unwrap();
        assert!(press.force == 5.0 && (press.height - 0.6).abs() < 1e-12);
    }

    #[test]
    fn scara3_sags_by_g3_over_kp_without_gravity() {
        let model = crate::testing::model("scara3");
        let (mut plant, mut m) = (closed_form(&model).unwrap(), closed_form(&model).unwrap());
        let kp = [50.0; 3];
        let q_d = [std::f64::consts::PI, std::f64::consts::FRAC_PI_2, 0.1];
        let e = static_error(StaticLaw::PdWithoutGravity, &mut *plant, &mut *m, &kp, &q_d);
        assert!((e[2] + 0.981 / 50.0).abs() < 1e-12, "{e:?}");
        let mut heavy = m.scaled(1.5, 1.0).unwrap();
        let e = static_error(
            StaticLaw::PdWithModelGravity,
            &mut *plant,
            &mut *heavy,
            &kp,
            &q_d,
        );
        assert!((e[2] - 0.5 * 0.981 / 50.0).abs() < 1e-12, "{e:?}");
    }
}
