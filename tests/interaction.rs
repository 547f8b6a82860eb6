//! Issue 5: operational-space and interaction control against theory, on both plants.
//!
//! The oracle is the linear theory of docs/interaction_control.md: with an exact internal model
//! every law below reaches a static equilibrium that depends only on the gains and on the plate
//! (rest surface z_r = 0.25 m, stiffness K), not on the robot. The scenes are the shipped ones
//! (scenes/scara3_*.toml), varied with `--set` overrides.
//!
//! rapier's contact with armlab's default solver settings (docs/contact.md) adds about 1.2e-7 m/N
//! in series with a plate's spring (a 1e4 N/m plate acts like 0.9988e4 N/m), so the rapier plant
//! is held to the issue-11 budget of 0.5 % and the second K_P tested is 1000, the top of the range
//! tests/contact_fidelity.rs covers with its own gains.

mod common;
use armlab::record::{Sample, Trace};
use armlab::run::RunBuilder;
use armlab::scene::{PlantKind, Scene};
use common::{armlab, assert_bad_input, crate_path, last, load_scene, run_completed};

const Z_REST: f64 = 0.25;
const Z_GOAL: f64 = 0.2;

/// Max deviation of ee z and f_z over the last `window` s from their final values: the run must
/// have settled for its final values to be an equilibrium.
fn unsettled(trace: &Trace, window: f64) -> (f64, f64) {
    let end = last(trace);
    trace
        .samples
        .iter()
        .filter(|s| s.t >= end.t - window)
        .fold((0.0f64, 0.0f64), |(dz, df), s| {
            (
                dz.max((s.ee.z - end.ee.z).abs()),
                df.max((s.force.z - end.force.z).abs()),
            )
        })
}

fn rel(got: f64, want: f64) -> f64 {
    ((got - want) / want).abs()
}

/// (K_P z_d + K z_r) / (K_P + K).
fn compliance_height(kp: f64, k: f64) -> f64 {
    (kp * Z_GOAL + k * Z_REST) / (kp + k)
}

fn plant_name(p: PlantKind) -> &'static str {
    match p {
        PlantKind::Rapier => "rapier",
        PlantKind::Analytic => "analytic",
    }
}

#[test]
fn compliance_impedance_admittance_settle_on_the_theoretical_equilibrium() {
    let mut worst = (0.0f64, String::new());
    for law in ["compliance", "impedance", "admittance"] {
        for (k, compliance_scene) in [(1.0, "soft"), (100.0, "equal"), (1e4, "stiff")] {
            for kp in [100.0, 1000.0] {
                let (name, mut set) = if law == "compliance" {
                    (format!("scara3_compliance_{compliance_scene}"), vec![])
                } else {
                    (
                        format!("scara3_{law}"),
                        vec![format!("objects.0.stiffness={k}")],
                    )
                };
                set.push(format!("controller.kp=[100,100,{kp}]"));
                let sc = load_scene(&name, &set);
                for plant in [PlantKind::Analytic, PlantKind::Rapier] {
                    let out = run_completed(&sc, plant);
                    let s = last(&out.trace);
                    let z = compliance_height(kp, k);
                    let f = k * (Z_REST - z);
                    let tag = format!("{law} K = {k} K_P = {kp} on {}", plant_name(plant));
                    let (ez, ef) = (rel(s.ee.z, z), rel(s.force.z, f));
                    println!("{tag}: z = {:.6} (theory {z:.6}, {:.2e}), f = {:.5} (theory {f:.5}, {:.2e})", s.ee.z, ez, s.force.z, ef);
                    // Issue 11's budget: 0.5 % on both (measured ≤ 0.07 %, the analytic plant's
                    // slowest mode not yet settled).
                    assert!(ez < 0.005 && ef < 0.005, "{tag}");
                    if plant == PlantKind::Analytic {
                        // Exact model and an ideal spring: only the unsettled remainder, e^(-σ t)
                        // of the slowest mode (K = 1, K_P = 50: σ ≈ 3 /s after ~1 s of approach),
                        // is left; 1e-3 of the force bounds it.
                        assert!(ef < 1e-3, "{tag}: analytic force {ef:.2e}");
                    }
                    let (dz, df) = unsettled(&out.trace, 0.2);
                    // Settled: the last 0.2 s move the force by < 1 % of its value (or 1 mN).
                    assert!(
                        df < (0.01 * f).max(1e-3) && dz < 1e-4,
                        "{tag}: still moving ({dz:e} m, {df:e} N)"
                    );
                    if ef > worst.0 {
                        worst = (ef, tag);
                    }
                }
            }
        }
    }
    println!("worst force error: {:.3} % ({})", worst.0 * 100.0, worst.1);
}

