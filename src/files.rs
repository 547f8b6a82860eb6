//! Reading the user's input files: every input (scene, URDF, mesh, sweep part and sidecar) is
//! read through [`read_input`], which refuses what is not a file to read (a folder, a character or
//! block device, a socket) and stops at [`MAX_INPUT_BYTES`] whatever the file claims, so that a
//! FIFO, a process substitution or `/dev/zero` cannot make armlab read without end. XML inputs
//! (URDF, COLLADA) are checked for their nesting depth ([`check_xml_depth`]) before a recursive
//! parser sees them.
//!
//! This module names no other layer: every layer that reads a file may use it.

use std::io::Read;
use std::path::Path;

/// The largest input file read (256 MiB, the bound of mesh files; robot descriptions and scenes
/// are a few kB to a few MB).
pub const MAX_INPUT_BYTES: u64 = 256 << 20;

/// The deepest element nesting accepted in an XML input. URDFs nest about 5 levels and COLLADA
/// node hierarchies rarely 30; the recursive parsers behind urdf-rs and mesh-loader overflow the
/// stack on tens of thousands.
pub const MAX_XML_DEPTH: usize = 200;

/// Why an input file cannot be read: the path and the reason ("is a character device, expected
/// a file").
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{path}: {why}")]
pub struct InputError {
    /// The path as given, for the message.
    pub path: String,
    /// What is wrong with it, worded to follow the path.
    pub why: String,
}

/// Why `path` is not an input file to read (None: it is a regular file or a FIFO), in the words
/// of [`InputError::why`]: "not found", "is a folder, expected a file", "is a symlink loop".
pub fn not_an_input(path: &Path) -> Option<String> {
    match std::fs::metadata(path) {
        Err(e) => Some(open_error(&e)),
        Ok(meta) => not_readable_kind(&meta).map(|kind| format!("is {kind}, expected a file")),
    }
}

/// What an input path is, in words, if it is not something to read (a folder, a device, a
/// socket); `None` for a regular file or a FIFO.
fn not_readable_kind(meta: &std::fs::Metadata) -> Option<&'static str> {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    if t.is_dir() {
        Some("a folder")
    } else if t.is_char_device() {
        Some("a character device")
    } else if t.is_block_device() {
        Some("a block device")
    } else if t.is_socket() {
        Some("a socket")
    } else {
        None
    }
}

/// Why `path` cannot be opened, worded for a person: "does not exist", "is a symlink loop", ...
pub fn open_error(e: &std::io::Error) -> String {
    if e.raw_os_error() == Some(libc::ELOOP) {
        return "is a symlink loop (too many levels of symbolic links)".into();
    }
    match e.kind() {
        std::io::ErrorKind::NotFound => "not found".into(),
        _ => format!("cannot be read: {e}"),
    }
}

/// The bytes of the input file at `path`, at most `limit` of them (an error beyond). Refuses
/// folders, devices and sockets; a FIFO is read until its end or the bound.
pub fn read_input_bytes(path: &Path, limit: u64) -> Result<Vec<u8>, InputError> {
    let refused = |why: String| InputError {
        path: path.display().to_string(),
        why,
    };
    let meta = std::fs::metadata(path).map_err(|e| refused(open_error(&e)))?;
    if let Some(kind) = not_readable_kind(&meta) {
        return Err(refused(format!("is {kind}, expected a file")));
    }
    if meta.is_file() && meta.len() > limit {
        return Err(refused(format!(
            "the file has {} bytes, expected at most {limit}",
            meta.len()
        )));
    }
    let file = std::fs::File::open(path).map_err(|e| refused(open_error(&e)))?;
    let mut bytes = Vec::with_capacity(if meta.is_file() {
        meta.len() as usize
    } else {
        0
    });
    // One byte past the bound tells a file at the bound from a longer stream.
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| refused(format!("cannot be read: {e}")))?;
    if bytes.len() as u64 > limit {
        return Err(refused(format!(
            "holds more than {limit} bytes, expected at most that"
        )));
    }
    Ok(bytes)
}

/// The input file at `path` as UTF-8 text, through [`read_input_bytes`] with [`MAX_INPUT_BYTES`].
pub fn read_input(path: &Path) -> Result<String, InputError> {
    let bytes = read_input_bytes(path, MAX_INPUT_BYTES)?;
    String::from_utf8(bytes).map_err(|e| InputError {
        path: path.display().to_string(),
        why: format!(
            "is not UTF-8 text (invalid at byte {})",
            e.utf8_error().valid_up_to()
        ),
    })
}

