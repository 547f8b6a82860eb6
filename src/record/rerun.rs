//! rerun recordings of a run (`armlab run --rrd PATH [--spawn]`).
//!
//! Entity paths (all 3D data in world coordinates, z up, metres; time on the `sim_time` timeline,
//! seconds):
//!
//! | path | what | when |
//! | --- | --- | --- |
//! | `world` | ViewCoordinates (right-handed, z up) | static |
//! | `world/robot/<link>` | Transform3D: the link frame's world pose (every URDF link) | each step |
//! | `world/robot/<link>/geom<k>` | Transform3D (the geometry's origin in the link frame) + shape: Boxes3D, Cylinders3D (along z), Ellipsoids3D (spheres), Capsules3D, or Asset3D (meshes, scale via InstancePoses3D). Visual geometry; Collision where a link has no visual. | static |
//! | `world/objects/<name>` | shape of a world object (static) + Transform3D of its pose (at creation, then each step) | static / each step |
//! | `world/contacts/points` | Points3D: contact points | each step |
//! | `world/contacts/forces` | Arrows3D from each contact point: force on the robot × [`FORCE_ARROW_SCALE`] (0.01 m/N) | each step |
//! | `plots/q/<i>`, `plots/qd/<i>`, `plots/q_ref/<i>`, `plots/tau/<i>` | Scalars per joint i (rad or m, rad/s or m/s, N m or N) | each step |
//! | `plots/force/{x,y,z}` | Scalars: contact force on the robot, world frame, N | each step |
//! | `plots/force_filtered/{x,y,z}` | Scalars: the controller's filtered force, if any | each step |
//! | `plots/ee/{x,y,z}` | Scalars: end-effector position, m | each step |
//! | `plots/extra/<name>` | Scalars: each named extra of the sample | each step |
//!
//! Link and object names are single path parts (escaped by rerun if they contain `/` or spaces).
//! A file recording is written to a temporary sibling and renamed onto PATH by [`RrdRecorder::finish`];
//! a recorder dropped without `finish` removes it. Steps are buffered and sent as columns
//! (`send_columns`, one chunk per entity) every 250 steps and at `finish`: a live viewer sees
//! the run in 0.25 s slices of simulated time at dt = 1 ms.

use super::atomic::{commit, temporary_sibling};
use super::{RecordError, Sample};
use crate::robot::{GeometryRole, Model, Shape};
use ::rerun::{
    archetypes, components, datatypes, AsComponents, EntityPath, EntityPathPart, RecordingStream,
    RecordingStreamBuilder,
};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use std::path::{Path, PathBuf};

/// Name of the rerun timeline that carries simulated time (seconds).
pub const TIMELINE: &str = "sim_time";
/// Length of a contact force arrow per newton, m/N.
pub const FORCE_ARROW_SCALE: f64 = 0.01;

/// A world object as the viewer shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewerObject {
    /// Entity name under `world/objects/`.
    pub name: String,
    /// Shape in the object's own frame (boxes centred, cylinders along z).
    pub shape: Shape,
    /// Initial pose in the world.
    pub pose: Isometry3<f64>,
    pub rgba: [f64; 4],
}

/// Steps buffered before they are sent as columns (one chunk per entity). One `log` call per
/// entity per step cost about 120 µs per planar2 step here, several times the simulation step
/// itself; columns cost a small fraction of that and still reach a live viewer every 0.25 s of
/// simulated time at dt = 1 ms.
const FLUSH_EVERY: usize = 250;

/// The scalar series of a trace, fixed by the first step: entity paths in the order that
/// [`series_values`] produces values.
struct Series {
    paths: Vec<EntityPath>,
    dof: usize,
    extra_names: Vec<String>,
    filtered_force: bool,
}