#[test]
fn against_the_rigid_wall_the_force_is_kp_times_the_target_depth() {
    for law in ["compliance", "impedance", "admittance"] {
        for kp in [100.0, 1000.0] {
            let set = vec![format!("controller.kp=[100,100,{kp}]")];
            let sc = if law == "compliance" {
                load_scene("scara3_compliance_rigid", &set)
            } else {
                // The plate scene with its spring removed: a rigid wall at the same place.
                let path = crate_path(&format!("scenes/scara3_{law}.toml"));
                let text = std::fs::read_to_string(&path).unwrap();
                let rigid: String = text
                    .lines()
                    .filter(|l| !l.starts_with("stiffness") && !l.starts_with("damping"))
                    .map(|l| format!("{l}\n"))
                    .collect();
                Scene::from_str(&rigid, &path, &set).unwrap()
            };
            check_rigid(&sc, law, kp);
        }
    }
}

fn check_rigid(sc: &Scene, law: &str, kp: f64) {
    let out = run_completed(sc, PlantKind::Rapier);
    let s = last(&out.trace);
    let want = kp * (Z_REST - Z_GOAL);
    println!(
        "{law} rigid K_P = {kp}: f = {:.5} N (theory {want}), z = {:.6}",
        s.force.z, s.ee.z
    );
    // Issue 11's 0.5 % (measured 6e-6 relative at K_P = 100).
    assert!(
        rel(s.force.z, want) < 0.005,
        "{law} K_P = {kp}: {} N",
        s.force.z
    );
    // The tool rests on the wall: issue 11's 2e-6 m/N at up to K_P (z_r − z_d) = 50 N is 0.1 mm;
    // the measured compliance, 6.3e-8 m/N, leaves 3 µm.
    assert!(
        (s.ee.z - Z_REST).abs() < 2e-6 * want,
        "{law}: z = {}",
        s.ee.z
    );
}

/// First time with contact, and whether contact held from `grace` s after it on.
fn contact_held(trace: &Trace, grace: f64) -> (Option<f64>, bool) {
    let first = trace.samples.iter().find(|s| s.force.z > 0.0).map(|s| s.t);
    let held = first.is_some_and(|t0| {
        trace
            .samples
            .iter()
            .filter(|s| s.t >= t0 + grace)
            .all(|s| s.force.z > 0.0)
    });
    (first, held)
}

/// How long contact may break after the first touch: none on the analytic plant's massless
/// spring; on rapier the 0.1 kg plate is kicked ahead by the impact and the tool, braked by its
/// inner loop, catches up with it again within 0.1 s (70 ms measured on the force scenes).
fn bounce_grace(plant: PlantKind) -> f64 {
    match plant {
        PlantKind::Analytic => 0.0,
        PlantKind::Rapier => 0.1,
    }
}

