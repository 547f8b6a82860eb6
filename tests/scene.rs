//! Scene files: a full scene parses with its defaults; every class of bad input is a one-line
//! error `<file>: <key path>: <what was expected>`; `--set` overrides edit the scene before it is
//! validated.

use std::path::{Path, PathBuf};

use armlab::assemble::build_reference;

use armlab::scene::{
    apply_override, GravityMode, ModelKind, ObjectConfig, PerAxis, PlantKind, ReferenceKind, Scene,
    SceneError, Space,
};

/// A temp dir holding a copy of planar2.urdf under urdf/ and scene files under scenes/, so that
/// `robot.urdf = "../urdf/planar2.urdf"` exercises the path resolution of docs/design.md.
struct Fixture {
    dir: tempfile::TempDir,
}

impl Fixture {
    fn new() -> Self {
        let dir = tempfile::tempdir().expect("temp dir");
        std::fs::create_dir_all(dir.path().join("urdf")).unwrap();
        std::fs::create_dir_all(dir.path().join("scenes")).unwrap();
        let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/planar2.urdf");
        std::fs::copy(urdf, dir.path().join("urdf/planar2.urdf")).unwrap();
        Fixture { dir }
    }

    fn write(&self, name: &str, text: &str) -> PathBuf {
        let path = self.dir.path().join("scenes").join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    fn load(&self, text: &str, overrides: &[&str]) -> Result<Scene, SceneError> {
        let path = self.write("x.toml", text);
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        Scene::load(&path, &overrides)
    }

    /// Loads `text`, expects an error and checks its one-line shape.
    fn error(&self, text: &str, overrides: &[&str], key: &str, fragment: &str) -> SceneError {
        let err = match self.load(text, overrides) {
            Ok(_) => panic!("expected an error at {key}"),
            Err(e) => e,
        };
        check_error(&err, &self.dir.path().join("scenes/x.toml"), key, fragment);
        err
    }
}

fn check_error(err: &SceneError, file: &Path, key: &str, fragment: &str) {
    let line = err.to_string();
    let prefix = format!("{}: {}: ", file.display(), key);
    assert!(
        line.starts_with(&prefix),
        "{line:?} should start with {prefix:?}"
    );
    assert!(
        line.contains(fragment),
        "{line:?} should contain {fragment:?}"
    );
    assert!(!line.contains('\n'), "{line:?} should be one line");
    assert_eq!(err.key, key);
    assert_eq!(err.file, file);
}

/// A minimal valid scene with `extra` appended (TOML tables may follow in any order).
fn minimal(extra: &str) -> String {
    format!(
        r#"
[robot]
urdf = "../urdf/planar2.urdf"
q0 = [0.5, -1.0]

[plant]
kind = "rapier"
dt = 0.001
duration = 2.0
{extra}
"#
    )
}

const FULL: &str = r#"
name = "full"
description = "every section"

[robot]
urdf = "../urdf/planar2.urdf"
q0 = [0.5, -1]
qd0 = [0.1, 0.2]
base = [2.5, 2.5, 0]
base_rpy = [0, 0, 1.5707963267948966]
ee = "ee"

[plant]
kind = "analytic"
dt = 0.001
duration = 3
rtol = 1e-9
model = "generic"

[[objects]]
kind = "wall"
point = [0.6, 0.0, 0.25]
normal = [0.0, 0.0, 2.0]
size = [1.0, 1.0]
stiffness = 100.0
damping = 20.0

[[objects]]
kind = "table"
top_center = [0.0, 0.75, 0.5]
size = [0.5, 0.5, 0.5]
friction = 0.8

[[objects]]
kind = "cube"
center = [0.0, 0.75, 0.55]
size = 0.1
mass = 0.2

[controller]
kind = "pid"
kp = [100, 80]
kd = 20
gravity = "desired"

[controller.pid]
ki = [1.0, 2.0]
anti_windup = 5.0

[controller.model]
kind = "urdf"
mass_scale = 1.2

[reference]
kind = "cubic"
waypoints = [[0.5, -1.0], [1.0, 0.0], [0.0, 0.5]]
times = [0, 1, 2.5]
"#;

#[test]
fn full_scene_parses_with_every_section() {
    let fx = Fixture::new();
    let scene = fx.load(FULL, &[]).expect("valid scene");
    assert_eq!(scene.name, "full");
    assert_eq!(scene.description.as_deref(), Some("every section"));
    // robot.urdf is relative to the scene file.
    assert_eq!(
        scene.robot.urdf,
        fx.dir.path().join("scenes").join("../urdf/planar2.urdf")
    );
    assert!(scene.robot.urdf.is_file());
    assert_eq!(scene.robot.q0, vec![0.5, -1.0]);
    assert_eq!(scene.robot.qd0, vec![0.1, 0.2]);
    assert_eq!(scene.robot.base, [2.5, 2.5, 0.0]);
    assert_eq!(scene.robot.base_rpy[2], std::f64::consts::FRAC_PI_2);
    assert_eq!(scene.robot.ee.as_deref(), Some("ee"));

    assert_eq!(scene.plant.kind, PlantKind::Analytic);
    assert_eq!(scene.plant.duration, 3.0);
    assert_eq!(scene.plant.rtol, 1e-9);
    assert_eq!(scene.plant.atol, 1e-12, "default atol");
    assert_eq!(scene.plant.model, Some(ModelKind::Generic));

    assert_eq!(scene.objects.len(), 3);
    match &scene.objects[0] {
        ObjectConfig::Wall(wall) => {
            // The normal is normalised on load.
            assert_eq!(wall.normal, [0.0, 0.0, 1.0]);
            assert_eq!(wall.stiffness, Some(100.0));
            assert_eq!(wall.damping, Some(20.0));
            assert!(wall.is_compliant());
        }
        other => panic!("expected a wall, got {other:?}"),
    }
    match &scene.objects[1] {
        ObjectConfig::Table(table) => {
            assert_eq!(table.size, [0.5; 3]);
            assert_eq!(table.friction, Some(0.8));
        }
        other => panic!("expected a table, got {other:?}"),
    }
    match &scene.objects[2] {
        ObjectConfig::Cube(cube) => {
            assert_eq!((cube.size, cube.mass), (0.1, 0.2));
            assert_eq!(cube.friction, None);
        }
        other => panic!("expected a cube, got {other:?}"),
    }

    let c = &scene.controller;
    assert_eq!(c.kind, "pid");
    assert_eq!(scene.law.name(), "pid");
    assert_eq!(c.kp, Some(PerAxis::List(vec![100.0, 80.0])));
    assert_eq!(c.kd, Some(PerAxis::Scalar(20.0)));
    assert_eq!(c.kd.as_ref().unwrap().resolve(2), Some(vec![20.0, 20.0]));
    assert_eq!(c.gravity, Some(GravityMode::Desired));
    // The law's own keys are its sub-table.
    let pid = c
        .table::<armlab::scene::PidConfig>("pid")
        .unwrap()
        .expect("[controller.pid]");
    assert_eq!(pid.ki, Some(PerAxis::List(vec![1.0, 2.0])));
    assert_eq!(pid.anti_windup, Some(PerAxis::Scalar(5.0)));
    // "urdf" is an alias of "generic".
    assert_eq!(c.model.kind, Some(ModelKind::Generic));
    assert_eq!(c.model.mass_scale, 1.2);
    assert_eq!(c.model.length_scale, 1.0);

    assert_eq!(scene.reference.kind, ReferenceKind::Cubic);
    assert_eq!(scene.reference.space, Space::Joint);
    assert_eq!(scene.reference.times, Some(vec![0.0, 1.0, 2.5]));

    scene.validate_against_dof(2).expect("lengths fit planar2");
}

#[test]
fn omitted_sections_take_their_defaults() {
    let fx = Fixture::new();
    let scene = fx.load(&minimal(""), &[]).unwrap();
    assert_eq!(scene.name, "x", "name defaults to the file stem");
    assert_eq!(scene.robot.qd0, vec![0.0, 0.0]);
    assert_eq!(scene.robot.base, [0.0; 3]);
    assert_eq!(scene.plant.rtol, 1e-10);
    assert_eq!(scene.plant.model, None);
    assert!(scene.objects.is_empty());
    assert_eq!(scene.controller.kind, "none");
    assert_eq!(scene.reference.kind, ReferenceKind::Hold);
    assert_eq!(scene.reference.space, Space::Joint);
    scene.validate_against_dof(2).unwrap();
}

#[test]
fn cartesian_line_defaults_to_cartesian_space() {
    let fx = Fixture::new();
    let scene = fx
        .load(
            &minimal(
                "[reference]\nkind = \"cartesian_line\"\nvelocity = [0, 0, 0.8]\nduration = 1",
            ),
            &[],
        )
        .unwrap();
    assert_eq!(scene.reference.space, Space::Cartesian);
    scene.validate_against_dof(2).unwrap();
    fx.error(
        &minimal("[reference]\nkind = \"cartesian_line\"\nspace = \"joint\"\nvelocity = [0, 0.8]\nduration = 1"),
        &[],
        "reference.space",
        "expected \"cartesian\"",
    );
}

#[test]
fn unknown_key_at_the_top_level() {
    let fx = Fixture::new();
    let text = format!("colour = \"red\"\n{}", minimal(""));
    fx.error(&text, &[], "colour", "unknown key");
}

#[test]
fn unknown_key_in_a_table() {
    let fx = Fixture::new();
    let text = minimal("").replace("q0 = [", "q0x = [0, 0]\nq0 = [");
    fx.error(&text, &[], "robot.q0x", "unknown key");
}

#[test]
fn unknown_key_in_a_nested_table() {
    let fx = Fixture::new();
    let text = minimal("[controller]\nkind = \"pd\"\n[controller.model]\nmas_scale = 1.1");
    fx.error(&text, &[], "controller.model.mas_scale", "unknown key");
}

#[test]
fn unknown_key_in_an_object() {
    let fx = Fixture::new();
    let text = minimal(
        r#"
[[objects]]
kind = "table"
top_center = [0, 0.75, 0.5]
size = [0.5, 0.5, 0.5]
[[objects]]
kind = "wall"
point = [0, 0, 0.25]
normal = [0, 0, 1]
size = [1, 1]
stifness = 100
"#,
    );
    fx.error(&text, &[], "objects.1.stifness", "unknown key");
    // A key of another kind is unknown too.
    let text = minimal(
        "[[objects]]\nkind = \"cube\"\ncenter = [0, 0, 0]\nsize = 0.1\nmass = 1\nstiffness = 5",
    );
    fx.error(&text, &[], "objects.0.stiffness", "unknown key");
    let text = minimal("[[objects]]\nkind = \"sphere\"\ncenter = [0, 0, 0]");
    fx.error(
        &text,
        &[],
        "objects.0.kind",
        "expected one of \"table\", \"cube\", \"wall\"",
    );
}

#[test]
fn wrong_types_name_their_key() {
    let fx = Fixture::new();
    let text = minimal("").replace("dt = 0.001", "dt = \"fast\"");
    fx.error(
        &text,
        &[],
        "plant.dt",
        "expected a number, got string \"fast\"",
    );
    let text = minimal("[controller]\nkind = \"pd\"\nkp = [1, \"a\"]");
    fx.error(&text, &[], "controller.kp.1", "expected a number");
    let text = minimal("[controller]\nkind = \"pd\"\nkd = \"high\"");
    fx.error(
        &text,
        &[],
        "controller.kd",
        "a number or an array of numbers",
    );
    let text = minimal("").replace("kind = \"rapier\"", "kind = \"bullet\"");
    fx.error(
        &text,
        &[],
        "plant.kind",
        "expected one of \"rapier\", \"analytic\"",
    );
    let text = minimal("[controller]\nkind = \"pdd\"");
    fx.error(&text, &[], "controller.kind", "got \"pdd\"");
    let text = minimal("[[objects]]\nkind = \"cube\"\ncenter = [0, 0]\nsize = 0.1\nmass = 1");
    fx.error(&text, &[], "objects.0.center", "expected 3 values, got 2");
    let text = minimal("").replace("[robot]", "robot = 3\n[robot2]");
    fx.error(&text, &[], "robot", "expected a table");
}

#[test]
fn missing_required_keys_are_named() {
    let fx = Fixture::new();
    let text = minimal("").replace("dt = 0.001", "");
    fx.error(&text, &[], "plant.dt", "missing required key");
    let text = minimal("[[objects]]\nkind = \"cube\"\ncenter = [0, 0, 0]\nsize = 0.1");
    fx.error(&text, &[], "objects.0.mass", "missing required key");
    let text = minimal("[reference]\nkind = \"double_s\"\ntarget = [1, 1]\nv_max = 1\na_max = 1");
    fx.error(&text, &[], "reference.j_max", "missing required key");
}

#[test]
fn lengths_against_the_robot() {
    let fx = Fixture::new();
    let file = fx.dir.path().join("scenes/x.toml");
    let check = |extra: &str, key: &str, fragment: &str| {
        let scene = fx
            .load(&minimal(extra), &[])
            .expect("valid without the robot");
        let err = scene.validate_against_dof(2).expect_err(key);
        check_error(&err, &file, key, fragment);
    };
    check(
        "[controller]\nkind = \"pd\"\nkp = [1, 2, 3]",
        "controller.kp",
        "expected 2 values (one per joint), got 3",
    );
    check(
        "[controller]\nkind = \"torque\"\n[controller.torque]\ntau = [1]",
        "controller.torque.tau",
        "expected 2 values (one per joint), got 1",
    );
    check(
        "[controller]\nkind = \"torque\"\n[controller.torque]\nschedule = [[0, 1], [1, 2]]",
        "controller.torque.schedule.0",
        "expected 3 values (t and one torque per joint), got 2",
    );
    check(
        "[reference]\nkind = \"hold\"\ntarget = [1, 2, 3]",
        "reference.target",
        "expected 2 values (one per joint), got 3",
    );
    check(
        "[reference]\nkind = \"quintic\"\nwaypoints = [[1], [2]]\ntimes = [0, 1]",
        "reference.waypoints.0",
        "expected 2 values (one per joint), got 1",
    );
    // Operational-space gains are per Cartesian axis: 3, or 2 for a planar arm, all alike.
    check(
        "[controller]\nkind = \"compliance\"\nkp = [1, 2, 3, 4]\n[reference]\nkind = \"hold\"\nspace = \"cartesian\"",
        "controller.kp",
        "expected 3 values (x, y, z; or 2 for a planar arm), got 4",
    );
    check(
        "[controller]\nkind = \"compliance\"\nkp = [1, 2, 3]\nkd = [1, 2]\n[reference]\nkind = \"hold\"\nspace = \"cartesian\"",
        "controller.kd",
        "expected 3 values like controller.kp, got 2",
    );
    check(
        "[controller]\nkind = \"compliance\"\nkp = [1, 2, 3]\n[reference]\nkind = \"hold\"\nspace = \"cartesian\"\ntarget = [1, 2]",
        "reference.target",
        "expected 3 values like controller.kp, got 2",
    );
    // Cartesian lengths are independent of the DoF; scalars fit anything.
    let ok = fx
        .load(
            &minimal("[controller]\nkind = \"impedance\"\nkp = [1, 2, 3]\nkd = 4\nmd = [1, 1, 1]\n[reference]\nkind = \"hold\"\nspace = \"cartesian\"\ntarget = [0.5, 0, 0.2]"),
            &[],
        )
        .unwrap();
    ok.validate_against_dof(2).unwrap();
    // q0 itself against a robot of another size.
    let scene = fx.load(&minimal(""), &[]).unwrap();
    check_error(
        &scene.validate_against_dof(3).unwrap_err(),
        &file,
        "robot.q0",
        "expected 3 values (one per joint), got 2",
    );
}

#[test]
fn a_reference_space_the_law_does_not_take_is_refused_at_load() {
    let fx = Fixture::new();
    // An operational-space law follows the tool: a joint-space reference names both spaces.
    fx.error(
        &minimal("[controller]\nkind = \"compliance\"\nkp = 1\nkd = 1"),
        &[],
        "reference.space",
        "expected \"cartesian\": the \"compliance\" law takes a cartesian reference, not \"joint\"",
    );
    // A joint-space law takes a Cartesian reference through the IK.
    let scene = fx
        .load(
            &minimal("[controller]\nkind = \"pd\"\nkp = 1\nkd = 1\n[reference]\nkind = \"hold\"\nspace = \"cartesian\"\ntarget = [1.0, 0.5]"),
            &[],
        )
        .unwrap();
    assert_eq!(
        scene.reference_use(),
        armlab::scene::ReferenceUse::CartesianViaIk
    );
}

#[test]
fn lengths_knowable_without_the_robot() {
    let fx = Fixture::new();
    let text = minimal("").replace("q0 = [0.5, -1.0]", "q0 = [0.5, -1.0]\nqd0 = [0]");
    fx.error(
        &text,
        &[],
        "robot.qd0",
        "expected 2 values (as many as robot.q0), got 1",
    );
    let text = minimal(
        "[controller]\nkind = \"torque\"\n[controller.torque]\nschedule = [[0, 1, 2], [1, 2]]",
    );
    fx.error(
        &text,
        &[],
        "controller.torque.schedule.1",
        "expected 3 values like controller.torque.schedule.0",
    );
    let text =
        minimal("[reference]\nkind = \"cubic\"\nwaypoints = [[0, 0], [1, 1]]\ntimes = [0, 1, 2]");
    fx.error(
        &text,
        &[],
        "reference.times",
        "expected 2 times (one per waypoint), got 3",
    );
    let text = minimal(
        "[reference]\nkind = \"cubic\"\nwaypoints = [[0, 0], [1, 1], [2, 2]]\ntimes = [0, 2, 1]",
    );
    fx.error(&text, &[], "reference.times.2", "strictly increasing");
    let text = minimal("[controller]\nkind = \"pd\"\nkp = []");
    fx.error(&text, &[], "controller.kp", "expected at least one value");
    let text = minimal("[controller]\nkind = \"pd\"\nkp = [1, -2]");
    fx.error(
        &text,
        &[],
        "controller.kp.1",
        "expected a number >= 0, got -2",
    );
}

#[test]
fn nan_in_the_file() {
    let fx = Fixture::new();
    let text = minimal(
        "[[objects]]\nkind = \"wall\"\npoint = [0, 0, 0.25]\nnormal = [0, 0, 1]\nsize = [1, 1]\nstiffness = nan",
    );
    let err = fx.error(
        &text,
        &[],
        "objects.0.stiffness",
        "expected a finite number, got nan",
    );
    assert!(err
        .to_string()
        .ends_with("objects.0.stiffness: expected a finite number, got nan"));
    let text = minimal("").replace("q0 = [0.5, -1.0]", "q0 = [0.5, -inf]");
    fx.error(
        &text,
        &[],
        "robot.q0.1",
        "expected a finite number, got -inf",
    );
}

#[test]
fn nan_through_set() {
    let fx = Fixture::new();
    let text = minimal("[controller]\nkind = \"pd\"\nkp = [1, 1]");
    let err = fx.error(
        &text,
        &["controller.kp=[nan,1]"],
        "controller.kp.0",
        "expected a finite number, got nan",
    );
    assert!(
        err.message.contains("(from --set controller.kp=[nan,1])"),
        "{err}"
    );
    fx.error(&text, &["plant.dt=inf"], "plant.dt", "got inf");
}

#[test]
fn missing_urdf() {
    let fx = Fixture::new();
    let text = minimal("").replace("planar2.urdf", "nothere.urdf");
    fx.error(&text, &[], "robot.urdf", "nothere.urdf not found");
}

#[test]
fn bad_step_and_duration() {
    let fx = Fixture::new();
    let base = minimal("");
    // 1e12 steps would abort the process on an allocation failure; refused with its count.
    fx.error(
        &base,
        &["plant.dt=1e-12"],
        "plant.dt",
        "expected at most 1e8 steps",
    );
    fx.error(
        &base.replace("dt = 0.001", "dt = 0"),
        &[],
        "plant.dt",
        "expected a number > 0, got 0",
    );
    fx.error(
        &base.replace("dt = 0.001", "dt = -1e-3"),
        &[],
        "plant.dt",
        "> 0",
    );
    fx.error(
        &base.replace("dt = 0.001", "dt = 5"),
        &[],
        "plant.dt",
        "no longer than plant.duration",
    );
    fx.error(&base, &["plant.duration=0"], "plant.duration", "> 0");
}

#[test]
fn override_index_out_of_range() {
    let fx = Fixture::new();
    let text = minimal(
        "[[objects]]\nkind = \"wall\"\npoint = [0, 0, 0.25]\nnormal = [0, 0, 1]\nsize = [1, 1]",
    );
    fx.error(
        &text,
        &["objects.3.stiffness=1e4"],
        "objects.3",
        "past the end of objects (1 entry)",
    );
    fx.error(
        &minimal(""),
        &["objects.0.stiffness=1e4"],
        "objects.0",
        "past the end",
    );
    fx.error(
        &minimal(""),
        &["robot.q0.2=1"],
        "robot.q0.2",
        "past the end of robot.q0 (2 entries)",
    );
    fx.error(
        &minimal(""),
        &["plant.dt.x=1"],
        "plant.dt.x",
        "plant.dt is number 0.001, not a table",
    );
    fx.error(
        &minimal(""),
        &["robot.q0.first=1"],
        "robot.q0.first",
        "expected an index",
    );
    fx.error(
        &minimal(""),
        &["plant.dt"],
        "plant.dt",
        "expects path=value",
    );
}

#[test]
fn overrides_edit_the_scene_before_validation() {
    let fx = Fixture::new();
    let text = minimal(
        "[[objects]]\nkind = \"wall\"\npoint = [0, 0, 0.25]\nnormal = [0, 0, 1]\nsize = [1, 1]\n[controller]\nkind = \"pd\"\nkp = [1, 1]",
    );
    let scene = fx
        .load(
            &text,
            &[
                "plant.kind=analytic",
                "controller.kp=[50,50]",
                "objects.0.stiffness=1e4",
                // No [controller.model] in the file: the table is created.
                "controller.model.mass_scale=1.1",
                "robot.q0.1 = 0.25",
                "name=\"renamed\"",
                "controller.kind=computed_torque",
            ],
        )
        .unwrap();
    assert_eq!(scene.plant.kind, PlantKind::Analytic);
    assert_eq!(scene.controller.kp, Some(PerAxis::List(vec![50.0, 50.0])));
    assert_eq!(scene.controller.kind, "computed_torque");
    assert_eq!(scene.controller.model.mass_scale, 1.1);
    assert_eq!(scene.robot.q0, vec![0.5, 0.25]);
    assert_eq!(scene.name, "renamed");
    match &scene.objects[0] {
        ObjectConfig::Wall(wall) => assert_eq!(wall.stiffness, Some(1e4)),
        other => panic!("expected a wall, got {other:?}"),
    }
    // Later overrides win.
    let scene = fx
        .load(&minimal(""), &["plant.dt=0.01", "plant.dt=0.02"])
        .unwrap();
    assert_eq!(scene.plant.dt, 0.02);
}

#[test]
fn unknown_key_through_set_names_the_overridden_key() {
    let fx = Fixture::new();
    let err = fx.error(&minimal(""), &["robot.q0x=1"], "robot.q0x", "unknown key");
    assert!(err.message.contains("(from --set robot.q0x=1)"), "{err}");
    fx.error(
        &minimal(""),
        &["plant.kind=bullet"],
        "plant.kind",
        "got \"bullet\"",
    );
}

#[test]
fn apply_override_on_a_value() {
    let mut value: toml::Value = toml::from_str::<toml::Table>("[a]\nb = [1, 2]\n")
        .unwrap()
        .into();
    apply_override(&mut value, "a.b.1=3.5").unwrap();
    apply_override(&mut value, "c.d.e=word").unwrap();
    apply_override(&mut value, "a.flag=true").unwrap();
    assert_eq!(value["a"]["b"][1].as_float(), Some(3.5));
    assert_eq!(value["c"]["d"]["e"].as_str(), Some("word"));
    assert_eq!(value["a"]["flag"].as_bool(), Some(true));
    let err = apply_override(&mut value, "a.b.2=1").unwrap_err();
    assert!(err.starts_with("a.b.2: "), "{err}");
    let err = apply_override(&mut value, "a.b.x.y=1").unwrap_err();
    assert!(err.starts_with("a.b.x: "), "{err}");
}

#[test]
fn semantic_checks() {
    let fx = Fixture::new();
    let wall = "[[objects]]\nkind = \"wall\"\npoint = [0, 0, 0.25]\nsize = [1, 1]\n";
    fx.error(
        &minimal(&format!("{wall}normal = [0, 0, 0]")),
        &[],
        "objects.0.normal",
        "non-zero",
    );
    fx.error(
        &minimal(&format!("{wall}normal = [0, 0, 1]\ndamping = 3")),
        &[],
        "objects.0.damping",
        "only a spring-mounted wall",
    );
    fx.error(
        &minimal("[[objects]]\nkind = \"cube\"\ncenter = [0, 0, 0]\nsize = 0.1\nmass = 0"),
        &[],
        "objects.0.mass",
        "> 0",
    );
    fx.error(
        &minimal("[[objects]]\nkind = \"table\"\ntop_center = [0, 0, 0]\nsize = [1, 0, 1]"),
        &[],
        "objects.0.size.1",
        "> 0",
    );
    fx.error(
        &minimal("[controller]\nkind = \"torque\""),
        &[],
        "controller.torque.tau",
        "needs tau",
    );
    fx.error(
        &minimal("[controller]\nkind = \"pd\"\ntau = [1, 2]"),
        &[],
        "controller.tau",
        "not a key of `pd` (its keys: kp, kd, gravity, passivity, model",
    );
    fx.error(
        &minimal("[controller]\nkind = \"inertia_pd\"\nkp = 1\n[controller.design]\nsettling_time = 0.3\novershoot = 0.1"),
        &[],
        "controller.kp",
        "not both",
    );
    fx.error(
        &minimal("[controller]\nkind = \"inertia_pd\"\n[controller.design]\nsettling_time = 0.3\novershoot = 10"),
        &[],
        "controller.design.overshoot",
        "0 < overshoot < 1",
    );
    fx.error(
        &minimal("[controller]\nkind = \"pd\"\n[controller.model]\nlength_scale = 0"),
        &[],
        "controller.model.length_scale",
        "> 0",
    );
    fx.error(
        &minimal("[reference]\nkind = \"hold\"\ntimes = [0, 1]"),
        &[],
        "reference.times",
        "not used by reference kind \"hold\"",
    );
    fx.error(
        &minimal(
            "[reference]\nkind = \"double_s\"\ntarget = [1, 1]\nv_max = 1\na_max = 0\nj_max = 1",
        ),
        &[],
        "reference.a_max.0",
        "> 0",
    );
}

#[test]
fn syntax_errors_and_unreadable_files() {
    let fx = Fixture::new();
    let err = fx.load("[robot]\nurdf = \n", &[]).unwrap_err();
    let line = err.to_string();
    assert!(line.contains("x.toml: line 2"), "{line}");
    assert!(line.contains("invalid TOML"), "{line}");
    assert!(!line.contains('\n'));
    let missing = fx.dir.path().join("scenes/none.toml");
    let err = Scene::load(&missing, &[]).unwrap_err();
    assert!(
        err.to_string()
            .starts_with(&format!("{}: cannot read", missing.display())),
        "{err}"
    );
}

#[test]
fn build_reference_names_the_file() {
    let fx = Fixture::new();
    let scene = fx
        .load(
            &minimal("[reference]\nkind = \"hold\"\ntarget = [1, 2]"),
            &[],
        )
        .unwrap();
    let reference = build_reference(&scene, &scene.robot.q0).unwrap();
    assert_eq!(reference.sample(1.0).pos.as_slice(), &[1.0, 2.0]);
    let err = build_reference(&scene, &[0.0, 0.0, 0.0])
        .err()
        .expect("3 ≠ 2");
    check_error(
        &err,
        &fx.dir.path().join("scenes/x.toml"),
        "reference.target",
        "expected 3 values",
    );
}

#[test]
fn a_controller_key_the_law_does_not_take_is_refused_with_its_keys() {
    let fx = Fixture::new();
    let err = fx.error(
        &minimal("[controller]\nkind = \"pd\"\nkp = 1\nkd = 1\nki = 1"),
        &[],
        "controller.ki",
        "not a key of `pd`",
    );
    assert!(
        err.to_string().ends_with(
            "controller.ki: not a key of `pd` (its keys: kp, kd, gravity, passivity, model)"
        ),
        "{err}"
    );
    // A family key of another family: the force of a force law under a joint-space law.
    fx.error(
        &minimal("[controller]\nkind = \"inertia_pd\"\nkp = 1\nkd = 1\nfd = 5"),
        &[],
        "controller.fd",
        "not a key of `inertia_pd` (its keys: kp, kd, design, model)",
    );
    // The old flat keys of the laws with a sub-table say where they went.
    fx.error(
        &minimal("[controller]\nkind = \"pid\"\nkp = 1\nkd = 1\nki = 1"),
        &[],
        "controller.ki",
        "[controller.pid] ki, anti_windup",
    );
}

#[test]
fn every_law_sub_table_is_checked_whichever_law_runs() {
    let fx = Fixture::new();
    // A typo in a law that does not run is still a typo.
    fx.error(
        &minimal(
            "[controller]\nkind = \"pd\"\nkp = 1\nkd = 1\n[controller.adaptive_mass]\ngama = 1",
        ),
        &[],
        "controller.adaptive_mass.gama",
        "unknown key (expected one of gamma, psi)",
    );
    fx.error(
        &minimal(
            "[controller]\nkind = \"pd\"\nkp = 1\nkd = 1\n[controller.slotine_li]\nlambda = -1",
        ),
        &[],
        "controller.slotine_li.lambda.0",
        ">= 0",
    );
    // A sub-table of a law that has none is not a key.
    fx.error(
        &minimal("[controller]\nkind = \"pd\"\nkp = 1\nkd = 1\n[controller.pd]\nkp = 1"),
        &[],
        "controller.pd",
        "not a key of `pd`",
    );
    // Parameters of several laws side by side, and --set into a sub-table.
    let scene = fx
        .load(
            &minimal("[controller]\nkind = \"pd\"\nkp = 1\nkd = 1\n[controller.pid]\nki = 2"),
            &[
                "controller.adaptive_mass.gamma=5",
                "controller.adaptive_mass.psi=0.4",
            ],
        )
        .expect("valid");
    let adaptive = scene
        .controller
        .table::<armlab::scene::AdaptiveMassConfig>("adaptive_mass")
        .unwrap()
        .unwrap();
    assert_eq!(adaptive.gamma, Some(PerAxis::Scalar(5.0)));
    assert_eq!(adaptive.psi, Some(PerAxis::Scalar(0.4)));
    assert_eq!(
        scene
            .controller
            .table::<armlab::scene::PidConfig>("pid")
            .unwrap()
            .unwrap()
            .ki,
        Some(PerAxis::Scalar(2.0))
    );
}

#[test]
fn model_kinds_have_one_spelling_and_accept_the_old_one() {
    let fx = Fixture::new();
    for written in ["closed_form", "closed-form"] {
        let text = minimal(&format!(
            "[controller]\nkind = \"pd\"\nkp = 1\nkd = 1\n[controller.model]\nkind = \"{written}\""
        ));
        let scene = fx
            .load(&text, &[&format!("plant.model=\"{written}\"")])
            .unwrap();
        assert_eq!(scene.plant.model, Some(ModelKind::ClosedForm));
        assert_eq!(scene.controller.model.kind, Some(ModelKind::ClosedForm));
    }
}
