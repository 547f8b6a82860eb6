//! The one error type of scene handling: a single line `<file>: <key path>: <what was expected>`.

use std::path::{Path, PathBuf};

/// A bad scene: which file, which key (TOML path with array indices as numbers, e.g.
/// `objects.0.stiffness`; empty for whole-file problems) and what was expected.
///
/// `Display` is always one line: `<file>: <key>: <message>`, or `<key>: <message>` when the file is
/// not known yet (errors from [`crate::reference::from_config`] before [`SceneError::in_file`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", render(.file, .key, .message))]
pub struct SceneError {
    /// The scene file as it was given (not canonicalised), empty if unknown.
    pub file: PathBuf,
    /// Key path, e.g. `controller.kp` or `objects.0.size.2`; empty for whole-file errors.
    pub key: String,
    /// What was expected (and what was found).
    pub message: String,
}

impl SceneError {
    pub fn new(
        file: impl Into<PathBuf>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        SceneError {
            file: file.into(),
            key: key.into(),
            message: one_line(&message.into()),
        }
    }

    /// An error about `key` whose file is filled in later (see [`SceneError::in_file`]).
    pub fn at(key: impl Into<String>, message: impl Into<String>) -> Self {
        SceneError::new(PathBuf::new(), key, message)
    }

    /// Names the file if the error does not name one yet.
    pub fn in_file(mut self, file: &Path) -> Self {
        if self.file.as_os_str().is_empty() {
            self.file = file.to_path_buf();
        }
        self
    }
}

fn render(file: &Path, key: &str, message: &str) -> String {
    let mut line = String::new();
    if !file.as_os_str().is_empty() {
        line.push_str(&file.display().to_string());
        line.push_str(": ");
    }
    if !key.is_empty() {
        line.push_str(key);
        line.push_str(": ");
    }
    line.push_str(message);
    one_line(&line)
}

/// Error messages must stay on one line whatever a parser put in them.
fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}
