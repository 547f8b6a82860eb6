//! Every URDF the loader rejects: the error names the file and the element.

use armlab::robot::{parse_urdf, LoadOptions, ModelError};
use std::path::Path;

const GOOD: &str = r#"<robot name="r">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="l1">
    <inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <joint name="j2" type="prismatic">
    <parent link="l1"/><child link="ee"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="ee"/>
</robot>"#;

fn load(text: &str) -> Result<armlab::robot::Model, ModelError> {
    parse_urdf(text, Path::new("bad.urdf"), &LoadOptions::default())
}

fn assert_rejected(text: &str, element: &str, why: &str) {
    let e = load(text).expect_err("must be rejected").to_string();
    assert!(e.starts_with("bad.urdf: "), "{e}");
    assert!(e.contains(element), "'{element}' not in: {e}");
    assert!(e.contains(why), "'{why}' not in: {e}");
    assert_eq!(e.lines().count(), 1, "{e}");
}

#[test]
fn the_good_robot_loads() {
    let m = load(GOOD).unwrap();
    assert_eq!(m.dof(), 2);
    assert_eq!(m.frames[m.ee_frame].name, "ee");
}

#[test]
fn unsupported_joint_type() {
    assert_rejected(
        &GOOD.replace("type=\"prismatic\"", "type=\"floating\""),
        "joint 'j2'",
        "not supported",
    );
    assert_rejected(
        &GOOD.replace("type=\"revolute\"", "type=\"planar\""),
        "joint 'j1'",
        "not supported",
    );
}

#[test]
fn kinematic_loop() {
    let looped = GOOD.replace(
        "<link name=\"ee\"/>",
        "<link name=\"ee\"/>\n<joint name=\"back\" type=\"fixed\"><parent link=\"ee\"/><child link=\"l1\"/></joint>",
    );
    assert_rejected(&looped, "joint 'back'", "kinematic loop");
}

#[test]
fn missing_link() {
    assert_rejected(
        &GOOD.replace("<child link=\"ee\"/>", "<child link=\"nowhere\"/>"),
        "joint 'j2'",
        "'nowhere' does not exist",
    );
}

#[test]
fn negative_mass() {
    assert_rejected(
        &GOOD.replace("<mass value=\"1\"/>", "<mass value=\"-1\"/>"),
        "link 'l1'",
        "mass",
    );
}

#[test]
fn non_positive_definite_inertia() {
    assert_rejected(
        &GOOD.replace("izz=\"0.1\"", "izz=\"-0.1\""),
        "link 'l1'",
        "positive definite",
    );
    // Off-diagonal terms that make the tensor indefinite.
    assert_rejected(
        &GOOD.replace("ixy=\"0\"", "ixy=\"0.5\""),
        "link 'l1'",
        "positive definite",
    );
}

#[test]
fn zero_axis_and_inverted_limits() {
    assert_rejected(
        &GOOD.replace("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>"),
        "joint 'j1'",
        "axis",
    );
    assert_rejected(
        &GOOD.replace("lower=\"-1\" upper=\"1\"", "lower=\"1\" upper=\"-1\""),
        "joint 'j1'",
        "limit",
    );
}

#[test]
fn not_xml_at_all() {
    let e = load("<robot name=").unwrap_err().to_string();
    assert!(e.starts_with("bad.urdf: not a valid URDF"), "{e}");
}

#[test]
fn two_roots() {
    let two = GOOD.replace(
        "<link name=\"base\"/>",
        "<link name=\"base\"/><link name=\"stray\"/>",
    );
    assert_rejected(&two, "robot", "one root link");
}
