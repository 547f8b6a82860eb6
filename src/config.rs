//! Value types and checks shared by the configs of several layers (control laws, references,
//! scene): per-axis numbers, the key-path error they report, and the sign/length checks. It sits
//! below `control`, `reference` and `scene`, so that each defines its own parameter types and
//! `scene` only assembles them.

use std::fmt;

use serde::de::{self, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer};

/// What a law's config sub-table (`[controller.<name>]`) checks beyond its types: signs and
/// ranges at load time, per-joint lengths once the robot is known. `at` is the table's key path
/// (`controller.pid`), for messages. Registered with the law (`scene::Registry::register`).
pub trait LawConfig: de::DeserializeOwned + Send + Sync + 'static {
    /// Values and lengths knowable without the robot.
    fn check(&self, _at: &str) -> Check {
        Ok(())
    }
    /// Lengths that depend on the robot's `dof`.
    fn check_dof(&self, _at: &str, _dof: usize) -> Check {
        Ok(())
    }
}

/// The config of a law without a sub-table of its own.
#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoConfig {}

impl LawConfig for NoConfig {}

/// A failed check: key path (`controller.adaptive_mass.gamma.0`) and what was expected. The file
/// is added by the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Issue {
    /// Dotted key path of the offending value (`controller.pid.kp.1`), relative to the scene.
    pub key: String,
    /// What was expected and what was found (`expected a number > 0, got -1`).
    pub message: String,
}

impl fmt::Display for Issue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            f.write_str(&self.message)
        } else {
            write!(f, "{}: {}", self.key, self.message)
        }
    }
}

impl std::error::Error for Issue {}

/// The result of one check: `Ok(())` or the first [`Issue`] found.
pub type Check = Result<(), Issue>;

/// An [`Issue`] at `key` saying `message`.
pub fn issue(key: impl Into<String>, message: impl Into<String>) -> Issue {
    Issue {
        key: key.into(),
        message: message.into(),
    }
}

/// `parent.key`, or `key` at the top level.
pub fn join(parent: &str, key: &str) -> String {
    if parent.is_empty() {
        key.to_string()
    } else {
        format!("{parent}.{key}")
    }
}

/// Fails with an issue at `key` unless `x > 0` (NaN fails).
pub fn positive(key: &str, x: f64) -> Check {
    if x > 0.0 {
        Ok(())
    } else {
        Err(issue(key, format!("expected a number > 0, got {x}")))
    }
}

/// Fails with an issue at `key` unless `x >= 0` (NaN fails).
pub fn non_negative(key: &str, x: f64) -> Check {
    if x >= 0.0 {
        Ok(())
    } else {
        Err(issue(key, format!("expected a number >= 0, got {x}")))
    }
}

/// `each` on every entry, the entry's index appended to the key.
pub fn all(key: &str, values: &[f64], each: fn(&str, f64) -> Check) -> Check {
    values
        .iter()
        .enumerate()
        .try_for_each(|(i, x)| each(&join(key, &i.to_string()), *x))
}

/// Fails with an issue at `key` when the array is empty (`len == 0`).
pub fn non_empty(key: &str, len: usize) -> Check {
    if len == 0 {
        Err(issue(
            key,
            "expected at least one value, got an empty array",
        ))
    } else {
        Ok(())
    }
}

/// Times >= 0, each after the one before.
pub fn strictly_increasing(key: &str, times: impl Iterator<Item = f64>, what: &str) -> Check {
    let mut previous: Option<f64> = None;
    for (i, t) in times.enumerate() {
        let at = format!("{key}.{i}");
        non_negative(&at, t)?;
        if let Some(p) = previous {
            if t <= p {
                return Err(issue(
                    at,
                    format!("expected {what} strictly increasing, got {t} after {p}"),
                ));
            }
        }
        previous = Some(t);
    }
    Ok(())
}

/// A list that must have `n` entries.
pub fn length(key: &str, len: usize, n: usize, what: &str) -> Check {
    if len == n {
        Ok(())
    } else {
        Err(issue(
            key,
            format!("expected {n} values ({what}), got {len}"),
        ))
    }
}

/// Gains: non-empty, every entry >= 0.
pub fn gains(key: &str, values: &Option<PerAxis>) -> Check {
    if let Some(values) = values {
        non_empty(key, values.values().len())?;
        all(key, values.values(), non_negative)?;
    }
    Ok(())
}

/// A list's length when it is a list (a scalar fits any length).
pub fn per_axis_length(key: &str, values: &Option<PerAxis>, n: usize, what: &str) -> Check {
    match values.as_ref().and_then(PerAxis::list_len) {
        Some(len) => length(key, len, n, what),
        None => Ok(()),
    }
}

/// A number for every joint/axis, or one number for all of them (`kp = 50` means 50 on every
/// joint; `kp = [50, 80]` gives each its own). The length is checked once the robot is known.
#[derive(Debug, Clone, PartialEq)]
pub enum PerAxis {
    /// One value for every axis.
    Scalar(f64),
    /// One value per axis, in joint (or axis) order.
    List(Vec<f64>),
}

impl PerAxis {
    /// The values for `n` axes: a scalar repeated, or the list if it has exactly `n` entries.
    pub fn resolve(&self, n: usize) -> Option<Vec<f64>> {
        match self {
            PerAxis::Scalar(x) => Some(vec![*x; n]),
            PerAxis::List(v) if v.len() == n => Some(v.clone()),
            PerAxis::List(_) => None,
        }
    }

