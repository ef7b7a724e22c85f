//! PNG plots of a recorded trace, drawn with `plotters` on its bitmap backend.
//!
//! Text is rendered with the DejaVu Sans font bundled in `assets/fonts/` and compiled into the
//! binary, so plotting never depends on the fonts installed on the machine (CI images usually have
//! none) and the same trace gives the same pixels everywhere.

use std::collections::HashMap;
use std::fmt;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, register_font};

use crate::record::Trace;
use crate::shift::PhaseInterval;

/// The bundled font; `register_font` wants `'static` bytes, which `include_bytes!` gives for free.
const FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// Family name every text style below asks for; the bundled font is registered under it.
const FONT: &str = "sans-serif";

const WIDTH: u32 = 1200;
const HEIGHT: u32 = 700;
/// Width of the strip right of the plot that holds the legend. Keeping the legend outside the
/// plotting area means it can never hide a torque dip or a speed crossing.
const LEGEND_WIDTH: u32 = 240;
/// Time shown either side of the shift in the zoomed plots, s.
const SHIFT_MARGIN_S: f64 = 0.5;
/// Most tick labels on an x axis and on a y axis.
const X_TICKS: usize = 12;
const Y_TICKS: usize = 8;
/// Fraction of the data span added above and below the data on the y axis.
const Y_MARGIN: f64 = 0.05;

// Even sizes only: plotters truncates size / 2 when it places a glyph, and with odd sizes that
// lifts small glyphs like '.' a pixel above the baseline of their neighbours.
const TITLE_SIZE: u32 = 26;
const TICK_LABEL_SIZE: u32 = 16;
const AXIS_DESC_SIZE: u32 = 18;
const LEGEND_TEXT_SIZE: u32 = 16;
const LEGEND_ROW_PX: i32 = 26;

/// Saturated colours for the data lines (the "tab10" set): easy to tell apart, and dark enough to
/// stand out against the light phase shading.
const LINE_COLOURS: [RGBColor; 10] = [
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

/// Light fills for the phase intervals: pale enough that every line colour stays readable on top.
const SHADE_COLOURS: [RGBColor; 8] = [
    RGBColor(222, 235, 247),
    RGBColor(254, 230, 206),
    RGBColor(229, 245, 224),
    RGBColor(239, 237, 245),
    RGBColor(253, 224, 221),
    RGBColor(255, 247, 188),
    RGBColor(224, 243, 248),
    RGBColor(240, 240, 240),
];

/// Error while drawing or writing a plot.
#[derive(Debug)]
pub struct PlotError(pub String);

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "plot error: {}", self.0)
    }
}

impl std::error::Error for PlotError {}

/// One line of a chart: `y[i]` drawn over `x[i]`. Points where either value is NaN or infinite are
/// left out and break the line, so a gap in the data shows as a gap rather than a spike.
#[derive(Debug, Clone)]
pub struct Series<'a> {
    /// Name shown in the legend.
    pub label: String,
    /// Abscissae, usually the trace's time column.
    pub x: &'a [f64],
    /// Ordinates; pairs beyond the shorter of `x` and `y` are ignored.
    pub y: &'a [f64],
    /// Drawn as dots (a scatter of cases) instead of a line.
    pub dots: bool,
    /// Index into the line palette (taken modulo its length), so that one run or one element
    /// keeps its colour from figure to figure; `None`: the figure's next colour in order.
    pub colour: Option<usize>,
    /// Drawn dashed: a reference or a command beside the line of its actual value.
    pub dashed: bool,
    /// Radius of the dots of a scatter, px.
    pub radius_px: u32,
}

impl<'a> Series<'a> {
    /// A solid line in the figure's next colour.
    pub fn line(label: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            dots: false,
            colour: None,
            dashed: false,
            radius_px: 3,
        }
    }

    /// A scatter of dots in the figure's next colour.
    pub fn dots(label: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Series {
            dots: true,
            ..Series::line(label, x, y)
        }
    }

    /// The same series in palette colour `index`.
    pub fn with_colour(mut self, index: usize) -> Self {
        self.colour = Some(index);
        self
    }

    /// The same scatter with dots of radius `px`.
    pub fn with_radius(mut self, px: u32) -> Self {
        self.radius_px = px;
        self
    }

    /// The same series drawn dashed.
    pub fn with_dashes(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// The colour of palette entry `index` (modulo the palette's ten colours), as RGB.
pub fn palette_colour(index: usize) -> (u8, u8, u8) {
    let RGBColor(r, g, b) = LINE_COLOURS[index % LINE_COLOURS.len()];
    (r, g, b)
}

/// A vertical line across every panel of a figure at one instant (a shift command, a network
/// event), named in the legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// When, s (on the figure's x axis).
    pub time_s: f64,
    /// Name in the legend.
    pub label: String,
    /// Line colour, RGB.
    pub colour: (u8, u8, u8),
    /// Drawn dashed.
    pub dashed: bool,
}

/// A figure of stacked panels over one shared x axis, drawn by [`Figure::draw`] as a PNG and an
/// SVG of the same content.
#[derive(Debug, Clone, Default)]
pub struct Figure<'a> {
    /// Title above the panels.
    pub title: String,
    /// Name of the shared x axis, with its unit.
    pub x_label: String,
    /// The panels from top to bottom: each its y-axis name (with unit) and its series.
    pub panels: Vec<(String, Vec<Series<'a>>)>,
    /// Intervals shaded behind the lines of every panel and named in the legend.
    pub shaded: Vec<PhaseInterval>,
    /// Instants marked across every panel.
    pub markers: Vec<Marker>,
    /// Text written at the top of the first panel, centred on its x value (a gear's name over
    /// the time spent in it).
    pub notes: Vec<(f64, String)>,
    /// The x range shown; `None`: the range of the finite data.
    pub window: Option<(f64, f64)>,
}

impl Figure<'_> {
    /// Draws the figure into the PNG file `png` and the SVG file beside it (the same name ending
    /// in `.svg`), both written through the folder's temporary files; returns the two paths.
    /// Writes nothing and returns no path when no series has a finite point in the window.
    pub fn draw(&self, png: &Path) -> Result<Vec<PathBuf>, PlotError> {
        let panels: Vec<Panel> = self
            .panels
            .iter()
            .map(|(y_label, series)| Panel {
                y_label,
                series: series.clone(),
                y_range: None,
            })
            .collect();
        let spec = FigureSpec {
            title: &self.title,
            x_label: &self.x_label,
            panels: &panels,
            shaded: &self.shaded,
            markers: &self.markers,
            notes: &self.notes,
        };
        draw_figure(png, &spec, self.window)
    }
}

