//! Engineering line charts (PNG or SVG) on top of `plotters`.
//!
//! The API is deliberately small: build a [`Chart`] out of [`Series`] and
//! call [`draw`], or stack several charts that share one x range with
//! [`draw_stacked`] (for example frequency-vs-speed above damping-vs-speed
//! in a V-g plot).
//!
//! Text is rendered with the DejaVu Sans face embedded through the `dejavu`
//! crate, so no system fonts (and no fontconfig) are needed at run time.
//!
//! Data handling rules:
//! * points with a non-finite coordinate (NaN, ±inf) or a coordinate whose
//!   magnitude exceeds [`MAX_ABS_COORD`] are skipped; a skipped point breaks
//!   a line into two pieces instead of joining across the gap;
//! * lines are clipped to the visible ranges, markers outside them are
//!   dropped;
//! * automatic ranges cover the finite data with 5 % padding on each side;
//!   constant data and empty charts still get a usable range.

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{anyhow, bail, Context, Result};
use plotters::coord::ranged1d::{BoldPoints, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// A pixel position, plotters' `BackendCoord`.
type Pixel = (i32, i32);

/// How a [`Series`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// Solid line through the points.
    #[default]
    Line,
    /// Filled circular markers only.
    Points,
    /// Solid line with a marker at every point.
    LinePoints,
    /// Dashed line through the points.
    Dashed,
}

/// One data set of a chart.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// Legend text. Series with an empty label are not listed in the legend.
    pub label: String,
    /// `(x, y)` data in drawing order. Non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
    /// Line/marker style.
    pub style: Style,
    /// Palette slot of the colour; `None` takes the series' position in the chart.
    pub color: Option<usize>,
}

impl Series {
    /// Convenience constructor.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        Self {
            label: label.into(),
            points,
            style,
            color: None,
        }
    }

    /// The same series drawn in palette slot `slot` (to pair data with its reference).
    pub fn colored(mut self, slot: usize) -> Self {
        self.color = Some(slot);
        self
    }
}

/// A 2-D line chart: title, axis descriptions, series and optional ranges.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Chart {
    /// Caption above the plot (omitted when empty).
    pub title: String,
    /// Description of the x axis (omitted when empty).
    pub x_label: String,
    /// Description of the y axis (omitted when empty).
    pub y_label: String,
    /// The data sets; colours are assigned in this order.
    pub series: Vec<Series>,
    /// Fixed x range `(min, max)`; `None` means automatic (data + 5 % padding).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range `(min, max)`; `None` means automatic (data + 5 % padding).
    pub y_range: Option<(f64, f64)>,
    /// Make one unit on x as long as one unit on y (for deformed-shape plots).
    /// The ranges, fixed or automatic, are widened symmetrically as needed.
    pub equal_aspect: bool,
}

impl Chart {
    /// A chart with the given title and axis descriptions, no series,
    /// automatic ranges and free aspect ratio.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Self::default()
        }
    }

    /// Builder-style helper that appends a series.
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }
}

/// Size in pixels of an image written by [`draw`].
pub const DEFAULT_SIZE: (u32, u32) = (900, 600);

/// Width of an image written by [`draw_stacked`].
pub const STACKED_WIDTH: u32 = 900;

/// Height of every panel of an image written by [`draw_stacked`].
pub const STACKED_PANEL_HEIGHT: u32 = 400;

/// Coordinates with a larger magnitude are treated like NaN (skipped), which
/// keeps range arithmetic away from overflow.
pub const MAX_ABS_COORD: f64 = 1e300;

/// Draw `chart` as `dir/stem.png` and `dir/stem.svg`.
pub fn draw_png_svg(dir: &Path, stem: &str, chart: &Chart) -> Result<()> {
    draw(&dir.join(format!("{stem}.png")), chart)?;
    draw(&dir.join(format!("{stem}.svg")), chart)
}

/// [`draw_stacked`] as `dir/stem.png` and `dir/stem.svg`.
pub fn draw_stacked_png_svg(dir: &Path, stem: &str, title: &str, charts: &[Chart]) -> Result<()> {
    draw_stacked(&dir.join(format!("{stem}.png")), title, charts)?;
    draw_stacked(&dir.join(format!("{stem}.svg")), title, charts)
}

/// Draw `chart` into `path`, a PNG if the extension is `.png`, an SVG if it
/// is `.svg` (case-insensitive); any other extension is an error.
///
/// The image is [`DEFAULT_SIZE`] (900 x 600 px). The parent directory must
/// exist. A legend is drawn when more than one series has a non-empty label;
/// it is placed in the corner of the plot that covers the fewest data points.
/// A fixed range that is not finite or does not satisfy `min < max` is an
/// error, reported before anything is written.
pub fn draw(path: &Path, chart: &Chart) -> Result<()> {
    let format = OutputFormat::from_path(path)?;
    // Check before creating the backend: a dropped backend still writes its file.
    validate_fixed_ranges(std::slice::from_ref(chart))?;
    ensure_font()?;
    crate::table::write_output(path, |tmp| {
        let result = match format {
            OutputFormat::Png => {
                let root = BitMapBackend::new(tmp, DEFAULT_SIZE).into_drawing_area();
                render_single(&root, chart).and_then(|()| root.present().map_err(Into::into))
            }
            OutputFormat::Svg => {
                let root = SVGBackend::new(tmp, DEFAULT_SIZE).into_drawing_area();
                render_single(&root, chart).and_then(|()| root.present().map_err(Into::into))
            }
        };
        result.with_context(|| format!("drawing chart to {}", path.display()))
    })
}

