//! The energy audit (`[record] energy`, `run::energy`): on the analytic plant W_e and D are
//! states of the plant's ODE and W_c is exact under the zero-order hold, so the balance residual
//! R = ΔT + ΔV − W_c − W_e + D of every shipped scene the analytic plant runs (no table, cube or
//! rigid wall) stays within 1e-6 of the run's largest |T + V| plus 1e-9 J; the extra states
//! change no bit of q and q̇; a plant that injects energy the audit does not see shows it in R
//! with its sign and size; rapier's residual splits into free-motion and contact shares.

mod common;

use armlab::assemble::{analytic_plant, analytic_walls, prepare};
use armlab::multibody::Model;
use armlab::plant::{AnalyticPlant, ContactPoint, EnergyFlows, Plant, PlantError, Sensors};
use armlab::run::{RunBuilder, ENERGY_NAMES};
use armlab::scene::{PlantKind, Scene};
use common::{crate_path, load_scene, load_scene_at, run_completed};
use nalgebra::{Isometry3, Vector3};
use std::sync::Arc;

const AUDIT: &str = "record.energy=true";

/// The summary's `energy` object of a finished run.
fn energy(summary: &armlab::record::Summary) -> (f64, f64, f64) {
    let e = &summary.energy.as_ref().unwrap();
    let get = |k: &str| e[k].as_f64().unwrap_or(f64::NAN);
    (get("residual_max"), get("residual_final"), get("total_max"))
}

/// The analytic bound of the residual: 1e-6 × max |T + V| + 1e-9 J.
fn bound(total_max: f64) -> f64 {
    1e-6 * total_max + 1e-9
}

