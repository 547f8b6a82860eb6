//! The report as it is written: Markdown text, tables, figures and the list of checks that the
//! closing table shows.

use super::plot::Figure;
use std::fmt::Write as _;

/// A table cell: a number with the digits a reader needs, or text.
#[derive(Debug, Clone)]
pub enum Cell {
    /// Shown with this many significant digits (scientific notation outside 1e-3..1e5).
    Num(f64, usize),
    /// Shown as written (`|` escaped).
    Text(String),
}

impl Cell {
    /// A text cell.
    pub fn text(s: impl Into<String>) -> Self {
        Cell::Text(s.into())
    }
    /// A number with five significant digits.
    pub fn num(v: f64) -> Self {
        Cell::Num(v, 5)
    }
    /// The cell as Markdown table text.
    pub fn render(&self) -> String {
        match self {
            Cell::Text(s) => s.replace('|', "\\|"),
            Cell::Num(v, digits) => format_number(*v, *digits),
        }
    }
}

impl From<&str> for Cell {
    fn from(s: &str) -> Self {
        Cell::text(s)
    }
}
impl From<String> for Cell {
    fn from(s: String) -> Self {
        Cell::Text(s)
    }
}
impl From<f64> for Cell {
    fn from(v: f64) -> Self {
        Cell::num(v)
    }
}

/// `v` with `digits` significant digits; non-finite values print as Rust does (NaN, inf), which
/// the report's test rejects.
pub fn format_number(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let digits = digits.max(1);
    let mag = v.abs().log10().floor() as i32;
    if (-3..5).contains(&mag) {
        let decimals = (digits as i32 - 1 - mag).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.prec$e}", prec = digits - 1)
    }
}

/// The seed reports, cited by file name.
const SEED_FILES: [(&str, &str); 3] = [
    ("000", "000_1fd0024398228263.txt"),
    ("001", "001_eadf4acd5413fb69.txt"),
    ("002", "002_e48cbd1780167d92.txt"),
];

/// What a check compares the measured value against; the summary counts checks per basis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Basis {
    /// A number or statement of the seed reports (or the seed's own formula evaluated
    /// independently of armlab's model code).
    Seed,
    /// A closed-form or independently computed theoretical value.
    Theory,
    /// Another library or package (Pinocchio, MuJoCo, example-robot-data).
    Peer,
    /// The same run on the other plant (rapier against the analytic plant).
    OtherPlant,
}

impl Basis {
    /// Every basis, in the order the summary lists them.
    pub const ALL: [Basis; 4] = [Basis::Seed, Basis::Theory, Basis::Peer, Basis::OtherPlant];

    /// The name the summary prints.
    pub fn label(self) -> &'static str {
        match self {
            Basis::Seed => "seed",
            Basis::Theory => "theory",
            Basis::Peer => "peer",
            Basis::OtherPlant => "other plant",
        }
    }
}

/// One verified figure for the closing table.
#[derive(Debug, Clone)]
pub struct Check {
    /// Where in the report (section) and what.
    pub name: String,
    /// The report section (level-2 heading) the check was recorded under.
    pub section: String,
    /// What the measured value is compared against; `None` for a part that was not produced.
    pub basis: Option<Basis>,
    /// The bound, in words with its unit ("≤ 1e-12 relative").
    pub tolerance: String,
    /// The measured value (NaN when nothing was measured).
    pub measured: f64,
    /// Unit or qualifier printed beside the measured value.
    pub unit: String,
    /// True if the measured value is finite and within the bound.
    pub pass: bool,
    /// False for a part of the report that could not be produced (no value was measured).
    pub produced: bool,
}

/// The document being written.
#[derive(Debug, Default)]
pub struct Document {
    text: String,
    /// Every figure added, with its caption, drawn when the report is written.
    pub figures: Vec<(Figure, String)>,
    /// Every check recorded, in order, for the closing table.
    pub checks: Vec<Check>,
    /// The level-2 heading written last: the section new checks belong to.
    section: String,
}

impl Document {
    /// A Markdown heading of `level` (`##` for 2).
    pub fn heading(&mut self, level: usize, title: &str) {
        if level == 2 {
            self.section = title.to_string();
        }
        let _ = writeln!(self.text, "\n{} {title}\n", "#".repeat(level));
    }

    /// A paragraph of `text` (trimmed).
    pub fn paragraph(&mut self, text: &str) {
        let _ = writeln!(self.text, "{}\n", text.trim());
    }

    /// Where a section comes from in the seeds; each seed named is given with its file.
    pub fn source(&mut self, text: &str) {
        let mut text = text.to_string();
        for (id, file) in SEED_FILES {
            let name = format!("seed {id}");
            if let Some(at) = text.find(&name) {
                text.insert_str(at + name.len(), &format!(" (`{file}`)"));
            }
        }
        let _ = writeln!(self.text, "*Reproduces: {text}.*\n");
    }