#[test]
fn force_pi_settles_on_fd_and_the_plate_deflection_fd_over_k() {
    let (fd, k) = (0.5, 10.0);
    let sc = load_scene("scara3_force_pi", &[]);
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let out = run_completed(&sc, plant);
        let s = last(&out.trace);
        let z = Z_REST - fd / k;
        println!(
            "force PI on {}: f = {:.6} N, z = {:.6} (theory {z})",
            plant_name(plant),
            s.force.z,
            s.ee.z
        );
        assert!(
            rel(s.force.z, fd) < 0.01,
            "{}: f = {}",
            plant_name(plant),
            s.force.z
        );
        // 1 % of the force is 1 % of the 5 cm deflection (0.5 mm); rapier's contact compliance
        // adds 0.06 µm at 0.5 N.
        assert!(
            (s.ee.z - z).abs() < 5e-4,
            "{}: z = {}",
            plant_name(plant),
            s.ee.z
        );
        // The filtered force is recorded beside the raw one.
        assert!(s.force_filtered.is_some_and(|f| rel(f.z, fd) < 0.01));
        let (first, held) = contact_held(&out.trace, bounce_grace(plant));
        assert!(
            first.is_some() && held,
            "{}: contact lost after t = {first:?}",
            plant_name(plant)
        );
    }
}

#[test]
fn force_p_settles_on_its_closed_form_equilibrium() {
    // Documented law, P only: depth command δ_F = K_F (fd − K δ) tracked exactly → δ = K_F fd /
    // (1 + K_F K): f = fd K_F K / (1 + K_F K) = 0.5 · 50 / 51.
    let (fd, kf, k) = (0.5, 5.0, 10.0);
    let want = armlab::control::interaction::ForceControl::p_equilibrium_force(kf, fd, k);
    assert!((want - 0.5 * 50.0 / 51.0).abs() < 1e-15);
    let sc = load_scene("scara3_force_p", &[]);
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let out = run_completed(&sc, plant);
        let s = last(&out.trace);
        println!(
            "force P on {}: f = {:.6} N (theory {want:.6}), z = {:.6}",
            plant_name(plant),
            s.force.z,
            s.ee.z
        );
        // Analytic: exact law and spring, settled to 1e-4. Rapier: its contact compliance makes
        // K 1e-4 % softer (docs/contact.md), far inside the same 1e-4.
        let tol = 1e-4;
        assert!(
            rel(s.force.z, want) < tol,
            "{}: {} vs {want}",
            plant_name(plant),
            s.force.z
        );
        // Short of fd: the P law's steady-state error fd / (1 + K_F K).
        assert!(s.force.z < fd * 0.99);
    }
    // The parallel law's P equilibrium includes the target's own depth δ_d = z_r − z_d.
    let f = armlab::control::interaction::ParallelForcePosition::p_equilibrium_force(
        0.05, 0.3, 10.0, 0.05,
    );
    let pset = [String::from("controller.ki_f=0")];
    let out = run_completed(&load_scene("scara3_parallel", &pset), PlantKind::Analytic);
    assert!(
        rel(last(&out.trace).force.z, f) < 1e-4,
        "parallel P: {} vs {f}",
        last(&out.trace).force.z
    );
}

fn tangential_error(s: &Sample, target: [f64; 2]) -> f64 {
    (s.ee.x - target[0]).hypot(s.ee.y - target[1])
}

#[test]
fn parallel_holds_the_tangential_target_and_fd_on_plate_and_rigid_wall() {
    let target = [0.60, 0.40];
    for (name, fd, plants) in [
        (
            "scara3_parallel",
            0.3,
            vec![PlantKind::Analytic, PlantKind::Rapier],
        ),
        ("scara3_parallel_rigid", 2.0, vec![PlantKind::Rapier]),
    ] {
        let sc = load_scene(name, &[]);
        for plant in plants {
            let out = run_completed(&sc, plant);
            let s = last(&out.trace);
            let e = tangential_error(s, target);
            println!(
                "{name} on {}: tangential error {:.3} mm, f = {:.5} N (fd {fd})",
                plant_name(plant),
                e * 1e3,
                s.force.z
            );
            assert!(e < 1e-3, "{name}: tangential error {e} m");
            assert!(rel(s.force.z, fd) < 0.01, "{name}: f = {}", s.force.z);
            let (first, held) = contact_held(&out.trace, bounce_grace(plant));
            assert!(
                first.is_some() && held,
                "{name} on {}: contact lost",
                plant_name(plant)
            );
        }
    }
}

