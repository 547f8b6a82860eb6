//! The map's grid: `--vary KEY=LO:HI:N`, N values evenly spaced from LO to HI inclusive, for each
//! of the map's two keys, turned into the sweep's [`Vary`] so that the cells are the sweep's
//! combinations (first key slowest) and are checked and run as the sweep's are.

use crate::sweep::{SweepError, Vary, MAX_COMBINATIONS};

/// One axis of a map: the key varied and its evenly spaced values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The TOML key path, as for `--set` (`controller.kp.2`, `objects.0.stiffness`).
    pub key: String,
    /// The first value.
    pub lo: f64,
    /// The last value.
    pub hi: f64,
    /// The number of values (≥ 1; 1 gives LO alone).
    pub count: usize,
}

impl Axis {
    /// Parses `KEY=LO:HI:N`: LO and HI finite numbers, N a whole number ≥ 1 (at most
    /// [`MAX_COMBINATIONS`], so that a typo is an error before anything is listed).
    pub fn parse(arg: &str) -> Result<Self, SweepError> {
        let bad = |why: String| SweepError::bad_input(format!("--vary {arg}"), why);
        let (key, range) = arg
            .split_once('=')
            .ok_or_else(|| bad("expected KEY=LO:HI:N".into()))?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(|s| s.trim().is_empty()) {
            return Err(bad("the key path is empty or has an empty segment".into()));
        }
        let parts: Vec<&str> = range.split(':').map(str::trim).collect();
        let [lo, hi, n] = parts[..] else {
            return Err(bad(format!("expected LO:HI:N, got \"{range}\"")));
        };
        let number = |what: &str, text: &str| {
            text.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    bad(format!(
                        "expected {what} to be a finite number, got \"{text}\""
                    ))
                })
        };
        let (lo, hi) = (number("LO", lo)?, number("HI", hi)?);
        let count: usize = n
            .parse()
            .ok()
            .filter(|&c| c >= 1)
            .ok_or_else(|| bad(format!("expected N to be a whole number ≥ 1, got \"{n}\"")))?;
        if count > MAX_COMBINATIONS {
            return Err(bad(format!(
                "expected at most {MAX_COMBINATIONS} cells, got N = {count}"
            )));
        }
        Ok(Axis {
            key: key.to_string(),
            lo,
            hi,
            count,
        })
    }

    /// Value i of the axis: LO + i (HI − LO) / (N − 1), HI itself for the last.
    pub fn value(&self, i: usize) -> f64 {
        if self.count <= 1 {
            return self.lo;
        }
        if i + 1 == self.count {
            return self.hi;
        }
        self.lo + (self.hi - self.lo) * i as f64 / (self.count - 1) as f64
    }

    /// Every value, in order.
    pub fn values(&self) -> Vec<f64> {
        (0..self.count).map(|i| self.value(i)).collect()
    }

    /// The axis as the sweep's `--vary`: each value written as the shortest text that reads
    /// back to the same f64, so a cell's scene holds exactly [`Self::value`].
    pub fn vary(&self) -> Vary {
        Vary {
            key: self.key.clone(),
            values: self.values().iter().map(|v| format_value(*v)).collect(),
        }
    }
}

/// An f64 as a TOML float that parses back to it (Rust's shortest round-trip form, with a
/// decimal point so that an integer-valued gain stays a float).
fn format_value(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains(['.', 'e', 'E']) || !v.is_finite() {
        s
    } else {
        format!("{s}.0")
    }
}

/// The map's cell count, refused above [`MAX_COMBINATIONS`] (as the sweep refuses its product)
/// before any cell is listed.
pub fn cell_count(axes: &[Axis]) -> Result<usize, SweepError> {
    let count = axes
        .iter()
        .try_fold(1usize, |n, a| n.checked_mul(a.count))
        .filter(|&n| n <= MAX_COMBINATIONS);
    count.ok_or_else(|| {
        let sizes: Vec<String> = axes.iter().map(|a| a.count.to_string()).collect();
        let keys: Vec<&str> = axes.iter().map(|a| a.key.as_str()).collect();
        SweepError::bad_input(
            "--vary",
            format!(
                "expected at most {MAX_COMBINATIONS} cells, got {} ({})",
                sizes.join(" × "),
                keys.join(", ")
            ),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_axis_parses_and_spans_lo_to_hi() {
        let a = Axis::parse("controller.kp.2=1000:2000:3").unwrap();
        assert_eq!(a.key, "controller.kp.2");
        assert_eq!(a.values(), vec![1000.0, 1500.0, 2000.0]);
        assert_eq!(a.vary().values, vec!["1000.0", "1500.0", "2000.0"]);
        let one = Axis::parse("k=0.1:5:1").unwrap();
        assert_eq!(one.values(), vec![0.1]);
        let third = Axis::parse("k=0:1:4").unwrap().vary();
        assert_eq!(third.values[1].parse::<f64>().unwrap(), 1.0 / 3.0);
    }

    #[test]
    fn bad_axes_say_what_was_expected() {
        for (arg, expected) in [
            ("kp", "expected KEY=LO:HI:N"),
            ("=1:2:3", "empty"),
            ("kp=1:2", "expected LO:HI:N"),
            ("kp=a:2:3", "LO to be a finite number"),
            ("kp=1:inf:3", "HI to be a finite number"),
            ("kp=1:2:0", "N to be a whole number"),
            ("kp=1:2:1000001", "at most 100000 cells"),
        ] {
            let e = Axis::parse(arg).unwrap_err().to_string();
            assert!(e.contains(expected), "{arg}: {e}");
        }
    }

    #[test]
    fn too_many_cells_are_refused_before_listing() {
        let axes = [
            Axis::parse("a=0:1:1000").unwrap(),
            Axis::parse("b=0:1:101").unwrap(),
        ];
        let e = cell_count(&axes).unwrap_err().to_string();
        assert!(e.contains("at most 100000 cells, got 1000 × 101"), "{e}");
        assert_eq!(cell_count(&axes[..1]).unwrap(), 1000);
    }
}
