//! Recording a run: the samples ([`Trace`]), the CSV of docs/design.md, the JSON summary with metrics,
//! and rerun `.rrd` recordings.
//!
//! Files are written whole or not at all (temporary sibling + rename), so a failed run never
//! leaves a half-written file at the path the user gave.

mod atomic;
pub mod blueprint;
pub mod csv;
pub mod interrupt;
pub mod mesh_visuals;
pub mod metrics;
pub mod rerun;
pub mod sample;
pub mod series;
pub mod sinks;
pub mod summary;

pub use self::atomic::{check_writable, write_bytes, writes_in_place};
pub use self::csv::{
    csv_header, format_number, reserved_column, write_csv, write_csv_to, Columns, CsvStream,
};
pub use self::metrics::{ChannelMetrics, Metrics, OnlineMetrics};
pub use self::rerun::{ForceArrows, Ghost, RrdRecorder, ViewerObject, TIMELINE};
pub use self::sample::{BodyPose, RunStatus, Sample, Trace};
pub use self::series::EE_REF_NAMES;
pub use self::sinks::Sinks;
pub use self::summary::{summary_json, write_summary, FinalState, RunFacts, Summary};

use std::path::Path;

/// Why a recording could not be written. Every message names the file and what went wrong.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// A file could not be created or written.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// What was being done and the OS error.
        reason: String,
    },
    /// A sample does not match the record's layout (fixed by its first sample).
    #[error("sample at t = {t}: {field}: expected {expected}, got {got}")]
    Inconsistent {
        /// Time of the sample, s.
        t: f64,
        /// The field that differs (`q`, `tau`, an extra, ...).
        field: String,
        /// What the layout expects.
        expected: String,
        /// What the sample has.
        got: String,
    },
    /// The rerun SDK failed to write the recording.
    #[error("{path}: rerun recording: {reason}")]
    Rerun {
        /// The recording file.
        path: String,
        /// The SDK's message.
        reason: String,
    },
}

impl RecordError {
    pub(crate) fn io(path: &Path, what: &str, e: &std::io::Error) -> Self {
        Self::Io {
            path: path.display().to_string(),
            reason: format!("{what}: {e}"),
        }
    }
}
