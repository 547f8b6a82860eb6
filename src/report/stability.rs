//! Stability maps in the report, and the map's figure that `armlab stability` writes: each cell
//! a marker coloured by the engine's outcome, the theory's boundary (the margin's level set)
//! drawn over.

use super::document::{Basis, Cell, Document};
use super::plot::{render_png, Figure, Panel, Series};
use super::{ReportError, ReportOptions};
use crate::scene::PlantKind;
use crate::stability::{boundary, plant_name, run_map, Axis, StabilityMap, StabilityOptions};
use std::path::Path;

/// One panel per plant of the map: stable cells, unstable cells, failed runs, and the predicted
/// boundary; x is the second key, y the first.
pub fn map_figure(map: &StabilityMap, file: &str, title: &str) -> Figure {
    let segments = boundary::segments(map);
    let panels = map
        .plants
        .iter()
        .enumerate()
        .map(|(p, &kind)| {
            let mut stable = Vec::new();
            let mut unstable = Vec::new();
            let mut failed = Vec::new();
            for cell in &map.cells {
                let xy = (cell.values[1], cell.values[0]);
                match &cell.outcomes[p] {
                    Ok(o) if o.stable => stable.push(xy),
                    Ok(_) => unstable.push(xy),
                    Err(_) => failed.push(xy),
                }
            }
            let mut panel = Panel::new(
                format!("{title} on {}", plant_name(kind)),
                &map.axes[1].key,
                &map.axes[0].key,
            )
            .with(Series::points("stable run", stable))
            .with(Series::points("unstable run", unstable));
            if !failed.is_empty() {
                panel = panel.with(Series::points("run failed", failed));
            }
            panel.with(Series::segments("predicted boundary", segments.clone()))
        })
        .collect();
    Figure::new(file, panels)
}

/// Writes the map's figure as `dir/stability.png`.
pub fn write_map_png(map: &StabilityMap, dir: &Path) -> Result<(), ReportError> {
    let title = map
        .scene
        .file_stem()
        .map_or_else(|| "stability".into(), |s| s.to_string_lossy().into_owned());
    let figure = map_figure(map, "stability.png", &title);
    let png = render_png(&figure)?;
    let path = dir.join(&figure.file);
    std::fs::write(&path, png).map_err(|e| ReportError::io(&path, e))
}

