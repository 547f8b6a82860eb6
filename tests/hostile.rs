//! A named corpus of hostile inputs across URDF, meshes, scene, command line, output paths,
//! sweep and merge. Each one spawns the binary in a fresh folder and asserts: exit code 2, one
//! line on stderr that names the problem, no panic (no "panicked" or backtrace), nothing on
//! stdout, and no file left behind (the folder holds exactly what it held before).
//!
//! The faults a real user hits that are not bad input follow as named tests, each asserting its
//! exit code, its one line and the files before and after: special files as outputs and inputs
//! (devices where the test runs as root, skipped with a message otherwise; FIFOs and symlinks
//! always), a closed or full stdout (exit 141, exit 1), SIGINT and SIGTERM through a child
//! process and `kill` (exit 130, 143, every complete row kept, no temporary file left), long
//! file names, a visual mesh that cannot be read, and a merge of an old sidecar.

mod common;

use common::crate_path;
use std::collections::BTreeSet;
use std::io::{Read, Write};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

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
    /// More set-up after the files are written (binary meshes, symlinks, shard parts).
    setup: Option<Setup>,
}

/// More set-up of a case's folder.
type Setup = Box<dyn Fn(&Path)>;

impl Case {
    fn setup(mut self, f: impl Fn(&Path) + 'static) -> Self {
        self.setup = Some(Box::new(f));
        self
    }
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
        setup: None,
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
    let mut all = first_cases();
    all.extend(fault_cases());
    all
}

