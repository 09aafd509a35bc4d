//! Charts as SVG and PNG, drawn with `plotters`: line charts (profiles,
//! convergence, work–precision) and coloured grids (the space–time map of
//! `phi`, stability maps, the `Sc` and `Pe_sr` maps of the paper's figure 7).
//!
//! Logarithmic axes are drawn in `log10` coordinates with `1e-6`-style tick
//! labels, so every chart has one coordinate type. Text needs a TrueType
//! font: `GRANSTOKES_FONT`, else DejaVu Sans (Debian's `fonts-dejavu-core`,
//! installed by `scripts/deps.sh`).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

const FAMILY: &str = "sans-serif";
const FONT_PATHS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

/// A chart could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("chart {path}: {reason}")]
pub struct ChartError {
    pub path: String,
    pub reason: String,
}

impl From<ChartError> for crate::integration::RunError {
    fn from(e: ChartError) -> Self {
        crate::integration::RunError::Chart(e.to_string())
    }
}

/// The size of one panel, in pixels.
pub const W: u32 = 640;
pub const H: u32 = 520;

/// The distinct values of `v` (NaN once), sorted.
pub fn uniq(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for x in v {
        if !out.iter().any(|y| y == &x || (x.is_nan() && y.is_nan())) {
            out.push(x);
        }
    }
    out.sort_by(|a, b| a.total_cmp(b));
    out
}

/// A log axis for positive, geometrically spaced values spanning a factor 4 or more.
pub fn axis_for(key: &str, values: &[f64]) -> Axis {
    let geometric = values.len() > 2
        && values.iter().all(|v| *v > 0.0)
        && values[values.len() - 1] / values[0] >= 4.0
        && values.windows(3).all(|w| ((w[1] / w[0]).ln() - (w[2] / w[1]).ln()).abs() < 1e-6 * (w[1] / w[0]).ln().abs().max(1.0));
    if geometric {
        Axis::log(key)
    } else {
        Axis::lin(key)
    }
}

fn font() -> Result<(), String> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let candidates: Vec<PathBuf> = std::env::var_os("GRANSTOKES_FONT")
            .map(PathBuf::from)
            .into_iter()
            .chain(FONT_PATHS.iter().map(PathBuf::from))
            .collect();
        let path = candidates.iter().find(|p| p.is_file()).ok_or_else(|| {
            format!("no TrueType font: set GRANSTOKES_FONT or install fonts-dejavu-core (looked in {})", FONT_PATHS.join(", "))
        })?;
        let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        plotters::style::register_font(FAMILY, FontStyle::Normal, Box::leak(bytes.into_boxed_slice()))
            .map_err(|_| format!("{}: not a TrueType font", path.display()))
    })
    .clone()
}

/// One axis: label (with units), linear or logarithmic, optional fixed range
/// (in data units) and direction.
#[derive(Clone, Debug)]
pub struct Axis {
    pub label: String,
    pub log: bool,
    pub range: Option<(f64, f64)>,
    /// Draw from high to low (depth axes: the plate at the top).
    pub inverted: bool,
}

impl Axis {
    pub fn lin(label: &str) -> Axis {
        Axis { label: label.into(), log: false, range: None, inverted: false }
    }
    pub fn log(label: &str) -> Axis {
        Axis { log: true, ..Axis::lin(label) }
    }
    pub fn range(mut self, lo: f64, hi: f64) -> Axis {
        self.range = Some((lo, hi));
        self
    }
    pub fn inverted(mut self) -> Axis {
        self.inverted = true;
        self
    }
    /// Data value to drawing coordinate (`None` where a log axis has no place for it).
    fn to(&self, v: f64) -> Option<f64> {
        let t = if self.log { if v > 0.0 { v.log10() } else { f64::NAN } } else { v };
        t.is_finite().then_some(t)
    }
    /// The label of a tick at drawing coordinate `t` on an axis spanning
    /// `span` drawing units: on a log axis over two decades or more only the
    /// decades are labelled.
    fn tick(&self, t: f64, span: f64) -> String {
        if !self.log {
            return if t.abs() < 1e-9 * span.abs() { "0".into() } else { trim(t) };
        }
        if (t - t.round()).abs() < 1e-9 {
            format!("1e{}", t.round() as i64)
        } else if span.abs() >= 2.0 {
            String::new()
        } else {
            format!("{:.1e}", 10f64.powf(t))
        }
    }
    /// The drawing range, from the data (`ts`, already transformed) unless fixed.
    fn span(&self, ts: impl Iterator<Item = f64>) -> (f64, f64) {
        let (lo, hi) = match self.range {
            Some((a, b)) => (self.to(a).unwrap_or(0.0), self.to(b).unwrap_or(1.0)),
            None => {
                let (lo, hi) = ts.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| (a.min(t), b.max(t)));
                if !lo.is_finite() {
                    (0.0, 1.0)
                } else {
                    let pad = if hi > lo { 0.04 * (hi - lo) } else { 0.5 };
                    (lo - pad, hi + pad)
                }
            }
        };
        if self.inverted {
            (hi, lo)
        } else {
            (lo, hi)
        }
    }
}

