//! rerun recordings of a run (`armlab run --rrd PATH [--spawn]`).
//!
//! Entity paths (all 3D data in world coordinates, z up, metres; time on the `sim_time` timeline,
//! seconds):
//!
//! | path | what | when |
//! | --- | --- | --- |
//! | `world` | ViewCoordinates (right-handed, z up) | static |
//! | `world/robot/<link>` | Transform3D: the link frame's world pose (every URDF link) | each step |
//! | `world/robot/<link>/geom<k>` | Transform3D (the geometry's origin in the link frame) + shape: Boxes3D, Cylinders3D (along z), Ellipsoids3D (spheres), Capsules3D, or Mesh3D (mesh files: COLLADA, STL, OBJ; one child `part<j>` per part when a file has several). Visual geometry; a link whose visuals cannot be read (or that has none) shows its collision geometry. | static |
//! | `world/<ghost>/...` | the same for a second robot drawn translucent (`armlab compare --rrd`) | static / each step |
//! | `world/objects/<name>` | shape of a world object (static) + Transform3D of its pose (at creation, then each step) | static / each step |
//! | `world/contacts/points` | Points3D: contact points | each step |
//! | `world/contacts/forces` | Arrows3D: one arrow of the total contact force on the robot, from the contact points' force-weighted centre, of saturating length (see [`ForceArrows`]), labelled with its magnitude in N; none without contact | each step |
//! | `scene` | TextDocument (Markdown): the scene's name and description | static |
//! | `plots/q`, `plots/q_ref`, `plots/qd`, `plots/tau` | Scalars, one line per joint named after the URDF joint (rad or m, rad/s or m/s, N m or N); no `q_ref` for a Cartesian task | each step |
//! | `plots/force`, `plots/force_filtered` | Scalars Fx, Fy, Fz, \|F\|: contact force on the robot, world frame, N (filtered: the controller's, if it filters) | each step |
//! | `plots/ee`, `plots/ee_ref` | Scalars x, y, z: end-effector position and its Cartesian reference, m | each step |
//! | `plots/signals` | Scalars: the controller's signals (estimates, filter states), one line each | each step |
//! | `plots/{q,qd,tau}_<ghost>` | the ghost robot's joint traces | each step |
//!
//! Every recording carries a blueprint ([`super::blueprint::layout`]), sent with the first step:
//! the 3D world large, the scene text under it, one time-series view per kind of signal.
//!
//! Link and object names are single path parts (escaped by rerun if they contain `/` or spaces).
//! A file recording is written to a temporary sibling and renamed onto PATH by [`RrdRecorder::finish`];
//! a recorder dropped without `finish` removes it. Steps are buffered and sent as columns
//! (`send_columns`, one chunk per entity) every 250 steps and at `finish`: a live viewer sees
//! the run in 0.25 s slices of simulated time at dt = 1 ms.

use super::atomic::{commit, target, Target};
use super::blueprint::{layout, SCENE_TEXT};
use super::mesh_visuals::{color, shape_visuals, Style, Visual};
use super::series::{ghost_groups, views, Group, SeriesLayout};
use super::{RecordError, Sample};
use crate::multibody::{GeometryRole, Model, Shape};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use re_sdk::{AsComponents, EntityPath, EntityPathPart, RecordingStream, RecordingStreamBuilder};
use re_sdk_types::{archetypes, components, datatypes};
use std::path::{Path, PathBuf};

/// Name of the rerun timeline that carries simulated time (seconds).
pub const TIMELINE: &str = "sim_time";

/// How long contact arrows are drawn. Streaming leaves no time to look at the whole run first,
/// so the scale comes from a force the scene gives before the run (`reference`: the desired
/// force of a force law, else the robot's weight, see `assemble::force_arrow_reference`), and
/// the length saturates: `MAX_LENGTH · tanh(|F| / reference)`. A force equal to the reference
/// is drawn at 0.76 of the longest arrow, a tenth of it at a tenth, and a transient of twenty
/// times it no longer than the longest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceArrows {
    /// N, > 0.
    pub reference: f64,
}