/// One map of the report: a shipped scene and its two axes.
#[derive(Debug, Clone, Copy)]
pub struct MapSpec {
    /// The scene's file stem in the scenes folder.
    pub scene: &'static str,
    /// The family of laws, for the text.
    pub family: &'static str,
    /// The first key (rows) and its range.
    pub first: (&'static str, f64, f64),
    /// The second key (columns) and its range.
    pub second: (&'static str, f64, f64),
}

/// The three maps: one per family of interaction laws, each over a grid its predicted boundary
/// crosses (the sampled loop, or the sensor's delay, is what makes these laws lose stability).
pub const MAPS: [MapSpec; 3] = [
    MapSpec {
        scene: "scara3_compliance_map",
        family: "compliance, K_P × K",
        first: ("controller.kp.2", 5000.0, 50000.0),
        second: ("objects.0.stiffness", 2000.0, 20000.0),
    },
    MapSpec {
        scene: "scara3_impedance_map",
        family: "impedance, M_d × K",
        first: ("controller.md.2", 0.005, 0.05),
        second: ("objects.0.stiffness", 1000.0, 10000.0),
    },
    MapSpec {
        scene: "scara3_force_map",
        family: "force PI, K_F × K",
        first: ("controller.kf", 0.01, 0.2),
        second: ("objects.0.stiffness", 300.0, 3000.0),
    },
];

impl MapSpec {
    /// The two axes at `n` values each.
    pub fn axes(&self, n: usize) -> [Axis; 2] {
        let axis = |(key, lo, hi): (&str, f64, f64)| Axis {
            key: key.to_string(),
            lo,
            hi,
            count: n,
        };
        [axis(self.first), axis(self.second)]
    }
}

/// The map's theory check on plant `p`: the cells away from the predicted boundary whose outcome
/// is not the predicted one (the measured value, cells), and whether the check passes (none, at
/// least one cell compared, no run failed, and the boundary crosses the grid).
pub fn agreement_check(map: &StabilityMap, p: usize) -> (f64, bool) {
    let a = map.agreement(p);
    let unstable = map.cells.iter().filter(|c| !c.prediction.stable).count();
    let crosses = unstable > 0 && unstable < map.cells.len();
    (
        (a.compared - a.agreed) as f64,
        a.holds() && a.compared > 0 && crosses,
    )
}

/// The report's stability maps (see [`MAPS`]): each on the analytic plant, where prediction and
/// outcome must agree on every cell not beside the predicted boundary, and on rapier, whose
/// agreement is reported; each figure with the theory's boundary.
pub fn stability_part(doc: &mut Document, options: &ReportOptions) {
    let n = if options.quick {
        2
    } else {
        options.map_grid.max(2)
    };
    doc.heading(3, "Stability maps");
    doc.paragraph(&format!(
        "Each map runs its scene on a {n} × {n} grid of two keys (`armlab stability`). The theory's side of a cell is the linearised closed loop (sampled at the control period, with the sensor's delay): its largest |z|, stable below 1. The engine's side is the contact force's oscillation: the peak-to-peak of |f| about its least-squares parabola over the last quarter of the run against the same over [D/4, D/2]; a cell is unstable when the run stops, when the contact is lost in the last quarter, or when that oscillation is above {} N and did not at least halve (ratio > {}). With an exact model and continuous control each of these laws is stable for every positive gain; the sampled loop is what draws the boundary. A cell is *beside* the boundary when a cell sharing an edge with it has the other predicted flag; the check is on the others.",
        crate::stability::classify::FORCE_FLOOR,
        crate::stability::classify::RATIO_THRESHOLD
    ));
    let mut plants = vec![PlantKind::Analytic];
    if options.plants.contains(&PlantKind::Rapier) {
        plants.push(PlantKind::Rapier);
    }
    let mut rows = Vec::new();
    for spec in &MAPS {
        let path = super::runs::scene_path(&options.scenes, spec.scene);
        let map_options = StabilityOptions {
            jobs: options.jobs,
            plants: plants.clone(),
            ..StabilityOptions::default()
        };
        let map = match run_map(&path, &spec.axes(n), &map_options) {
            Ok(map) => map,
            Err(e) => {
                doc.not_produced(&format!("stability map {}", spec.scene), &e.to_string());
                continue;
            }
        };
        for (p, &kind) in map.plants.iter().enumerate() {
            let a = map.agreement(p);
            rows.push(vec![
                Cell::text(format!("`{}` ({})", spec.scene, spec.family)),
                Cell::text(plant_name(kind)),
                Cell::Text(format!("{} / {}", a.agreed, a.compared)),
                Cell::Text(format!("{} / {}", a.adjacent_agreed, a.adjacent)),
                Cell::Text(a.failed.to_string()),
            ]);
        }
        let (wrong, pass) = agreement_check(&map, 0);
        doc.check(
            &format!(
                "stability map {}: analytic outcome = prediction away from the boundary",
                spec.scene
            ),
            Basis::Theory,
            wrong,
            "cells",
            &format!(
                "0 of {} (boundary crossing the grid)",
                map.agreement(0).compared
            ),
            pass,
        );
        let file = format!("stability_{}.png", spec.scene);
        doc.figure(
            map_figure(&map, &file, spec.scene),
            &format!(
                "{} on the {n} × {n} grid: blue cells stable, red unstable, the line the predicted boundary (|z| = 1)",
                spec.family
            ),
        );
    }
    doc.table(
        &[
            "map",
            "plant",
            "agree away from the boundary",
            "agree beside it",
            "runs failed",
        ],
        &rows,
    );
    doc.paragraph(
        "Rapier's cells are reported, not checked: its contact is not the analytic plant's spring plate. There the plate is a body of its own (0.1 kg, as heavy as the quill) on a spring, pushed through a stiff, soft-constraint contact, so the sensed force carries the plate's inertial force and, in contact, the moving mass is about twice the quill's. The compliance law feeds back no force, and its boundary stays where the theory puts it. The impedance law feeds back m/M_d times the sensed force with m the quill's mass alone: with the plate's mass behind the sensor its boundary moves up to about twice the predicted M_d (on the 10 × 10 map, M_d = 0.025 to 0.035 lose the contact on rapier). The force law's delayed force feedback meets the plate's inertial force K_F m_p ẅ, which does not shrink with K: on rapier its boundary is close to K_F ≈ 0.08 m/N whatever K, so the softest plates with a large K_F, stable in theory, lose the contact there.\n",
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stability::{Cell, Outcome, Prediction};
    use std::time::Duration;

    /// A 4 × 4 map whose predicted boundary runs between rows 1 and 2 (rows 2, 3 unstable) and
    /// whose outcomes are `outcome(row, col)`.
    fn map(outcome: impl Fn(usize, usize) -> bool) -> StabilityMap {
        let axes = [
            Axis::parse("a=0:3:4").unwrap(),
            Axis::parse("b=0:3:4").unwrap(),
        ];
        let cells = (0..16)
            .map(|i| {
                let (r, c) = (i / 4, i % 4);
                Cell {
                    index: i,
                    at: (r, c),
                    values: [r as f64, c as f64],
                    prediction: Prediction {
                        margin: 0.9 + 0.1 * r as f64 - 0.05,
                        stable: r < 2,
                        sampled: true,
                    },
                    outcomes: vec![Ok(Outcome {
                        stable: outcome(r, c),
                        envelope_ratio: 0.1,
                        last_oscillation: 0.0,
                        stopped: false,
                        contact_lost: false,
                    })],
                }
            })
            .collect();
        StabilityMap {
            scene: "m.toml".into(),
            axes,
            plants: vec![PlantKind::Analytic],
            cells,
            wall_time: Duration::ZERO,
        }
    }

    #[test]
    fn the_check_passes_on_agreement_and_fails_on_a_flipped_cell_away_from_the_boundary() {
        let good = map(|r, _| r < 2);
        assert_eq!(agreement_check(&good, 0), (0.0, true));
        // Beside the boundary (rows 1 and 2) a disagreement is not counted.
        let beside = map(|r, c| if r == 2 && c == 0 { true } else { r < 2 });
        assert_eq!(agreement_check(&beside, 0), (0.0, true));
        // Row 0 is two rows from it: an outcome that differs there fails the check.
        let wrong = map(|r, c| if r == 0 && c == 3 { false } else { r < 2 });
        assert_eq!(agreement_check(&wrong, 0), (1.0, false));
        // A map whose boundary does not cross the grid proves nothing.
        let mut flat = map(|_, _| true);
        for c in &mut flat.cells {
            c.prediction.stable = true;
        }
        assert!(!agreement_check(&flat, 0).1);
        // The boundary's segments lie between rows 1 and 2, where the margin crosses 1.
        let segments = boundary::segments(&good);
        assert_eq!(segments.len(), 3);
        for s in segments {
            assert!(
                (s[0].1 - 1.5).abs() < 1e-12 && (s[1].1 - 1.5).abs() < 1e-12,
                "{s:?}"
            );
        }
    }
}
