//! Real-world robot descriptions (issue 13, item 6): the URDFs that the `example-robot-data`
//! package ships, from a venv kept outside the clone (`ARMLAB_VENV`, default
//! `~/.cache/armlab-venv`; `.ci/run` or `pip install example-robot-data` makes it). Skips with a
//! message when the package is absent.
//!
//! Every file must load or be refused with a one-line error (never a panic); the fixed-base arms and
//! hands must load; on every loaded model the generic algorithms must agree with each other: CRBA
//! with RNEA's columns, M symmetric positive semi-definite, the ee Jacobian with finite
//! differences of FK.

mod common;

use armlab::dynamics::{crba, gravity, rnea, Data};
use armlab::kinematics::{ee_position, frame_jacobian};
use armlab::multibody::Model;
use armlab::robot::{load_urdf_with_notes, LoadOptions};
use common::{random_q, worst_aba_errors, Rng};
use std::path::{Path, PathBuf};

fn robots_dir() -> Option<PathBuf> {
    let venv = std::env::var_os("ARMLAB_VENV")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| Path::new(&h).join(".cache/armlab-venv")))?;
    // lib/pythonX.Y (any version) or lib64/..., with the cmeel prefix the wheel uses, or a
    // plain share/ prefix; whichever layout the venv has.
    let mut candidates = vec![venv.join("share/example-robot-data/robots")];
    for lib in ["lib", "lib64"] {
        let Ok(entries) = std::fs::read_dir(venv.join(lib)) else {
            continue;
        };
        for entry in entries.flatten() {
            let site = entry.path().join("site-packages");
            candidates.push(site.join("cmeel.prefix/share/example-robot-data/robots"));
            candidates.push(site.join("share/example-robot-data/robots"));
        }
    }
    candidates.into_iter().find(|d| d.is_dir())
}

fn urdfs(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            urdfs(&p, out);
        } else if p.extension().is_some_and(|x| x == "urdf") {
            out.push(p);
        }
    }
}

/// The fixed-base arms and hands of the collection, which Pinocchio loads as they are.
const ARMS_AND_HANDS: [&str; 12] = [
    "ur5_robot.urdf",
    "ur3_robot.urdf",
    "ur10_robot.urdf",
    "panda.urdf",
    "so101.urdf",
    "so100.urdf",
    "z1.urdf",
    "xarm7.urdf",
    "kinova.urdf",
    "allegro_right_hand.urdf",
    "double_pendulum.urdf",
    "TwoDofs.urdf",
];

/// Largest relative disagreement between CRBA and RNEA, and M's symmetry, at a few states.
fn check_invariants(model: &Model, rng: &mut Rng) -> Result<(), String> {
    let n = model.dof();
    let mut data = Data::new(model);
    for _ in 0..5 {
        let q = random_q(model, rng);
        crba(model, &mut data, &q);
        let m = data.mass_matrix.clone();
        let scale = m.amax().max(1e-12);
        if (&m - m.transpose()).amax() > 1e-12 * scale {
            return Err("M is not symmetric".into());
        }
        // M ⪰ 0 (massless branches make it singular, never indefinite).
        let eig = m.clone().symmetric_eigenvalues();
        if eig.min() < -1e-9 * scale {
            return Err(format!("M has a negative eigenvalue {:e}", eig.min()));
        }
        gravity(model, &mut data, &q);
        let g = data.tau.clone();
        let zero = vec![0.0; n];
        for i in 0..n {
            let mut e = vec![0.0; n];
            e[i] = 1.0;
            rnea(model, &mut data, &q, &zero, &e);
            let col = &data.tau - &g;
            let diff = (col - m.column(i)).amax();
            if diff > 1e-9 * scale {
                return Err(format!("RNEA column {i} differs from CRBA's by {diff:e}"));
            }
        }
        // The linear rows of the ee Jacobian against central differences of FK.
        let j = frame_jacobian(model, &mut data, &q, model.ee_frame);
        let h = 1e-6;
        for i in 0..n {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[i] += h;
            qm[i] -= h;
            let fd = (ee_position(model, &mut data, &qp) - ee_position(model, &mut data, &qm))
                / (2.0 * h);
            let diff = (fd - j.fixed_view::<3, 1>(0, i)).amax();
            // Central differences: O(h²) truncation, O(ε/h) round-off on metre-size arms.
            if diff > 1e-6 {
                return Err(format!("Jacobian column {i} differs from FK by {diff:e}"));
            }
        }
    }
    Ok(())
}

