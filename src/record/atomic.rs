//! Output files appear whole or not at all: a regular file is written to a temporary file next
//! to it and renamed over it at the end (a rename within one directory is atomic on POSIX), so a
//! failed run never leaves a half-written file at the path the user gave.
//!
//! That scheme is for regular files only ([`Target`]): a path through symlinks is resolved and
//! the temporary renamed next to the link's target (never over the link), and a character
//! device, a FIFO or `/dev/stdout` is written in place (renaming over it would replace the
//! device node, or the symlink, with a regular file).

use super::RecordError;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The longest file name the usual file systems take (NAME_MAX of Linux), in bytes.
const NAME_MAX: usize = 255;

/// The temporary sibling of `path` that a writer fills before the final rename.
/// Hidden, and unique per process so that parallel runs never share one; within [`NAME_MAX`]
/// whatever the length of `path`'s own name (a long name is cut and a hash of it added).
pub(crate) fn temporary_sibling(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".to_string());
    let suffix = format!(".{}.partial", std::process::id());
    let mut tmp = format!(".{name}{suffix}");
    if tmp.len() > NAME_MAX {
        // FNV-1a of the whole name keeps two long names with one prefix apart.
        let hash = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        });
        let tag = format!("~{:08x}", hash as u32);
        let mut keep = NAME_MAX - 1 - tag.len() - suffix.len();
        while !name.is_char_boundary(keep) {
            keep -= 1;
        }
        tmp = format!(".{}{tag}{suffix}", &name[..keep]);
    }
    match path.parent() {
        Some(dir) => dir.join(tmp),
        None => PathBuf::from(tmp),
    }
}

/// Where the bytes for an output path go.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Target {
    /// A regular file, or a new one: written to `tmp` beside `file` (the path with its symlinks
    /// resolved), then renamed onto `file`.
    Replace { file: PathBuf, tmp: PathBuf },
    /// A character or block device, a FIFO, a socket, or a path through `/proc/*/fd` or
    /// `/dev/fd` (`/dev/stdout`): opened and written in place.
    InPlace(PathBuf),
}

/// True for a path into the kernel's file-descriptor links (`/dev/stdout` → `/proc/self/fd/1`).
fn is_descriptor_link(p: &Path) -> bool {
    p.starts_with("/proc") || p.starts_with("/dev/fd")
}

/// How `path` is written. Symlinks are followed one hop at a time (at most 40, as the kernel
/// does), so a dangling link names the file to create and a link into `/proc/*/fd` is written in
/// place.
pub(crate) fn target(path: &Path) -> Target {
    let mut at = path.to_path_buf();
    for _ in 0..40 {
        if is_descriptor_link(&at) {
            return Target::InPlace(path.to_path_buf());
        }
        match std::fs::symlink_metadata(&at) {
            Ok(meta) if meta.file_type().is_symlink() => match std::fs::read_link(&at) {
                Ok(next) => {
                    at = match at.parent() {
                        Some(dir) if next.is_relative() => dir.join(next),
                        _ => next,
                    };
                }
                Err(_) => break,
            },
            Ok(meta) if meta.is_file() => break,
            Ok(meta) if meta.is_dir() => break,
            // A device, FIFO or socket.
            Ok(_) => return Target::InPlace(path.to_path_buf()),
            Err(_) => break,
        }
    }
    Target::Replace {
        tmp: temporary_sibling(&at),
        file: at,
    }
}

/// True when `path` is written in place (a device, a FIFO, `/dev/stdout`), not through a
/// temporary and a rename.
pub fn writes_in_place(path: &Path) -> bool {
    matches!(target(path), Target::InPlace(_))
}

/// Checks, before any work, that `path` can be written as an output: it names a file (not a
/// folder, no trailing `/`), its folder exists, and a file can be made there (the temporary is
/// created and removed again: this finds a read-only folder, a name too long, a full inode
/// table), or, for a device or FIFO, that it may be opened for writing. The error is worded to
/// follow `PATH: `.
pub fn check_writable(path: &Path) -> Result<(), String> {
    let text = path.as_os_str().to_string_lossy();
    if text.ends_with('/')
        || path.file_name().is_none()
        || matches!(path.file_name().and_then(|n| n.to_str()), Some("." | ".."))
    {
        return Err("expected a file path, got a folder (the path ends in '/')".into());
    }
    if path.is_dir() {
        return Err("expected a file path, got a directory".into());
    }
    match target(path) {
        Target::InPlace(p) => {
            rustix::fs::access(&p, rustix::fs::Access::WRITE_OK)
                .map_err(|e| format!("cannot open for writing: {}", std::io::Error::from(e)))?;
        }
        Target::Replace { file, tmp } => {
            let dir = file
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            match std::fs::metadata(dir) {
                Ok(m) if m.is_dir() => {}
                Ok(_) => {
                    return Err(format!(
                        "{} is a file, not a folder to write into",
                        dir.display()
                    ))
                }
                Err(e) if e.raw_os_error() == Some(libc::ELOOP) => {
                    return Err(format!("the folder {} is a symlink loop", dir.display()))
                }
                Err(_) => return Err(format!("the folder {} does not exist", dir.display())),
            }
            if file.is_dir() {
                return Err(format!(
                    "expected a file path, got a directory ({})",
                    file.display()
                ));
            }
            if file.file_name().is_some_and(|n| n.len() > NAME_MAX) {
                return Err(format!(
                    "the file name has {} bytes, expected at most {NAME_MAX}",
                    file.file_name().map_or(0, |n| n.len())
                ));
            }
            std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&tmp)
                .map_err(|e| format!("cannot create a file in {}: {e}", dir.display()))?;
            let _ = std::fs::remove_file(&tmp);
        }
    }
    Ok(())
}

