//! The run as CSV (docs/design.md, "Command line"): one row per sample, columns
//! `t, q0.., qd0.., qref0.., tau0.., ee_x, ee_y, ee_z, f_x, f_y, f_z`, then `ff_x, ff_y, ff_z` if
//! the trace has a filtered force, then one column per named extra, then the pose of every free
//! body (a cube) of the world: `obj<k>_x, obj<k>_y, obj<k>_z, obj<k>_qw, obj<k>_qx, obj<k>_qy,
//! obj<k>_qz`, k the object's index in the scene's `[[objects]]` (last, so that a world without
//! free bodies has exactly the columns it had before they were recorded).
//!
//! Numbers are written in the shortest form that parses back to the same f64 (Rust's `{}`, or
//! `{:e}` for magnitudes below 1e-6 or from 1e15 on, where `{}` would spell out hundreds of
//! zeros), so identical runs give byte-identical files and nothing is lost on reading back.
//! Non-finite values appear as `NaN`, `inf`, `-inf` (a run that blew up keeps its last rows).

use super::atomic::{open_output, write_atomically, OutputFile};
use super::sample::{check_shape, BodyPose};
use super::{RecordError, Sample, Trace};
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The columns of a record beyond the fixed ones, fixed by its first sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    /// Number of joints (one `q`, `qd`, `tau`, ... column each).
    pub dof: usize,
    /// Whether the `ff_*` columns (the controller's filtered force) are present.
    pub filtered_force: bool,
    /// One column per named extra, in order.
    pub extra_names: Vec<String>,
    /// The objects whose poses follow the extras (seven columns each), in order.
    pub bodies: Vec<usize>,
}

impl Columns {
    /// The columns of a record whose samples have `sample`'s shape.
    pub fn of_sample(dof: usize, sample: &Sample) -> Self {
        Self {
            dof,
            filtered_force: sample.force_filtered.is_some(),
            extra_names: sample.extras.iter().map(|(n, _)| n.clone()).collect(),
            bodies: sample.bodies.iter().map(|b| b.object).collect(),
        }
    }

    /// The columns of `trace` (from its first sample).
    pub fn of_trace(trace: &Trace) -> Self {
        Self {
            dof: trace.dof(),
            filtered_force: trace.has_filtered_force(),
            extra_names: trace.extra_names().into_iter().map(String::from).collect(),
            bodies: trace.body_objects(),
        }
    }

    /// The header row.
    pub fn header(&self) -> Vec<String> {
        let n = self.dof;
        let mut h = vec!["t".to_string()];
        for prefix in ["q", "qd", "qref", "tau"] {
            h.extend((0..n).map(|i| format!("{prefix}{i}")));
        }
        h.extend(["ee_x", "ee_y", "ee_z", "f_x", "f_y", "f_z"].map(String::from));
        if self.filtered_force {
            h.extend(["ff_x", "ff_y", "ff_z"].map(String::from));
        }
        h.extend(self.extra_names.iter().cloned());
        h.extend(self.bodies.iter().flat_map(|&k| BodyPose::column_names(k)));
        h
    }

    /// Checks that `sample` fits these columns (the errors of [`Trace::check_sample`]).
    pub fn check(&self, sample: &Sample) -> Result<(), RecordError> {
        let names = self.extra_names.iter().map(String::as_str);
        let bodies = self.bodies.iter().copied();
        check_shape(self.dof, Some((self.filtered_force, names, bodies)), sample)
    }
}

/// True for a column name the run writes itself, or will as the plant and sensor models grow:
/// `t`, the per-joint `q*`, `qd*`, `qref*`, `tau*`, `tau_cmd*`, `tau_ext_hat*` (a prefix and a
/// joint index), and anything under `ee_`, `f_`, `ff_`, `ft_`, `energy_`, `obj<k>_`, or with
/// `_sensed`, and `control`. A law's signal of such a name would make the CSV ambiguous.
pub fn reserved_column(name: &str) -> bool {
    let indexed = |prefix: &str| {
        name.strip_prefix(prefix)
            .is_some_and(|rest| !rest.is_empty() && rest.bytes().all(|b| b.is_ascii_digit()))
    };
    let object = name.strip_prefix("obj").is_some_and(|rest| {
        let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
        digits > 0 && rest[digits..].starts_with('_')
    });
    name == "t"
        || name == "control"
        || ["q", "qd", "qref", "tau", "tau_cmd", "tau_ext_hat"]
            .iter()
            .any(|p| indexed(p))
        || ["ee_", "f_", "ff_", "ft_", "energy_", "passivity_"]
            .iter()
            .any(|p| name.starts_with(p))
        || name.contains("_sensed")
        || object
}

