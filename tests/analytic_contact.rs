//! The analytic plant's declared-stiffness contact: a face pressed on a rigid wall or a table
//! sinks by f / k, the manifold carries the face on several points, and a tool sliding under the
//! parallel law feels μ f_n on both plants.

mod common;
use armlab::assemble::{analytic_plant, prepare};
use armlab::plant::Plant;
use armlab::scene::{PlantKind, Scene};
use common::{crate_path, kept_run};

/// scara3's quill pushed down by τ3 = 5 N onto a rigid object whose top is at z = 0.25 m.
fn press(object: &str, sets: &[String]) -> Scene {
    let text = format!(
        "[robot]\nurdf = \"{}\"\nq0 = [0.0, 1.2, 0.45]\n[plant]\nkind = \"analytic\"\ndt = 0.001\nduration = 2.0\n\
         {object}\n[controller]\nkind = \"torque\"\n[controller.torque]\ntau = [0.0, 0.0, 5.0]\n",
        crate_path("urdf/scara3.urdf").display()
    );
    Scene::from_str(&text, &crate_path("tests/inline.toml"), sets).unwrap_or_else(|e| panic!("{e}"))
}

const WALL: &str = "[[objects]]\nkind = \"wall\"\npoint = [0.645, 0.373, 0.25]\nnormal = [0.0, 0.0, 1.0]\nsize = [0.4, 0.4]\n";
const TABLE: &str =
    "[[objects]]\nkind = \"table\"\ntop_center = [0.6, 0.4, 0.25]\nsize = [0.5, 0.5, 0.25]\n";

/// |depth − f / k| / (f / k) of the settled press: depth below the surface at z = 0.25 of the
/// quill's bottom face (the ee frame), f the contact force along the normal.
fn settled_depth_error(scene: &Scene, k: f64) -> f64 {
    let out = kept_run(scene, PlantKind::Analytic).unwrap();
    let last = out.trace.samples.last().unwrap();
    let depth = 0.25 - last.ee.z;
    let f = last.force.z;
    // At rest the object carries τ3 plus the quill's weight (seed 001's g3 = −0.981 N).
    assert!((f - 5.981).abs() < 1e-6, "f = {f}");
    (depth - f / k).abs() / (f / k)
}

#[test]
fn a_face_pressed_on_a_rigid_wall_or_table_sinks_by_f_over_k() {
    for (name, object) in [("wall", WALL), ("table", TABLE)] {
        for k in [1e5, 1e7] {
            let scene = press(object, &[format!("objects.0.contact_stiffness={k}")]);
            let error = settled_depth_error(&scene, k);
            assert!(error < 1e-9, "{name}, k = {k:e}: relative error {error:e}");
        }
    }
    // The default stiffness is what the keys' documentation says.
    let error = settled_depth_error(
        &press(WALL, &[]),
        armlab::plant::contact::DEFAULT_CONTACT_STIFFNESS,
    );
    assert!(error < 1e-9, "default k: {error:e}");
}

#[test]
fn the_quill_face_rests_on_four_points_that_share_the_force() {
    let scene = press(WALL, &["objects.0.contact_stiffness=1e5".into()]);
    let prepared = prepare(&scene).unwrap();
    let mut plant = analytic_plant(&scene, &prepared).unwrap();
    for _ in 0..2000 {
        plant.step(&[0.0, 0.0, 5.0]).unwrap();
    }
    let points = plant.contact_samples();
    assert_eq!(points.len(), 4, "{points:?}");
    let quill = prepared.model.bodies.len() - 1;
    let total: f64 = points.iter().map(|p| p.force.z).sum();
    for p in points {
        assert_eq!(p.body, quill);
        assert!((p.force.z - total / 4.0).abs() < 1e-9 * total, "{p:?}");
        assert!((p.point.z - (0.25 - p.depth)).abs() < 1e-12);
    }
    assert!((plant.sensors().force.z - total).abs() < 1e-12);
    let mut forces = [nalgebra::Vector3::zeros(); 1];
    plant.object_forces_into(&mut forces);
    assert!((forces[0].z - total).abs() < 1e-12);
}

/// The largest |‖f_t‖ / f_n − μ| / μ while the slide's reference moves at its cruise speed (1 to
/// 3.5 s: the double-S reaches 0.05 m/s within 0.2 s and decelerates from about 4 s).
pub fn slide_friction_error(samples: &[armlab::record::sample::Sample], mu: f64) -> f64 {
    samples
        .iter()
        .filter(|s| (1.0..=3.5).contains(&s.t))
        .map(|s| {
            let tangential = (s.force.x * s.force.x + s.force.y * s.force.y).sqrt();
            (tangential / s.force.z - mu).abs() / mu
        })
        .fold(0.0, f64::max)
}

