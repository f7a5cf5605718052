//! Figures: PNG and SVG with plotters 0.3 (no C dependencies), text in the committed DejaVu Sans
//! (assets/), registered once before anything is drawn (the `ab_glyph` font backend has no system fonts).
//!
//! A figure is a description ([`Figure`]: panels of line/point charts, or heat maps) drawn by one generic
//! function on either backend, so the PNG and the SVG show the same thing. [`write()`] returns the pixel
//! layout of every panel's plot area, which the tests use to look for points where data are.

pub mod build;
pub mod maps;

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::Serialize;

/// Font family name the committed font is registered under.
pub const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Register the committed font (idempotent). Must run before any text is drawn.
pub fn register_font() {
    REGISTER.call_once(|| {
        // The font is committed and valid; a failure would show as missing text, not a crash.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES);
    });
}

/// Figure size in pixels.
pub const SIZE: (u32, u32) = (1000, 640);

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

/// Colours of series, in order (Tableau 10).
pub const PALETTE: [Rgb; 8] = [
    (31, 119, 180),
    (214, 39, 40),
    (44, 160, 44),
    (148, 103, 189),
    (255, 127, 14),
    (140, 86, 75),
    (227, 119, 194),
    (23, 190, 207),
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Joined by lines.
    Line,
    /// Dots.
    Points,
    /// Lines and dots.
    LinePoints,
    /// Crosses (×), e.g. failed points.
    Crosses,
    /// Open circles.
    Rings,
}

/// One series of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text (empty: no legend entry).
    pub name: String,
    /// Colour.
    pub color: Rgb,
    /// Style.
    pub style: Style,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// Dot radius in pixels.
    pub radius: u32,
}

impl Series {
    /// A series.
    pub fn new(name: impl Into<String>, color: Rgb, style: Style, points: Vec<(f64, f64)>) -> Self {
        Self { name: name.into(), color, style, points, radius: 2 }
    }
}

/// A heat map cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// x range.
    pub x: (f64, f64),
    /// y range.
    pub y: (f64, f64),
    /// Value.
    pub value: f64,
    /// Drawn with diagonal hatching over its colour (a map's bistable cells).
    pub hatched: bool,
}

/// How the cells of a panel are coloured.
#[derive(Debug, Clone, PartialEq)]
pub enum Palette {
    /// Viridis over the colour scale's (min, max).
    Viridis,
    /// Blue – white – red, white at 0, over (−m, m) with m = the scale's max(|min|, |max|) (a signed
    /// quantity such as λ1, whose sign is the information).
    Diverging,
    /// One colour per integer value 0, 1, …, with its legend text.
    Classes(Vec<(String, Rgb)>),
}

/// One panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Title.
    pub title: String,
    /// x label with unit.
    pub x_label: String,
    /// y label with unit.
    pub y_label: String,
    /// x range.
    pub x_range: (f64, f64),
    /// y range.
    pub y_range: (f64, f64),
    /// Series.
    pub series: Vec<Series>,
    /// Shaded x ranges (e.g. bistable ranges) with their colour.
    pub bands: Vec<(f64, f64, Rgb)>,
    /// Heat map cells (drawn below the series), coloured by value.
    pub cells: Vec<Cell>,
    /// Colour scale of the cells: (min, max, label).
    pub color_scale: Option<(f64, f64, String)>,
    /// Colours of the cells.
    pub palette: Palette,
    /// Notes written in the plot area's upper left corner.
    pub notes: Vec<String>,
}