/// Writes the standard plots of a run into `dir` (created if missing) and returns the paths written.
///
/// What is drawn depends on the trace's columns:
/// - `output_torque_Nm`: `output_torque.png` (zoomed on the shift) and `output_torque_full.png`;
/// - `engine_speed_rpm`, `turbine_speed_rpm`, `output_speed_rpm`: `speeds.png` (zoomed);
/// - `accel_m_s2` and `jerk_m_s3`: `accel_jerk.png`, two stacked panels (zoomed);
/// - every column ending in `_speed_rad_s`: `member_speeds.png` (whole run).
///
/// Every PNG has an SVG of the same figure beside it (`output_torque.svg`, ...).
///
/// The zoom spans the phase intervals plus 0.5 s on each side. Intervals that start
/// at the first sample or run to the last one are the steady gears before and after the shift, so
/// they are shaded but do not widen the zoom (unless nothing else is left). Without intervals the
/// whole run is shown. A trace without rows, and plots whose columns hold no finite value, produce
/// no file.
pub fn write_run_plots(
    trace: &Trace,
    phases: &[PhaseInterval],
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    // `Trace::time()` indexes column 0, which a default-constructed trace does not have; asking by
    // name keeps an empty trace from panicking.
    let Some(time) = trace.column("time_s") else {
        return Ok(Vec::new());
    };
    let Some((t_min, t_max)) = finite_range(time.iter().copied()) else {
        return Ok(Vec::new());
    };
    std::fs::create_dir_all(dir)
        .map_err(|e| PlotError(format!("cannot create {}: {e}", dir.display())))?;

    let full = widen((t_min, t_max));
    let zoom = shift_window(time, (t_min, t_max), phases).unwrap_or(full);
    let mut written = Vec::new();
    let series = |label: &str, column| line(label, time, column);

    if let Some(torque) = trace.column("output_torque_Nm") {
        let lines = vec![series("output-shaft torque", torque)];
        let panels = [Panel {
            y_label: "output-shaft torque, N·m",
            series: lines,
            y_range: None,
        }];
        for (file, title, window) in [
            (
                "output_torque.png",
                "Output-shaft torque during the shift",
                zoom,
            ),
            (
                "output_torque_full.png",
                "Output-shaft torque, whole run",
                full,
            ),
        ] {
            let spec = FigureSpec::new(title, "time, s", &panels, phases);
            written.extend(draw_figure(&dir.join(file), &spec, Some(window))?);
        }
    }

    if let (Some(engine), Some(turbine), Some(output)) = (
        trace.column("engine_speed_rpm"),
        trace.column("turbine_speed_rpm"),
        trace.column("output_speed_rpm"),
    ) {
        let lines = vec![
            series("engine", engine),
            series("turbine", turbine),
            series("output shaft", output),
        ];
        let panels = [Panel {
            y_label: "speed, rpm",
            series: lines,
            y_range: None,
        }];
        let path = dir.join("speeds.png");
        let title = "Engine, turbine and output-shaft speeds";
        let spec = FigureSpec::new(title, "time, s", &panels, phases);
        written.extend(draw_figure(&path, &spec, Some(zoom))?);
    }

    if let (Some(accel), Some(jerk)) = (trace.column("accel_m_s2"), trace.column("jerk_m_s3")) {
        let panels = [
            Panel {
                y_label: "acceleration, m/s²",
                series: vec![series("acceleration", accel)],
                y_range: None,
            },
            Panel {
                y_label: "jerk, m/s³",
                series: vec![series("jerk", jerk)],
                y_range: None,
            },
        ];
        let path = dir.join("accel_jerk.png");
        let title = "Vehicle acceleration and jerk";
        let spec = FigureSpec::new(title, "time, s", &panels, phases);
        written.extend(draw_figure(&path, &spec, Some(zoom))?);
    }

    let members: Vec<Series<'_>> = trace
        .names()
        .iter()
        .filter_map(|name| {
            let member = name.strip_suffix("_speed_rad_s")?;
            Some(series(member, trace.column(name)?))
        })
        .collect();
    if !members.is_empty() {
        let panels = [Panel {
            y_label: "angular speed, rad/s",
            series: members,
            y_range: None,
        }];
        let path = dir.join("member_speeds.png");
        let title = "Angular speeds of the transmission members";
        let spec = FigureSpec::new(title, "time, s", &panels, phases);
        written.extend(draw_figure(&path, &spec, Some(full))?);
    }

    Ok(written)
}

/// Draws one line chart into the PNG file `path` and its SVG beside it: several series over a
/// shared x axis, with the intervals in `shaded` filled in light colours behind the lines and
/// named in the legend; returns the two files.
///
/// The x range covers the finite data of all series; the y range the finite data plus 5 % either
/// side. Fails when no series holds a single finite point, since there is nothing to scale to.
pub fn line_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    shaded: &[PhaseInterval],
) -> Result<Vec<PathBuf>, PlotError> {
    let panels = [Panel {
        y_label,
        series: series.to_vec(),
        y_range: None,
    }];
    draw_required(
        path,
        &FigureSpec::new(title, x_label, &panels, shaded),
        None,
    )
}

/// Draws a figure of stacked panels sharing one x axis into the PNG file `path` and its SVG
/// beside it; each panel is its y-axis name and its series. Returns the two files; fails when no
/// series holds a finite point.
pub fn panel_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    panels: &[(&str, Vec<Series>)],
) -> Result<Vec<PathBuf>, PlotError> {
    let panels: Vec<Panel> = panels
        .iter()
        .map(|(y_label, series)| Panel {
            y_label,
            series: series.clone(),
            y_range: None,
        })
        .collect();
    draw_required(path, &FigureSpec::new(title, x_label, &panels, &[]), None)
}

/// Draws one chart over the fixed ranges `x_range` and `y_range` into the PNG file `path` and
/// its SVG beside it (points outside are not drawn): a scatter framed on the part of the plane
/// that matters. Returns the two files; fails when no series has a finite point in `x_range`.
pub fn framed_chart(
    path: &Path,
    title: &str,
    (x_label, y_label): (&str, &str),
    series: &[Series],
    x_range: (f64, f64),
    y_range: (f64, f64),
) -> Result<Vec<PathBuf>, PlotError> {
    let (y_lo, y_hi) = y_range;
    let inside: Vec<Vec<(f64, f64)>> = series
        .iter()
        .map(|s| {
            points(s)
                .flatten()
                .filter(|&(_, y)| y >= y_lo && y <= y_hi)
                .collect()
        })
        .collect();
    let columns: Vec<(Vec<f64>, Vec<f64>)> =
        inside.iter().map(|p| p.iter().copied().unzip()).collect();
    let clipped: Vec<Series> = series
        .iter()
        .zip(&columns)
        .map(|(s, (x, y))| Series { x, y, ..s.clone() })
        .collect();
    let panels = [Panel {
        y_label,
        series: clipped,
        y_range: Some(y_range),
    }];
    let spec = FigureSpec::new(title, x_label, &panels, &[]);
    draw_required(path, &spec, Some(widen(x_range)))
}