    /// A Markdown table with `header` and `rows` (one cell per header column).
    pub fn table(&mut self, header: &[&str], rows: &[Vec<Cell>]) {
        let _ = writeln!(self.text, "| {} |", header.join(" | "));
        let _ = writeln!(self.text, "|{}", " --- |".repeat(header.len()));
        for row in rows {
            let cells: Vec<String> = row.iter().map(Cell::render).collect();
            let _ = writeln!(self.text, "| {} |", cells.join(" | "));
        }
        self.text.push('\n');
    }

    /// Adds a figure: its PNG is drawn when the report is written.
    pub fn figure(&mut self, figure: Figure, caption: &str) {
        let _ = writeln!(self.text, "![{caption}]({})\n", figure.file);
        let _ = writeln!(self.text, "*{caption}*\n");
        self.figures.push((figure, caption.to_string()));
    }

    /// Records a check against `basis`: `measured` must satisfy `pass`; it is also listed in the
    /// closing table.
    pub fn check(
        &mut self,
        name: &str,
        basis: Basis,
        measured: f64,
        unit: &str,
        tolerance: &str,
        pass: bool,
    ) {
        self.checks.push(Check {
            name: name.to_string(),
            section: self.section.clone(),
            basis: Some(basis),
            tolerance: tolerance.to_string(),
            measured,
            unit: unit.to_string(),
            pass: pass && measured.is_finite(),
            produced: true,
        });
    }

    /// A part of the report that could not be produced: the text says `not produced: <error>`
    /// where it would have been, and the closing table lists it as a failed check.
    pub fn not_produced(&mut self, what: &str, error: &str) {
        self.paragraph(&format!("{what}: not produced: {error}"));
        self.checks.push(Check {
            name: format!("{what}: produced"),
            section: self.section.clone(),
            basis: None,
            tolerance: "produced".into(),
            measured: f64::NAN,
            unit: String::new(),
            pass: false,
            produced: false,
        });
    }

    /// Says so (see [`Document::not_produced`]) when `part` failed.
    pub fn produced(&mut self, what: &str, part: Result<(), String>) {
        if let Err(e) = part {
            self.not_produced(what, &e);
        }
    }

    /// Shorthand for a check of the form `measured ≤ bound`.
    pub fn check_at_most(
        &mut self,
        name: &str,
        basis: Basis,
        measured: f64,
        unit: &str,
        bound: f64,
    ) {
        let tolerance = format!("≤ {} {unit}", format_number(bound, 2));
        self.check(name, basis, measured, unit, &tolerance, measured <= bound);
    }