/// A sample's scalar values in [`Series`] order: q, qd, q_ref, tau, force, [force_filtered], ee,
/// extras.
fn series_values(s: &Sample) -> impl Iterator<Item = f64> + '_ {
    s.q.iter()
        .chain(&s.qd)
        .chain(&s.q_ref)
        .chain(&s.tau)
        .chain(s.force.iter())
        .chain(s.force_filtered.iter().flat_map(|f| f.iter()))
        .chain(s.ee.iter())
        .chain(s.extras.iter().map(|(_, v)| v))
        .copied()
}

/// Steps not yet sent.
#[derive(Default)]
struct Pending {
    t: Vec<f64>,
    /// `[link][step]`.
    link_poses: Vec<Vec<Isometry3<f64>>>,
    /// Times of the steps that gave object poses (objects may be left out of a step).
    object_t: Vec<f64>,
    /// `[object][step]`.
    object_poses: Vec<Vec<Isometry3<f64>>>,
    /// `[series][step]`.
    scalars: Vec<Vec<f64>>,
    /// Contacts per step, and their points and arrows back to back.
    contact_counts: Vec<usize>,
    contact_points: Vec<[f32; 3]>,
    contact_arrows: Vec<[f32; 3]>,
}

/// Streams a run to an `.rrd` file and/or a spawned viewer.
pub struct RrdRecorder {
    /// `None` only after `finish` (or while dropping).
    stream: Option<RecordingStream>,
    /// Target path and its temporary sibling, for file recordings.
    file: Option<(PathBuf, PathBuf)>,
    /// `world/robot/<link>` for every model frame, from [`Self::log_robot_geometry`].
    link_paths: Vec<EntityPath>,
    /// `world/objects/<name>`, from [`Self::log_objects`].
    object_paths: Vec<EntityPath>,
    series: Option<Series>,
    pending: Pending,
    /// Time of the latest step, where static-looking but time-stamped data is placed.
    t: f64,
}

fn path(parts: &[&str]) -> EntityPath {
    EntityPath::new(parts.iter().map(|p| EntityPathPart::new(*p)).collect())
}