impl ForceArrows {
    /// The longest arrow, m: about a third of the reach of the arms armlab ships.
    pub const MAX_LENGTH: f64 = 0.25;
    /// Used when no reference is given: a firm press by hand, N.
    pub const DEFAULT_REFERENCE: f64 = 10.0;

    /// The arrow drawn for `force` (N): along it, of saturating length (m).
    pub fn arrow(&self, force: &Vector3<f64>) -> Vector3<f64> {
        let magnitude = force.norm();
        if magnitude == 0.0 || !magnitude.is_finite() {
            return Vector3::zeros();
        }
        force * (Self::MAX_LENGTH * (magnitude / self.reference).tanh() / magnitude)
    }
}

impl Default for ForceArrows {
    fn default() -> Self {
        Self {
            reference: Self::DEFAULT_REFERENCE,
        }
    }
}

/// A world object as the viewer shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewerObject {
    /// Entity name under `world/objects/`.
    pub name: String,
    /// Shape in the object's own frame (boxes centred, cylinders along z).
    pub shape: Shape,
    /// Initial pose in the world.
    pub pose: Isometry3<f64>,
    /// Colour, RGBA in [0, 1].
    pub rgba: [f64; 4],
}

/// A second robot's run, drawn as a translucent ghost with its joint traces in the same plots.
pub struct Ghost<'a> {
    /// Entity name under `world/` and suffix of its plot groups (e.g. "analytic").
    pub label: &'a str,
    /// The ghost robot's model.
    pub model: &'a Model,
    /// RGBA of every part (alpha < 1).
    pub rgba: [f64; 4],
    /// Its samples, in time order.
    pub samples: &'a [Sample],
    /// For each sample, every model frame's world pose (`model.frames` order).
    pub frame_poses: &'a [Vec<Isometry3<f64>>],
}

/// Steps buffered before they are sent as columns (one chunk per entity). One `log` call per
/// entity per step cost about 120 µs per planar2 step here, several times the simulation step
/// itself; columns cost a small fraction of that and still reach a live viewer every 0.25 s of
/// simulated time at dt = 1 ms.
const FLUSH_EVERY: usize = 250;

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
    /// `[group][step · width + line]`.
    scalars: Vec<Vec<f64>>,
    /// Contacts per step and their points back to back.
    contact_counts: Vec<usize>,
    contact_points: Vec<[f32; 3]>,
    /// Per step, 0 or 1 arrow of the total contact force, with its origin and label.
    arrow_counts: Vec<usize>,
    arrow_origins: Vec<[f32; 3]>,
    arrow_vectors: Vec<[f32; 3]>,
    arrow_labels: Vec<String>,
}

/// Streams a run to an `.rrd` file and/or a spawned viewer.
pub struct RrdRecorder {
    /// `None` only after `finish` (or while dropping).
    stream: Option<RecordingStream>,
    /// Target path and its temporary sibling, for file recordings.
    file: Option<RrdFile>,
    /// `world/robot/<link>` for every model frame, from [`Self::log_robot_geometry`].
    link_paths: Vec<EntityPath>,
    /// Joint names of the robot, for the plot legends.
    joint_names: Vec<String>,
    /// `world/objects/<name>`, from [`Self::log_objects`].
    object_paths: Vec<EntityPath>,
    series: Option<SeriesLayout>,
    /// Plot groups of ghosts logged so far (they join the blueprint's views).
    ghost_groups: Vec<Group>,
    arrows: ForceArrows,
    pending: Pending,
    /// Time of the latest step, where static-looking but time-stamped data is placed.
    t: f64,
}

fn path(parts: &[&str]) -> EntityPath {
    EntityPath::new(parts.iter().map(|p| EntityPathPart::new(*p)).collect())
}

/// An entity path written as `a/b/c` (parts without `/`).
fn slash_path(p: &str) -> EntityPath {
    path(&p.split('/').collect::<Vec<_>>())
}