/// [`draw_figure`] for a figure that must be drawn: no finite point to plot is an error.
fn draw_required(
    path: &Path,
    spec: &FigureSpec,
    window: Option<(f64, f64)>,
) -> Result<Vec<PathBuf>, PlotError> {
    let written = draw_figure(path, spec, window)?;
    if written.is_empty() {
        return Err(PlotError(format!(
            "{}: no finite data points to plot",
            path.display()
        )));
    }
    Ok(written)
}

/// One chart of a figure; figures with several panels stack them vertically over the same x range.
struct Panel<'a> {
    y_label: &'a str,
    series: Vec<Series<'a>>,
    /// Fixed y range; `None`: the finite data in the window plus a margin.
    y_range: Option<(f64, f64)>,
}

/// Finite `(x, y)` pairs of a series, in order, with `None` where a non-finite value breaks the line.
fn points<'a>(s: &'a Series<'a>) -> impl Iterator<Item = Option<(f64, f64)>> + 'a {
    s.x.iter()
        .zip(s.y)
        .map(|(&x, &y)| (x.is_finite() && y.is_finite()).then_some((x, y)))
}

/// Smallest and largest finite value, if there is one.
fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Gives a degenerate range (a constant column, a single sample) a non-zero span centred on the
/// value, because plotters cannot map a zero-width range to pixels.
fn widen((lo, hi): (f64, f64)) -> (f64, f64) {
    let span = hi - lo;
    // Below this relative span the tick labels would all print the same number.
    if span > 1e-9 * lo.abs().max(hi.abs()) && span > f64::MIN_POSITIVE {
        return (lo, hi);
    }
    let half = (0.05 * lo.abs()).max(0.5);
    (lo - half, hi + half)
}

/// The x window of the zoomed plots: from [`SHIFT_MARGIN_S`] before the first interval to the same
/// after the last, clipped to the recorded time. `None` when there is no usable interval.
fn shift_window(
    time: &[f64],
    (t_min, t_max): (f64, f64),
    phases: &[PhaseInterval],
) -> Option<(f64, f64)> {
    let valid: Vec<&PhaseInterval> = phases
        .iter()
        .filter(|p| p.start_s.is_finite() && p.end_s.is_finite() && p.end_s >= p.start_s)
        .collect();
    // One and a half mean sample periods: an interval recorded from the first sample (or to the
    // last) counts as touching the end of the run even if it was logged one tick off.
    let tolerance = 1.5 * (t_max - t_min) / (time.len().max(2) - 1) as f64;
    let inner: Vec<&PhaseInterval> = valid
        .iter()
        .copied()
        .filter(|p| p.start_s > t_min + tolerance && p.end_s < t_max - tolerance)
        .collect();
    let chosen = if inner.is_empty() { &valid } else { &inner };
    let start = chosen
        .iter()
        .map(|p| p.start_s)
        .fold(f64::INFINITY, f64::min);
    let end = chosen
        .iter()
        .map(|p| p.end_s)
        .fold(f64::NEG_INFINITY, f64::max);
    let lo = (start - SHIFT_MARGIN_S).max(t_min);
    let hi = (end + SHIFT_MARGIN_S).min(t_max);
    (lo < hi).then_some((lo, hi))
}

/// A [`Series`] over `x`; a plain function because a closure cannot name the borrowed lifetime.
fn line<'a>(label: &str, x: &'a [f64], y: &'a [f64]) -> Series<'a> {
    Series::line(label, x, y)
}

/// The tick values plotters draws on an axis over `lo..hi` with at most `ticks` labels: the same
/// call its mesh makes, so the labels below are computed for exactly these values.
fn tick_values(lo: f64, hi: f64, ticks: usize) -> Vec<f64> {
    RangedCoordf64::from(lo..hi).key_points(ticks)
}

/// Decimals the labels of the tick values `ticks` need: the fewest (at most 6) at which every
/// label reads back as its tick to within a millionth of the smallest gap between ticks, so that
/// neighbours are told apart and none is rounded to a wrong value (0.5 never prints as "0" or "1").
/// Integer steps (rpm, N·m) get none.
fn decimals_for(ticks: &[f64]) -> usize {
    let gap = ticks
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|g| *g > 0.0)
        .fold(f64::INFINITY, f64::min);
    let tolerance = if gap.is_finite() { 1e-6 * gap } else { 0.0 };
    (0..=6)
        .find(|&d| {
            ticks.iter().all(|&v| {
                let text = format!("{v:.d$}");
                text.parse::<f64>()
                    .is_ok_and(|back| (back - v).abs() <= tolerance.max(1e-12 * v.abs()))
            })
        })
        .unwrap_or(6)
}

/// The label text of every tick plotters draws over `lo..hi` with at most `ticks` labels, in
/// order: each value with the decimals of [`decimals_for`].
#[cfg(test)]
fn tick_labels(lo: f64, hi: f64, ticks: usize) -> Vec<String> {
    let values = tick_values(lo, hi, ticks);
    let d = decimals_for(&values);
    values.iter().map(|&v| format_tick(v, d)).collect()
}

/// A tick value with `decimals` decimals, without the "-0" that rounding a tiny negative gives.
fn format_tick(value: f64, decimals: usize) -> String {
    let text = format!("{value:.decimals$}");
    if text.starts_with('-') && text[1..].chars().all(|c| c == '0' || c == '.') {
        text[1..].to_string()
    } else {
        text
    }
}

/// Wraps a plotters error with the file it was drawing.
fn fail(path: &Path, e: impl fmt::Display) -> PlotError {
    PlotError(format!("{}: {e}", path.display()))
}

/// Registers the bundled font with plotters once per process; later calls return the first result.
fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            register_font(FONT, FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "the bundled DejaVuSans.ttf is not a valid font".to_string())
        })
        .clone()
        .map_err(PlotError)
}

/// Fill colour of each distinct phase name, in order of first appearance in `phases`, so one phase
/// has the same colour in every figure of a run.
fn phase_colours(phases: &[PhaseInterval]) -> Vec<(&str, RGBColor)> {
    let mut colours: Vec<(&str, RGBColor)> = Vec::new();
    for p in phases {
        if !colours.iter().any(|(name, _)| *name == p.name) {
            colours.push((&p.name, SHADE_COLOURS[colours.len() % SHADE_COLOURS.len()]));
        }
    }
    colours
}

/// What a figure shows, borrowed from the caller ([`Figure`] owns the same).
struct FigureSpec<'a> {
    title: &'a str,
    x_label: &'a str,
    panels: &'a [Panel<'a>],
    shaded: &'a [PhaseInterval],
    markers: &'a [Marker],
    notes: &'a [(f64, String)],
}

