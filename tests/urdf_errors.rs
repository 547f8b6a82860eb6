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

fn load(text: &str) -> Result<armlab::multibody::Model, ModelError> {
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
        "positive semi-definite",
    );
    // Off-diagonal terms that make the tensor indefinite.
    assert_rejected(
        &GOOD.replace("ixy=\"0\"", "ixy=\"0.5\""),
        "link 'l1'",
        "positive semi-definite",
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

fn load_with(text: &str, options: &LoadOptions) -> Result<armlab::robot::Loaded, ModelError> {
    armlab::robot::parse_urdf_with_notes(text, Path::new("bad.urdf"), options)
}

#[test]
fn non_finite_numbers_are_refused_where_they_stand() {
    // `nan` and `inf` parse as numbers in URDF attributes, so each place is checked.
    let cases = [
        (
            GOOD.replace(
                "<axis xyz=\"0 0 1\"/>",
                "<origin xyz=\"nan 0 0\" rpy=\"0 0 0\"/><axis xyz=\"0 0 1\"/>",
            ),
            "joint 'j1'",
            "origin xyz",
        ),
        (
            GOOD.replace(
                "<axis xyz=\"0 0 1\"/>",
                "<origin xyz=\"0 0 0\" rpy=\"0 inf 0\"/><axis xyz=\"0 0 1\"/>",
            ),
            "joint 'j1'",
            "origin rpy",
        ),
        (
            GOOD.replace("lower=\"-1\"", "lower=\"nan\""),
            "joint 'j1'",
            "limit lower",
        ),
        (
            GOOD.replace("effort=\"1\" velocity=\"1\"/>\n  </joint>\n  <link name=\"l1\">", "effort=\"inf\" velocity=\"1\"/>\n  </joint>\n  <link name=\"l1\">"),
            "joint 'j1'",
            "limit effort",
        ),
        (
            GOOD.replace("<mass value=\"1\"/>", "<origin xyz=\"0 nan 0\"/><mass value=\"1\"/>"),
            "link 'l1'",
            "inertial origin xyz",
        ),
        (
            GOOD.replace("<mass value=\"1\"/>", "<mass value=\"nan\"/>"),
            "link 'l1'",
            "mass",
        ),
        (
            GOOD.replace("ixx=\"0.1\"", "ixx=\"nan\""),
            "link 'l1'",
            "non-finite",
        ),
        (
            GOOD.replace(
                "<link name=\"ee\"/>",
                "<link name=\"ee\"><visual><origin xyz=\"0 0 nan\"/><geometry><sphere radius=\"0.1\"/></geometry></visual></link>",
            ),
            "link 'ee'",
            "visual origin xyz",
        ),
        (
            GOOD.replace(
                "<link name=\"ee\"/>",
                "<link name=\"ee\"><collision><geometry><box size=\"0.1 nan 0.1\"/></geometry></collision></link>",
            ),
            "link 'ee'",
            "box size",
        ),
        (
            GOOD.replace(
                "<link name=\"ee\"/>",
                "<link name=\"ee\"><collision><geometry><mesh filename=\"m.stl\" scale=\"1 nan 1\"/></geometry></collision></link>",
            ),
            "link 'ee'",
            "mesh scale",
        ),
        (
            GOOD.replace(
                "<axis xyz=\"1 0 0\"/>",
                "<axis xyz=\"1 0 0\"/><dynamics damping=\"nan\"/>",
            ),
            "joint 'j2'",
            "damping",
        ),
        (
            GOOD.replace(
                "<axis xyz=\"1 0 0\"/>",
                "<axis xyz=\"1 0 0\"/><dynamics damping=\"0\" friction=\"-0.5\"/>",
            ),
            "joint 'j2'",
            "dynamics friction must be finite and >= 0",
        ),
    ];
    for (text, element, why) in &cases {
        assert_rejected(text, element, why);
    }
}

#[test]
fn duplicate_joint_names() {
    let twice = GOOD.replace("name=\"j2\"", "name=\"j1\"");
    assert_rejected(&twice, "joint 'j1'", "defined twice");
}

#[test]
fn floating_base_is_named_as_what_armlab_lacks() {
    let e = load(&GOOD.replace("type=\"revolute\"", "type=\"floating\""))
        .expect_err("floating joints are refused")
        .to_string();
    assert!(e.contains("fixed-base"), "{e}");
}

#[test]
fn point_masses_and_massless_frames_load() {
    // A tool frame like SO-101's gripper_frame_link: mass 1e-9, zero inertia, on a fixed joint.
    let dummy = GOOD.replace(
        "<link name=\"ee\"/>",
        "<link name=\"ee\"/>\n<joint name=\"tool\" type=\"fixed\"><parent link=\"ee\"/><child link=\"frame\"/></joint>\n<link name=\"frame\"><inertial><mass value=\"1e-9\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/></inertial></link>",
    );
    let loaded = load_with(&dummy, &LoadOptions::default()).unwrap();
    assert!(loaded.notes.is_empty(), "{:?}", loaded.notes);
    assert_eq!(loaded.model.dof(), 2);
}

#[test]
fn triangle_inequality_is_a_warning_an_error_when_strict_or_balanced_on_request() {
    // ixx = iyy = 1, izz = 5: 1 + 1 < 5, which no rigid body can have.
    let broken = GOOD.replace(
        "ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"",
        "ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"5\"",
    );
    let loaded = load_with(&broken, &LoadOptions::default()).unwrap();
    assert_eq!(loaded.notes.len(), 1, "{:?}", loaded.notes);
    let note = &loaded.notes[0];
    assert!(note.starts_with("bad.urdf: link 'l1': warning: "), "{note}");
    assert!(note.contains("triangle inequality"), "{note}");
    assert_eq!(note.lines().count(), 1);
    let b = &loaded.model.bodies[0].inertia.inertia_com;
    assert_eq!((b[(0, 0)], b[(2, 2)]), (1.0, 5.0), "loaded as written");

    let strict = LoadOptions {
        strict: true,
        ..LoadOptions::default()
    };
    let e = load_with(&broken, &strict)
        .expect_err("strict refuses it")
        .to_string();
    assert!(e.starts_with("bad.urdf: link 'l1': "), "{e}");
    assert!(e.contains("triangle inequality"), "{e}");

    let balance = LoadOptions {
        balance_inertia: true,
        ..LoadOptions::default()
    };
    let loaded = load_with(&broken, &balance).unwrap();
    assert!(loaded.notes[0].contains("balanced"), "{:?}", loaded.notes);
    let b = &loaded.model.bodies[0].inertia.inertia_com;
    // The mean of 1, 1, 5 on every axis, exactly (7/3 in binary).
    for k in 0..3 {
        assert_eq!(b[(k, k)], 7.0 / 3.0);
    }
}

#[test]
fn mimic_joints_load_as_independent_with_a_note() {
    let mimic = GOOD.replace(
        "<axis xyz=\"1 0 0\"/>",
        "<axis xyz=\"1 0 0\"/><mimic joint=\"j1\" multiplier=\"2\" offset=\"0\"/>",
    );
    let loaded = load_with(&mimic, &LoadOptions::default()).unwrap();
    assert_eq!(loaded.model.dof(), 2);
    assert_eq!(loaded.notes.len(), 1);
    assert!(
        loaded.notes[0].contains("joint 'j2'") && loaded.notes[0].contains("mimics joint 'j1'")
    );
}

#[test]
fn a_missing_mesh_is_a_note_for_the_model() {
    let mesh = GOOD.replace(
        "<link name=\"ee\"/>",
        "<link name=\"ee\"><collision><geometry><mesh filename=\"no_such_mesh.stl\"/></geometry></collision></link>",
    );
    let loaded = load_with(&mesh, &LoadOptions::default()).unwrap();
    assert_eq!(loaded.notes.len(), 1, "{:?}", loaded.notes);
    assert!(loaded.notes[0].contains("link 'ee'") && loaded.notes[0].contains("not found"));
}

#[test]
fn armlab_s_own_urdfs_load_strictly_without_notes() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf");
    let strict = LoadOptions {
        strict: true,
        ..LoadOptions::default()
    };
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "urdf") {
            let loaded = armlab::robot::load_urdf_with_notes(&path, &strict)
                .unwrap_or_else(|e| panic!("{e}"));
            assert!(
                loaded.notes.is_empty(),
                "{}: {:?}",
                path.display(),
                loaded.notes
            );
            count += 1;
        }
    }
    assert!(count >= 4, "only {count} URDFs found in {}", dir.display());
}