/// Draw `charts` as panels stacked vertically (first chart on top) under a
/// common `title` (omitted when empty), into a PNG or SVG chosen by the
/// extension of `path` as in [`draw`].
///
/// All panels share one x range: the first `x_range` that is `Some`, or else
/// the automatic range of the data of all panels. The y range of every panel
/// is its own (`y_range` or automatic from the data visible in the shared x
/// range). The plot areas are aligned. Each panel's `title` and `x_label`
/// are drawn when non-empty, so leave `x_label` empty on the upper panels to
/// show the x description only once. `equal_aspect` is ignored here because
/// the x scale is shared. The image is [`STACKED_WIDTH`] wide and
/// [`STACKED_PANEL_HEIGHT`] tall per panel (plus the title). An empty
/// `charts` slice or an invalid fixed range is an error, reported before
/// anything is written.
pub fn draw_stacked(path: &Path, title: &str, charts: &[Chart]) -> Result<()> {
    let format = OutputFormat::from_path(path)?;
    if charts.is_empty() {
        bail!("draw_stacked needs at least one chart ({})", path.display());
    }
    validate_fixed_ranges(charts)?;
    ensure_font()?;
    let panels = u32::try_from(charts.len()).unwrap_or(u32::MAX);
    let title_height = if title.is_empty() {
        0
    } else {
        STACKED_TITLE_HEIGHT
    };
    let height = STACKED_PANEL_HEIGHT
        .saturating_mul(panels)
        .saturating_add(title_height);
    let size = (STACKED_WIDTH, height);
    crate::table::write_output(path, |tmp| {
        let result = match format {
            OutputFormat::Png => {
                let root = BitMapBackend::new(tmp, size).into_drawing_area();
                render_stacked(&root, title, charts)
                    .and_then(|()| root.present().map_err(Into::into))
            }
            OutputFormat::Svg => {
                let root = SVGBackend::new(tmp, size).into_drawing_area();
                render_stacked(&root, title, charts)
                    .and_then(|()| root.present().map_err(Into::into))
            }
        };
        result.with_context(|| format!("drawing stacked chart to {}", path.display()))
    })
}

// ---------------------------------------------------------------------------
// Fonts, colours, layout constants
// ---------------------------------------------------------------------------

/// Family name under which the embedded font is registered.
const FONT: &str = "sans-serif";
const TITLE_FONT_SIZE: u32 = 24;
const PANEL_TITLE_FONT_SIZE: u32 = 18;
const TICK_FONT_SIZE: u32 = 14;
const DESC_FONT_SIZE: u32 = 16;
const LEGEND_FONT_SIZE: u32 = 14;
/// Extra height of a stacked image for its common title.
const STACKED_TITLE_HEIGHT: u32 = 40;

const MARGIN_TOP: u32 = 12;
const MARGIN_RIGHT: u32 = 24;
const MARGIN_BOTTOM: u32 = 8;
const MARGIN_LEFT: u32 = 8;
/// Height of the x tick-label row.
const X_TICK_AREA: u32 = 28;
/// Extra height of the x label area when there is an axis description.
const X_DESC_AREA: u32 = 24;
/// Gap between the y tick labels and the axis, and slack for the estimate.
const Y_TICK_PAD: u32 = 16;
/// Extra width of the y label area when there is an axis description.
const Y_DESC_AREA: u32 = 26;

const LINE_WIDTH: u32 = 2;
const MARKER_RADIUS: i32 = 3;
const DASH_LEN: i32 = 10;
const DASH_GAP: i32 = 6;

/// Matplotlib's "tab10" palette: ten distinct colours, cycled afterwards.
const PALETTE: [RGBColor; 10] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x7f, 0x7f, 0x7f),
    RGBColor(0xbc, 0xbd, 0x22),
    RGBColor(0x17, 0xbe, 0xcf),
];

fn series_color(index: usize) -> RGBColor {
    PALETTE[index % PALETTE.len()]
}

/// Register the embedded DejaVu Sans once per process.
fn ensure_font() -> Result<()> {
    static FONT_REGISTERED: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    FONT_REGISTERED
        .get_or_init(|| {
            // `InvalidFont` implements neither Display nor Error.
            plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
                .map_err(|_| "the embedded DejaVu Sans font could not be parsed".to_string())
        })
        .clone()
        .map_err(|e| anyhow!(e))
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum OutputFormat {
    Png,
    Svg,
}

impl OutputFormat {
    fn from_path(path: &Path) -> Result<Self> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(Self::Png),
            Some("svg") => Ok(Self::Svg),
            _ => bail!(
                "unsupported plot file extension for {} (use .png or .svg)",
                path.display()
            ),
        }
    }
}

// ---------------------------------------------------------------------------
// Ranges
// ---------------------------------------------------------------------------

type Range = (f64, f64);

fn usable(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_ABS_COORD
}

fn usable_point(p: (f64, f64)) -> bool {
    usable(p.0) && usable(p.1)
}

fn within(v: f64, r: Range) -> bool {
    v >= r.0 && v <= r.1
}

/// Check a user-supplied range.
fn validate_range(range: Range, what: &str) -> Result<Range> {
    let (lo, hi) = range;
    if !usable(lo) || !usable(hi) {
        bail!("{what} ({lo}, {hi}) must be finite");
    }
    if lo >= hi {
        bail!("{what} ({lo}, {hi}) must satisfy min < max");
    }
    Ok(range)
}

/// Check the fixed ranges of all `charts`.
fn validate_fixed_ranges(charts: &[Chart]) -> Result<()> {
    for chart in charts {
        if let Some(r) = chart.x_range {
            validate_range(r, "x_range")?;
        }
        if let Some(r) = chart.y_range {
            validate_range(r, "y_range")?;
        }
    }
    Ok(())
}

/// Range of `values` with 5 % padding; degenerate (constant or empty) data
/// gets a symmetric range around the value.
// plotters draws the range it is given: it has no automatic range from data, no padding.
fn padded_range(values: impl Iterator<Item = f64>) -> Range {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo > hi {
        return (0.0, 1.0); // no data
    }
    let span = hi - lo;
    let mid = 0.5 * (lo + hi);
    if span <= mid.abs() * 1e-9 || span == 0.0 {
        let half = if mid == 0.0 { 1.0 } else { mid.abs() * 0.05 };
        return (mid - half, mid + half);
    }
    let pad = 0.05 * span;
    (lo - pad, hi + pad)
}