#[test]
fn cube_press_reaches_5_n_without_moving_the_cube() {
    use armlab::run::StepOutcome;
    let sc = load_scene("scara3_cube_press", &[]);
    let mut run = RunBuilder::new(&sc)
        .plant(PlantKind::Rapier)
        .trace(true)
        .build()
        .unwrap();
    let cube_start = run.plant().object_poses()[1].translation.vector;
    while run.step().unwrap() == StepOutcome::Continue {}
    let cube_end = run.plant().object_poses()[1].translation.vector;
    let trace = run.finish().unwrap().trace;
    assert_eq!(trace.status, armlab::record::RunStatus::Completed);
    let moved = (cube_end - cube_start).norm();
    let s = last(&trace);
    println!(
        "cube press: f = {:.5} N, cube moved {:.4} mm, tool at ({:.5}, {:.5})",
        s.force.z,
        moved * 1e3,
        s.ee.x,
        s.ee.y
    );
    assert!(rel(s.force.z, 5.0) < 0.01, "f = {}", s.force.z);
    // The force stays within 1 % for the last second, not just at the end.
    assert!(trace
        .samples
        .iter()
        .filter(|x| x.t >= s.t - 1.0)
        .all(|x| rel(x.force.z, 5.0) < 0.01));
    assert!(moved < 1e-3, "cube moved {moved} m");
    // The cube rests on the table, so nothing can be kicked ahead: no grace at all.
    let (first, held) = contact_held(&trace, 0.0);
    assert!(
        first.is_some() && held,
        "contact lost after first touch at {first:?}"
    );
    // x, y held over the cube's centre (0, 0.75) to a millimetre.
    assert!(tangential_error(s, [0.0, 0.75]) < 1e-3);
}

#[test]
fn plants_agree_on_every_plate_scene() {
    for name in [
        "scara3_compliance_soft",
        "scara3_compliance_equal",
        "scara3_compliance_stiff",
        "scara3_impedance",
        "scara3_admittance",
        "scara3_force_p",
        "scara3_force_pi",
        "scara3_parallel",
    ] {
        let c = armlab::compare::compare_scene(&load_scene(name, &[])).unwrap();
        let (r, a) = (&c.rapier.final_state, &c.analytic.final_state);
        let (df, dz) = (rel(r.force[2], a.force[2]), rel(r.ee[2], a.ee[2]));
        println!(
            "{name}: force rapier {:.5} / analytic {:.5} ({:.2} %), z {:.6} / {:.6}",
            r.force[2],
            a.force[2],
            df * 100.0,
            r.ee[2],
            a.ee[2]
        );
        // Issue 11's 0.5 % (measured ≤ 0.04 %, force PI's integral still closing in).
        assert!(df < 0.005 && dz < 0.005, "{name}");
        assert_eq!(
            (c.rapier.status.as_str(), c.analytic.status.as_str()),
            ("completed", "completed")
        );
    }
}

