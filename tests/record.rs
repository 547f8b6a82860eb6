//! Recording: CSV shape and exactness, atomic writes, the JSON summary, and rerun `.rrd` files.

use armlab::dynamics::Data;
use armlab::kinematics::{all_frame_poses, ee_position};
use armlab::multibody::{Model, Shape};
use armlab::record::{
    csv_header, summary_json, write_csv, write_summary, RecordError, RrdRecorder, Sample, Summary,
    Trace, ViewerObject,
};
use nalgebra::{Isometry3, Vector3};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn joint_names(n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("joint{i}")).collect()
}

/// A deterministic synthetic run of `n` joints: each joint a damped step toward its reference,
/// with values that exercise printing (irrational, tiny, negative).
fn synthetic_trace(n: usize, steps: usize) -> Trace {
    let mut trace = Trace::new("synthetic", "analytic", joint_names(n));
    for k in 0..steps {
        let t = k as f64 * 1e-3;
        let mut s = Sample::zeros(t, n);
        for i in 0..n {
            let r = 0.5 + 0.1 * i as f64;
            s.q_ref[i] = r;
            s.q[i] = r * (1.0 - (-t * (3.0 + i as f64)).exp());
            s.qd[i] = r * (3.0 + i as f64) * (-t * (3.0 + i as f64)).exp();
            s.tau[i] = (t + i as f64).sin() / 3.0 - 1e-9;
        }
        s.ee = Vector3::new(t.cos(), 0.0, -t.sin() * 1e-7);
        s.force = Vector3::new(0.0, 0.0, if k > steps / 2 { 9.81 / 7.0 } else { 0.0 });
        trace.push(s).unwrap();
    }
    trace
}

fn temp_dir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

/// Files in `dir` other than `keep` (to detect leftover temporaries).
fn other_files(dir: &Path, keep: &[&str]) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !keep.contains(&n.as_str()))
        .collect()
}

#[test]
fn csv_header_for_two_and_three_joints() {
    let h2 = csv_header(&synthetic_trace(2, 1)).join(",");
    assert_eq!(
        h2,
        "t,q0,q1,qd0,qd1,qref0,qref1,tau0,tau1,ee_x,ee_y,ee_z,f_x,f_y,f_z"
    );
    let h3 = csv_header(&synthetic_trace(3, 1)).join(",");
    assert_eq!(
        h3,
        "t,q0,q1,q2,qd0,qd1,qd2,qref0,qref1,qref2,tau0,tau1,tau2,ee_x,ee_y,ee_z,f_x,f_y,f_z"
    );

    // The file's first line is that header, and every row has as many fields.
    let dir = temp_dir();
    let path = dir.path().join("run.csv");
    write_csv(&synthetic_trace(3, 10), &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(h3.as_str()));
    assert_eq!(lines.clone().count(), 10);
    assert!(lines.all(|l| l.split(',').count() == 19));
}

#[test]
fn csv_extras_and_filtered_force_come_after_the_fixed_columns() {
    let mut trace = Trace::new("r", "rapier", joint_names(2));
    for k in 0..3 {
        let mut s = Sample::zeros(k as f64, 2);
        s.force_filtered = Some(Vector3::new(1.0, 2.0, 3.0));
        s.extras = vec![("m_hat1".into(), 1.1), ("m_hat,2".into(), 0.9)];
        trace.push(s).unwrap();
    }
    let h = csv_header(&trace);
    assert_eq!(
        h[15..],
        ["ff_x", "ff_y", "ff_z", "m_hat1", "m_hat,2"].map(String::from)
    );
    // A name with a comma is quoted by the csv writer and reads back intact.
    let dir = temp_dir();
    let path = dir.path().join("x.csv");
    write_csv(&trace, &path).unwrap();
    let mut rd = csv::Reader::from_path(&path).unwrap();
    assert_eq!(rd.headers().unwrap().iter().next_back(), Some("m_hat,2"));

    // A sample whose extras differ from the first sample's is refused: columns stay stable.
    let mut bad = Sample::zeros(3.0, 2);
    bad.force_filtered = Some(Vector3::zeros());
    bad.extras = vec![("m_hat1".into(), 1.0)];
    let err = trace.push(bad).unwrap_err();
    assert!(matches!(err, RecordError::Inconsistent { .. }), "{err}");
    assert!(err.to_string().contains("extras"), "{err}");
}