    /// The numbers as written (a scalar is one value).
    pub fn values(&self) -> &[f64] {
        match self {
            PerAxis::Scalar(x) => std::slice::from_ref(x),
            PerAxis::List(v) => v,
        }
    }

    /// The list length; `None` for a scalar (which fits any length).
    pub fn list_len(&self) -> Option<usize> {
        match self {
            PerAxis::Scalar(_) => None,
            PerAxis::List(v) => Some(v.len()),
        }
    }
}

impl<'de> Deserialize<'de> for PerAxis {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct PerAxisVisitor;

        impl<'de> Visitor<'de> for PerAxisVisitor {
            type Value = PerAxis;

            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of numbers")
            }

            fn visit_f64<E: de::Error>(self, x: f64) -> Result<PerAxis, E> {
                Ok(PerAxis::Scalar(x))
            }

            fn visit_i64<E: de::Error>(self, x: i64) -> Result<PerAxis, E> {
                Ok(PerAxis::Scalar(x as f64))
            }

            fn visit_u64<E: de::Error>(self, x: u64) -> Result<PerAxis, E> {
                Ok(PerAxis::Scalar(x as f64))
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<PerAxis, A::Error> {
                let mut values = Vec::with_capacity(seq.size_hint().unwrap_or(0));
                while let Some(x) = seq.next_element::<f64>()? {
                    values.push(x);
                }
                Ok(PerAxis::List(values))
            }
        }

        deserializer.deserialize_any(PerAxisVisitor)
    }
}

/// The keys of a `#[derive(Deserialize)]` struct, as serde names them: what a config table
/// accepts, for error messages that list the valid keys without a second hand-written list.
pub fn struct_keys<'de, T: Deserialize<'de>>() -> &'static [&'static str] {
    struct Probe;
    #[derive(Debug)]
    struct Found(&'static [&'static str]);
    impl fmt::Display for Found {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("struct keys probe")
        }
    }
    impl std::error::Error for Found {}
    impl de::Error for Found {
        fn custom<M: fmt::Display>(_msg: M) -> Self {
            Found(&[])
        }
    }
    impl<'de> Deserializer<'de> for Probe {
        type Error = Found;
        fn deserialize_any<V: Visitor<'de>>(self, _visitor: V) -> Result<V::Value, Found> {
            Err(Found(&[]))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _name: &'static str,
            fields: &'static [&'static str],
            _visitor: V,
        ) -> Result<V::Value, Found> {
            Err(Found(fields))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
            option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier
            ignored_any
        }
    }
    match T::deserialize(Probe) {
        Err(Found(fields)) => fields,
        Ok(_) => &[],
    }
}

/// The most memory one run may plan to hold (4 GiB): what grows with the step count (the
/// in-memory trace, the joint table of a Cartesian reference mapped to joints) is estimated from
/// the scene and checked against it before anything is allocated, so that a typo in `plant.dt`
/// is a clear error instead of an allocation failure that aborts the process (and a whole sweep
/// with it). A quarter of a small machine's memory; armlab's shipped runs need under 10 MB.
pub const MEMORY_BUDGET_BYTES: u64 = 4 << 30;

/// Heap bytes a `Vec<f64>` of `n` values holds, with the allocator's bookkeeping (about 16
/// bytes a block): used by the memory estimates, which need to be right within a factor, not
/// to the byte.
pub fn heap_f64s(n: usize) -> u64 {
    8 * n as u64 + 16
}

/// Bytes as a person reads them (`1.5 GiB`).
pub fn format_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    const UNITS: [(&str, f64); 3] = [
        ("GiB", (1u64 << 30) as f64),
        ("MiB", (1u64 << 20) as f64),
        ("KiB", 1024.0),
    ];
    UNITS.iter().find(|(_, size)| b >= *size).map_or_else(
        || format!("{bytes} B"),
        |(u, size)| format!("{:.1} {u}", b / size),
    )
}

/// `bytes` (what `what` would hold in memory) fit in [`MEMORY_BUDGET_BYTES`]; else an issue on
/// `key` (the scene key that sized it) saying how much and how to shrink it.
pub fn memory_within_budget(key: &str, what: &str, bytes: u64) -> Check {
    if bytes <= MEMORY_BUDGET_BYTES {
        return Ok(());
    }
    Err(issue(
        key,
        format!(
            "the run would hold about {} in memory ({what}), more than the {} a run may use: expected a larger plant.dt or a shorter plant.duration",
            format_bytes(bytes),
            format_bytes(MEMORY_BUDGET_BYTES)
        ),
    ))
}

/// The largest length or coordinate of a world object or collision shape, m: 10 km is more than
/// any lab, and far below where the collision queries lose all precision (a 1e300 m wall made
/// parry's EPA index out of bounds: a panic, found by tests/fuzz.rs).
pub const MAX_WORLD_EXTENT: f64 = 1e4;

/// Every value (a size or a coordinate) is within ±[`MAX_WORLD_EXTENT`].
pub fn within_world(key: &str, values: &[f64]) -> Check {
    match values.iter().position(|v| v.abs() > MAX_WORLD_EXTENT) {
        None => Ok(()),
        Some(i) => Err(issue(
            if values.len() > 1 {
                join(key, &i.to_string())
            } else {
                key.to_string()
            },
            format!(
                "expected a length or coordinate within ±{MAX_WORLD_EXTENT:e} m, got {}",
                values[i]
            ),
        )),
    }
}