#[test]
fn every_scene_the_analytic_plant_runs_balances_its_energy() {
    // Full durations: the longest (10 s) takes well under a second on the analytic plant.
    let mut checked = Vec::new();
    let mut entries: Vec<_> = std::fs::read_dir(crate_path("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    entries.sort();
    for path in entries {
        let scene = load_scene_at(&path, &[AUDIT.to_string()]);
        if analytic_walls(&scene).is_err() {
            // A table, a cube or a rigid wall: left out, the audit's scenes are the spring
            // plates' and the free ones (a cube's energy is not the robot's).
            continue;
        }
        let out = run_completed(&scene, PlantKind::Analytic);
        let (max, last, total) = energy(&out.summary);
        assert!(
            max <= bound(total),
            "{}: residual max {max:e} J above {:e} J (max |T+V| = {total} J)",
            scene.name,
            bound(total)
        );
        assert!(last.abs() <= max);
        // Every column is there and finite in every row.
        for s in &out.trace.samples {
            for name in ENERGY_NAMES {
                let v = s.extras.iter().find(|(n, _)| n == name).unwrap().1;
                assert!(v.is_finite(), "{}: {name} = {v} at t = {}", scene.name, s.t);
            }
        }
        checked.push(scene.name.clone());
    }
    // The shipped scenes without rigid objects: a scene lost from the list fails here.
    assert!(checked.len() >= 30, "only {checked:?}");
    assert!(checked.iter().any(|n| n == "scara3_compliance_equal"));
}

#[test]
fn the_audit_changes_no_bit_of_the_state() {
    // A spring plate (contact work), a Coulomb + viscous robot (friction loss) and a plain run.
    let dir = friction_robot_dir("bits");
    let cases = [
        load_scene("scara3_compliance_equal", &[]),
        load_scene("pendulum1_slotine_li", &["plant.duration=2.0".into()]),
        load_scene_at(&dir.join("scene.toml"), &[]),
    ];
    for scene in cases {
        let plain = run_completed(&scene, PlantKind::Analytic);
        let mut audited_scene = scene.clone();
        audited_scene.record.energy = true;
        let audited = run_completed(&audited_scene, PlantKind::Analytic);
        assert_eq!(plain.trace.samples.len(), audited.trace.samples.len());
        for (a, b) in plain.trace.samples.iter().zip(&audited.trace.samples) {
            for (x, y) in a.q.iter().chain(&a.qd).zip(b.q.iter().chain(&b.qd)) {
                assert_eq!(x.to_bits(), y.to_bits(), "{} at t = {}", scene.name, a.t);
            }
        }
        assert!(plain.summary.energy.is_none());
    }
}

/// A folder with planar2 given viscous and Coulomb friction on both joints and a scene that
/// drops it from the horizontal under a small PD pull.
fn friction_robot_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("armlab_energy_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = std::fs::read_to_string(crate_path("urdf/planar2.urdf")).unwrap();
    let urdf = urdf.replace(
        "<axis xyz=\"0 -1 0\"/>",
        "<axis xyz=\"0 -1 0\"/>\n    <dynamics damping=\"0.4\" friction=\"0.3\"/>",
    );
    assert_eq!(urdf.matches("friction=\"0.3\"").count(), 2);
    std::fs::write(dir.join("planar2_friction.urdf"), urdf).unwrap();
    std::fs::write(
        dir.join("scene.toml"),
        "[robot]\nurdf = \"planar2_friction.urdf\"\nq0 = [0.0, 0.0]\n[plant]\nkind = \"analytic\"\ndt = 0.001\nduration = 2.0\n[controller]\nkind = \"pd\"\nkp = 5.0\nkd = 0.5\n[reference]\nkind = \"hold\"\ntarget = [-0.5, 0.5]\n",
    )
    .unwrap();
    dir
}

#[test]
fn friction_loss_and_contact_work_close_the_balance() {
    // D carries the robot's viscous and Coulomb loss; without it the residual would be −D.
    let dir = friction_robot_dir("loss");
    let scene = load_scene_at(&dir.join("scene.toml"), &[AUDIT.into()]);
    let out = run_completed(&scene, PlantKind::Analytic);
    let (max, _, total) = energy(&out.summary);
    let d = out.last.extras.iter().find(|(n, _)| n == "energy_friction");
    let d = d.unwrap().1;
    eprintln!("planar2 with friction: D = {d} J, max |R| = {max:e} J, max |T+V| = {total} J");
    assert!(d > 0.1, "friction loss {d} J");
    assert!(max <= bound(total), "residual {max:e} J, D = {d} J");
    // The plate does work on the ee (negative: it takes energy out as the ee presses in).
    let scene = load_scene("scara3_compliance_equal", &[AUDIT.into()]);
    let out = run_completed(&scene, PlantKind::Analytic);
    let w_e = out.last.extras.iter().find(|(n, _)| n == "energy_contact");
    assert!(w_e.unwrap().1 < 0.0, "{:?}", w_e);
    let spring = out.last.extras.iter().find(|(n, _)| n == "energy_spring");
    assert!(spring.unwrap().1 > 0.0);
}

/// An analytic plant that adds a torque the run does not know of, c q̇ (negative damping, c > 0,
/// so it feeds energy in) with q̇ sampled at the step's start and held, and sums its work
/// τ_xᵀ Δq on its own.
struct Injecting {
    inner: AnalyticPlant,
    c: f64,
    total: Vec<f64>,
    q_before: Vec<f64>,
    injected: f64,
}

impl Plant for Injecting {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn kind(&self) -> &'static str {
        "analytic"
    }
    fn sensors(&self) -> Sensors<'_> {
        self.inner.sensors()
    }
    fn step(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        let s = self.inner.sensors();
        self.q_before.copy_from_slice(s.q);
        for ((t, applied), qd) in self.total.iter_mut().zip(tau).zip(s.qd) {
            *t = applied + self.c * qd;
        }
        let extra: Vec<f64> = s.qd.iter().map(|v| self.c * v).collect();
        self.inner.step(&self.total)?;
        let q = self.inner.sensors().q;
        self.injected += extra
            .iter()
            .zip(q.iter().zip(&self.q_before))
            .map(|(x, (a, b))| x * (a - b))
            .sum::<f64>();
        Ok(())
    }
    fn frame_poses_into(&mut self, out: &mut Vec<Isometry3<f64>>) {
        self.inner.frame_poses_into(out)
    }
    fn object_poses_into(&self, out: &mut Vec<Isometry3<f64>>) {
        self.inner.object_poses_into(out)
    }
    fn contacts_into(&self, out: &mut Vec<ContactPoint>) {
        self.inner.contacts_into(out)
    }
    fn object_forces_into(&self, out: &mut [Vector3<f64>]) {
        self.inner.object_forces_into(out)
    }
    fn plate_displacement(&self, i: usize) -> Option<f64> {
        self.inner.plate_displacement(i)
    }
    fn acceleration_into(&mut self, out: &mut [f64]) {
        self.inner.acceleration_into(out)
    }
    fn track_energy(&mut self, model: &Arc<Model>, base: &Isometry3<f64>) -> bool {
        self.inner.track_energy(model, base)
    }
    fn energy_flows(&self) -> Option<EnergyFlows> {
        self.inner.energy_flows()
    }
}

/// The audit of `scene` on an [`Injecting`] plant of gain `c`: (residual at the end, the
/// injected energy the double summed).
fn injected_run(scene: &Scene, c: f64) -> (f64, f64) {
    let prepared = prepare(scene).unwrap();
    let inner = analytic_plant(scene, &prepared).unwrap();
    let replay_plant = analytic_plant(scene, &prepared).unwrap();
    let n = inner.dof();
    let double = Injecting {
        inner,
        c,
        total: vec![0.0; n],
        q_before: vec![0.0; n],
        injected: 0.0,
    };
    let out = RunBuilder::new(scene)
        .plant_instance(Box::new(double))
        .trace(true)
        .build()
        .unwrap()
        .finish()
        .unwrap();
    assert_eq!(out.summary.status, "completed");
    let (_, last, _) = energy(&out.summary);
    // The double is moved into the run: a fresh one replays the recorded torques (the same
    // steps, bit for bit) to give the injected sum.
    let mut replay = Injecting {
        inner: replay_plant,
        c,
        total: vec![0.0; n],
        q_before: vec![0.0; n],
        injected: 0.0,
    };
    let samples = &out.trace.samples;
    for s in &samples[..samples.len() - 1] {
        replay.step(&s.tau).unwrap();
    }
    let replayed_end = replay.inner.sensors().q.to_vec();
    assert_eq!(
        replayed_end,
        samples.last().unwrap().q,
        "the replay is the run"
    );
    (last, replay.injected)
}