fn trim(v: f64) -> String {
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e5) {
        return format!("{v:.1e}");
    }
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    Line,
    Dashed,
    /// A line with a circle at each point.
    LineMarkers,
    /// Crosses only (failures).
    Crosses,
}

/// One named series of points in data units.
#[derive(Clone, Debug)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
    /// Index into the palette; `None` for black.
    pub colour: Option<usize>,
    pub width: u32,
}

impl Series {
    pub fn new(name: &str, points: Vec<(f64, f64)>, style: Style, colour: Option<usize>) -> Series {
        Series { name: name.into(), points, style, colour, width: 2 }
    }
    pub fn width(mut self, w: u32) -> Series {
        self.width = w;
        self
    }
}

/// A line chart: one panel.
#[derive(Clone, Debug)]
pub struct LineChart {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub series: Vec<Series>,
    /// Where the legend goes (inside the plot area).
    pub legend: Corner,
}

impl LineChart {
    pub fn new(title: &str, x: Axis, y: Axis, series: Vec<Series>) -> LineChart {
        LineChart { title: title.into(), x, y, series, legend: Corner::UpperRight }
    }
    pub fn legend(mut self, at: Corner) -> LineChart {
        self.legend = at;
        self
    }
}

/// A legend position.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Corner {
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
    MiddleRight,
}

/// How the cells of a [`GridChart`] are coloured.
#[derive(Clone, Debug)]
pub enum Fill {
    /// A value per cell (row-major, `ys.len()` rows of `xs.len()`), on a
    /// colour scale with a bar; NaN cells are left white.
    Values { values: Vec<f64>, log: bool, label: String },
    /// A category per cell, with a legend of the category names.
    Categories { names: Vec<String>, index: Vec<usize> },
}

/// A coloured grid over two axes (cell centres `xs`, `ys` in data units),
/// with optional overlays.
#[derive(Clone, Debug)]
pub struct GridChart {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub fill: Fill,
    pub overlays: Vec<Series>,
}

/// A figure: panels side by side, written as `<stem>.svg` and `<stem>.png`.
pub enum Panel {
    Line(LineChart),
    Grid(GridChart),
}

const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Palette colour `k` (cycling), or black.
pub fn colour(k: Option<usize>) -> RGBColor {
    k.map_or(BLACK, |k| PALETTE[k % PALETTE.len()])
}

/// The colour of category `k` of a stability map.
fn category_colour(name: &str, k: usize) -> RGBColor {
    match name {
        "ok" => RGBColor(90, 180, 90),
        "ok, not at the steady state" => RGBColor(190, 225, 150),
        _ => [RGBColor(215, 48, 39), RGBColor(253, 174, 97), RGBColor(116, 173, 209), RGBColor(69, 117, 180), RGBColor(120, 120, 120), RGBColor(190, 110, 190)][k % 6],
    }
}

