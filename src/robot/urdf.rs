//! URDF → [`Model`]: movable joints become bodies, fixed joints are merged into their parent body,
//! and every malformed element is reported with the file and the element's name.

use crate::multibody::*;
use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Why a URDF could not become a model. Every message names the file and the element.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file cannot be read: `reason` as [`crate::files::InputError::why`] says it.
    #[error("{file}: {reason}")]
    Io {
        /// The file, as given.
        file: String,
        /// Why it cannot be read.
        reason: String,
    },
    /// The text is not URDF XML (bad XML, a missing attribute, nesting too deep).
    #[error("{file}: not a valid URDF: {reason}")]
    Parse {
        /// The file, as given.
        file: String,
        /// The parser's first line, with the element of a missing attribute where it can be found.
        reason: String,
    },
    /// An element the model cannot take (a joint type, a number, a tree that is not one).
    #[error("{file}: {element}: {reason}")]
    Invalid {
        /// The file, as given.
        file: String,
        /// The element, e.g. `joint 'elbow'` or `link 'base'`.
        element: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// How to load a URDF.
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// Name of the tool link; default `ee`, else the chain's last link.
    pub ee: Option<String>,
    /// Refuse what is otherwise only a warning: a link inertia that breaks the triangle
    /// inequality. armlab's own URDFs and tests load strictly; real-world descriptions often break
    /// it (Pinocchio loads them), so by default it is a note.
    pub strict: bool,
    /// MuJoCo's `balanceinertia`, asked for explicitly: a link inertia that breaks the triangle
    /// inequality gets all three principal moments set to their mean (a note says which link).
    pub balance_inertia: bool,
}

/// A loaded model with what the loader has to tell a person: one line each, naming the file and
/// the element (a warning about an inertia, a mimic joint loaded as independent, a missing mesh
/// that only the engine and the viewer would need).
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The model.
    pub model: Model,
    /// The loader's notes for a person, one line each.
    pub notes: Vec<String>,
}

/// Loads a URDF file. See [`LoadOptions`] for the end effector; the loader's notes are dropped
/// (use [`load_urdf_with_notes`] where a person should see them).
///
/// ```
/// use armlab::kinematics::ee_position;
/// use armlab::multibody::Data;
/// use armlab::robot::{load_urdf, LoadOptions, ModelError};
///
/// let urdf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/planar2.urdf");
/// let model = load_urdf(&urdf, &LoadOptions::default()).unwrap();
/// assert_eq!(model.dof(), 2);
/// assert_eq!(model.joint_names(), ["joint1", "joint2"]);
/// // Two 1 m links stretched out along x at q = 0; the tool is the `ee` link.
/// let mut data = Data::new(&model);
/// let ee = ee_position(&model, &mut data, &[0.0, 0.0]);
/// assert!((ee - nalgebra::Vector3::new(2.0, 0.0, 0.0)).norm() < 1e-12);
///
/// // A file that cannot be read is an error naming it, not a panic.
/// let missing = urdf.with_file_name("no_such_robot.urdf");
/// let err = load_urdf(&missing, &LoadOptions::default()).unwrap_err();
/// assert!(matches!(err, ModelError::Io { .. }));
/// assert!(err.to_string().contains("no_such_robot.urdf"));
/// ```
pub fn load_urdf(path: &Path, options: &LoadOptions) -> Result<Model, ModelError> {
    load_urdf_with_notes(path, options).map(|l| l.model)
}

/// [`load_urdf`] with the loader's notes.
pub fn load_urdf_with_notes(path: &Path, options: &LoadOptions) -> Result<Loaded, ModelError> {
    let file = path.display().to_string();
    let text = crate::files::read_input(path).map_err(|e| ModelError::Io {
        file: file.clone(),
        reason: e.why,
    })?;
    parse_urdf_with_notes(&text, path, options)
}

