//! Vertices of mesh files, for convex-hull collision shapes. Only the formats that robot
//! description packages use for collision meshes and that need no parser dependency: STL (binary
//! and ASCII) and Wavefront OBJ. Anything else is reported so the caller can skip the shape.

use nalgebra::Vector3;
use std::path::Path;

/// True for the formats [`load_vertices`] reads (STL, OBJ; by extension, any case).
pub fn is_supported(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("stl") || e.eq_ignore_ascii_case("obj"))
}

/// The vertices of the mesh at `path`, multiplied component-wise by `scale`.
pub fn load_vertices(path: &Path, scale: &Vector3<f64>) -> Result<Vec<Vector3<f64>>, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    // Read whole, so its size is checked first: collision hulls need a few thousand points.
    let size = std::fs::metadata(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?
        .len();
    if size > MAX_MESH_BYTES {
        return Err(format!(
            "{}: the mesh file has {size} bytes, expected at most {MAX_MESH_BYTES}",
            path.display()
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let points = match ext.as_str() {
        "stl" => stl_vertices(&bytes),
        "obj" => obj_vertices(&bytes),
        other => Err(format!(
            "mesh format '.{other}' is not supported (STL and OBJ are)"
        )),
    }
    .map_err(|e| format!("{}: {e}", path.display()))?;
    if points.is_empty() {
        return Err(format!("{}: no vertices", path.display()));
    }
    let points: Vec<Vector3<f64>> = points.into_iter().map(|p| p.component_mul(scale)).collect();
    // Collision queries lose all precision far out (see config::MAX_WORLD_EXTENT).
    if let Some(p) = points
        .iter()
        .find(|p| p.amax().is_nan() || p.amax() > crate::config::MAX_WORLD_EXTENT)
    {
        return Err(format!(
            "{}: a vertex (scaled) lies at {:?} m, beyond {:e} m",
            path.display(),
            p.as_slice(),
            crate::config::MAX_WORLD_EXTENT
        ));
    }
    Ok(points)
}

/// The largest mesh file read (256 MiB; robot description packages ship collision meshes of a
/// few MB at most).
pub const MAX_MESH_BYTES: u64 = 256 << 20;

/// Binary STL: 80-byte header, u32 triangle count, 50 bytes per triangle (normal, 3 vertices,
/// attribute). A file whose size matches that layout is binary even if its header says "solid".
fn stl_vertices(bytes: &[u8]) -> Result<Vec<Vector3<f64>>, String> {
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if n.checked_mul(50).and_then(|b| b.checked_add(84)) == Some(bytes.len()) {
            let f = |o: usize| {
                f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64
            };
            let mut out = Vec::with_capacity(3 * n);
            for t in 0..n {
                let base = 84 + 50 * t + 12; // skip the facet normal
                for v in 0..3 {
                    let o = base + 12 * v;
                    let p = Vector3::new(f(o), f(o + 4), f(o + 8));
                    if !p.iter().all(|c| c.is_finite()) {
                        return Err(format!("triangle {t}: a vertex is not finite"));
                    }
                    out.push(p);
                }
            }
            return Ok(out);
        }
    }
    let text = std::str::from_utf8(bytes).map_err(|_| "neither binary nor ASCII STL")?;
    let mut out = Vec::new();
    for line in text.lines() {
        let mut words = line.split_whitespace();
        if words.next() == Some("vertex") {
            out.push(three_numbers(words).ok_or_else(|| format!("bad vertex line '{line}'"))?);
        }
    }
    Ok(out)
}

fn obj_vertices(bytes: &[u8]) -> Result<Vec<Vector3<f64>>, String> {
    let text = String::from_utf8_lossy(bytes);
    let mut out = Vec::new();
    for line in text.lines() {
        let mut words = line.split_whitespace();
        if words.next() == Some("v") {
            out.push(three_numbers(words).ok_or_else(|| format!("bad vertex line '{line}'"))?);
        }
    }
    Ok(out)
}

fn three_numbers<'a>(mut words: impl Iterator<Item = &'a str>) -> Option<Vector3<f64>> {
    let mut next = || words.next()?.parse::<f64>().ok().filter(|v| v.is_finite());
    Some(Vector3::new(next()?, next()?, next()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetrahedron() -> [[f32; 3]; 4] {
        [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ]
    }

    #[test]
    fn binary_stl_with_solid_header_is_read_as_binary() {
        let v = tetrahedron();
        let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let mut bytes = b"solid but actually binary".to_vec();
        bytes.resize(80, b' ');
        bytes.extend_from_slice(&(faces.len() as u32).to_le_bytes());
        for f in faces {
            bytes.extend_from_slice(&[0u8; 12]);
            for i in f {
                for c in v[i] {
                    bytes.extend_from_slice(&c.to_le_bytes());
                }
            }
            bytes.extend_from_slice(&[0u8; 2]);
        }
        let pts = stl_vertices(&bytes).unwrap();
        assert_eq!(pts.len(), 12);
        assert_eq!(pts[5], Vector3::new(0.0, 0.0, 1.0)); // second face, third vertex = v3
    }

    #[test]
    fn ascii_stl_and_obj() {
        let stl = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 1 2 3\nvertex 4 5 6\nvertex 7 8 9\nendloop\nendfacet\nendsolid t\n";
        assert_eq!(
            stl_vertices(stl.as_bytes()).unwrap()[2],
            Vector3::new(7.0, 8.0, 9.0)
        );
        let obj = "# cube\nv 1 2 3\nvn 0 0 1\nv -1 -2 -3 1.0\nf 1 2 2\n";
        let pts = obj_vertices(obj.as_bytes()).unwrap();
        assert_eq!(
            pts,
            vec![Vector3::new(1.0, 2.0, 3.0), Vector3::new(-1.0, -2.0, -3.0)]
        );
    }
}
