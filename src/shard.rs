//! Sweeps split across machines: `armlab sweep --shard K/N` runs the combinations whose index i
//! has i mod N = K (the sweep's stable order, [`crate::sweep::combinations`]), and
//! `armlab sweep --merge` joins the parts into the CSV the unsharded sweep writes, byte for byte.
//!
//! Each part is its CSV plus a JSON sidecar beside it (`part-K.csv.json`) that records K, N, the
//! number of combinations, the varied keys, a fingerprint of everything that decides the rows
//! (scene text, `--vary`, `--set`, `--plant`), and for every row the joints and signals it
//! brings. The merge needs the last item because the sweep's metric columns are the union over
//! the rows in order of first appearance, which a part's header alone cannot rebuild.

use crate::scene::SceneError;
use crate::sweep::{
    csv_document, run_sweep_where, write_whole, SweepError, SweepOptions, SweepResult, Vary,
};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One shard of a sweep: the combinations i with i mod `count` = `index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K of `--shard K/N` (0 ≤ K < N).
    pub index: usize,
    /// N of `--shard K/N`, the number of shards (≥ 1).
    pub count: usize,
}

impl Shard {
    /// Parses `K/N` with 0 ≤ K < N.
    pub fn parse(text: &str) -> Result<Self, SweepError> {
        let bad = |why: &str| SweepError::bad_input(format!("--shard {text}"), why);
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| bad("expected K/N, for example 0/4"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number"))?;
        if n == 0 {
            return Err(bad("N must be at least 1"));
        }
        if k >= n {
            return Err(bad(&format!("K must be between 0 and N - 1 = {}", n - 1)));
        }
        Ok(Shard { index: k, count: n })
    }

    /// Whether combination `i` belongs to this shard.
    pub fn contains(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

/// What a row contributes to the merged header: its joints and its final signals, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RowColumns {
    /// The row's combination index in the whole sweep.
    pub index: usize,
    /// The run's movable joint names, in coordinate order (empty for a failed run).
    pub joints: Vec<String>,
    /// Names of the controller signals recorded at the run's last sample (empty for a failed
    /// run).
    pub extras: Vec<String>,
}

/// The sidecar of one part (`PART.csv.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartInfo {
    /// K of `--shard K/N`.
    pub shard: usize,
    /// N of `--shard K/N`.
    pub of: usize,
    /// How many combinations the whole sweep has.
    pub combinations: usize,
    /// The varied keys, in `--vary` order.
    pub keys: Vec<String>,
    /// [`fingerprint`] of the sweep's inputs, hex.
    pub fingerprint: String,
    /// One entry per row of the part's CSV, in its order.
    pub rows: Vec<RowColumns>,
    /// The part's CSV: its data rows, its length in bytes and the [`checksum`] of its bytes,
    /// checked by the merge (None in sidecars written before they were recorded: such a part
    /// merges with a warning).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub csv: Option<CsvCheck>,
}

/// What the merge checks a part's CSV against (a part cut short or edited by hand).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CsvCheck {
    /// Data rows (header excluded).
    pub rows: usize,
    /// Length of the CSV in bytes.
    pub bytes: usize,
    /// [`checksum`] of the CSV's bytes.
    pub checksum: String,
}

/// A 64-bit FNV-1a hash of `bytes`, as hex (it finds accidents: truncation, an edited value; it
/// is not a security hash).
pub fn checksum(bytes: &[u8]) -> String {
    let h = bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    });
    format!("{h:016x}")
}

impl CsvCheck {
    /// The check of a part's CSV document with `rows` data rows.
    pub fn of(bytes: &[u8], rows: usize) -> Self {
        CsvCheck {
            rows,
            bytes: bytes.len(),
            checksum: checksum(bytes),
        }
    }
}