/// Parses URDF text; `path` names the file in messages and anchors relative mesh paths.
pub fn parse_urdf(text: &str, path: &Path, options: &LoadOptions) -> Result<Model, ModelError> {
    parse_urdf_with_notes(text, path, options).map(|l| l.model)
}

/// [`parse_urdf`] with the loader's notes.
pub fn parse_urdf_with_notes(
    text: &str,
    path: &Path,
    options: &LoadOptions,
) -> Result<Loaded, ModelError> {
    let file = path.display().to_string();
    let mut notes = Vec::new();
    // urdf-rs parses recursively: bound the nesting before it overflows the stack.
    crate::files::check_xml_depth(text.as_bytes()).map_err(|reason| ModelError::Parse {
        file: file.clone(),
        reason,
    })?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| {
        let first = e.to_string().lines().next().unwrap_or("").to_string();
        ModelError::Parse {
            file: file.clone(),
            reason: locate_missing_attribute(text, &first).unwrap_or(first),
        }
    })?;
    let invalid = |element: String, reason: String| ModelError::Invalid {
        file: file.clone(),
        element,
        reason,
    };

    // Links, and the tree structure.
    let mut link_index = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if link_index.insert(l.name.clone(), i).is_some() {
            return Err(invalid(
                format!("link '{}'", l.name),
                "defined twice".into(),
            ));
        }
    }
    if robot.links.is_empty() {
        return Err(invalid("robot".into(), "has no links".into()));
    }
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    let mut joint_names = HashMap::new();
    for (ji, j) in robot.joints.iter().enumerate() {
        let element = format!("joint '{}'", j.name);
        if joint_names.insert(j.name.clone(), ji).is_some() {
            return Err(invalid(element, "defined twice".into()));
        }
        check_pose(&j.origin).map_err(|r| invalid(element.clone(), r))?;
        check_joint_numbers(j).map_err(|r| invalid(element.clone(), r))?;
        if let Some(m) = &j.mimic {
            notes.push(format!(
                "{file}: {element}: mimics joint '{}' in the URDF; armlab loads it as an independent joint",
                m.joint
            ));
        }
        let p = *link_index.get(&j.parent.link).ok_or_else(|| {
            invalid(
                element.clone(),
                format!("parent link '{}' does not exist", j.parent.link),
            )
        })?;
        let c = *link_index.get(&j.child.link).ok_or_else(|| {
            invalid(
                element.clone(),
                format!("child link '{}' does not exist", j.child.link),
            )
        })?;
        if let Some(other) = parent_joint[c] {
            return Err(invalid(
                element,
                format!(
                    "kinematic loop: link '{}' is already the child of joint '{}'",
                    j.child.link, robot.joints[other].name
                ),
            ));
        }
        match j.joint_type {
            urdf_rs::JointType::Revolute
            | urdf_rs::JointType::Continuous
            | urdf_rs::JointType::Prismatic
            | urdf_rs::JointType::Fixed => {}
            urdf_rs::JointType::Floating | urdf_rs::JointType::Planar => {
                return Err(invalid(
                    element,
                    format!(
                        "joint type '{}' is not supported: armlab simulates fixed-base arms only (expected revolute, continuous, prismatic or fixed)",
                        format!("{:?}", j.joint_type).to_lowercase()
                    ),
                ))
            }
            ref other => {
                return Err(invalid(
                    element,
                    format!(
                        "joint type '{other:?}' is not supported (expected revolute, continuous, prismatic or fixed)"
                    )
                    .to_lowercase(),
                ))
            }
        }
        parent_joint[c] = Some(ji);
        children[p].push(ji);
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => {
            return Err(invalid(
                "robot".into(),
                "kinematic loop: no root link".into(),
            ))
        }
        many => {
            return Err(invalid(
                "robot".into(),
                format!(
                    "expected one root link, found {}: {}",
                    many.len(),
                    many.iter()
                        .map(|&l| robot.links[l].name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ))
        }
    };

    // Inertials are checked up front so that every error names its link.
    let mut link_inertia = Vec::with_capacity(robot.links.len());
    for l in &robot.links {
        let element = format!("link '{}'", l.name);
        let (inertia, note) =
            check_inertial(l, options).map_err(|r| invalid(element.clone(), r))?;
        if let Some(note) = note {
            notes.push(format!("{file}: {element}: {note}"));
        }
        link_inertia.push(inertia);
    }

    // Movable joints in file order own q.
    let mut body_of_joint: HashMap<usize, usize> = HashMap::new();
    for (ji, j) in robot.joints.iter().enumerate() {
        if j.joint_type != urdf_rs::JointType::Fixed {
            let b = body_of_joint.len();
            body_of_joint.insert(ji, b);
        }
    }
    let n = body_of_joint.len();
    let mut joints: Vec<Option<Joint>> = vec![None; n];
    let mut bodies: Vec<Body> = (0..n)
        .map(|_| Body {
            name: String::new(),
            inertia: Inertia::zero(),
        })
        .collect();
    let mut frames_by_link: Vec<Option<Frame>> = vec![None; robot.links.len()];
    let mut topological_order = Vec::with_capacity(n);

    // Depth-first from the root: each link learns its body and its pose in that body frame.
    let mut stack = vec![(root, None::<usize>, Isometry3::identity())];
    let mut visited = 0usize;
    while let Some((link, body, pose)) = stack.pop() {
        visited += 1;
        let l = &robot.links[link];
        frames_by_link[link] = Some(Frame {
            name: l.name.clone(),
            body,
            placement: pose,
        });
        if let Some(b) = body {
            let add = link_inertia[link].transformed(&pose);
            bodies[b].inertia = bodies[b].inertia.combined(&add);
        }
        for &ji in children[link].iter().rev() {
            let j = &robot.joints[ji];
            let child = link_index[&j.child.link];
            let origin = pose * to_isometry(&j.origin);
            match body_of_joint.get(&ji) {
                None => stack.push((child, body, origin)),
                Some(&b) => {
                    let element = format!("joint '{}'", j.name);
                    let axis = Vector3::from(j.axis.xyz.0);
                    if !(axis.iter().all(|v| v.is_finite()) && axis.norm() > 1e-12) {
                        return Err(invalid(element, "axis must be a non-zero vector".into()));
                    }
                    let continuous = j.joint_type == urdf_rs::JointType::Continuous;
                    let (lower, upper) = if continuous {
                        (f64::NEG_INFINITY, f64::INFINITY)
                    } else {
                        (j.limit.lower, j.limit.upper)
                    };
                    if lower > upper {
                        return Err(invalid(
                            element,
                            format!("limit lower {lower} is above upper {upper}"),
                        ));
                    }
                    let damping = j.dynamics.as_ref().map_or(0.0, |d| d.damping);
                    if !(damping.is_finite() && damping >= 0.0) {
                        return Err(invalid(
                            element,
                            format!("dynamics damping must be finite and >= 0, got {damping}"),
                        ));
                    }
                    let friction = j.dynamics.as_ref().map_or(0.0, |d| d.friction);
                    if !(friction.is_finite() && friction >= 0.0) {
                        return Err(invalid(
                            element,
                            format!("dynamics friction must be finite and >= 0, got {friction}"),
                        ));
                    }
                    let positive_or_inf = |v: f64| if v > 0.0 { v } else { f64::INFINITY };
                    joints[b] = Some(Joint {
                        name: j.name.clone(),
                        kind: if j.joint_type == urdf_rs::JointType::Prismatic {
                            JointKind::Prismatic
                        } else {
                            JointKind::Revolute
                        },
                        parent: body,
                        placement: origin,
                        axis: Unit::new_normalize(axis),
                        lower,
                        upper,
                        effort: positive_or_inf(j.limit.effort),
                        velocity: positive_or_inf(j.limit.velocity),
                        damping,
                        friction,
                        continuous,
                    });
                    bodies[b].name = j.child.link.clone();
                    topological_order.push(b);
                    stack.push((child, Some(b), Isometry3::identity()));
                }
            }
        }
    }
    if visited != robot.links.len() {
        return Err(invalid(
            "robot".into(),
            "kinematic loop: some links are unreachable from the root".into(),
        ));
    }
    let joints: Vec<Joint> = joints
        .into_iter()
        .map(|j| j.expect("every movable joint visited"))
        .collect();
    let frames: Vec<Frame> = frames_by_link
        .into_iter()
        .map(|f| f.expect("every link visited"))
        .collect();

    // Geometry, for the engine and the viewer.
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut geometries = Vec::new();
    for (li, l) in robot.links.iter().enumerate() {
        let element = format!("link '{}'", l.name);
        for v in &l.visual {
            check_pose(&v.origin).map_err(|r| invalid(element.clone(), format!("visual {r}")))?;
            let rgba = v
                .material
                .as_ref()
                .and_then(|m| m.color.as_ref())
                .map(|c| c.rgba.0);
            geometries.push(Geometry {
                frame: li,
                origin: to_isometry(&v.origin),
                shape: to_shape(&v.geometry, dir).map_err(|r| invalid(element.clone(), r))?,
                role: GeometryRole::Visual,
                rgba,
            });
        }
        for c in &l.collision {
            check_pose(&c.origin)
                .map_err(|r| invalid(element.clone(), format!("collision {r}")))?;
            geometries.push(Geometry {
                frame: li,
                origin: to_isometry(&c.origin),
                shape: to_shape(&c.geometry, dir).map_err(|r| invalid(element.clone(), r))?,
                role: GeometryRole::Collision,
                rgba: None,
            });
        }
    }

    // The end effector.
    let ee_frame = match &options.ee {
        Some(name) => *link_index.get(name).ok_or_else(|| {
            invalid(
                format!("link '{name}'"),
                "the --ee link does not exist".into(),
            )
        })?,
        None => match link_index.get("ee") {
            Some(&i) => i,
            None => last_link_of_chain(&robot, &link_index, root, &children),
        },
    };

    // Meshes matter only to the engine and the viewer, which say so if they cannot read one:
    // here a missing file is a note, so `armlab model` still answers.
    for g in &geometries {
        if let Shape::Mesh { path: mesh, .. } = &g.shape {
            if !mesh.exists() {
                notes.push(format!(
                    "{file}: link '{}': mesh file {} not found (needed by the engine and the viewer, not by the model)",
                    frames[g.frame].name,
                    mesh.display()
                ));
            }
        }
    }

    let model = Model {
        name: robot.name.clone(),
        source: path.to_path_buf(),
        joints,
        bodies,
        topological_order,
        frames,
        geometries,
        ee_frame,
        gravity: Vector3::new(0.0, 0.0, -STANDARD_GRAVITY),
        chains: Vec::new(),
    }
    .with_chains();
    Ok(Loaded { model, notes })
}

/// A pose's numbers must be finite (`nan` parses as a number in URDF attributes).
fn check_pose(pose: &urdf_rs::Pose) -> Result<(), String> {
    for (what, v) in [("origin xyz", pose.xyz.0), ("origin rpy", pose.rpy.0)] {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(format!("{what} must be finite numbers, got {v:?}"));
        }
    }
    Ok(())
}