#[test]
fn csv_round_trips_every_bit() {
    let trace = synthetic_trace(2, 200);
    let dir = temp_dir();
    let path = dir.path().join("run.csv");
    write_csv(&trace, &path).unwrap();
    let mut rd = csv::Reader::from_path(&path).unwrap();
    let rows: Vec<Vec<f64>> = rd
        .records()
        .map(|r| {
            r.unwrap()
                .iter()
                .map(|f| f.parse::<f64>().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(rows.len(), trace.samples.len());
    for (row, s) in rows.iter().zip(&trace.samples) {
        let expected: Vec<f64> = std::iter::once(s.t)
            .chain(s.q.iter().copied())
            .chain(s.qd.iter().copied())
            .chain(s.q_ref.iter().copied())
            .chain(s.tau.iter().copied())
            .chain(s.ee.iter().copied())
            .chain(s.force.iter().copied())
            .collect();
        // Bitwise: the printed form must lose nothing.
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(row), bits(&expected), "row at t = {}", s.t);
    }
}

#[test]
fn identical_traces_give_byte_identical_csv() {
    let dir = temp_dir();
    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    write_csv(&synthetic_trace(3, 500), &a).unwrap();
    write_csv(&synthetic_trace(3, 500), &b).unwrap();
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(
        other_files(dir.path(), &["a.csv", "b.csv"]),
        Vec::<String>::new()
    );
}

#[test]
fn failed_csv_write_leaves_nothing_at_the_path() {
    let dir = temp_dir();
    // The parent "directory" is a regular file: creating anything under it fails (this works
    // even as root, for whom permission bits would not stop the write).
    let blocker = dir.path().join("not_a_dir");
    std::fs::write(&blocker, "x").unwrap();
    let path = blocker.join("run.csv");
    let err = write_csv(&synthetic_trace(2, 10), &path).unwrap_err();
    assert!(err.to_string().contains("run.csv"), "{err}");
    assert!(!path.exists());

    // Failing midway: a malformed sample in the middle of the trace (pushed around the check)
    // aborts the write after half the rows; an existing file at PATH keeps its old contents and
    // no temporary is left behind.
    let path = dir.path().join("run.csv");
    std::fs::write(&path, "old contents\n").unwrap();
    let mut trace = synthetic_trace(2, 100);
    trace.samples[50].tau.pop();
    let err = write_csv(&trace, &path).unwrap_err();
    assert!(matches!(err, RecordError::Inconsistent { .. }), "{err}");
    assert!(err.to_string().contains("tau"), "{err}");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "old contents\n");
    assert_eq!(
        other_files(dir.path(), &["run.csv", "not_a_dir"]),
        Vec::<String>::new()
    );
    // And a fresh PATH stays absent.
    let fresh = dir.path().join("fresh.csv");
    assert!(write_csv(&trace, &fresh).is_err());
    assert!(!fresh.exists());
}

#[test]
fn summary_json_has_the_documented_shape() {
    let mut trace = synthetic_trace(2, 1000);
    let mut summary = Summary::from_trace(&trace);
    summary
        .extra
        .insert("gains".into(), serde_json::json!({"kp": [1.0, 2.0]}));
    let v: serde_json::Value = serde_json::from_str(&summary_json(&summary)).unwrap();
    for key in [
        "robot",
        "plant",
        "dof",
        "joints",
        "duration",
        "steps",
        "status",
        "stopped_at",
        "stop_reason",
        "final",
        "metrics",
        "extra",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["dof"], 2);
    assert_eq!(v["steps"], 1000);
    assert_eq!(v["status"], "completed");
    assert!(v["stop_reason"].is_null());
    assert_eq!(v["extra"]["gains"]["kp"][1], 2.0);
    let last = trace.samples.last().unwrap();
    let close = |j: &serde_json::Value, x: f64| (j.as_f64().unwrap() - x).abs() <= 1e-15 * x.abs();
    assert!(close(&v["final"]["t"], last.t));
    assert!(close(&v["final"]["q"][1], last.q[1]));
    // serde_json's reader (without its float_roundtrip feature) may be off by an ulp; the text
    // itself carries the exact shortest form.
    let text = summary_json(&summary);
    assert!(text.contains(&format!("{}", last.force.z)), "{text}");
    assert!(close(&v["final"]["force"][2], last.force.z));
    for key in [
        "steady_state_error",
        "rms_error",
        "overshoot",
        "settling_time",
        "peak_tau",
        "final_force",
    ] {
        assert!(v["metrics"].get(key).is_some(), "missing metrics.{key}");
    }
    assert_eq!(v["metrics"]["peak_tau"].as_array().unwrap().len(), 2);

    // A run that blew up: NaN and infinity become null, the JSON stays valid, the reason shows.
    let mut s = Sample::zeros(1.0, 2);
    s.q = vec![f64::NAN, f64::INFINITY];
    s.extras = vec![];
    trace.samples.push(s);
    trace.stop(1.0, "joint 0 is NaN");
    let summary = Summary::from_trace(&trace);
    let text = summary_json(&summary);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(v["final"]["q"][0].is_null() && v["final"]["q"][1].is_null());
    assert_eq!(v["status"], "stopped");
    assert_eq!(v["stopped_at"], 1.0);
    assert_eq!(v["stop_reason"], "joint 0 is NaN");
    assert!(v["metrics"]["rms_error"][0].is_null());

    let dir = temp_dir();
    let path = dir.path().join("summary.json");
    write_summary(&summary, &path).unwrap();
    let back: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(back, v);
}

// ---------------------------------------------------------------- rerun

fn planar2() -> Model {
    armlab::testing::model("planar2")
}

fn objects() -> Vec<ViewerObject> {
    vec![
        ViewerObject {
            name: "table".into(),
            shape: Shape::Box {
                size: Vector3::new(0.5, 0.5, 0.5),
            },
            pose: Isometry3::translation(1.2, 0.0, 0.25),
            rgba: [0.6, 0.4, 0.2, 1.0],
        },
        ViewerObject {
            name: "cube".into(),
            shape: Shape::Box {
                size: Vector3::new(0.1, 0.1, 0.1),
            },
            pose: Isometry3::translation(1.2, 0.0, 0.55),
            rgba: [0.8, 0.1, 0.1, 1.0],
        },
    ]
}

/// Records a short planar2 swing to `path` through the whole recorder API.
fn record_planar2(path: &Path) -> Trace {
    let model = planar2();
    let mut data = Data::new(&model);
    let mut trace = Trace::new(model.name.clone(), "analytic", model.joint_names());
    let mut rec = RrdRecorder::create(path, "armlab_test").unwrap();
    let notes = rec.log_robot_geometry(&model).unwrap();
    assert!(notes.is_empty(), "{notes:?}");
    let objs = objects();
    assert!(rec.log_objects(&objs).unwrap().is_empty());
    rec.log_scene_text("## planar2\n\na short swing").unwrap();
    for k in 0..50 {
        let t = k as f64 * 0.01;
        let mut s = Sample::zeros(t, 2);
        s.q = vec![0.3 * t, -0.5 * t];
        s.q_ref = vec![0.5, -1.0];
        s.tau = vec![1.0 - t, 0.1];
        s.ee = ee_position(&model, &mut data, &s.q);
        s.extras = vec![("m_hat1".into(), 1.0 + t)];
        let contacts = if k > 25 {
            s.force = Vector3::new(0.0, 0.0, 5.0);
            vec![(s.ee, s.force)]
        } else {
            vec![]
        };
        let poses = all_frame_poses(&model, &mut data, &s.q);
        let cube = objs[1].pose * Isometry3::translation(0.0, 0.0, -0.001 * t);
        rec.log_step(t, &poses, &[objs[0].pose, cube], &s, &contacts)
            .unwrap();
        trace.push(s).unwrap();
    }
    rec.finish().unwrap();
    trace
}

/// The entity paths the module documents, for planar2 with a table, a cube and one extra.
fn documented_paths() -> Vec<String> {
    [
        "/world",
        "/world/robot/base",
        "/world/robot/base/geom0",
        "/world/robot/link1",
        "/world/robot/link1/geom0",
        "/world/robot/link2",
        "/world/robot/link2/geom0",
        "/world/robot/ee",
        "/world/objects/table",
        "/world/objects/cube",
        "/world/contacts/points",
        "/world/contacts/forces",
        "/scene",
        "/plots/q",
        "/plots/q_ref",
        "/plots/qd",
        "/plots/tau",
        "/plots/force",
        "/plots/ee",
        "/plots/signals",
    ]
    .map(String::from)
    .to_vec()
}

/// The recording in the file (besides it, the file holds at most its blueprint).
fn read_store(path: &Path) -> re_chunk_store::ChunkStore {
    let mut file = std::fs::File::open(path).unwrap();
    let stores = re_chunk_store::ChunkStore::from_rrd_reader(
        &re_chunk_store::ChunkStoreConfig::DEFAULT,
        &mut file,
    )
    .unwrap();
    let kinds: Vec<re_sdk::StoreKind> = stores.keys().map(|id| id.kind()).collect();
    assert_eq!(
        kinds
            .iter()
            .filter(|k| **k == re_sdk::StoreKind::Recording)
            .count(),
        1,
        "{kinds:?}"
    );
    assert!(kinds.len() <= 2, "{kinds:?}");
    stores
        .into_iter()
        .find(|(id, _)| id.kind() == re_sdk::StoreKind::Recording)
        .unwrap()
        .1
}

#[test]
fn rrd_contains_the_documented_entities() {
    let dir = temp_dir();
    let path = dir.path().join("run.rrd");
    let trace = record_planar2(&path);
    assert!(std::fs::metadata(&path).unwrap().len() > 0);
    assert_eq!(other_files(dir.path(), &["run.rrd"]), Vec::<String>::new());

    // Decode the file with rerun's own decoder (the chunk store the viewer uses): a check on
    // the recorded structure, independent of the on-disk compression.
    let store = read_store(&path);
    let entities: BTreeSet<String> = store
        .all_entities_sorted()
        .iter()
        .map(|e| e.to_string())
        .collect();
    for p in documented_paths() {
        assert!(entities.contains(&p), "{p} missing from {entities:?}");
    }
    // Nothing undocumented sneaks in (rerun's own bookkeeping lives under `/__…`).
    let documented: BTreeSet<String> = documented_paths().into_iter().collect();
    let unexpected: Vec<&String> = entities
        .iter()
        .filter(|e| !documented.contains(*e) && !e.starts_with("/__"))
        .collect();
    assert!(unexpected.is_empty(), "{unexpected:?}");

    // The right archetypes on the right timeline.
    let sim_time = re_sdk::TimelineName::from(armlab::record::TIMELINE);
    let ep = |s: &str| re_sdk::EntityPath::parse_forgiving(s);
    let has_temporal = |entity: &str, c: re_sdk::ComponentDescriptor| {
        store.entity_has_temporal_component_on_timeline(&sim_time, &ep(entity), c.component)
    };
    let has_static = |entity: &str, c: re_sdk::ComponentDescriptor| {
        store.entity_has_static_component(&ep(entity), c.component)
    };
    assert!(has_temporal(
        "world/robot/link2",
        re_sdk_types::archetypes::Transform3D::descriptor_quaternion()
    ));
    assert!(has_static(
        "world/robot/link1/geom0",
        re_sdk_types::archetypes::Cylinders3D::descriptor_lengths()
    ));
    assert!(has_static(
        "world/robot/link1/geom0",
        re_sdk_types::archetypes::Transform3D::descriptor_translation()
    ));
    assert!(has_static(
        "world/robot/base/geom0",
        re_sdk_types::archetypes::Boxes3D::descriptor_half_sizes()
    ));
    assert!(has_static(
        "world/objects/cube",
        re_sdk_types::archetypes::Boxes3D::descriptor_half_sizes()
    ));
    assert!(has_temporal(
        "world/objects/cube",
        re_sdk_types::archetypes::Transform3D::descriptor_translation()
    ));
    assert!(has_temporal(
        "world/contacts/forces",
        re_sdk_types::archetypes::Arrows3D::descriptor_vectors()
    ));
    for p in ["plots/q", "plots/tau", "plots/force", "plots/signals"] {
        assert!(
            has_temporal(p, re_sdk_types::archetypes::Scalars::descriptor_scalars()),
            "{p}"
        );
    }

    // The values themselves: every step of q1 and of the extra, at its time (a duration in ns),
    // exactly (rerun keeps scalars as f64). A group holds one line per joint or axis: line
    // `line` is instance `line` of each row.
    let series = |entity: &str, line: usize| -> Vec<(i64, f64)> {
        let scalars = re_sdk_types::archetypes::Scalars::descriptor_scalars().component;
        let mut rows: Vec<(i64, f64)> = store
            .iter_physical_chunks()
            .filter(|c| c.entity_path() == &ep(entity))
            .flat_map(|c| {
                let times: Vec<i64> = c
                    .iter_component_indices(sim_time, scalars)
                    .map(|(t, _)| t.as_i64())
                    .collect();
                let values: Vec<f64> = c
                    .iter_component::<re_sdk_types::components::Scalar>(scalars)
                    .map(|batch| batch[line].0 .0)
                    .collect();
                times.into_iter().zip(values).collect::<Vec<_>>()
            })
            .collect();
        rows.sort_by_key(|r| r.0);
        rows
    };
    let ns = |t: f64| (t * 1e9).round() as i64;
    let expected_q1: Vec<(i64, f64)> = trace.samples.iter().map(|s| (ns(s.t), s.q[1])).collect();
    assert_eq!(series("plots/q", 1), expected_q1);
    let expected_m: Vec<(i64, f64)> = trace
        .samples
        .iter()
        .map(|s| (ns(s.t), s.extras[0].1))
        .collect();
    assert_eq!(series("plots/signals", 0), expected_m);
    // The force group's fourth line is the magnitude.
    let magnitude: Vec<f64> = series("plots/force", 3).iter().map(|r| r.1).collect();
    let expected: Vec<f64> = trace.samples.iter().map(|s| s.force.norm()).collect();
    assert_eq!(magnitude, expected);

    // Contacts: one point per step from k = 26 on, none before (empty rows clear old arrows).
    let positions = re_sdk_types::archetypes::Points3D::descriptor_positions().component;
    let mut counts: Vec<(i64, usize)> = store
        .iter_physical_chunks()
        .filter(|c| c.entity_path() == &ep("world/contacts/points") && !c.is_static())
        .flat_map(|c| {
            let times: Vec<i64> = c
                .iter_component_indices(sim_time, positions)
                .map(|(t, _)| t.as_i64())
                .collect();
            let lens: Vec<usize> = c
                .iter_component::<re_sdk_types::components::Position3D>(positions)
                .map(|batch| batch.len())
                .collect();
            times.into_iter().zip(lens).collect::<Vec<_>>()
        })
        .collect();
    counts.sort_by_key(|r| r.0);
    let expected: Vec<(i64, usize)> = trace
        .samples
        .iter()
        .enumerate()
        .map(|(k, s)| (ns(s.t), usize::from(k > 25)))
        .collect();
    assert_eq!(counts, expected);
}

#[test]
fn unfinished_or_misused_recorder_leaves_no_file() {
    let dir = temp_dir();
    let path = dir.path().join("run.rrd");
    let model = planar2();
    let mut data = Data::new(&model);
    {
        let mut rec = RrdRecorder::create(&path, "armlab_test").unwrap();
        rec.log_robot_geometry(&model).unwrap();
        // Wrong number of frame poses: a clear error, not a panic.
        let poses = all_frame_poses(&model, &mut data, &[0.0, 0.0]);
        let err = rec
            .log_step(0.0, &poses[1..], &[], &Sample::zeros(0.0, 2), &[])
            .unwrap_err();
        assert!(err.to_string().contains("frame poses"), "{err}");
        // Dropped without finish.
    }
    assert!(!path.exists());
    assert_eq!(other_files(dir.path(), &[]), Vec::<String>::new());

    // A path in a missing directory fails up front, naming the path.
    let bad: PathBuf = dir.path().join("missing").join("run.rrd");
    let err = RrdRecorder::create(&bad, "armlab_test").err().unwrap();
    assert!(err.to_string().contains("run.rrd"), "{err}");
}

#[test]
#[ignore = "timing probe: cargo test --test record rrd_timing_probe -- --ignored --nocapture"]
fn rrd_timing_probe() {
    let dir = temp_dir();
    let path = dir.path().join("run.rrd");
    let model = planar2();
    let mut data = Data::new(&model);
    let mut rec = RrdRecorder::create(&path, "armlab_test").unwrap();
    rec.log_robot_geometry(&model).unwrap();
    rec.log_objects(&objects()).unwrap();
    let start = std::time::Instant::now();
    for k in 0..3000 {
        let t = k as f64 * 1e-3;
        let mut s = Sample::zeros(t, 2);
        s.q = vec![0.3 * t, -0.5 * t];
        let poses = all_frame_poses(&model, &mut data, &s.q);
        rec.log_step(t, &poses, &[], &s, &[]).unwrap();
    }
    let logged = start.elapsed();
    rec.finish().unwrap();
    eprintln!(
        "3000 steps: log {:?}, total {:?}, {} bytes",
        logged,
        start.elapsed(),
        std::fs::metadata(&path).unwrap().len()
    );
}

#[test]
fn meshes_are_logged_when_readable_and_reported_otherwise() {
    let dir = temp_dir();
    let stl = dir.path().join("tri.stl");
    std::fs::write(
        &stl,
        "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n\
         endloop\nendfacet\nendsolid t\n",
    )
    .unwrap();
    let mut model = planar2();
    let mesh = |path: PathBuf| Shape::Mesh {
        path,
        scale: Vector3::new(0.001, 0.001, 0.001),
    };
    // link1's visual becomes a readable STL, link2's a missing file, the base's a missing .dae;
    // the collision geometry stays as the URDF has it (primitives on link1 and link2).
    for g in &mut model.geometries {
        if g.role != armlab::robot::GeometryRole::Visual {
            continue;
        }
        let link = model.frames[g.frame].name.as_str();
        g.shape = match link {
            "link1" => mesh(stl.clone()),
            "link2" => mesh(dir.path().join("missing.stl")),
            _ => mesh(dir.path().join("base.dae")),
        };
    }
    let path = dir.path().join("mesh.rrd");
    let mut rec = RrdRecorder::create(&path, "armlab_test").unwrap();
    let notes = rec.log_robot_geometry(&model).unwrap();
    rec.finish().unwrap();
    // One note per unusable visual (link2: missing, base: a missing .dae); link1's mesh is
    // logged as triangles.
    assert_eq!(notes.len(), 2, "{notes:?}");
    assert!(notes.iter().any(|n| n.contains("missing.stl")), "{notes:?}");
    assert!(notes.iter().any(|n| n.contains("base.dae")), "{notes:?}");
    let store = read_store(&path);
    let link1 = re_sdk::EntityPath::parse_forgiving("world/robot/link1/geom0");
    assert!(store.entity_has_static_component(
        &link1,
        re_sdk_types::archetypes::Mesh3D::descriptor_vertex_positions().component
    ));
    // link2's visual cannot be read: its collision geometry is shown instead.
    let link2 = re_sdk::EntityPath::parse_forgiving("world/robot/link2/geom0");
    let shapes = [
        re_sdk_types::archetypes::Boxes3D::descriptor_half_sizes().component,
        re_sdk_types::archetypes::Cylinders3D::descriptor_lengths().component,
        re_sdk_types::archetypes::Capsules3D::descriptor_lengths().component,
        re_sdk_types::archetypes::Ellipsoids3D::descriptor_half_sizes().component,
    ];
    assert!(
        shapes
            .iter()
            .any(|c| store.entity_has_static_component(&link2, *c)),
        "link2 shows no collision shape"
    );
}

/// Runs `scene` (a shipped one, with overrides) on the analytic plant, streaming its CSV to
/// `csv` and keeping its trace.
fn streamed_run(scene: &str, overrides: &[&str], csv: &Path) -> armlab::run::Finished {
    use armlab::run::RunBuilder;
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(scene);
    let sets: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let scene = armlab::scene::Scene::load(&path, &sets).unwrap();
    RunBuilder::new(&scene)
        .plant(armlab::scene::PlantKind::Analytic)
        .csv(csv)
        .trace(true)
        .build()
        .and_then(|r| r.finish())
        .unwrap()
}

#[test]
fn streamed_csv_and_online_summary_equal_the_whole_trace_ones() {
    // The CSV written row by row while the run goes is byte for byte the one written from the
    // kept trace afterwards, and the online metrics are bit for bit those of the whole trace.
    let dir = tempfile::tempdir().unwrap();
    let mut compared = 0;
    for (scene, overrides) in [
        ("planar2_hold.toml", &[][..]),
        (
            "planar2_hold.toml",
            &["controller.kind=\"adaptive_mass\""][..],
        ),
        ("scara3_compliance_soft.toml", &[][..]),
        ("scara3_force_pi.toml", &[][..]),
        ("pendulum1_slotine_li.toml", &[][..]),
    ] {
        let streamed = dir.path().join("streamed.csv");
        let done = streamed_run(scene, overrides, &streamed);
        let trace = &done.trace;
        let whole = dir.path().join("whole.csv");
        write_csv(trace, &whole).unwrap();
        assert_eq!(
            std::fs::read(&streamed).unwrap(),
            std::fs::read(&whole).unwrap(),
            "{scene} {overrides:?}: streamed CSV differs"
        );
        let mut expected = Summary::from_trace(trace);
        expected.extra = done.summary.extra.clone();
        assert_eq!(
            summary_json(&done.summary),
            summary_json(&expected),
            "{scene} {overrides:?}: online summary differs"
        );
        compared += 1;
    }
    assert_eq!(compared, 5);
    // Only the two target files remain: no temporary sibling is left behind.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn a_run_that_stops_early_keeps_its_csv_and_reports_against_its_plan() {
    // 1e7 N m on a 1 kg link exceeds the blow-up speed within milliseconds; the rows recorded
    // until the stop are committed, and the summary says where it stopped.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("stopped.csv");
    let done = streamed_run(
        "planar2_free_fall.toml",
        &[
            "controller.kind=\"torque\"",
            "controller.torque.tau=[1e7,0]",
        ],
        &csv,
    );
    let trace = done.trace;
    assert_eq!(
        done.summary.status, "stopped",
        "{:?}",
        done.summary.stop_reason
    );
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
    assert_eq!(rows, trace.samples.len() + 1);
    assert_eq!(done.summary.steps, trace.samples.len());
    // Stopped long before the planned last 10 %: no steady-state window was reached.
    assert!(done
        .summary
        .metrics
        .steady_state_error
        .iter()
        .all(|e| e.is_nan()));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn an_unfinished_csv_stream_leaves_no_file() {
    use armlab::record::{Columns, CsvStream};
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("never.csv");
    let columns = Columns {
        dof: 2,
        filtered_force: false,
        extra_names: vec![],
        bodies: vec![],
    };
    let mut stream = CsvStream::create(&path, columns).unwrap();
    stream.write(&Sample::zeros(0.0, 2)).unwrap();
    // A sample of the wrong shape is refused...
    assert!(stream.write(&Sample::zeros(0.001, 3)).is_err());
    // ... and dropping the stream unfinished removes its temporary file.
    drop(stream);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