    /// The closing table of every check, after a summary that counts distinct checks and, per
    /// section, how many compare against each [`Basis`].
    pub fn closing_table(&mut self) {
        let distinct = self.distinct_checks();
        let passed = distinct - self.failed_checks();
        self.heading(2, "Checks");
        let duplicates = self.checks.len() - distinct;
        self.paragraph(&format!(
            "{passed} of {distinct} distinct checks pass{}. Every measured value comes from a run or a computation this report made.",
            if duplicates > 0 {
                format!(" ({duplicates} recorded twice under the same name)")
            } else {
                String::new()
            }
        ));
        let totals = self.basis_counts(None);
        self.paragraph(&format!(
            "They compare against {}.",
            Basis::ALL
                .iter()
                .zip(totals)
                .map(|(b, n)| format!("{} ({n})", b.label()))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        let mut sections: Vec<String> = Vec::new();
        for c in &self.checks {
            if !sections.contains(&c.section) {
                sections.push(c.section.clone());
            }
        }
        let rows: Vec<Vec<Cell>> = sections
            .iter()
            .map(|section| {
                let mut row = vec![Cell::text(section.as_str())];
                row.extend(
                    self.basis_counts(Some(section))
                        .map(|n| Cell::Num(n as f64, 1)),
                );
                row
            })
            .collect();
        let mut header = vec!["section"];
        header.extend(Basis::ALL.iter().map(|b| b.label()));
        self.table(&header, &rows);
        let rows: Vec<Vec<Cell>> = self
            .checks
            .iter()
            .map(|c| {
                vec![
                    Cell::text(&c.name),
                    Cell::text(c.basis.map_or("", Basis::label)),
                    Cell::text(&c.tolerance),
                    if c.produced {
                        Cell::Text(format!("{} {}", format_number(c.measured, 4), c.unit))
                    } else {
                        Cell::text("not produced")
                    },
                    Cell::text(if c.pass { "pass" } else { "FAIL" }),
                ]
            })
            .collect();
        self.table(
            &["check", "against", "tolerance", "measured", "result"],
            &rows,
        );
    }

    /// Number of checks with distinct names.
    pub fn distinct_checks(&self) -> usize {
        let names: std::collections::HashSet<&str> =
            self.checks.iter().map(|c| c.name.as_str()).collect();
        names.len()
    }

    /// Checks per basis (in [`Basis::ALL`] order), in `section` or in the whole report.
    fn basis_counts(&self, section: Option<&str>) -> [usize; 4] {
        let mut counts = [0; 4];
        for c in &self.checks {
            if section.is_some_and(|s| s != c.section) {
                continue;
            }
            if let Some(b) = c.basis {
                let i = Basis::ALL.iter().position(|x| *x == b).unwrap_or(0);
                counts[i] += 1;
            }
        }
        counts
    }

    /// Number of distinct checks (by name) that did not pass (not-produced parts included).
    pub fn failed_checks(&self) -> usize {
        self.failed_names().len()
    }

    /// The names of the checks that did not pass.
    fn failed_names(&self) -> std::collections::HashSet<&str> {
        self.checks
            .iter()
            .filter(|c| !c.pass)
            .map(|c| c.name.as_str())
            .collect()
    }

    /// Parts of the report that could not be produced (each is also a failed check).
    pub fn not_produced_count(&self) -> usize {
        self.checks.iter().filter(|c| !c.produced).count()
    }

    /// Replaces the paragraph `marker` written earlier with `text` (for a part that can only be
    /// completed once later sections are written).
    pub fn fill(&mut self, marker: &str, text: &str) {
        self.text = self.text.replacen(marker, text, 1);
    }

    /// The Markdown written so far.
    pub fn markdown(&self) -> &str {
        &self.text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_their_significant_digits() {
        assert_eq!(format_number(0.4580, 4), "0.4580");
        assert_eq!(format_number(-0.08529, 4), "-0.08529");
        assert_eq!(format_number(508.7152, 5), "508.72");
        assert_eq!(format_number(5.4e-15, 2), "5.4e-15");
        assert_eq!(format_number(123456.0, 3), "1.23e5");
        assert_eq!(format_number(f64::NAN, 3), "NaN");
        assert_eq!(format_number(0.0, 3), "0");
    }

    #[test]
    fn sources_name_the_seed_files() {
        let mut d = Document::default();
        d.source("seed 000 §7 and seed 002");
        assert!(d.markdown().contains(
            "seed 000 (`000_1fd0024398228263.txt`) §7 and seed 002 (`002_e48cbd1780167d92.txt`)"
        ));
    }

    #[test]
    fn the_summary_counts_distinct_checks_per_section_and_basis() {
        let mut d = Document::default();
        d.heading(2, "1. Kinematics");
        d.check_at_most("a", Basis::Seed, 0.0, "m", 1.0);
        d.check_at_most("b", Basis::Theory, 0.0, "m", 1.0);
        d.heading(2, "2. Dynamics");
        d.check_at_most("c", Basis::OtherPlant, 0.0, "m", 1.0);
        d.check_at_most("c", Basis::OtherPlant, 0.0, "m", 1.0);
        assert_eq!(d.distinct_checks(), 3);
        d.closing_table();
        let md = d.markdown();
        assert!(md.contains("3 of 3 distinct checks pass (1 recorded twice under the same name)"));
        assert!(md.contains("seed (1), theory (1), peer (0), other plant (2)"));
        assert!(md.contains("| 1. Kinematics | 1 | 1 | 0 | 0 |"), "{md}");
        assert!(md.contains("| 2. Dynamics | 0 | 0 | 0 | 2 |"));
    }

    #[test]
    fn a_failed_or_non_finite_check_is_a_fail() {
        let mut d = Document::default();
        d.check_at_most("a", Basis::Theory, 1e-13, "rad", 1e-12);
        d.check_at_most("b", Basis::Seed, 1e-11, "rad", 1e-12);
        d.check_at_most("c", Basis::Theory, f64::NAN, "rad", 1e-12);
        assert_eq!(d.failed_checks(), 2);
        d.closing_table();
        assert!(d
            .markdown()
            .contains("| a | theory | ≤ 1.0e-12 rad | 1.000e-13 rad | pass |"));
    }

    #[test]
    fn a_part_not_produced_says_why_and_is_a_failed_check() {
        let mut d = Document::default();
        d.produced("fine", Ok(()));
        d.produced("rpr3 workspace", Err("rpr3.urdf: no such file".into()));
        assert_eq!((d.failed_checks(), d.not_produced_count()), (1, 1));
        assert!(d
            .markdown()
            .contains("rpr3 workspace: not produced: rpr3.urdf: no such file"));
        d.closing_table();
        assert!(d
            .markdown()
            .contains("| rpr3 workspace: produced |  | produced | not produced | FAIL |"));
    }
}