#[test]
fn energy_a_plant_injects_shows_in_the_residual_with_its_sign_and_size() {
    let scene = load_scene("planar2_hold", &[AUDIT.into(), "plant.duration=1.0".into()]);
    for c in [0.5, -0.5] {
        let (residual, injected) = injected_run(&scene, c);
        // c > 0 feeds energy in (R > 0), c < 0 takes it out: the sign follows, and the size is
        // the double's own sum to the analytic residual's precision.
        eprintln!("c = {c} N m s: injected {injected:e} J, R = {residual:e} J");
        assert!(injected.abs() > 1e-3, "c = {c}: injected {injected} J");
        assert_eq!(residual.signum(), c.signum(), "c = {c}: R = {residual} J");
        assert!(
            (residual - injected).abs() <= 1e-6 * injected.abs() + 1e-9,
            "c = {c}: R = {residual} J, injected {injected} J"
        );
    }
}

#[test]
fn rapiers_residual_splits_into_free_and_contact_shares() {
    let scene = load_scene(
        "scara3_wall_contact",
        &[AUDIT.into(), "plant.duration=1.0".into()],
    );
    let out = run_completed(&scene, PlantKind::Rapier);
    let e = &out.summary.energy.as_ref().unwrap();
    let (free, contact) = (
        e["residual_free"].as_f64().unwrap(),
        e["residual_contact"].as_f64().unwrap(),
    );
    let last = e["residual_final"].as_f64().unwrap();
    assert!(
        (free + contact - last).abs() <= 1e-9 * (1.0 + last.abs()),
        "{free} + {contact} != {last}"
    );
    assert!(contact != 0.0, "the run touches the wall");
    // A free-motion run has no contact share.
    let scene = load_scene(
        "planar2_free_fall",
        &[AUDIT.into(), "plant.duration=0.5".into()],
    );
    let out = run_completed(&scene, PlantKind::Rapier);
    assert_eq!(
        out.summary.energy.as_ref().unwrap()["residual_contact"],
        0.0
    );
}

/// The venv's Python when it imports mujoco (scripts/setup_venv.sh), else None.
fn mujoco_python() -> Option<std::path::PathBuf> {
    let venv = std::env::var_os("ARMLAB_VENV")
        .map(std::path::PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME").map(|h| std::path::Path::new(&h).join(".cache/armlab-venv"))
        })?;
    let python = venv.join("bin/python");
    let ok = std::process::Command::new(&python)
        .args(["-c", "import mujoco"])
        .output()
        .is_ok_and(|o| o.status.success());
    ok.then_some(python)
}

#[test]
fn rapiers_free_motion_energy_error_is_no_larger_than_mujocos() {
    let Some(python) = mujoco_python() else {
        eprintln!("skipped: mujoco is not importable from the venv (scripts/setup_venv.sh)");
        return;
    };
    let out = std::process::Command::new(python)
        .arg(crate_path("scripts/energy_vs_mujoco.py"))
        .args(["--bin", env!("CARGO_BIN_EXE_armlab"), "--json"])
        .output()
        .unwrap();
    let rows = common::json_of(&out);
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 5);
    for r in rows {
        let get = |k: &str| r[k].as_f64().unwrap();
        let (ours, theirs) = (get("armlab_residual_max"), get("mujoco_residual_max"));
        assert_eq!(r["limit_reached"], false, "{r}");
        // Both semi-implicit at 1 ms: each loses or gains energy, rapier no more than MuJoCo.
        assert!(ours > 0.0 && theirs > 0.0, "{r}");
        assert!(
            ours <= theirs,
            "{}: rapier {ours:e} J, MuJoCo {theirs:e} J",
            r["robot"]
        );
    }
}

#[test]
fn the_command_line_switches_the_audit_on_and_prints_it() {
    let scene = crate_path("scenes/planar2_hold.toml");
    let scene = scene.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec!["run", scene, "--plant", "analytic", "--json"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--set", "plant.duration=0.2"]);
        let out = common::armlab(&args);
        assert!(out.status.success(), "{}", common::stderr(&out));
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let on = run(&["--energy"]);
    let e = &on["energy"];
    for key in [
        "residual_max",
        "residual_final",
        "total_max",
        "residual_free",
        "residual_contact",
    ] {
        assert!(e[key].is_f64(), "{key}: {e}");
    }
    assert!(on["final"]["extras"]["energy_residual"].is_f64());
    let off = run(&[]);
    assert!(off.get("energy").is_none());
    // A later --set wins over --energy.
    let off = run(&["--energy", "--set", "record.energy=false"]);
    assert!(off.get("energy").is_none());
    // compare: both runs audited.
    let out = common::armlab(&[
        "compare",
        scene,
        "--energy",
        "--json",
        "--set",
        "plant.duration=0.2",
    ]);
    let c = common::json_of(&out);
    for plant in ["rapier", "analytic"] {
        assert!(c[plant]["energy"]["residual_max"].is_f64(), "{plant}");
    }
}