/// A joint's limits and dynamics must be finite numbers.
fn check_joint_numbers(j: &urdf_rs::Joint) -> Result<(), String> {
    let l = &j.limit;
    for (what, v) in [
        ("limit lower", l.lower),
        ("limit upper", l.upper),
        ("limit effort", l.effort),
        ("limit velocity", l.velocity),
    ] {
        if !v.is_finite() {
            return Err(format!("{what} must be a finite number, got {v}"));
        }
    }
    if let Some(d) = &j.dynamics {
        for (what, v) in [
            ("dynamics damping", d.damping),
            ("dynamics friction", d.friction),
        ] {
            if !v.is_finite() {
                return Err(format!("{what} must be a finite number, got {v}"));
            }
        }
    }
    Ok(())
}

/// True when the model's ee is a fallback (no `ee` link and no `--ee`): callers say so on stderr.
pub fn ee_is_fallback(model: &Model, options: &LoadOptions) -> bool {
    options.ee.is_none() && model.frames[model.ee_frame].name != "ee"
}

/// The deepest link reached by following the first child from the root.
fn last_link_of_chain(
    robot: &urdf_rs::Robot,
    link_index: &HashMap<String, usize>,
    root: usize,
    children: &[Vec<usize>],
) -> usize {
    let mut link = root;
    while let Some(&ji) = children[link].first() {
        link = link_index[&robot.joints[ji].child.link];
    }
    link
}

