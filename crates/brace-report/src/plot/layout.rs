//! Layout: data ranges and ticks, the pixel layout of an axis pair, grid and axis labels, and
//! legends placed in the emptiest corner of a plot.

use super::text::{Rot, Txt, put_text, text_size};
use super::{AXIS, GRID, GRID_LIGHT, Ink, LEGEND_PX, Result, Style, TICK_PX, draw_err};
use plotters::coord::Shift;
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

/// Extent of the finite values, if any.
pub(super) fn finite_extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values.into_iter().filter(|v| v.is_finite()).fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// A drawable range from a data extent: `frac` of the span added on each side; a constant value
/// gets +-10 % of itself (+-1 around zero); no data gives 0..1.
pub(super) fn padded_range(extent: Option<(f64, f64)>, frac: f64) -> Result<(f64, f64)> {
    let Some((lo, hi)) = extent else { return Ok((0.0, 1.0)) };
    let span = hi - lo;
    if !span.is_finite() {
        bail!("data range {lo:e} .. {hi:e} is too large to plot");
    }
    let mag = lo.abs().max(hi.abs());
    if span <= mag * 1e-12 || span == 0.0 {
        let p = if mag == 0.0 { 1.0 } else { mag * 0.1 };
        return Ok((lo - p, hi + p));
    }
    Ok((lo - frac * span, hi + frac * span))
}

/// The tick positions plotters' mesh uses for `n` labels over lo..hi.
pub(super) fn ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    RangedCoordf64::from(lo..hi).key_points(n.max(2))
}

/// Tick label formatter with the same number of decimals on every tick of an axis, switching to
/// scientific notation for very large or very small magnitudes.
pub(super) fn tick_formatter(lo: f64, hi: f64, n: usize) -> impl Fn(&f64) -> String {
    let kp = ticks(lo, hi, n);
    let step = if kp.len() >= 2 { (kp[1] - kp[0]).abs() } else { (hi - lo).abs() };
    let step = if step > 0.0 && step.is_finite() { step } else { 1.0 };
    let mag = lo.abs().max(hi.abs());
    let sci = !(1e-3..1e5).contains(&mag);
    let exp = if sci && mag > 0.0 { mag.log10().floor() as i32 } else { 0 };
    let step_exp = (step.log10() + 1e-9).floor() as i32;
    let decimals = if sci { (exp - step_exp).clamp(0, 6) } else { (-step_exp).clamp(0, 10) } as usize;
    move |v: &f64| {
        // Snap values that are zero up to rounding, so no "-0.00" or "3e-17".
        let v = if v.abs() < step * 1e-6 { 0.0 } else { *v };
        if sci && v != 0.0 { format!("{:.*}e{}", decimals, v / 10f64.powi(exp), exp) } else { format!("{v:.decimals$}") }
    }
}

/// Widest tick label (in pixels) an axis over lo..hi with `n` labels will show.
pub(super) fn max_tick_width(lo: f64, hi: f64, n: usize) -> u32 {
    let f = tick_formatter(lo, hi, n);
    ticks(lo, hi, n).iter().map(|v| text_size(&f(v), TICK_PX).0).max().unwrap_or(0)
}

/// Split a series into runs of consecutive finite points.
pub(super) fn finite_runs(x: &[f64], y: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let pts: Vec<(f64, f64)> = x.iter().copied().zip(y.iter().copied()).collect();
    pts.split(|p| !(p.0.is_finite() && p.1.is_finite())).filter(|r| !r.is_empty()).map(|r| r.to_vec()).collect()
}

/// Pixel layout of one chart inside its area: margins and label-area sizes.
#[derive(Clone, Copy, Debug)]
pub(super) struct Layout {
    pub top: u32,
    pub right: u32,
    pub left: u32,
    pub bottom: u32,
    /// Height of the x label area and width of the y label area.
    pub x_area: u32,
    pub y_area: u32,
}

