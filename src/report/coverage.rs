//! The coverage table at the top of report.md: every figure and table of the seeds, from the
//! inventory docs/seed_figures.md (read at compile time, so the table and the doc cannot drift),
//! with the armlab figure or section that reproduces it or the reason it is not reproduced. Once
//! the sections are written, [`check`] verifies that every result row points at figures and
//! sections the report really contains.

use super::document::{Basis, Cell, Document};

/// The inventory, as committed.
pub const INVENTORY: &str = include_str!("../../docs/seed_figures.md");

/// One row of the inventory.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// The row's id (`s000-…`, `s001-…`, `s002-…`).
    pub id: String,
    /// Seed number, "000", "001" or "002".
    pub seed: String,
    /// Figure number or section.
    pub place: String,
    /// "result", "result (equations)", "diagram" or "input".
    pub kind: String,
    /// What the seed's item shows.
    pub shows: String,
    /// Where the report shows it: figure files in backticks, headings in double quotes.
    pub counterpart: String,
    /// The report checks that compare this item's numbers with the seed's or with the corrected
    /// theory: each is the start of a check name, written in «…».
    pub checks: Vec<String>,
}

impl Entry {
    /// Result rows count toward the coverage target; diagrams and input tables do not.
    pub fn is_result(&self) -> bool {
        self.kind.starts_with("result")
    }

    /// The figure files (`name.png` in backticks) the counterpart names.
    pub fn figures(&self) -> Vec<String> {
        quoted(&self.counterpart, '`')
            .into_iter()
            .filter(|s| s.ends_with(".png"))
            .collect()
    }

    /// The report headings ("…" in double quotes) the counterpart names.
    pub fn sections(&self) -> Vec<String> {
        quoted(&self.counterpart, '"')
    }
}

/// The pieces of `text` between pairs of `mark`.
fn quoted(text: &str, mark: char) -> Vec<String> {
    text.split(mark)
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// Splits a Markdown table row into its cells (the inventory escapes no `|`).
fn cells(line: &str) -> Vec<String> {
    line.trim()
        .trim_start_matches('|')
        .trim_end_matches('|')
        .split('|')
        .map(|c| c.trim().to_string())
        .collect()
}

/// Every row of the inventory whose first cell is an id (`s000-…`, `s001-…`, `s002-…`).
pub fn entries(inventory: &str) -> Vec<Entry> {
    inventory
        .lines()
        .filter(|l| l.starts_with("| s00"))
        .filter_map(|l| {
            let c = cells(l);
            if c.len() != 6 {
                return None;
            }
            Some(Entry {
                seed: c[0].get(1..4)?.to_string(),
                id: c[0].clone(),
                place: c[1].clone(),
                kind: c[2].clone(),
                shows: c[3].clone(),
                counterpart: c[4].clone(),
                checks: c[5]
                    .split('«')
                    .skip(1)
                    .filter_map(|p| p.split_once('»').map(|(name, _)| name.to_string()))
                    .collect(),
            })
        })
        .collect()
}

/// Writes the coverage table (before the sections).
pub fn write(doc: &mut Document) {
    let entries = entries(INVENTORY);
    doc.heading(2, "Coverage of the seeds");
    let results = entries.iter().filter(|e| e.is_result()).count();
    let reproduced = entries
        .iter()
        .filter(|e| e.is_result() && !is_missing(e))
        .count();
    doc.paragraph(&format!(
        "Every figure and table of the three seeds, from the inventory docs/seed_figures.md (ids are stable; seeds 000 and 002 number no figures, so their ids follow the text's order). Result figures and tables: {reproduced} of {results} reproduced below. Block diagrams, sketches, animation stills and input tables are listed with the reason they are not reproduced; docs/joint_control.md's law table stands for the block diagrams."
    ));
    let rows: Vec<Vec<Cell>> = entries
        .iter()
        .map(|e| {
            vec![
                Cell::text(&e.id),
                Cell::text(&e.place),
                Cell::text(&e.kind),
                Cell::text(&e.shows),
                Cell::text(&e.counterpart),
            ]
        })
        .collect();
    doc.table(
        &[
            "id",
            "figure or section",
            "kind",
            "what it shows",
            "armlab counterpart",
        ],
        &rows,
    );
}

fn is_missing(e: &Entry) -> bool {
    let c = e.counterpart.to_lowercase();
    c.starts_with("missing") || c.starts_with("partial") || c.contains("; missing")
}

/// After the sections: every result row must name at least one figure or section, and every
/// figure and section it names must be in the document. Each row is one check.
pub fn check(doc: &mut Document) {
    let figures: Vec<String> = doc.figures.iter().map(|(f, _)| f.file.clone()).collect();
    let headings: Vec<String> = doc
        .markdown()
        .lines()
        .filter(|l| l.starts_with('#'))
        .map(|l| l.trim_start_matches('#').trim().to_string())
        .collect();
    for e in entries(INVENTORY).iter().filter(|e| e.is_result()) {
        let mut absent: Vec<String> = e
            .figures()
            .into_iter()
            .filter(|f| !figures.contains(f))
            .collect();
        absent.extend(
            e.sections()
                .into_iter()
                .filter(|s| !headings.contains(s))
                .map(|s| format!("\"{s}\"")),
        );
        let named = e.figures().len() + e.sections().len();
        let ok = named > 0 && absent.is_empty() && !is_missing(e);
        doc.check(
            &format!(
                "coverage: {} points at figures and sections the report has{}",
                e.id,
                if absent.is_empty() {
                    String::new()
                } else {
                    format!(" (absent: {})", absent.join(", "))
                }
            ),
            Basis::Seed,
            absent.len() as f64,
            "absent",
            "0, at least one named, not missing",
            ok,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_inventory_parses_into_every_seed_figure() {
        let e = entries(INVENTORY);
        // 19 rows for seed 000, 37 for seed 001, 16 for seed 002 (docs/seed_figures.md).
        let count = |seed: &str| e.iter().filter(|x| x.seed == seed).count();
        assert_eq!((count("000"), count("001"), count("002")), (19, 37, 16));
        // The Count table of the doc: 9, 28 and 3 result entries.
        let results = |seed: &str| e.iter().filter(|x| x.seed == seed && x.is_result()).count();
        assert_eq!((results("000"), results("001"), results("002")), (9, 28, 3));
        let f13 = e.iter().find(|x| x.id == "s000-f13").unwrap();
        assert_eq!(f13.figures(), vec!["joint_seed000_nominal.png".to_string()]);
        assert_eq!(
            f13.sections(),
            vec!["Seed 000: the nominal runs and the linearisation".to_string()]
        );
        assert!(e.iter().filter(|x| x.is_result()).all(|x| !is_missing(x)));
    }
}