fn to_isometry(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [r, p, yw] = pose.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yw),
    )
}

/// Relative tolerance on an inertia's principal moments: round-off in published descriptions
/// (products of inertia printed to a few digits) stays far inside it; a real sign error does not.
const INERTIA_REL_TOL: f64 = 1e-9;

/// The link's inertial as armlab uses it, and a note for a person if it needed one.
///
/// A negative mass or a negative principal moment is an error. Zero inertia is accepted (point
/// masses, massless frames such as a tool frame with mass 1e-9 and no inertia). A broken triangle
/// inequality (a + b < c for principal moments) is physically impossible for a rigid body but
/// common in real descriptions: a note, an error under `strict`, or balanced on request.
fn check_inertial(
    link: &urdf_rs::Link,
    options: &LoadOptions,
) -> Result<(Inertia, Option<String>), String> {
    let i = &link.inertial;
    check_pose(&i.origin).map_err(|r| format!("inertial {r}"))?;
    let m = i.mass.value;
    if !(m.is_finite() && m >= 0.0) {
        return Err(format!("inertial mass must be finite and >= 0, got {m}"));
    }
    let t = &i.inertia;
    let mut inertia = Matrix3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    if inertia.iter().any(|v| !v.is_finite()) {
        return Err("inertia has a non-finite entry".into());
    }
    let eigen = inertia.symmetric_eigen();
    let moments = eigen.eigenvalues;
    let largest = moments.amax();
    let tol = INERTIA_REL_TOL * largest;
    if moments.min() < -tol {
        return Err(format!(
            "inertia must be positive semi-definite, smallest principal moment is {:e} kg m²",
            moments.min()
        ));
    }
    let mut note = None;
    let mut sorted = [moments[0], moments[1], moments[2]];
    sorted.sort_by(f64::total_cmp);
    if largest > 0.0 && sorted[0] + sorted[1] < sorted[2] - tol {
        let what = format!(
            "inertia breaks the triangle inequality (principal moments {:e}, {:e}, {:e} kg m²: the two smaller sum to less than the largest)",
            sorted[0], sorted[1], sorted[2]
        );
        if options.balance_inertia {
            // MuJoCo's balanceinertia: every principal moment set to their mean.
            let mean = (sorted[0] + sorted[1] + sorted[2]) / 3.0;
            inertia = Matrix3::identity() * mean;
            note = Some(format!(
                "{what}; balanced to {mean:e} kg m² about every axis as asked"
            ));
        } else if options.strict {
            return Err(what);
        } else {
            note = Some(format!(
                "warning: {what}; loaded as written (ask for strict loading to refuse it, or for inertia balancing)"
            ));
        }
    }
    let origin = to_isometry(&i.origin);
    Ok((
        Inertia {
            mass: m,
            com: Vector3::zeros(),
            inertia_com: inertia,
        }
        .transformed(&origin),
        note,
    ))
}

