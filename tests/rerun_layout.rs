//! What a person sees when they open a recording (issue 16): the `.rrd` files that `armlab run`
//! and `armlab compare --rrd` write, decoded with rerun's own reader (no viewer needed), carry a
//! blueprint with the 3D world, time-series views and the scene text; their series are grouped
//! (one entity per group, one line per joint or axis); and every link with geometry has a shape.
//! The real arms are the example-robot-data UR5 and Panda from the Python peers' venv
//! (`ARMLAB_VENV`, default `~/.cache/armlab-venv`), skipped with a message when it is absent.

use armlab::compare::compare_scene_recorded;
use armlab::multibody::Model;
use armlab::run::{prepare, RrdOptions, RunBuilder};
use armlab::scene::{PlantKind, Scene};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const SHAPES: [&str; 6] = [
    "rerun.archetypes.Boxes3D",
    "rerun.archetypes.Cylinders3D",
    "rerun.archetypes.Ellipsoids3D",
    "rerun.archetypes.Capsules3D",
    "rerun.archetypes.Mesh3D",
    "rerun.archetypes.Asset3D",
];

/// A decoded `.rrd`: the recording's archetypes per entity and the blueprint's view classes.
struct Decoded {
    archetypes: BTreeMap<re_sdk::EntityPath, BTreeSet<String>>,
    /// Class of every view in the blueprint ("3D", "TimeSeries", "TextDocument", ...).
    view_classes: Vec<String>,
    /// Each view's query expressions (`+ /plots/q`, ...), per view.
    queries: BTreeMap<re_sdk::EntityPath, Vec<String>>,
}

fn decode(path: &Path) -> Decoded {
    let mut file = std::fs::File::open(path).unwrap();
    let stores = re_chunk_store::ChunkStore::from_rrd_reader(
        &re_chunk_store::ChunkStoreConfig::DEFAULT,
        &mut file,
    )
    .unwrap();
    let mut archetypes: BTreeMap<re_sdk::EntityPath, BTreeSet<String>> = BTreeMap::new();
    let mut view_classes = Vec::new();
    let mut queries: BTreeMap<re_sdk::EntityPath, Vec<String>> = BTreeMap::new();
    for (id, store) in &stores {
        for chunk in store.iter_physical_chunks() {
            match id.kind() {
                re_sdk::StoreKind::Recording => {
                    let names = archetypes.entry(chunk.entity_path().clone()).or_default();
                    for d in chunk.component_descriptors() {
                        if let Some(a) = d.archetype {
                            names.insert(a.to_string());
                        }
                    }
                }
                re_sdk::StoreKind::Blueprint => {
                    // The SDK's blueprint archetypes are not public; their components are
                    // found by name.
                    let named = |name: &str| {
                        chunk
                            .component_descriptors()
                            .find(|d| d.component.as_str() == name)
                            .map(|d| d.component)
                    };
                    if let Some(c) = named("ViewBlueprint:class_identifier") {
                        for batch in
                            chunk.iter_component::<re_sdk::blueprint::components::ViewClass>(c)
                        {
                            view_classes.extend(batch.iter().map(|c| c.0.to_string()));
                        }
                    }
                    let Some(c) = named("ViewContents:query") else {
                        continue;
                    };
                    for batch in
                        chunk.iter_component::<re_sdk::blueprint::components::QueryExpression>(c)
                    {
                        queries
                            .entry(chunk.entity_path().clone())
                            .or_default()
                            .extend(batch.iter().map(|q| q.0.to_string()));
                    }
                }
            }
        }
    }
    Decoded {
        archetypes,
        view_classes,
        queries,
    }
}

impl Decoded {
    fn assert_blueprint(&self, what: &str) {
        for class in ["3D", "TimeSeries", "TextDocument"] {
            assert!(
                self.view_classes.iter().any(|c| c == class),
                "{what}: no {class} view in the blueprint: {:?}",
                self.view_classes
            );
        }
        assert!(
            self.view_showing(&["+ /plots/q"]),
            "{what}: no view shows plots/q: {:?}",
            self.queries
        );
    }

