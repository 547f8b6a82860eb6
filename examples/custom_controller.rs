//! Your own controller: a law written outside armlab (examples/user_law/cartesian_spring.rs),
//! registered by name, run on a shipped contact scene, and checked against the scene's theory.
//!
//!     cargo run --example custom_controller
//!
//! The scene is scenes/scara3_compliance_equal.toml: the SCARA's tool sent to z_d = 0.2 m through
//! a spring-mounted plate (surface z_r = 0.25 m, stiffness K) under a Cartesian spring K_P. At
//! rest, z = (K_P z_d + K z_r) / (K_P + K) and the plate pushes back with f = K (z_r − z). The
//! law runs twice on rapier: with the scene's damping (it is then the built-in `compliance`
//! law, written anew), and with its own damping design (ζ = 1 from the task inertia Λ(q)).

#[path = "user_law/cartesian_spring.rs"]
mod cartesian_spring;

use armlab::run::RunBuilder;
use armlab::scene::{ObjectConfig, Registry, Scene};
use std::error::Error;
use std::path::Path;

fn main() -> Result<(), Box<dyn Error>> {
    let mut registry = Registry::with_builtins();
    cartesian_spring::register(&mut registry)?;

    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/scara3_compliance_equal.toml");
    let mut text: toml::Table = std::fs::read_to_string(&path)?.parse()?;
    let given = ["controller.kind=\"cartesian_spring\"".to_string()];
    let scene = Scene::from_value_with(text.clone().into(), &path, &given, &registry)?;
    // The damping design instead of the scene's kd.
    if let Some(toml::Value::Table(c)) = text.get_mut("controller") {
        c.remove("kd");
    }
    let designed = [
        "controller.kind=\"cartesian_spring\"".to_string(),
        "controller.cartesian_spring.zeta=1.0".to_string(),
    ];
    let design = Scene::from_value_with(text.into(), &path, &designed, &registry)?;

    // The theory of the scene, from its own numbers.
    let Some(ObjectConfig::Wall(plate)) = scene.objects.first() else {
        return Err("the scene's first object is its plate".into());
    };
    let stiffness = plate.stiffness.ok_or("the plate is spring-mounted")?;
    let kp = scene
        .controller
        .kp
        .as_ref()
        .and_then(|k| k.resolve(3))
        .ok_or("kp")?[2];
    let z_d = scene.reference.target.as_ref().ok_or("target")?[2];
    let z_r = plate.point[2];
    let z = (kp * z_d + stiffness * z_r) / (kp + stiffness);
    let f = stiffness * (z_r - z);
    println!("theory: z = {z:.6} m, f = {f:.6} N");

    for (what, scene) in [("scene's kd", &scene), ("zeta = 1", &design)] {
        let done = RunBuilder::new(scene).build()?.finish()?;
        let s = &done.summary.final_state;
        let (z_run, f_run) = (s.ee[2], s.force[2]);
        println!(
            "{what:>11}: z = {z_run:.6} m, f = {f_run:.6} N (rapier, {} s), damping {:?}",
            done.summary.duration,
            &done.last.extras[..3]
        );
        // rapier's plate is stiff to its declared K within 0.12 % (docs/contact.md) and the run
        // has settled within 3 s: 0.2 % on the force, 0.01 mm on the height.
        if (f_run - f).abs() > 2e-3 * f || (z_run - z).abs() > 1e-5 {
            return Err(format!("{what}: z = {z_run}, f = {f_run} against theory {z}, {f}").into());
        }
    }
    println!("both runs settle where the theory says");
    Ok(())
}
