//! Measures rapier's contact on scara3 for one set of solver settings: the penetration per newton
//! on the rigid wall and on the cube, the effective stiffness of spring plates, and the time per
//! step. docs/contact.md's settings table comes from this program.
//!
//! cargo run --release --example contact_probe -- [contact_hz contact_zeta static_hz static_zeta
//! substeps]   (missing values: armlab's defaults)

use armlab::engine::probe::{compliance, press_cube, press_plate, press_rigid_wall};
use armlab::engine::{Softness, SolverSettings};
use armlab::robot::{load_urdf, LoadOptions};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse())
        .collect::<Result<_, _>>()?;
    let d = SolverSettings::default();
    let arg = |i: usize, default: f64| args.get(i).copied().unwrap_or(default);
    let settings = SolverSettings {
        contact_softness: Softness {
            natural_frequency: arg(0, d.contact_softness.natural_frequency),
            damping_ratio: arg(1, d.contact_softness.damping_ratio),
        },
        static_contact_softness: Softness {
            natural_frequency: arg(2, d.static_contact_softness.natural_frequency),
            damping_ratio: arg(3, d.static_contact_softness.damping_ratio),
        },
        substeps: arg(4, d.substeps as f64) as usize,
        ..d
    };
    println!("{settings:?}");
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("urdf/scara3.urdf");
    let model = load_urdf(&path, &LoadOptions::default())?;
    let (lo, hi) = (
        press_rigid_wall(&model, settings, 2.0)?,
        press_rigid_wall(&model, settings, 20.0)?,
    );
    println!(
        "rigid wall: {:.3e} m/N (depth {:.3e} m at {:.2} N), ripple {:.1e}, {:.2} µs/step",
        compliance(&lo, &hi),
        hi.depth,
        hi.force,
        hi.ripple,
        hi.step_seconds * 1e6
    );
    let (lo, hi) = (
        press_cube(&model, settings, 2.0)?,
        press_cube(&model, settings, 20.0)?,
    );
    println!(
        "cube: {:.3e} m/N (depth {:.3e} m at {:.2} N), ripple {:.1e}, steps without contact {}, {:.2} µs/step",
        compliance(&lo, &hi),
        hi.depth,
        hi.force,
        hi.ripple,
        lo.lost_steps + hi.lost_steps,
        hi.step_seconds * 1e6
    );
    for k in [1.0, 10.0, 100.0, 1e3, 1e4, 1e5] {
        let p = press_plate(&model, settings, k)?;
        let keff = p.force / p.depth;
        println!(
            "plate K = {k:.0e}: K_eff {keff:.5e} ({:+.3} %), ripple {:.1e}, {:.2} µs/step",
            (keff / k - 1.0) * 100.0,
            p.ripple,
            p.step_seconds * 1e6
        );
    }
    Ok(())
}
