//! Mesh files of robot descriptions (COLLADA, STL, OBJ), read with the `mesh-loader` crate: the
//! triangles the viewer draws and the vertices the engine wraps in convex hulls. COLLADA node
//! transforms and `<unit meter>` are applied by the loader, so positions are in the mesh file's
//! frame in metres before the URDF's `scale`.

use nalgebra::Vector3;
use std::path::Path;

/// One part of a mesh file (a COLLADA geometry or OBJ group; STL has one), scaled.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshPart {
    /// Vertex positions, m, in the mesh file's frame times the URDF scale.
    pub positions: Vec<[f32; 3]>,
    /// Vertex normals (empty when the file has none or they do not match the positions).
    pub normals: Vec<[f32; 3]>,
    /// Triangles as indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
    /// The part's own diffuse colour (RGBA in 0..1), if its file gives one.
    pub rgba: Option<[f32; 4]>,
}

/// The largest mesh file read (256 MiB; robot description packages ship meshes of a few MB).
pub const MAX_MESH_BYTES: u64 = 256 << 20;

/// Formats `mesh-loader` reads, by lower-case file extension.
pub const MESH_EXTENSIONS: [&str; 3] = ["dae", "stl", "obj"];

/// The parts of the mesh file at `path`, positions multiplied component-wise by `scale`.
/// Errors name the file and say why it cannot be read (missing, unsupported format, no
/// triangles).
pub fn load_mesh(path: &Path, scale: &Vector3<f64>) -> Result<Vec<MeshPart>, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    if !MESH_EXTENSIONS.contains(&ext.as_str()) {
        return Err(format!(
            "{}: mesh format '.{ext}' is not supported (COLLADA .dae, STL and OBJ are)",
            path.display()
        ));
    }
    // Read here, through the input bound (a FIFO or /dev/zero cannot make it read without end),
    // then checked where mesh-loader would trust it.
    let bytes = crate::files::read_input_bytes(path, MAX_MESH_BYTES).map_err(|e| e.to_string())?;
    parse_mesh(&bytes, path, scale)
}

/// [`load_mesh`] on the bytes of a file already read; `path` names it in errors, gives its
/// format (by extension) and anchors the files it names (an OBJ's `.mtl`).
pub fn parse_mesh(
    bytes: &[u8],
    path: &Path,
    scale: &Vector3<f64>,
) -> Result<Vec<MeshPart>, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    let named = |why: String| format!("{}: {why}", path.display());
    if !MESH_EXTENSIONS.contains(&ext.as_str()) {
        return Err(named(format!(
            "mesh format '.{ext}' is not supported (COLLADA .dae, STL and OBJ are)"
        )));
    }
    if bytes.len() as u64 > MAX_MESH_BYTES {
        return Err(named(format!(
            "the mesh file has {} bytes, expected at most {MAX_MESH_BYTES}",
            bytes.len()
        )));
    }
    let binary_stl = ext == "stl" && check_stl(bytes).map_err(named)?;
    if binary_stl && bytes.starts_with(b"solid") {
        // A binary STL whose free-form header starts with "solid", which mesh-loader can take
        // for ASCII: its count fits its size exactly (an ASCII file's bytes 80..84 would claim
        // over 5e8 triangles, far past the size bound), so it is binary.
        let mut binary = bytes.to_vec();
        binary[..5].copy_from_slice(b"armla");
        return parse_mesh(&binary, path, scale);
    }
    if ext == "dae" {
        crate::files::check_xml_depth(bytes).map_err(named)?;
        check_collada(bytes).map_err(named)?;
    }
    let scene = contained(|| {
        // Files the mesh names (an OBJ's .mtl) go through the same bound.
        mesh_loader::Loader::default().load_from_slice_with_reader(bytes, path, |p| {
            crate::files::read_input_bytes(p, MAX_MESH_BYTES).map_err(std::io::Error::other)
        })
    })
    .map_err(|panic| named(format!("the mesh reader failed: {panic}")))?
    .map_err(|e| named(e.to_string()))?;
    let s = [scale.x as f32, scale.y as f32, scale.z as f32];
    // A negative scale count flips the winding; normals flip with the mirrored axes.
    let flip = s.iter().filter(|v| **v < 0.0).count() % 2 == 1;
    let mut parts = Vec::with_capacity(scene.meshes.len());
    for (k, mesh) in scene.meshes.iter().enumerate() {
        let n = mesh.vertices.len();
        if let Some(f) = mesh
            .faces
            .iter()
            .find(|f| f.iter().any(|&i| (i as usize) >= n))
        {
            return Err(named(format!(
                "part {k}: a triangle refers to vertex {} of {n}",
                f.iter().max().copied().unwrap_or(0)
            )));
        }
        if mesh.vertices.is_empty() || mesh.faces.is_empty() {
            continue;
        }
        let finite = |v: &[f32; 3]| v.iter().all(|x| x.is_finite());
        if !mesh.vertices.iter().all(finite) {
            return Err(format!("{}: non-finite vertex coordinates", path.display()));
        }
        let positions = mesh
            .vertices
            .iter()
            .map(|v| [v[0] * s[0], v[1] * s[1], v[2] * s[2]])
            .collect();
        let normals = if mesh.normals.len() == n && mesh.normals.iter().all(finite) {
            let sign = |x: f32| if x < 0.0 { -1.0 } else { 1.0 };
            mesh.normals
                .iter()
                .map(|v| [v[0] * sign(s[0]), v[1] * sign(s[1]), v[2] * sign(s[2])])
                .collect()
        } else {
            Vec::new()
        };
        let triangles = mesh
            .faces
            .iter()
            .map(|f| if flip { [f[0], f[2], f[1]] } else { *f })
            .collect();
        // mesh-loader keeps one material per mesh, in mesh order, for COLLADA and OBJ.
        let rgba = scene.materials.get(k).and_then(|m| m.color.diffuse);
        parts.push(MeshPart {
            positions,
            normals,
            triangles,
            rgba,
        });
    }
    if parts.is_empty() {
        return Err(format!("{}: no triangles", path.display()));
    }
    Ok(parts)
}

