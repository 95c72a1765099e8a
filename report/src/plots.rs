//! The report's figures, drawn with plotters to PNG (bitmap) and SVG from the same code.
//!
//! A figure is a value implementing [`Figure`]: it draws itself onto any plotters drawing area,
//! and [`save`] renders it twice (`<stem>.png`, `<stem>.svg`). Text is rendered by plotters'
//! `ab_glyph` backend with the DejaVu Sans bytes of the `dejavu` crate, registered once by
//! [`register_fonts`]: no system fonts or fontconfig are needed.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::glyph_text::GlyphText;

pub use crate::glyph_text::FONT;

/// A plan name as a file-name part (of the figures' file names).
pub(crate) fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Colours of the two compared controllers: baseline (LQR/LQG) and proposed (FLQR/FLQG).
pub const BASELINE: RGBColor = RGBColor(31, 119, 180);
pub const PROPOSED: RGBColor = RGBColor(214, 39, 40);
const GRID_BOLD: RGBColor = RGBColor(200, 200, 200);
const GRID_LIGHT: RGBColor = RGBColor(244, 244, 244);
const MISSING: RGBColor = RGBColor(210, 210, 210);

type DrawResult = Result<(), String>;

fn de<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// Registers DejaVu Sans (regular, bold, oblique) as [`FONT`]; idempotent and thread-safe.
pub fn register_fonts() -> anyhow::Result<()> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        let fonts = [
            (FontStyle::Normal, dejavu::sans::regular()),
            (FontStyle::Bold, dejavu::sans::bold()),
            (FontStyle::Oblique, dejavu::sans::oblique()),
            (FontStyle::Italic, dejavu::sans::oblique()),
        ];
        for (style, bytes) in fonts {
            plotters::style::register_font(FONT, style, bytes).map_err(|_| {
                format!(
                    "the bundled DejaVu font ({}) is not a valid font",
                    style.as_str()
                )
            })?;
        }
        Ok(())
    })
    .clone()
    .map_err(anyhow::Error::msg)
}

/// Something that can draw itself on a plotters area of [`Figure::size`] pixels.
pub trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult;
}

/// Renders `fig` to `dir/<stem>.png` and `dir/<stem>.svg`; returns both paths.
pub fn save(fig: &impl Figure, dir: &Path, stem: &str) -> anyhow::Result<Vec<PathBuf>> {
    register_fonts()?;
    std::fs::create_dir_all(dir)?;
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    {
        // Text set by `GlyphText`: plotters places each glyph at a truncated pen position.
        let root = GlyphText(BitMapBackend::new(&png, fig.size())).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| anyhow::anyhow!("{stem}.png: {e:?}"))?;
        fig.draw(&root)
            .map_err(|e| anyhow::anyhow!("{stem}.png: {e}"))?;
        root.present()
            .map_err(|e| anyhow::anyhow!("{stem}.png: {e:?}"))?;
    }
    {
        let root = SVGBackend::new(&svg, fig.size()).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| anyhow::anyhow!("{stem}.svg: {e:?}"))?;
        fig.draw(&root)
            .map_err(|e| anyhow::anyhow!("{stem}.svg: {e}"))?;
        root.present()
            .map_err(|e| anyhow::anyhow!("{stem}.svg: {e:?}"))?;
    }
    Ok(vec![png, svg])
}

fn font(size: f64) -> TextStyle<'static> {
    (FONT, size).into_font().into()
}

fn bold(size: f64) -> TextStyle<'static> {
    (FONT, size).into_font().style(FontStyle::Bold).into()
}

/// Smallest and largest finite value; `None` when there is none.
fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.filter(|v| v.is_finite()).fold(None, |r, v| match r {
        None => Some((v, v)),
        Some((lo, hi)) => Some((v.min(lo), v.max(hi))),
    })
}

/// Finite `[lo, hi]` of the values with 5 % padding (a unit-wide range around a constant).
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let Some((lo, hi)) = finite_range(values) else {
        return (-1.0, 1.0);
    };
    if hi - lo <= 1e-12 * (1.0 + lo.abs()) {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - d, hi + d);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Axis tick text: 4 significant digits without trailing zeros; float noise around 0 is "0".
fn tick_label(v: f64) -> String {
    let a = v.abs();
    if a < 1e-12 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        four_significant(v)
    }
}

/// `v` (with 1e-3 ≤ |v| < 1e5) in fixed notation with 4 significant digits, trailing zeros and
/// a trailing point removed: 0.05200 → "0.052", 1234.0 → "1234".
pub(super) fn four_significant(v: f64) -> String {
    let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// One curve of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub color: RGBColor,
    pub points: Vec<(f64, f64)>,
}

