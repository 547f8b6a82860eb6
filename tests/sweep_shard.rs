//! `armlab sweep --shard K/N` and `--merge`: the merged parts equal the unsharded sweep's CSV byte
//! for byte, whatever N (also N above the number of combinations, which leaves shards empty),
//! and the merge refuses missing, duplicated and foreign parts.

mod common;

use armlab::scene::PlantKind;
use armlab::shard::{merge_parts, run_shard, Part, Shard};
use armlab::sweep::{run_sweep, SweepError, SweepOptions, Vary};
use common::crate_path;
use std::process::Command;

fn options() -> SweepOptions {
    SweepOptions {
        jobs: 2,
        plant: Some(PlantKind::Analytic),
        // The closed form asked for explicitly: a tilted base makes it a run failure (a row).
        overrides: vec!["controller.model.kind=closed_form".into()],
        ..SweepOptions::default()
    }
}

/// Failing combinations first (no columns of their own: a tilted base leaves no closed form, a
/// run failure, while an unknown law would refuse the whole sweep before any run), then a law
/// with estimate columns, then one without: the merged header must rebuild the union in index
/// order, not in shard order.
fn uneven() -> Vec<Vary> {
    vec![
        Vary::parse("robot.base_rpy=[1.0,0.0,0.0],[0.0,0.0,0.0]").unwrap(),
        Vary::parse("controller.kind=adaptive_mass,computed_torque").unwrap(),
        Vary::parse("controller.model.mass_scale=1.1,1.3").unwrap(),
    ]
}

fn parts_of(varies: &[Vary], n: usize) -> Vec<Part> {
    let scene = crate_path("scenes/planar2_hold.toml");
    (0..n)
        .map(|k| {
            let shard = Shard { index: k, count: n };
            let done = run_shard(&scene, varies, &options(), shard).unwrap();
            let info: armlab::shard::PartInfo = serde_json::from_str(&done.sidecar_json()).unwrap();
            Part {
                name: format!("part-{k}.csv"),
                csv: done.csv_bytes().unwrap(),
                info,
            }
        })
        .collect()
}

#[test]
fn merged_shards_equal_the_unsharded_csv_byte_for_byte() {
    let scene = crate_path("scenes/planar2_hold.toml");
    let varies = uneven();
    let whole = run_sweep(&scene, &varies, &options())
        .unwrap()
        .csv_bytes()
        .unwrap();
    let text = String::from_utf8_lossy(&whole);
    assert!(text.contains("m_hat.link1"), "{text}");
    assert!(text.contains(",error,"), "{text}");
    // 8 combinations: one shard, some, one per combination, and more shards than combinations.
    for n in [1, 2, 4, 8, 11] {
        let mut parts = parts_of(&varies, n);
        // The order the parts are given in does not matter.
        parts.reverse();
        let merged = merge_parts(&parts).unwrap();
        assert_eq!(
            String::from_utf8_lossy(&merged),
            text,
            "{n} shards merged differ"
        );
    }
}

#[test]
fn shard_parsing_names_the_problem() {
    assert_eq!(Shard::parse("2/5").unwrap(), Shard { index: 2, count: 5 });
    for (arg, why) in [
        ("5/5", "between 0 and N - 1 = 4"),
        ("1/0", "at least 1"),
        ("a/3", "K is not a whole number"),
        ("3", "expected K/N"),
    ] {
        match Shard::parse(arg) {
            Err(SweepError::BadInput(m)) => assert!(m.to_string().contains(why), "{arg}: {m}"),
            other => panic!("{arg}: {other:?}"),
        }
    }
}

#[test]
fn merge_refuses_missing_duplicated_and_foreign_parts() {
    let varies = uneven();
    let parts = parts_of(&varies, 3);
    let refuse = |parts: &[Part], why: &str| match merge_parts(parts) {
        Err(SweepError::BadInput(m)) => assert!(m.to_string().contains(why), "{m}"),
        other => panic!("expected a refusal with '{why}', got {other:?}"),
    };
    refuse(&parts[..2], "missing shard(s) 2 of 3");
    let twice = vec![parts[0].clone(), parts[1].clone(), parts[1].clone()];
    refuse(&twice, "shard 1 of 3 is given twice");
    // A part of another sweep (another --vary) with the same K/N.
    let other = vec![
        Vary::parse("controller.kind=inertia_pd,adaptive_mass,computed_torque").unwrap(),
        Vary::parse("controller.model.mass_scale=1.1,1.2").unwrap(),
    ];
    let foreign = parts_of(&other, 3);
    let mixed = vec![parts[0].clone(), foreign[1].clone(), parts[2].clone()];
    refuse(&mixed, "is from another sweep");
    // A part split with another N.
    let four = parts_of(&varies, 4);
    let mixed = vec![parts[0].clone(), parts[1].clone(), four[2].clone()];
    refuse(&mixed, "is from another sweep");
    // A part whose rows were edited away.
    let mut cut = parts[1].clone();
    let text = String::from_utf8(cut.csv.clone()).unwrap();
    let first_line = text.lines().next().unwrap();
    cut.csv = format!("{first_line}\n").into_bytes();
    let mixed = vec![parts[0].clone(), cut, parts[2].clone()];
    refuse(&mixed, "but its sidecar lists");
}

#[test]
fn cli_shards_and_merge_write_the_unsharded_file() {
    let exe = env!("CARGO_BIN_EXE_armlab");
    let dir = tempfile::tempdir().unwrap();
    let scene = crate_path("scenes/planar2_hold.toml");
    let sweep = |extra: &[&str]| {
        let out = Command::new(exe)
            .args(["sweep", scene.to_str().unwrap(), "--plant", "analytic"])
            .args(["--vary", "controller.model.mass_scale=1.1,1.2,1.3"])
            .args(["--vary", "controller.kind=inertia_pd,computed_torque"])
            .args(["--jobs", "1"])
            .args(extra)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    sweep(&["--csv", &path("all.csv")]);
    for k in 0..2 {
        sweep(&[
            "--shard",
            &format!("{k}/2"),
            "--csv",
            &path(&format!("part-{k}.csv")),
        ]);
        assert!(dir.path().join(format!("part-{k}.csv.json")).is_file());
    }
    let merge = |parts: &[&str], out: &str| {
        Command::new(exe)
            .args(["sweep", "--merge"])
            .args(parts.iter().map(|p| path(p)))
            .args(["--csv", &path(out)])
            .output()
            .unwrap()
    };
    let out = merge(&["part-1.csv", "part-0.csv"], "merged.csv");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let all = std::fs::read(dir.path().join("all.csv")).unwrap();
    let merged = std::fs::read(dir.path().join("merged.csv")).unwrap();
    assert_eq!(all, merged);
    // A missing shard: exit code 2, one line naming it, nothing written.
    let out = merge(&["part-0.csv"], "lonely.csv");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("missing shard(s) 1 of 2"), "{err}");
    assert!(!dir.path().join("lonely.csv").exists());
    // A part without its sidecar.
    std::fs::remove_file(dir.path().join("part-1.csv.json")).unwrap();
    let out = merge(&["part-0.csv", "part-1.csv"], "lonely.csv");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("sidecar"));
}