/// Writes `panels` side by side (each `width` pixels wide) as `<stem>.svg`
/// and `<stem>.png`; returns the two paths.
pub fn save(stem: &Path, panels: &[Panel], width: u32, height: u32) -> Result<Vec<PathBuf>, ChartError> {
    let err = |p: &Path, reason: String| ChartError { path: p.display().to_string(), reason };
    font().map_err(|r| err(stem, r))?;
    let size = (width * panels.len().max(1) as u32, height);
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    // Each file is drawn into a temporary one and renamed when complete:
    // a chart on disk is whole (a full disk leaves none).
    let whole = |path: &Path, draw: &dyn Fn(&Path) -> Result<(), String>| -> Result<(), ChartError> {
        crate::io::output::write_whole(path, |tmp| draw(tmp).map_err(|r| crate::integration::RunError::Chart(r))).map_err(|e| err(path, e.to_string()))
    };
    whole(&svg, &|tmp| {
        let root = SVGBackend::new(tmp, size).into_drawing_area();
        draw_all(&root, panels)?;
        root.present().map_err(s)
    })?;
    whole(&png, &|tmp| {
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        draw_all(&root, panels)?;
        root.present().map_err(s)
    })?;
    Ok(vec![svg, png])
}

fn s<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

fn draw_all<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, panels: &[Panel]) -> Result<(), String> {
    root.fill(&WHITE).map_err(s)?;
    let areas = root.split_evenly((1, panels.len().max(1)));
    for (area, p) in areas.iter().zip(panels) {
        match p {
            Panel::Line(c) => draw_line(area, c)?,
            Panel::Grid(g) => draw_grid(area, g)?,
        }
    }
    Ok(())
}

/// Splits a series into runs of drawable points (a point a log axis cannot
/// show breaks the line).
fn runs(x: &Axis, y: &Axis, pts: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![Vec::new()];
    for &(a, b) in pts {
        match (x.to(a), y.to(b)) {
            (Some(u), Some(v)) => out.last_mut().expect("non-empty").push((u, v)),
            _ => out.push(Vec::new()),
        }
    }
    out.retain(|r| !r.is_empty());
    out
}

type Frame<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The titled, labelled axes of one panel over drawing ranges `xr`, `yr`;
/// `grid` draws the light mesh lines (not under a coloured grid).
fn frame<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    x: &Axis,
    y: &Axis,
    xr: (f64, f64),
    yr: (f64, f64),
    grid: bool,
) -> Result<Frame<'a, DB>, String> {
    // A range plotters can draw: finite and of positive width (one value,
    // or none that the axis can show, still gives a labelled frame).
    let drawable = |(a, b): (f64, f64)| {
        if !(a.is_finite() && b.is_finite()) {
            (0.0, 1.0)
        } else if a == b {
            (a - 0.5, b + 0.5)
        } else {
            (a, b)
        }
    };
    let (xr, yr) = (drawable(xr), drawable(yr));
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, 20))
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(s)?;
    let (xa, ya) = (x.clone(), y.clone());
    let (xs, ys) = (xr.1 - xr.0, yr.1 - yr.0);
    let xf = move |v: &f64| xa.tick(*v, xs);
    let yf = move |v: &f64| ya.tick(*v, ys);
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x.label.as_str())
        .y_desc(y.label.as_str())
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 16))
        .light_line_style(RGBColor(235, 235, 235));
    if !grid {
        mesh.disable_mesh();
    }
    mesh.draw().map_err(s)?;
    Ok(chart)
}