/// Checks what mesh-loader does not: a binary STL's triangle count must be the one its size
/// holds (mesh-loader takes the size and ignores the count, so a file cut at a triangle boundary
/// or a header claiming 4e9 triangles would pass silently). ASCII STL (`solid` ...) is left to
/// the reader. True for a binary STL.
fn check_stl(bytes: &[u8]) -> Result<bool, String> {
    const HEADER: usize = 84;
    const TRIANGLE: usize = 50;
    if bytes.len() < HEADER {
        if bytes.starts_with(b"solid") {
            return Ok(false);
        }
        return Err(format!(
            "{} bytes: too short for a binary STL (84-byte header) and not ASCII STL",
            bytes.len()
        ));
    }
    let claimed = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
    let body = bytes.len() - HEADER;
    let trailing = body % TRIANGLE;
    let clean_end = trailing == 0
        || (trailing == 1 && bytes.ends_with(b"\n"))
        || (trailing == 2 && bytes.ends_with(b"\r\n"));
    let held = body / TRIANGLE;
    if clean_end && held == claimed {
        return Ok(true);
    }
    if bytes.starts_with(b"solid") && std::str::from_utf8(bytes).is_ok() {
        // ASCII STL: the reader parses it.
        return Ok(false);
    }
    Err(format!(
        "the binary STL header claims {claimed} triangles ({} bytes), the file has {} bytes \
         ({held} whole triangles): truncated or corrupt",
        HEADER as u64 + TRIANGLE as u64 * claimed as u64,
        bytes.len()
    ))
}

/// The value of attribute `name` in the text of one start tag (`<input semantic=".." offset="1"`).
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let mut from = 0;
    while let Some(at) = tag[from..].find(name) {
        let start = from + at;
        from = start + name.len();
        let before_ok = start > 0 && tag.as_bytes()[start - 1].is_ascii_whitespace();
        let rest = tag[from..].trim_start();
        if before_ok && rest.starts_with('=') {
            let rest = rest[1..].trim_start();
            let quote = rest.chars().next()?;
            if quote == '"' || quote == '\'' {
                let value = &rest[1..];
                return value.find(quote).map(|end| &value[..end]);
            }
        }
    }
    None
}

