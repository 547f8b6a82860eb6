//! Stability maps in the report, and the map's figure that `armlab stability` writes: each cell
//! a marker coloured by the engine's outcome, the theory's boundary (the margin's level set)
//! drawn over.

use super::plot::{render_png, Figure, Panel, Series};
use super::ReportError;
use crate::stability::{boundary, plant_name, StabilityMap};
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