fn draw_line<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, c: &LineChart) -> Result<(), String> {
    let all: Vec<(f64, f64)> = c.series.iter().flat_map(|s| runs(&c.x, &c.y, &s.points)).flatten().collect();
    let xr = c.x.span(all.iter().map(|p| p.0));
    let yr = c.y.span(all.iter().map(|p| p.1));
    let mut chart = frame(area, &c.title, &c.x, &c.y, xr, yr, true)?;
    let mut labelled = false;
    for se in &c.series {
        let col = colour(se.colour);
        let st = col.stroke_width(se.width);
        for (k, run) in runs(&c.x, &c.y, &se.points).into_iter().enumerate() {
            let drawn = match se.style {
                Style::Line => chart.draw_series(LineSeries::new(run, st)).map_err(s)?,
                Style::Dashed => chart.draw_series(DashedLineSeries::new(run, 8, 5, st)).map_err(s)?,
                Style::LineMarkers => {
                    chart.draw_series(run.iter().map(|&p| Circle::new(p, 3, col.filled()))).map_err(s)?;
                    chart.draw_series(LineSeries::new(run, st)).map_err(s)?
                }
                Style::Crosses => chart.draw_series(run.into_iter().map(|p| Cross::new(p, 6, col.stroke_width(2)))).map_err(s)?,
            };
            if k == 0 && !se.name.is_empty() {
                labelled = true;
                let style = se.style;
                drawn.label(se.name.as_str()).legend(move |(x, y)| -> DynElement<'static, DB, (i32, i32)> {
                    if style == Style::Crosses {
                        Cross::new((x + 10, y), 5, col.stroke_width(2)).into_dyn()
                    } else {
                        PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)).into_dyn()
                    }
                });
            }
        }
    }
    if labelled {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font((FAMILY, 13))
            .position(match c.legend {
                Corner::UpperRight => SeriesLabelPosition::UpperRight,
                Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
                Corner::LowerRight => SeriesLabelPosition::LowerRight,
                Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
                Corner::MiddleRight => SeriesLabelPosition::MiddleRight,
            })
            .draw()
            .map_err(s)?;
    }
    Ok(())
}

/// Cell edges in drawing coordinates from centres (midpoints; the end cells
/// as wide as their neighbours).
fn edges(axis: &Axis, centres: &[f64]) -> Vec<f64> {
    let t: Vec<f64> = centres.iter().map(|&v| axis.to(v).unwrap_or(f64::NAN)).collect();
    let n = t.len();
    if n == 1 {
        return vec![t[0] - 0.5, t[0] + 0.5];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(t[0] - 0.5 * (t[1] - t[0]));
    for k in 0..n - 1 {
        e.push(0.5 * (t[k] + t[k + 1]));
    }
    e.push(t[n - 1] + 0.5 * (t[n - 1] - t[n - 2]));
    e
}

/// Viridis at `v` on the scale `lo..hi`: ends beyond double precision's
/// range, and values outside the scale or not finite, are clamped rather
/// than handed to the colour map (which indexes its table with them).
fn viridis(v: f64, lo: f64, hi: f64) -> RGBColor {
    let t = (v / 2.0 - lo / 2.0) / (hi / 2.0 - lo / 2.0);
    ViridisRGB::get_color(if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 })
}