impl Panel {
    /// An empty panel with axes.
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_range: (0.0, 1.0),
            y_range: (0.0, 1.0),
            series: Vec::new(),
            bands: Vec::new(),
            cells: Vec::new(),
            color_scale: None,
            palette: Palette::Viridis,
            notes: Vec::new(),
        }
    }

    /// Fit the ranges to the data (5 % margin; a degenerate range is widened).
    pub fn autoscale(&mut self) {
        let mut xs: Vec<f64> = self.series.iter().flat_map(|s| s.points.iter().map(|p| p.0)).collect();
        let mut ys: Vec<f64> = self.series.iter().flat_map(|s| s.points.iter().map(|p| p.1)).collect();
        for c in &self.cells {
            xs.extend([c.x.0, c.x.1]);
            ys.extend([c.y.0, c.y.1]);
        }
        for b in &self.bands {
            xs.extend([b.0, b.1]);
        }
        self.x_range = padded(&xs, if self.cells.is_empty() { 0.05 } else { 0.0 });
        self.y_range = padded(&ys, if self.cells.is_empty() { 0.05 } else { 0.0 });
    }
}

/// The range of `v` with a relative margin; [0, 1] when empty, ±1 (or ±10 %) around a single value, at
/// least 1e-4 of the values wide.
pub fn padded(v: &[f64], margin: f64) -> (f64, f64) {
    let (lo, hi) = v
        .iter()
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(lo.abs()).max(1e-300) {
        let w = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - w, hi + w);
    }
    // a spread below 1e-4 of the values (e.g. the strobe points of a periodic orbit) is shown as one spot
    let floor = 1e-4 * hi.abs().max(lo.abs());
    if hi - lo < floor {
        let mid = 0.5 * (hi + lo);
        return (mid - 0.5 * floor, mid + 0.5 * floor);
    }
    let m = margin * (hi - lo);
    (lo - m, hi + m)
}

/// A figure: panels side by side.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File name stem.
    pub name: String,
    /// What it shows, one line (for the report).
    pub caption: String,
    /// Panels, left to right.
    pub panels: Vec<Panel>,
}

/// Where a panel's plot area is in the image.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Layout {
    /// Pixel x range of the plot area [left, right).
    pub px_x: (i32, i32),
    /// Pixel y range [top, bottom).
    pub px_y: (i32, i32),
    /// Data x range.
    pub x_range: (f64, f64),
    /// Data y range.
    pub y_range: (f64, f64),
}

impl Layout {
    /// Pixel of a data point.
    pub fn pixel(&self, x: f64, y: f64) -> (i32, i32) {
        let fx = (x - self.x_range.0) / (self.x_range.1 - self.x_range.0);
        let fy = (y - self.y_range.0) / (self.y_range.1 - self.y_range.0);
        let px = f64::from(self.px_x.0) + fx * f64::from(self.px_x.1 - self.px_x.0);
        let py = f64::from(self.px_y.1) - fy * f64::from(self.px_y.1 - self.px_y.0);
        (px.round() as i32, py.round() as i32)
    }
}

/// A written figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Written {
    /// Name.
    pub name: String,
    /// Caption.
    pub caption: String,
    /// PNG file.
    pub png: PathBuf,
    /// SVG file.
    pub svg: PathBuf,
    /// Plot areas, one per panel.
    pub layout: Vec<Layout>,
}