/// One panel of [`StackedLines`]: a y axis (label with unit) and its curves.
#[derive(Debug, Clone)]
pub struct Panel {
    pub y_label: String,
    pub series: Vec<Series>,
}

/// Panels stacked vertically over a shared time axis (Figs. 6 and 7).
#[derive(Debug, Clone)]
pub struct StackedLines {
    pub title: String,
    pub x_label: String,
    pub panels: Vec<Panel>,
    /// Vertical dashed lines at these times (the disturbance instants), labelled once.
    pub markers: Vec<f64>,
    pub marker_label: String,
}

/// Width of the legend column right of the data (the legend never covers a curve).
const LEGEND_WIDTH: u32 = 320;

impl StackedLines {
    /// Legend entries, once per label in first-drawn order: (label, colour, dashed).
    fn legend_entries(&self) -> Vec<(String, RGBColor, bool)> {
        let mut out: Vec<(String, RGBColor, bool)> = Vec::new();
        for s in self.panels.iter().flat_map(|p| &p.series) {
            if !out.iter().any(|e| e.0 == s.label) {
                out.push((s.label.clone(), s.color, false));
            }
        }
        if !self.markers.is_empty() && !self.marker_label.is_empty() {
            out.push((self.marker_label.clone(), RGBColor(90, 90, 90), true));
        }
        out
    }

    /// The legend as a column of entries at the top of `area`.
    fn draw_legend<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let left = Pos::new(HPos::Left, VPos::Center);
        for (k, (label, color, dashed)) in self.legend_entries().iter().enumerate() {
            let y = 24 + 26 * k as i32;
            if *dashed {
                for x in [10, 22] {
                    area.draw(&PathElement::new(
                        vec![(x, y), (x + 8, y)],
                        color.stroke_width(1),
                    ))
                    .map_err(de)?;
                }
            } else {
                area.draw(&PathElement::new(
                    vec![(6, y), (34, y)],
                    color.stroke_width(3),
                ))
                .map_err(de)?;
            }
            area.draw(&Text::new(fit_legend(label), (42, y), font(15.0).pos(left)))
                .map_err(de)?;
        }
        Ok(())
    }
}

/// Characters of a legend label that fit the legend column at 15 px.
const LEGEND_CHARS: usize = 34;

/// `label`, cut with `…` to fit the legend column (the full name is in the report's tables).
fn fit_legend(label: &str) -> String {
    if label.chars().count() <= LEGEND_CHARS {
        label.to_string()
    } else {
        let head: String = label.chars().take(LEGEND_CHARS - 1).collect();
        format!("{head}…")
    }
}

impl Figure for StackedLines {
    fn size(&self) -> (u32, u32) {
        (
            1200 + LEGEND_WIDTH,
            230 * self.panels.len().max(1) as u32 + 60,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let titled = root.titled(&self.title, bold(24.0)).map_err(de)?;
        let (w, _) = titled.dim_in_pixel();
        let (area, legend) = titled.split_horizontally(w.saturating_sub(LEGEND_WIDTH));
        self.draw_legend(&legend)?;
        let (x0, x1) = {
            let ts = self
                .panels
                .iter()
                .flat_map(|p| p.series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
            match finite_range(ts) {
                Some((lo, hi)) if hi > lo => (lo, hi),
                _ => (0.0, 1.0),
            }
        };
        let n = self.panels.len().max(1);
        let rows = area.split_evenly((n, 1));
        for (i, (panel, cell)) in self.panels.iter().zip(rows.iter()).enumerate() {
            let last = i + 1 == n;
            let (y0, y1) = padded_range(
                panel
                    .series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.1)),
            );
            let mut chart = ChartBuilder::on(cell)
                .margin_left(10)
                .margin_right(20)
                .margin_top(8)
                .margin_bottom(4)
                .x_label_area_size(if last { 50 } else { 24 })
                .y_label_area_size(90)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(de)?;
            let mut mesh = chart.configure_mesh();
            mesh.bold_line_style(GRID_BOLD)
                .light_line_style(GRID_LIGHT)
                .label_style(font(15.0))
                .axis_desc_style(font(17.0))
                .y_desc(panel.y_label.as_str())
                .y_label_formatter(&|v| tick_label(*v))
                .x_label_formatter(&|v| tick_label(*v));
            if last {
                mesh.x_desc(self.x_label.as_str());
            }
            mesh.draw().map_err(de)?;
            for &tm in &self.markers {
                let style = RGBColor(90, 90, 90).stroke_width(1);
                chart
                    .draw_series(DashedLineSeries::new(vec![(tm, y0), (tm, y1)], 6, 4, style))
                    .map_err(de)?;
            }
            for s in &panel.series {
                chart
                    .draw_series(LineSeries::new(
                        s.points.iter().copied().filter(|p| p.1.is_finite()),
                        s.color.stroke_width(2),
                    ))
                    .map_err(de)?;
            }
        }
        Ok(())
    }
}