fn first_cases() -> Vec<Case> {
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
        scene_case("scene_energy_not_a_bool", format!("{SCENE}\n[record]\nenergy = \"yes\"\n"), &["--csv", "out.csv"], &["s.toml", "record.energy", "expected true or false", "string \"yes\""]),
        scene_case("scene_energy_set_not_a_bool", SCENE.to_string(), &["--set", "record.energy=1", "--csv", "out.csv"], &["s.toml", "record.energy", "expected true or false", "integer 1"]),
        scene_case("scene_record_unknown_key", format!("{SCENE}\n[record]\nenergie = true\n"), &[], &["s.toml", "record.energie", "unknown key"]),
        scene_case("scene_negative_duration", scene_with("duration = 0.05", "duration = -1.0"), &[], &["plant.duration"]),
        scene_case("scene_dt_longer_than_duration", scene_with("dt = 0.001", "dt = 1.0"), &[], &["plant.dt"]),
        scene_case("scene_unknown_top_level_key", format!("{SCENE}\nbogus = 1\n"), &[], &["bogus"]),
        scene_case("scene_key_the_law_does_not_take", format!("{SCENE}md = 1.0\n"), &[], &["controller.md", "pd"]),
        scene_case("scene_approach_speed_not_positive", format!("{SCENE}approach_speed = 0.0\n"), &[], &["controller.approach_speed", "> 0"]),
        scene_case(
            "scene_passivity_unknown_key",
            format!("{SCENE}[controller.passivity]\nbogus = 1\n"),
            &[],
            &["controller.passivity", "bogus"],
        ),
        scene_case(
            "scene_passivity_of_the_wrong_type",
            format!("{SCENE}[controller.passivity]\nenabled = \"yes\"\n"),
            &[],
            &["controller.passivity.enabled"],
        ),
        scene_case(
            "scene_passivity_damping_cap_not_positive",
            format!("{SCENE}[controller.passivity]\nenabled = true\nmax_damping = -1.0\n"),
            &[],
            &["controller.passivity.max_damping", "> 0"],
        ),
        scene_case(
            "scene_passivity_controller_without_its_observer",
            format!("{SCENE}[controller.passivity]\nobserve = false\nenabled = true\n"),
            &[],
            &["controller.passivity.enabled", "observe"],
        ),
        scene_case(
            "scene_passivity_on_a_law_without_a_port",
            format!(
                "{}[controller.passivity]\n",
                scene_with(r#"kind = "pd""#, r#"kind = "computed_torque""#)
            ),
            &[],
            &["controller.passivity", "computed_torque"],
        ),
        scene_case(
            "set_passivity_of_the_wrong_type",
            SCENE.into(),
            &["--set", "controller.passivity.enabled=1"],
            &["controller.passivity.enabled"],
        ),
        scene_case("scene_unknown_controller_kind", scene_with(r#"kind = "pd""#, r#"kind = "pdq""#), &[], &["controller.kind"]),
        scene_case("scene_gain_of_the_wrong_type", scene_with("kp = [50.0, 50.0]", r#"kp = "fifty""#), &[], &["controller.kp"]),
        scene_case("scene_q0_of_the_wrong_length", scene_with("q0 = [0.5, -1.0]", "q0 = [0.5]"), &[], &["robot.q0"]),
        scene_case(
            "scene_negative_mass_scale",
            format!("{SCENE}[controller.model]\nmass_scale = -1.0\n"),
            &[],
            &["controller.model.mass_scale"],
        ),
        scene_case(
            "scene_unknown_effort_limit",
            format!("{SCENE}[robot.actuators]\neffort_limit = \"max\"\n"),
            &[],
            &["s.toml", "robot.actuators.effort_limit", "\"urdf\"", "\"max\""],
        ),
        scene_case(
            "scene_effort_limits_of_the_wrong_length",
            format!("{SCENE}[robot.actuators]\neffort_limit = [10.0]\n"),
            &[],
            &["s.toml", "robot.actuators.effort_limit", "expected 2 values"],
        ),
        scene_case(
            "scene_zero_effort_limit",
            format!("{SCENE}[robot.actuators]\neffort_limit = [10.0, 0.0]\n"),
            &[],
            &["s.toml", "robot.actuators.effort_limit.1", "> 0"],
        ),
        scene_case(
            "scene_negative_armature",
            format!("{SCENE}[robot.actuators]\narmature = [0.1, -0.1]\n"),
            &[],
            &["s.toml", "robot.actuators.armature.1", ">= 0"],
        ),
        scene_case(
            "scene_armature_of_the_wrong_length",
            format!("{SCENE}[robot.actuators]\narmature = [0.1, 0.1, 0.1]\n"),
            &[],
            &["s.toml", "robot.actuators.armature", "expected 2 values"],
        ),
        scene_case(
            "scene_unknown_velocity_limit",
            format!("{SCENE}[robot.actuators]\nvelocity_limit = \"brake\"\n"),
            &[],
            &["s.toml", "robot.actuators.velocity_limit", "\"stop\"", "\"brake\""],
        ),
        scene_case(
            "scene_model_armature_without_armature",
            format!("{SCENE}[controller.model]\narmature = true\n"),
            &[],
            &["s.toml", "controller.model.armature", "robot.actuators.armature"],
        ),
        scene_case(
            "scene_negative_sensor_noise",
            format!("{SCENE}[sensors.q]\nnoise_std = [0.01, -0.01]\n"),
            &["--csv", "out.csv", "--rrd", "out.rrd"],
            &["s.toml", "sensors.q.noise_std.1", ">= 0", "-0.01"],
        ),
        scene_case(
            "scene_negative_sensor_resolution",
            format!("{SCENE}[sensors.force]\nresolution = -0.1\n"),
            &["--csv", "out.csv", "--rrd", "out.rrd"],
            &["s.toml", "sensors.force.resolution.0", ">= 0", "-0.1"],
        ),
        scene_case(
            "scene_sensor_delay_over_1e4_periods",
            format!("{SCENE}[sensors.qd]\ndelay = 10001\n"),
            &["--csv", "out.csv", "--rrd", "out.rrd"],
            &["s.toml", "sensors.qd.delay", "10000", "10001"],
        ),
        scene_case(
            "scene_fractional_sensor_delay",
            format!("{SCENE}[sensors.q]\ndelay = 1.5\n"),
            &["--csv", "out.csv", "--rrd", "out.rrd"],
            &["s.toml", "sensors.q.delay", "whole number", "1.5"],
        ),
        scene_case(
            "scene_unknown_sensor_channel",
            format!("{SCENE}[sensors.torque]\nbias = 1.0\n"),
            &["--csv", "out.csv", "--rrd", "out.rrd"],
            &["s.toml", "sensors.torque", "unknown key", "force"],
        ),
        scene_case(
            "scene_unknown_sensor_key",
            format!("{SCENE}[sensors.q]\nlag = 1\n"),
            &["--csv", "out.csv", "--rrd", "out.rrd"],
            &["s.toml", "sensors.q.lag", "unknown key", "delay"],
        ),
        scene_case(
            "scene_sensor_bias_of_the_wrong_length",
            format!("{SCENE}[sensors.q]\nbias = [0.1, 0.1, 0.1]\n"),
            &["--csv", "out.csv", "--rrd", "out.rrd"],
            &["s.toml", "sensors.q.bias", "expected 2 values"],
        ),
        scene_case(
            "scene_force_noise_of_the_wrong_length",
            format!("{SCENE}[sensors.force]\nnoise_std = [0.1, 0.1]\n"),
            &["--csv", "out.csv", "--rrd", "out.rrd"],
            &["s.toml", "sensors.force.noise_std", "expected 3 values"],
        ),
        scene_case(
            "scene_negative_sensor_seed",
            format!("{SCENE}[sensors]\nseed = -3\n"),
            &["--csv", "out.csv", "--rrd", "out.rrd"],
            &["s.toml", "sensors.seed", ">= 0", "-3"],
        ),
        scene_case(
            "scene_source_on_the_position_channel",
            format!("{SCENE}[sensors.q]\nsource = \"differentiated\"\n"),
            &["--csv", "out.csv", "--rrd", "out.rrd"],
            &["s.toml", "sensors.q.source", "sensors.qd"],
        ),
        scene_case(
            "scene_differentiated_velocity_with_a_model",
            format!("{SCENE}[sensors.qd]\nsource = \"differentiated\"\nnoise_std = 0.1\n"),
            &["--csv", "out.csv", "--rrd", "out.rrd"],
            &["s.toml", "sensors.qd.noise_std", "differentiated"],
        ),
        scene_case(
            "scene_ft_sensor_at_a_link_that_does_not_exist",
            format!("{SCENE}[sensors.ft]\nlink = \"wrist\"\n"),
            &["--csv", "out.csv"],
            &["s.toml", "sensors.ft.link", "expected a link of the robot", "'wrist'"],
        ),
        scene_case(
            "scene_ft_sensor_at_the_base",
            format!("{SCENE}[sensors.ft]\nlink = \"base\"\n"),
            &["--csv", "out.csv"],
            &["s.toml", "sensors.ft.link", "fixed to the base", "no distal bodies"],
        ),
        scene_case(
            "scene_ft_sensor_at_a_welded_link",
            format!("{SCENE}[sensors.ft]\nlink = \"ee\"\n"),
            &["--csv", "out.csv"],
            &["s.toml", "sensors.ft.link", "moving joint", "welded to 'link2'"],
        ),
        scene_case(
            "scene_ft_sensor_with_negative_noise",
            format!("{SCENE}[sensors.ft]\nlink = \"link2\"\nnoise_std = [0.1, 0.1, 0.1, 0.01, -0.01, 0.01]\n"),
            &[],
            &["s.toml", "sensors.ft.noise_std.4", ">= 0", "-0.01"],
        ),
        scene_case(
            "scene_ft_sensor_with_three_axes",
            format!("{SCENE}[sensors.ft]\nlink = \"link2\"\nbias = [0.1, 0.1, 0.1]\n"),
            &[],
            &["s.toml", "sensors.ft.bias", "expected 6 values"],
        ),
        scene_case(
            "scene_ft_sensor_delayed_past_1e4_periods",
            format!("{SCENE}[sensors.ft]\nlink = \"link2\"\ndelay = 20000\n"),
            &[],
            &["s.toml", "sensors.ft.delay", "10000", "20000"],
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
            "scene_wall_with_negative_contact_stiffness",
            format!("{SCENE}\n[[objects]]\nkind = \"wall\"\npoint = [0.5, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nsize = [1.0, 1.0]\ncontact_stiffness = -1e6\n"),
            &[],
            &["s.toml", "objects.0.contact_stiffness", "expected a number > 0", "-1000000"],
        ),
        scene_case(
            "scene_table_with_infinite_contact_stiffness",
            format!("{SCENE}\n[[objects]]\nkind = \"table\"\ntop_center = [0.5, 0.0, 0.2]\nsize = [1.0, 1.0, 0.2]\ncontact_stiffness = inf\n"),
            &[],
            &["s.toml", "objects.0.contact_stiffness", "finite"],
        ),
        scene_case(
            "scene_table_with_negative_dissipation",
            format!("{SCENE}\n[[objects]]\nkind = \"table\"\ntop_center = [0.5, 0.0, 0.2]\nsize = [1.0, 1.0, 0.2]\ndissipation = -0.5\n"),
            &[],
            &["s.toml", "objects.0.dissipation", "expected a number >= 0", "-0.5"],
        ),
        scene_case(
            "scene_wall_with_nan_dissipation",
            format!("{SCENE}\n[[objects]]\nkind = \"wall\"\npoint = [0.5, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nsize = [1.0, 1.0]\ndissipation = nan\n"),
            &[],
            &["s.toml", "objects.0.dissipation", "finite"],
        ),
        scene_case(
            "scene_cube_with_zero_stiction_velocity",
            format!("{SCENE}\n[[objects]]\nkind = \"cube\"\ncenter = [0.5, 0.0, 0.1]\nsize = 0.1\nmass = 1.0\nstiction_velocity = 0.0\n"),
            &[],
            &["s.toml", "objects.0.stiction_velocity", "expected a number > 0", "got 0"],
        ),
        scene_case(
            "scene_wall_with_negative_stiction_velocity_set",
            format!("{SCENE}\n[[objects]]\nkind = \"wall\"\npoint = [0.5, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nsize = [1.0, 1.0]\n"),
            &["--set", "objects.0.stiction_velocity=-1e-3"],
            &["s.toml", "objects.0.stiction_velocity", "expected a number > 0"],
        ),
        scene_case(
            "scene_spring_plate_with_dissipation",
            format!("{SCENE}\n[[objects]]\nkind = \"wall\"\npoint = [0.5, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nsize = [1.0, 1.0]\nstiffness = 100.0\ndissipation = 1.0\n"),
            &[],
            &["s.toml", "objects.0.dissipation", "rigid wall", "spring-mounted"],
        ),
        scene_case(
            "scene_cube_velocity_nan",
            format!("{SCENE}\n[[objects]]\nkind = \"cube\"\ncenter = [0.5, 0.0, 0.1]\nvelocity = [0.1, nan, 0.0]\nsize = 0.1\nmass = 0.2\n"),
            &[],
            &["objects.0.velocity.1", "finite", "nan"],
        ),
        scene_case(
            "scene_cube_velocity_of_1e300_m_per_s",
            format!("{SCENE}\n[[objects]]\nkind = \"cube\"\ncenter = [0.5, 0.0, 0.1]\nvelocity = [1e300, 0.0, 0.0]\nsize = 0.1\nmass = 0.2\n"),
            &[],
            &["objects.0.velocity.0", "within", "m/s"],
        ),
        scene_case(
            "scene_cube_angular_velocity_inf",
            format!("{SCENE}\n[[objects]]\nkind = \"cube\"\ncenter = [0.5, 0.0, 0.1]\nangular_velocity = [0.0, 0.0, -inf]\nsize = 0.1\nmass = 0.2\n"),
            &[],
            &["objects.0.angular_velocity.2", "finite", "-inf"],
        ),
        scene_case(
            "scene_cube_velocity_of_two_numbers",
            format!("{SCENE}\n[[objects]]\nkind = \"cube\"\ncenter = [0.5, 0.0, 0.1]\nvelocity = [0.1, 0.0]\nsize = 0.1\nmass = 0.2\n"),
            &[],
            &["objects.0.velocity"],
        ),
        scene_case(
            "scene_cube_spin_set_to_1e5",
            format!("{SCENE}\n[[objects]]\nkind = \"cube\"\ncenter = [0.5, 0.0, 0.1]\nsize = 0.1\nmass = 0.2\n"),
            &["--set", "objects.0.angular_velocity=[0.0, 1e5, 0.0]"],
            &["objects.0.angular_velocity.1", "within", "rad/s"],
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
        // --- command-line syntax: clap's errors as one line naming the argument ---
        case(
            "sweep_jobs_minus_one",
            vec![("scenes/s.toml", SCENE.into())],
            &["sweep", "scenes/s.toml", "--vary", "plant.dt=0.001", "--jobs", "-1"],
            &["--jobs", "-1"],
        ),
        case(
            "sweep_jobs_two_to_the_64",
            vec![("scenes/s.toml", SCENE.into())],
            &["sweep", "scenes/s.toml", "--vary", "plant.dt=0.001", "--jobs", "18446744073709551616"],
            &["--jobs", "18446744073709551616"],
        ),
        case(
            "sweep_shard_minus_one",
            vec![("scenes/s.toml", SCENE.into())],
            &["sweep", "scenes/s.toml", "--vary", "plant.dt=0.001", "--shard", "-1/2", "--csv", "p.csv"],
            &["--shard", "-1/2"],
        ),
        case(
            "sweep_shard_part_on_a_device",
            vec![("scenes/s.toml", SCENE.into())],
            &["sweep", "scenes/s.toml", "--vary", "plant.dt=0.001", "--shard", "0/2", "--csv", "/dev/null"],
            &["--csv /dev/null", "regular file", "/dev/null.json"],
        ),
        case(
            "sweep_shard_sidecar_is_a_folder",
            vec![("scenes/s.toml", SCENE.into())],
            &["sweep", "scenes/s.toml", "--vary", "plant.dt=0.001", "--shard", "0/2", "--csv", "p.csv"],
            &["--csv p.csv.json", "directory"],
        )
        .setup(|root| std::fs::create_dir(root.join("p.csv.json")).unwrap()),
        case(
            "sweep_shard_without_csv",
            vec![("scenes/s.toml", SCENE.into())],
            &["sweep", "scenes/s.toml", "--vary", "plant.dt=0.001", "--shard", "0/2"],
            &["--csv"],
        ),
        case(
            "ik_rpy_with_quat",
            vec![],
            &["ik", "urdf/planar2.urdf", "--x", "1,0,0", "--rpy", "0,0,0", "--quat", "1,0,0,0"],
            &["--rpy", "--quat"],
        ),
        case("model_without_q", vec![], &["model", "urdf/planar2.urdf"], &["--q"]),
        scene_case("run_unknown_flag", SCENE.into(), &["--bogus"], &["--bogus"]),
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
        // --- stability maps ---
        case(
            "stability_key_that_does_not_exist",
            vec![("scenes/s.toml", SCENE.into())],
            &["stability", "scenes/s.toml", "--vary", "controller.bogus=1:2:3", "--vary", "plant.dt=0.001:0.002:2", "--out", "map"],
            &["controller.bogus", "stability cell 1 of 6"],
        ),
        case(
            "stability_more_than_1e5_cells",
            vec![("scenes/s.toml", SCENE.into())],
            &["stability", "scenes/s.toml", "--vary", "controller.kp.0=1:2:1000", "--vary", "controller.kd.0=1:2:101", "--out", "map"],
            &["--vary", "at most 100000 cells"],
        ),
        case(
            "stability_scene_without_an_equilibrium",
            vec![(
                "scenes/s.toml",
                format!("{SCENE}\n[reference]\nkind = \"sine\"\ncenter = [0.5, -1.0]\namplitude = [0.1, 0.1]\nomega = 5.0\n"),
            )],
            &["stability", "scenes/s.toml", "--vary", "controller.kp.0=40:60:2", "--vary", "controller.kd.0=4:6:2", "--out", "map"],
            &["stability cell 1 of 4", "equilibrium"],
        ),
        case(
            "stability_one_axis",
            vec![("scenes/s.toml", SCENE.into())],
            &["stability", "scenes/s.toml", "--vary", "controller.kp.0=1:2:3", "--out", "map"],
            &["--vary", "exactly two"],
        ),
        case(
            "stability_axis_without_a_count",
            vec![("scenes/s.toml", SCENE.into())],
            &["stability", "scenes/s.toml", "--vary", "controller.kp.0=1:2", "--vary", "controller.kd.0=1:2:2", "--out", "map"],
            &["--vary controller.kp.0=1:2", "LO:HI:N"],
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
        case(
            "linearize_a_moving_reference",
            vec![(
                "scenes/s.toml",
                format!("{SCENE}\n[reference]\nkind = \"sine\"\ncenter = [0.5, -1.0]\namplitude = [0.1, 0.1]\nomega = 5.0\n"),
            )],
            &["linearize", "scenes/s.toml", "--json"],
            &["reference", "no equilibrium", "moves"],
        ),
        case(
            "linearize_a_loop_without_a_rest_state",
            // A constant torque on the first joint, far above what gravity can hold, turns the arm for ever.
            vec![(
                "scenes/s.toml",
                scene_with(
                    "kind = \"pd\"\nkp = [50.0, 50.0]\nkd = [5.0, 5.0]",
                    "kind = \"torque\"\n[controller.torque]\ntau = [1000.0, 0.0]",
                ),
            )],
            &["linearize", "scenes/s.toml"],
            &["reference", "no equilibrium"],
        ),
        case(
            "linearize_a_rigid_wall",
            vec![(
                "scenes/s.toml",
                format!("{SCENE}\n[[objects]]\nkind = \"wall\"\npoint = [0.5, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nsize = [1.0, 1.0]\n"),
            )],
            &["linearize", "scenes/s.toml"],
            &["objects.0", "spring-mounted", "rigid wall"],
        ),
        case(
            "linearize_a_time_beyond_the_run",
            vec![("scenes/s.toml", SCENE.into())],
            &["linearize", "scenes/s.toml", "--t", "5"],
            &["--t", "0 to 0.05 s"],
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
        if let Some(setup) = &c.setup {
            setup(root);
        }
        let before = listing(root);
        let out = output_within(
            Command::new(exe)
                .args(&c.args)
                .current_dir(root)
                .env("RUST_BACKTRACE", "1"),
            LIMIT,
        );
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

// ---------------------------------------------------------------------------------------------
// The faults a real user hits: meshes, special files, nesting, output paths, merges.

/// The longest a case may take before the harness kills it (a hang is a failure, not a stuck
/// test run).
const LIMIT: Duration = Duration::from_secs(120);

/// Runs `cmd` with its output captured; kills it and fails after `limit`.
fn output_within(cmd: &mut Command, limit: Duration) -> Output {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let out_reader = std::thread::spawn(move || {
        let mut b = Vec::new();
        let _ = out.read_to_end(&mut b);
        b
    });
    let err_reader = std::thread::spawn(move || {
        let mut b = Vec::new();
        let _ = err.read_to_end(&mut b);
        b
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{cmd:?} still running after {limit:?}: killed");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    Output {
        status,
        stdout: out_reader.join().unwrap(),
        stderr: err_reader.join().unwrap(),
    }
}

/// A binary STL tetrahedron of edge 0.1 m whose header claims `claimed` triangles.
fn tetra_stl(claimed: u32) -> Vec<u8> {
    let v = [
        [0.0f32, 0.0, 0.0],
        [0.1, 0.0, 0.0],
        [0.0, 0.1, 0.0],
        [0.0, 0.0, 0.1],
    ];
    let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    armlab::testing::binary_stl(b"", claimed, &faces.map(|f| f.map(|i| v[i])))
}

fn tetra_dae() -> String {
    std::fs::read_to_string(crate_path("tests/data/tetra.dae")).unwrap()
}

/// planar2.urdf with link1's collision cylinder replaced by the mesh `urdf/meshes/NAME`.
fn urdf_with_collision_mesh(name: &str) -> String {
    urdf_with(
        r#"<collision>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="1.0"/></geometry>"#,
        &format!(
            r#"<collision>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><mesh filename="meshes/{name}"/></geometry>"#
        ),
    )
}

/// planar2.urdf with link1's visual cylinder replaced by the mesh `urdf/meshes/NAME`.
fn urdf_with_visual_mesh(name: &str) -> String {
    urdf_with(
        r#"<visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="1.0"/></geometry>"#,
        &format!(
            r#"<visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><mesh filename="meshes/{name}"/></geometry>"#
        ),
    )
}

/// `armlab run scenes/s.toml` on rapier with link1's collision geometry the mesh file `name`
/// holding `bytes`.
fn collision_mesh_case(
    name: &'static str,
    file: &'static str,
    bytes: impl Fn() -> Vec<u8> + 'static,
    expect: &[&'static str],
) -> Case {
    case(
        name,
        vec![
            ("urdf/planar2.urdf", urdf_with_collision_mesh(file)),
            (
                "scenes/s.toml",
                scene_with(r#"kind = "analytic""#, r#"kind = "rapier""#),
            ),
        ],
        &["run", "scenes/s.toml"],
        expect,
    )
    .setup(move |root| {
        std::fs::create_dir_all(root.join("urdf/meshes")).unwrap();
        std::fs::write(root.join("urdf/meshes").join(file), bytes()).unwrap();
    })
}

/// `tetra.dae` with `depth` levels of `<extra>` inside its root element.
fn deep_dae(depth: usize) -> String {
    let dae = tetra_dae();
    let at = dae.find("<asset>").unwrap();
    format!(
        "{}{}{}{}",
        &dae[..at],
        "<extra>".repeat(depth),
        "</extra>".repeat(depth),
        &dae[at..]
    )
}

/// Runs a sweep of two shards in `root` (parts `p0.csv`, `p1.csv` with their sidecars).
fn write_shards(root: &Path) {
    std::fs::write(root.join("scenes/s.toml"), SCENE).unwrap();
    for k in 0..2 {
        let out = Command::new(env!("CARGO_BIN_EXE_armlab"))
            .args([
                "sweep",
                "scenes/s.toml",
                "--vary",
                "controller.kp=[40,40],[50,50],[60,60]",
                "--shard",
                &format!("{k}/2"),
                "--csv",
                &format!("p{k}.csv"),
            ])
            .current_dir(root)
            .output()
            .unwrap();
        assert!(out.status.success(), "{out:?}");
    }
}

fn merge_case(name: &'static str, out: &str, expect: &[&'static str]) -> Case {
    case(
        name,
        vec![],
        &["sweep", "--merge", "p0.csv", "p1.csv", "--csv", out],
        expect,
    )
    .setup(write_shards)
}

fn fault_cases() -> Vec<Case> {
    let index_out_of_range = || {
        tetra_dae()
            .replacen("<p>0 2 1", "<p>0 1 99999", 1)
            .into_bytes()
    };
    vec![
        // --- collision meshes the engine needs and cannot build (item: dropped silently before) ---
        collision_mesh_case(
            "collision_stl_that_is_not_an_stl",
            "link1.stl",
            || b"this is not a mesh".to_vec(),
            &["robot.urdf", "link 'link1'", "link1.stl", "collision mesh"],
        ),
        collision_mesh_case(
            "collision_stl_header_claims_4e9_triangles",
            "link1.stl",
            || tetra_stl(4_000_000_000),
            &["link1.stl", "4000000000 triangles"],
        ),
        collision_mesh_case(
            "collision_stl_cut_at_a_triangle_boundary",
            "link1.stl",
            || {
                let b = tetra_stl(4);
                b[..b.len() - 50].to_vec()
            },
            &["link1.stl", "claims 4 triangles"],
        ),
        case(
            "collision_stl_over_the_size_bound",
            vec![
                ("urdf/planar2.urdf", urdf_with_collision_mesh("link1.stl")),
                (
                    "scenes/s.toml",
                    scene_with(r#"kind = "analytic""#, r#"kind = "rapier""#),
                ),
            ],
            &["run", "scenes/s.toml"],
            &["link1.stl", "268435457 bytes"],
        )
        .setup(|root| {
            std::fs::create_dir_all(root.join("urdf/meshes")).unwrap();
            // Sparse: 256 MiB + 1 of holes costs no disk.
            let f = std::fs::File::create(root.join("urdf/meshes/link1.stl")).unwrap();
            f.set_len((256 << 20) + 1).unwrap();
        }),
        collision_mesh_case(
            "collision_dae_truncated",
            "link1.dae",
            || {
                let dae = tetra_dae();
                dae.as_bytes()[..dae.len() / 2].to_vec()
            },
            &["link1.dae", "collision mesh"],
        ),
        collision_mesh_case(
            "collision_dae_index_out_of_range",
            "link1.dae",
            index_out_of_range,
            &["link1.dae", "collision mesh"],
        ),
        collision_mesh_case(
            "collision_dae_count_of_4e9",
            "link1.dae",
            || {
                tetra_dae()
                    .replacen(r#"count="12""#, r#"count="4000000000""#, 1)
                    .into_bytes()
            },
            &["link1.dae", "count=\"4000000000\""],
        ),
        collision_mesh_case(
            "collision_dae_triangle_count_of_4e9",
            "link1.dae",
            || {
                tetra_dae()
                    .replacen(r#"count="4">"#, r#"count="4000000000">"#, 1)
                    .into_bytes()
            },
            &["link1.dae", "count=\"4000000000\""],
        ),
        collision_mesh_case(
            "collision_dae_name_array_in_a_geometry",
            "link1.dae",
            || {
                let dae = tetra_dae();
                let from = dae.find("<float_array").unwrap();
                let to = dae.find("</float_array>").unwrap() + "</float_array>".len();
                format!(
                    "{}<Name_array id=\"tetra-positions-array\" count=\"2\">a b</Name_array>{}",
                    &dae[..from],
                    &dae[to..]
                )
                .into_bytes()
            },
            &["link1.dae", "Name_array"],
        ),
        collision_mesh_case(
            "collision_dae_nested_30000_deep",
            "link1.dae",
            || deep_dae(30_000).into_bytes(),
            &["link1.dae", "nested"],
        ),
        collision_mesh_case(
            "collision_obj_index_out_of_range",
            "link1.obj",
            || b"v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 2 3\nf 1 2 99999\n".to_vec(),
            &["link1.obj", "collision mesh"],
        ),
        collision_mesh_case(
            "collision_obj_without_triangles",
            "link1.obj",
            || b"v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\n".to_vec(),
            &["link1.obj", "collision mesh"],
        ),
        // --- nesting depth of XML ---
        urdf_case(
            "urdf_nested_30000_levels_in_a_link",
            urdf_with(
                r#"<link name="link1">"#,
                &format!(
                    "<link name=\"link1\">{}{}",
                    "<a>".repeat(30_000),
                    "</a>".repeat(30_000)
                ),
            ),
            &["bad.urdf", "nested 30002 deep", "at most 200"],
        ),
        // --- special files and folders as inputs ---
        case(
            "model_urdf_is_a_character_device",
            vec![],
            &["model", "/dev/zero", "--q", "0"],
            &["/dev/zero", "character device"],
        ),
        case(
            "run_scene_is_a_character_device",
            vec![],
            &["run", "/dev/zero"],
            &["/dev/zero", "character device"],
        ),
        case(
            "model_urdf_is_a_folder",
            vec![],
            &["model", "urdf", "--q", "0,0"],
            &["urdf", "folder"],
        ),
        scene_case(
            "scene_urdf_is_a_folder",
            scene_with("../urdf/planar2.urdf", "../urdf"),
            &[],
            &["robot.urdf", "folder"],
        ),
        scene_case(
            "scene_urdf_is_a_symlink_loop",
            scene_with("../urdf/planar2.urdf", "../urdf/loop.urdf"),
            &[],
            &["robot.urdf", "symlink loop"],
        )
        .setup(|root| {
            std::os::unix::fs::symlink("loop.urdf", root.join("urdf/loop.urdf")).unwrap()
        }),
        // --- output paths, all checked before the run ---
        scene_case(
            "csv_with_a_trailing_slash",
            SCENE.into(),
            &["--csv", "out.csv/"],
            &["--csv", "out.csv/", "ends in '/'"],
        ),
        scene_case(
            "rrd_with_a_trailing_slash",
            SCENE.into(),
            &["--rrd", "out.rrd/"],
            &["--rrd", "ends in '/'"],
        ),
        scene_case(
            "csv_in_a_folder_that_is_a_file",
            SCENE.into(),
            &["--csv", "scenes/s.toml/out.csv"],
            &["--csv", "scenes/s.toml is a file"],
        ),
        {
            let long: &'static str = Box::leak(format!("{}.csv", "n".repeat(252)).into_boxed_str());
            scene_case(
                "csv_name_over_name_max",
                SCENE.into(),
                &["--csv", long],
                &["--csv", "256 bytes"],
            )
        },
        case(
            "sweep_csv_with_a_trailing_slash",
            vec![("scenes/s.toml", SCENE.into())],
            &[
                "sweep",
                "scenes/s.toml",
                "--vary",
                "plant.dt=0.001",
                "--csv",
                "out.csv/",
            ],
            &["--csv", "ends in '/'"],
        ),
        case(
            "compare_rrd_with_a_trailing_slash",
            vec![("scenes/s.toml", SCENE.into())],
            &["compare", "scenes/s.toml", "--rrd", "out.rrd/"],
            &["--rrd", "ends in '/'"],
        ),
        case(
            "compare_rrd_overwrites_the_urdf",
            vec![("scenes/s.toml", SCENE.into())],
            &["compare", "scenes/s.toml", "--rrd", "urdf/planar2.urdf"],
            &["--rrd", "input"],
        ),
        case(
            "report_scene_is_a_fifo_that_never_ends",
            vec![],
            &["report", "--quick", "--scenes", "scenes", "--out", "r"],
            &["scenes/endless.toml", "more than"],
        )
        .setup(|root| {
            // A FIFO that no one writes to would block the open: feed it without end.
            let fifo = root.join("scenes/endless.toml");
            mkfifo(&fifo);
            std::thread::spawn(move || {
                if let Ok(mut f) = std::fs::OpenOptions::new().write(true).open(fifo) {
                    let block = vec![b'#'; 1 << 16];
                    while f.write_all(&block).is_ok() {}
                }
            });
        }),
        // --- merges that would lose or corrupt rows ---
        merge_case(
            "merge_output_is_one_of_the_parts",
            "p0.csv",
            &["--csv p0.csv", "input of the merge"],
        ),
        merge_case(
            "merge_output_is_a_sidecar",
            "p1.csv.json",
            &["--csv p1.csv.json", "input of the merge"],
        ),
        merge_case(
            "merge_part_cut_inside_its_last_number",
            "all.csv",
            &["p1.csv", "cut short or edited"],
        )
        .setup(|root| {
            write_shards(root);
            let p = root.join("p1.csv");
            let mut b = std::fs::read(&p).unwrap();
            // The newline and the last digit of the last row.
            b.truncate(b.len() - 2);
            std::fs::write(&p, b).unwrap();
        }),
        merge_case(
            "merge_part_with_an_edited_varied_value",
            "all.csv",
            &["p0.csv", "cut short or edited"],
        )
        .setup(|root| {
            write_shards(root);
            let p = root.join("p0.csv");
            let text = std::fs::read_to_string(&p).unwrap();
            assert!(text.contains("[60,60]"), "{text}");
            std::fs::write(&p, text.replace("[60,60]", "[70,70]")).unwrap();
        }),
        merge_case(
            "merge_sidecar_with_edited_combinations",
            "all.csv",
            &["p1.csv", "combinations: 4 against 3"],
        )
        .setup(|root| {
            write_shards(root);
            let p = root.join("p1.csv.json");
            let text = std::fs::read_to_string(&p).unwrap();
            assert!(text.contains("\"combinations\": 3"), "{text}");
            std::fs::write(
                &p,
                text.replace("\"combinations\": 3", "\"combinations\": 4"),
            )
            .unwrap();
        }),
    ]
}

/// A fresh folder with `urdf/planar2.urdf` and `scenes/s.toml` (the given scene text).
fn folder(scene: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("urdf")).unwrap();
    std::fs::create_dir_all(dir.path().join("scenes")).unwrap();
    std::fs::write(dir.path().join("urdf/planar2.urdf"), planar2()).unwrap();
    std::fs::write(dir.path().join("scenes/s.toml"), scene).unwrap();
    dir
}

fn armlab(root: &Path, args: &[&str]) -> Output {
    output_within(
        Command::new(env!("CARGO_BIN_EXE_armlab"))
            .args(args)
            .current_dir(root)
            .env("RUST_BACKTRACE", "1"),
        LIMIT,
    )
}

fn stderr_of(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// One line on stderr holding every word, and no panic.
fn assert_one_line(name: &str, out: &Output, words: &[&str]) {
    let e = stderr_of(out);
    assert_eq!(
        e.lines().count(),
        1,
        "{name}: expected one line on stderr, got: {e}"
    );
    assert!(!e.contains("panicked"), "{name}: a panic: {e}");
    for w in words {
        assert!(
            e.contains(w),
            "{name}: the message does not name {w:?}: {e}"
        );
    }
}

fn is_root() -> bool {
    // SAFETY: geteuid has no preconditions.
    unsafe { libc::geteuid() == 0 }
}

fn file_type(p: &Path) -> std::fs::FileType {
    std::fs::symlink_metadata(p).unwrap().file_type()
}

#[test]
fn device_outputs_are_written_in_place_and_never_replaced() {
    use std::os::unix::fs::FileTypeExt;
    if !is_root() {
        eprintln!("skipped: writing to /dev/null, /dev/full and /dev/stdout is tested as root only (a failure there would replace device nodes)");
        return;
    }
    let dir = folder(SCENE);
    let root = dir.path();
    let before = listing(root);
    // /dev/null: a character device, written in place, exit 0.
    for flag in ["--csv", "--rrd"] {
        let out = armlab(root, &["run", "scenes/s.toml", flag, "/dev/null"]);
        assert!(out.status.success(), "{flag}: {out:?}");
    }
    assert!(file_type(Path::new("/dev/null")).is_char_device());
    // /dev/full: the write error is an error naming the path (exit 1), the device stays.
    let out = armlab(root, &["run", "scenes/s.toml", "--csv", "/dev/full"]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    assert_one_line(
        "csv_to_dev_full",
        &out,
        &["--csv /dev/full", "No space left"],
    );
    assert!(file_type(Path::new("/dev/full")).is_char_device());
    let out = armlab(
        root,
        &[
            "sweep",
            "scenes/s.toml",
            "--vary",
            "plant.dt=0.001",
            "--csv",
            "/dev/full",
        ],
    );
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let e = stderr_of(&out);
    let last = e.lines().last().unwrap_or("");
    assert!(
        last.contains("--csv /dev/full") && last.contains("No space left"),
        "{e}"
    );
    assert!(file_type(Path::new("/dev/full")).is_char_device());
    // /dev/stdout: the symlink stays a symlink and the CSV arrives on stdout.
    let out = armlab(
        root,
        &[
            "sweep",
            "scenes/s.toml",
            "--vary",
            "plant.dt=0.001,0.002",
            "--csv",
            "/dev/stdout",
        ],
    );
    assert!(out.status.success(), "{out:?}");
    assert!(file_type(Path::new("/dev/stdout")).is_symlink());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("index,plant.dt,plant,status"), "{stdout}");
    assert_eq!(listing(root), before, "files left behind");
}

#[test]
fn a_symlinked_output_replaces_its_target_and_keeps_the_link() {
    let dir = folder(SCENE);
    let root = dir.path();
    std::fs::create_dir(root.join("real")).unwrap();
    std::fs::write(root.join("real/out.csv"), "old").unwrap();
    std::os::unix::fs::symlink("real/out.csv", root.join("out.csv")).unwrap();
    // A dangling link names the file to create.
    std::os::unix::fs::symlink("real/new.csv", root.join("new.csv")).unwrap();
    let before = listing(root);
    for link in ["out.csv", "new.csv"] {
        let out = armlab(root, &["run", "scenes/s.toml", "--csv", link]);
        assert!(out.status.success(), "{link}: {out:?}");
        assert!(
            file_type(&root.join(link)).is_symlink(),
            "{link} was replaced"
        );
    }
    let text = std::fs::read_to_string(root.join("real/out.csv")).unwrap();
    assert!(text.starts_with("t,q0,q1"), "{text}");
    assert!(root.join("real/new.csv").is_file());
    let mut expected = before;
    expected.insert("real/new.csv".into());
    assert_eq!(listing(root), expected);
}

fn mkfifo(p: &Path) {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(p.as_os_str().as_bytes()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(
        unsafe { libc::mkfifo(c.as_ptr(), 0o644) },
        0,
        "mkfifo {p:?}"
    );
}

#[test]
fn a_fifo_output_is_written_in_place() {
    use std::os::unix::fs::FileTypeExt;
    let dir = folder(SCENE);
    let root = dir.path();
    let fifo = root.join("out.csv");
    mkfifo(&fifo);
    let before = listing(root);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let out = armlab(root, &["run", "scenes/s.toml", "--csv", "out.csv"]);
    assert!(out.status.success(), "{out:?}");
    let text = reader.join().unwrap();
    assert!(
        text.starts_with("t,q0,q1") && text.lines().count() == 52,
        "{text}"
    );
    assert!(file_type(&fifo).is_fifo());
    assert_eq!(listing(root), before);
}

#[test]
fn an_endless_fifo_input_is_read_within_the_bound() {
    let dir = folder(SCENE);
    let root = dir.path();
    let fifo = root.join("endless.urdf");
    mkfifo(&fifo);
    let before = listing(root);
    let writer = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let mut f = std::fs::OpenOptions::new().write(true).open(fifo).unwrap();
            let block = vec![b' '; 1 << 16];
            // Until the reader gives up (EPIPE: Rust ignores SIGPIPE).
            while f.write_all(&block).is_ok() {}
        })
    };
    let out = armlab(root, &["model", "endless.urdf", "--q", "0"]);
    writer.join().unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert_one_line(
        "endless_fifo",
        &out,
        &["endless.urdf", "more than 268435456 bytes"],
    );
    assert_eq!(listing(root), before);
}

#[test]
fn a_closed_stdout_exits_141_after_the_files_are_written() {
    let dir = folder(SCENE);
    let root = dir.path();
    let commands: [&[&str]; 4] = [
        &[
            "sweep",
            "scenes/s.toml",
            "--vary",
            "plant.dt=0.001,0.002",
            "--csv",
            "sweep.csv",
        ],
        &["run", "scenes/s.toml", "--csv", "run.csv"],
        &["compare", "scenes/s.toml"],
        &["model", "urdf/planar2.urdf", "--q", "0,0"],
    ];
    for args in commands {
        // The reader is gone before armlab starts: its first write finds the pipe closed (a
        // reader closed after the spawn would race a fast command's write into the buffer).
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let mut child = Command::new(env!("CARGO_BIN_EXE_armlab"))
            .args(args)
            .current_dir(root)
            .stdout(writer)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut stderr = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut stderr)
            .unwrap();
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(141), "{args:?}: {stderr}");
        assert!(stderr.is_empty(), "{args:?}: {stderr}");
    }
    let csv = std::fs::read_to_string(root.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert_eq!(
        std::fs::read_to_string(root.join("run.csv"))
            .unwrap()
            .lines()
            .count(),
        52
    );
    let mut expected: BTreeSet<String> = ["scenes", "scenes/s.toml", "urdf", "urdf/planar2.urdf"]
        .map(String::from)
        .into();
    expected.extend(["sweep.csv", "run.csv"].map(String::from));
    assert_eq!(listing(root), expected);
}

#[test]
fn stdout_on_a_full_device_is_an_error_naming_stdout() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        eprintln!("skipped: /dev/full cannot be opened for writing here");
        return;
    };
    let dir = folder(SCENE);
    let root = dir.path();
    let out = Command::new(env!("CARGO_BIN_EXE_armlab"))
        .args(["model", "urdf/planar2.urdf", "--q", "0,0"])
        .current_dir(root)
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    assert_one_line("stdout_full", &out, &["stdout", "No space left"]);
}

#[test]
fn a_recording_on_a_full_file_system_says_so() {
    if !is_root() {
        eprintln!("skipped: mounting a small tmpfs needs root");
        return;
    }
    let dir = folder(&SCENE.replace("duration = 0.05", "duration = 20.0"));
    let root = dir.path();
    let small = root.join("small");
    std::fs::create_dir(&small).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
        .arg(&small)
        .output()
        .is_ok_and(|o| o.status.success());
    if !mounted {
        eprintln!("skipped: cannot mount a tmpfs here (no CAP_SYS_ADMIN)");
        return;
    }
    let out = armlab(root, &["run", "scenes/s.toml", "--rrd", "small/out.rrd"]);
    let listed = std::fs::read_dir(&small).unwrap().count();
    let _ = Command::new("umount").arg(&small).status();
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    assert_one_line(
        "rrd_on_a_full_tmpfs",
        &out,
        &["small/out.rrd", "no space left on device"],
    );
    assert_eq!(
        listed, 0,
        "a temporary file was left on the full file system"
    );
}

#[test]
fn long_legal_file_names_are_written() {
    let dir = folder(SCENE);
    let root = dir.path();
    for len in [241usize, 250, 255] {
        let name = format!("{}.csv", "n".repeat(len - 4));
        let out = armlab(root, &["run", "scenes/s.toml", "--csv", &name]);
        assert!(out.status.success(), "{len}: {out:?}");
        assert!(root.join(&name).is_file());
    }
    assert_eq!(listing(root).len(), 4 + 3, "{:?}", listing(root));
}

#[test]
fn a_visual_mesh_that_cannot_be_read_is_one_note_and_no_crash() {
    let dir = folder(SCENE);
    let root = dir.path();
    std::fs::write(
        root.join("urdf/planar2.urdf"),
        urdf_with_visual_mesh("link1.dae"),
    )
    .unwrap();
    std::fs::create_dir(root.join("urdf/meshes")).unwrap();
    std::fs::write(
        root.join("urdf/meshes/link1.dae"),
        tetra_dae().replacen("<p>0 2 1", "<p>0 1 99999", 1),
    )
    .unwrap();
    let out = armlab(root, &["run", "scenes/s.toml", "--rrd", "out.rrd"]);
    assert!(out.status.success(), "{out:?}");
    // One note naming the file, and no panic: the viewer draws the link's collision geometry.
    let e = stderr_of(&out);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.contains("link1.dae") && !e.contains("panicked"), "{e}");
    assert!(std::fs::metadata(root.join("out.rrd")).unwrap().len() > 0);
}

#[test]
fn a_part_whose_sidecar_predates_the_checksum_merges_with_one_warning() {
    let dir = folder(SCENE);
    let root = dir.path();
    write_shards(root);
    let p = root.join("p1.csv.json");
    let mut side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    side.as_object_mut().unwrap().remove("csv");
    std::fs::write(&p, serde_json::to_string_pretty(&side).unwrap()).unwrap();
    let out = armlab(
        root,
        &["sweep", "--merge", "p0.csv", "p1.csv", "--csv", "all.csv"],
    );
    assert!(out.status.success(), "{out:?}");
    let e = stderr_of(&out);
    assert_eq!(
        e.lines()
            .filter(|l| l.contains("p1.csv") && l.contains("no checksum"))
            .count(),
        1,
        "{e}"
    );
    assert_eq!(
        std::fs::read_to_string(root.join("all.csv"))
            .unwrap()
            .lines()
            .count(),
        4
    );
}

// ---------------------------------------------------------------------------------------------
// SIGINT and SIGTERM.

/// A run long enough to be interrupted (1e7 steps), with a cheap law.
fn long_scene() -> String {
    SCENE
        .replace("dt = 0.001", "dt = 0.01")
        .replace("duration = 0.05", "duration = 100000.0")
}

fn send(child: &std::process::Child, signal: i32) {
    // SAFETY: kill(2) on our own child's pid.
    assert_eq!(unsafe { libc::kill(child.id() as i32, signal) }, 0);
}

/// Waits until a `.partial` file in `dir` holds at least `bytes`.
fn wait_for_partial(dir: &Path, bytes: u64) {
    let start = Instant::now();
    loop {
        let grown = std::fs::read_dir(dir).unwrap().any(|e| {
            let e = e.unwrap();
            e.file_name().to_string_lossy().ends_with(".partial")
                && e.metadata().is_ok_and(|m| m.len() >= bytes)
        });
        if grown {
            return;
        }
        assert!(start.elapsed() < LIMIT, "no temporary file grew in {dir:?}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Spawns armlab in `root`, waits for `ready`, sends `signal`, and returns its output.
fn interrupted(root: &Path, args: &[&str], signal: i32, ready: impl Fn()) -> Output {
    let child = Command::new(env!("CARGO_BIN_EXE_armlab"))
        .args(args)
        .current_dir(root)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    ready();
    send(&child, signal);
    let start = Instant::now();
    let out = child.wait_with_output().unwrap();
    assert!(
        start.elapsed() < Duration::from_secs(10),
        "took {:?} to stop",
        start.elapsed()
    );
    out
}

/// The CSV at `path` parses, every row has the header's width and numbers, and `t` runs
/// 0, dt, 2 dt, ... without a gap: exactly the complete rows.
fn assert_complete_rows(path: &Path, dt: f64) -> usize {
    let mut reader = csv::Reader::from_path(path).unwrap();
    let width = reader.headers().unwrap().len();
    let mut rows = 0;
    for (k, rec) in reader.records().enumerate() {
        let rec = rec.unwrap_or_else(|e| panic!("row {k}: {e}"));
        assert_eq!(rec.len(), width, "row {k}");
        for v in rec.iter() {
            v.parse::<f64>()
                .unwrap_or_else(|_| panic!("row {k}: {v:?} is not a number"));
        }
        let t: f64 = rec[0].parse().unwrap();
        assert_eq!(t, k as f64 * dt, "row {k}");
        rows += 1;
    }
    rows
}

fn no_partial_left(root: &Path) {
    let left: Vec<String> = listing(root)
        .into_iter()
        .filter(|f| f.contains(".partial"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
}

fn run_interrupted_by(signal: i32, code: i32, name: &str) {
    let dir = folder(&long_scene());
    let root = dir.path();
    let out = interrupted(
        root,
        &[
            "run",
            "scenes/s.toml",
            "--csv",
            "out.csv",
            "--rrd",
            "out.rrd",
            "--json",
        ],
        signal,
        || wait_for_partial(root, 100_000),
    );
    assert_eq!(out.status.code(), Some(code), "{out:?}");
    assert_one_line(name, &out, &[name, "kept", "out.csv", "out.rrd"]);
    let rows = assert_complete_rows(&root.join("out.csv"), 0.01);
    assert!(rows > 100, "{rows} rows");
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["status"], "interrupted", "{summary}");
    assert_eq!(summary["steps"], rows, "{summary}");
    assert!(summary["stopped_at"].as_f64().is_some(), "{summary}");
    assert!(std::fs::metadata(root.join("out.rrd")).unwrap().len() > 0);
    no_partial_left(root);
    let expected: BTreeSet<String> = [
        "scenes",
        "scenes/s.toml",
        "urdf",
        "urdf/planar2.urdf",
        "out.csv",
        "out.rrd",
    ]
    .map(String::from)
    .into();
    assert_eq!(listing(root), expected);
}

#[test]
fn sigint_keeps_every_complete_row_and_closes_the_recording() {
    run_interrupted_by(libc::SIGINT, 130, "SIGINT");
}

#[test]
fn sigterm_keeps_every_complete_row_and_closes_the_recording() {
    run_interrupted_by(libc::SIGTERM, 143, "SIGTERM");
}

#[test]
fn an_interrupted_sweep_writes_every_combination_with_the_finished_rows() {
    let dir = folder(&long_scene());
    let root = dir.path();
    // Combination 0 is short and finishes; the long ones are interrupted or never start.
    let out = interrupted(
        root,
        &[
            "sweep",
            "scenes/s.toml",
            "--vary",
            "plant.duration=0.05,100000,100000,100000",
            "--jobs",
            "1",
            "--csv",
            "sweep.csv",
        ],
        libc::SIGINT,
        || std::thread::sleep(Duration::from_millis(1500)),
    );
    assert_eq!(out.status.code(), Some(130), "{out:?}");
    assert_one_line("sweep_sigint", &out, &["SIGINT", "not run", "sweep.csv"]);
    let mut reader = csv::Reader::from_path(root.join("sweep.csv")).unwrap();
    let header = reader.headers().unwrap().clone();
    let status = header.iter().position(|h| h == "status").unwrap();
    let statuses: Vec<String> = reader
        .records()
        .map(|r| r.unwrap()[status].to_string())
        .collect();
    assert_eq!(statuses.len(), 4, "{statuses:?}");
    assert_eq!(statuses[0], "completed", "{statuses:?}");
    assert_eq!(
        statuses.iter().filter(|s| *s == "interrupted").count(),
        1,
        "{statuses:?}"
    );
    assert_eq!(
        statuses.iter().filter(|s| *s == "not_run").count(),
        2,
        "{statuses:?}"
    );
    no_partial_left(root);
}

#[test]
fn an_interrupted_report_leaves_the_previous_one_intact() {
    let dir = folder(&long_scene());
    let root = dir.path();
    std::fs::create_dir(root.join("r")).unwrap();
    std::fs::write(root.join("r/report.md"), "the previous report\n").unwrap();
    let before = listing(root);
    let urdf = crate_path("urdf");
    let out = interrupted(
        root,
        &[
            "report",
            "--plant",
            "analytic",
            "--scenes",
            "scenes",
            "--urdf",
            urdf.to_str().unwrap(),
            "--out",
            "r",
            "--jobs",
            "1",
        ],
        libc::SIGINT,
        || std::thread::sleep(Duration::from_millis(1500)),
    );
    assert_eq!(out.status.code(), Some(130), "{out:?}");
    let e = stderr_of(&out);
    assert!(!e.contains("panicked"), "{e}");
    assert!(
        e.lines()
            .last()
            .is_some_and(|l| l.contains("SIGINT") && l.contains("r is left as it was")),
        "{e}"
    );
    assert_eq!(
        std::fs::read_to_string(root.join("r/report.md")).unwrap(),
        "the previous report\n"
    );
    assert_eq!(listing(root), before);
}