/// Automatic x range of `charts`, using only points whose y lies in the
/// chart's fixed y range (when it has one).
fn auto_x_range<'a>(charts: impl IntoIterator<Item = &'a Chart>) -> Range {
    let mut xs = Vec::new();
    for chart in charts {
        let y_filter = chart.y_range;
        for s in &chart.series {
            xs.extend(
                s.points
                    .iter()
                    .filter(|&&p| usable_point(p))
                    .filter(|p| y_filter.is_none_or(|r| within(p.1, r)))
                    .map(|p| p.0),
            );
        }
    }
    padded_range(xs.into_iter())
}

/// Automatic y range of `chart`, using only points whose x lies in `x_filter`.
fn auto_y_range(chart: &Chart, x_filter: Option<Range>) -> Range {
    padded_range(chart.series.iter().flat_map(|s| {
        s.points
            .iter()
            .filter(|&&p| usable_point(p))
            .filter(move |p| x_filter.is_none_or(|r| within(p.0, r)))
            .map(|p| p.1)
    }))
}

/// Ranges of a single chart (before the equal-aspect adjustment).
fn chart_ranges(chart: &Chart) -> Result<(Range, Range)> {
    let xr = chart
        .x_range
        .map(|r| validate_range(r, "x_range"))
        .transpose()?;
    let yr = chart
        .y_range
        .map(|r| validate_range(r, "y_range"))
        .transpose()?;
    let xr = xr.unwrap_or_else(|| auto_x_range(std::iter::once(chart)));
    let yr = yr.unwrap_or_else(|| auto_y_range(chart, chart.x_range));
    Ok((xr, yr))
}

/// Widen one of the ranges so that a data unit has the same pixel length on
/// both axes of a `w` x `h` px plot area.
// plotters has no equal-aspect option: it stretches any range to the plot area.
fn equalize_aspect(xr: Range, yr: Range, w: u32, h: u32) -> (Range, Range) {
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let (dx, dy) = (xr.1 - xr.0, yr.1 - yr.0);
    let unit = (dx / w).max(dy / h); // data units per pixel
    let widen = |r: Range, len: f64| {
        let mid = 0.5 * (r.0 + r.1);
        (mid - 0.5 * len, mid + 0.5 * len)
    };
    (widen(xr, unit * w), widen(yr, unit * h))
}

// ---------------------------------------------------------------------------
// Tick labels
// ---------------------------------------------------------------------------

/// Formats tick values consistently for one axis: the fewest decimals that
/// represent every tick plotters will draw, scientific notation for very
/// large or very small magnitudes, and never `-0`.
// plotters' own f64 labels mix decimals (0.0, 0.25, 0.5), never switch to scientific notation
// (every tick of a 5e-6 range prints 0.0) and print -0 for a tick at -1e-17.
#[derive(Debug, Clone, Copy)]
struct TickFormat {
    decimals: usize,
    scientific: bool,
    /// Values closer to zero than this are printed as zero.
    zero_tol: f64,
}

impl TickFormat {
    /// `n` is the maximum number of labels passed to plotters for the axis.
    fn new(range: Range, n: usize) -> Self {
        let ticks = tick_values(range, n);
        let step = match ticks.as_slice() {
            [a, b, ..] => (b - a).abs(),
            _ => range.1 - range.0,
        };
        let step = if step > 0.0 { step } else { 1.0 };
        let zero_tol = step * 1e-6;
        let magnitude = ticks
            .iter()
            .map(|t| t.abs())
            .filter(|&t| t >= zero_tol)
            .fold(0.0_f64, f64::max);
        let scientific = magnitude >= 1e6 || (magnitude > 0.0 && magnitude < 1e-4);
        let mut fmt = Self {
            decimals: 0,
            scientific,
            zero_tol,
        };
        let max_decimals = if scientific { 12 } else { 15 };
        while fmt.decimals < max_decimals
            && !ticks.iter().all(|&t| {
                fmt.format(t)
                    .parse::<f64>()
                    .is_ok_and(|back| (back - t).abs() <= zero_tol)
            })
        {
            fmt.decimals += 1;
        }
        fmt
    }

    fn format(&self, v: f64) -> String {
        let v = if v.abs() < self.zero_tol { 0.0 } else { v };
        let s = if self.scientific && v == 0.0 {
            "0".to_string() // rather than "0e0"
        } else if self.scientific {
            format!("{:.*e}", self.decimals, v)
        } else {
            format!("{:.*}", self.decimals, v)
        };
        // Belt and braces: a value that rounds to zero must not print as "-0".
        match s.strip_prefix('-') {
            Some(rest) if rest.chars().all(|c| matches!(c, '0' | '.')) => rest.to_string(),
            _ => s,
        }
    }
}

/// The tick values plotters draws for `range` with at most `n` labels.
fn tick_values(range: Range, n: usize) -> Vec<f64> {
    RangedCoordf64::from(range.0..range.1).key_points(BoldPoints(n))
}

/// Number of tick labels for an axis `len` px long.
// plotters takes a maximum count of labels per axis, not a density: derive it from the length.
fn label_count(len: u32, px_per_label: u32) -> usize {
    (len / px_per_label).clamp(3, 10) as usize
}

fn x_label_count(plot_w: u32) -> usize {
    label_count(plot_w, 90)
}

fn y_label_count(plot_h: u32) -> usize {
    label_count(plot_h, 45)
}

// ---------------------------------------------------------------------------
// Geometry helpers
// ---------------------------------------------------------------------------