/// Colour scales for [`Heatmap`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Palette {
    /// Perceptually uniform, for one-sided quantities (the HGO scan metric).
    Viridis,
    /// Blue–white–red around the midpoint, for signed quantities (the fuzzy surface).
    Diverging,
}

impl Palette {
    fn color(self, v: f64, lo: f64, hi: f64) -> RGBColor {
        let s = if hi > lo {
            ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        match self {
            Palette::Viridis => ViridisRGB.get_color_normalized(s as f32, 0.0, 1.0),
            Palette::Diverging => {
                let lerp = |a: (f64, f64, f64), b: (f64, f64, f64), u: f64| {
                    RGBColor(
                        (a.0 + (b.0 - a.0) * u).round() as u8,
                        (a.1 + (b.1 - a.1) * u).round() as u8,
                        (a.2 + (b.2 - a.2) * u).round() as u8,
                    )
                };
                let blue = (59.0, 76.0, 192.0);
                let white = (245.0, 245.0, 245.0);
                let red = (180.0, 4.0, 38.0);
                if s < 0.5 {
                    lerp(blue, white, s / 0.5)
                } else {
                    lerp(white, red, (s - 0.5) / 0.5)
                }
            }
        }
    }
}

fn luminance(c: RGBColor) -> f64 {
    (0.299 * c.0 as f64 + 0.587 * c.1 as f64 + 0.114 * c.2 as f64) / 255.0
}

/// Cell edges around sorted cell centres (half-way between neighbours; ±½ for a single cell).
fn edges(centres: &[f64]) -> Vec<f64> {
    let n = centres.len();
    if n == 0 {
        return vec![0.0, 1.0];
    }
    if n == 1 {
        return vec![centres[0] - 0.5, centres[0] + 0.5];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(centres[0] - 0.5 * (centres[1] - centres[0]));
    for w in centres.windows(2) {
        e.push(0.5 * (w[0] + w[1]));
    }
    e.push(centres[n - 1] + 0.5 * (centres[n - 1] - centres[n - 2]));
    e
}

/// Grids with at most this many values per axis get a tick at every value ([`Heatmap::from_points`]).
pub const MAX_VALUE_TICKS: usize = 16;

/// A grid of coloured cells with a colour bar: the fuzzy surface and the HGO scan.
#[derive(Debug, Clone)]
pub struct Heatmap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub colorbar_label: String,
    /// Cell centres, increasing.
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    /// `values[iy][ix]`; `None` draws a grey cell marked "failed".
    pub values: Vec<Vec<Option<f64>>>,
    pub palette: Palette,
    /// Write each cell's value in it (small grids only).
    pub annotate: bool,
    /// Outline this cell (x, y centre) in black: the paper's choice.
    pub highlight: Option<(f64, f64)>,
    /// Force a symmetric colour range around 0 (signed data).
    pub symmetric: bool,
    /// Optional iso-lines drawn through the grid at these values (marching squares).
    pub contours: Vec<f64>,
    /// Ticks at the cell centres, labelled with their values (a sweep's grid), instead of
    /// plotters' round numbers.
    pub value_ticks: bool,
}

impl Heatmap {
    /// A map of scattered grid points `(x, y, value)`: the cell centres are the distinct
    /// coordinates, increasing; a grid position without a point is `None` like a failed one.
    /// No annotation, highlight, symmetry or contours (set the fields after).
    pub fn from_points(
        title: &str,
        x_label: &str,
        y_label: &str,
        colorbar_label: &str,
        points: &[(f64, f64, Option<f64>)],
        palette: Palette,
    ) -> Heatmap {
        let sorted = |mut v: Vec<f64>| {
            v.retain(|x| x.is_finite());
            v.sort_by(f64::total_cmp);
            v.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * (1.0 + b.abs()));
            v
        };
        let xs = sorted(points.iter().map(|p| p.0).collect());
        let ys = sorted(points.iter().map(|p| p.1).collect());
        let index = |axis: &[f64], v: f64| {
            axis.iter()
                .position(|c| (c - v).abs() <= 1e-9 * (1.0 + v.abs()))
        };
        let mut values = vec![vec![None; xs.len()]; ys.len()];
        for &(x, y, v) in points {
            if let (Some(ix), Some(iy)) = (index(&xs, x), index(&ys, y)) {
                values[iy][ix] = v;
            }
        }
        let (xs_len, ys_len) = (xs.len(), ys.len());
        Heatmap {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            colorbar_label: colorbar_label.to_string(),
            xs,
            ys,
            values,
            palette,
            annotate: false,
            highlight: None,
            symmetric: false,
            contours: vec![],
            value_ticks: xs_len.max(ys_len) <= MAX_VALUE_TICKS,
        }
    }