#[test]
fn os_pd_gravity_reaches_the_target_and_without_gravity_sags_by_m3_g_over_kp() {
    let target = [0.55, 0.45, 0.3];
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let s = last(&run_completed(&load_scene("scara3_os_pd", &[]), plant).trace).clone();
        let e = ((s.ee.x - target[0]).powi(2)
            + (s.ee.y - target[1]).powi(2)
            + (s.ee.z - target[2]).powi(2))
        .sqrt();
        // Exact gravity compensation: the PD's equilibrium is the target; 2 s of an overdamped
        // approach (slowest pole ≈ K_P / K_D = 12.5 /s) leave < 1 µm.
        assert!(e < 1e-6, "{}: {e}", plant_name(plant));
        // Without it the quill sags until K_P,z e_z = m3 g: e_z = 0.981 / 1000 m.
        let set = [String::from("controller.gravity=\"none\"")];
        let s = last(&run_completed(&load_scene("scara3_os_pd", &set), plant).trace).clone();
        let sag = target[2] - s.ee.z;
        println!(
            "os_pd without gravity on {}: sag {:.6} mm (theory 0.981)",
            plant_name(plant),
            sag * 1e3
        );
        assert!(
            (sag - 0.981e-3).abs() < 1e-6,
            "{}: sag {sag}",
            plant_name(plant)
        );
        // A model 20 % too heavy over-compensates: K_P,z (z_d − z) = (1 − 1.2) m3 g, the tool
        // rests 0.1962 mm above the target.
        let set = [String::from("controller.model.mass_scale=1.2")];
        let s = last(&run_completed(&load_scene("scara3_os_pd", &set), plant).trace).clone();
        let lift = s.ee.z - target[2];
        println!(
            "os_pd with masses x1.2 on {}: lift {:.6} mm (theory 0.1962)",
            plant_name(plant),
            lift * 1e3
        );
        assert!(
            (lift - 0.2 * 0.981e-3).abs() < 1e-6,
            "{}: lift {lift}",
            plant_name(plant)
        );
    }
}

#[test]
fn os_inverse_dynamics_tracks_the_double_s() {
    // With an exact model the ee error obeys ë + K_D ė + K_P e = 0 from e(0) = 0: it stays at the
    // zero-order hold's O(dt) residue.
    for plant in [PlantKind::Analytic, PlantKind::Rapier] {
        let out = run_completed(&load_scene("scara3_os_inverse_dynamics", &[]), plant);
        let worst = out
            .trace
            .samples
            .iter()
            .map(|s| {
                let r = |k: &str| {
                    s.extras
                        .iter()
                        .find(|(n, _)| n == k)
                        .map(|(_, v)| *v)
                        .unwrap()
                };
                ((s.ee.x - r("x_ref")).powi(2)
                    + (s.ee.y - r("y_ref")).powi(2)
                    + (s.ee.z - r("z_ref")).powi(2))
                .sqrt()
            })
            .fold(0.0f64, f64::max);
        println!(
            "os_inverse_dynamics on {}: max tracking error {:.3e} m",
            plant_name(plant),
            worst
        );
        assert!(worst < 1e-4, "{}: {worst}", plant_name(plant));
    }
}

#[test]
fn a_run_into_a_singularity_stops_without_huge_torques() {
    // Swung towards q2 = 0 (arm stretched) at 3 rad/s with gains too weak to brake in time: the
    // law stops the run near the singular configuration instead of commanding the torques
    // J⁻¹ would need there.
    let set = [
        String::from("robot.q0=[0.0,0.3,0.35]"),
        String::from("robot.qd0=[0.0,-3.0,0.0]"),
        String::from("controller.kp=1"),
        String::from("controller.kd=1"),
    ];
    let sc = load_scene("scara3_os_inverse_dynamics", &set);
    let out = common::kept_run(&sc, PlantKind::Analytic).unwrap();
    assert_eq!(out.summary.status, "stopped");
    let reason = out.summary.stop_reason.clone().unwrap();
    assert!(reason.contains("singular"), "{reason}");
    let peak = out
        .trace
        .samples
        .iter()
        .flat_map(|s| s.tau.iter().map(|t| t.abs()))
        .fold(0.0f64, f64::max);
    println!("stopped: {reason}; peak |tau| = {peak:.1}");
    // σ_min ≥ 0.05 bounds |J⁻¹| by 20: with J̇q̇ ≈ l2 q̇2² ≈ 3.6 m/s² and M ≈ 1 kg m² that is
    // under 100 N m (J⁻¹ grows without bound as σ_min → 0).
    assert!(peak < 100.0, "peak torque {peak}");
}