impl Layout {
    pub fn plot_px(&self, area: (u32, u32)) -> (f64, f64) {
        let w = area.0 as f64 - (self.left + self.right + self.y_area) as f64;
        let h = area.1 as f64 - (self.top + self.bottom + self.x_area) as f64;
        (w.max(10.0), h.max(10.0))
    }
    pub fn build<'a, DB: DrawingBackend>(&self, area: &'a DrawingArea<DB, Shift>, view: &View) -> Result<Chart2d<'a, DB>> {
        let mut b = ChartBuilder::on(area);
        b.margin_top(self.top).margin_right(self.right).margin_left(self.left).margin_bottom(self.bottom);
        b.x_label_area_size(self.x_area).y_label_area_size(self.y_area).build_cartesian_2d(view.x.0..view.x.1, view.y.0..view.y.1).map_err(draw_err)
    }

    /// The chart on `area` with its grid (`x_grid`: vertical lines too), ticks and axis labels:
    /// `x` and `y` are (number of labels, title), `px` the tick and title text sizes.
    #[allow(clippy::too_many_arguments)]
    pub fn axes<'a, DB: DrawingBackend>(
        &self, area: &'a DrawingArea<DB, Shift>, view: &View, x: Option<(usize, &str)>, y: (usize, &str), x_grid: bool, px: (u32, u32), ink: Ink,
    ) -> Result<Chart2d<'a, DB>> {
        let mut chart = self.build(area, view)?;
        draw_grid(&mut chart, x.map_or(0, |x| x.0), y.0, x_grid)?;
        label_axes(area, &chart, view, &AxisText::new(x, Some(y), self, px), ink)?;
        Ok(chart)
    }
}

/// Layout for an axis pair with tick labels over the given ranges.
pub(super) fn axis_layout(x: (f64, f64), y: (f64, f64), x_labels: usize, y_labels: usize, tick_px: u32, desc_px: u32) -> Layout {
    let tick_h = text_size("0123456789", tick_px).1;
    let desc_h = text_size("Ag", desc_px).1;
    let scale = tick_px as f64 / TICK_PX as f64;
    let y_w = (max_tick_width(y.0, y.1, y_labels) as f64 * scale) as u32;
    let x_w = (max_tick_width(x.0, x.1, x_labels) as f64 * scale) as u32;
    Layout { top: tick_h / 2 + 6, right: (x_w / 2 + 8).max(16), left: 8, bottom: 6, x_area: tick_h + desc_h + 24, y_area: y_w + 14 + desc_h + 12 }
}

/// A range pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct View { pub x: (f64, f64), pub y: (f64, f64) }

impl View {
    /// Widen one axis so a data unit is as long in x as in y on a plot of `px` pixels.
    pub fn equalise(&mut self, px: (f64, f64)) {
        let (sx, sy) = (px.0 / (self.x.1 - self.x.0), px.1 / (self.y.1 - self.y.0));
        let s = sx.min(sy);
        let widen = |r: &mut (f64, f64), len: f64| {
            let c = 0.5 * (r.0 + r.1);
            *r = (c - 0.5 * len, c + 0.5 * len);
        };
        if sx > s {
            widen(&mut self.x, px.0 / s);
        }
        if sy > s {
            widen(&mut self.y, px.1 / s);
        }
    }
    pub fn normalise(&self, p: (f64, f64)) -> (f64, f64) {
        ((p.0 - self.x.0) / (self.x.1 - self.x.0), (p.1 - self.y.0) / (self.y.1 - self.y.0))
    }
    pub fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= self.x.0 && p.0 <= self.x.1 && p.1 >= self.y.0 && p.1 <= self.y.1
    }
}