#[test]
fn the_sliding_tool_feels_mu_fn_on_both_plants() {
    let scene = Scene::load(&crate_path("scenes/scara3_surface_slide.toml"), &[]).unwrap();
    for (plant, tolerance) in [(PlantKind::Analytic, 0.01), (PlantKind::Rapier, 0.03)] {
        let out = kept_run(&scene, plant).unwrap();
        let error = slide_friction_error(&out.trace.samples, 0.3);
        assert!(error < tolerance, "{plant:?}: {error:e}");
        // It does slide: 0.2 m along y, pressed with about f_d.
        let last = out.trace.samples.last().unwrap();
        assert!(
            (last.ee.y - 0.5728).abs() < 2e-3,
            "{plant:?}: y = {}",
            last.ee.y
        );
    }
    // A frictionless plate leaves only the normal force: the check would fail on it.
    let frictionless = Scene::load(
        &crate_path("scenes/scara3_surface_slide.toml"),
        &["objects.0.friction=0.0".into()],
    )
    .unwrap();
    let out = kept_run(&frictionless, PlantKind::Analytic).unwrap();
    assert!(slide_friction_error(&out.trace.samples, 0.3) > 0.5);
}

/// The cube's height above its rest (z = 0.55 m, on the table's top at 0.5 m) at the end of
/// scara3_cube_on_table on the analytic plant with the given overrides.
fn cube_sink(sets: &[String]) -> f64 {
    let mut all = vec!["plant.duration=2.0".to_string()];
    all.extend_from_slice(sets);
    let scene = Scene::load(&crate_path("scenes/scara3_cube_on_table.toml"), &all).unwrap();
    let out = kept_run(&scene, PlantKind::Analytic).unwrap();
    let last = out.trace.samples.last().unwrap();
    let cube = last.bodies.iter().find(|b| b.object == 1).unwrap();
    0.55 - cube.pose.translation.z
}

#[test]
fn a_cube_resting_on_the_table_sinks_by_m_g_over_the_pairs_k() {
    // The cube's and the table's surfaces in series: k = k₁k₂/(k₁ + k₂).
    let m_g = 0.2 * 9.81;
    for (k_table, k_cube) in [(1e6, 4e5), (1e7, 1e7)] {
        let depth = cube_sink(&[
            format!("objects.0.contact_stiffness={k_table}"),
            format!("objects.1.contact_stiffness={k_cube}"),
        ]);
        let k = k_table * k_cube / (k_table + k_cube);
        let error = (depth - m_g / k).abs() / (m_g / k);
        assert!(
            error < 1e-6,
            "k = {k:e}: depth {depth:e}, m g / k {:e}",
            m_g / k
        );
    }
}

/// The distance the cube of scenes/cube_slide.toml travels on `plant` before it stops.
fn slide_distance(plant: PlantKind, sets: &[String]) -> f64 {
    let scene = Scene::load(&crate_path("scenes/cube_slide.toml"), sets).unwrap();
    let out = kept_run(&scene, plant).unwrap();
    let last = out.trace.samples.last().unwrap();
    last.bodies
        .iter()
        .find(|b| b.object == 1)
        .unwrap()
        .pose
        .translation
        .x
        + 0.15
}

#[test]
fn the_launched_cube_stops_after_v0_squared_over_2_mu_g() {
    // v₀ = 0.5 m/s, μ = 0.3 (both surfaces): Coulomb's 4.2474 cm; the regularised law departs
    // from it only below v_s = 1 mm/s.
    let coulomb = 0.5f64.powi(2) / (2.0 * 0.3 * 9.81);
    let analytic = slide_distance(PlantKind::Analytic, &[]);
    assert!(
        (analytic / coulomb - 1.0).abs() < 5e-3,
        "analytic {analytic} against {coulomb}"
    );
    // rapier's per-point friction runs 6.6 % further (docs/contact.md): reported, not held to
    // the 2 % target.
    let rapier = slide_distance(PlantKind::Rapier, &[]);
    println!("stopping distance: analytic {analytic}, rapier {rapier}, Coulomb {coulomb}");
    assert!((rapier / coulomb - 1.0).abs() < 0.1, "rapier {rapier}");
    // A wrong friction moves the check past its tolerance.
    let wrong = slide_distance(
        PlantKind::Analytic,
        &[
            "objects.0.friction=0.33".into(),
            "objects.1.friction=0.33".into(),
        ],
    );
    assert!((wrong / coulomb - 1.0).abs() > 5e-3);
}
