//! The one error type of bad input, from the scene loader up to the CLI and Python: a single line
//! `<file>: <key path>: <what was expected>, got <what was found>`.

use std::path::{Path, PathBuf};

/// Bad input: which file, which key (TOML path with array indices as numbers, e.g.
/// `objects.0.stiffness`; empty for whole-file problems; for a command-line argument the flag
/// and its value, e.g. `--csv out/`) and what was expected and found.
///
/// `Display` is always one line: `<file>: <key>: <message>`, or `<key>: <message>` when there is
/// no file (a command-line argument, or an error from [`crate::reference::from_config`] before
/// [`SceneError::in_file`] names it), after `<context>: ` when there is a context.
///
/// Messages follow one wording, `expected <what>, got <what was found>`; where a message does,
/// [`SceneError::expected`] and [`SceneError::got`] hold its two parts, so that a caller (Python's
/// `InputError.expected` and `.got`) need not parse the line.
///
/// ```
/// use armlab::scene::SceneError;
///
/// let e = SceneError::new("scenes/x.toml", "plant.dt", "expected a positive number, got -1");
/// assert_eq!(e.to_string(), "scenes/x.toml: plant.dt: expected a positive number, got -1");
/// assert_eq!(e.expected.as_deref(), Some("a positive number"));
/// assert_eq!(e.got.as_deref(), Some("-1"));
/// ```
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", render(.context, .file, .key, .message))]
pub struct SceneError {
    /// Where the input was met, when that is more than the file (`sweep combination 2 of 4
    /// (controller.kp=3)`), empty otherwise; the line starts with it.
    pub context: Box<str>,
    /// The scene file as it was given (not canonicalised), empty if unknown.
    pub file: PathBuf,
    /// Key path, e.g. `controller.kp` or `objects.0.size.2`; empty for whole-file errors.
    pub key: String,
    /// What was expected (and what was found): the line after the key.
    pub message: String,
    /// What was expected, when the message says (`expected <this>, got ...`).
    pub expected: Option<Box<str>>,
    /// What was found instead, when the message says (`..., got <this>`).
    pub got: Option<Box<str>>,
}

impl SceneError {
    /// An error about `key` of `file`; `message` is folded onto one line.
    pub fn new(
        file: impl Into<PathBuf>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        let message = one_line(&message.into());
        let (expected, got) = match expected_and_got(&message) {
            Some((e, g)) => (Some(e.into()), g.map(Box::from)),
            None => (None, None),
        };
        SceneError {
            context: Box::default(),
            file: file.into(),
            key: key.into(),
            message,
            expected,
            got,
        }
    }

    /// An error about `key` whose file is filled in later (see [`SceneError::in_file`]).
    pub fn at(key: impl Into<String>, message: impl Into<String>) -> Self {
        SceneError::new(PathBuf::new(), key, message)
    }

    /// The same error met within `context` (a sweep's combination, a report's run), which the
    /// line then starts with.
    pub fn within(mut self, context: impl Into<String>) -> Self {
        self.context = context.into().into_boxed_str();
        self
    }

    /// Adds a remark in brackets at the end of the line (which `--set` wrote the value); the
    /// expected and got parts stay as they were.
    pub fn noting(mut self, remark: &str) -> Self {
        self.message = one_line(&format!("{} ({remark})", self.message));
        self
    }

    /// Names the file if the error does not name one yet.
    pub fn in_file(mut self, file: &Path) -> Self {
        if self.file.as_os_str().is_empty() {
            self.file = file.to_path_buf();
        }
        self
    }
}

/// The parts of a message worded `expected <what>[, got <found>]`.
fn expected_and_got(message: &str) -> Option<(&str, Option<&str>)> {
    let rest = message.strip_prefix("expected ")?;
    Some(match rest.split_once(", got ") {
        Some((expected, got)) => (expected, Some(got)),
        None => (rest, None),
    })
}

fn render(context: &str, file: &Path, key: &str, message: &str) -> String {
    let mut line = String::new();
    if !context.is_empty() {
        line.push_str(context);
        line.push_str(": ");
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expected_and_got_are_the_parts_of_the_message() {
        let e = SceneError::at("robot.q0", "expected 3 values (as many as robot.q0), got 2");
        assert_eq!(
            e.expected.as_deref(),
            Some("3 values (as many as robot.q0)")
        );
        assert_eq!(e.got.as_deref(), Some("2"));
        let e = SceneError::at("controller.kind", "expected one of: pd, pid");
        assert_eq!(e.expected.as_deref(), Some("one of: pd, pid"));
        assert_eq!(e.got, None);
        let e = SceneError::at("plant.dt", "expected a number > 0, got -1")
            .noting("from --set plant.dt=-1");
        assert_eq!(
            e.message,
            "expected a number > 0, got -1 (from --set plant.dt=-1)"
        );
        assert_eq!(e.got.as_deref(), Some("-1"));
        let e = SceneError::at("controller.md", "not a key of `pd`");
        assert_eq!((e.expected, e.got), (None, None));
    }

    #[test]
    fn the_line_names_file_key_and_message() {
        let e = SceneError::at("k", "expected\n1").in_file(Path::new("a.toml"));
        assert_eq!(e.to_string(), "a.toml: k: expected 1");
        assert_eq!(
            SceneError::at("--jobs 0", "expected 1 or more").to_string(),
            "--jobs 0: expected 1 or more"
        );
        let e =
            SceneError::new("a.toml", "k", "expected 1, got 2").within("sweep combination 1 of 2");
        assert_eq!(
            e.to_string(),
            "sweep combination 1 of 2: a.toml: k: expected 1, got 2"
        );
        assert_eq!(e.got.as_deref(), Some("2"));
    }
}