impl<'a> FigureSpec<'a> {
    /// A figure without markers or notes.
    fn new(
        title: &'a str,
        x_label: &'a str,
        panels: &'a [Panel<'a>],
        shaded: &'a [PhaseInterval],
    ) -> Self {
        FigureSpec {
            title,
            x_label,
            panels,
            shaded,
            markers: &[],
            notes: &[],
        }
    }
}

/// How text is put down: the bitmap lays glyphs out one by one with the font's bearings (see
/// [`FontMetrics`]); an SVG gets each string whole and leaves the layout to its viewer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TextLayout {
    Glyphs,
    Whole,
}

/// The SVG file beside the PNG file `png`.
pub fn svg_path(png: &Path) -> PathBuf {
    png.with_extension("svg")
}

/// Draws a figure of stacked panels into the PNG file `path` and the SVG beside it. `window`
/// fixes the x range (else it follows the data). Returns the files written: none, without
/// touching either file, when no panel has a finite point in range.
fn draw_figure(
    path: &Path,
    spec: &FigureSpec,
    window: Option<(f64, f64)>,
) -> Result<Vec<PathBuf>, PlotError> {
    let all_points = || {
        spec.panels
            .iter()
            .flat_map(|p| &p.series)
            .flat_map(points)
            .flatten()
    };
    let (x_lo, x_hi) = match window {
        Some(w) => w,
        None => match finite_range(all_points().map(|(x, _)| x)) {
            Some(range) => widen(range),
            None => return Ok(Vec::new()),
        },
    };
    let in_window = |x: f64| x >= x_lo && x <= x_hi;
    if !all_points().any(|(x, _)| in_window(x)) {
        return Ok(Vec::new());
    }
    ensure_font()?;
    // Both are drawn in memory and written through the folder's temporary files: plotters' own
    // writers would open `path` as it is, through a link planted there.
    let mut pixels = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (WIDTH, HEIGHT)).into_drawing_area();
        draw_panels(&root, path, spec, (x_lo, x_hi), TextLayout::Glyphs)?;
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        draw_panels(&root, path, spec, (x_lo, x_hi), TextLayout::Whole)?;
    }
    write_png(path, &pixels).map_err(|e| fail(path, e))?;
    let svg_file = svg_path(path);
    super::files::write_atomically(&svg_file, |w| w.write_all(svg.as_bytes()))
        .map_err(|e| fail(&svg_file, e))?;
    Ok(vec![path.to_path_buf(), svg_file])
}

/// Encodes RGB `pixels` of `WIDTH` × `HEIGHT` as the PNG file `path`.
fn write_png(path: &Path, pixels: &[u8]) -> std::io::Result<()> {
    use image::ImageEncoder;
    super::files::write_atomically(path, |w| {
        image::codecs::png::PngEncoder::new(w)
            .write_image(pixels, WIDTH, HEIGHT, image::ColorType::Rgb8)
            .map_err(std::io::Error::other)
    })
}

/// At most this many points per pixel column of a line are drawn: the first, the lowest, the
/// highest and the last, which keeps the line's envelope and its ends while a 30 s trace at 1 ms
/// no longer puts 30 000 points per line into an SVG.
fn thin(run: &[(f64, f64)], (x_lo, x_hi): (f64, f64), columns: u32) -> Vec<(f64, f64)> {
    if run.len() <= 4 * columns as usize {
        return run.to_vec();
    }
    let per_column = f64::from(columns) / (x_hi - x_lo);
    let column_of = |x: f64| ((x - x_lo) * per_column).floor() as i64;
    let mut out = Vec::with_capacity(4 * columns as usize + 2);
    let mut start = 0;
    while start < run.len() {
        let column = column_of(run[start].0);
        let mut end = start + 1;
        while end < run.len() && column_of(run[end].0) == column {
            end += 1;
        }
        let bucket = &run[start..end];
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in bucket.iter().enumerate() {
            if p.1 < bucket[lo].1 {
                lo = i;
            }
            if p.1 > bucket[hi].1 {
                hi = i;
            }
        }
        let mut keep = [0, lo.min(hi), lo.max(hi), bucket.len() - 1];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(bucket[k]);
                last = k;
            }
        }
        start = end;
    }
    out
}

