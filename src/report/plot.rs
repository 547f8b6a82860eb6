//! Figures for the report: line and point plots drawn in memory with plotters and written as PNG.
//!
//! Text comes from DejaVu Sans embedded in the binary, so nothing is needed from the system at
//! run time. A figure is one or more panels side by side; each panel has labelled axes (units in
//! the label), its series, and optional horizontal "theory" lines.

use super::ReportError;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

const PANEL_WIDTH: u32 = 560;
const PANEL_HEIGHT: u32 = 380;
const FONT: &str = "sans-serif";

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    /// A solid line.
    Line,
    /// A dashed line.
    Dashed,
    /// Unconnected markers.
    Points,
    /// Unconnected segments: points taken in pairs.
    Segments,
}

/// One curve of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// The (x, y) points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// How the points are drawn.
    pub style: Style,
}

impl Series {
    /// A solid line through `points`.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            style: Style::Line,
        }
    }
    /// A dashed line through `points`.
    pub fn dashed(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            style: Style::Dashed,
            ..Self::line(label, points)
        }
    }
    /// Markers at `points`.
    pub fn points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            style: Style::Points,
            ..Self::line(label, points)
        }
    }
    /// One unconnected segment per pair.
    pub fn segments(label: impl Into<String>, pairs: Vec<[(f64, f64); 2]>) -> Self {
        Self {
            style: Style::Segments,
            ..Self::line(label, pairs.into_iter().flatten().collect())
        }
    }
}

/// One set of axes.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Title above the axes.
    pub title: String,
    /// Label of the x axis, with its unit.
    pub x_label: String,
    /// Label of the y axis, with its unit.
    pub y_label: String,
    /// The curves, drawn in order.
    pub series: Vec<Series>,
    /// Horizontal reference lines (label, y), drawn dashed in black: the theory's equilibria.
    pub hlines: Vec<(String, f64)>,
    /// Vertical reference lines (label, x): joint limits and the like.
    pub vlines: Vec<(String, f64)>,
    /// Same scale on both axes (drawings of the robot and its world).
    pub equal_aspect: bool,
    /// Plot |y| on a log10 scale (errors over many decades).
    pub log_y: bool,
}

impl Panel {
    /// An empty panel with its title and axis labels.
    pub fn new(title: impl Into<String>, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Self::default()
        }
    }
    /// The panel with `s` added.
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
    /// The panel with a horizontal reference line at `y`.
    pub fn hline(mut self, label: impl Into<String>, y: f64) -> Self {
        self.hlines.push((label.into(), y));
        self
    }
    /// The panel with a vertical reference line at `x`.
    pub fn vline(mut self, label: impl Into<String>, x: f64) -> Self {
        self.vlines.push((label.into(), x));
        self
    }
}

/// A PNG file of one or more panels in a row (wrapping after three).
#[derive(Debug, Clone)]
pub struct Figure {
    /// File name inside the report folder, e.g. `free_fall.png`.
    pub file: String,
    /// The panels, side by side (three to a row).
    pub panels: Vec<Panel>,
}

impl Figure {
    /// A figure written to `file` with `panels`.
    pub fn new(file: impl Into<String>, panels: Vec<Panel>) -> Self {
        Self {
            file: file.into(),
            panels,
        }
    }
}

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded font is valid TTF; a failure here would be a packaging error, seen at
        // once as missing text rather than a crash.
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            dejavu::sans_condensed::regular(),
        );
    });
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Draws `figure` and writes it to `dir/figure.file`.
pub fn render(figure: &Figure, dir: &Path) -> Result<(), ReportError> {
    let png = render_png(figure)?;
    let path = dir.join(&figure.file);
    std::fs::write(&path, png).map_err(|e| ReportError::io(&path, e))
}

/// Draws `figure` into PNG bytes.
pub fn render_png(figure: &Figure) -> Result<Vec<u8>, ReportError> {
    register_font();
    let n = figure.panels.len().max(1);
    let cols = n.min(3);
    let rows = n.div_ceil(cols);
    let (w, h) = (PANEL_WIDTH * cols as u32, PANEL_HEIGHT * rows as u32);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let fail = |e: String| ReportError::Plot(figure.file.clone(), e);
        root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
        let areas = root.split_evenly((rows, cols));
        for (panel, area) in figure.panels.iter().zip(areas.iter()) {
            draw_panel(panel, area).map_err(|e| fail(format!("{}: {e}", panel.title)))?;
        }
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    encode_png(&rgb, w, h).map_err(|e| ReportError::Plot(figure.file.clone(), e))
}

fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(rgb).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())?;
    Ok(out)
}

/// The value drawn for y: log10 |y| on a log panel, y otherwise; None for what cannot be drawn.
fn shown(panel: &Panel, y: f64) -> Option<f64> {
    if panel.log_y {
        (y.is_finite() && y != 0.0).then(|| y.abs().log10())
    } else {
        y.is_finite().then_some(y)
    }
}

