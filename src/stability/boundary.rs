//! The predicted boundary drawn over a map: the level set of the margin (|z| = 1 sampled, Re s = 0
//! continuous) through the grid of cell values, by marching squares with linear interpolation
//! along each edge.

use super::StabilityMap;

/// One straight piece of the boundary, in the two keys' units.
pub type Segment = [(f64, f64); 2];

/// Where the margin crosses `level` between two grid points, if it does.
fn crossing(p: (f64, f64), mp: f64, q: (f64, f64), mq: f64, level: f64) -> Option<(f64, f64)> {
    let (a, b) = (mp - level, mq - level);
    if !(a.is_finite() && b.is_finite()) || (a < 0.0) == (b < 0.0) {
        return None;
    }
    let s = a / (a - b);
    Some((p.0 + s * (q.0 - p.0), p.1 + s * (q.1 - p.1)))
}

/// The boundary's segments, (x, y) = (second key, first key) so that the first key is the
/// vertical axis of the figure, as its rows are.
pub fn segments(map: &StabilityMap) -> Vec<Segment> {
    let (nr, nc) = (map.axes[0].count, map.axes[1].count);
    let mut out = Vec::new();
    for r in 0..nr.saturating_sub(1) {
        for c in 0..nc.saturating_sub(1) {
            // The square's corners in order around it.
            let corners = [(r, c), (r, c + 1), (r + 1, c + 1), (r + 1, c)];
            let mut at = Vec::with_capacity(4);
            for &(cr, cc) in &corners {
                let Some(cell) = map.cell_at((cr, cc)) else {
                    break;
                };
                at.push((
                    (map.axes[1].value(cc), map.axes[0].value(cr)),
                    cell.prediction.margin,
                    cell.prediction.boundary_level(),
                ));
            }
            if at.len() < 4 {
                continue;
            }
            let level = at[0].2;
            let points: Vec<(f64, f64)> = (0..4)
                .filter_map(|e| {
                    let (p, q) = (at[e], at[(e + 1) % 4]);
                    crossing(p.0, p.1, q.0, q.1, level)
                })
                .collect();
            // Two crossings: one piece; four (a saddle): two, paired around the square.
            for pair in points.chunks_exact(2) {
                out.push([pair[0], pair[1]]);
            }
        }
    }
    out
}
