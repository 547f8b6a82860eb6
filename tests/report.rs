//! Issue 6: `armlab report` on the reduced set (`--quick`): every figure exists and is a valid
//! PNG, every table cell is finite, a re-run replaces the folder, bad options exit 2.

mod common;

use common::{assert_bad_input, crate_path};
use std::path::Path;
use std::process::{Command, Output};

fn report(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["--quick"];
    args.extend_from_slice(extra);
    full_report(out, &args)
}

/// The whole report (every run at full length), with `extra` options.
fn full_report(out: &Path, extra: &[&str]) -> Output {
    let scenes = crate_path("scenes");
    let urdf = crate_path("urdf");
    let mut args = vec![
        "report".to_string(),
        "--out".into(),
        out.display().to_string(),
        "--scenes".into(),
        scenes.display().to_string(),
        "--urdf".into(),
        urdf.display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    Command::new(env!("CARGO_BIN_EXE_armlab"))
        .args(&args)
        .output()
        .expect("armlab runs")
}

/// The images a Markdown document links to: `![caption](file)`.
fn linked_images(md: &str) -> Vec<String> {
    md.match_indices("](")
        .filter_map(|(i, _)| {
            let rest = &md[i + 2..];
            let end = rest.find(')')?;
            Some(rest[..end].to_string())
        })
        .filter(|f| f.ends_with(".png"))
        .collect()
}

/// The cells of every table row (header and separator lines excluded), unescaping `\|`.
fn table_cells(md: &str) -> Vec<(usize, String)> {
    let mut cells = Vec::new();
    let lines: Vec<&str> = md.lines().collect();
    for (n, line) in lines.iter().enumerate() {
        let is_row = line.starts_with('|');
        let is_header = lines
            .get(n + 1)
            .is_some_and(|next| next.starts_with("| ---"));
        if !is_row || is_header || line.starts_with("| ---") {
            continue;
        }
        let body = line.trim().trim_start_matches('|').trim_end_matches('|');
        let mut cell = String::new();
        let mut chars = body.chars().peekable();
        while let Some(c) = chars.next() {
            match c {
                '\\' if chars.peek() == Some(&'|') => {
                    cell.push('|');
                    chars.next();
                }
                '|' => cells.push((n + 1, std::mem::take(&mut cell).trim().to_string())),
                _ => cell.push(c),
            }
        }
        cells.push((n + 1, cell.trim().to_string()));
    }
    cells
}

fn assert_finite_cells(md: &str) -> usize {
    let cells = table_cells(md);
    for (line, cell) in &cells {
        let lower = cell.to_lowercase();
        let words: Vec<&str> = lower.split(|c: char| !c.is_alphanumeric()).collect();
        for bad in ["nan", "inf"] {
            assert!(
                !words.contains(&bad),
                "line {line}: cell {cell:?} is not finite"
            );
        }
        for bad in ["run failed", "error:"] {
            assert!(
                !lower.contains(bad),
                "line {line}: cell {cell:?} reports a failure"
            );
        }
        // Every number in a cell parses and is finite.
        for token in cell.split(|c: char| c.is_whitespace() || c == ',' || c == '(' || c == ')') {
            let t = token.trim_end_matches('%');
            if t.starts_with(|c: char| c.is_ascii_digit() || c == '-') {
                if let Ok(v) = t.parse::<f64>() {
                    assert!(v.is_finite(), "line {line}: {cell:?}");
                }
            }
        }
    }
    cells.len()
}

fn assert_png(path: &Path) -> (u32, u32) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let decoder = png::Decoder::new(std::io::BufReader::new(file));
    let mut reader = decoder
        .read_info()
        .unwrap_or_else(|e| panic!("{} is not a PNG: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size().expect("buffer size")];
    let info = reader
        .next_frame(&mut buf)
        .unwrap_or_else(|e| panic!("{}: cannot decode: {e}", path.display()));
    // A drawn figure is not a blank page: some pixels are not white.
    assert!(
        buf[..info.buffer_size()].iter().any(|&b| b < 200),
        "{} is blank",
        path.display()
    );
    (info.width, info.height)
}

#[test]
fn quick_report_has_every_figure_as_png_and_only_finite_cells() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let o = report(&out, &["--jobs", "2"]);
    assert!(
        o.status.success(),
        "armlab report failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let md = std::fs::read_to_string(out.join("report.md")).expect("report.md written");
    let images = linked_images(&md);
    assert!(images.len() >= 15, "only {} figures", images.len());
    for f in &images {
        let (w, h) = assert_png(&out.join(f));
        assert!(w >= 500 && h >= 300, "{f}: {w}×{h}");
    }
    // Nothing but the document and its figures in the folder.
    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let mut expected = images.clone();
    expected.push("report.md".into());
    expected.sort();
    assert_eq!(files, expected);
    let cells = assert_finite_cells(&md);
    assert!(cells > 300, "only {cells} table cells");
    for section in [
        "## 1. Kinematics",
        "## 2. Dynamics",
        "## 3. Joint-space control",
        "## 4. Operational-space and interaction control",
        "## Checks",
        "seed 000 (`000_1fd0024398228263.txt`) §7",
        "seed 001 (`001_eadf4acd5413fb69.txt`) assignment 4",
        "seed 001 (`001_eadf4acd5413fb69.txt`) assignments 9–15",
        "seed 002 (`002_e48cbd1780167d92.txt`)",
    ] {
        assert!(md.contains(section), "missing {section:?}");
    }
    // Every scene of scenes/ was run.
    for entry in std::fs::read_dir(crate_path("scenes")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
            assert!(md.contains(&format!("| {stem} |")), "{stem} not run");
        }
    }

    // A re-run replaces the folder: a stale file disappears.
    std::fs::write(out.join("stale.png"), b"old").unwrap();
    let o = report(&out, &["--plant", "analytic"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.join("stale.png").exists());
    assert!(out.join("report.md").is_file());
    assert!(!dir.path().read_dir().unwrap().any(|e| e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .contains("partial")));
}

#[test]
fn the_cell_checker_catches_non_finite_values() {
    let md = "| a | b |\n| --- | --- |\n| x | NaN |\n";
    assert!(std::panic::catch_unwind(|| assert_finite_cells(md)).is_err());
    let md = "| a | b |\n| --- | --- |\n| x | 1.5e-3 |\n";
    assert_eq!(assert_finite_cells(md), 2);
}

#[test]
fn bad_options_exit_2_and_touch_nothing() {
    let dir = tempfile::tempdir().unwrap();
    // A folder with someone's files and no report.md is not replaced.
    let mine = dir.path().join("mine");
    std::fs::create_dir(&mine).unwrap();
    std::fs::write(mine.join("notes.txt"), b"keep me").unwrap();
    assert_bad_input(&report(&mine, &[]), "holds no report.md");
    assert_eq!(std::fs::read(mine.join("notes.txt")).unwrap(), b"keep me");

    let out = dir.path().join("r");
    assert_bad_input(&report(&out, &["--jobs", "0"]), "--jobs");
    let o = Command::new(env!("CARGO_BIN_EXE_armlab"))
        .args(["report", "--quick", "--out"])
        .arg(&out)
        .args(["--scenes", "/nonexistent/scenes"])
        .output()
        .unwrap();
    assert_bad_input(&o, "/nonexistent/scenes");
    assert!(!out.exists());
}

#[test]
fn a_run_that_blows_up_is_reported_and_the_document_still_written() {
    let dir = tempfile::tempdir().unwrap();
    let (scenes, urdf) = (dir.path().join("scenes"), dir.path().join("urdf"));
    std::fs::create_dir(&scenes).unwrap();
    std::fs::create_dir(&urdf).unwrap();
    for (from, to) in [(crate_path("scenes"), &scenes), (crate_path("urdf"), &urdf)] {
        for entry in std::fs::read_dir(from).unwrap() {
            let p = entry.unwrap().path();
            std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
        }
    }
    std::fs::write(
        scenes.join("zz_blow_up.toml"),
        "name = \"zz_blow_up\"\n[robot]\nurdf = \"../urdf/planar2.urdf\"\nq0 = [0.0, 0.0]\n\
         [plant]\nkind = \"analytic\"\ndt = 0.001\nduration = 1.0\n\
         [controller]\nkind = \"torque\"\n[controller.torque]\ntau = [1e9, 1e9]\n",
    )
    .unwrap();
    let out = dir.path().join("report");
    let o = Command::new(env!("CARGO_BIN_EXE_armlab"))
        .args(["report", "--quick", "--plant", "analytic", "--out"])
        .arg(&out)
        .arg("--scenes")
        .arg(&scenes)
        .arg("--urdf")
        .arg(&urdf)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    // The scene's own run and its energy audit's run (report::energy).
    assert!(err.contains("2 run(s) did not complete"), "{err}");
    let md = std::fs::read_to_string(out.join("report.md")).expect("report.md written");
    let row = md
        .lines()
        .find(|l| l.starts_with("| zz_blow_up |"))
        .expect("the run is listed");
    assert!(row.contains("| stopped at t = "), "{row}");
}

/// The inventory's rows: (id, kind, counterpart), parsed here independently of the library
/// (six columns: the last names the checks).
fn inventory() -> Vec<(String, String, String)> {
    let doc = std::fs::read_to_string(crate_path("docs/seed_figures.md")).unwrap();
    doc.lines()
        .filter(|l| l.starts_with("| s00"))
        .map(|l| {
            let c: Vec<String> = l
                .trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect();
            assert_eq!(c.len(), 6, "{l}");
            (c[0].clone(), c[2].clone(), c[4].clone())
        })
        .collect()
}

/// The pieces of `text` between pairs of `mark`.
fn between(text: &str, mark: char) -> Vec<String> {
    text.split(mark)
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

#[test]
fn the_whole_report_passes_every_check_and_reproduces_every_seed_result() {
    // The full report (about 30 s on two cores): every check passes, so every coverage row
    // that names its checks is reproduced.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let o = full_report(&out, &["--jobs", "2", "--map-grid", "3"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let summary = md
        .lines()
        .find(|l| l.contains("distinct checks pass"))
        .expect("a summary line");
    let counts: Vec<usize> = summary
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .take(2)
        .collect();
    assert!(
        counts.len() == 2 && counts[0] == counts[1] && counts[0] > 300,
        "{summary}"
    );
    assert!(!md.contains("| FAIL |"), "a check fails");
    // The coverage table comes before the first numbered section.
    let start = md
        .find("## Coverage of the seeds")
        .expect("a coverage section");
    assert!(start < md.find("## 1. Kinematics").unwrap());
    let end = start + md[start..].find("\n## 1.").unwrap();
    let table = &md[start..end];
    let headings: Vec<&str> = md
        .lines()
        .filter(|l| l.starts_with('#'))
        .map(|l| l.trim_start_matches('#').trim())
        .collect();
    let rows = inventory();
    // Seeds 000, 001, 002: 19 + 37 + 16 entries.
    assert_eq!(rows.len(), 72);
    let mut results = 0;
    for (id, kind, counterpart) in &rows {
        let row = table
            .lines()
            .find(|l| l.starts_with(&format!("| {id} |")))
            .unwrap_or_else(|| panic!("the coverage table has no row {id}"));
        assert!(row.contains(counterpart.as_str()), "{id}: {row}");
        if !kind.starts_with("result") {
            assert!(
                counterpart.starts_with("not reproduced") || kind == "input",
                "{id}: a {kind} row must give the reason it is not reproduced"
            );
            continue;
        }
        results += 1;
        assert!(
            row.trim_end().ends_with("| reproduced |"),
            "{id} is not reproduced (its checks must exist and pass): {row}"
        );
        let lower = counterpart.to_lowercase();
        assert!(
            !lower.starts_with("missing")
                && !lower.starts_with("partial")
                && !lower.contains("missing:"),
            "{id} is not reproduced: {counterpart}"
        );
        let figures: Vec<String> = between(counterpart, '`')
            .into_iter()
            .filter(|f| f.ends_with(".png"))
            .collect();
        let sections = between(counterpart, '"');
        assert!(
            !figures.is_empty() || !sections.is_empty(),
            "{id} names no figure and no section"
        );
        for f in &figures {
            assert!(out.join(f).is_file(), "{id}: {f} was not written");
            assert!(
                md.contains(&format!("]({f})")),
                "{id}: {f} is not in the report"
            );
        }
        for s in &sections {
            assert!(headings.contains(&s.as_str()), "{id}: no section \"{s}\"");
        }
    }
    assert_eq!(results, 40);
}