/// Draws the figure `spec` over the x range `(x_lo, x_hi)` onto `root`; `path` names the file
/// in errors.
fn draw_panels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    path: &Path,
    spec: &FigureSpec,
    (x_lo, x_hi): (f64, f64),
    layout: TextLayout,
) -> Result<(), PlotError> {
    let panels = spec.panels;
    let in_window = |x: f64| x >= x_lo && x <= x_hi;
    root.fill(&WHITE).map_err(|e| fail(path, e))?;
    // The title is laid out by `draw_label` (see `FontMetrics` for why not `titled`).
    draw_label(
        root,
        spec.title,
        ((WIDTH / 2) as i32, 24),
        TITLE_SIZE,
        HPos::Center,
        false,
        &BLACK,
        layout,
    )
    .map_err(|e| fail(path, e))?;
    let body = root.margin(48, 0, 0, 0);
    let (plot_area, legend_area) = body.split_horizontally(WIDTH - LEGEND_WIDTH);
    let panel_areas = plot_area.split_evenly((panels.len().max(1), 1));

    let colours = phase_colours(spec.shaded);
    let colour_of = |name: &str| {
        colours
            .iter()
            .find(|(n, _)| *n == name)
            .map_or(SHADE_COLOURS[0], |(_, c)| *c)
    };
    // Only intervals that overlap the window, clipped to it: a rectangle reaching past the axes
    // would be drawn over the tick labels.
    let visible: Vec<(&PhaseInterval, f64, f64)> = spec
        .shaded
        .iter()
        .filter(|p| p.start_s.is_finite() && p.end_s.is_finite())
        .filter_map(|p| {
            let (s, e) = (p.start_s.max(x_lo), p.end_s.min(x_hi));
            (s < e).then_some((p, s, e))
        })
        .collect();
    let markers: Vec<&Marker> = spec
        .markers
        .iter()
        .filter(|m| m.time_s.is_finite() && in_window(m.time_s))
        .collect();

    let mut legend: Vec<LegendEntry> = Vec::new();
    let mut line_index = 0;
    // Panels that show the same runs (the same labels in the same order) give each run one
    // colour in every panel and one legend entry.
    let labels = |p: &Panel| p.series.iter().map(|s| s.label.clone()).collect::<Vec<_>>();
    let same_runs = panels.len() > 1 && panels.iter().all(|p| labels(p) == labels(&panels[0]));
    for (i, (panel, area)) in panels.iter().zip(&panel_areas).enumerate() {
        if same_runs {
            line_index = 0;
        }
        let in_legend = !same_runs || i == 0;
        let bottom = i + 1 == panels.len();
        let y_range = finite_range(
            panel
                .series
                .iter()
                .flat_map(points)
                .flatten()
                .filter(|&(x, _)| in_window(x))
                .map(|(_, y)| y),
        );
        let has_data = y_range.is_some();
        let y_range = y_range.map_or((-1.0, 1.0), widen);
        let margin = Y_MARGIN * (y_range.1 - y_range.0);
        let (y_range, margin) = match panel.y_range {
            Some(fixed) => (widen(fixed), 0.0),
            None => (y_range, margin),
        };
        // The first panel keeps a strip at its top free for the notes.
        let top_room = if i == 0 && !spec.notes.is_empty() {
            0.12
        } else {
            0.0
        };
        let (y_lo, y_hi) = (
            y_range.0 - margin,
            y_range.1 + margin + top_room * (y_range.1 - y_range.0),
        );

        let mut chart = ChartBuilder::on(area)
            .margin_top(10)
            .margin_right(15)
            .margin_left(10)
            .margin_bottom(if bottom { 5 } else { 0 })
            .x_label_area_size(if bottom { 55 } else { 30 })
            .y_label_area_size(95)
            .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
            .map_err(|e| fail(path, e))?;

        // Shading before the mesh and the lines, so grid lines and data stay visible on top of it.
        chart
            .draw_series(visible.iter().map(|&(p, s, e)| {
                Rectangle::new([(s, y_lo), (e, y_hi)], colour_of(&p.name).filled())
            }))
            .map_err(|e| fail(path, e))?;
        // Plotters prints every f64 tick with a decimal point ("900.0"); give the labels just the
        // decimals their ticks need instead.
        let x_decimals = decimals_for(&tick_values(x_lo, x_hi, X_TICKS));
        let y_decimals = decimals_for(&tick_values(y_lo, y_hi, Y_TICKS));
        let x_format = |v: &f64| format_tick(*v, x_decimals);
        let y_format = |v: &f64| format_tick(*v, y_decimals);
        let centring = match layout {
            TextLayout::Glyphs => tick_label_centring(TICK_LABEL_SIZE),
            TextLayout::Whole => 0,
        };
        chart
            .configure_mesh()
            .x_labels(X_TICKS)
            .y_labels(Y_TICKS)
            .x_label_formatter(&x_format)
            .y_label_formatter(&y_format)
            .y_label_offset(centring)
            .label_style((FONT, TICK_LABEL_SIZE).into_font().color(&BLACK))
            .bold_line_style(RGBColor(215, 215, 215))
            // The fine grid between the major lines reads as hatching over the phase shading.
            .light_line_style(TRANSPARENT)
            .draw()
            .map_err(|e| fail(path, e))?;

        // Axis names are drawn here rather than by the mesh, for the same spacing reason as the
        // title. The y name is centred on the plotting area, not on the panel with its margins.
        let (px, py) = chart.plotting_area().get_pixel_range();
        let (area_x, _) = area.get_base_pixel();
        let y_name_at = (area_x + 22, (py.start + py.end) / 2);
        draw_label(
            root,
            panel.y_label,
            y_name_at,
            AXIS_DESC_SIZE,
            HPos::Center,
            true,
            &BLACK,
            layout,
        )
        .map_err(|e| fail(path, e))?;
        if bottom {
            let x_name_at = ((px.start + px.end) / 2, py.end + 42);
            draw_label(
                root,
                spec.x_label,
                x_name_at,
                AXIS_DESC_SIZE,
                HPos::Center,
                false,
                &BLACK,
                layout,
            )
            .map_err(|e| fail(path, e))?;
        }
        if !has_data {
            let centre = ((px.start + px.end) / 2, (py.start + py.end) / 2);
            let grey = RGBColor(120, 120, 120);
            draw_label(
                root,
                "no finite data",
                centre,
                AXIS_DESC_SIZE,
                HPos::Center,
                false,
                &grey,
                layout,
            )
            .map_err(|e| fail(path, e))?;
        }

        // Markers under the data, over the shading.
        for m in &markers {
            let (r, g, b) = m.colour;
            let style = RGBColor(r, g, b).stroke_width(1);
            let ends = [(m.time_s, y_lo), (m.time_s, y_hi)];
            if m.dashed {
                chart
                    .draw_series(std::iter::once(DashedPathElement::new(ends, 6, 4, style)))
                    .map_err(|e| fail(path, e))?;
            } else {
                chart
                    .draw_series(std::iter::once(PathElement::new(ends, style)))
                    .map_err(|e| fail(path, e))?;
            }
        }
        if i == 0 {
            let width = (px.end - px.start).max(1) as f64;
            for (x, text) in spec.notes.iter().filter(|(x, _)| in_window(*x)) {
                let at_x = px.start + ((x - x_lo) / (x_hi - x_lo) * width).round() as i32;
                draw_label(
                    root,
                    text,
                    (at_x, py.start + 14),
                    LEGEND_TEXT_SIZE,
                    HPos::Center,
                    false,
                    &BLACK,
                    layout,
                )
                .map_err(|e| fail(path, e))?;
            }
        }

        let columns = (px.end - px.start).max(1) as u32;
        for s in &panel.series {
            let colour = LINE_COLOURS[s.colour.unwrap_or(line_index) % LINE_COLOURS.len()];
            line_index += 1;
            if s.dots {
                let dots = points(s).flatten().filter(|&(x, _)| in_window(x));
                chart
                    .draw_series(
                        dots.map(|p| Circle::new(p, s.radius_px, colour.mix(0.6).filled())),
                    )
                    .map_err(|e| fail(path, e))?;
                if in_legend {
                    legend.push(LegendEntry::Dots(s.label.clone(), colour));
                }
                continue;
            }
            // Non-finite points and points outside the window split the line into runs, each
            // drawn on its own, so no segment bridges a gap.
            let mut run: Vec<(f64, f64)> = Vec::new();
            let style = LineLook {
                colour,
                dashed: s.dashed,
                window: (x_lo, x_hi),
                columns,
            };
            for point in points(s) {
                match point {
                    Some((x, y)) if in_window(x) => run.push((x, y)),
                    _ => draw_run(&mut chart, &mut run, style).map_err(|e| fail(path, e))?,
                }
            }
            draw_run(&mut chart, &mut run, style).map_err(|e| fail(path, e))?;
            if in_legend {
                legend.push(LegendEntry::Line(s.label.clone(), colour, s.dashed));
            }
        }
    }

    for (name, colour) in &colours {
        if visible.iter().any(|(p, _, _)| p.name == *name) {
            legend.push(LegendEntry::Shade(name.replace('_', " "), *colour));
        }
    }
    for m in &markers {
        let (r, g, b) = m.colour;
        legend.push(LegendEntry::Marker(
            m.label.clone(),
            RGBColor(r, g, b),
            m.dashed,
        ));
    }
    draw_legend(&legend_area, &legend, layout).map_err(|e| fail(path, e))?;
    root.present().map_err(|e| fail(path, e))?;
    Ok(())
}