    /// A tick and its value under each column and left of each row, on `area` (the chart's
    /// parent, since the plotting area clips what lies outside it).
    fn draw_value_ticks<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        pixel: impl Fn(f64, f64) -> (i32, i32),
        (x0, y0): (f64, f64),
    ) -> DrawResult {
        let base = area.get_base_pixel();
        let at = |x: f64, y: f64| {
            let p = pixel(x, y);
            (p.0 - base.0, p.1 - base.1)
        };
        let top = Pos::new(HPos::Center, VPos::Top);
        for &x in &self.xs {
            let (px, py) = at(x, y0);
            area.draw(&PathElement::new(vec![(px, py), (px, py + 6)], BLACK))
                .map_err(de)?;
            area.draw(&Text::new(tick_label(x), (px, py + 9), font(16.0).pos(top)))
                .map_err(de)?;
        }
        let right = Pos::new(HPos::Right, VPos::Center);
        for &y in &self.ys {
            let (px, py) = at(x0, y);
            area.draw(&PathElement::new(vec![(px - 6, py), (px, py)], BLACK))
                .map_err(de)?;
            area.draw(&Text::new(
                tick_label(y),
                (px - 9, py),
                font(16.0).pos(right),
            ))
            .map_err(de)?;
        }
        Ok(())
    }

    fn range(&self) -> (f64, f64) {
        let vals = self.values.iter().flatten().flatten().copied();
        let Some((lo, hi)) = finite_range(vals) else {
            return (0.0, 1.0);
        };
        if self.symmetric {
            let m = lo.abs().max(hi.abs()).max(1e-12);
            return (-m, m);
        }
        if hi <= lo {
            return (lo - 0.5, hi + 0.5);
        }
        (lo, hi)
    }

    fn contour_segments(&self, level: f64) -> Vec<[(f64, f64); 2]> {
        let mut out = Vec::new();
        for iy in 0..self.ys.len().saturating_sub(1) {
            for ix in 0..self.xs.len().saturating_sub(1) {
                let corner = |dx: usize, dy: usize| -> Option<(f64, f64, f64)> {
                    let v = self.values.get(iy + dy)?.get(ix + dx)?.as_ref().copied()?;
                    Some((self.xs[ix + dx], self.ys[iy + dy], v))
                };
                let (Some(a), Some(b), Some(c), Some(d)) =
                    (corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1))
                else {
                    continue;
                };
                // Crossings on the four edges of the cell, in order a-b, b-c, c-d, d-a.
                let mut pts = Vec::with_capacity(4);
                for (p, q) in [(a, b), (b, c), (c, d), (d, a)] {
                    if (p.2 - level) * (q.2 - level) < 0.0 {
                        let s = (level - p.2) / (q.2 - p.2);
                        pts.push((p.0 + s * (q.0 - p.0), p.1 + s * (q.1 - p.1)));
                    }
                }
                if pts.len() == 2 {
                    out.push([pts[0], pts[1]]);
                } else if pts.len() == 4 {
                    out.push([pts[0], pts[1]]);
                    out.push([pts[2], pts[3]]);
                }
            }
        }
        out
    }
}