pub(super) type Chart2d<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Grid lines and tick marks without labels (plotters would draw the labels with misplaced
/// glyphs; [`label_axes`] draws them).
pub(super) fn draw_grid<DB: DrawingBackend>(chart: &mut Chart2d<DB>, x_labels: usize, y_labels: usize, x_grid: bool) -> Result<()> {
    let blank = |_: &f64| String::new();
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(x_labels).y_labels(y_labels).x_label_formatter(&blank).y_label_formatter(&blank);
    mesh.bold_line_style(GRID).light_line_style(GRID_LIGHT).max_light_lines(4).axis_style(AXIS);
    if !x_grid {
        mesh.disable_x_mesh();
    }
    mesh.draw().map_err(draw_err)
}

/// Tick labels and axis titles around a chart's plot rectangle.
pub(super) struct AxisText<'s> {
    /// (number of labels, title) of the x axis, if it is labelled.
    pub x: Option<(usize, &'s str)>,
    /// (number of labels, title) of the y axis, if it is labelled.
    pub y: Option<(usize, &'s str)>,
    /// The y axis is on the right (a colour bar).
    pub y_right: bool,
    pub tick_px: u32,
    pub desc_px: u32,
    /// Width of the y label area and height of the x label area, for the titles' places.
    pub y_area: u32,
    pub x_area: u32,
}

impl<'s> AxisText<'s> {
    /// Labels left and below, the label areas of `layout`, text sizes `px` = (ticks, titles).
    pub fn new(x: Option<(usize, &'s str)>, y: Option<(usize, &'s str)>, layout: &Layout, px: (u32, u32)) -> Self {
        Self { x, y, y_right: false, tick_px: px.0, desc_px: px.1, y_area: layout.y_area, x_area: layout.x_area }
    }
}

pub(super) fn label_axes<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, chart: &Chart2d<DB>, view: &View, ax: &AxisText, ink: Ink) -> Result<()> {
    let base = area.get_base_pixel();
    let plot = chart.plotting_area().strip_coord_spec();
    let pb = plot.get_base_pixel();
    let (pw, ph) = plot.dim_in_pixel();
    let (rx, ry, pw, ph) = (pb.0 - base.0, pb.1 - base.1, pw as i32, ph as i32);
    let (tick, desc) = (Txt::new(ax.tick_px), Txt::new(ax.desc_px));
    if let Some((n, title)) = ax.x {
        let f = tick_formatter(view.x.0, view.x.1, n);
        for v in ticks(view.x.0, view.x.1, n) {
            let px = chart.backend_coord(&(v, view.y.0)).0 - base.0;
            put_text(area, &f(&v), tick.at(HPos::Center, VPos::Top), (px, ry + ph + 10), ink)?;
        }
        let at = (rx + pw / 2, ry + ph + ax.x_area as i32 - 4);
        put_text(area, title, desc.at(HPos::Center, VPos::Bottom), at, ink)?;
    }
    if let Some((n, title)) = ax.y {
        let f = tick_formatter(view.y.0, view.y.1, n);
        // Ticks beside the axis, the title beyond them reading along it (down on the right).
        let (h, tx, title_x, rot) = if ax.y_right { (HPos::Left, rx + pw + 10, rx + pw + ax.y_area as i32 - 2, Rot::Down) } else { (HPos::Right, rx - 10, rx - ax.y_area as i32 + 2, Rot::Up) };
        for v in ticks(view.y.0, view.y.1, n) {
            put_text(area, &f(&v), tick.at(h, VPos::Center), (tx, chart.backend_coord(&(view.x.0, v)).1 - base.1), ink)?;
        }
        put_text(area, title, desc.at(HPos::Center, VPos::Top).rot(rot), (title_x, ry + ph / 2), ink)?;
    }
    Ok(())
}

/// A legend entry's sample.
#[derive(Clone, Copy, Debug)]
pub(super) enum Glyph { Line(Style, RGBColor), Thick(RGBColor), Bar(RGBColor) }

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Corner { UpperRight, UpperLeft, LowerRight, LowerLeft, UpperMiddle, LowerMiddle }

pub(super) const LEGEND_PAD: f64 = 7.0;
pub(super) const LEGEND_GLYPH: f64 = 28.0;
pub(super) const LEGEND_GAP: f64 = 6.0;
pub(super) const LEGEND_INSET: f64 = 6.0;
pub(super) const LEGEND_COL_GAP: f64 = 16.0;

pub(super) fn legend_row(px: u32) -> f64 {
    (px as f64 * 1.45).round()
}

/// How a legend is laid out: text size, and entries in a column or in one row (for short plots).
#[derive(Clone, Copy, Debug)]
pub(super) struct LegendStyle { pub px: u32, pub horizontal: bool }

/// Legend box size in pixels and each entry's (glyph x, row centre y) inside it.
pub(super) fn legend_slots(labels: &[&str], ls: LegendStyle) -> ((f64, f64), Vec<(f64, f64)>) {
    let row = legend_row(ls.px);
    let widths: Vec<f64> = labels.iter().map(|l| text_size(l, ls.px).0 as f64).collect();
    let entry = |w: f64| LEGEND_GLYPH + LEGEND_GAP + w;
    if ls.horizontal {
        let mut x = LEGEND_PAD;
        let mut slots = vec![];
        for &w in &widths {
            slots.push((x, LEGEND_PAD + 0.5 * row));
            x += entry(w) + LEGEND_COL_GAP;
        }
        let w = if widths.is_empty() { 2.0 * LEGEND_PAD } else { x - LEGEND_COL_GAP + LEGEND_PAD };
        ((w, 2.0 * LEGEND_PAD + row), slots)
    } else {
        let w = widths.iter().copied().fold(0.0, f64::max);
        let slots = (0..labels.len()).map(|k| (LEGEND_PAD, LEGEND_PAD + row * (k as f64 + 0.5))).collect();
        ((2.0 * LEGEND_PAD + entry(w), 2.0 * LEGEND_PAD + labels.len() as f64 * row), slots)
    }
}

pub(super) fn legend_size(labels: &[&str], ls: LegendStyle) -> (f64, f64) {
    legend_slots(labels, ls).0
}

/// A one-row legend for plots too short for a column, when the row fits.
pub(super) fn legend_style(labels: &[&str], plot_px: (f64, f64)) -> LegendStyle {
    let row = LegendStyle { px: LEGEND_PX, horizontal: true };
    let horizontal = plot_px.1 < 360.0 && labels.len() > 1 && legend_size(labels, row).0 <= 0.7 * plot_px.0;
    LegendStyle { px: LEGEND_PX, horizontal }
}

/// Points along polylines in normalised plot coordinates, dense enough to find empty corners.
pub(super) fn sample_polylines(runs: &[Vec<(f64, f64)>], view: &View, points_only: bool, out: &mut Vec<(f64, f64)>) {
    for run in runs {
        let mut prev: Option<(f64, f64)> = None;
        for &p in run {
            if !(p.0.is_finite() && p.1.is_finite()) {
                prev = None;
                continue;
            }
            let q = view.normalise(p);
            if let (Some(a), false) = (prev, points_only) {
                let n = (((q.0 - a.0).hypot(q.1 - a.1)) * 150.0).ceil().min(300.0) as usize;
                for k in 1..n {
                    let t = k as f64 / n as f64;
                    out.push((a.0 + t * (q.0 - a.0), a.1 + t * (q.1 - a.1)));
                }
            }
            out.push(q);
            prev = Some(q);
        }
    }
}

/// The legend corner covering the fewest samples (normalised plot coordinates), with some
/// clearance. If every corner covers data and `may_widen`, the y range is widened upwards so the
/// top band is free and the legend goes top right.
pub(super) fn place_legend(samples: &[(f64, f64)], view: &mut View, plot_px: (f64, f64), legend: (f64, f64), may_widen: bool) -> Corner {
    use Corner::*;
    let (lw, lh) = (legend.0 / plot_px.0, legend.1 / plot_px.1);
    let (ix, iy) = (LEGEND_INSET / plot_px.0, LEGEND_INSET / plot_px.1);
    let (cx, cy) = (8.0 / plot_px.0, 8.0 / plot_px.1);
    let count = |x0: f64, y0: f64| samples.iter().filter(|p| p.0 >= x0 - cx && p.0 <= x0 + lw + cx && p.1 >= y0 - cy && p.1 <= y0 + lh + cy).count();
    let cands = [
        (UpperRight, 1.0 - ix - lw, 1.0 - iy - lh),
        (UpperLeft, ix, 1.0 - iy - lh),
        (LowerRight, 1.0 - ix - lw, iy),
        (LowerLeft, ix, iy),
        (UpperMiddle, 0.5 - lw / 2.0, 1.0 - iy - lh),
        (LowerMiddle, 0.5 - lw / 2.0, iy),
    ];
    let (best, hits) = cands.iter().map(|&(pos, x0, y0)| (pos, count(x0, y0))).min_by_key(|&(_, c)| c).unwrap_or((UpperRight, 0));
    if hits == 0 || !may_widen || lh >= 0.5 {
        return best;
    }
    let band = lh + iy + 2.0 * cy;
    view.y.1 = view.y.0 + (view.y.1 - view.y.0) / (1.0 - band);
    UpperRight
}

pub(super) fn draw_glyph<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, g: Glyph, x: i32, y: i32) -> Result<()> {
    let w = LEGEND_GLYPH as i32 - 2;
    match g {
        Glyph::Line(Style::Solid, c) => area.draw(&PathElement::new(vec![(x, y), (x + w, y)], c.stroke_width(2))),
        Glyph::Line(Style::Dashed, c) => {
            area.draw(&PathElement::new(vec![(x, y), (x + 9, y)], c.stroke_width(2))).map_err(draw_err)?;
            area.draw(&PathElement::new(vec![(x + 15, y), (x + w, y)], c.stroke_width(2)))
        }
        Glyph::Line(Style::Dotted, c) => {
            for k in 0..4 {
                area.draw(&Circle::new((x + 2 + 7 * k, y), 1.5, c.filled())).map_err(draw_err)?;
            }
            Ok(())
        }
        Glyph::Line(Style::Points, c) => area.draw(&Circle::new((x + w / 2, y), 3.5, c.filled())),
        Glyph::Thick(c) => area.draw(&PathElement::new(vec![(x, y), (x + w, y)], c.stroke_width(5))),
        Glyph::Bar(c) => area.draw(&Rectangle::new([(x + 6, y - 6), (x + 20, y + 6)], c.filled())),
    }
    .map_err(draw_err)
}