fn xyz(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn quaternion(r: &UnitQuaternion<f64>) -> datatypes::Quaternion {
    let q = r.coords; // (i, j, k, w)
    datatypes::Quaternion::from_xyzw([q.x as f32, q.y as f32, q.z as f32, q.w as f32])
}

/// Transform3D columns of one entity's poses, one row per step.
fn poses_columns(
    poses: &[Isometry3<f64>],
) -> re_sdk::SerializationResult<impl Iterator<Item = re_sdk::SerializedComponentColumn>> {
    let translations: Vec<[f32; 3]> = poses.iter().map(|x| xyz(&x.translation.vector)).collect();
    let rotations: Vec<datatypes::Quaternion> =
        poses.iter().map(|x| quaternion(&x.rotation)).collect();
    archetypes::Transform3D::new()
        .with_many_translation(translations)
        .with_many_quaternion(rotations)
        .columns_of_unit_batches()
}

fn transform(pose: &Isometry3<f64>) -> archetypes::Transform3D {
    archetypes::Transform3D::from_translation_rotation(
        xyz(&pose.translation.vector),
        quaternion(&pose.rotation),
    )
}

/// The file of a recording: the path the user gave, the file rerun writes, and the file that
/// one is renamed onto at the end (None: a device or FIFO written in place).
struct RrdFile {
    shown: PathBuf,
    written: PathBuf,
    onto: Option<PathBuf>,
}

impl RrdFile {
    fn new(path: &Path) -> Self {
        match target(path) {
            Target::Replace { file, tmp } => RrdFile {
                shown: path.to_path_buf(),
                written: tmp,
                onto: Some(file),
            },
            Target::InPlace(p) => RrdFile {
                shown: path.to_path_buf(),
                written: p,
                onto: None,
            },
        }
    }

    /// True when the file system the recording is written to has no block left.
    fn device_is_full(&self) -> bool {
        let dir = match self.written.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        rustix::fs::statvfs(dir).is_ok_and(|s| s.f_bavail == 0)
    }
}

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
        let target = file.map(RrdFile::new);
        let where_ = || match file {
            Some(p) => p.display().to_string(),
            None => "viewer".to_string(),
        };
        let err = |reason: String| RecordError::Rerun {
            path: where_(),
            reason,
        };
        // Forced on: the user asked for a recording, whatever RERUN=off says.
        let app = re_sdk::ApplicationId::try_new(app_id)
            .map_err(|e| err(format!("application id {app_id:?}: {e}")))?;
        let builder = RecordingStreamBuilder::new(app).enabled(true);
        let stream = match (&target, spawn) {
            (Some(f), false) => builder.save(&f.written).map_err(|e| err(e.to_string()))?,
            (None, true) => builder.spawn().map_err(|e| err(e.to_string()))?,
            (Some(f), true) => {
                let info = re_sdk::spawn(&re_sdk::SpawnOptions::default())
                    .map_err(|e| err(format!("cannot spawn a viewer: {e}")))?;
                let url = format!("rerun+http://127.0.0.1:{}/proxy", info.port);
                let uri = url
                    .parse()
                    .map_err(|e| err(format!("viewer address {url}: {e}")))?;
                let file_sink =
                    re_sdk::sink::FileSink::new(&f.written).map_err(|e| err(e.to_string()))?;
                let grpc_sink = re_sdk::sink::GrpcSink::new(uri);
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
            joint_names: Vec::new(),
            object_paths: Vec::new(),
            series: None,
            ghost_groups: Vec::new(),
            arrows: ForceArrows::default(),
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
                Some(f) => f.shown.display().to_string(),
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

    /// Logs `visuals` statically at `entity` (parts as children).
    fn log_visuals(&self, entity: &EntityPath, visuals: &[Visual]) -> Result<(), RecordError> {
        for v in visuals {
            let at = match &v.part {
                Some(part) => entity.join(&path(&[part])),
                None => entity.clone(),
            };
            self.log_static(&at, v.archetype.as_ref())?;
        }
        Ok(())
    }

    /// Logs a robot's geometry statically under `root/<link>/geom<k>`: each link's visuals, or
    /// its collision geometry when it has no visual or none of them can be read. Returns the
    /// link entities (in `model.frames` order) and one note per geometry that cannot be shown.
    fn log_links(
        &self,
        root: &str,
        model: &Model,
        style: Style,
    ) -> Result<(Vec<EntityPath>, Vec<String>), RecordError> {
        let links: Vec<EntityPath> = model
            .frames
            .iter()
            .map(|f| path(&["world", root, &f.name]))
            .collect();
        let mut notes = Vec::new();
        for (fi, link) in links.iter().enumerate() {
            let on_link = |role| {
                model
                    .geometries
                    .iter()
                    .filter(move |g| g.frame == fi && g.role == role)
            };
            let mut drawn = Vec::new();
            let mut failed = Vec::new();
            for role in [GeometryRole::Visual, GeometryRole::Collision] {
                for g in on_link(role) {
                    match shape_visuals(&g.shape, g.rgba, style) {
                        Ok(v) => drawn.push((g, v)),
                        Err(e) => failed.push(format!("{link}: {e}")),
                    }
                }
                if !drawn.is_empty() {
                    break;
                }
            }
            if !drawn.is_empty() && !failed.is_empty() {
                failed = failed
                    .into_iter()
                    .map(|n| format!("{n}; shown: the link's other geometry"))
                    .collect();
            }
            notes.extend(failed);
            for (k, (g, visuals)) in drawn.iter().enumerate() {
                let entity = link.join(&path(&[&format!("geom{k}")]));
                self.log_static(&entity, &transform(&g.origin))?;
                self.log_visuals(&entity, visuals)?;
            }
        }
        Ok((links, notes))
    }

    /// Logs every link's geometry statically under `world/robot/<link>/geom<k>` (see the module
    /// docs) and remembers the links and joint names for [`Self::log_step`]. Returns one note per
    /// geometry that cannot be shown.
    pub fn log_robot_geometry(&mut self, model: &Model) -> Result<Vec<String>, RecordError> {
        let (links, notes) = self.log_links("robot", model, Style::Solid)?;
        self.link_paths = links;
        self.joint_names = model.joint_names();
        Ok(notes)
    }

    /// Logs the scene's name and description as a Markdown document at `scene`.
    pub fn log_scene_text(&self, markdown: &str) -> Result<(), RecordError> {
        self.log_static(
            &path(&[SCENE_TEXT]),
            &archetypes::TextDocument::from_markdown(markdown),
        )
    }

    /// Sets how contact arrows are scaled (before the first step).
    pub fn set_force_arrows(&mut self, arrows: ForceArrows) {
        self.arrows = arrows;
    }

    /// Logs a whole second run as a translucent ghost robot under `world/<label>` with its joint
    /// traces in `plots/{q,qd,tau}_<label>`, shown in the same views as this recording's own.
    /// Call before the first [`Self::log_step`] so that the layout includes its plots.
    pub fn log_ghost(&mut self, ghost: &Ghost) -> Result<Vec<String>, RecordError> {
        if ghost.samples.len() != ghost.frame_poses.len() {
            return Err(self.error(format!(
                "ghost {}: {} samples but {} sets of frame poses",
                ghost.label,
                ghost.samples.len(),
                ghost.frame_poses.len()
            )));
        }
        let (links, notes) = self.log_links(ghost.label, ghost.model, Style::Ghost(ghost.rgba))?;
        let groups = ghost_groups(ghost.label, &ghost.model.joint_names());
        for g in &groups {
            self.log_static(&slash_path(&g.path), &g.style())?;
        }
        for (samples, poses) in ghost
            .samples
            .chunks(FLUSH_EVERY)
            .zip(ghost.frame_poses.chunks(FLUSH_EVERY))
        {
            let t: Vec<f64> = samples.iter().map(|s| s.t).collect();
            for (fi, link) in links.iter().enumerate() {
                let link_poses: Vec<Isometry3<f64>> = poses
                    .iter()
                    .map(|p| p.get(fi).copied().unwrap_or_else(Isometry3::identity))
                    .collect();
                self.send_columns(link, &t, poses_columns(&link_poses))?;
            }
            for g in &groups {
                let mut values = Vec::with_capacity(samples.len() * g.len());
                for s in samples {
                    g.values_into(s, &mut values);
                }
                self.send_scalars(g, &t, values)?;
            }
        }
        self.ghost_groups.extend(groups);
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
            match shape_visuals(&o.shape, Some(o.rgba), Style::Solid) {
                Ok(v) => self.log_visuals(entity, &v)?,
                Err(e) => notes.push(format!("{entity}: {e}")),
            }
            self.log(entity, &transform(&o.pose))?;
        }
        Ok(notes)
    }

    /// Fixes the scalar groups from the first step, logs their legends and the static look of
    /// the contact entities, and sends the blueprint (which needs to know the groups).
    fn declare_series(&mut self, sample: &Sample) -> Result<(), RecordError> {
        let series = SeriesLayout::of_sample(sample, &self.joint_names);
        for g in &series.groups {
            self.log_static(&slash_path(&g.path), &g.style())?;
        }
        let red = components::Color::from_rgb(230, 40, 40);
        self.log_static(
            &path(&["world", "contacts", "points"]),
            &archetypes::Points3D::update_fields()
                .with_radii([0.008])
                .with_colors([red]),
        )?;
        self.log_static(
            &path(&["world", "contacts", "forces"]),
            &archetypes::Arrows3D::update_fields()
                .with_radii([0.005])
                .with_colors([color([1.0, 0.8, 0.1, 1.0])]),
        )?;
        let all: Vec<Group> = series
            .groups
            .iter()
            .chain(&self.ghost_groups)
            .cloned()
            .collect();
        layout(&views(&all), TIMELINE)
            .send(
                self.stream()?,
                re_sdk::blueprint::BlueprintActivation {
                    make_active: true,
                    make_default: true,
                },
            )
            .map_err(|e| self.error(format!("blueprint: {e}")))?;
        self.pending.scalars = vec![Vec::new(); series.groups.len()];
        self.series = Some(series);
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
            if !series.fits(sample) {
                return Err(self.error(format!(
                    "t = {t}: sample differs in shape from the first step's ({} joints, extras [{}], filtered force {})",
                    series.dof,
                    series.extra_names.join(", "),
                    if series.filtered_force { "present" } else { "absent" }
                )));
            }
        }
        self.t = t;
        let arrows = self.arrows;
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
        if let Some(series) = &self.series {
            for (buf, g) in p.scalars.iter_mut().zip(&series.groups) {
                g.values_into(sample, buf);
            }
        }
        p.contact_counts.push(contacts.len());
        p.contact_points
            .extend(contacts.iter().map(|(point, _)| xyz(point)));
        // One arrow for the total force, from the contact points' centre weighted by their
        // forces, labelled with its magnitude (labels stay readable where the arrow is hidden
        // inside the tool that presses).
        let total: Vector3<f64> = contacts.iter().map(|(_, f)| f).sum();
        let weight: f64 = contacts.iter().map(|(_, f)| f.norm()).sum();
        if weight > 0.0 && weight.is_finite() {
            let centre: Vector3<f64> = contacts
                .iter()
                .map(|(c, f)| c * f.norm())
                .sum::<Vector3<f64>>()
                / weight;
            p.arrow_counts.push(1);
            p.arrow_origins.push(xyz(&centre));
            p.arrow_vectors.push(xyz(&arrows.arrow(&total)));
            p.arrow_labels.push(format!("{:.1} N", total.norm()));
        } else {
            p.arrow_counts.push(0);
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
        columns: re_sdk::SerializationResult<
            impl Iterator<Item = re_sdk::SerializedComponentColumn>,
        >,
    ) -> Result<(), RecordError> {
        let columns = columns.map_err(|e| self.error(format!("{entity}: {e}")))?;
        let time = re_sdk::log::TimeColumn::new_duration_secs(TIMELINE, t.iter().copied());
        self.stream()?
            .send_columns(entity.clone(), [time], columns)
            .map_err(|e| self.error(format!("{entity}: {e}")))
    }

    /// Sends a group's values (`t.len()` rows of `group.len()` lines) as one chunk.
    fn send_scalars(&self, group: &Group, t: &[f64], values: Vec<f64>) -> Result<(), RecordError> {
        let lengths = std::iter::repeat_n(group.len(), t.len());
        self.send_columns(
            &slash_path(&group.path),
            t,
            archetypes::Scalars::new(values).columns(lengths),
        )
    }

    /// Sends the buffered steps, one chunk per entity.
    fn send_pending(&mut self) -> Result<(), RecordError> {
        let mut p = std::mem::take(&mut self.pending);
        self.pending.scalars = vec![Vec::new(); p.scalars.len()];
        if p.t.is_empty() {
            return Ok(());
        }
        for (entity, poses) in self.link_paths.iter().zip(&p.link_poses) {
            self.send_columns(entity, &p.t, poses_columns(poses))?;
        }
        for (entity, poses) in self.object_paths.iter().zip(&p.object_poses) {
            self.send_columns(entity, &p.object_t, poses_columns(poses))?;
        }
        if let Some(series) = &self.series {
            for (g, values) in series.groups.iter().zip(std::mem::take(&mut p.scalars)) {
                self.send_scalars(g, &p.t, values)?;
            }
        }
        self.send_columns(
            &path(&["world", "contacts", "points"]),
            &p.t,
            archetypes::Points3D::new(p.contact_points).columns(p.contact_counts),
        )?;
        self.send_columns(
            &path(&["world", "contacts", "forces"]),
            &p.t,
            archetypes::Arrows3D::from_vectors(p.arrow_vectors)
                .with_origins(p.arrow_origins)
                .with_labels(p.arrow_labels)
                .columns(p.arrow_counts),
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
            let e = match &self.file {
                // rerun's writer thread only says it "shut down prematurely": a full disk is the
                // usual reason, and the one a person can act on.
                Some(f) if f.device_is_full() => self.error("no space left on device".into()),
                _ => e,
            };
            self.discard();
            return Err(e);
        }
        match self.file.take() {
            Some(RrdFile {
                written,
                onto: Some(onto),
                shown,
            }) => commit(&written, &onto).map_err(|_| RecordError::Rerun {
                path: shown.display().to_string(),
                reason: "cannot move the finished recording onto its path".into(),
            }),
            _ => Ok(()),
        }
    }

    fn discard(&mut self) {
        if let Some(RrdFile {
            written,
            onto: Some(_),
            ..
        }) = self.file.take()
        {
            let _ = std::fs::remove_file(written);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrows_saturate_and_keep_the_direction() {
        let arrows = ForceArrows { reference: 10.0 };
        let len = |f: f64| arrows.arrow(&Vector3::new(0.0, 0.0, f)).z;
        // L = 0.25 m · tanh(F / 10 N), evaluated by hand to 4 digits.
        assert!((len(5.0) - 0.1155).abs() < 1e-4, "{}", len(5.0));
        assert!((len(10.0) - 0.1904).abs() < 1e-4, "{}", len(10.0));
        assert!(len(100.0) <= ForceArrows::MAX_LENGTH && len(100.0) > 0.2499);
        assert_eq!(len(0.0), 0.0);
        assert_eq!(
            arrows.arrow(&Vector3::new(f64::NAN, 0.0, 0.0)),
            Vector3::zeros()
        );
        let a = arrows.arrow(&Vector3::new(3.0, 0.0, -4.0));
        assert!((a.normalize() - Vector3::new(0.6, 0.0, -0.8)).norm() < 1e-12);
    }
}