impl Figure for Heatmap {
    fn size(&self) -> (u32, u32) {
        (1000, 800)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let area = root.titled(&self.title, bold(22.0)).map_err(de)?;
        let (w, _) = area.dim_in_pixel();
        let (main, bar) = area.split_horizontally(w.saturating_sub(180));
        let ex = edges(&self.xs);
        let ey = edges(&self.ys);
        let (vlo, vhi) = self.range();
        let mut chart = ChartBuilder::on(&main)
            .margin(15)
            .x_label_area_size(55)
            .y_label_area_size(80)
            .build_cartesian_2d(ex[0]..ex[ex.len() - 1], ey[0]..ey[ey.len() - 1])
            .map_err(de)?;
        let mut mesh = chart.configure_mesh();
        mesh.disable_mesh()
            .label_style(font(16.0))
            .axis_desc_style(font(18.0))
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| tick_label(*v));
        if self.value_ticks {
            // Ticks at the swept values (cell centres) instead of round numbers between them.
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(de)?;
        if self.value_ticks {
            self.draw_value_ticks(&main, |x, y| chart.backend_coord(&(x, y)), (ex[0], ey[0]))?;
        }
        let mut cells = Vec::new();
        let mut failed = Vec::new();
        let mut labels = Vec::new();
        for (iy, row) in self.values.iter().enumerate().take(self.ys.len()) {
            for (ix, v) in row.iter().enumerate().take(self.xs.len()) {
                let rect = [(ex[ix], ey[iy]), (ex[ix + 1], ey[iy + 1])];
                let centre = (self.xs[ix], self.ys[iy]);
                match v {
                    Some(v) if v.is_finite() => {
                        let c = self.palette.color(*v, vlo, vhi);
                        cells.push(Rectangle::new(rect, c.filled()));
                        if self.annotate {
                            let ink: &'static RGBColor =
                                if luminance(c) > 0.5 { &BLACK } else { &WHITE };
                            labels.push((tick_label(*v), centre, ink));
                        }
                    }
                    other => {
                        cells.push(Rectangle::new(rect, MISSING.filled()));
                        if other.is_none() {
                            // A failed point is crossed out, so that it differs from ∞ in print.
                            failed.push(PathElement::new(vec![rect[0], rect[1]], BLACK.mix(0.6)));
                            let (a, b) = ((rect[0].0, rect[1].1), (rect[1].0, rect[0].1));
                            failed.push(PathElement::new(vec![a, b], BLACK.mix(0.6)));
                        }
                        if self.annotate {
                            let what = if other.is_some() { "∞" } else { "failed" };
                            labels.push((what.to_string(), centre, &BLACK));
                        }
                    }
                }
            }
        }
        chart.draw_series(cells).map_err(de)?;
        chart.draw_series(failed).map_err(de)?;
        for level in &self.contours {
            let segs = self.contour_segments(*level);
            chart
                .draw_series(
                    segs.into_iter()
                        .map(|s| PathElement::new(s.to_vec(), BLACK.mix(0.55).stroke_width(1))),
                )
                .map_err(de)?;
        }
        let centred = Pos::new(HPos::Center, VPos::Center);
        chart
            .draw_series(
                labels
                    .into_iter()
                    .map(|(text, at, ink)| Text::new(text, at, font(15.0).color(ink).pos(centred))),
            )
            .map_err(de)?;
        if let Some((hx, hy)) = self.highlight {
            let ix = self.xs.iter().position(|x| (x - hx).abs() < 1e-9);
            let iy = self.ys.iter().position(|y| (y - hy).abs() < 1e-9);
            if let (Some(ix), Some(iy)) = (ix, iy) {
                let rect = [(ex[ix], ey[iy]), (ex[ix + 1], ey[iy + 1])];
                chart
                    .draw_series(std::iter::once(Rectangle::new(rect, BLACK.stroke_width(4))))
                    .map_err(de)?;
            }
        }

        // Colour bar: a column of thin cells over the value range, labelled on its right.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(15)
            .margin_bottom(70)
            .margin_left(10)
            .margin_right(20)
            .right_y_label_area_size(85)
            .build_cartesian_2d(0.0..1.0, vlo..vhi)
            .map_err(de)?
            .set_secondary_coord(0.0..1.0, vlo..vhi);
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .disable_y_axis()
            .draw()
            .map_err(de)?;
        cb.configure_secondary_axes()
            .label_style(font(14.0))
            .axis_desc_style(font(16.0))
            .y_desc(self.colorbar_label.as_str())
            .y_label_formatter(&|v| tick_label(*v))
            .draw()
            .map_err(de)?;
        let steps = 200;
        cb.draw_series((0..steps).map(|k| {
            let a = vlo + (vhi - vlo) * k as f64 / steps as f64;
            let b = vlo + (vhi - vlo) * (k + 1) as f64 / steps as f64;
            let c = self.palette.color(0.5 * (a + b), vlo, vhi);
            Rectangle::new([(0.0, a), (1.0, b)], c.filled())
        }))
        .map_err(de)?;
        Ok(())
    }
}

/// A surface `z = values[iy][ix]` over the (x, y) grid seen in perspective (the paper's Fig. 3
/// view), cells coloured by value and painted back to front.
#[derive(Debug, Clone)]
pub struct Surface3d {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub z_label: String,
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub values: Vec<Vec<f64>>,
    pub palette: Palette,
    /// Colour range symmetric around 0.
    pub symmetric: bool,
}

