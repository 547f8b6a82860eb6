//! `--set path=value`: edits of the parsed scene before it is checked against the schema, so an
//! override is validated exactly like the file itself.
//!
//! The path is the TOML path with array indices as numbers (`objects.0.stiffness`). The value is
//! parsed as a TOML value (`[50, 50]`, `1e4`, `true`, `"text"`); if that fails it is taken as a
//! string, so `plant.kind=analytic` needs no quotes.

use toml::Value;

use super::de::{describe, join};
use crate::config::{issue, Issue};

/// Applies one `path=value` assignment to `root` (a TOML document, i.e. a table).
///
/// Missing intermediate tables are created; an index past the end of an array, a path through a
/// value that is neither a table nor an array, or an empty path segment is an error. The error
/// text is `<key path>: <what is wrong>`, ready to be prefixed with the file name. Unknown final
/// keys are not detected here: the schema reports them when the scene is deserialised.
pub fn apply_override(root: &mut Value, assignment: &str) -> Result<(), String> {
    apply(root, assignment).map_err(|e| {
        if e.key.is_empty() {
            e.message
        } else {
            format!("{}: {}", e.key, e.message)
        }
    })
}

/// [`apply_override`] with the key path kept apart from the message.
pub(crate) fn apply(root: &mut Value, assignment: &str) -> Result<(), Issue> {
    let (path, text) = assignment.split_once('=').ok_or_else(|| {
        issue(
            assignment.trim(),
            format!("--set expects path=value, got \"{assignment}\""),
        )
    })?;
    let path = path.trim();
    let segments = split_path(path)?;
    set_at(root, &segments, parse_value(text.trim()))
}

/// The key path of an assignment (`controller.kp` for `controller.kp=[1,2]`), if it has one.
pub fn override_path(assignment: &str) -> Option<&str> {
    assignment.split_once('=').map(|(path, _)| path.trim())
}

fn split_path(path: &str) -> Result<Vec<&str>, Issue> {
    if path.is_empty() {
        return Err(issue("", "--set: empty key path"));
    }
    let segments: Vec<&str> = path.split('.').map(str::trim).collect();
    if segments.iter().any(|s| s.is_empty()) {
        return Err(issue(path, "--set: empty segment in the key path"));
    }
    Ok(segments)
}

/// A TOML value if the text is one, else the text itself as a string.
fn parse_value(text: &str) -> Value {
    text.parse::<Value>()
        .unwrap_or_else(|_| Value::String(text.to_string()))
}

fn set_at(root: &mut Value, segments: &[&str], new_value: Value) -> Result<(), Issue> {
    let mut node = root;
    let mut walked = String::new();
    for (i, segment) in segments.iter().enumerate() {
        let here = join(&walked, segment);
        let last = i + 1 == segments.len();
        node = match node {
            Value::Table(table) => {
                if last {
                    table.insert(segment.to_string(), new_value);
                    return Ok(());
                }
                if !table.contains_key(*segment) {
                    if let Ok(index) = segments[i + 1].parse::<usize>() {
                        return Err(issue(
                            join(&here, segments[i + 1]),
                            format!("--set: index {index} is past the end: {here} does not exist"),
                        ));
                    }
                    table.insert(segment.to_string(), Value::Table(toml::Table::new()));
                }
                table
                    .get_mut(*segment)
                    .ok_or_else(|| issue(&here, "--set: could not create the table"))?
            }
            Value::Array(items) => {
                let index: usize = segment.parse().map_err(|_| {
                    issue(
                        &here,
                        format!(
                            "--set: {walked} is an array, expected an index, got \"{segment}\""
                        ),
                    )
                })?;
                let len = items.len();
                let slot = items.get_mut(index).ok_or_else(|| {
                    issue(
                        &here,
                        format!(
                            "--set: index {index} is past the end of {walked} ({len} {})",
                            if len == 1 { "entry" } else { "entries" }
                        ),
                    )
                })?;
                if last {
                    *slot = new_value;
                    return Ok(());
                }
                slot
            }
            other => {
                return Err(issue(
                    &here,
                    format!(
                        "--set: {walked} is {}, not a table or an array",
                        describe(other)
                    ),
                ))
            }
        };
        walked = here;
    }
    Ok(())
}