/// Clip the segment `p`-`q` to the box `xr` x `yr` (Liang-Barsky).
// plotters 0.3.7 does not clip: it clamps each point onto the plot edge (plotters issue #429).
fn clip_segment(
    p: (f64, f64),
    q: (f64, f64),
    xr: Range,
    yr: Range,
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let mut t0 = 0.0_f64;
    let mut t1 = 1.0_f64;
    for (denom, num) in [
        (-dx, p.0 - xr.0),
        (dx, xr.1 - p.0),
        (-dy, p.1 - yr.0),
        (dy, yr.1 - p.1),
    ] {
        if denom == 0.0 {
            if num < 0.0 {
                return None; // parallel to and outside this edge
            }
        } else {
            let t = num / denom;
            if denom < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    let at = |t: f64| {
        if t == 0.0 {
            p
        } else if t == 1.0 {
            q
        } else {
            (p.0 + t * dx, p.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Split `points` into polylines that are entirely inside the box: breaks at
/// unusable points and where the data leaves the visible ranges.
fn visible_polylines(points: &[(f64, f64)], xr: Range, yr: Range) -> Vec<Vec<(f64, f64)>> {
    let mut lines: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let mut flush = |current: &mut Vec<(f64, f64)>| {
        if !current.is_empty() {
            lines.push(std::mem::take(current));
        }
    };
    let mut prev: Option<(f64, f64)> = None;
    for &p in points {
        if !usable_point(p) {
            flush(&mut current);
            prev = None;
            continue;
        }
        match prev {
            None => {
                if within(p.0, xr) && within(p.1, yr) {
                    current.push(p);
                }
            }
            Some(a) => match clip_segment(a, p, xr, yr) {
                Some((s, e)) => {
                    if current.last() != Some(&s) {
                        flush(&mut current);
                        current.push(s);
                    }
                    current.push(e);
                    if e != p {
                        flush(&mut current); // left the box
                    }
                }
                None => flush(&mut current),
            },
        }
        prev = Some(p);
    }
    flush(&mut current);
    lines
}

// ---------------------------------------------------------------------------
// Rendering
// ---------------------------------------------------------------------------

/// Layout of one panel: the space taken by the label areas.
#[derive(Debug, Clone, Copy)]
struct PanelLayout {
    x_label_area: u32,
    y_label_area: u32,
}

impl PanelLayout {
    /// Pixel size of the plotting area inside a panel of size `dim`.
    fn plot_size(&self, dim: (u32, u32)) -> (u32, u32) {
        let w = dim
            .0
            .saturating_sub(MARGIN_LEFT + MARGIN_RIGHT + self.y_label_area);
        let h = dim
            .1
            .saturating_sub(MARGIN_TOP + MARGIN_BOTTOM + self.x_label_area);
        (w.max(1), h.max(1))
    }
}

fn x_label_area(chart: &Chart) -> u32 {
    X_TICK_AREA
        + if chart.x_label.is_empty() {
            0
        } else {
            X_DESC_AREA
        }
}

fn tick_style() -> TextStyle<'static> {
    TextStyle::from((FONT, TICK_FONT_SIZE).into_font()).color(&BLACK)
}

/// Width of the y label area that fits the tick labels of `yr`.
// plotters' label areas are as wide as the caller says; it does not fit them to the labels.
fn y_label_area<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &Chart,
    yr: Range,
    plot_h: u32,
) -> Result<u32>
where
    DB::ErrorType: 'static,
{
    let n = y_label_count(plot_h);
    let fmt = TickFormat::new(yr, n);
    let style = tick_style();
    let mut widest = 0;
    for t in tick_values(yr, n) {
        let (w, _) = area.estimate_text_size(&fmt.format(t), &style)?;
        widest = widest.max(w);
    }
    let desc = if chart.y_label.is_empty() {
        0
    } else {
        Y_DESC_AREA
    };
    Ok(widest + Y_TICK_PAD + desc)
}

/// Smallest font size a caption is shrunk to so that it fits the width of its area.
const MIN_TITLE_FONT_SIZE: u32 = 10;

/// Area below an optional caption, drawn at font `size` or, if it is wider than the area at
/// that size, at the largest smaller size that fits (plotters centres a caption and cuts what
/// does not fit at both ends).
fn below_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    size: u32,
) -> Result<DrawingArea<DB, Shift>>
where
    DB::ErrorType: 'static,
{
    if title.is_empty() {
        return Ok(area.clone());
    }
    let room = area
        .dim_in_pixel()
        .0
        .saturating_sub(MARGIN_LEFT + MARGIN_RIGHT);
    let mut size = size;
    while size > MIN_TITLE_FONT_SIZE {
        let (w, _) = area.estimate_text_size(title, &(FONT, size).into_font().into())?;
        if w <= room {
            break;
        }
        size -= 1;
    }
    Ok(area.titled(title, (FONT, size).into_font().color(&BLACK))?)
}

fn render_single<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, chart: &Chart) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let area = below_title(root, &chart.title, TITLE_FONT_SIZE)?;
    let dim = area.dim_in_pixel();
    let (mut xr, mut yr) = chart_ranges(chart)?;
    let x_area = x_label_area(chart);
    let (_, plot_h) = PanelLayout {
        x_label_area: x_area,
        y_label_area: 0,
    }
    .plot_size(dim);
    let mut y_area = y_label_area(&area, chart, yr, plot_h)?;
    if chart.equal_aspect {
        // The y labels depend on the widened range and the plot width on the
        // y labels: one refinement pass is plenty.
        let layout = PanelLayout {
            x_label_area: x_area,
            y_label_area: y_area,
        };
        let (w, h) = layout.plot_size(dim);
        let (_, yr1) = equalize_aspect(xr, yr, w, h);
        y_area = y_area.max(y_label_area(&area, chart, yr1, plot_h)?);
        let layout = PanelLayout {
            x_label_area: x_area,
            y_label_area: y_area,
        };
        let (w, h) = layout.plot_size(dim);
        (xr, yr) = equalize_aspect(xr, yr, w, h);
    }
    let layout = PanelLayout {
        x_label_area: x_area,
        y_label_area: y_area,
    };
    draw_panel(&area, chart, xr, yr, layout)
}

// plotters splits the image (`split_evenly`) but has no linked subplots: the shared x range and
// the common y label width that aligns the plot areas are made here.
fn render_stacked<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    charts: &[Chart],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let body = if title.is_empty() {
        root.clone()
    } else {
        // The title in its own strip, so that every panel keeps its full height.
        let (top, rest) = root.split_vertically(STACKED_TITLE_HEIGHT);
        below_title(&top, title, TITLE_FONT_SIZE)?;
        rest
    };
    let panels = body.split_evenly((charts.len(), 1));

    // Shared x range.
    let fixed_x = charts
        .iter()
        .find_map(|c| c.x_range)
        .map(|r| validate_range(r, "x_range"))
        .transpose()?;
    let xr = fixed_x.unwrap_or_else(|| auto_x_range(charts));

    // Per-panel y ranges, and one y label width so the plot areas line up.
    let mut plans = Vec::with_capacity(charts.len());
    let mut y_area = 0;
    for (chart, panel) in charts.iter().zip(&panels) {
        let area = below_title(panel, &chart.title, PANEL_TITLE_FONT_SIZE)?;
        let yr = match chart.y_range {
            Some(r) => validate_range(r, "y_range")?,
            None => auto_y_range(chart, Some(xr)),
        };
        let x_area = x_label_area(chart);
        let (_, plot_h) = PanelLayout {
            x_label_area: x_area,
            y_label_area: 0,
        }
        .plot_size(area.dim_in_pixel());
        y_area = y_area.max(y_label_area(&area, chart, yr, plot_h)?);
        plans.push((area, yr, x_area));
    }
    for (chart, (area, yr, x_area)) in charts.iter().zip(&plans) {
        let layout = PanelLayout {
            x_label_area: *x_area,
            y_label_area: y_area,
        };
        draw_panel(area, chart, xr, *yr, layout)?;
    }
    Ok(())
}