/// A 64-bit FNV-1a hash of the scene text, the `--vary` specification, the `--set` overrides
/// and the plant, as hex. It tells parts of different sweeps apart; it is not a security hash.
pub fn fingerprint(scene_text: &str, varies: &[Vary], options: &SweepOptions) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        // A separator after every field, so that ("ab","c") and ("a","bc") differ.
        for b in bytes.iter().chain(&[0xff]) {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(scene_text.as_bytes());
    for v in varies {
        eat(v.key.as_bytes());
        for value in &v.values {
            eat(value.as_bytes());
        }
    }
    for s in &options.overrides {
        eat(s.as_bytes());
    }
    let plant = match options.plant {
        None => "",
        Some(crate::scene::PlantKind::Rapier) => "rapier",
        Some(crate::scene::PlantKind::Analytic) => "analytic",
    };
    eat(plant.as_bytes());
    format!("{h:016x}")
}

/// The sidecar's path for a part's CSV: the same path with `.json` appended.
pub fn sidecar_path(csv: &Path) -> PathBuf {
    let mut s = csv.as_os_str().to_os_string();
    s.push(".json");
    PathBuf::from(s)
}

/// A finished shard: its rows and its sidecar.
#[derive(Debug, Clone)]
pub struct ShardResult {
    /// The shard's rows (its combinations only), as a sweep's result.
    pub result: SweepResult,
    /// The sidecar written beside the part's CSV.
    pub info: PartInfo,
}

/// Runs one shard of the sweep.
pub fn run_shard(
    scene_path: &Path,
    varies: &[Vary],
    options: &SweepOptions,
    shard: Shard,
) -> Result<ShardResult, SweepError> {
    let result = run_sweep_where(scene_path, varies, options, |i| shard.contains(i))?;
    // run_sweep_where has read the scene already; a failure here means it changed under us.
    let text = crate::files::read_input(scene_path)
        .map_err(|e| SweepError::bad_input("", format!("cannot read the scene file: {e}")))?;
    let csv = result
        .csv_bytes()
        .map_err(|e| SweepError::Io(format!("{}: cannot format: {e}", scene_path.display())))?;
    let info = PartInfo {
        shard: shard.index,
        of: shard.count,
        combinations: varies.iter().map(|v| v.values.len()).product(),
        keys: result.keys.clone(),
        fingerprint: fingerprint(&text, varies, options),
        rows: result
            .rows
            .iter()
            .map(|row| {
                let (joints, extras) = match &row.outcome {
                    Ok(f) => (
                        f.joints.clone(),
                        f.final_extras.iter().map(|(n, _)| n.clone()).collect(),
                    ),
                    Err(_) => (Vec::new(), Vec::new()),
                };
                RowColumns {
                    index: row.index,
                    joints,
                    extras,
                }
            })
            .collect(),
        csv: Some(CsvCheck::of(&csv, result.rows.len())),
    };
    Ok(ShardResult { result, info })
}

impl ShardResult {
    /// The part's CSV document (the sweep's columns for this part's rows).
    pub fn csv_bytes(&self) -> Result<Vec<u8>, String> {
        self.result.csv_bytes()
    }

    /// The sidecar as pretty JSON.
    pub fn sidecar_json(&self) -> String {
        // Plain strings and numbers: serializing cannot fail; the fallback keeps this total.
        serde_json::to_string_pretty(&self.info).unwrap_or_default()
    }

    /// Writes the CSV to `csv` and the sidecar beside it (each whole or not at all).
    pub fn write(&self, csv: &Path) -> Result<(), SweepError> {
        let bytes = self
            .csv_bytes()
            .map_err(|e| SweepError::Io(format!("{}: cannot format: {e}", csv.display())))?;
        write_whole(&sidecar_path(csv), self.sidecar_json().as_bytes())?;
        write_whole(csv, &bytes)
    }
}

/// One part as read back: where it came from (for messages), its CSV text and its sidecar.
#[derive(Debug, Clone)]
pub struct Part {
    /// The CSV's path as given, for messages.
    pub name: String,
    /// The CSV's bytes.
    pub csv: Vec<u8>,
    /// The sidecar, parsed.
    pub info: PartInfo,
}

impl Part {
    /// Reads `csv` and its sidecar.
    pub fn read(csv: &Path) -> Result<Self, SweepError> {
        let name = csv.display().to_string();
        let bytes = crate::files::read_input_bytes(csv, crate::files::MAX_INPUT_BYTES)
            .map_err(|e| SweepError::bad_input("", format!("cannot read the part: {e}")))?;
        let side = sidecar_path(csv);
        let text = crate::files::read_input(&side).map_err(|e| {
            SweepError::bad_input(
                "",
                format!("cannot read the part's sidecar (written by --shard beside the CSV): {e}"),
            )
        })?;
        let info: PartInfo = serde_json::from_str(&text).map_err(|e| {
            SweepError::BadInput(SceneError::new(
                &side,
                "",
                format!("not a shard sidecar: {e}"),
            ))
        })?;
        Ok(Part {
            name,
            csv: bytes,
            info,
        })
    }
}

