//! Output files appear whole or not at all: everything is written to a temporary file next to
//! the target and renamed over it at the end (a rename within one directory is atomic on POSIX),
//! so a failed run never leaves a half-written file at the path the user gave.

use super::RecordError;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary sibling of `path` that a writer fills before the final rename.
/// Hidden, and unique per process so that parallel runs never share one.
pub(crate) fn temporary_sibling(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".to_string());
    let tmp = format!(".{name}.{}.partial", std::process::id());
    match path.parent() {
        Some(dir) => dir.join(tmp),
        None => PathBuf::from(tmp),
    }
}

/// Writes `path` through `fill`; on any error the temporary file is removed and `path` is left
/// as it was (absent, or with its previous contents).
pub(crate) fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> Result<(), RecordError>,
) -> Result<(), RecordError> {
    let tmp = temporary_sibling(path);
    let result = (|| {
        let file = File::create(&tmp).map_err(|e| RecordError::io(path, "cannot create", &e))?;
        let mut out = BufWriter::new(file);
        fill(&mut out)?;
        let file = out
            .into_inner()
            .map_err(|e| RecordError::io(path, "cannot write", e.error()))?;
        file.sync_all()
            .map_err(|e| RecordError::io(path, "cannot write", &e))?;
        drop(file);
        std::fs::rename(&tmp, path).map_err(|e| RecordError::io(path, "cannot replace", &e))
    })();
    if result.is_err() {
        // Best effort: the temporary may not even exist if creating it failed.
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Moves a finished temporary file onto its target (used by writers that own their file, like
/// the rerun sink); removes the temporary if that fails.
pub(crate) fn commit(tmp: &Path, path: &Path) -> Result<(), RecordError> {
    std::fs::rename(tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(tmp);
        RecordError::io(path, "cannot replace", &e)
    })
}