    /// Whether one view's query names all of `entities`.
    fn view_showing(&self, entities: &[&str]) -> bool {
        self.queries
            .values()
            .any(|q| entities.iter().all(|e| q.iter().any(|x| x == e)))
    }

    /// At most one entity per group: every Scalars entity is `plots/<group>`, and the joint
    /// and ee groups are there.
    fn assert_grouped(&self, what: &str) {
        let scalars: Vec<String> = self
            .archetypes
            .iter()
            .filter(|(_, a)| a.contains("rerun.archetypes.Scalars"))
            .map(|(e, _)| e.to_string())
            .collect();
        for s in &scalars {
            let parts: Vec<&str> = s.trim_start_matches('/').split('/').collect();
            assert!(
                parts.len() == 2 && parts[0] == "plots",
                "{what}: {s} is not a group"
            );
        }
        for g in [
            "/plots/q",
            "/plots/qd",
            "/plots/tau",
            "/plots/force",
            "/plots/ee",
        ] {
            assert!(
                scalars.iter().any(|s| s == g),
                "{what}: {g} missing: {scalars:?}"
            );
        }
    }

    /// Every link of `model` with geometry has a shape archetype under `world/<root>/<link>`.
    fn assert_links_drawn(&self, model: &Model, root: &str, what: &str) {
        let mut with_geometry = 0;
        for (fi, frame) in model.frames.iter().enumerate() {
            if !model.geometries.iter().any(|g| g.frame == fi) {
                continue;
            }
            with_geometry += 1;
            let link = re_sdk::EntityPath::new(vec![
                re_sdk::EntityPathPart::new("world"),
                re_sdk::EntityPathPart::new(root),
                re_sdk::EntityPathPart::new(frame.name.as_str()),
            ]);
            let drawn = self.archetypes.iter().any(|(e, a)| {
                e.is_descendant_of(&link) && a.iter().any(|n| SHAPES.contains(&n.as_str()))
            });
            assert!(
                drawn,
                "{what}: link {} has geometry but no shape",
                frame.name
            );
        }
        assert!(with_geometry > 0, "{what}: no link has geometry");
    }
}

fn shipped(scene: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(scene)
}

/// Runs `scene` (0.05 s of it: the layout does not depend on the length) into `rrd`.
fn record(scene: &Scene, kind: PlantKind, rrd: &Path) -> std::sync::Arc<Model> {
    let prepared = prepare(scene).unwrap();
    RunBuilder::new(scene)
        .prepared(prepared)
        .plant(kind)
        .rrd(rrd)
        .build()
        .and_then(|r| r.finish())
        .unwrap()
        .model
}

fn short(path: &Path, extra: &[&str]) -> Scene {
    let mut sets = vec!["plant.duration=0.05".to_string()];
    sets.extend(extra.iter().map(|s| s.to_string()));
    Scene::load(path, &sets).unwrap()
}

#[test]
fn scara3_recordings_have_the_layout_grouped_series_and_every_link() {
    let dir = tempfile::tempdir().unwrap();
    let mut checked = 0;
    for entry in std::fs::read_dir(shipped("")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if !name.starts_with("scara3_") {
            continue;
        }
        let rrd = dir.path().join(name.replace(".toml", ".rrd"));
        let model = record(&short(&path, &[]), PlantKind::Rapier, &rrd);
        let d = decode(&rrd);
        d.assert_blueprint(&name);
        d.assert_grouped(&name);
        d.assert_links_drawn(&model, "robot", &name);
        assert!(
            d.archetypes
                .get(&re_sdk::EntityPath::from("scene"))
                .is_some_and(|a| a.contains("rerun.archetypes.TextDocument")),
            "{name}: no scene text"
        );
        checked += 1;
    }
    // The shipped scara3 scenes (20 when this test was written; more may come).
    assert!(checked >= 20, "only {checked} scara3 scenes");
}