/// Draw axes, grid, series and legend of `chart` into `area` (below any
/// caption) with the final ranges.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &Chart,
    xr: Range,
    yr: Range,
    layout: PanelLayout,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (plot_w, plot_h) = layout.plot_size(area.dim_in_pixel());
    let (nx, ny) = (x_label_count(plot_w), y_label_count(plot_h));
    let (fx, fy) = (TickFormat::new(xr, nx), TickFormat::new(yr, ny));
    let x_fmt = |v: &f64| fx.format(*v);
    let y_fmt = |v: &f64| fy.format(*v);

    let mut ctx = ChartBuilder::on(area)
        .margin_top(MARGIN_TOP)
        .margin_right(MARGIN_RIGHT)
        .margin_bottom(MARGIN_BOTTOM)
        .margin_left(MARGIN_LEFT)
        .x_label_area_size(layout.x_label_area)
        .y_label_area_size(layout.y_label_area)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;

    {
        let mut mesh = ctx.configure_mesh();
        mesh.x_labels(nx)
            .y_labels(ny)
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .label_style(tick_style())
            .axis_desc_style((FONT, DESC_FONT_SIZE).into_font().color(&BLACK))
            .bold_line_style(RGBColor(205, 205, 205))
            .light_line_style(RGBColor(238, 238, 238))
            .axis_style(BLACK);
        if !chart.x_label.is_empty() {
            mesh.x_desc(chart.x_label.as_str());
        }
        if !chart.y_label.is_empty() {
            mesh.y_desc(chart.y_label.as_str());
        }
        mesh.draw()?;
    }

    // A legend only when it tells series apart.
    let legend = chart.series.iter().filter(|s| !s.label.is_empty()).count() >= 2;
    for (index, series) in chart.series.iter().enumerate() {
        let color = series_color(series.color.unwrap_or(index));
        let line = color.stroke_width(LINE_WIDTH);
        let dot = color.filled();
        if series.style != Style::Points {
            // plotters clamps every point outside the ranges onto the plot edge (it does not
            // clip), so a line leaving the axes would run along the frame: clip it here.
            for part in visible_polylines(&series.points, xr, yr) {
                if part.len() < 2 {
                    continue;
                }
                if series.style == Style::Dashed {
                    ctx.draw_series(DashedLineSeries::new(part, DASH_LEN, DASH_GAP, line))?;
                } else {
                    ctx.draw_series(LineSeries::new(part, line))?;
                }
            }
        }
        if matches!(series.style, Style::Points | Style::LinePoints) {
            // Dropped rather than left to plotters, which would pile them up on the edge.
            let visible = series
                .points
                .iter()
                .copied()
                .filter(|&p| usable_point(p) && within(p.0, xr) && within(p.1, yr));
            ctx.draw_series(visible.map(|p| Circle::new(p, MARKER_RADIUS, dot)))?;
        }
        if legend && !series.label.is_empty() {
            // One legend entry per series, however many pieces the clipping cut it into.
            let entry = ctx.draw_series(std::iter::empty::<PathElement<(f64, f64)>>())?;
            entry.label(series.label.as_str());
            let sample = move |(x, y): Pixel| vec![(x, y), (x + LEGEND_SAMPLE, y)];
            let mid = LEGEND_SAMPLE / 2;
            match series.style {
                Style::Line => entry.legend(move |p| PathElement::new(sample(p), line)),
                Style::Dashed => entry.legend(move |p| {
                    DashedPathElement::new(sample(p), LEGEND_DASH, LEGEND_DASH / 2, line)
                }),
                Style::Points => {
                    entry.legend(move |(x, y)| Circle::new((x + mid, y), MARKER_RADIUS, dot))
                }
                Style::LinePoints => entry.legend(move |p| {
                    EmptyElement::at(p)
                        + PathElement::new(vec![(0, 0), (LEGEND_SAMPLE, 0)], line)
                        + Circle::new((mid, 0), MARKER_RADIUS, dot)
                }),
            };
        }
    }

    // plotters' mesh draws only the left and bottom axis lines: frame the plot area.
    let plot_area = ctx.plotting_area().strip_coord_spec();
    let (w, h) = plot_area.dim_in_pixel();
    plot_area.draw(&Rectangle::new(
        [(0, 0), (w as i32 - 1, h as i32 - 1)],
        BLACK.stroke_width(1),
    ))?;

    if legend {
        let font = TextStyle::from((FONT, LEGEND_FONT_SIZE).into_font()).color(&BLACK);
        let origin = legend_origin(ctx.plotting_area(), chart, &font)?;
        ctx.configure_series_labels()
            .position(SeriesLabelPosition::Coordinate(origin.0, origin.1))
            .label_font(font)
            .margin(LEGEND_MARGIN)
            .legend_area_size(LEGEND_SAMPLE + LEGEND_GAP)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(120, 120, 120))
            .draw()?;
    }
    Ok(())
}

