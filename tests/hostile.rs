//! A named corpus of hostile inputs across URDF, scene, command line, output paths and sweep.
//! Each one spawns the binary in a fresh folder and asserts: exit code 2, one line on stderr
//! that names the problem, no panic (no "panicked" or backtrace), nothing on stdout, and no file
//! left behind (the folder holds exactly what it held before).

mod common;

use common::crate_path;
use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

/// A scene on the copied planar2 that runs in a moment.
const SCENE: &str = r#"name = "hostile"
[robot]
urdf = "../urdf/planar2.urdf"
q0 = [0.5, -1.0]

[plant]
kind = "analytic"
dt = 0.001
duration = 0.05

[controller]
kind = "pd"
kp = [50.0, 50.0]
kd = [5.0, 5.0]
"#;

/// The same robot with a Cartesian line, which a joint-space law follows through a joint table.
const LINE_SCENE: &str = r#"[robot]
urdf = "../urdf/planar2.urdf"
q0 = [0.5235987755982988, -1.0471975511965976]

[plant]
kind = "analytic"
dt = 0.001
duration = 0.5

[controller]
kind = "computed_torque"
kp = 100.0
kd = 20.0

[reference]
kind = "cartesian_line"
velocity = [0.0, 0.0, 0.1]
duration = 0.2
"#;

fn planar2() -> String {
    std::fs::read_to_string(crate_path("urdf/planar2.urdf")).unwrap()
}

/// planar2.urdf with `from` replaced by `to` (which must occur).
fn urdf_with(from: &str, to: &str) -> String {
    let text = planar2();
    assert!(text.contains(from), "planar2.urdf has no {from:?}");
    text.replacen(from, to, 1)
}

fn scene_with(from: &str, to: &str) -> String {
    assert!(SCENE.contains(from), "the scene has no {from:?}");
    SCENE.replacen(from, to, 1)
}

/// One hostile input: files to write into the folder (relative path, text), the arguments, and
/// the words the one-line message must contain.
struct Case {
    name: &'static str,
    files: Vec<(&'static str, String)>,
    args: Vec<String>,
    expect: Vec<&'static str>,
}

fn case(
    name: &'static str,
    files: Vec<(&'static str, String)>,
    args: &[&str],
    expect: &[&'static str],
) -> Case {
    Case {
        name,
        files,
        args: args.iter().map(|s| s.to_string()).collect(),
        expect: expect.to_vec(),
    }
}

/// `armlab model bad.urdf --q 0,0` on a broken copy of planar2.
fn urdf_case(name: &'static str, text: String, expect: &[&'static str]) -> Case {
    case(
        name,
        vec![("bad.urdf", text)],
        &["model", "bad.urdf", "--q", "0,0", "--json"],
        expect,
    )
}

/// `armlab run scenes/s.toml` on a broken scene.
fn scene_case(name: &'static str, text: String, extra: &[&str], expect: &[&'static str]) -> Case {
    let mut args = vec!["run", "scenes/s.toml"];
    args.extend_from_slice(extra);
    case(name, vec![("scenes/s.toml", text)], &args, expect)
}

fn sweep_case(name: &'static str, varies: &[&str], expect: &[&'static str]) -> Case {
    let mut args = vec!["sweep", "scenes/s.toml"];
    for v in varies {
        args.push("--vary");
        args.push(v);
    }
    case(
        name,
        vec![("scenes/s.toml", SCENE.to_string())],
        &args,
        expect,
    )
}