fn draw_grid<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, g: &GridChart) -> Result<(), String> {
    let (main, side) = area.split_horizontally(area.dim_in_pixel().0.saturating_sub(200));
    let xe = edges(&g.x, &g.xs);
    let ye = edges(&g.y, &g.ys);
    // No padding around a grid: its edges are the axes' ends.
    let tight = |e: &[f64], inv: bool| {
        let (lo, hi) = (e[0].min(e[e.len() - 1]), e[0].max(e[e.len() - 1]));
        if inv {
            (hi, lo)
        } else {
            (lo, hi)
        }
    };
    let (xr, yr) = (tight(&xe, g.x.inverted), tight(&ye, g.y.inverted));
    let mut chart = frame(&main, &g.title, &g.x, &g.y, xr, yr, false)?;
    let (nx, ny) = (g.xs.len(), g.ys.len());
    let scale = match &g.fill {
        Fill::Values { values, log, .. } => {
            let t: Vec<f64> = values.iter().map(|&v| if *log { if v > 0.0 { v.log10() } else { f64::NAN } } else { v }).collect();
            let (lo, hi) = t.iter().filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
            Some((t, lo, if hi > lo { hi } else { lo + 1.0 }))
        }
        Fill::Categories { .. } => None,
    };
    let mut cells = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let col = match (&g.fill, &scale) {
                (Fill::Values { .. }, Some((t, lo, hi))) => {
                    let v = t[j * nx + i];
                    if !v.is_finite() {
                        continue;
                    }
                    viridis(v, *lo, *hi)
                }
                (Fill::Categories { names, index }, _) => {
                    let k = index[j * nx + i];
                    category_colour(&names[k], k)
                }
                _ => continue,
            };
            cells.push(Rectangle::new([(xe[i], ye[j]), (xe[i + 1], ye[j + 1])], col.filled()));
        }
    }
    chart.draw_series(cells).map_err(s)?;
    for se in &g.overlays {
        let col = colour(se.colour);
        for run in runs(&g.x, &g.y, &se.points) {
            match se.style {
                Style::Dashed => chart.draw_series(DashedLineSeries::new(run, 8, 5, col.stroke_width(se.width))).map_err(s)?,
                Style::Crosses => chart.draw_series(run.into_iter().map(|p| Cross::new(p, 6, col.stroke_width(se.width)))).map_err(s)?,
                _ => chart.draw_series(LineSeries::new(run, col.stroke_width(se.width))).map_err(s)?,
            };
        }
    }
    // The side: a colour bar or the categories, then the overlays' names.
    let side = side.margin(60, 60, 8, 8);
    let mut y = 0i32;
    match (&g.fill, &scale) {
        (Fill::Values { label, log, .. }, Some((_, lo, hi))) => {
            let (_, h) = side.dim_in_pixel();
            let bar_h = (h as i32 - 40).max(40);
            side.draw(&Text::new(label.clone(), (0, 0), (FAMILY, 14))).map_err(s)?;
            for k in 0..bar_h {
                let v = hi - (hi - lo) * k as f64 / bar_h as f64;
                let c = viridis(v, *lo, *hi);
                side.draw(&Rectangle::new([(0, 22 + k), (22, 23 + k)], c.filled())).map_err(s)?;
            }
            for q in 0..=4 {
                let v = hi - (hi - lo) * q as f64 / 4.0;
                let txt = if *log { format!("{:.2e}", 10f64.powf(v)) } else { trim(v) };
                side.draw(&Text::new(txt, (28, 16 + q * bar_h / 4), (FAMILY, 13))).map_err(s)?;
            }
            y = 22 + bar_h + 10;
        }
        (Fill::Categories { names, index }, _) => {
            for (k, name) in names.iter().enumerate() {
                if !index.contains(&k) {
                    continue;
                }
                side.draw(&Rectangle::new([(0, y), (16, y + 16)], category_colour(name, k).filled())).map_err(s)?;
                side.draw(&Text::new(name.clone(), (22, y + 2), (FAMILY, 13))).map_err(s)?;
                y += 24;
            }
        }
        _ => {}
    }
    for se in g.overlays.iter().filter(|o| !o.name.is_empty()) {
        y += 8;
        side.draw(&PathElement::new(vec![(0, y + 8), (16, y + 8)], colour(se.colour).stroke_width(2))).map_err(s)?;
        side.draw(&Text::new(se.name.clone(), (22, y + 2), (FAMILY, 12))).map_err(s)?;
        y += 20;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_ticks_read_as_powers_of_ten() {
        let a = Axis::log("x");
        assert_eq!(a.tick(-6.0, 5.0), "1e-6");
        assert_eq!(a.tick(2.0, 5.0), "1e2");
        assert_eq!(a.tick(2.5, 5.0), "");
        assert_eq!(a.tick(2.5, 1.0), "3.2e2");
        assert_eq!(Axis::lin("x").tick(0.25, 1.0), "0.25");
        assert_eq!(Axis::lin("x").tick(1.4e-17, 0.2), "0");
        assert_eq!(a.to(0.0), None);
    }

    #[test]
    fn colours_of_extreme_values_are_clamped() {
        let mid = viridis(0.5, 0.0, 1.0);
        for (v, lo, hi) in [(f64::INFINITY, 0.0, 1.0), (f64::NAN, 0.0, 1.0), (1e308, -1e308, 1e308), (0.0, f64::INFINITY, f64::INFINITY), (2.0, 0.0, 1.0)] {
            let _ = viridis(v, lo, hi);
        }
        assert_eq!(viridis(-5.0, 0.0, 1.0), viridis(0.0, 0.0, 1.0));
        assert_ne!(mid, viridis(1.0, 0.0, 1.0));
    }

    #[test]
    fn edges_bracket_the_centres() {
        let e = edges(&Axis::lin("x"), &[1.0, 2.0, 4.0]);
        assert_eq!(e, vec![0.5, 1.5, 3.0, 5.0]);
    }
}