fn to_shape(g: &urdf_rs::Geometry, dir: &Path) -> Result<Shape, String> {
    let positive = |what: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(format!("geometry {what} must be > 0, got {v}"))
        }
    };
    Ok(match g {
        urdf_rs::Geometry::Box { size } => {
            for v in size.0 {
                positive("box size", v)?;
            }
            Shape::Box {
                size: Vector3::from(size.0),
            }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
            radius: positive("cylinder radius", *radius)?,
            length: positive("cylinder length", *length)?,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
            radius: positive("capsule radius", *radius)?,
            length: positive("capsule length", *length)?,
        },
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere {
            radius: positive("sphere radius", *radius)?,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.map_or(Vector3::new(1.0, 1.0, 1.0), |s| Vector3::from(s.0));
            if scale.iter().any(|v| !v.is_finite() || *v == 0.0) {
                return Err(format!(
                    "mesh scale must be finite and non-zero, got {:?}",
                    scale.as_slice()
                ));
            }
            Shape::Mesh {
                path: resolve_mesh(filename, dir),
                scale,
            }
        }
    })
}

/// Relative mesh paths are relative to the URDF; `package://pkg/rest` is looked for in the URDF's
/// folder and its ancestors (a checked-out description package); otherwise kept as written.
fn resolve_mesh(filename: &str, dir: &Path) -> PathBuf {
    if let Some(rest) = filename.strip_prefix("package://") {
        let mut parts = rest.splitn(2, '/');
        let pkg = parts.next().unwrap_or("");
        let tail = parts.next().unwrap_or("");
        for ancestor in dir.ancestors() {
            if ancestor.file_name().is_some_and(|n| n == pkg) {
                return ancestor.join(tail);
            }
            let candidate = ancestor.join(pkg).join(tail);
            if candidate.exists() {
                return candidate;
            }
        }
        return PathBuf::from(filename);
    }
    let p = PathBuf::from(filename.strip_prefix("file://").unwrap_or(filename));
    if p.is_relative() {
        dir.join(p)
    } else {
        p
    }
}