impl Figure for Surface3d {
    fn size(&self) -> (u32, u32) {
        (900, 800)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let area = root.titled(&self.title, bold(22.0)).map_err(de)?;
        let (x0, x1) = (self.xs[0], self.xs[self.xs.len() - 1]);
        let (y0, y1) = (self.ys[0], self.ys[self.ys.len() - 1]);
        let (mut vlo, mut vhi) = match finite_range(self.values.iter().flatten().copied()) {
            Some((lo, hi)) if hi > lo => (lo, hi),
            _ => (-1.0, 1.0),
        };
        if self.symmetric {
            let m = vlo.abs().max(vhi.abs());
            (vlo, vhi) = (-m, m);
        }
        // plotters' 3D y axis is the vertical one: (x, value, y).
        let mut chart = ChartBuilder::on(&area)
            .margin(30)
            .build_cartesian_3d(x0..x1, vlo..vhi, y0..y1)
            .map_err(de)?;
        chart.with_projection(|mut p| {
            p.yaw = -0.8;
            p.pitch = 0.45;
            p.scale = 0.8;
            p.into_matrix()
        });
        chart
            .configure_axes()
            .label_style(font(14.0))
            .bold_grid_style(GRID_BOLD)
            .light_grid_style(GRID_LIGHT)
            .max_light_lines(1)
            .x_formatter(&|v| tick_label(*v))
            .y_formatter(&|v| tick_label(*v))
            .z_formatter(&|v| tick_label(*v))
            .draw()
            .map_err(de)?;
        let mut cells = Vec::new();
        for iy in 0..self.ys.len().saturating_sub(1) {
            for ix in 0..self.xs.len().saturating_sub(1) {
                let v = |dx: usize, dy: usize| self.values[iy + dy][ix + dx];
                let c = [v(0, 0), v(1, 0), v(1, 1), v(0, 1)];
                if c.iter().any(|v| !v.is_finite()) {
                    continue;
                }
                let mean = c.iter().sum::<f64>() / 4.0;
                let (xa, xb, ya, yb) = (self.xs[ix], self.xs[ix + 1], self.ys[iy], self.ys[iy + 1]);
                let centre = (0.5 * (xa + xb), mean, 0.5 * (ya + yb));
                let depth = chart
                    .as_coord_spec()
                    .projected_depth(&centre.0, &centre.1, &centre.2);
                let pts = vec![
                    (xa, c[0], ya),
                    (xb, c[1], ya),
                    (xb, c[2], yb),
                    (xa, c[3], yb),
                ];
                cells.push((depth, pts, self.palette.color(mean, vlo, vhi)));
            }
        }
        // Painter's algorithm: farthest first.
        cells.sort_by_key(|c| std::cmp::Reverse(c.0));
        for (_, pts, color) in cells {
            let mut outline = pts.clone();
            outline.push(pts[0]);
            chart
                .draw_series(std::iter::once(Polygon::new(pts, color.filled())))
                .map_err(de)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    outline,
                    BLACK.mix(0.25).stroke_width(1),
                )))
                .map_err(de)?;
        }
        // plotters' 3D axes have no titles: place each beside the floor edge nearer the viewer
        // (lower on the screen), and the value's title above the left-most vertical edge.
        let (dx, dy, dv) = (x1 - x0, y1 - y0, vhi - vlo);
        let px = |p: (f64, f64, f64)| chart.as_coord_spec().translate(&p);
        let lower = |a: (f64, f64, f64), b: (f64, f64, f64)| if px(a).1 >= px(b).1 { a } else { b };
        let xm = 0.5 * (x0 + x1);
        let ym = 0.5 * (y0 + y1);
        let x_at = lower((xm, vlo, y0 - 0.25 * dy), (xm, vlo, y1 + 0.25 * dy));
        let y_at = lower((x0 - 0.25 * dx, vlo, ym), (x1 + 0.25 * dx, vlo, ym));
        let corners = [(x0, y0), (x0, y1), (x1, y0), (x1, y1)];
        let left = corners
            .iter()
            .min_by_key(|(x, y)| px((*x, vhi, *y)).0)
            .copied()
            .unwrap_or((x0, y0));
        let z_at = (left.0, vhi + 0.12 * dv, left.1);
        let labels = [
            (self.x_label.as_str(), x_at),
            (self.y_label.as_str(), y_at),
            (self.z_label.as_str(), z_at),
        ];
        chart
            .draw_series(labels.into_iter().map(|(text, at)| {
                Text::new(
                    text.to_string(),
                    at,
                    font(17.0).pos(Pos::new(HPos::Center, VPos::Center)),
                )
            }))
            .map_err(de)?;
        Ok(())
    }
}

