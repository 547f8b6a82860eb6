//! The command-line contract of docs/design.md: JSON keys, exit codes, one-line errors, nothing written
//! on bad input.

mod common;
use common::{armlab, assert_bad_input, crate_path, stderr};
use std::path::Path;

#[test]
fn model_json_has_the_contract_keys_for_every_robot() {
    for (name, q) in [
        ("planar2", "0.3,-0.5"),
        ("scara3", "0.1,0.7,0.2"),
        ("rpr3", "0.2,0.1,0.4"),
        ("pendulum1", "0.4"),
    ] {
        let urdf = format!("urdf/{name}.urdf");
        assert!(crate_path(&urdf).exists(), "{urdf} is shipped");
        let o = armlab(&["model", &urdf, "--q", q, "--json"]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
        for key in [
            "robot", "dof", "joints", "q", "M", "c", "g", "tau", "ee", "jacobian",
        ] {
            assert!(v.get(key).is_some(), "{name}: missing {key}");
        }
        let n = v["dof"].as_u64().unwrap() as usize;
        assert_eq!(v["robot"], name);
        assert_eq!(v["M"].as_array().unwrap().len(), n);
        assert_eq!(v["jacobian"].as_array().unwrap().len(), 6);
        assert_eq!(v["jacobian"][0].as_array().unwrap().len(), n);
        assert_eq!(v["ee"]["position"].as_array().unwrap().len(), 3);
        assert_eq!(v["ee"]["rotation"].as_array().unwrap().len(), 3);
    }
}

#[test]
fn model_planar2_values_at_a_known_state() {
    // q = (0, 0): M = [[8/3, 5/6], [5/6, 1/3]], g = (2g, g/2) with g = 9.81, ee at (2, 0, 0).
    let o = armlab(&["model", "urdf/planar2.urdf", "--q", "0,0", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let m00 = v["M"][0][0].as_f64().unwrap();
    let m01 = v["M"][0][1].as_f64().unwrap();
    assert!((m00 - 8.0 / 3.0).abs() < 1e-12, "{m00}");
    assert!((m01 - 5.0 / 6.0).abs() < 1e-12);
    assert!((v["g"][0].as_f64().unwrap() - 2.0 * 9.81).abs() < 1e-12);
    assert!((v["g"][1].as_f64().unwrap() - 9.81 / 2.0).abs() < 1e-12);
    assert!((v["ee"]["position"][0].as_f64().unwrap() - 2.0).abs() < 1e-12);
    // tau at rest = g.
    assert!((v["tau"][0].as_f64().unwrap() - 2.0 * 9.81).abs() < 1e-12);
}

#[test]
fn model_rejects_bad_joint_values() {
    let u = "urdf/planar2.urdf";
    assert_bad_input(
        &armlab(&["model", u, "--q", "0.1", "--json"]),
        "expected 2 values",
    );
    assert_bad_input(
        &armlab(&["model", u, "--q", "0.1,abc", "--json"]),
        "not a number",
    );
    assert_bad_input(&armlab(&["model", u, "--q", "0.1,NaN", "--json"]), "finite");
    assert_bad_input(&armlab(&["model", u, "--q", "0.1,inf", "--json"]), "finite");
    assert_bad_input(
        &armlab(&["model", u, "--q", "0,0", "--qd", "1,2,3"]),
        "--qd",
    );
    assert_bad_input(
        &armlab(&["model", "urdf/nope.urdf", "--q", "0"]),
        "nope.urdf",
    );
}

#[test]
fn model_closed_form_on_an_unknown_robot_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(crate_path("urdf/planar2.urdf"))
        .unwrap()
        .replace("robot name=\"planar2\"", "robot name=\"mystery\"");
    let p = dir.path().join("mystery.urdf");
    std::fs::write(&p, text).unwrap();
    let o = armlab(&[
        "model",
        p.to_str().unwrap(),
        "--q",
        "0,0",
        "--model",
        "closed-form",
    ]);
    assert_bad_input(&o, "mystery");
}

#[test]
fn model_without_ee_link_says_which_link_it_uses() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(crate_path("urdf/planar2.urdf"))
        .unwrap()
        .replace("<link name=\"ee\"/>", "<link name=\"tip\"/>")
        .replace("<child link=\"ee\"/>", "<child link=\"tip\"/>");
    let p = dir.path().join("noee.urdf");
    std::fs::write(&p, text).unwrap();
    let o = armlab(&["model", p.to_str().unwrap(), "--q", "0,0", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("'tip'"), "{}", stderr(&o));
    let o = armlab(&[
        "model",
        p.to_str().unwrap(),
        "--q",
        "0,0",
        "--ee",
        "link2",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["ee_link"], "link2");
    assert_bad_input(
        &armlab(&["model", p.to_str().unwrap(), "--q", "0,0", "--ee", "nolink"]),
        "nolink",
    );
}

#[test]
fn ik_lists_both_planar2_elbows_and_rejects_unreachable_targets() {
    let o = armlab(&["ik", "urdf/planar2.urdf", "--x", "1.2,0,0.5", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["solutions"].as_array().unwrap().len(), 2);
    assert_bad_input(
        &armlab(&["ik", "urdf/planar2.urdf", "--x", "3,0,0"]),
        "unreachable",
    );
}

#[test]
fn ik_on_seed_002_cube_top_reports_the_unreachable_layout() {
    assert!(crate_path("urdf/rpr3.urdf").exists(), "rpr3 is shipped");
    // Seed 002's layout: base at (2.5, 2.5, 0), cube top at z = 0.6 m on the table 0.5 m away;
    // the tool tip never gets below z = 0.8 m.
    let o = armlab(&[
        "ik",
        "urdf/rpr3.urdf",
        "--x",
        "3.0,2.5,0.6",
        "--base",
        "2.5,2.5,0",
    ]);
    assert_bad_input(&o, "unreachable");
}

#[test]
fn bad_scene_inputs_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = crate_path("urdf/planar2.urdf");
    let base = format!(
        "[robot]\nurdf = \"{}\"\nq0 = [0.0, 0.0]\n\n[plant]\nkind = \"analytic\"\ndt = 0.001\nduration = 0.1\n",
        urdf.display()
    );
    let cases: Vec<(&str, String, &str)> = vec![
        ("unknown_key", format!("{base}bogus = 1\n"), "bogus"),
        ("wrong_length", base.replace("q0 = [0.0, 0.0]", "q0 = [0.0]"), "robot.q0"),
        ("nan", base.replace("dt = 0.001", "dt = nan"), "plant.dt"),
        ("missing_urdf", base.replace(&urdf.display().to_string(), "/nonexistent/x.urdf"), "robot.urdf"),
        (
            "rigid_wall_of_negative_contact_stiffness",
            format!("{base}\n[[objects]]\nkind = \"wall\"\npoint = [0, 0, -1.5]\nnormal = [0, 0, 1]\nsize = [1, 1]\ncontact_stiffness = -1.0\n"),
            "objects.0.contact_stiffness",
        ),
    ];
    for (name, text, needle) in cases {
        let scene = dir.path().join(format!("{name}.toml"));
        std::fs::write(&scene, text).unwrap();
        let csv = dir.path().join(format!("{name}.csv"));
        let rrd = dir.path().join(format!("{name}.rrd"));
        let o = armlab(&[
            "run",
            scene.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
            "--rrd",
            rrd.to_str().unwrap(),
        ]);
        assert_bad_input(&o, needle);
        assert!(
            stderr(&o).contains(&format!("{name}.toml")),
            "{name}: {}",
            stderr(&o)
        );
        assert!(
            !Path::new(&csv).exists() && !Path::new(&rrd).exists(),
            "{name}: output written"
        );
    }
}

#[test]
fn bad_set_override_exits_2() {
    let o = armlab(&[
        "run",
        "scenes/planar2_free_fall.toml",
        "--plant",
        "analytic",
        "--set",
        "plant.dt=nan",
    ]);
    assert_bad_input(&o, "plant.dt");
    let o = armlab(&[
        "run",
        "scenes/planar2_free_fall.toml",
        "--set",
        "objects.3.stiffness=1",
    ]);
    assert_bad_input(&o, "objects");
}

#[test]
fn a_blow_up_stops_the_run_and_keeps_what_was_recorded() {
    // 1e7 N m on a 1 kg link exceeds the blow-up speed (1e4 rad/s) within milliseconds.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("blowup.csv");
    let o = armlab(&[
        "run",
        "scenes/planar2_free_fall.toml",
        "--plant",
        "analytic",
        "--set",
        "controller.kind=torque",
        "--set",
        "controller.torque.tau=[1e7,0]",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("stopped") && stderr(&o).contains("blow-up"),
        "{}",
        stderr(&o)
    );
    let text = std::fs::read_to_string(&csv).expect("the recorded part is written");
    let rows = text.lines().count() - 1;
    assert!(rows > 1 && rows < 2001, "{rows} rows");
}

#[test]
fn a_broken_inertia_warns_fails_under_strict_and_balances_on_request() {
    // planar2 with link1's inertia at ixx = iyy = 1, izz = 5: no rigid body has it.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(common::crate_path("urdf/planar2.urdf")).unwrap();
    let start = text.find("<inertia ").expect("planar2 has an inertia");
    let end = start + text[start..].find("/>").unwrap() + 2;
    let broken = format!(
        "{}<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"5\"/>{}",
        &text[..start],
        &text[end..]
    );
    let urdf = dir.path().join("broken.urdf");
    std::fs::write(&urdf, broken).unwrap();
    let path = urdf.to_str().unwrap();

    let warned = armlab(&["model", path, "--q", "0,0", "--json"]);
    assert_eq!(warned.status.code(), Some(0), "{}", stderr(&warned));
    let err = stderr(&warned);
    assert!(
        err.contains("warning") && err.contains("triangle inequality"),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");

    let strict = armlab(&["model", path, "--q", "0,0", "--json", "--strict"]);
    assert_bad_input(&strict, "triangle inequality");

    let balanced = armlab(&["model", path, "--q", "0,0", "--json", "--balance-inertia"]);
    assert_eq!(balanced.status.code(), Some(0), "{}", stderr(&balanced));
    assert!(
        stderr(&balanced).contains("balanced"),
        "{}",
        stderr(&balanced)
    );
}

#[test]
fn output_paths_are_checked_before_the_run() {
    // A directory, a missing folder, the same file twice: exit 2 at once, nothing written.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let scene = "scenes/planar2_free_fall.toml";
    let as_dir = armlab(&["run", scene, "--csv", d]);
    assert_bad_input(&as_dir, "expected a file path, got a directory");
    let missing = format!("{d}/no/such/folder/out.csv");
    assert_bad_input(
        &armlab(&["run", scene, "--csv", &missing]),
        "does not exist",
    );
    let same = format!("{d}/out.file");
    assert_bad_input(
        &armlab(&["run", scene, "--csv", &same, "--rrd", &same]),
        "expected two different files",
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "something was written"
    );
}

#[test]
fn model_derivatives_json_has_the_five_matrices_and_the_pendulum_closed_forms() {
    const KEYS: [&str; 5] = ["drnea_dq", "drnea_dqd", "dfd_dq", "dfd_dqd", "dfd_dtau"];
    for (urdf, q) in [
        ("urdf/planar2.urdf", "0.3,-0.5"),
        ("urdf/ur5.urdf", "0.1,-1.2,1.5,-0.3,1.6,0.2"),
    ] {
        let o = armlab(&[
            "model",
            urdf,
            "--q",
            q,
            "--qd",
            &vec!["0.5"; q.split(',').count()].join(","),
            "--derivatives",
            "--json",
        ]);
        assert!(o.status.success(), "{urdf}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
        let n = v["dof"].as_u64().unwrap() as usize;
        let rows = |key: &str| -> Vec<Vec<f64>> {
            v[key]
                .as_array()
                .unwrap_or_else(|| panic!("{urdf}: missing {key}"))
                .iter()
                .map(|r| {
                    r.as_array()
                        .unwrap()
                        .iter()
                        .map(|x| x.as_f64().unwrap())
                        .collect()
                })
                .collect()
        };
        for key in KEYS {
            let m = rows(key);
            assert_eq!(m.len(), n, "{urdf} {key}");
            assert!(m.iter().all(|r| r.len() == n), "{urdf} {key}");
        }
        // ∂q̈/∂τ is M⁻¹: its product with the report's M is the identity.
        let (minv, m) = (rows("dfd_dtau"), rows("M"));
        for (i, row) in minv.iter().enumerate() {
            for j in 0..n {
                let p: f64 = row.iter().zip(&m).map(|(a, mk)| a * mk[j]).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((p - want).abs() < 1e-9, "{urdf} ({i}, {j}): {p}");
            }
        }
    }
    // The pendulum I q̈ = τ − F q̇ − G sin q (I = 0.3, F = 0.1, G = 2.943) at q = 0.3, τ = 1.
    let o = armlab(&[
        "model",
        "urdf/pendulum1.urdf",
        "--q",
        "0.3",
        "--tau",
        "1",
        "--derivatives",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let at = |key: &str| v[key][0][0].as_f64().unwrap();
    let g_cos = 2.943 * 0.3f64.cos();
    assert!((at("drnea_dq") - g_cos).abs() < 1e-9);
    assert!((at("drnea_dqd") - 0.1).abs() < 1e-12);
    assert!((at("dfd_dq") + g_cos / 0.3).abs() < 1e-8);
    assert!((at("dfd_dqd") + 0.1 / 0.3).abs() < 1e-9);
    assert!((at("dfd_dtau") - 1.0 / 0.3).abs() < 1e-9);
}

#[test]
fn model_derivatives_reject_bad_torques_and_accelerations() {
    let u = "urdf/planar2.urdf";
    let d = "--derivatives";
    assert_bad_input(
        &armlab(&["model", u, "--q", "0,0", "--tau", "1", d, "--json"]),
        "--tau",
    );
    assert_bad_input(
        &armlab(&["model", u, "--q", "0,0", "--tau", "1,inf", d, "--json"]),
        "finite",
    );
    assert_bad_input(
        &armlab(&["model", u, "--q", "0,0", "--qdd", "NaN,0", d, "--json"]),
        "--qdd",
    );
}