/// A legend box in a corner of the chart's plot area.
pub(super) fn draw_legend<DB: DrawingBackend>(chart: &Chart2d<DB>, corner: Corner, entries: &[(&str, Glyph)], ls: LegendStyle, ink: Ink) -> Result<()> {
    if entries.is_empty() {
        return Ok(());
    }
    let plot = chart.plotting_area().strip_coord_spec();
    let (pw, ph) = (plot.dim_in_pixel().0 as f64, plot.dim_in_pixel().1 as f64);
    let labels: Vec<&str> = entries.iter().map(|e| e.0).collect();
    let ((w, h), slots) = legend_slots(&labels, ls);
    use Corner::*;
    let x0 = match corner { UpperLeft | LowerLeft => LEGEND_INSET, UpperRight | LowerRight => pw - w - LEGEND_INSET, UpperMiddle | LowerMiddle => (pw - w) / 2.0 };
    let y0 = if matches!(corner, UpperLeft | UpperRight | UpperMiddle) { LEGEND_INSET } else { ph - h - LEGEND_INSET };
    let (x0, y0, x1, y1) = (x0 as i32, y0 as i32, (x0 + w) as i32, (y0 + h) as i32);
    plot.draw(&Rectangle::new([(x0, y0), (x1, y1)], WHITE.mix(0.92).filled())).map_err(draw_err)?;
    plot.draw(&Rectangle::new([(x0, y0), (x1, y1)], RGBColor(170, 170, 170).stroke_width(1))).map_err(draw_err)?;
    for ((label, glyph), (sx, sy)) in entries.iter().zip(slots) {
        let (gx, cy) = (x0 + sx as i32, y0 + sy as i32);
        draw_glyph(&plot, *glyph, gx, cy)?;
        let tx = gx + (LEGEND_GLYPH + LEGEND_GAP) as i32;
        put_text(&plot, label, Txt::new(ls.px).at(HPos::Left, VPos::Center), (tx, cy), ink)?;
    }
    Ok(())
}