/// Two figures side by side (Fig. 3: the 3D view and the heat map).
#[derive(Debug, Clone)]
pub struct SideBySide<A, B> {
    pub left: A,
    pub right: B,
}

impl<A: Figure, B: Figure> Figure for SideBySide<A, B> {
    fn size(&self) -> (u32, u32) {
        let (a, b) = (self.left.size(), self.right.size());
        (a.0 + b.0, a.1.max(b.1))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let (l, r) = root.split_horizontally(self.left.size().0);
        self.left.draw(&l)?;
        self.right.draw(&r)
    }
}

/// One quantity of [`IntervalPanels`]: per group a mean with a 95 % interval, and the paper's value.
#[derive(Debug, Clone)]
pub struct IntervalPanel {
    pub title: String,
    pub y_label: String,
    /// `(group name, colour, mean, lo, hi)`; NaN bounds draw the mean only.
    pub groups: Vec<(String, RGBColor, f64, f64, f64)>,
    /// The paper's value per group (same order), if any.
    pub paper: Vec<Option<f64>>,
}

/// A grid of small panels of error bars (the Monte Carlo intervals).
#[derive(Debug, Clone)]
pub struct IntervalPanels {
    pub title: String,
    pub columns: usize,
    pub panels: Vec<IntervalPanel>,
}