/// The header row for `trace`.
pub fn csv_header(trace: &Trace) -> Vec<String> {
    Columns::of_trace(trace).header()
}

/// Writes `trace` to `path` as CSV. The file appears only once it is complete: on any error
/// (I/O, or a sample whose shape differs from the header's) `path` is left untouched.
pub fn write_csv(trace: &Trace, path: &Path) -> Result<(), RecordError> {
    write_atomically(path, |out| write_csv_to(trace, out, path))
}

/// Writes `trace` as CSV into `out`; `path` only names the destination in errors.
pub fn write_csv_to(trace: &Trace, out: &mut dyn Write, path: &Path) -> Result<(), RecordError> {
    let mut rows = Rows::new(out, &Columns::of_trace(trace), path)?;
    for sample in &trace.samples {
        // Rows are checked as they are written; a bad one aborts the whole file.
        trace.check_sample(sample)?;
        rows.write(sample)?;
    }
    rows.finish().map(|_| ())
}

/// The CSV writer shared by [`write_csv_to`] and [`CsvStream`]: header, then one row per sample.
struct Rows<W: Write> {
    w: csv::Writer<W>,
    field: String,
    path: PathBuf,
}

impl<W: Write> Rows<W> {
    fn new(out: W, columns: &Columns, path: &Path) -> Result<Self, RecordError> {
        let mut rows = Self {
            w: csv::WriterBuilder::new().from_writer(out),
            field: String::new(),
            path: path.to_path_buf(),
        };
        let header = columns.header();
        rows.w.write_record(&header).map_err(|e| rows.csv_err(e))?;
        Ok(rows)
    }

    fn csv_err(&self, e: csv::Error) -> RecordError {
        RecordError::Io {
            path: self.path.display().to_string(),
            reason: format!("cannot write CSV: {e}"),
        }
    }

    /// One row; allocates nothing once the field buffer has grown to its longest number.
    fn write(&mut self, sample: &Sample) -> Result<(), RecordError> {
        for value in row_values(sample) {
            self.field.clear();
            push_number(&mut self.field, value);
            if let Err(e) = self.w.write_field(self.field.as_bytes()) {
                return Err(self.csv_err(e));
            }
        }
        if let Err(e) = self.w.write_record(None::<&[u8]>) {
            return Err(self.csv_err(e));
        }
        Ok(())
    }

    /// Flushes and hands back the underlying writer.
    fn finish(self) -> Result<W, RecordError> {
        let path = self.path;
        self.w
            .into_inner()
            .map_err(|e| RecordError::io(&path, "cannot write", e.error()))
    }
}

/// A CSV written row by row while the run goes, into a temporary sibling of its path that
/// [`CsvStream::finish`] renames onto it: the file appears whole or not at all, and memory stays
/// flat however long the run (a device or FIFO is written in place, see `record::atomic`).
/// Dropped unfinished, it removes the temporary file.
pub struct CsvStream {
    rows: Option<Rows<BufWriter<File>>>,
    columns: Columns,
    path: PathBuf,
    /// The temporary and the file it becomes (None: written in place, or already finished).
    replace: Option<(PathBuf, PathBuf)>,
}

impl CsvStream {
    /// Creates the temporary file and writes the header.
    pub fn create(path: &Path, columns: Columns) -> Result<Self, RecordError> {
        let output = open_output(path)?;
        let mut stream = Self {
            rows: None,
            columns,
            path: path.to_path_buf(),
            replace: output.replace,
        };
        // From here on, dropping `stream` removes the temporary file.
        stream.rows = Some(Rows::new(output.out, &stream.columns, path)?);
        Ok(stream)
    }

    /// Appends one row after checking that `sample` fits the header.
    pub fn write(&mut self, sample: &Sample) -> Result<(), RecordError> {
        self.columns.check(sample)?;
        match &mut self.rows {
            Some(rows) => rows.write(sample),
            None => Err(RecordError::io(
                &self.path,
                "cannot write",
                &std::io::Error::other("the CSV is already finished"),
            )),
        }
    }

    /// Flushes, syncs and moves the file onto its path.
    pub fn finish(mut self) -> Result<(), RecordError> {
        let Some(rows) = self.rows.take() else {
            return Ok(());
        };
        let output = OutputFile {
            out: rows.finish()?,
            // Committed or removed by `finish`: nothing left for Drop to clean up.
            replace: self.replace.take(),
        };
        output.finish(&self.path)
    }
}

impl Drop for CsvStream {
    fn drop(&mut self) {
        if let Some((tmp, _)) = self.replace.take() {
            self.rows = None;
            let _ = std::fs::remove_file(tmp);
        }
    }
}

