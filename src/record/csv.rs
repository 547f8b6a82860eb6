//! The run as CSV (DESIGN.md "Command line"): one row per sample, columns
//! `t, q0.., qd0.., qref0.., tau0.., ee_x, ee_y, ee_z, f_x, f_y, f_z`, then `ff_x, ff_y, ff_z` if
//! the trace has a filtered force, then one column per named extra.
//!
//! Numbers are written in the shortest form that parses back to the same f64 (Rust's `{}`, or
//! `{:e}` for magnitudes below 1e-6 or from 1e15 on, where `{}` would spell out hundreds of
//! zeros), so identical runs give byte-identical files and nothing is lost on reading back.
//! Non-finite values appear as `NaN`, `inf`, `-inf` (a run that blew up keeps its last rows).

use super::atomic::write_atomically;
use super::{RecordError, Sample, Trace};
use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

/// The header row for `trace`.
pub fn csv_header(trace: &Trace) -> Vec<String> {
    let n = trace.dof();
    let mut h = vec!["t".to_string()];
    for prefix in ["q", "qd", "qref", "tau"] {
        h.extend((0..n).map(|i| format!("{prefix}{i}")));
    }
    h.extend(["ee_x", "ee_y", "ee_z", "f_x", "f_y", "f_z"].map(String::from));
    if trace.has_filtered_force() {
        h.extend(["ff_x", "ff_y", "ff_z"].map(String::from));
    }
    h.extend(trace.extra_names().into_iter().map(String::from));
    h
}

/// Writes `trace` to `path` as CSV. The file appears only once it is complete: on any error
/// (I/O, or a sample whose shape differs from the header's) `path` is left untouched.
pub fn write_csv(trace: &Trace, path: &Path) -> Result<(), RecordError> {
    write_atomically(path, |out| write_csv_to(trace, out, path))
}

/// Writes `trace` as CSV into `out`; `path` only names the destination in errors.
pub fn write_csv_to(trace: &Trace, out: &mut dyn Write, path: &Path) -> Result<(), RecordError> {
    let mut w = csv::WriterBuilder::new().from_writer(out);
    let csv_err = |e: csv::Error| RecordError::Io {
        path: path.display().to_string(),
        reason: format!("cannot write CSV: {e}"),
    };
    w.write_record(csv_header(trace)).map_err(csv_err)?;
    let mut field = String::new();
    for sample in &trace.samples {
        // Rows are checked as they are written; a bad one aborts the whole file.
        trace.check_sample(sample)?;
        for value in row_values(sample) {
            field.clear();
            push_number(&mut field, value);
            w.write_field(field.as_bytes()).map_err(csv_err)?;
        }
        w.write_record(None::<&[u8]>).map_err(csv_err)?;
    }
    w.flush()
        .map_err(|e| RecordError::io(path, "cannot write", &e))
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