/// The chart type of every panel: f64 on both axes.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// How a line is drawn: its colour and dashes, and the window and pixel columns it is thinned to.
#[derive(Clone, Copy)]
struct LineLook {
    colour: RGBColor,
    dashed: bool,
    window: (f64, f64),
    columns: u32,
}

/// Draws one unbroken run of points and empties it.
fn draw_run<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    run: &mut Vec<(f64, f64)>,
    look: LineLook,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let colour = look.colour;
    match run.len() {
        0 => {}
        // A lone sample between gaps makes no line; a dot keeps it visible.
        1 => {
            chart.draw_series(run.drain(..).map(|p| Circle::new(p, 3, colour.filled())))?;
        }
        _ => {
            let points = thin(run, look.window, look.columns);
            run.clear();
            if look.dashed {
                chart.draw_series(std::iter::once(DashedPathElement::new(
                    points,
                    8,
                    5,
                    colour.stroke_width(2),
                )))?;
            } else {
                chart.draw_series(LineSeries::new(points, colour.stroke_width(2)))?;
            }
        }
    }
    Ok(())
}

/// One row of the legend: a data line (dashed or not), a scatter, a shaded phase or a marker.
enum LegendEntry {
    Line(String, RGBColor, bool),
    Dots(String, RGBColor),
    Shade(String, RGBColor),
    Marker(String, RGBColor, bool),
}

/// Draws the legend in its own strip: line samples for the series, filled swatches for the
/// phases, short vertical strokes for the markers. Labels too wide for the strip are shortened
/// with an ellipsis, and rows that do not fit vertically are summarised as "+N more", so the
/// legend never runs off the image.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    layout: TextLayout,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (width, height) = area.dim_in_pixel();
    let (x0, sample_w, text_x) = (8, 30, 48);
    let max_text_w = f64::from(width.saturating_sub(text_x as u32 + 8));
    let top = 20;
    let rows = ((height as i32 - 2 * top) / LEGEND_ROW_PX).max(1) as usize;
    let shown = if entries.len() > rows {
        rows - 1
    } else {
        entries.len()
    };

    // A legend sample: a solid path, or a dashed one of (dash, gap) pixels.
    let stroke =
        |sample: Vec<(i32, i32)>, dashes: Option<(u32, u32)>, style: ShapeStyle| match dashes {
            Some((dash, gap)) => area.draw(&DashedPathElement::new(sample, dash, gap, style)),
            None => area.draw(&PathElement::new(sample, style)),
        };
    let mut y = top;
    let mut previous_group = 0;
    for entry in &entries[..shown] {
        let (label, group) = match entry {
            LegendEntry::Line(label, ..) | LegendEntry::Dots(label, _) => (label, 0),
            LegendEntry::Shade(label, _) => (label, 1),
            LegendEntry::Marker(label, ..) => (label, 2),
        };
        // A little air between the series, the phases and the markers.
        if group != previous_group && y > top {
            y += LEGEND_ROW_PX / 3;
        }
        previous_group = group;
        match entry {
            LegendEntry::Line(_, colour, dashed) => {
                let sample = vec![(x0, y), (x0 + sample_w, y)];
                stroke(sample, dashed.then_some((8, 5)), colour.stroke_width(3))?;
            }
            LegendEntry::Dots(_, colour) => {
                for dx in [6, 15, 24] {
                    area.draw(&Circle::new((x0 + dx, y), 3, colour.filled()))?;
                }
            }
            LegendEntry::Shade(_, colour) => {
                let corners = [(x0, y - 8), (x0 + sample_w, y + 8)];
                area.draw(&Rectangle::new(corners, colour.filled()))?;
                area.draw(&Rectangle::new(
                    corners,
                    RGBColor(160, 160, 160).stroke_width(1),
                ))?;
            }
            LegendEntry::Marker(_, colour, dashed) => {
                let mid = x0 + sample_w / 2;
                let sample = vec![(mid, y - 9), (mid, y + 9)];
                stroke(sample, dashed.then_some((4, 3)), colour.stroke_width(2))?;
            }
        }
        let text = fit_text(label, LEGEND_TEXT_SIZE, max_text_w);
        draw_label(
            area,
            &text,
            (text_x, y),
            LEGEND_TEXT_SIZE,
            HPos::Left,
            false,
            &BLACK,
            layout,
        )?;
        y += LEGEND_ROW_PX;
    }
    if shown < entries.len() {
        let more = format!("+{} more", entries.len() - shown);
        draw_label(
            area,
            &more,
            (text_x, y),
            LEGEND_TEXT_SIZE,
            HPos::Left,
            false,
            &BLACK,
            layout,
        )?;
    }
    Ok(())
}

/// `label`, shortened with a trailing ellipsis until it is at most `max_w` pixels wide.
fn fit_text(label: &str, size: u32, max_w: f64) -> String {
    let mut text = label.to_string();
    let mut chars: Vec<char> = label.chars().collect();
    while text_width(&text, size) > max_w && !chars.is_empty() {
        chars.pop();
        text = chars.iter().collect::<String>() + "…";
    }
    text
}

/// Horizontal metrics of the bundled font, read from its `hhea`, `hmtx`, `cmap` and `glyf` tables.
///
/// Plotters 0.3.7's ab_glyph renderer puts each glyph's bitmap at the pen position but drops the
/// glyph's left side bearing, so letters come out unevenly spaced ("outtput"). The text this module
/// places itself (title, axis names, legend) is therefore laid out here glyph by glyph, each glyph
/// drawn as a one-character text shifted by its bearing. ab_glyph itself is not a dependency of this
/// crate, hence the few table reads below instead of its API.
struct FontMetrics {
    glyph_of: HashMap<char, u16>,
    /// `(advance, left side bearing)` of every glyph, font units.
    h_metrics: Vec<(u16, i16)>,
    /// Ascender minus descender, font units: ab_glyph scales a font so that this spans the pixel
    /// size asked for.
    height: f64,
    /// Height of a capital letter, font units; text is centred vertically on it.
    cap_height: f64,
}

fn be_u16(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_be_bytes(b.get(at..at + 2)?.try_into().ok()?))
}

fn be_i16(b: &[u8], at: usize) -> Option<i16> {
    be_u16(b, at).map(|v| v as i16)
}