/// Colour of a value in [0, 1] on the viridis map (five-stop linear interpolation of the matplotlib map,
/// van der Walt & Smith 2015).
pub fn viridis(t: f64) -> Rgb {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 } * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
    (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Colour of `v` on the diverging map over (−m, m): linear from blue (59, 76, 192) through white to red
/// (180, 4, 38), the end colours of Moreland's cool-warm map (Moreland 2009); NaN grey.
pub fn diverging(v: f64, m: f64) -> Rgb {
    if !v.is_finite() {
        return (160, 160, 160);
    }
    let t = (v / m.max(f64::MIN_POSITIVE)).clamp(-1.0, 1.0);
    let (end, f) = if t < 0.0 { ((59.0, 76.0, 192.0), -t) } else { ((180.0, 4.0, 38.0), t) };
    let mix = |e: f64| (255.0 + (e - 255.0) * f).round() as u8;
    (mix(end.0), mix(end.1), mix(end.2))
}

impl Palette {
    /// Colour of a cell value on the scale (lo, hi).
    pub fn color(&self, v: f64, lo: f64, hi: f64) -> Rgb {
        match self {
            Palette::Viridis => viridis((v - lo) / (hi - lo).max(f64::MIN_POSITIVE)),
            Palette::Diverging => diverging(v, lo.abs().max(hi.abs())),
            Palette::Classes(c) => {
                if v.is_finite() && v >= 0.0 && (v as usize) < c.len() {
                    c[v as usize].1
                } else {
                    (160, 160, 160)
                }
            }
        }
    }
}

/// Colour of hatching lines.
pub const HATCH: Rgb = (20, 20, 20);

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Decimals of tick labels over a range of width `w` (about three significant digits of the step).
fn decimals(w: f64) -> usize {
    if !(w.is_finite() && w > 0.0) {
        return 1;
    }
    (2.0 - w.log10().floor()).clamp(0.0, 9.0) as usize
}

/// Points that fall on the same spot of a 4000 × 4000 grid over the ranges are drawn once (a periodic
/// orbit's strobe points coincide; a large study would otherwise put hundreds of thousands of identical
/// circles in the SVG).
fn thinned(points: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> Vec<(f64, f64)> {
    let (sx, sy) = (4000.0 / (x.1 - x.0).max(f64::MIN_POSITIVE), 4000.0 / (y.1 - y.0).max(f64::MIN_POSITIVE));
    let mut seen = std::collections::HashSet::new();
    points
        .iter()
        .copied()
        .filter(|&(a, b)| seen.insert((((a - x.0) * sx).round() as i64, ((b - y.0) * sy).round() as i64)))
        .collect()
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<Layout, String>
where
    DB::ErrorType: 'static,
{
    let (x0, x1) = p.x_range;
    let (y0, mut y1) = p.y_range;
    // headroom for the legend (upper right), so it covers no data: about one legend row per 4.5 % of the
    // plot height
    let entries = p.series.iter().filter(|s| !s.name.is_empty() && !s.points.is_empty()).count();
    if entries > 0 && p.cells.is_empty() {
        let share = (0.045 * entries as f64 + 0.03).clamp(0.12, 0.6);
        y1 += share / (1.0 - share) * (y1 - y0);
    }
    let right = match (&p.color_scale, &p.palette) {
        (Some(_), Palette::Classes(_)) => 130,
        (Some(_), _) => 90,
        (None, _) => 20,
    };
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 18))
        .margin(8)
        .margin_right(right)
        .x_label_area_size(44)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let (dx, dy) = (decimals(x1 - x0), decimals(y1 - y0));
    let fx = move |v: &f64| format!("{v:.dx$}");
    let fy = move |v: &f64| format!("{v:.dy$}");
    chart
        .configure_mesh()
        .x_labels(7)
        .y_labels(9)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    for &(a, b, c) in &p.bands {
        chart
            .draw_series(std::iter::once(Rectangle::new([(a, y0), (b, y1)], rgb(c).mix(0.18).filled())))
            .map_err(err)?;
    }
    if let Some((lo, hi, _)) = &p.color_scale {
        chart
            .draw_series(p.cells.iter().map(|c| {
                let col = p.palette.color(c.value, *lo, *hi);
                Rectangle::new([(c.x.0, c.y.0), (c.x.1, c.y.1)], rgb(col).filled())
            }))
            .map_err(err)?;
        // hatching: diagonals (lower left to upper right) about 14 px apart, in data coordinates; u, v are
        // the cell's own coordinates in [0, 1], a line is u − v = d
        let hatch = rgb(HATCH).stroke_width(2);
        for c in p.cells.iter().filter(|c| c.hatched) {
            let (w, h) = (c.x.1 - c.x.0, c.y.1 - c.y.0);
            let (a, b) = (chart.backend_coord(&(c.x.0, c.y.0)), chart.backend_coord(&(c.x.1, c.y.1)));
            let size = (a.0 - b.0).abs() + (a.1 - b.1).abs();
            let n = (size / 20).clamp(2, 40);
            for k in 1..n {
                let d = -1.0 + 2.0 * f64::from(k) / f64::from(n);
                let (start, end) =
                    if d >= 0.0 { ((d, 0.0), (1.0, 1.0 - d)) } else { ((0.0, -d), (1.0 + d, 1.0)) };
                let at = |(u, v): (f64, f64)| (c.x.0 + u * w, c.y.0 + v * h);
                chart
                    .draw_series(std::iter::once(PathElement::new(vec![at(start), at(end)], hatch)))
                    .map_err(err)?;
            }
        }
    }
    let mut legend = false;
    for s in &p.series {
        let color = rgb(s.color);
        if matches!(s.style, Style::Line | Style::LinePoints) && s.points.len() > 1 {
            let drawn = chart
                .draw_series(LineSeries::new(s.points.iter().copied(), color.stroke_width(2)))
                .map_err(err)?;
            if !s.name.is_empty() {
                legend = true;
                drawn
                    .label(s.name.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
            }
        }
        if matches!(s.style, Style::Crosses | Style::Rings) {
            let r = s.radius.max(3) as i32;
            let pts = thinned(&s.points, p.x_range, (y0, y1));
            let drawn = if s.style == Style::Crosses {
                chart
                    .draw_series(pts.into_iter().map(|(x, y)| Cross::new((x, y), r, color.stroke_width(2))))
                    .map_err(err)?
            } else {
                chart
                    .draw_series(
                        pts.into_iter().map(|(x, y)| Circle::new((x, y), r as u32, color.stroke_width(2))),
                    )
                    .map_err(err)?
            };
            if !s.name.is_empty() {
                legend = true;
                if s.style == Style::Crosses {
                    drawn
                        .label(s.name.as_str())
                        .legend(move |(x, y)| Cross::new((x + 9, y), 4, color.stroke_width(2)));
                } else {
                    drawn
                        .label(s.name.as_str())
                        .legend(move |(x, y)| Circle::new((x + 9, y), 4, color.stroke_width(2)));
                }
            }
            continue;
        }
        if matches!(s.style, Style::Points | Style::LinePoints) || s.points.len() == 1 {
            let r = s.radius;
            let drawn = chart
                .draw_series(
                    thinned(&s.points, p.x_range, (y0, y1))
                        .into_iter()
                        .map(|(x, y)| Circle::new((x, y), r, color.filled())),
                )
                .map_err(err)?;
            if !s.name.is_empty() && s.style == Style::Points {
                legend = true;
                drawn.label(s.name.as_str()).legend(move |(x, y)| Circle::new((x + 9, y), 4, color.filled()));
            }
        }
    }
    if legend {
        chart
            .configure_series_labels()
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(err)?;
    }
    let plot = chart.plotting_area();
    let (px, py) = plot.get_pixel_range();
    // `px`, `py` are pixels of the whole image; `area` draws relative to its own corner
    let (ox, oy) = area.get_base_pixel();
    let (ax, ay) = ((px.start - ox, px.end - ox), (py.start - oy, py.end - oy));
    for (i, n) in p.notes.iter().enumerate() {
        let at = (ax.0 + 8, ay.0 + 6 + 18 * i as i32);
        let width = 8 * n.chars().count() as i32;
        area.draw(&Rectangle::new(
            [(at.0 - 3, at.1 - 2), (at.0 + width, at.1 + 15)],
            WHITE.mix(0.85).filled(),
        ))
        .map_err(err)?;
        area.draw(&Text::new(n.clone(), at, (FONT, 13).into_font().color(&RGBColor(40, 40, 40))))
            .map_err(err)?;
    }
    if let Some((lo, hi, label)) = &p.color_scale {
        // colour bar right of the plot area
        let bx = ax.1 + 14;
        let (top, bottom) = ay;
        let style = (FONT, 12).into_font().color(&BLACK);
        if let Palette::Classes(classes) = &p.palette {
            // one swatch per class with its name, top down
            for (k, (name, c)) in classes.iter().enumerate() {
                let y = top + 20 * k as i32;
                area.draw(&Rectangle::new([(bx, y), (bx + 14, y + 14)], rgb(*c).filled())).map_err(err)?;
                area.draw(&Text::new(name.clone(), (bx + 18, y), style.clone())).map_err(err)?;
            }
        } else {
            let (slo, shi) = match p.palette {
                Palette::Diverging => (-lo.abs().max(hi.abs()), lo.abs().max(hi.abs())),
                _ => (*lo, *hi),
            };
            let steps = 64;
            for k in 0..steps {
                let t = k as f64 / f64::from(steps - 1);
                let ya = bottom - ((bottom - top) as f64 * (k as f64 / f64::from(steps))) as i32;
                let yb = bottom - ((bottom - top) as f64 * ((k + 1) as f64 / f64::from(steps))) as i32;
                let col = p.palette.color(slo + t * (shi - slo), slo, shi);
                area.draw(&Rectangle::new([(bx, yb), (bx + 14, ya)], rgb(col).filled())).map_err(err)?;
            }
            area.draw(&Text::new(format!("{shi:.3}"), (bx + 16, top), style.clone())).map_err(err)?;
            area.draw(&Text::new(format!("{slo:.3}"), (bx + 16, bottom - 12), style.clone())).map_err(err)?;
        }
        area.draw(&Text::new(label.clone(), (bx - 4, top - 16), style)).map_err(err)?;
    }
    Ok(Layout { px_x: (px.start, px.end), px_y: (py.start, py.end), x_range: p.x_range, y_range: (y0, y1) })
}

fn draw_figure<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure) -> Result<Vec<Layout>, String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let n = f.panels.len().max(1);
    let areas = root.split_evenly((1, n));
    let mut out = Vec::new();
    for (area, p) in areas.iter().zip(&f.panels) {
        out.push(draw_panel(area, p)?);
    }
    root.present().map_err(err)?;
    Ok(out)
}