/// The elements that must carry an attribute, for the attributes urdf-rs requires.
const REQUIRED_ATTRIBUTES: &[(&str, &[&str])] = &[
    ("filename", &["texture", "mesh"]),
    ("name", &["robot", "link", "joint", "material"]),
    ("link", &["parent", "child"]),
    ("type", &["joint"]),
    ("value", &["mass"]),
    ("size", &["box"]),
    ("radius", &["sphere", "cylinder", "capsule"]),
    ("length", &["cylinder", "capsule"]),
    ("rgba", &["color"]),
    ("joint", &["mimic"]),
    ("ixx", &["inertia"]),
    ("iyy", &["inertia"]),
    ("izz", &["inertia"]),
    ("ixy", &["inertia"]),
    ("ixz", &["inertia"]),
    ("iyz", &["inertia"]),
];

/// urdf-rs reports a missing attribute as "missing field `filename`" without saying where
/// (icub's and romeo's `<texture />`): find the first element that lacks it and say which, on
/// which line. `None` when the message is another one or no element is found.
fn locate_missing_attribute(text: &str, message: &str) -> Option<String> {
    let field = message.split("missing field `").nth(1)?.split('`').next()?;
    let (_, tags) = REQUIRED_ATTRIBUTES.iter().find(|(a, _)| *a == field)?;
    let mut search = 0;
    while let Some(offset) = text[search..].find('<') {
        let start = search + offset;
        let rest = &text[start + 1..];
        let end = rest.find('>').map_or(text.len(), |e| start + 1 + e);
        let element = &text[start + 1..end.min(text.len())];
        let tag: String = element
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let has = element
            .split_whitespace()
            .skip(1)
            .any(|a| a.split('=').next() == Some(field));
        if tags.contains(&tag.as_str()) && !has {
            let line = text[..start].matches('\n').count() + 1;
            let hint = if tag == "texture" {
                " (armlab reads no textures, but the URDF parser requires one; give it a filename or remove the element)"
            } else {
                ""
            };
            return Some(format!(
                "line {line}: <{tag}> has no `{field}` attribute, which it requires{hint}"
            ));
        }
        search = end.min(text.len());
        if search >= text.len() {
            break;
        }
    }
    None
}