fn be_u32(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_be_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

impl FontMetrics {
    /// Reads the metrics; `None` if a table is missing or malformed (then plain plotters text is
    /// drawn instead, unevenly spaced but complete).
    fn parse(font: &[u8]) -> Option<Self> {
        let table = |tag: &[u8; 4]| -> Option<usize> {
            let count = usize::from(be_u16(font, 4)?);
            let record = (0..count)
                .map(|i| 12 + 16 * i)
                .find(|&r| font.get(r..r + 4) == Some(tag))?;
            Some(be_u32(font, record + 8)? as usize)
        };
        let hhea = table(b"hhea")?;
        let height = f64::from(be_i16(font, hhea + 4)?) - f64::from(be_i16(font, hhea + 6)?);
        let long_metrics = usize::from(be_u16(font, hhea + 34)?);
        let glyph_count = usize::from(be_u16(font, table(b"maxp")? + 4)?);
        let hmtx = table(b"hmtx")?;
        let mut h_metrics = Vec::with_capacity(glyph_count);
        let mut advance = 0;
        for g in 0..glyph_count {
            // Glyphs past the long metrics share the last advance and list only their bearing.
            let bearing_at = if g < long_metrics {
                advance = be_u16(font, hmtx + 4 * g)?;
                hmtx + 4 * g + 2
            } else {
                hmtx + 4 * long_metrics + 2 * (g - long_metrics)
            };
            h_metrics.push((advance, be_i16(font, bearing_at)?));
        }

        // The Windows Unicode BMP subtable (platform 3, encoding 1), format 4: segments of
        // consecutive codes mapped by a delta or through a glyph array.
        let cmap = table(b"cmap")?;
        let subtables = usize::from(be_u16(font, cmap + 2)?);
        let record = (0..subtables)
            .map(|i| cmap + 4 + 8 * i)
            .find(|&r| be_u16(font, r) == Some(3) && be_u16(font, r + 2) == Some(1))?;
        let sub = cmap + be_u32(font, record + 4)? as usize;
        if be_u16(font, sub)? != 4 {
            return None;
        }
        let seg_x2 = usize::from(be_u16(font, sub + 6)?);
        let ends = sub + 14;
        let starts = ends + seg_x2 + 2;
        let deltas = starts + seg_x2;
        let range_offsets = deltas + seg_x2;
        let mut glyph_of = HashMap::new();
        for s in (0..seg_x2).step_by(2) {
            let (start, end) = (be_u16(font, starts + s)?, be_u16(font, ends + s)?);
            let delta = be_u16(font, deltas + s)?;
            let range_offset = usize::from(be_u16(font, range_offsets + s)?);
            for code in start..=end {
                let glyph = if range_offset == 0 {
                    code.wrapping_add(delta)
                } else {
                    let at = range_offsets + s + range_offset + 2 * usize::from(code - start);
                    match be_u16(font, at)? {
                        0 => 0,
                        g => g.wrapping_add(delta),
                    }
                };
                if let Some(c) = char::from_u32(code.into()).filter(|_| glyph != 0) {
                    glyph_of.insert(c, glyph);
                }
            }
        }

        // Cap height: the top of 'H' in its glyph header (the font's OS/2 table is too old to
        // carry it). Fall back to a typical 70 % of the height.
        let cap_height = (|| {
            let head = table(b"head")?;
            let long_offsets = be_i16(font, head + 50)? != 0;
            let glyph = usize::from(*glyph_of.get(&'H')?);
            let loca = table(b"loca")?;
            let offset = if long_offsets {
                be_u32(font, loca + 4 * glyph)? as usize
            } else {
                2 * usize::from(be_u16(font, loca + 2 * glyph)?)
            };
            Some(f64::from(be_i16(font, table(b"glyf")? + offset + 8)?))
        })()
        .unwrap_or(0.7 * height);

        (height > 0.0).then_some(FontMetrics {
            glyph_of,
            h_metrics,
            height,
            cap_height,
        })
    }

    /// Advance and left side bearing of `c` in pixels at `size`; unknown characters get the
    /// metrics of the missing-glyph box, as ab_glyph draws them.
    fn glyph_px(&self, c: char, size: f64) -> (f64, f64) {
        let glyph = self.glyph_of.get(&c).copied().unwrap_or(0);
        let (advance, bearing) = self
            .h_metrics
            .get(usize::from(glyph))
            .copied()
            .unwrap_or((0, 0));
        let scale = size / self.height;
        (f64::from(advance) * scale, f64::from(bearing) * scale)
    }
}

/// The bundled font's metrics, parsed on first use.
fn metrics() -> Option<&'static FontMetrics> {
    static METRICS: OnceLock<Option<FontMetrics>> = OnceLock::new();
    METRICS
        .get_or_init(|| FontMetrics::parse(FONT_BYTES))
        .as_ref()
}

/// Width of `text` in pixels at `size`.
fn text_width(text: &str, size: u32) -> f64 {
    match metrics() {
        Some(m) => text.chars().map(|c| m.glyph_px(c, f64::from(size)).0).sum(),
        // Without metrics, DejaVu's average advance is a fair guess for truncating labels.
        None => 0.55 * f64::from(size) * text.chars().count() as f64,
    }
}

/// Vertical offset that centres plotters' y tick labels on their tick: plotters centres the layout
/// box, whose baseline sits below the middle of the digits.
fn tick_label_centring(size: u32) -> i32 {
    let Some(m) = metrics() else { return 0 };
    let size = f64::from(size);
    // Mirrors plotters: layout height is size / 1.24 truncated, the baseline is size / 2 below the
    // layout's top, and the box is moved up by half its height.
    let box_half = f64::from((size / 1.24) as i32 / 2);
    let cap_half = 0.5 * m.cap_height * size / m.height;
    (cap_half - size / 2.0 + box_half).round() as i32
}