#[test]
fn compare_recording_has_both_arms_and_shared_joint_plots() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("compare.rrd");
    let scene = short(&shipped("scara3_compliance_soft.toml"), &[]);
    let rrd_options = RrdOptions {
        path: Some(rrd.clone()),
        spawn: false,
    };
    let c = compare_scene_recorded(&scene, &rrd_options).unwrap();
    assert_eq!(c.divergence.max_abs.len(), 3);
    let d = decode(&rrd);
    d.assert_blueprint("compare");
    d.assert_grouped("compare");
    let model = prepare(&scene).unwrap().model;
    d.assert_links_drawn(&model, "robot", "compare (rapier)");
    d.assert_links_drawn(&model, "analytic", "compare (analytic ghost)");
    // The ghost's joint positions share the view of the rapier arm's.
    for g in ["q", "qd", "tau"] {
        let (own, ghost) = (format!("+ /plots/{g}"), format!("+ /plots/{g}_analytic"));
        assert!(d.view_showing(&[&own, &ghost]), "{g}: {:?}", d.queries);
    }

    // A scene that cannot be built: the same error as without --rrd, nothing written.
    let broken = short(
        &shipped("scara3_wall_contact.toml"),
        &["robot.q0=[0.0, 1.2]"],
    );
    let bad = dir.path().join("broken.rrd");
    let with = compare_scene_recorded(
        &broken,
        &RrdOptions {
            path: Some(bad.clone()),
            spawn: false,
        },
    )
    .err()
    .unwrap()
    .to_string();
    let without = armlab::compare::compare_scene(&broken)
        .err()
        .unwrap()
        .to_string();
    assert_eq!(with, without);
    assert!(!bad.exists());
}

/// The example-robot-data robots directory, if the venv is there.
fn robots_dir() -> Option<PathBuf> {
    let venv = std::env::var_os("ARMLAB_VENV")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| Path::new(&h).join(".cache/armlab-venv")))?;
    for entry in std::fs::read_dir(venv.join("lib")).ok()? {
        let dir = entry
            .ok()?
            .path()
            .join("site-packages/cmeel.prefix/share/example-robot-data/robots");
        if dir.is_dir() {
            return Some(dir);
        }
    }
    None
}

/// A joint PD hold of `urdf` at `q0` (gravity compensated), written next to the recording.
fn hold_scene(dir: &Path, urdf: &Path, ee: &str, q0: &[f64]) -> Scene {
    let q = format!("{q0:?}");
    let text = format!(
        "name = \"hold\"\ndescription = \"a joint PD hold\"\n\n[robot]\nurdf = {urdf:?}\nee = {ee:?}\nq0 = {q}\n\n\
         [plant]\nkind = \"rapier\"\ndt = 0.001\nduration = 0.05\n\n\
         [controller]\nkind = \"pd\"\nkp = 100.0\nkd = 10.0\ngravity = \"model\"\n\n\
         [reference]\nkind = \"hold\"\ntarget = {q}\n"
    );
    let path = dir.join("hold.toml");
    std::fs::write(&path, text).unwrap();
    Scene::load(&path, &[]).unwrap()
}

#[test]
fn example_robot_data_ur5_and_panda_show_every_link() {
    let Some(robots) = robots_dir() else {
        eprintln!("skipped: no example-robot-data under $ARMLAB_VENV or ~/.cache/armlab-venv");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for (urdf, ee, q0) in [
        (
            "ur_description/urdf/ur5_robot.urdf",
            "tool0",
            vec![0.0, -1.57, 1.57, -1.57, -1.57, 0.0],
        ),
        (
            "panda_description/urdf/panda.urdf",
            "panda_hand",
            vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.02, 0.02],
        ),
    ] {
        let path = robots.join(urdf);
        let scene = hold_scene(dir.path(), &path, ee, &q0);
        let rrd = dir.path().join("arm.rrd");
        let model = record(&scene, PlantKind::Rapier, &rrd);
        let d = decode(&rrd);
        d.assert_blueprint(urdf);
        d.assert_grouped(urdf);
        d.assert_links_drawn(&model, "robot", urdf);
        // The meshes are COLLADA visuals: drawn as triangles, not skipped.
        let meshes = d
            .archetypes
            .values()
            .filter(|a| a.contains("rerun.archetypes.Mesh3D"))
            .count();
        assert!(meshes >= 7, "{urdf}: only {meshes} meshes");
    }
}