/// Checks what mesh-loader's COLLADA reader trusts: it reserves memory from the file's `count`
/// attributes, `<vcount>` values and input offsets before reading the data they announce (a
/// `count="4000000000"` aborts the process on the allocation), and it loops without end on a
/// non-empty `<Name_array>` or `<IDREF_array>` in a geometry. A count must fit in the file (every
/// value takes at least a byte), and so must the indices a primitive announces.
fn check_collada(bytes: &[u8]) -> Result<(), String> {
    // mesh-loader also decodes UTF-16; armlab reads UTF-8 only, so that every count is checked.
    let text = std::str::from_utf8(bytes).map_err(|e| {
        format!(
            "a COLLADA file must be UTF-8 text (invalid at byte {})",
            e.valid_up_to()
        )
    })?;
    let room = bytes.len() as u64;
    // The primitive being read: its kind, count, largest input offset, <vcount> sum.
    let mut primitive: Option<(&str, u64, u64, u64)> = None;
    let mut in_geometries = false;
    let mut at = 0;
    while let Some(open) = text[at..].find('<') {
        let start = at + open;
        let Some(len) = text[start..].find('>') else {
            break;
        };
        let tag = &text[start + 1..start + len];
        at = start + len + 1;
        if tag.starts_with('!') || tag.starts_with('?') {
            continue;
        }
        let closing = tag.starts_with('/');
        let name: &str = tag
            .trim_start_matches('/')
            .split(|c: char| c.is_ascii_whitespace() || c == '/')
            .next()
            .unwrap_or("");
        let number = |value: &str| value.trim().parse::<u64>().ok();
        if closing {
            match name {
                "library_geometries" => in_geometries = false,
                "triangles" | "lines" | "polylist" | "polygons" | "linestrips" | "trifans"
                | "tristrips" => primitive = None,
                _ => {}
            }
            continue;
        }
        if let Some(count) = attribute(tag, "count").and_then(number) {
            if count > room {
                return Err(format!(
                    "<{name}> declares count=\"{count}\", more than the file's {room} bytes can hold"
                ));
            }
        }
        let body = || {
            let end = text[at..].find('<').map_or(text.len(), |e| at + e);
            &text[at..end]
        };
        match name {
            "library_geometries" => in_geometries = true,
            "Name_array" | "IDREF_array" if in_geometries && !body().trim().is_empty() => {
                return Err(format!(
                    "a <{name}> in a geometry (not read: the COLLADA reader cannot parse it)"
                ));
            }
            "triangles" | "lines" | "polylist" | "polygons" | "linestrips" | "trifans"
            | "tristrips" => {
                let count = attribute(tag, "count").and_then(number).unwrap_or(0);
                primitive = Some((name, count, 0, 0));
            }
            "input" => {
                if let (Some(p), Some(offset)) =
                    (&mut primitive, attribute(tag, "offset").and_then(number))
                {
                    p.2 = p.2.max(offset);
                }
            }
            "vcount" => {
                if let Some(p) = &mut primitive {
                    p.3 = body()
                        .split_ascii_whitespace()
                        .filter_map(|v| v.parse::<u64>().ok())
                        .fold(0u64, u64::saturating_add);
                }
            }
            "p" => {
                if let Some((kind, count, offset, vcount)) = primitive {
                    let per = match kind {
                        "triangles" => count.saturating_mul(3),
                        "lines" => count.saturating_mul(2),
                        "polylist" => vcount,
                        _ => 0,
                    };
                    let indices = per.saturating_mul(offset.saturating_add(1));
                    if indices > room {
                        return Err(format!(
                            "<{kind} count=\"{count}\"> announces {indices} indices, more than the \
                             file's {room} bytes can hold"
                        ));
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

thread_local! {
    /// Set while [`contained`] runs: the panic hook stays quiet on this thread.
    static CONTAINING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs a third-party reader with its panics caught (mesh-loader indexes its COLLADA sources
/// with the file's numbers unchecked): a panic becomes its message, printed nowhere, so that a
/// corrupt file is an error naming it rather than a crash.
fn contained<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    static QUIET_HOOK: std::sync::Once = std::sync::Once::new();
    QUIET_HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !CONTAINING.with(|c| c.get()) {
                previous(info);
            }
        }));
    });
    let was = CONTAINING.with(|c| c.replace(true));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    CONTAINING.with(|c| c.set(was));
    result.map_err(|payload| {
        payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".into())
    })
}

/// Every vertex of the mesh at `path` (all parts), scaled, for convex hulls; each within
/// [`crate::config::MAX_WORLD_EXTENT`] (collision queries lose all precision far out).
pub fn load_vertices(path: &Path, scale: &Vector3<f64>) -> Result<Vec<Vector3<f64>>, String> {
    let parts = load_mesh(path, scale)?;
    let points: Vec<Vector3<f64>> = parts
        .iter()
        .flat_map(|p| &p.positions)
        .map(|v| Vector3::new(v[0] as f64, v[1] as f64, v[2] as f64))
        .collect();
    let limit = crate::config::MAX_WORLD_EXTENT;
    if let Some(p) = points
        .iter()
        .find(|p| p.amax().is_nan() || p.amax() > limit)
    {
        return Err(format!(
            "{}: a vertex (scaled) lies at {:?} m, beyond {limit:e} m",
            path.display(),
            p.as_slice()
        ));
    }
    Ok(points)
}

/// The bytes of a binary STL, the format [`load_mesh`] reads (tests write their meshes with it): the 80-byte `header` (cut or padded with spaces), the triangle
/// count `claimed` (which a hostile file may make differ from the triangles that follow), then
/// each triangle as a zero normal, its three vertices (f32, little-endian) and a zero attribute.
pub fn binary_stl(header: &[u8], claimed: u32, triangles: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut bytes = header[..header.len().min(80)].to_vec();
    bytes.resize(80, b' ');
    bytes.extend_from_slice(&claimed.to_le_bytes());
    for triangle in triangles {
        bytes.extend_from_slice(&[0u8; 12]);
        for c in triangle.iter().flatten() {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
        bytes.extend_from_slice(&[0u8; 2]);
    }
    bytes
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn write(dir: &Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let p = dir.join(name);
        std::fs::File::create(&p).unwrap().write_all(bytes).unwrap();
        p
    }

    fn tetrahedron_stl_binary() -> Vec<u8> {
        let v = [
            [0.0f32, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        // A header starting with "solid" must still be read as binary (its size says so).
        super::binary_stl(
            b"solid but actually binary",
            faces.len() as u32,
            &faces.map(|f| f.map(|i| v[i])),
        )
    }

    #[test]
    fn binary_and_ascii_stl_and_obj_are_read_and_scaled() {
        let dir = tempfile::tempdir().unwrap();
        let bin = write(dir.path(), "t.stl", &tetrahedron_stl_binary());
        let pts = load_vertices(&bin, &Vector3::new(2.0, 2.0, 2.0)).unwrap();
        let max_z = pts.iter().map(|p| p.z).fold(f64::MIN, f64::max);
        assert_eq!(max_z, 2.0); // exact: 1 × 2 in f32
        let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 1 2 3\nvertex 4 5 6\nvertex 7 8 9\nendloop\nendfacet\nendsolid t\n";
        let p = write(dir.path(), "a.STL", ascii.as_bytes());
        let pts = load_vertices(&p, &Vector3::repeat(1.0)).unwrap();
        assert!(pts.contains(&Vector3::new(7.0, 8.0, 9.0)), "{pts:?}");
        let obj = "v 1 2 3\nv -1 -2 -3\nv 0 0 1\nf 1 2 3\n";
        let p = write(dir.path(), "o.obj", obj.as_bytes());
        let parts = load_mesh(&p, &Vector3::repeat(1.0)).unwrap();
        assert_eq!(parts[0].triangles.len(), 1);
        assert!(parts[0].positions.contains(&[-1.0, -2.0, -3.0]));
    }

    #[test]
    fn the_collada_fixture_has_its_unit_and_colour() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/tetra.dae");
        let parts = load_mesh(&p, &Vector3::repeat(1.0)).unwrap();
        assert_eq!(parts.len(), 1);
        assert_eq!(parts[0].triangles.len(), 4);
        // The fixture is in centimetres (<unit meter="0.01">) with a 10-unit edge: 0.1 m.
        let max_x = parts[0]
            .positions
            .iter()
            .map(|v| v[0])
            .fold(f32::MIN, f32::max);
        assert!((max_x - 0.1).abs() < 1e-6, "{max_x}");
        let rgba = parts[0]
            .rgba
            .expect("the fixture's material has a diffuse colour");
        assert!((rgba[0] - 0.9).abs() < 1e-6 && rgba[2] < 0.2, "{rgba:?}");
    }

    #[test]
    fn unsupported_and_missing_files_say_why() {
        let e = load_mesh(Path::new("robot.ply"), &Vector3::repeat(1.0)).unwrap_err();
        assert!(
            e.contains("robot.ply") && e.contains("not supported"),
            "{e}"
        );
        let e = load_mesh(Path::new("/nonexistent/x.dae"), &Vector3::repeat(1.0)).unwrap_err();
        assert!(e.contains("/nonexistent/x.dae"), "{e}");
    }
}