fn cases() -> Vec<Case> {
    let link2_inertia = r#"<inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.083333333333333333" iyz="0" izz="0.083333333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="1.0"/></geometry>
      <material name="orange">"#;
    let broken_triangle = link2_inertia.replacen(
        r#"ixx="1e-4" ixy="0" ixz="0" iyy="0.083333333333333333" iyz="0" izz="0.083333333333333333""#,
        r#"ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="5""#,
        1,
    );
    let second_root = "<link name=\"ee\"/>\n  <link name=\"stray\"/>";
    let loop_joint = r#"<link name="ee"/>
  <joint name="loop" type="fixed">
    <parent link="ee"/>
    <child link="link1"/>
  </joint>"#;
    vec![
        // --- URDF ---
        urdf_case(
            "urdf_nan_in_joint_origin",
            urdf_with(r#"<origin xyz="1.0 0 0" rpy="0 0 0"/>"#, r#"<origin xyz="nan 0 0" rpy="0 0 0"/>"#),
            &["bad.urdf", "joint 'joint2'", "finite"],
        ),
        urdf_case(
            "urdf_inf_in_axis",
            urdf_with(r#"<axis xyz="0 -1 0"/>"#, r#"<axis xyz="0 -inf 0"/>"#),
            &["joint 'joint1'", "axis"],
        ),
        urdf_case(
            "urdf_zero_axis",
            urdf_with(r#"<axis xyz="0 -1 0"/>"#, r#"<axis xyz="0 0 0"/>"#),
            &["joint 'joint1'", "axis"],
        ),
        urdf_case(
            "urdf_negative_mass",
            urdf_with(r#"<mass value="1.0"/>"#, r#"<mass value="-1.0"/>"#),
            &["link 'link1'", "mass"],
        ),
        urdf_case(
            "urdf_nan_mass",
            urdf_with(r#"<mass value="1.0"/>"#, r#"<mass value="nan"/>"#),
            &["link 'link1'", "mass"],
        ),
        urdf_case(
            "urdf_inertia_negative_eigenvalue",
            urdf_with(r#"ixx="1e-4""#, r#"ixx="-1""#),
            &["link 'link1'", "inertia"],
        ),
        case(
            "urdf_triangle_inequality_under_strict",
            vec![("bad.urdf", urdf_with(link2_inertia, &broken_triangle))],
            &["model", "bad.urdf", "--q", "0,0", "--strict"],
            &["link 'link2'", "triangle"],
        ),
        urdf_case(
            "urdf_lower_limit_above_upper",
            urdf_with(r#"lower="-6.283185307179586""#, r#"lower="7""#),
            &["joint 'joint1'", "lower"],
        ),
        urdf_case(
            "urdf_nan_limit",
            urdf_with(r#"effort="1000""#, r#"effort="nan""#),
            &["joint 'joint1'", "effort"],
        ),
        urdf_case(
            "urdf_duplicate_joint",
            urdf_with(r#"<joint name="joint2""#, r#"<joint name="joint1""#),
            &["joint 'joint1'", "twice"],
        ),
        urdf_case(
            "urdf_duplicate_link",
            urdf_with(r#"<link name="ee"/>"#, r#"<link name="link1"/>"#),
            &["link 'link1'", "twice"],
        ),
        urdf_case(
            "urdf_two_roots",
            urdf_with(r#"<link name="ee"/>"#, second_root),
            &["root", "stray"],
        ),
        urdf_case(
            "urdf_cycle",
            urdf_with(r#"<link name="ee"/>"#, loop_joint),
            &["loop"],
        ),
        urdf_case(
            "urdf_floating_joint",
            urdf_with(r#"<joint name="joint1" type="revolute">"#, r#"<joint name="joint1" type="floating">"#),
            &["joint 'joint1'", "fixed-base"],
        ),
        urdf_case(
            "urdf_planar_joint",
            urdf_with(r#"<joint name="joint2" type="revolute">"#, r#"<joint name="joint2" type="planar">"#),
            &["joint 'joint2'", "fixed-base"],
        ),
        urdf_case(
            "urdf_missing_parent_link",
            urdf_with(r#"<parent link="link1"/>"#, r#"<parent link="nowhere"/>"#),
            &["joint 'joint2'", "nowhere"],
        ),
        urdf_case(
            "urdf_negative_box_size",
            urdf_with(r#"<box size="0.1 0.1 0.1"/>"#, r#"<box size="-0.1 0.1 0.1"/>"#),
            &["link 'base'", "box"],
        ),
        urdf_case("urdf_not_xml", "this is not a robot".into(), &["bad.urdf", "URDF"]),
        urdf_case("urdf_empty_file", String::new(), &["bad.urdf"]),
        urdf_case(
            "urdf_texture_element",
            urdf_with(
                r#"<material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>"#,
                r#"<material name="grey"><texture/></material>"#,
            ),
            &["bad.urdf", "texture", "filename"],
        ),
        case(
            "urdf_missing_file",
            vec![],
            &["model", "none.urdf", "--q", "0,0"],
            &["none.urdf"],
        ),
        case(
            "urdf_missing_mesh_when_the_engine_needs_it",
            vec![
                (
                    "urdf/planar2.urdf",
                    urdf_with(
                        r#"<collision>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="1.0"/></geometry>"#,
                        r#"<collision>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><mesh filename="meshes/link1.stl"/></geometry>"#,
                    ),
                ),
                ("scenes/s.toml", scene_with(r#"kind = "analytic""#, r#"kind = "rapier""#)),
            ],
            &["run", "scenes/s.toml"],
            &["link1.stl"],
        ),
        // --- model / ik arguments ---
        case(
            "model_wrong_number_of_joint_values",
            vec![],
            &["model", "urdf/planar2.urdf", "--q", "0,0,0"],
            &["--q", "expected 2 values"],
        ),
        case(
            "model_joint_value_not_a_number",
            vec![],
            &["model", "urdf/planar2.urdf", "--q", "0,zero"],
            &["--q", "not a number"],
        ),
        case(
            "model_nan_joint_value",
            vec![],
            &["model", "urdf/planar2.urdf", "--q", "0,nan"],
            &["--q", "finite"],
        ),
        case(
            "ik_unreachable_target",
            vec![],
            &["ik", "urdf/planar2.urdf", "--x", "5,0,0"],
            &["--x"],
        ),
        // --- scenes ---
        scene_case("scene_nan_dt", scene_with("dt = 0.001", "dt = nan"), &[], &["s.toml", "plant.dt", "finite"]),
        scene_case(
            "scene_tiny_dt_from_set",
            SCENE.into(),
            &["--set", "plant.dt=1e-12"],
            &["plant.dt", "steps"],
        ),
        case(
            "scene_joint_table_over_the_memory_budget",
            vec![("scenes/s.toml", LINE_SCENE.to_string())],
            &["run", "scenes/s.toml", "--set", "plant.dt=1e-8", "--set", "plant.duration=1.0"],
            &["plant.duration", "memory"],
        ),
        case(
            "scene_trace_over_the_memory_budget",
            vec![("scenes/s.toml", SCENE.to_string())],
            &["compare", "scenes/s.toml", "--set", "plant.dt=1e-8", "--set", "plant.duration=1.0"],
            &["plant.duration", "memory"],
        ),
        scene_case("scene_negative_duration", scene_with("duration = 0.05", "duration = -1.0"), &[], &["plant.duration"]),
        scene_case("scene_dt_longer_than_duration", scene_with("dt = 0.001", "dt = 1.0"), &[], &["plant.dt"]),
        scene_case("scene_unknown_top_level_key", format!("{SCENE}\nbogus = 1\n"), &[], &["bogus"]),
        scene_case("scene_key_the_law_does_not_take", format!("{SCENE}md = 1.0\n"), &[], &["controller.md", "pd"]),
        scene_case("scene_unknown_controller_kind", scene_with(r#"kind = "pd""#, r#"kind = "pdq""#), &[], &["controller.kind"]),
        scene_case("scene_gain_of_the_wrong_type", scene_with("kp = [50.0, 50.0]", r#"kp = "fifty""#), &[], &["controller.kp"]),
        scene_case("scene_q0_of_the_wrong_length", scene_with("q0 = [0.5, -1.0]", "q0 = [0.5]"), &[], &["robot.q0"]),
        scene_case(
            "scene_negative_mass_scale",
            format!("{SCENE}[controller.model]\nmass_scale = -1.0\n"),
            &[],
            &["controller.model.mass_scale"],
        ),
        scene_case("scene_invalid_toml", format!("{SCENE}\n[plant\n"), &[], &["s.toml", "TOML", "line"]),
        scene_case(
            "scene_wall_with_zero_normal",
            format!("{SCENE}\n[[objects]]\nkind = \"wall\"\npoint = [0.5, 0.0, 0.0]\nnormal = [0.0, 0.0, 0.0]\nsize = [1.0, 1.0]\n"),
            &[],
            &["objects.0.normal"],
        ),
        scene_case(
            "scene_cube_with_negative_mass",
            format!("{SCENE}\n[[objects]]\nkind = \"cube\"\ncenter = [0.5, 0.0, 0.1]\nsize = 0.1\nmass = -2.0\n"),
            &[],
            &["objects.0.mass"],
        ),
        scene_case(
            // Found by tests/fuzz.rs: parry's contact query panicked on it.
            "scene_wall_of_1e300_m",
            format!("{SCENE}\n[[objects]]\nkind = \"wall\"\npoint = [0.5, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nsize = [1.0, 1e300]\n"),
            &[],
            &["objects.0.size.1", "within"],
        ),
        case(
            "urdf_collision_box_of_1e300_m_on_the_engine",
            vec![
                (
                    "urdf/planar2.urdf",
                    urdf_with(
                        r#"<geometry><cylinder radius="0.02" length="1.0"/></geometry>
    </collision>"#,
                        r#"<geometry><box size="1e300 0.1 0.1"/></geometry>
    </collision>"#,
                    ),
                ),
                ("scenes/s.toml", scene_with(r#"kind = "analytic""#, r#"kind = "rapier""#)),
            ],
            &["run", "scenes/s.toml"],
            &["robot.urdf", "link 'link1'", "collision geometry"],
        ),
        scene_case("scene_missing_urdf", scene_with("../urdf/planar2.urdf", "../urdf/none.urdf"), &[], &["robot.urdf"]),
        case("scene_missing_file", vec![], &["run", "scenes/none.toml"], &["none.toml"]),
        scene_case("set_without_a_value", SCENE.into(), &["--set", "plant.dt"], &["--set"]),
        scene_case("set_index_past_the_end", SCENE.into(), &["--set", "robot.q0.5=1.0"], &["robot.q0", "past the end"]),
        scene_case("set_nan_value", SCENE.into(), &["--set", "controller.kp=nan"], &["controller.kp", "finite"]),
        // --- output paths ---
        scene_case("csv_is_a_directory", SCENE.into(), &["--csv", "scenes"], &["--csv", "directory"]),
        scene_case("csv_in_a_missing_folder", SCENE.into(), &["--csv", "nowhere/out.csv"], &["--csv", "nowhere"]),
        scene_case("rrd_is_a_directory", SCENE.into(), &["--rrd", "scenes"], &["--rrd", "directory"]),
        scene_case("csv_and_rrd_the_same_file", SCENE.into(), &["--csv", "out.x", "--rrd", "out.x"], &["--csv", "--rrd"]),
        scene_case("csv_overwrites_the_scene", SCENE.into(), &["--csv", "scenes/s.toml"], &["--csv", "input"]),
        scene_case("rrd_overwrites_the_urdf", SCENE.into(), &["--rrd", "urdf/planar2.urdf"], &["--rrd", "input"]),
        case(
            "sweep_csv_overwrites_the_scene",
            vec![("scenes/s.toml", SCENE.into())],
            &["sweep", "scenes/s.toml", "--vary", "plant.dt=0.001", "--csv", "scenes/s.toml"],
            &["--csv", "input"],
        ),
        case(
            "report_out_is_a_file",
            vec![("scenes/s.toml", SCENE.into())],
            &["report", "--quick", "--scenes", "scenes", "--out", "scenes/s.toml"],
            &["--out", "not a folder"],
        ),
        case(
            "report_out_in_a_missing_folder",
            vec![("scenes/s.toml", SCENE.into())],
            &["report", "--quick", "--scenes", "scenes", "--out", "nowhere/report"],
            &["--out", "nowhere", "does not exist"],
        ),
        case(
            "report_out_holds_other_files",
            vec![("scenes/s.toml", SCENE.into())],
            &["report", "--quick", "--scenes", "scenes", "--out", "scenes"],
            &["--out", "scenes"],
        ),
        case(
            "report_out_is_the_working_folder",
            vec![("scenes/s.toml", SCENE.into())],
            &["report", "--quick", "--scenes", "scenes", "--out", "."],
            &["--out", "folder name"],
        ),
        case(
            "report_too_many_jobs",
            vec![("scenes/s.toml", SCENE.into())],
            &["report", "--quick", "--scenes", "scenes", "--out", "r", "--jobs", "100000"],
            &["--jobs"],
        ),
        // --- sweep ---
        sweep_case("sweep_key_that_does_not_exist", &["controller.bogus=1,2"], &["controller.bogus", "combination 1 of 2"]),
        sweep_case(
            "sweep_value_out_of_range",
            &["controller.model.mass_scale=1.0,-1"],
            &["mass_scale", "combination 2 of 2"],
        ),
        sweep_case("sweep_value_that_does_not_parse", &["plant.dt=0.001,fast"], &["plant.dt", "combination 2 of 2"]),
        sweep_case("sweep_law_without_its_keys", &["controller.kind=pd,force"], &["controller.kd", "force"]),
        sweep_case("sweep_tiny_dt", &["plant.dt=0.001,1e-12"], &["plant.dt", "steps"]),
        sweep_case("sweep_key_varied_twice", &["plant.dt=0.001", "plant.dt=0.002"], &["plant.dt", "twice"]),
        sweep_case("sweep_empty_value", &["plant.dt=0.001,,0.002"], &["--vary", "empty"]),
        sweep_case("sweep_without_values", &["plant.dt"], &["--vary", "KEY=V1,V2"]),
        {
            let values = (1..=100).map(|i| i.to_string()).collect::<Vec<_>>().join(",");
            let a = format!("a={values}");
            let b = format!("b={values}");
            let c = format!("c={values}");
            case(
                "sweep_too_many_combinations",
                vec![("scenes/s.toml", SCENE.into())],
                &["sweep", "scenes/s.toml", "--vary", &a, "--vary", &b, "--vary", &c],
                &["--vary", "combinations"],
            )
        },
        case(
            "sweep_analytic_plant_with_a_rigid_wall",
            vec![(
                "scenes/s.toml",
                format!("{SCENE}\n[[objects]]\nkind = \"wall\"\npoint = [0.5, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nsize = [1.0, 1.0]\n"),
            )],
            &["sweep", "scenes/s.toml", "--plant", "analytic", "--vary", "plant.dt=0.001,0.002"],
            &["objects.0", "rigid wall", "combination 1 of 2"],
        ),
        case(
            "sweep_zero_jobs",
            vec![("scenes/s.toml", SCENE.into())],
            &["sweep", "scenes/s.toml", "--vary", "plant.dt=0.001", "--jobs", "0"],
            &["--jobs"],
        ),
        case(
            "sweep_csv_is_a_directory",
            vec![("scenes/s.toml", SCENE.into())],
            &["sweep", "scenes/s.toml", "--vary", "plant.dt=0.001", "--csv", "scenes"],
            &["--csv", "directory"],
        ),
    ]
}

/// Every file under `dir`, relative.
fn listing(dir: &Path) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            out.insert(p.strip_prefix(dir).unwrap().display().to_string());
            if p.is_dir() {
                stack.push(p);
            }
        }
    }
    out
}

#[test]
fn every_hostile_input_exits_2_with_one_line_and_leaves_nothing() {
    let exe = env!("CARGO_BIN_EXE_armlab");
    let cases = cases();
    assert!(cases.len() >= 40, "{} cases", cases.len());
    let mut names = BTreeSet::new();
    let mut failures = Vec::new();
    for c in &cases {
        assert!(names.insert(c.name), "case {} named twice", c.name);
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        std::fs::create_dir_all(root.join("urdf")).unwrap();
        std::fs::create_dir_all(root.join("scenes")).unwrap();
        std::fs::write(root.join("urdf/planar2.urdf"), planar2()).unwrap();
        for (path, text) in &c.files {
            std::fs::write(root.join(path), text).unwrap();
        }
        let before = listing(root);
        let out = Command::new(exe)
            .args(&c.args)
            .current_dir(root)
            .env("RUST_BACKTRACE", "1")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        let mut problems = Vec::new();
        if out.status.code() != Some(2) {
            problems.push(format!("exit code {:?}, expected 2", out.status.code()));
        }
        if stderr.lines().count() != 1 {
            problems.push(format!(
                "{} lines on stderr, expected 1",
                stderr.lines().count()
            ));
        }
        if stderr.contains("panicked")
            || stderr.contains("backtrace")
            || stderr.contains("RUST_BACKTRACE")
        {
            problems.push("a panic".into());
        }
        for word in &c.expect {
            if !stderr.contains(word) {
                problems.push(format!("the message does not name {word:?}"));
            }
        }
        if !out.stdout.is_empty() {
            problems.push(format!(
                "stdout is not empty: {}",
                String::from_utf8_lossy(&out.stdout)
            ));
        }
        let after = listing(root);
        if after != before {
            let left: Vec<_> = after.symmetric_difference(&before).collect();
            problems.push(format!("files changed: {left:?}"));
        }
        if !problems.is_empty() {
            failures.push(format!(
                "{}: {} (stderr: {})",
                c.name,
                problems.join("; "),
                stderr.trim()
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}