/// The deepest element nesting of XML `text` and the line where it first reaches it, scanned
/// iteratively (comments, CDATA, processing instructions, declarations and quoted attribute
/// values skipped). Malformed XML is left to the parser: this only bounds its recursion.
pub fn xml_depth(text: &[u8]) -> (usize, usize) {
    let mut depth = 0usize;
    let (mut max, mut max_line) = (0usize, 1usize);
    let mut line = 1usize;
    let mut i = 0usize;
    let n = text.len();
    let find = |from: usize, pat: &[u8]| -> usize {
        text[from.min(n)..]
            .windows(pat.len())
            .position(|w| w == pat)
            .map_or(n, |p| from + p + pat.len())
    };
    while i < n {
        let c = text[i];
        if c == b'\n' {
            line += 1;
        }
        if c != b'<' {
            i += 1;
            continue;
        }
        let rest = &text[i..];
        let skip_to = if rest.starts_with(b"<!--") {
            Some(find(i + 4, b"-->"))
        } else if rest.starts_with(b"<![CDATA[") {
            Some(find(i + 9, b"]]>"))
        } else if rest.starts_with(b"<?") {
            Some(find(i + 2, b"?>"))
        } else if rest.starts_with(b"<!") {
            Some(find(i + 2, b">"))
        } else {
            None
        };
        if let Some(end) = skip_to {
            line += text[i..end.min(n)].iter().filter(|&&b| b == b'\n').count();
            i = end;
            continue;
        }
        let closing = rest.get(1) == Some(&b'/');
        // The end of the tag, outside quoted attribute values.
        let mut j = i + 1;
        let mut quote = None;
        while j < n {
            let b = text[j];
            if b == b'\n' {
                line += 1;
            }
            match quote {
                Some(q) if b == q => quote = None,
                Some(_) => {}
                None if b == b'"' || b == b'\'' => quote = Some(b),
                None if b == b'>' => break,
                None => {}
            }
            j += 1;
        }
        let self_closing = j > i + 1 && text.get(j - 1) == Some(&b'/');
        if closing {
            depth = depth.saturating_sub(1);
        } else if !self_closing {
            depth += 1;
            if depth > max {
                max = depth;
                max_line = line;
            }
        }
        i = j + 1;
    }
    (max, max_line)
}

/// Refuses XML nested deeper than [`MAX_XML_DEPTH`], naming the line where it goes too deep.
pub fn check_xml_depth(text: &[u8]) -> Result<(), String> {
    let (depth, line) = xml_depth(text);
    if depth > MAX_XML_DEPTH {
        return Err(format!(
            "elements nested {depth} deep (deepest at line {line}), expected at most {MAX_XML_DEPTH}"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_skips_comments_declarations_and_quoted_brackets() {
        let xml = br#"<?xml version="1.0"?>
<!DOCTYPE r>
<robot name="a>b"><!-- <x><y><z> -->
  <link name="l"><visual/><![CDATA[<q><q>]]></link>
</robot>"#;
        assert_eq!(xml_depth(xml).0, 2);
        let deep = "<a>".repeat(1000) + &"</a>".repeat(1000);
        assert_eq!(xml_depth(deep.as_bytes()).0, 1000);
        assert!(check_xml_depth(deep.as_bytes()).is_err());
        assert!(check_xml_depth(xml).is_ok());
    }

    #[test]
    fn devices_folders_and_endless_streams_are_refused() {
        let e = read_input(Path::new("/dev/zero")).unwrap_err().to_string();
        assert!(
            e.contains("/dev/zero") && e.contains("character device"),
            "{e}"
        );
        let e = read_input(Path::new("/")).unwrap_err().to_string();
        assert!(e.contains("folder"), "{e}");
        let e = read_input(Path::new("/nonexistent/x"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not found"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("big");
        std::fs::write(&p, vec![b'x'; 100]).unwrap();
        assert!(read_input_bytes(&p, 100).is_ok());
        let e = read_input_bytes(&p, 99).unwrap_err().to_string();
        assert!(e.contains("100 bytes"), "{e}");
        let l = dir.path().join("loop");
        std::os::unix::fs::symlink(&l, &l).unwrap();
        let e = read_input(&l).unwrap_err().to_string();
        assert!(e.contains("symlink loop"), "{e}");
    }
}