/// Distance of the legend box from the edges of the plot area.
const LEGEND_INSET: i32 = 10;
/// Padding inside the legend box.
const LEGEND_MARGIN: i32 = 8;
/// Length of the line sample in front of a legend entry.
const LEGEND_SAMPLE: i32 = 30;
/// Gap between the sample and the text of a legend entry.
const LEGEND_GAP: i32 = 8;
/// Dash length of a dashed sample (three dashes in the sample).
const LEGEND_DASH: i32 = 8;

/// Top-left corner, in plot-area pixels, of the legend box: of the four corners and the middles
/// of the side edges, in that order of preference, the one hiding the fewest drawn points.
// plotters only places its legend at a fixed position; it cannot pick one that avoids the data.
fn legend_origin<DB: DrawingBackend>(
    plot: &DrawingArea<DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    chart: &Chart,
    font: &TextStyle,
) -> Result<(i32, i32)> {
    // The box plotters' series labels will draw: its text block plus sample and margins.
    let mut text = MultiLineText::<_, &str>::new((0, 0), font);
    for s in chart.series.iter().filter(|s| !s.label.is_empty()) {
        text.push_line(s.label.as_str());
    }
    let (text_w, text_h) = text.estimate_dimension()?;
    let box_w = text_w + LEGEND_SAMPLE + LEGEND_GAP + 2 * LEGEND_MARGIN;
    let box_h = text_h + 2 * LEGEND_MARGIN;
    let (aw, ah) = plot.dim_in_pixel();
    let (aw, ah) = (aw as i32, ah as i32);
    let (left, right) = (LEGEND_INSET, aw - LEGEND_INSET - box_w);
    let (top, middle, bottom) = (LEGEND_INSET, (ah - box_h) / 2, ah - LEGEND_INSET - box_h);
    let places = [
        (right, top),
        (left, top),
        (right, bottom),
        (left, bottom),
        (right, middle),
        (left, middle),
    ];

    // Points a series draws: its data points, and for lines also 7 points inside every segment,
    // so a line through the box counts even where it has no data point there.
    let mut drawn: Vec<(f64, f64)> = Vec::new();
    for s in &chart.series {
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|&p| usable_point(p))
            .collect();
        drawn.extend(pts.iter().copied());
        if s.style != Style::Points {
            for w in pts.windows(2) {
                drawn.extend((1..8).map(|k| {
                    let t = f64::from(k) / 8.0;
                    (
                        w[0].0 + t * (w[1].0 - w[0].0),
                        w[0].1 + t * (w[1].1 - w[0].1),
                    )
                }));
            }
        }
    }
    let base = plot.get_base_pixel();
    let drawn: Vec<Pixel> = drawn
        .iter()
        .map(|p| plot.map_coordinate(p))
        .map(|(x, y)| (x - base.0, y - base.1))
        .collect();
    let hidden = |(x0, y0): Pixel| {
        drawn
            .iter()
            .filter(|&&(x, y)| x >= x0 && x <= x0 + box_w && y >= y0 && y <= y0 + box_h)
            .count()
    };
    Ok(places
        .into_iter()
        .min_by_key(|&p| hidden(p))
        .unwrap_or(places[0]))
}

