//! The coverage table at the top of report.md: every figure and table of the seeds, from the
//! inventory docs/seed_figures.md (read at compile time, so the table and the doc cannot drift),
//! with the armlab figure or section that shows it or the reason it is not reproduced. A result
//! counts as reproduced only through the checks its row names: once the sections are written,
//! [`check`] fills in each row's status from those checks and the figures and sections named.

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

/// Where the coverage table goes: it is written at the top of the report but can only be
/// filled in once every check is known.
const PLACEHOLDER: &str = "<!-- coverage table -->";

/// Writes the coverage heading and reserves the table's place (before the sections).
pub fn write(doc: &mut Document) {
    doc.heading(2, "Coverage of the seeds");
    doc.paragraph(PLACEHOLDER);
}

/// How one inventory row stands once the sections are written.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// A diagram or an input table: not a result to reproduce.
    NotAResult,
    /// A result whose named checks all exist and pass.
    Reproduced,
    /// A result that names no check: shown, but nothing verifies its numbers.
    Unverified,
    /// A result with a named check that failed, or a figure, section or check the report lacks.
    Failed(Vec<String>),
}

impl Status {
    fn render(&self) -> String {
        match self {
            Status::NotAResult => "not a result".into(),
            Status::Reproduced => "reproduced".into(),
            Status::Unverified => "shown, not verified by a check".into(),
            Status::Failed(why) => format!("FAILED: {}", why.join(", ")),
        }
    }
}

/// The row's status against the document's figures, headings and checks.
pub fn status(e: &Entry, doc: &Document) -> Status {
    if !e.is_result() {
        return Status::NotAResult;
    }
    let headings: Vec<String> = doc
        .markdown()
        .lines()
        .filter(|l| l.starts_with('#'))
        .map(|l| l.trim_start_matches('#').trim().to_string())
        .collect();
    let mut wrong: Vec<String> = e
        .figures()
        .into_iter()
        .filter(|f| !doc.figures.iter().any(|(g, _)| &g.file == f))
        .map(|f| format!("no figure {f}"))
        .collect();
    wrong.extend(
        e.sections()
            .into_iter()
            .filter(|s| !headings.contains(s))
            .map(|s| format!("no section \"{s}\"")),
    );
    for name in &e.checks {
        let mut named = doc
            .checks
            .iter()
            .filter(|c| c.name.starts_with(name.as_str()));
        match named.clone().next() {
            None => wrong.push(format!("no check «{name}»")),
            Some(_) if named.any(|c| !c.pass) => wrong.push(format!("check «{name}» fails")),
            Some(_) => {}
        }
    }
    if is_missing(e) {
        wrong.push("the inventory says it is missing".into());
    }
    if !wrong.is_empty() {
        Status::Failed(wrong)
    } else if e.checks.is_empty() {
        Status::Unverified
    } else {
        Status::Reproduced
    }
}

fn is_missing(e: &Entry) -> bool {
    let c = e.counterpart.to_lowercase();
    c.starts_with("missing") || c.starts_with("partial") || c.contains("; missing")
}