#[test]
fn bad_input_exits_2_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    // A force controller without a wall (or cube) to press on.
    let text = std::fs::read_to_string(crate_path("scenes/scara3_force_pi.toml")).unwrap();
    let start = text.find("[[objects]]").unwrap();
    let end = text.find("[controller]").unwrap();
    let urdf = crate_path("urdf/scara3.urdf");
    let no_wall = format!("{}{}", &text[..start], &text[end..])
        .replace("../urdf/scara3.urdf", urdf.to_str().unwrap());
    let path = dir.path().join("no_wall.toml");
    std::fs::write(&path, no_wall).unwrap();
    let o = armlab(&["run", path.to_str().unwrap(), "--plant", "analytic"]);
    assert_bad_input(
        &o,
        "objects: the \"force\" controller needs a surface to press on",
    );

    let soft = "scenes/scara3_compliance_soft.toml";
    let cases: [(&str, &str); 6] = [
        // Behind the workspace's floor: the quill ends at z = 0.15 m.
        ("reference.target=[0.645,0.373,0.1]", "reference.target: the ee point (0.645, 0.373, 0.1) m (world) is out of the robot's reach"),
        // Beyond the 0.9 m reach.
        ("reference.target=[1.5,0.373,0.3]", "out of the robot's reach"),
        // Reachable, but the straight path crosses the hole around the column (r < 0.1 m).
        ("reference.target=[-0.645,-0.373,0.3]", "passes through"),
        // A target on the reach boundary is reachable only stretched out, i.e. singular.
        ("reference.target=[0.9,0.0,0.3]", "reachable only at a singular configuration"),
        ("robot.q0=[0.0,0.0,0.35]", "robot.q0: the start is singular for the \"compliance\" law"),
        ("reference.space=\"joint\"", "reference.space: expected \"cartesian\""),
    ];
    for (set, needle) in cases {
        let o = armlab(&["run", soft, "--plant", "analytic", "--set", set]);
        assert_bad_input(&o, needle);
    }
    // Keys: a law's missing key and a key it would ignore.
    assert_bad_input(
        &armlab(&[
            "run",
            "scenes/scara3_impedance.toml",
            "--set",
            "controller.inner_kp=3",
        ]),
        "controller.inner_kp: not a key of `impedance` (its keys: kp, kd, md, force_filter_hz, force_source, passivity, task, orientation, orientation_rpy, nullspace, singularity, model)",
    );
    assert_bad_input(
        &armlab(&[
            "run",
            "scenes/scara3_force_p.toml",
            "--set",
            "controller.fd=-1",
        ]),
        "controller.fd: expected a force >= 0 N",
    );
}

#[test]
fn every_issue_5_scene_runs_on_its_plant() {
    for name in [
        "scara3_os_pd",
        "scara3_os_inverse_dynamics",
        "scara3_compliance_soft",
        "scara3_compliance_equal",
        "scara3_compliance_stiff",
        "scara3_compliance_rigid",
        "scara3_impedance",
        "scara3_admittance",
        "scara3_force_p",
        "scara3_force_pi",
        "scara3_parallel",
        "scara3_parallel_rigid",
        "scara3_cube_press",
    ] {
        let sc = load_scene(name, &[]);
        let t0 = std::time::Instant::now();
        let out = run_completed(&sc, sc.plant.kind);
        let speed = sc.plant.duration / t0.elapsed().as_secs_f64();
        // Timing only printed: this is a debug build on a shared machine (the benches measure).
        println!("{name}: {:.0}x real time in this build", speed);
        assert!(out.trace.samples.len() as f64 >= sc.plant.duration / sc.plant.dt);
    }
}