/// Draws `text` with its capitals centred vertically on `at` (horizontally for `vertical` text,
/// which reads bottom to top) and anchored at `at` by `h` along the text; with
/// [`TextLayout::Whole`] as one string centred by the backend.
#[allow(clippy::too_many_arguments)]
fn draw_label<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    at: (i32, i32),
    size: u32,
    h: HPos,
    vertical: bool,
    colour: &RGBColor,
    layout: TextLayout,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let mut style = TextStyle::from((FONT, size).into_font()).color(colour);
    if vertical {
        style = style.transform(FontTransform::Rotate270);
    }
    let metrics = metrics().filter(|_| layout == TextLayout::Glyphs);
    let Some(m) = metrics else {
        return area.draw_text(text, &style.pos(Pos::new(h, VPos::Center)), at);
    };
    let size_f = f64::from(size);
    let width = text_width(text, size);
    let mut pen = match h {
        HPos::Left => 0.0,
        HPos::Center => -width / 2.0,
        HPos::Right => -width,
    };
    // Plotters draws a glyph with its baseline size / 2 below the given point; put the baseline
    // half a cap height past the centre line.
    let across = (0.5 * m.cap_height * size_f / m.height - size_f / 2.0).round() as i32;
    let mut buffer = [0u8; 4];
    for c in text.chars() {
        let (advance, bearing) = m.glyph_px(c, size_f);
        if !c.is_whitespace() {
            // ab_glyph's bitmap starts at the floor of the bearing; plotters puts that column at
            // the given point, so shift by it to land the glyph origin on the pen.
            let along = (pen.round() + bearing.floor()) as i32;
            let pos = if vertical {
                // Rotate270 maps the glyph's x to screen -y and its y to screen +x.
                (at.0 + across, at.1 - along)
            } else {
                (at.0 + along, at.1 + across)
            };
            area.draw_text(c.encode_utf8(&mut buffer), &style, pos)?;
        }
        pen += advance;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phase(name: &str, start_s: f64, end_s: f64) -> PhaseInterval {
        PhaseInterval {
            name: name.to_string(),
            start_s,
            end_s,
        }
    }

    /// Every label of an axis reads back as its tick (to a millionth of the tick gap) and no two
    /// labels are the same.
    fn assert_labels_exact(lo: f64, hi: f64, ticks: usize) {
        let values = tick_values(lo, hi, ticks);
        let labels = tick_labels(lo, hi, ticks);
        assert_eq!(values.len(), labels.len());
        assert!(values.len() >= 2, "{lo}..{hi}: {values:?}");
        let gap = (values[1] - values[0]).abs();
        for (v, l) in values.iter().zip(&labels) {
            let back: f64 = l.parse().unwrap();
            assert!(
                (back - v).abs() <= 1e-6 * gap,
                "{lo}..{hi}: {v} labelled {l}"
            );
        }
        let mut unique = labels.clone();
        unique.dedup();
        assert_eq!(unique, labels, "{lo}..{hi}: repeated labels");
    }

    #[test]
    fn tick_labels_are_distinct_and_correctly_rounded() {
        // The README example's acceleration axis: ticks every 0.5 that used to print
        // "4, 3, 2, 2, 2, 1, 0, 0" (decimals guessed from span / ticks, which rounded the step up
        // to 1 where plotters chose 0.5).
        let labels = tick_labels(0.1, 4.15, Y_TICKS);
        assert_eq!(
            labels,
            ["0.5", "1.0", "1.5", "2.0", "2.5", "3.0", "3.5", "4.0"],
            "{labels:?}"
        );
        // Integer steps get no decimals, fine steps just the ones they need.
        assert_eq!(tick_labels(0.0, 3500.0, Y_TICKS)[1], "500");
        assert_eq!(tick_labels(2.0, 3.0, X_TICKS)[..3], ["2.0", "2.1", "2.2"]);
        assert_eq!(tick_labels(0.0, 0.06, Y_TICKS)[1], "0.01");
        assert_eq!(
            tick_labels(-0.013, 0.012, Y_TICKS)[..2],
            ["-0.010", "-0.005"]
        );
        assert_eq!(format_tick(-0.0001, 2), "0.00");
        // A spread of spans and offsets, both axes' tick counts.
        for i in 0..400 {
            let span = 10f64.powf(f64::from(i % 40) / 8.0 - 2.5);
            let lo = (f64::from(i) * 0.37).sin() * 3.0 * span;
            for ticks in [X_TICKS, Y_TICKS] {
                assert_labels_exact(lo, lo + span, ticks);
            }
        }
    }

    #[test]
    fn thinning_keeps_the_ends_and_every_column_s_extremes() {
        // 10 000 samples of a fast sine over 100 pixel columns.
        let run: Vec<(f64, f64)> = (0..10_000)
            .map(|i| {
                let t = f64::from(i) * 1e-4;
                (t, (t * 700.0).sin())
            })
            .collect();
        let window = (0.0, 1.0);
        let thinned = thin(&run, window, 100);
        assert!(thinned.len() <= 400, "{}", thinned.len());
        assert_eq!(thinned.first(), run.first());
        assert_eq!(thinned.last(), run.last());
        // Every column's lowest and highest sample survives, in time order.
        for column in 0..100 {
            let in_column = |p: &&(f64, f64)| (p.0 * 100.0).floor() as i32 == column;
            let (lo, hi) = run
                .iter()
                .filter(in_column)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p.1), hi.max(p.1))
                });
            let kept: Vec<f64> = thinned.iter().filter(in_column).map(|p| p.1).collect();
            assert!(kept.contains(&lo) && kept.contains(&hi), "column {column}");
        }
        assert!(thinned.windows(2).all(|w| w[0].0 < w[1].0));
        // Short runs are left as they are.
        assert_eq!(thin(&run[..50], window, 100), run[..50].to_vec());
    }

    #[test]
    fn degenerate_ranges_get_a_span() {
        let (lo, hi) = widen((42.0, 42.0));
        assert!(lo < 42.0 && hi > 42.0);
        assert_eq!(widen((0.0, 1.0)), (0.0, 1.0));
    }

    #[test]
    fn zoom_ignores_steady_gear_intervals_at_the_ends() {
        let time: Vec<f64> = (0..=600).map(|i| f64::from(i) * 0.01).collect();
        let phases = [
            phase("first", 0.0, 2.5),
            phase("torque_phase", 2.5, 2.8),
            phase("inertia_phase", 2.8, 3.3),
            phase("second", 3.3, 6.0),
        ];
        let (lo, hi) = shift_window(&time, (0.0, 6.0), &phases).unwrap();
        assert!((lo - 2.0).abs() < 1e-12 && (hi - 3.8).abs() < 1e-12);
        // Only steady intervals: they are all there is to zoom on.
        let steady = [phase("first", 0.0, 6.0)];
        assert_eq!(shift_window(&time, (0.0, 6.0), &steady), Some((0.0, 6.0)));
        assert_eq!(
            shift_window(&time, (0.0, 6.0), &[phase("x", f64::NAN, 1.0)]),
            None
        );
    }

    #[test]
    fn font_metrics_match_plotters_layout() {
        ensure_font().unwrap();
        let m = metrics().expect("bundled font metrics");
        let text = "Engine, turbine and output-shaft speeds";
        let style = TextStyle::from((FONT, 26).into_font());
        let ((x0, _), (x1, _)) = style.font.layout_box(text).unwrap();
        // Plotters sums ab_glyph advances plus kerning and truncates; ours omits kerning.
        let ours: f64 = text.chars().map(|c| m.glyph_px(c, 26.0).0).sum();
        assert!(
            (ours - f64::from(x1 - x0)).abs() < 3.0,
            "{ours} vs {}",
            x1 - x0
        );
        assert!((0.5..0.8).contains(&(m.cap_height / m.height)));
    }
}