/// Axis ranges covering every finite point and reference line, padded by 5 %.
fn ranges(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let mut xs = (f64::INFINITY, f64::NEG_INFINITY);
    let mut ys = (f64::INFINITY, f64::NEG_INFINITY);
    let grow = |r: &mut (f64, f64), v: f64| {
        r.0 = r.0.min(v);
        r.1 = r.1.max(v);
    };
    for s in &panel.series {
        for &(x, y) in &s.points {
            if let (true, Some(y)) = (x.is_finite(), shown(panel, y)) {
                grow(&mut xs, x);
                grow(&mut ys, y);
            }
        }
    }
    for &(_, y) in &panel.hlines {
        if let Some(y) = shown(panel, y) {
            grow(&mut ys, y);
        }
    }
    for &(_, x) in &panel.vlines {
        if x.is_finite() {
            grow(&mut xs, x);
        }
    }
    let pad = |(lo, hi): (f64, f64)| {
        if !lo.is_finite() {
            return (0.0, 1.0);
        }
        let span = (hi - lo).max(1e-9 * lo.abs().max(hi.abs())).max(1e-12);
        (lo - 0.05 * span, hi + 0.05 * span)
    };
    let (mut xr, mut yr) = (pad(xs), pad(ys));
    // Headroom above the data for the legend box, so that it hides no curve.
    let labelled = panel.series.iter().any(|s| !s.label.is_empty())
        || !panel.hlines.is_empty()
        || !panel.vlines.is_empty();
    if labelled {
        let entries = panel.series.len() + panel.hlines.len() + panel.vlines.len();
        yr.1 += (yr.1 - yr.0) * (0.12 + 0.07 * entries as f64).min(0.8);
    }
    if panel.equal_aspect {
        // Widen the narrower range so one metre is as long on both axes of the panel.
        let aspect = f64::from(PANEL_WIDTH - 90) / f64::from(PANEL_HEIGHT - 80);
        let (wx, wy) = (xr.1 - xr.0, yr.1 - yr.0);
        if wx / wy < aspect {
            let c = 0.5 * (xr.0 + xr.1);
            xr = (c - 0.5 * wy * aspect, c + 0.5 * wy * aspect);
        } else {
            let c = 0.5 * (yr.0 + yr.1);
            yr = (c - 0.5 * wx / aspect, c + 0.5 * wx / aspect);
        }
    }
    (xr, yr)
}

fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, plotters::coord::Shift>,
) -> Result<(), String> {
    let (xr, yr) = ranges(panel);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 17))
        .margin(8)
        .x_label_area_size(38)
        .y_label_area_size(62)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(|e| e.to_string())?;
    let y_label = if panel.log_y {
        format!("log10 |{}|", panel.y_label)
    } else {
        panel.y_label.clone()
    };
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(y_label)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .x_labels(6)
        .y_labels(6)
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, s) in panel.series.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter_map(|&(x, y)| Some((x, shown(panel, y)?)).filter(|_| x.is_finite()))
            .collect();
        let legend = move |(x, y): (i32, i32)| {
            PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
        };
        let drawn = match s.style {
            Style::Line => chart
                .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                .map_err(|e| e.to_string())?,
            Style::Dashed => chart
                .draw_series(DashedLineSeries::new(pts, 8, 5, color.stroke_width(2)))
                .map_err(|e| e.to_string())?,
            Style::Points => chart
                .draw_series(pts.into_iter().map(|p| Circle::new(p, 2, color.filled())))
                .map_err(|e| e.to_string())?,
            Style::Segments => chart
                .draw_series(
                    pts.chunks_exact(2)
                        .map(|pair| PathElement::new(pair.to_vec(), color.stroke_width(4))),
                )
                .map_err(|e| e.to_string())?,
        };
        if !s.label.is_empty() {
            drawn.label(s.label.as_str()).legend(legend);
        }
    }
    for (label, y) in &panel.hlines {
        let Some(y) = shown(panel, *y) else { continue };
        chart
            .draw_series(DashedLineSeries::new(
                vec![(xr.0, y), (xr.1, y)],
                6,
                4,
                BLACK.stroke_width(1),
            ))
            .map_err(|e| e.to_string())?
            .label(label.as_str())
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(1)));
    }
    for (label, x) in &panel.vlines {
        if !x.is_finite() {
            continue;
        }
        chart
            .draw_series(DashedLineSeries::new(
                vec![(*x, yr.0), (*x, yr.1)],
                3,
                3,
                RGBColor(90, 90, 90).stroke_width(1),
            ))
            .map_err(|e| e.to_string())?
            .label(label.as_str())
            .legend(|(x, y)| {
                PathElement::new(
                    vec![(x, y), (x + 18, y)],
                    RGBColor(90, 90, 90).stroke_width(1),
                )
            });
    }
    let labelled = panel.series.iter().any(|s| !s.label.is_empty());
    if labelled || !panel.hlines.is_empty() || !panel.vlines.is_empty() {
        chart
            .configure_series_labels()
            .label_font((FONT, 12))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.3))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_figure_becomes_a_png_of_the_panels_size() {
        let panel = Panel::new("sine", "t (s)", "q (rad)")
            .with(Series::line(
                "q",
                (0..50)
                    .map(|i| (i as f64 * 0.1, (i as f64 * 0.1).sin()))
                    .collect(),
            ))
            .with(Series::points(
                "nan dropped",
                vec![(0.0, f64::NAN), (1.0, 0.5)],
            ))
            .hline("theory", 0.25);
        let png = render_png(&Figure::new("t.png", vec![panel.clone(), panel])).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let decoder = png::Decoder::new(std::io::Cursor::new(png));
        let reader = decoder.read_info().unwrap();
        assert_eq!(reader.info().width, 2 * PANEL_WIDTH);
        assert_eq!(reader.info().height, PANEL_HEIGHT);
    }

    #[test]
    fn an_empty_or_constant_panel_still_has_a_range() {
        let p = Panel::new("c", "x", "y").with(Series::line("k", vec![(0.0, 1.0), (1.0, 1.0)]));
        let (_, (lo, hi)) = ranges(&p);
        assert!(lo < 1.0 && hi > 1.0);
        let (x, y) = ranges(&Panel::new("e", "x", "y"));
        assert!(x.0 < x.1 && y.0 < y.1);
    }
}