impl Figure for IntervalPanels {
    fn size(&self) -> (u32, u32) {
        let cols = self.columns.max(1) as u32;
        let rows = self.panels.len().div_ceil(self.columns.max(1)).max(1) as u32;
        (400 * cols, 300 * rows + 90)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let area = root.titled(&self.title, bold(22.0)).map_err(de)?;
        let (w, h) = area.dim_in_pixel();
        let (grid_area, legend) = area.split_vertically(h.saturating_sub(36));
        let cols = self.columns.max(1);
        let rows = self.panels.len().div_ceil(cols).max(1);
        let cells = grid_area.split_evenly((rows, cols));
        for (p, cell) in self.panels.iter().zip(cells.iter()) {
            let values = p
                .groups
                .iter()
                .flat_map(|g| [g.2, g.3, g.4])
                .chain(p.paper.iter().flatten().copied());
            let (y0, y1) = padded_range(values);
            let n = p.groups.len().max(1) as u32;
            let names: Vec<String> = p.groups.iter().map(|g| g.0.clone()).collect();
            let mut chart = ChartBuilder::on(cell)
                .caption(&p.title, bold(16.0))
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(75)
                .build_cartesian_2d((0u32..n - 1).into_segmented(), y0..y1)
                .map_err(de)?;
            let fmt = |v: &SegmentValue<u32>| match v {
                SegmentValue::CenterOf(i) => names.get(*i as usize).cloned().unwrap_or_default(),
                _ => String::new(),
            };
            chart
                .configure_mesh()
                .disable_x_mesh()
                .bold_line_style(GRID_BOLD)
                .light_line_style(GRID_LIGHT)
                .label_style(font(14.0))
                .axis_desc_style(font(15.0))
                .y_desc(p.y_label.as_str())
                .x_label_formatter(&fmt)
                .y_label_formatter(&|v| tick_label(*v))
                .draw()
                .map_err(de)?;
            for (i, g) in p.groups.iter().enumerate() {
                let key = SegmentValue::CenterOf(i as u32);
                let (mean, lo, hi) = (g.2, g.3, g.4);
                if let Some(Some(pv)) = p.paper.get(i) {
                    chart
                        .draw_series(std::iter::once(Cross::new(
                            (key.clone(), *pv),
                            8,
                            BLACK.stroke_width(3),
                        )))
                        .map_err(de)?;
                }
                if !mean.is_finite() {
                    // Every seed failed or never settled (∞): say so instead of an empty slot.
                    chart
                        .draw_series(std::iter::once(Text::new(
                            "no finite value",
                            (key.clone(), 0.5 * (y0 + y1)),
                            font(14.0)
                                .color(&g.1)
                                .pos(Pos::new(HPos::Center, VPos::Center)),
                        )))
                        .map_err(de)?;
                    continue;
                }
                if lo.is_finite() && hi.is_finite() {
                    chart
                        .draw_series(std::iter::once(ErrorBar::new_vertical(
                            key.clone(),
                            lo,
                            mean,
                            hi,
                            g.1.stroke_width(3),
                            14,
                        )))
                        .map_err(de)?;
                }
                chart
                    .draw_series(std::iter::once(Circle::new((key, mean), 6, g.1.filled())))
                    .map_err(de)?;
            }
        }
        // One legend for the whole figure.
        let y = 18;
        let x = (w / 2).saturating_sub(260) as i32;
        legend
            .draw(&Circle::new((x, y), 6, BLACK.filled()))
            .map_err(de)?;
        legend
            .draw(&PathElement::new(
                vec![(x, y - 12), (x, y + 12)],
                BLACK.stroke_width(3),
            ))
            .map_err(de)?;
        legend
            .draw(&Text::new(
                "mean ± 95 % interval (Student t) over seeds",
                (x + 16, y),
                font(16.0).pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(de)?;
        let x2 = x + 400;
        legend
            .draw(&Cross::new((x2, y), 8, BLACK.stroke_width(3)))
            .map_err(de)?;
        legend
            .draw(&Text::new(
                "paper (single run)",
                (x2 + 16, y),
                font(16.0).pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(de)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_edges_lie_half_way_between_centres() {
        assert_eq!(edges(&[5.0, 6.0, 7.0]), vec![4.5, 5.5, 6.5, 7.5]);
        assert_eq!(edges(&[2.0]), vec![1.5, 2.5]);
    }

    #[test]
    fn diverging_palette_is_white_at_the_midpoint_and_saturated_at_the_ends() {
        let p = Palette::Diverging;
        assert_eq!(p.color(0.0, -1.0, 1.0), RGBColor(245, 245, 245));
        assert_eq!(p.color(-1.0, -1.0, 1.0), RGBColor(59, 76, 192));
        assert_eq!(p.color(5.0, -1.0, 1.0), RGBColor(180, 4, 38));
    }

    #[test]
    fn contour_of_a_plane_is_a_straight_line_at_the_level() {
        // v = x on a 3x3 grid: the 0.5 iso-line is x = 0.5 for every cell row.
        let xs = vec![0.0, 1.0, 2.0];
        let h = Heatmap {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            colorbar_label: String::new(),
            xs: xs.clone(),
            ys: xs.clone(),
            values: (0..3)
                .map(|_| xs.iter().map(|&x| Some(x)).collect())
                .collect(),
            palette: Palette::Viridis,
            annotate: false,
            highlight: None,
            symmetric: false,
            contours: vec![0.5],
            value_ticks: false,
        };
        let segs = h.contour_segments(0.5);
        assert_eq!(segs.len(), 2);
        for s in segs {
            assert!(s.iter().all(|p| (p.0 - 0.5).abs() < 1e-12));
        }
    }

    #[test]
    fn scattered_points_become_a_sorted_grid_with_gaps_as_failed() {
        let pts = [
            (2.0, 10.0, Some(4.0)),
            (1.0, 10.0, Some(3.0)),
            (1.0, 20.0, None),
            (2.0, 20.0 + 1e-12, Some(f64::INFINITY)),
        ];
        let h = Heatmap::from_points("t", "x", "y", "v", &pts[..3], Palette::Viridis);
        assert_eq!(
            (h.xs.clone(), h.ys.clone()),
            (vec![1.0, 2.0], vec![10.0, 20.0])
        );
        assert_eq!(h.values, vec![vec![Some(3.0), Some(4.0)], vec![None, None]]);
        assert!(h.value_ticks);
        // A coordinate within round-off of another is the same grid line.
        let h = Heatmap::from_points("t", "x", "y", "v", &pts, Palette::Viridis);
        assert_eq!(h.ys.len(), 2);
        assert_eq!(h.values[1][1], Some(f64::INFINITY));
    }

    #[test]
    fn long_legend_labels_are_cut_to_the_legend_column() {
        assert_eq!(fit_legend("LQG"), "LQG");
        let long = "theta1_start=10deg,theta2_start=2deg#seed1";
        let cut = fit_legend(long);
        assert_eq!(cut.chars().count(), LEGEND_CHARS);
        assert!(cut.ends_with('…') && long.starts_with(cut.trim_end_matches('…')));
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(-5.6e-17), "0");
        assert_eq!(tick_label(0.25), "0.25");
        assert_eq!(tick_label(8.0), "8");
        assert_eq!(tick_label(0.30000000000000004), "0.3");
        assert_eq!(tick_label(120.0), "120");
        assert_eq!(tick_label(2.5e-5), "2.5e-5");
    }
}