#[test]
fn example_robot_data_urdfs_load_or_are_refused_cleanly() {
    let Some(dir) = robots_dir() else {
        eprintln!(
            "skipped: example-robot-data not found (pip install example-robot-data into $ARMLAB_VENV or ~/.cache/armlab-venv)"
        );
        return;
    };
    let mut files = Vec::new();
    urdfs(&dir, &mut files);
    files.sort();
    assert!(
        files.len() > 40,
        "only {} URDFs under {}",
        files.len(),
        dir.display()
    );
    let mut rng = Rng::new(13);
    let (mut loaded, mut refused, mut checked) = (0, 0, 0);
    let mut failures = Vec::new();
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let result =
            std::panic::catch_unwind(|| load_urdf_with_notes(path, &LoadOptions::default()));
        match result {
            Err(_) => failures.push(format!("{name}: the loader panicked")),
            Ok(Err(e)) => {
                refused += 1;
                let msg = e.to_string();
                if msg.lines().count() != 1 {
                    failures.push(format!("{name}: error is not one line: {msg}"));
                }
                if ARMS_AND_HANDS.contains(&name.as_str()) {
                    failures.push(format!("{name}: an arm or hand was refused: {msg}"));
                }
                eprintln!("refused {name}: {msg}");
            }
            Ok(Ok(l)) => {
                loaded += 1;
                for note in &l.notes {
                    assert_eq!(note.lines().count(), 1, "{note}");
                }
                if l.model.dof() > 0 && l.model.dof() <= 60 {
                    checked += 1;
                    if let Err(e) = check_invariants(&l.model, &mut rng) {
                        failures.push(format!("{name}: {e}"));
                    }
                }
            }
        }
    }
    eprintln!(
        "{} URDFs: {loaded} loaded ({checked} checked against the invariants), {refused} refused",
        files.len()
    );
    assert!(failures.is_empty(), "{failures:#?}");
    for arm in ARMS_AND_HANDS {
        assert!(
            files
                .iter()
                .any(|p| p.file_name().is_some_and(|n| n == arm)),
            "{arm} is not in the collection any more"
        );
    }
}

#[test]
fn aba_matches_crba_cholesky_on_the_example_robot_data_arms() {
    let Some(dir) = robots_dir() else {
        eprintln!("skipped: example-robot-data not found");
        return;
    };
    let mut files = Vec::new();
    urdfs(&dir, &mut files);
    let mut rng = Rng::new(25);
    let mut checked = 0;
    for arm in ARMS_AND_HANDS {
        let path = files
            .iter()
            .find(|p| p.file_name().is_some_and(|n| n == arm))
            .unwrap_or_else(|| panic!("{arm} is not in the collection any more"));
        let model = load_urdf_with_notes(path, &LoadOptions::default())
            .unwrap_or_else(|e| panic!("{arm}: {e}"))
            .model;
        // As tests/aba.rs on the shipped robots: 1000 random states each.
        let (qdd, residual) = worst_aba_errors(&model, &mut rng, 1000);
        eprintln!("{arm}: worst q̈ error {qdd:.2e}, worst residual {residual:.2e}");
        assert!(qdd <= 1e-10, "{arm}: q̈ differs by {qdd:e} relative");
        assert!(residual <= 1e-12, "{arm}: residual {residual:e} relative");
        checked += 1;
    }
    assert_eq!(checked, ARMS_AND_HANDS.len());
}