/// A row's cells by column name.
type Cells = Vec<(String, String)>;

/// Joins parts into the unsharded sweep's CSV document. Refuses parts of different sweeps,
/// a shard given twice or missing, parts whose rows are not their shard's combinations, and a
/// CSV whose row count, length or checksum differ from its sidecar's.
pub fn merge_parts(parts: &[Part]) -> Result<Vec<u8>, SweepError> {
    merge_parts_noting(parts).map(|(bytes, _)| bytes)
}

/// What differs between two sidecars that must come from one sweep, in words (None: nothing).
fn sweep_difference(a: &PartInfo, b: &PartInfo) -> Option<String> {
    if a.of != b.of {
        return Some(format!("N: {} against {}", a.of, b.of));
    }
    if a.combinations != b.combinations {
        return Some(format!(
            "combinations: {} against {}",
            a.combinations, b.combinations
        ));
    }
    if a.keys != b.keys {
        return Some(format!(
            "varied keys: {} against {}",
            a.keys.join(", "),
            b.keys.join(", ")
        ));
    }
    if a.fingerprint != b.fingerprint {
        return Some(format!(
            "fingerprint of scene, --vary, --set, --plant: {} against {}",
            a.fingerprint, b.fingerprint
        ));
    }
    None
}

/// [`merge_parts`] with its warnings (one line each: a part whose sidecar predates the CSV
/// checksum).
pub fn merge_parts_noting(parts: &[Part]) -> Result<(Vec<u8>, Vec<String>), SweepError> {
    let bad = |m: String| SweepError::bad_input("--merge", m);
    let mut warnings = Vec::new();
    let first = parts
        .first()
        .ok_or_else(|| bad("give the CSV of every shard".into()))?;
    let n = first.info.of;
    let mut by_shard: BTreeMap<usize, &Part> = BTreeMap::new();
    for p in parts {
        let i = &p.info;
        if let Some(difference) = sweep_difference(i, &first.info) {
            return Err(bad(format!(
                "{} is from another sweep than {} ({difference})",
                p.name, first.name
            )));
        }
        if i.csv.is_none() {
            warnings.push(format!(
                "--merge: {}: its sidecar has no checksum (written by an older armlab): \
                 merged unchecked",
                p.name
            ));
        }
        if i.shard >= n {
            return Err(bad(format!(
                "{}: shard {} of {n} is out of range",
                p.name, i.shard
            )));
        }
        if let Some(other) = by_shard.insert(i.shard, p) {
            return Err(bad(format!(
                "shard {} of {n} is given twice ({} and {})",
                i.shard, other.name, p.name
            )));
        }
    }
    let missing: Vec<String> = (0..n)
        .filter(|k| !by_shard.contains_key(k))
        .map(|k| k.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(bad(format!(
            "missing shard(s) {} of {n}",
            missing.join(", ")
        )));
    }

    // Every row, by index, as (columns it brings, its cells by column name).
    let fixed = 4 + first.info.keys.len();
    let mut rows: BTreeMap<usize, (&RowColumns, Cells)> = BTreeMap::new();
    let mut fixed_header: Option<Vec<String>> = None;
    for (k, p) in &by_shard {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(p.csv.as_slice());
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| bad(format!("{}: cannot read the CSV header: {e}", p.name)))?
            .iter()
            .map(String::from)
            .collect();
        if header.len() < fixed {
            return Err(bad(format!("{}: the header has too few columns", p.name)));
        }
        match &fixed_header {
            None => fixed_header = Some(header[..fixed].to_vec()),
            Some(h) if h[..] != header[..fixed] => {
                return Err(bad(format!(
                    "{}: the leading columns differ from the other parts'",
                    p.name
                )))
            }
            Some(_) => {}
        }
        let records = reader
            .records()
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| bad(format!("{}: cannot read the CSV: {e}", p.name)))?;
        if records.len() != p.info.rows.len() {
            return Err(bad(format!(
                "{}: {} rows, but its sidecar lists {}",
                p.name,
                records.len(),
                p.info.rows.len()
            )));
        }
        if let Some(check) = &p.info.csv {
            let got = CsvCheck::of(&p.csv, check.rows);
            if got.bytes != check.bytes || got.checksum != check.checksum {
                return Err(bad(format!(
                    "{}: the CSV is not the one its sidecar describes ({} bytes with checksum {}, \
                     the sidecar says {} bytes with checksum {}): cut short or edited",
                    p.name, got.bytes, got.checksum, check.bytes, check.checksum
                )));
            }
            if check.rows != p.info.rows.len() {
                return Err(bad(format!(
                    "{}: its sidecar counts {} rows but lists {}",
                    p.name,
                    check.rows,
                    p.info.rows.len()
                )));
            }
        }
        let expected: Vec<usize> = (0..p.info.combinations).filter(|i| i % n == *k).collect();
        let got: Vec<usize> = p.info.rows.iter().map(|r| r.index).collect();
        if got != expected {
            return Err(bad(format!(
                "{}: its rows are not the combinations of shard {k} of {n}",
                p.name
            )));
        }
        for (record, columns) in records.iter().zip(&p.info.rows) {
            if record.get(0) != Some(columns.index.to_string().as_str()) {
                return Err(bad(format!(
                    "{}: row {} does not match its sidecar",
                    p.name, columns.index
                )));
            }
            let cells = header
                .iter()
                .cloned()
                .zip(record.iter().map(String::from))
                .collect();
            rows.insert(columns.index, (columns, cells));
        }
    }

    // The header the unsharded sweep builds: joints and signals in order of first appearance.
    let mut joints: Vec<&String> = Vec::new();
    let mut extras: Vec<&String> = Vec::new();
    for (columns, _) in rows.values() {
        for j in &columns.joints {
            if !joints.contains(&j) {
                joints.push(j);
            }
        }
        for e in &columns.extras {
            if !extras.contains(&e) {
                extras.push(e);
            }
        }
    }
    let mut header = fixed_header.unwrap_or_default();
    for stem in crate::sweep::METRIC_STEMS {
        header.extend(joints.iter().map(|j| format!("{stem}.{j}")));
    }
    header.extend(extras.iter().map(|e| e.to_string()));
    let records: Vec<Vec<String>> = rows
        .values()
        .map(|(_, cells)| {
            header
                .iter()
                .map(|h| {
                    cells
                        .iter()
                        .find(|(name, _)| name == h)
                        .map(|(_, v)| v.clone())
                        .unwrap_or_default()
                })
                .collect()
        })
        .collect();
    let bytes =
        csv_document(&header, &records).map_err(|e| SweepError::Io(format!("--merge: {e}")))?;
    Ok((bytes, warnings))
}

/// True when `a` and `b` name one file (the same device and inode; or the same path).
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    a == b
        || matches!((std::fs::metadata(a), std::fs::metadata(b)),
            (Ok(x), Ok(y)) if x.dev() == y.dev() && x.ino() == y.ino())
}

/// Reads the parts at `paths` and writes their merge to `out`; returns the rows merged and the
/// warnings (see [`merge_parts_noting`]). An `out` that is one of the parts or their sidecars
/// is refused before anything is read.
pub fn merge_files(paths: &[PathBuf], out: &Path) -> Result<(usize, Vec<String>), SweepError> {
    for p in paths {
        for input in [p.clone(), sidecar_path(p)] {
            if same_file(out, &input) {
                return Err(SweepError::bad_input(
                    format!("--csv {}", out.display()),
                    format!(
                        "expected a new file, not an input of the merge ({})",
                        input.display()
                    ),
                ));
            }
        }
    }
    let parts = paths
        .iter()
        .map(|p| Part::read(p))
        .collect::<Result<Vec<_>, _>>()?;
    let (bytes, warnings) = merge_parts_noting(&parts)?;
    write_whole(out, &bytes)?;
    Ok((parts.iter().map(|p| p.info.rows.len()).sum(), warnings))
}