/// An output being written: a temporary to rename at the end, or a special file in place.
pub(crate) struct OutputFile {
    pub(crate) out: BufWriter<File>,
    /// The temporary and the file it becomes; `None` when written in place.
    pub(crate) replace: Option<(PathBuf, PathBuf)>,
}

/// Opens the output for `path` (see [`Target`]); errors name `path`.
pub(crate) fn open_output(path: &Path) -> Result<OutputFile, RecordError> {
    match target(path) {
        Target::Replace { file, tmp } => {
            let f = File::create(&tmp).map_err(|e| RecordError::io(path, "cannot create", &e))?;
            Ok(OutputFile {
                out: BufWriter::new(f),
                replace: Some((tmp, file)),
            })
        }
        Target::InPlace(p) => {
            // Appending keeps what this process already wrote to a redirected stdout.
            let f = std::fs::OpenOptions::new()
                .append(true)
                .open(&p)
                .map_err(|e| RecordError::io(path, "cannot open for writing", &e))?;
            Ok(OutputFile {
                out: BufWriter::new(f),
                replace: None,
            })
        }
    }
}

impl OutputFile {
    /// Flushes, syncs a regular file and renames it onto its path. On error the temporary is
    /// removed.
    pub(crate) fn finish(self, path: &Path) -> Result<(), RecordError> {
        let replace = self.replace;
        let result = (|| {
            let file = self
                .out
                .into_inner()
                .map_err(|e| RecordError::io(path, "cannot write", e.error()))?;
            if replace.is_some() {
                file.sync_all()
                    .map_err(|e| RecordError::io(path, "cannot write", &e))?;
            }
            Ok(())
        })();
        match (result, replace) {
            (Ok(()), Some((tmp, file))) => commit(&tmp, &file).map_err(|e| match e {
                RecordError::Io { reason, .. } => RecordError::Io {
                    path: path.display().to_string(),
                    reason,
                },
                other => other,
            }),
            (Ok(()), None) => Ok(()),
            (Err(e), Some((tmp, _))) => {
                let _ = std::fs::remove_file(&tmp);
                Err(e)
            }
            (Err(e), None) => Err(e),
        }
    }
}

/// Writes `path` through `fill`; on any error the temporary file is removed and `path` is left
/// as it was (absent, or with its previous contents). A special file is written in place.
pub(crate) fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> Result<(), RecordError>,
) -> Result<(), RecordError> {
    let mut output = open_output(path)?;
    match fill(&mut output.out) {
        Ok(()) => output.finish(path),
        Err(e) => {
            if let Some((tmp, _)) = &output.replace {
                let _ = std::fs::remove_file(tmp);
            }
            Err(e)
        }
    }
}

/// Writes `bytes` to `path` whole or not at all (see `Target`); errors name `path`.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), RecordError> {
    write_atomically(path, |out| {
        out.write_all(bytes)
            .map_err(|e| RecordError::io(path, "cannot write", &e))
    })
}

/// Moves a finished temporary file onto its target (used by writers that own their file, like
/// the rerun sink); removes the temporary if that fails.
pub(crate) fn commit(tmp: &Path, path: &Path) -> Result<(), RecordError> {
    std::fs::rename(tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(tmp);
        RecordError::io(path, "cannot replace", &e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_stay_within_name_max_and_apart() {
        let dir = Path::new("/tmp");
        let a = dir.join(format!("{}.csv", "a".repeat(250)));
        let b = dir.join(format!("{}.rrd", "a".repeat(250)));
        let (ta, tb) = (temporary_sibling(&a), temporary_sibling(&b));
        assert!(ta.file_name().unwrap().len() <= NAME_MAX, "{ta:?}");
        assert_ne!(ta, tb);
        let short = temporary_sibling(Path::new("out.csv"));
        assert_eq!(
            short,
            PathBuf::from(format!(".out.csv.{}.partial", std::process::id()))
        );
        let wide = dir.join("é".repeat(127));
        assert!(temporary_sibling(&wide).file_name().unwrap().len() <= NAME_MAX);
    }

    #[test]
    fn devices_are_written_in_place_and_links_resolved() {
        assert_eq!(
            target(Path::new("/dev/null")),
            Target::InPlace("/dev/null".into())
        );
        assert!(matches!(
            target(Path::new("/dev/stdout")),
            Target::InPlace(_)
        ));
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.csv");
        std::fs::write(&real, "x").unwrap();
        let link = dir.path().join("link.csv");
        std::os::unix::fs::symlink("real.csv", &link).unwrap();
        match target(&link) {
            Target::Replace { file, tmp } => {
                assert_eq!(file, real);
                assert_eq!(tmp.parent(), Some(dir.path()));
            }
            other => panic!("{other:?}"),
        }
        write_atomically(&link, |out| {
            out.write_all(b"new")
                .map_err(|e| RecordError::io(&link, "w", &e))
        })
        .unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "new");
        assert!(check_writable(&dir.path().join("d/")).is_err());
        assert!(check_writable(&real.join("x.csv")).is_err());
    }
}
