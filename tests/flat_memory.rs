//! Memory stays flat however long the run (issue 10 item 7): `armlab run --csv` streams its rows
//! and computes its metrics online, so a 400 s scara3 compliance run at 1 ms peaks within 1.2× of
//! a 10 s one (before the streaming loop: 250 MB against 15 MB). Peak RSS of the child process
//! from getrusage(RUSAGE_CHILDREN); this file holds one test so no other child counts.

use std::path::Path;
use std::process::Command;

/// Largest peak RSS of any waited-for child so far, KiB (Linux reports ru_maxrss in KiB).
fn children_max_rss_kib() -> i64 {
    let mut usage = std::mem::MaybeUninit::<libc::rusage>::zeroed();
    // SAFETY: getrusage writes a whole rusage into the pointer it is given.
    let rc = unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, usage.as_mut_ptr()) };
    assert_eq!(rc, 0, "getrusage failed");
    // SAFETY: initialised by the successful call above (and zeroed before it).
    unsafe { usage.assume_init() }.ru_maxrss
}

/// Runs the scene for `duration` s with `--csv` and returns the peak RSS so far, KiB.
fn run(duration: f64, dir: &Path) -> i64 {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/scara3_compliance_soft.toml");
    let csv = dir.join(format!("run_{duration}.csv"));
    let status = Command::new(env!("CARGO_BIN_EXE_armlab"))
        .arg("run")
        .arg(&scene)
        .arg("--set")
        .arg(format!("plant.duration={duration}"))
        .arg("--csv")
        .arg(&csv)
        .stdout(std::process::Stdio::null())
        .status()
        .expect("armlab runs");
    assert!(status.success(), "armlab run failed: {status}");
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
    // Header plus one row per step k = 0..=steps.
    assert_eq!(rows, (duration / 1e-3).round() as usize + 2);
    children_max_rss_kib()
}

#[test]
fn peak_memory_of_a_400_s_run_is_within_1_2_of_a_10_s_run() {
    let dir = tempfile::tempdir().unwrap();
    // The short run first: the children's maximum then only grows if the long run needs more.
    let short = run(10.0, dir.path());
    let long = run(400.0, dir.path());
    let ratio = long as f64 / short as f64;
    println!("peak RSS: 10 s {short} KiB, 400 s {long} KiB, ratio {ratio:.3}");
    assert!(
        ratio <= 1.2,
        "400 s run peaks at {long} KiB, 10 s at {short} KiB: {ratio:.3}×"
    );
}