/// Write `f` as `DIR/NAME.png` and `DIR/NAME.svg`. Each file is written beside its target
/// (`NAME.partial.png`, `NAME.partial.svg`) and renamed over it, so a failed write leaves no truncated
/// figure; an existing regular file or symbolic link is replaced (the link, not what it points to),
/// anything else (a directory, a device, a FIFO) is refused ([`gearsfd::record::target`]).
pub fn write(f: &Figure, dir: &Path) -> Result<Written, String> {
    register_font();
    let size = (SIZE.0.max(480 * f.panels.len() as u32), SIZE.1);
    let png = dir.join(format!("{}.png", f.name));
    let svg = dir.join(format!("{}.svg", f.name));
    for p in [&png, &svg] {
        gearsfd::record::target::check_replaceable(p, true, false).map_err(|e| e.to_string())?;
    }
    // the image format follows the extension: the temporary name keeps `.png`
    let png_tmp = gearsfd::record::target::beside(&png);
    let layout = draw_figure(BitMapBackend::new(&png_tmp, size).into_drawing_area(), f)
        .and_then(|l| {
            std::fs::rename(&png_tmp, &png).map(|()| l).map_err(|e| format!("{}: {e}", png.display()))
        })
        .inspect_err(|_| drop(std::fs::remove_file(&png_tmp)))?;
    let mut text = String::new();
    draw_figure(SVGBackend::with_string(&mut text, size).into_drawing_area(), f)?;
    gearsfd::record::target::write_replacing(&svg, |w| std::io::Write::write_all(w, text.as_bytes()))
        .map_err(|e| format!("{}: {e}", svg.display()))?;
    Ok(Written { name: f.name.clone(), caption: f.caption.clone(), png, svg, layout })
}

/// The SVG of `f` as a string (for the report).
pub fn svg_string(f: &Figure) -> Result<String, String> {
    register_font();
    let size = (SIZE.0.max(480 * f.panels.len() as u32), SIZE.1);
    let mut text = String::new();
    draw_figure(SVGBackend::with_string(&mut text, size).into_drawing_area(), f)?;
    Ok(text)
}