// ---------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;

    use crate::test_support::TempDir;

    const PNG_MAGIC: &[u8] = b"\x89PNG\r\n\x1a\n";

    fn png_size(bytes: &[u8]) -> (u32, u32) {
        assert!(bytes.starts_with(PNG_MAGIC), "not a PNG");
        let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
        (be(16), be(20)) // IHDR width, height
    }

    /// "-0", "-0.0", "-0.00", ...
    fn is_negative_zero(s: &str) -> bool {
        s.trim()
            .strip_prefix('-')
            .is_some_and(|r| !r.is_empty() && r.chars().all(|c| matches!(c, '0' | '.')))
    }

    fn sample_chart() -> Chart {
        let xs: Vec<f64> = (0..=40).map(|i| f64::from(i) * 0.25).collect();
        Chart::new("Sample chart", "speed [m/s]", "frequency [Hz]")
            .with_series(Series::new(
                "sin",
                xs.iter().map(|&x| (x, x.sin())).collect(),
                Style::Line,
            ))
            .with_series(Series::new(
                "cos",
                xs.iter().map(|&x| (x, x.cos())).collect(),
                Style::LinePoints,
            ))
            .with_series(Series::new(
                "damped",
                xs.iter().map(|&x| (x, (-0.3 * x).exp())).collect(),
                Style::Dashed,
            ))
            .with_series(Series::new(
                "samples",
                xs.iter().step_by(4).map(|&x| (x, 0.5 - 0.1 * x)).collect(),
                Style::Points,
            ))
    }

    #[test]
    fn draw_png_has_magic_and_size() {
        let dir = TempDir::new("png");
        let path = dir.path("chart.png");
        draw(&path, &sample_chart()).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(png_size(&bytes), DEFAULT_SIZE);
        // A blank 900x600 white PNG compresses to a few kB; text and lines
        // make it noticeably larger.
        assert!(
            bytes.len() > 10_000,
            "PNG suspiciously small: {}",
            bytes.len()
        );
    }

    #[test]
    fn draw_svg_contains_svg_and_text() {
        let dir = TempDir::new("svg");
        let path = dir.path("chart.SVG");
        draw(&path, &sample_chart()).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("<svg"));
        assert!(text.contains("Sample chart"));
        assert!(text.contains("speed [m/s]"));
        assert!(text.contains("damped"), "legend entry missing");
        assert!(!text.lines().any(is_negative_zero), "negative zero tick");
    }

    #[test]
    fn unknown_extension_is_an_error() {
        let dir = TempDir::new("ext");
        let err = draw(&dir.path("chart.jpg"), &sample_chart()).unwrap_err();
        assert!(err.to_string().contains(".png or .svg"), "{err}");
        assert!(draw(&dir.path("chart"), &sample_chart()).is_err());
        assert!(draw_stacked(&dir.path("chart.pdf"), "t", &[sample_chart()]).is_err());
    }

    #[test]
    fn draw_stacked_png_and_svg() {
        let dir = TempDir::new("stacked");
        let speeds: Vec<f64> = (0..50).map(|i| 10.0 + f64::from(i)).collect();
        let mut freq = Chart::new("", "", "frequency [Hz]");
        let mut damp = Chart::new("", "speed [m/s]", "damping g [-]");
        for mode in 0..3 {
            let m = f64::from(mode);
            freq.series.push(Series::new(
                format!("mode {}", mode + 1),
                speeds
                    .iter()
                    .map(|&v| (v, 2.0 + 3.0 * m - 0.01 * v * m))
                    .collect(),
                Style::LinePoints,
            ));
            damp.series.push(Series::new(
                format!("mode {}", mode + 1),
                speeds
                    .iter()
                    .map(|&v| (v, -0.05 + 0.002 * v * (m - 0.5)))
                    .collect(),
                Style::Line,
            ));
        }
        // A NaN in the middle of a curve must just break the line.
        damp.series[0].points[10].1 = f64::NAN;
        let charts = [freq, damp];

        let png = dir.path("vg.png");
        draw_stacked(&png, "V-g diagram", &charts).unwrap();
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(
            png_size(&bytes),
            (
                STACKED_WIDTH,
                2 * STACKED_PANEL_HEIGHT + STACKED_TITLE_HEIGHT
            )
        );

        let svg = dir.path("vg.svg");
        draw_stacked(&svg, "", &charts).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("<svg") && text.contains("damping g [-]"));

        assert!(draw_stacked(&dir.path("none.png"), "empty", &[]).is_err());
    }

    #[test]
    fn non_finite_empty_and_degenerate_data_do_not_crash() {
        let dir = TempDir::new("nan");
        let nasty = Chart {
            title: "nasty".into(),
            series: vec![
                Series::new(
                    "nan",
                    vec![
                        (f64::NAN, 1.0),
                        (0.0, f64::NAN),
                        (1.0, 2.0),
                        (f64::INFINITY, 3.0),
                        (2.0, f64::NEG_INFINITY),
                        (3.0, 4.0),
                        (4.0, 1e308),
                    ],
                    Style::LinePoints,
                ),
                Series::new("empty", vec![], Style::Dashed),
            ],
            ..Chart::default()
        };
        draw(&dir.path("nan.png"), &nasty).unwrap();
        draw(&dir.path("nan.svg"), &nasty).unwrap();

        let all_nan = Chart {
            series: vec![Series::new("", vec![(f64::NAN, f64::NAN); 3], Style::Line)],
            ..Chart::default()
        };
        draw(&dir.path("all_nan.png"), &all_nan).unwrap();
        draw(&dir.path("no_series.png"), &Chart::default()).unwrap();

        let constant = Chart {
            series: vec![Series::new(
                "c",
                vec![(5.0, 0.0), (5.0, 0.0)],
                Style::Points,
            )],
            equal_aspect: true,
            ..Chart::default()
        };
        draw(&dir.path("constant.png"), &constant).unwrap();

        let stacked = [all_nan.clone(), nasty.clone(), Chart::default()];
        draw_stacked(&dir.path("stacked_nan.png"), "nan", &stacked).unwrap();
    }

    #[test]
    fn invalid_fixed_ranges_are_errors() {
        let dir = TempDir::new("range");
        for bad in [
            (1.0, 1.0),
            (2.0, 1.0),
            (f64::NAN, 1.0),
            (0.0, f64::INFINITY),
        ] {
            let chart = Chart {
                x_range: Some(bad),
                ..sample_chart()
            };
            assert!(draw(&dir.path("bad.png"), &chart).is_err(), "{bad:?}");
            assert!(!dir.path("bad.png").exists(), "file written despite error");
            let stacked = [sample_chart(), chart];
            assert!(draw_stacked(&dir.path("bad.svg"), "", &stacked).is_err());
            assert!(!dir.path("bad.svg").exists(), "file written despite error");
        }
    }

    #[test]
    fn equal_aspect_and_fixed_ranges_draw() {
        let dir = TempDir::new("aspect");
        // Deformed shape: a long thin beam.
        let beam: Vec<(f64, f64)> = (0..=20)
            .map(|i| {
                let s = f64::from(i) / 20.0;
                (10.0 * s, 0.5 * s * s)
            })
            .collect();
        let chart = Chart {
            title: "deformed shape".into(),
            x_label: "x [m]".into(),
            y_label: "z [m]".into(),
            series: vec![
                Series::new(
                    "undeformed",
                    beam.iter().map(|p| (p.0, 0.0)).collect(),
                    Style::Dashed,
                ),
                Series::new("deformed", beam, Style::LinePoints),
            ],
            equal_aspect: true,
            ..Chart::default()
        };
        draw(&dir.path("shape.png"), &chart).unwrap();
        // Fixed ranges that cut through the data exercise the clipping.
        let zoomed = Chart {
            x_range: Some((2.0, 6.0)),
            y_range: Some((0.0, 0.1)),
            equal_aspect: false,
            ..chart
        };
        draw(&dir.path("zoom.svg"), &zoomed).unwrap();
    }

    #[test]
    fn padded_range_rules() {
        let (lo, hi) = padded_range([0.0, 10.0].into_iter());
        assert!((lo + 0.5).abs() < 1e-12 && (hi - 10.5).abs() < 1e-12);
        assert_eq!(padded_range(std::iter::empty()), (0.0, 1.0));
        assert_eq!(padded_range([0.0, 0.0].into_iter()), (-1.0, 1.0));
        let (lo, hi) = padded_range([100.0].into_iter());
        assert!((lo - 95.0).abs() < 1e-12 && (hi - 105.0).abs() < 1e-12);
        let (lo, hi) = padded_range([-3.0].into_iter());
        assert!(lo < -3.0 && hi > -3.0);
    }

    #[test]
    fn auto_ranges_skip_bad_points_and_respect_fixed_x() {
        let chart = Chart {
            series: vec![Series::new(
                "",
                vec![
                    (0.0, 1.0),
                    (f64::NAN, 100.0),
                    (1.0, f64::INFINITY),
                    (2.0, 3.0),
                    (9.0, 50.0),
                ],
                Style::Line,
            )],
            x_range: Some((0.0, 2.0)),
            ..Chart::default()
        };
        let (xr, yr) = chart_ranges(&chart).unwrap();
        assert_eq!(xr, (0.0, 2.0));
        assert!(
            (yr.0 - 0.9).abs() < 1e-12 && (yr.1 - 3.1).abs() < 1e-12,
            "{yr:?}"
        );
    }

    #[test]
    fn equalize_aspect_makes_units_per_pixel_equal() {
        let (xr, yr) = equalize_aspect((0.0, 10.0), (0.0, 1.0), 800, 400);
        let ux = (xr.1 - xr.0) / 800.0;
        let uy = (yr.1 - yr.0) / 400.0;
        assert!((ux - uy).abs() < 1e-15);
        assert_eq!(xr, (0.0, 10.0));
        assert!(
            (yr.0 + 2.0).abs() < 1e-12 && (yr.1 - 3.0).abs() < 1e-12,
            "{yr:?}"
        );
    }

    #[test]
    fn tick_labels_are_clean() {
        let labels = |r: Range, n: usize| -> Vec<String> {
            let f = TickFormat::new(r, n);
            tick_values(r, n).into_iter().map(|t| f.format(t)).collect()
        };
        let l = labels((-0.3, 0.1), 6);
        assert!(!l.iter().any(|s| is_negative_zero(s)), "{l:?}");
        assert!(l.iter().any(|s| s == "0.0" || s == "0.00"), "{l:?}");
        let l = labels((0.0, 40.0), 8);
        assert!(l.iter().all(|s| !s.contains('.')), "{l:?}");
        let l = labels((0.0, 1e7), 6);
        assert!(l.iter().any(|s| s.contains('e')), "{l:?}");
        let l = labels((0.0, 5e-6), 6);
        assert!(l.iter().any(|s| s.contains('e')), "{l:?}");
        // Every label must be distinct.
        for r in [(-1.0, 1.0), (0.001, 0.002), (123.4, 125.9), (-5e5, 5e5)] {
            let l = labels(r, 8);
            let mut d = l.clone();
            d.dedup();
            assert_eq!(l, d, "{r:?}");
        }
        let f = TickFormat {
            decimals: 2,
            scientific: false,
            zero_tol: 0.0,
        };
        assert_eq!(f.format(-0.0), "0.00");
        assert_eq!(f.format(-0.001), "0.00");
    }

    #[test]
    fn legend_goes_where_the_data_are_not() {
        ensure_font().unwrap();
        let mut svg = String::new();
        let root = SVGBackend::with_string(&mut svg, DEFAULT_SIZE).into_drawing_area();
        let ctx = ChartBuilder::on(&root)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)
            .unwrap();
        // Data along the top right, where the legend would go first.
        let crowd = (0..100)
            .map(|i| (0.5 + 0.005 * f64::from(i), 0.95))
            .collect();
        let chart = Chart::default()
            .with_series(Series::new("crowd", crowd, Style::Points))
            .with_series(Series::new("empty", vec![], Style::Line));
        let font = TextStyle::from((FONT, LEGEND_FONT_SIZE).into_font());
        let origin = legend_origin(ctx.plotting_area(), &chart, &font).unwrap();
        assert_eq!(
            origin,
            (LEGEND_INSET, LEGEND_INSET),
            "not the upper left corner"
        );
    }

    #[test]
    fn clipping_and_polylines() {
        let b = ((0.0, 1.0), (0.0, 1.0));
        assert_eq!(
            clip_segment((-1.0, 0.5), (2.0, 0.5), b.0, b.1),
            Some(((0.0, 0.5), (1.0, 0.5)))
        );
        assert_eq!(clip_segment((2.0, 2.0), (3.0, 3.0), b.0, b.1), None);
        let pts = [
            (0.1, 0.1),
            (0.2, 0.2),
            (f64::NAN, 0.0),
            (0.3, 0.3),
            (0.4, 0.4),
            (2.0, 0.4),
            (3.0, 0.4),
            (0.5, 0.5),
        ];
        let lines = visible_polylines(&pts, b.0, b.1);
        assert_eq!(lines.len(), 3, "{lines:?}");
        assert_eq!(lines[0], vec![(0.1, 0.1), (0.2, 0.2)]);
        assert_eq!(lines[1], vec![(0.3, 0.3), (0.4, 0.4), (1.0, 0.4)]);
        assert_eq!(lines[2].last(), Some(&(0.5, 0.5)));
    }
}