/// The numbers of one row, in header order.
fn row_values(s: &Sample) -> impl Iterator<Item = f64> + '_ {
    let filtered = s.force_filtered.iter().flat_map(|f| f.iter().copied());
    std::iter::once(s.t)
        .chain(s.q.iter().copied())
        .chain(s.qd.iter().copied())
        .chain(s.q_ref.iter().copied())
        .chain(s.tau.iter().copied())
        .chain(s.ee.iter().copied())
        .chain(s.force.iter().copied())
        .chain(filtered)
        .chain(s.extras.iter().map(|(_, v)| *v))
        .chain(s.bodies.iter().flat_map(BodyPose::values))
}

/// Appends `x` in its shortest round-trip form (see the module docs).
pub fn push_number(out: &mut String, x: f64) {
    let a = x.abs();
    // Writing into a String cannot fail.
    let _ = if x == 0.0 || !x.is_finite() || (1e-6..1e15).contains(&a) {
        write!(out, "{x}")
    } else {
        write!(out, "{x:e}")
    };
}

/// `x` in its shortest round-trip form.
pub fn format_number(x: f64) -> String {
    let mut s = String::new();
    push_number(&mut s, x);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_run_columns_are_reserved_and_a_law_signal_is_not() {
        for name in [
            "t",
            "q0",
            "qd12",
            "qref1",
            "tau3",
            "tau_cmd0",
            "tau_ext_hat2",
            "ee_x",
            "f_z",
            "ff_y",
            "ft_tx",
            "f_hat_x",
            "q_sensed0",
            "f_sensed_x",
            "obj0_fx",
            "energy_kinetic",
            "control",
        ] {
            assert!(reserved_column(name), "{name}");
        }
        for name in [
            "quality",
            "q",
            "tau_",
            "xc_x",
            "integral_e0",
            "theta_hat.m1",
            "object",
            "obj_x",
        ] {
            assert!(!reserved_column(name), "{name}");
        }
    }

    #[test]
    fn free_bodies_are_seven_columns_each_after_the_extras() {
        use super::super::sample::BodyPose;
        use nalgebra::{Isometry3, Translation3, UnitQuaternion};
        let mut trace = Trace::new("r", "rapier", vec!["j0".into()]);
        let mut s = super::super::Sample::zeros(0.0, 1);
        s.extras = vec![("law".into(), 2.0)];
        let rot = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5);
        s.bodies = vec![BodyPose {
            object: 3,
            pose: Isometry3::from_parts(Translation3::new(1.0, 2.0, 3.0), rot),
        }];
        trace.push(s.clone()).unwrap();
        let header = csv_header(&trace);
        let tail: Vec<&str> = header[header.len() - 8..]
            .iter()
            .map(String::as_str)
            .collect();
        assert_eq!(
            tail,
            ["law", "obj3_x", "obj3_y", "obj3_z", "obj3_qw", "obj3_qx", "obj3_qy", "obj3_qz"]
        );
        let mut out = Vec::new();
        write_csv_to(&trace, &mut out, Path::new("x.csv")).unwrap();
        let text = String::from_utf8(out).unwrap();
        let row: Vec<f64> = text
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        let q = rot.quaternion();
        assert_eq!(&row[row.len() - 7..], &[1.0, 2.0, 3.0, q.w, q.i, q.j, q.k]);
        // A sample whose bodies differ from the first's cannot join the trace.
        let mut other = s.clone();
        other.bodies[0].object = 4;
        let e = trace.push(other).unwrap_err().to_string();
        assert!(
            e.contains("bodies") && e.contains("obj3") && e.contains("obj4"),
            "{e}"
        );
        other = s;
        other.bodies.clear();
        assert!(trace.push(other).is_err());
    }

    #[test]
    fn numbers_round_trip_exactly() {
        let values = [
            0.0,
            -0.0,
            1.0,
            0.1,
            -2.5e-7,
            1e-6,
            123456.789,
            1e15,
            std::f64::consts::PI,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            -1.0 / 3.0,
        ];
        for x in values {
            let s = format_number(x);
            let back: f64 = s.parse().unwrap();
            // Exact equality of the bits: the format must lose nothing.
            assert_eq!(back.to_bits(), x.to_bits(), "{x} printed as {s}");
            assert!(s.len() <= 24, "{x} printed as {s} is too long");
        }
        assert_eq!(format_number(f64::NAN), "NaN");
        assert_eq!(format_number(f64::INFINITY), "inf");
        assert_eq!(format_number(2.0), "2");
        assert_eq!(format_number(1e-9), "1e-9");
    }
}