fn xyz(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn color(rgba: [f64; 4]) -> components::Color {
    let c = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    components::Color::from_unmultiplied_rgba(c(rgba[0]), c(rgba[1]), c(rgba[2]), c(rgba[3]))
}

fn quaternion(r: &UnitQuaternion<f64>) -> datatypes::Quaternion {
    let q = r.coords; // (i, j, k, w)
    datatypes::Quaternion::from_xyzw([q.x as f32, q.y as f32, q.z as f32, q.w as f32])
}

fn transform(pose: &Isometry3<f64>) -> archetypes::Transform3D {
    archetypes::Transform3D::from_translation_rotation(
        xyz(&pose.translation.vector),
        quaternion(&pose.rotation),
    )
}

/// Mesh formats the viewer can display (by file extension).
const VIEWER_MESH_EXTENSIONS: [&str; 4] = ["glb", "gltf", "obj", "stl"];

impl RrdRecorder {
    /// A recording written to the `.rrd` file `path` (complete once [`Self::finish`] returns).
    pub fn create(path: &Path, app_id: &str) -> Result<Self, RecordError> {
        Self::open(app_id, Some(path), false)
    }

    /// A recording streamed to a newly spawned viewer (`rerun` must be on PATH).
    pub fn spawn(app_id: &str) -> Result<Self, RecordError> {
        Self::open(app_id, None, true)
    }

    /// A recording to a file, a spawned viewer, or both.
    pub fn open(app_id: &str, file: Option<&Path>, spawn: bool) -> Result<Self, RecordError> {
        let target = file.map(|p| (p.to_path_buf(), temporary_sibling(p)));
        let where_ = || match file {
            Some(p) => p.display().to_string(),
            None => "viewer".to_string(),
        };
        let err = |reason: String| RecordError::Rerun {
            path: where_(),
            reason,
        };
        // Forced on: the user asked for a recording, whatever RERUN=off says.
        let app = ::rerun::ApplicationId::try_new(app_id)
            .map_err(|e| err(format!("application id {app_id:?}: {e}")))?;
        let builder = RecordingStreamBuilder::new(app).enabled(true);
        let stream = match (&target, spawn) {
            (Some((_, tmp)), false) => builder.save(tmp).map_err(|e| err(e.to_string()))?,
            (None, true) => builder.spawn().map_err(|e| err(e.to_string()))?,
            (Some((_, tmp)), true) => {
                let info = ::rerun::spawn(&::rerun::SpawnOptions::default())
                    .map_err(|e| err(format!("cannot spawn a viewer: {e}")))?;
                let url = format!("rerun+http://127.0.0.1:{}/proxy", info.port);
                let uri = url
                    .parse()
                    .map_err(|e| err(format!("viewer address {url}: {e}")))?;
                let file_sink =
                    ::rerun::sink::FileSink::new(tmp).map_err(|e| err(e.to_string()))?;
                let grpc_sink = ::rerun::sink::GrpcSink::new(uri);
                builder
                    .set_sinks((file_sink, grpc_sink))
                    .map_err(|e| err(e.to_string()))?
            }
            (None, false) => return Err(err("neither a file nor a viewer was requested".into())),
        };
        let rec = Self {
            stream: Some(stream),
            file: target,
            link_paths: Vec::new(),
            object_paths: Vec::new(),
            series: None,
            pending: Pending::default(),
            t: 0.0,
        };
        rec.log_static(
            &path(&["world"]),
            &archetypes::ViewCoordinates::RIGHT_HAND_Z_UP(),
        )?;
        Ok(rec)
    }

    fn error(&self, reason: String) -> RecordError {
        RecordError::Rerun {
            path: match &self.file {
                Some((p, _)) => p.display().to_string(),
                None => "viewer".to_string(),
            },
            reason,
        }
    }

    fn stream(&self) -> Result<&RecordingStream, RecordError> {
        self.stream
            .as_ref()
            .ok_or_else(|| self.error("recording already finished".into()))
    }

    fn log_static(&self, entity: &EntityPath, what: &dyn AsComponents) -> Result<(), RecordError> {
        self.stream()?
            .log_static(entity.clone(), what)
            .map_err(|e| self.error(format!("{entity}: {e}")))
    }

    fn log(&self, entity: &EntityPath, what: &dyn AsComponents) -> Result<(), RecordError> {
        self.stream()?
            .log(entity.clone(), what)
            .map_err(|e| self.error(format!("{entity}: {e}")))
    }

    fn set_time(&mut self, t: f64) -> Result<(), RecordError> {
        self.t = t;
        self.stream()?.set_duration_secs(TIMELINE, t);
        Ok(())
    }

    /// Logs `shape` statically at `entity`: the archetype, and for meshes their scale as an
    /// instance pose (so that a Transform3D on the same entity stays free for the pose).
    /// Returns a note when the shape cannot be shown (mesh missing or in a format the viewer
    /// does not read).
    fn log_shape(
        &self,
        entity: &EntityPath,
        shape: &Shape,
        rgba: [f64; 4],
    ) -> Result<Option<String>, RecordError> {
        let c = color(rgba);
        let solid = components::FillMode::Solid;
        match shape {
            Shape::Box { size } => {
                let half = xyz(&(size * 0.5));
                self.log_static(
                    entity,
                    &archetypes::Boxes3D::from_half_sizes([half])
                        .with_colors([c])
                        .with_fill_mode(solid),
                )?;
            }
            Shape::Cylinder { radius, length } => {
                // rerun cylinders are centred and along z, like URDF's.
                self.log_static(
                    entity,
                    &archetypes::Cylinders3D::from_lengths_and_radii(
                        [*length as f32],
                        [*radius as f32],
                    )
                    .with_colors([c])
                    .with_fill_mode(solid),
                )?;
            }
            Shape::Sphere { radius } => {
                self.log_static(
                    entity,
                    &archetypes::Ellipsoids3D::from_radii([*radius as f32])
                        .with_colors([c])
                        .with_fill_mode(solid),
                )?;
            }
            Shape::Capsule { radius, length } => {
                // rerun capsules run from the origin to +z·length; ours are centred on the origin.
                self.log_static(
                    entity,
                    &archetypes::Capsules3D::from_lengths_and_radii(
                        [*length as f32],
                        [*radius as f32],
                    )
                    .with_translations([[0.0, 0.0, -0.5 * *length as f32]])
                    .with_colors([c])
                    .with_fill_mode(solid),
                )?;
            }
            Shape::Mesh { path: file, scale } => {
                let ext = file
                    .extension()
                    .map(|e| e.to_string_lossy().to_lowercase())
                    .unwrap_or_default();
                if !VIEWER_MESH_EXTENSIONS.contains(&ext.as_str()) {
                    return Ok(Some(format!(
                        "{entity}: mesh {}: the viewer reads only .glb, .gltf, .obj and .stl; skipped",
                        file.display()
                    )));
                }
                let asset = match archetypes::Asset3D::from_file_path(file) {
                    Ok(a) => a,
                    Err(e) => {
                        return Ok(Some(format!(
                            "{entity}: mesh {}: {e}; skipped",
                            file.display()
                        )))
                    }
                };
                self.log_static(entity, &asset.with_albedo_factor(c.0))?;
                self.log_static(
                    entity,
                    &archetypes::InstancePoses3D::new().with_scales([xyz(scale)]),
                )?;
            }
        }
        Ok(None)
    }

    /// Logs every link's geometry statically under `world/robot/<link>/geom<k>` (see the module
    /// docs) and remembers the link names for [`Self::log_step`]. Returns one note per geometry
    /// that cannot be shown.
    pub fn log_robot_geometry(&mut self, model: &Model) -> Result<Vec<String>, RecordError> {
        self.link_paths = model
            .frames
            .iter()
            .map(|f| path(&["world", "robot", &f.name]))
            .collect();
        let mut notes = Vec::new();
        for (fi, link) in self.link_paths.iter().enumerate() {
            let on_link = |role| {
                model
                    .geometries
                    .iter()
                    .filter(move |g| g.frame == fi && g.role == role)
            };
            let role = if on_link(GeometryRole::Visual).next().is_some() {
                GeometryRole::Visual
            } else {
                GeometryRole::Collision
            };
            for (k, g) in on_link(role).enumerate() {
                let entity = link.join(&path(&[&format!("geom{k}")]));
                self.log_static(&entity, &transform(&g.origin))?;
                let rgba = g.rgba.unwrap_or([0.7, 0.7, 0.7, 1.0]);
                notes.extend(self.log_shape(&entity, &g.shape, rgba)?);
            }
        }
        Ok(notes)
    }

    /// Logs the world objects under `world/objects/<name>`: shapes statically, initial poses at
    /// the current time (0 before the first step). Returns notes as
    /// [`Self::log_robot_geometry`] does.
    pub fn log_objects(&mut self, objects: &[ViewerObject]) -> Result<Vec<String>, RecordError> {
        self.set_time(self.t)?;
        self.object_paths = objects
            .iter()
            .map(|o| path(&["world", "objects", &o.name]))
            .collect();
        let mut notes = Vec::new();
        for (o, entity) in objects.iter().zip(&self.object_paths) {
            notes.extend(self.log_shape(entity, &o.shape, o.rgba)?);
            self.log(entity, &transform(&o.pose))?;
        }
        Ok(notes)
    }

    /// Fixes the scalar series from the first step and logs their legend names and the static
    /// look of the contact entities.
    fn declare_series(&mut self, sample: &Sample) -> Result<(), RecordError> {
        let n = sample.q.len();
        let mut named: Vec<(EntityPath, String)> = Vec::new();
        for group in ["q", "qd", "q_ref", "tau"] {
            for i in 0..n {
                named.push((
                    path(&["plots", group, &i.to_string()]),
                    format!("{group}{i}"),
                ));
            }
        }
        let mut xyz_groups = vec!["force"];
        if sample.force_filtered.is_some() {
            xyz_groups.push("force_filtered");
        }
        xyz_groups.push("ee");
        for group in xyz_groups {
            for axis in ["x", "y", "z"] {
                named.push((path(&["plots", group, axis]), format!("{group} {axis}")));
            }
        }
        for (name, _) in &sample.extras {
            named.push((path(&["plots", "extra", name]), name.clone()));
        }
        for (p, name) in &named {
            self.log_static(
                p,
                &archetypes::SeriesLines::new().with_names([name.clone()]),
            )?;
        }
        let red = components::Color::from_rgb(230, 40, 40);
        self.log_static(
            &path(&["world", "contacts", "points"]),
            &archetypes::Points3D::update_fields()
                .with_radii([0.01])
                .with_colors([red]),
        )?;
        self.log_static(
            &path(&["world", "contacts", "forces"]),
            &archetypes::Arrows3D::update_fields().with_colors([red]),
        )?;
        self.pending.scalars = vec![Vec::new(); named.len()];
        self.series = Some(Series {
            paths: named.into_iter().map(|(p, _)| p).collect(),
            dof: n,
            extra_names: sample.extras.iter().map(|(n, _)| n.clone()).collect(),
            filtered_force: sample.force_filtered.is_some(),
        });
        Ok(())
    }

    /// Records one control step at time `t`: link poses (`frame_poses` in `model.frames` order,
    /// as from `kinematics::all_frame_poses`), object poses (in the order given to
    /// [`Self::log_objects`]; may be empty when objects do not move), the sample's scalar series
    /// and the contacts as (point, force on the robot) pairs in world coordinates. Steps are
    /// buffered and sent in columns every few hundred steps and by [`Self::finish`].
    pub fn log_step(
        &mut self,
        t: f64,
        frame_poses: &[Isometry3<f64>],
        object_poses: &[Isometry3<f64>],
        sample: &Sample,
        contacts: &[(Vector3<f64>, Vector3<f64>)],
    ) -> Result<(), RecordError> {
        if frame_poses.len() != self.link_paths.len() {
            return Err(self.error(format!(
                "t = {t}: {} frame poses given, expected {} (one per model frame, after log_robot_geometry)",
                frame_poses.len(),
                self.link_paths.len()
            )));
        }
        if !object_poses.is_empty() && object_poses.len() != self.object_paths.len() {
            return Err(self.error(format!(
                "t = {t}: {} object poses given, expected {} (one per object given to log_objects) or none",
                object_poses.len(),
                self.object_paths.len()
            )));
        }
        if self.series.is_none() {
            self.declare_series(sample)?;
        }
        if let Some(series) = &self.series {
            let n = series.dof;
            let same_shape = [&sample.q, &sample.qd, &sample.q_ref, &sample.tau]
                .iter()
                .all(|v| v.len() == n)
                && sample.force_filtered.is_some() == series.filtered_force
                && sample.extras.len() == series.extra_names.len()
                && sample
                    .extras
                    .iter()
                    .zip(&series.extra_names)
                    .all(|((a, _), b)| a == b);
            if !same_shape {
                return Err(self.error(format!(
                    "t = {t}: sample differs in shape from the first step's ({n} joints, extras [{}], filtered force {})",
                    series.extra_names.join(", "),
                    if series.filtered_force { "present" } else { "absent" }
                )));
            }
        }
        self.t = t;
        let p = &mut self.pending;
        p.t.push(t);
        p.link_poses.resize_with(frame_poses.len(), Vec::new);
        for (buf, pose) in p.link_poses.iter_mut().zip(frame_poses) {
            buf.push(*pose);
        }
        if !object_poses.is_empty() {
            p.object_t.push(t);
            p.object_poses.resize_with(object_poses.len(), Vec::new);
            for (buf, pose) in p.object_poses.iter_mut().zip(object_poses) {
                buf.push(*pose);
            }
        }
        for (buf, v) in p.scalars.iter_mut().zip(series_values(sample)) {
            buf.push(v);
        }
        p.contact_counts.push(contacts.len());
        for (point, force) in contacts {
            p.contact_points.push(xyz(point));
            p.contact_arrows.push(xyz(&(force * FORCE_ARROW_SCALE)));
        }
        if p.t.len() >= FLUSH_EVERY {
            self.send_pending()?;
        }
        Ok(())
    }

    fn send_columns(
        &self,
        entity: &EntityPath,
        t: &[f64],
        columns: ::rerun::SerializationResult<
            impl Iterator<Item = ::rerun::SerializedComponentColumn>,
        >,
    ) -> Result<(), RecordError> {
        let columns = columns.map_err(|e| self.error(format!("{entity}: {e}")))?;
        let time = ::rerun::TimeColumn::new_duration_secs(TIMELINE, t.iter().copied());
        self.stream()?
            .send_columns(entity.clone(), [time], columns)
            .map_err(|e| self.error(format!("{entity}: {e}")))
    }

    /// Sends the buffered steps, one chunk per entity.
    fn send_pending(&mut self) -> Result<(), RecordError> {
        let p = std::mem::take(&mut self.pending);
        self.pending.scalars = vec![Vec::new(); p.scalars.len()];
        if p.t.is_empty() {
            return Ok(());
        }
        let poses_columns = |poses: &[Isometry3<f64>]| {
            let translations: Vec<[f32; 3]> =
                poses.iter().map(|x| xyz(&x.translation.vector)).collect();
            let rotations: Vec<datatypes::Quaternion> =
                poses.iter().map(|x| quaternion(&x.rotation)).collect();
            archetypes::Transform3D::new()
                .with_many_translation(translations)
                .with_many_quaternion(rotations)
                .columns_of_unit_batches()
        };
        for (entity, poses) in self.link_paths.iter().zip(&p.link_poses) {
            self.send_columns(entity, &p.t, poses_columns(poses))?;
        }
        for (entity, poses) in self.object_paths.iter().zip(&p.object_poses) {
            self.send_columns(entity, &p.object_t, poses_columns(poses))?;
        }
        if let Some(series) = &self.series {
            for (entity, values) in series.paths.iter().zip(&p.scalars) {
                let columns =
                    archetypes::Scalars::new(values.iter().copied()).columns_of_unit_batches();
                self.send_columns(entity, &p.t, columns)?;
            }
        }
        let counts = p.contact_counts;
        self.send_columns(
            &path(&["world", "contacts", "points"]),
            &p.t,
            archetypes::Points3D::new(p.contact_points.clone()).columns(counts.clone()),
        )?;
        self.send_columns(
            &path(&["world", "contacts", "forces"]),
            &p.t,
            archetypes::Arrows3D::from_vectors(p.contact_arrows)
                .with_origins(p.contact_points)
                .columns(counts),
        )?;
        Ok(())
    }

    /// Flushes everything and, for a file recording, moves the finished file onto its path.
    pub fn finish(mut self) -> Result<(), RecordError> {
        // On error, dropping `self` removes the temporary file.
        self.send_pending()?;
        let Some(stream) = self.stream.take() else {
            return Ok(());
        };
        let flushed = stream
            .flush_blocking()
            .map_err(|e| self.error(format!("cannot flush: {e}")));
        // Dropping the last handle joins the writer threads: the file is complete afterwards.
        drop(stream);
        if let Err(e) = flushed {
            self.discard();
            return Err(e);
        }
        match self.file.take() {
            Some((target, tmp)) => commit(&tmp, &target),
            None => Ok(()),
        }
    }

    fn discard(&mut self) {
        if let Some((_, tmp)) = self.file.take() {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

impl Drop for RrdRecorder {
    /// A recorder that was not finished leaves no file behind.
    fn drop(&mut self) {
        if let Some(stream) = self.stream.take() {
            drop(stream);
            self.discard();
        }
    }
}