/// After the sections: fills in the coverage table, each result row reproduced only when the
/// checks it names exist and pass, and records one check that nothing the inventory names is
/// absent or failing.
pub fn check(doc: &mut Document) {
    let entries = entries(INVENTORY);
    let statuses: Vec<Status> = entries.iter().map(|e| status(e, doc)).collect();
    let results = entries.iter().filter(|e| e.is_result()).count();
    let count = |want: fn(&Status) -> bool| statuses.iter().filter(|s| want(s)).count();
    let reproduced = count(|s| *s == Status::Reproduced);
    let unverified = count(|s| *s == Status::Unverified);
    let failed = count(|s| matches!(s, Status::Failed(_)));
    let mut table = Document::default();
    table.paragraph(&format!(
        "Every figure and table of the three seeds, from the inventory docs/seed_figures.md (ids are stable; seeds 000 and 002 number no figures, so their ids follow the text's order). Result figures and tables: {reproduced} of {results} reproduced, that is, each names the checks that compare its numbers with the seed's or with the corrected theory, and they pass; {unverified} shown but not verified by a check; {failed} failed. Block diagrams, sketches, animation stills and input tables are listed with the reason they are not reproduced; docs/joint_control.md's law table stands for the block diagrams."
    ));
    let rows: Vec<Vec<Cell>> = entries
        .iter()
        .zip(&statuses)
        .map(|(e, st)| {
            vec![
                Cell::text(&e.id),
                Cell::text(&e.place),
                Cell::text(&e.kind),
                Cell::text(&e.shows),
                Cell::text(&e.counterpart),
                Cell::text(
                    e.checks
                        .iter()
                        .map(|c| format!("«{c}»"))
                        .collect::<Vec<_>>()
                        .join("; "),
                ),
                Cell::Text(st.render()),
            ]
        })
        .collect();
    table.table(
        &[
            "id",
            "figure or section",
            "kind",
            "what it shows",
            "armlab counterpart",
            "checks",
            "status",
        ],
        &rows,
    );
    doc.fill(PLACEHOLDER, table.markdown().trim());
    let absent: Vec<String> = entries
        .iter()
        .zip(&statuses)
        .filter_map(|(e, s)| match s {
            Status::Failed(why) => Some(format!("{}: {}", e.id, why.join(", "))),
            _ => None,
        })
        .collect();
    doc.check(
        &format!(
            "coverage: every figure, section and check the inventory names exists and passes{}",
            if absent.is_empty() {
                String::new()
            } else {
                format!(" ({})", absent.join("; "))
            }
        ),
        Basis::Seed,
        absent.len() as f64,
        "rows failed",
        "0",
        absent.is_empty(),
    );
    // Recorded after the sections, but it belongs to the coverage table's.
    if let Some(last) = doc.checks.last_mut() {
        last.section = "Coverage of the seeds".into();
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

    fn entry(checks: &[&str]) -> Entry {
        Entry {
            id: "s001-f15.3".into(),
            seed: "001".into(),
            place: "Figure 15.3".into(),
            kind: "result".into(),
            shows: "force PI".into(),
            counterpart: "report §5 \"Force control\"".into(),
            checks: checks.iter().map(|c| c.to_string()).collect(),
        }
    }

    #[test]
    fn a_row_is_reproduced_only_when_the_checks_it_names_exist_and_pass() {
        let mut doc = Document::default();
        doc.heading(2, "Force control");
        doc.check_at_most("force PI at 10 s: f = seed", Basis::Seed, 1e-5, "N", 1e-4);
        doc.check_at_most("force PI at 4 s: f = seed", Basis::Seed, 1e-3, "N", 1e-4);
        assert_eq!(
            status(&entry(&["force PI at 10 s"]), &doc),
            Status::Reproduced
        );
        assert_eq!(status(&entry(&[]), &doc), Status::Unverified);
        let failing = status(&entry(&["force PI at"]), &doc);
        assert_eq!(
            failing,
            Status::Failed(vec!["check «force PI at» fails".into()])
        );
        let absent = status(&entry(&["force P at"]), &doc);
        assert_eq!(absent, Status::Failed(vec!["no check «force P at»".into()]));
        let mut lost = entry(&["force PI at 10 s"]);
        lost.counterpart = "report §5 \"Impedance\"".into();
        assert!(matches!(status(&lost, &doc), Status::Failed(_)));
    }

    #[test]
    fn the_table_is_filled_in_where_it_was_reserved_with_one_check_for_the_inventory() {
        let mut doc = Document::default();
        write(&mut doc);
        doc.heading(2, "After");
        check(&mut doc);
        let md = doc.markdown();
        assert!(!md.contains(PLACEHOLDER));
        assert!(md.find("| s000-f06 |").unwrap() < md.find("## After").unwrap());
        // No section ran, so every result row names something the document lacks.
        assert_eq!(doc.checks.len(), 1);
        assert!(!doc.checks[0].pass);
    }
}
