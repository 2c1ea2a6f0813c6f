//! Charts: line, x-y and multi-panel figures, grouped bars, heat maps.

use super::layout::*;
use super::text::{Txt, put_text, split_title, text_size};
use super::{AXIS, DESC_PX, Figure, Ink, MARKER_PX, Marker, PANEL_TITLE_PX, Result, Series, Style, TICK_PX, TITLE_PX, draw_err, palette};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

pub(super) struct PanelSpec<'s, 'a> {
    pub title: Option<&'s str>,
    pub x_label: &'s str,
    pub y_label: &'s str,
    pub series: &'s [Series<'a>],
    pub markers: &'s [Marker<'a>],
    pub equal_aspect: bool,
    pub y_labels: usize,
}

/// Panels stacked under a title.
pub(super) struct LinesFigure<'s, 'a> { pub title: &'s str, pub panels: Vec<PanelSpec<'s, 'a>> }

impl Figure for LinesFigure<'_, '_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, ink: Ink) -> Result<()> {
        let body = split_title(root, self.title, TITLE_PX, ink)?;
        if self.panels.is_empty() {
            return Ok(());
        }
        let titled = |(a, spec): (DrawingArea<DB, Shift>, &PanelSpec)| spec.title.map_or(Ok(a.clone()), |t| split_title(&a, t, PANEL_TITLE_PX, ink));
        let areas: Vec<_> = body.split_evenly((self.panels.len(), 1)).into_iter().zip(&self.panels).map(titled).collect::<Result<_>>()?;
        // Stacked panels share one y label width, so their plots line up.
        let mut y_area = 0;
        for pass in 0..3 {
            let plans = self.panels.iter().zip(&areas).map(|(spec, a)| plan_line_panel(spec, a.dim_in_pixel(), y_area)).collect::<Result<Vec<_>>>()?;
            let widest = plans.iter().map(|p| p.layout.y_area).max().unwrap_or(0);
            if plans.iter().all(|p| p.layout.y_area == widest) || pass == 2 {
                for ((spec, area), plan) in self.panels.iter().zip(&areas).zip(&plans) {
                    draw_line_panel(area, spec, plan, ink)?;
                }
                break;
            }
            y_area = widest;
        }
        Ok(())
    }
}

/// Ranges, layout and legend place of a line panel.
pub(super) struct LinePlan {
    pub runs: Vec<Vec<Vec<(f64, f64)>>>,
    pub view: View,
    pub layout: Layout,
    pub corner: Corner,
    pub legend_style: LegendStyle,
}

pub(super) const LINE_X_LABELS: usize = 10;

pub(super) fn plan_line_panel(spec: &PanelSpec, dims: (u32, u32), y_area_min: u32) -> Result<LinePlan> {
    if let Some(s) = spec.series.iter().find(|s| s.x.len() != s.y.len()) {
        bail!("series {:?} has {} x values but {} y values", s.label, s.x.len(), s.y.len());
    }
    let runs: Vec<Vec<Vec<(f64, f64)>>> = spec.series.iter().map(|s| finite_runs(s.x, s.y)).collect();
    let markers: Vec<(f64, f64)> = spec.markers.iter().map(|m| (m.x, m.y)).filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
    let all = || runs.iter().flatten().flatten().chain(&markers).copied();
    let x_ext = finite_extent(all().map(|p| p.0));
    let y_ext = finite_extent(all().map(|p| p.1));
    let x_pad = if spec.equal_aspect { 0.05 } else { 0.0 };

    let show_legend = spec.series.len() > 1;
    let labels: Vec<&str> = spec.series.iter().map(|s| s.label).collect();
    let mut corner = Corner::UpperRight;
    let mut view = View { x: padded_range(x_ext, x_pad)?, y: padded_range(y_ext, 0.05)? };
    let layout_for = |v: &View| {
        let mut l = axis_layout(v.x, v.y, LINE_X_LABELS, spec.y_labels, TICK_PX, DESC_PX);
        l.y_area = l.y_area.max(y_area_min);
        l
    };
    let mut layout = layout_for(&view);
    let legend_style = legend_style(&labels, layout.plot_px(dims));
    let legend = legend_size(&labels, legend_style);
    // Two passes: ranges change the tick labels' widths, which change the plot's size.
    for _ in 0..2 {
        let mut v = View { x: padded_range(x_ext, x_pad)?, y: padded_range(y_ext, 0.05)? };
        let px = layout.plot_px(dims);
        if spec.equal_aspect {
            v.equalise(px);
        }
        if show_legend {
            let mut samples = vec![];
            for (s, r) in spec.series.iter().zip(&runs) {
                sample_polylines(r, &v, s.style == Style::Points, &mut samples);
            }
            samples.extend(markers.iter().map(|&m| v.normalise(m)));
            corner = place_legend(&samples, &mut v, px, legend, true);
            if spec.equal_aspect {
                v.equalise(px);
            }
        }
        view = v;
        layout = layout_for(&view);
    }
    Ok(LinePlan { runs, view, layout, corner, legend_style })
}

pub(super) fn draw_line_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, spec: &PanelSpec, plan: &LinePlan, ink: Ink) -> Result<()> {
    let LinePlan { runs, view, layout, corner, legend_style } = plan;
    let show_legend = spec.series.len() > 1;
    let mut chart = layout.axes(area, view, Some((LINE_X_LABELS, spec.x_label)), (spec.y_labels, spec.y_label), true, (TICK_PX, DESC_PX), ink)?;
    // A zero line helps with signed quantities (errors, torques).
    if view.y.0 < 0.0 && view.y.1 > 0.0 && !spec.equal_aspect {
        zero_line(&mut chart, view, RGBColor(150, 150, 150))?;
    }

    let mut entries = vec![];
    for (i, (s, s_runs)) in spec.series.iter().zip(runs).enumerate() {
        let colour = s.colour.unwrap_or_else(|| palette(i));
        draw_styled_runs(&mut chart, s_runs, s.style, colour)?;
        entries.push((s.label, Glyph::Line(s.style, colour)));
    }
    draw_markers(area, &mut chart, spec.markers, view, ink)?;
    if show_legend {
        draw_legend(&chart, *corner, &entries, *legend_style, ink)?;
    }
    Ok(())
}

/// A horizontal line at y = 0 across the view.
fn zero_line<DB: DrawingBackend>(chart: &mut Chart2d<DB>, view: &View, colour: RGBColor) -> Result<()> {
    chart.draw_series(std::iter::once(PathElement::new(vec![(view.x.0, 0.0), (view.x.1, 0.0)], colour.stroke_width(1)))).map_err(draw_err)?;
    Ok(())
}

pub(super) fn draw_styled_runs<DB: DrawingBackend>(chart: &mut Chart2d<DB>, runs: &[Vec<(f64, f64)>], style: Style, colour: RGBColor) -> Result<()> {
    let line = colour.stroke_width(2);
    for run in runs {
        let pts = run.iter().copied();
        match style {
            Style::Solid | Style::Dashed | Style::Dotted if run.len() == 1 => chart.draw_series(pts.map(|p| Circle::new(p, 2, colour.filled()))),
            Style::Solid => chart.draw_series(LineSeries::new(pts, line)),
            Style::Dashed => chart.draw_series(DashedLineSeries::new(pts, 9, 6, line)),
            Style::Dotted => chart.draw_series(DottedLineSeries::new(pts, 0, 7, move |c| Circle::new(c, 1.5, colour.filled()))),
            Style::Points => chart.draw_series(pts.map(|p| Circle::new(p, 2.5, colour.filled()))),
        }
        .map_err(draw_err)?;
    }
    Ok(())
}

/// Black triangles with their labels beside them (to the left in the right quarter).
pub(super) fn draw_markers<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, chart: &mut Chart2d<DB>, markers: &[Marker], view: &View, ink: Ink) -> Result<()> {
    let shown: Vec<&Marker> = markers.iter().filter(|m| view.contains((m.x, m.y))).collect();
    chart.draw_series(shown.iter().map(|m| TriangleMarker::new((m.x, m.y), 7, BLACK.filled()))).map_err(draw_err)?;
    let base = area.get_base_pixel();
    for m in shown {
        let (px, py) = chart.backend_coord(&(m.x, m.y));
        let (px, py) = (px - base.0, py - base.1);
        let (h, dx) = if view.normalise((m.x, m.y)).0 > 0.75 { (HPos::Right, -9) } else { (HPos::Left, 9) };
        put_text(area, m.label, Txt::new(MARKER_PX).at(h, VPos::Bottom), (px + dx, py - 3), ink)?;
    }
    Ok(())
}

pub(super) struct BarFigure<'s> {
    pub title: &'s str,
    pub y_label: &'s str,
    pub categories: &'s [&'s str],
    pub groups: &'s [(&'s str, &'s [f64])],
}

impl Figure for BarFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, ink: Ink) -> Result<()> {
        let area = split_title(root, self.title, TITLE_PX, ink)?;
        let n = self.categories.len().max(1);
        let g = self.groups.len().max(1);
        let values = || self.groups.iter().flat_map(|(_, v)| v.iter().copied());
        let (lo, hi) = finite_extent(values().chain([0.0])).unwrap_or((0.0, 1.0));
        let span = if hi > lo { hi - lo } else { 1.0 };
        if !span.is_finite() {
            bail!("bar values {lo:e} .. {hi:e} are too large to plot");
        }
        let mut view = View { x: (-0.5, n as f64 - 0.5), y: (if lo < 0.0 { lo - 0.06 * span } else { 0.0 }, if hi > 0.0 { hi + 0.06 * span } else { 0.0 }) };
        if view.y.1 <= view.y.0 {
            view.y.1 = view.y.0 + 1.0;
        }
        let y_labels = 8;
        let dims = area.dim_in_pixel();
        let mut layout = axis_layout((0.0, 1.0), view.y, 2, y_labels, TICK_PX, DESC_PX);
        layout.right = 16;
        layout.x_area = text_size("Ag", TICK_PX).1 + 22;

        // Bars' geometry: cluster width 0.8, bars side by side.
        let bw = 0.8 / g as f64;
        let bar = |c: usize, k: usize| {
            let x0 = c as f64 - 0.4 + k as f64 * bw;
            (x0 + 0.06 * bw, x0 + 0.94 * bw)
        };

        let show_legend = self.groups.len() > 1;
        let labels: Vec<&str> = self.groups.iter().map(|(l, _)| *l).collect();
        let mut corner = Corner::UpperRight;
        if show_legend {
            let px = layout.plot_px(dims);
            let mut samples = vec![];
            for (k, (_, vals)) in self.groups.iter().enumerate() {
                for (c, &v) in vals.iter().enumerate().filter(|(_, v)| v.is_finite()) {
                    let (x0, x1) = bar(c, k);
                    let grid = (0..=4).flat_map(|i| (0..=20).map(move |j| (x0 + (x1 - x0) * i as f64 / 4.0, v * j as f64 / 20.0)));
                    samples.extend(grid.map(|p| view.normalise(p)));
                }
            }
            corner = place_legend(&samples, &mut view, px, legend_size(&labels, legend_style(&labels, px)), true);
            layout.y_area = axis_layout((0.0, 1.0), view.y, 2, y_labels, TICK_PX, DESC_PX).y_area;
        }

        let mut chart = layout.axes(&area, &view, None, (y_labels, self.y_label), false, (TICK_PX, DESC_PX), ink)?;

        let mut entries = vec![];
        for (k, (label, vals)) in self.groups.iter().enumerate() {
            let colour = palette(k);
            let rects = vals.iter().enumerate().filter(|(_, v)| v.is_finite()).map(|(c, &v)| Rectangle::new([(bar(c, k).0, 0.0), (bar(c, k).1, v)], colour.filled()));
            chart.draw_series(rects).map_err(draw_err)?;
            entries.push((*label, Glyph::Bar(colour)));
        }
        if view.y.0 < 0.0 {
            zero_line(&mut chart, &view, AXIS)?;
        }

        // Category names centred under their clusters, shrunk to fit their slot.
        let slot = layout.plot_px(dims).0 / n as f64 - 8.0;
        let widest = self.categories.iter().map(|c| text_size(c, TICK_PX).0).max().unwrap_or(0) as f64;
        let px = if widest > slot { ((TICK_PX as f64 * slot / widest).floor() as u32).max(9) } else { TICK_PX };
        let base = area.get_base_pixel();
        for (c, name) in self.categories.iter().enumerate() {
            let (bx, by) = chart.backend_coord(&(c as f64, view.y.0));
            put_text(&area, name, Txt::new(px).at(HPos::Center, VPos::Top), (bx - base.0, by - base.1 + 9), ink)?;
        }
        if show_legend {
            draw_legend(&chart, corner, &entries, legend_style(&labels, layout.plot_px(dims)), ink)?;
        }
        Ok(())
    }
}

/// Viridis at 10 evenly spaced stops.
pub(super) const VIRIDIS: [(u8, u8, u8); 10] = [
    (0x44, 0x01, 0x54), (0x48, 0x28, 0x78), (0x3e, 0x49, 0x89), (0x31, 0x68, 0x8e), (0x26, 0x82, 0x8e),
    (0x1f, 0x9e, 0x89), (0x35, 0xb7, 0x79), (0x6e, 0xce, 0x58), (0xb5, 0xde, 0x2b), (0xfd, 0xe7, 0x25),
];

pub(super) fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let s = t * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + f * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Cell boundaries around strictly increasing centres (midpoints; end cells mirrored).
pub(super) fn cell_edges(c: &[f64]) -> Result<Vec<f64>> {
    if c.iter().any(|v| !v.is_finite()) {
        bail!("cell coordinates must be finite");
    }
    if c.windows(2).any(|w| w[1] <= w[0]) {
        bail!("cell coordinates must be strictly increasing");
    }
    Ok(match c.len() {
        0 => vec![],
        1 => vec![c[0] - 0.5, c[0] + 0.5],
        n => {
            let mut e = Vec::with_capacity(n + 1);
            e.push(c[0] - 0.5 * (c[1] - c[0]));
            e.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
            e
        }
    })
}

pub(super) struct HeatFigure<'s> {
    pub title: &'s str,
    pub x_label: &'s str,
    pub y_label: &'s str,
    pub z_label: &'s str,
    pub x_edges: Vec<f64>,
    pub y_edges: Vec<f64>,
    pub z: &'s [Vec<f64>],
}

impl Figure for HeatFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, ink: Ink) -> Result<()> {
        let area = split_title(root, self.title, TITLE_PX, ink)?;
        let (z0, z1) = match finite_extent(self.z.iter().flatten().copied()) {
            Some((a, b)) if b > a => (a, b),
            other => padded_range(other, 0.0)?,
        };
        let edge_range = |e: &[f64]| match (e.first(), e.last()) {
            (Some(&a), Some(&b)) if b > a => (a, b),
            _ => (0.0, 1.0),
        };
        let view = View { x: edge_range(&self.x_edges), y: edge_range(&self.y_edges) };

        // Colour bar on the right: bar, tick labels, z label.
        let z_labels = 8;
        let desc_h = text_size("Ag", DESC_PX).1;
        let bar_px = 22;
        let cb_area = 12 + max_tick_width(z0, z1, z_labels) + 12 + desc_h + 4;
        let (w, _) = area.dim_in_pixel();
        let (main, side) = area.split_horizontally(w.saturating_sub(bar_px + cb_area + 30));

        let (x_labels, y_labels) = (10, 8);
        let mut layout = axis_layout(view.x, view.y, x_labels, y_labels, TICK_PX, DESC_PX);
        layout.right = layout.right.max(20);
        let mut chart = layout.build(&main, &view)?;
        let blank = |_: &f64| String::new();
        let mut mesh = chart.configure_mesh();
        mesh.disable_mesh().x_labels(x_labels).y_labels(y_labels).x_label_formatter(&blank).y_label_formatter(&blank).axis_style(AXIS).draw().map_err(draw_err)?;
        let ax = AxisText::new(Some((x_labels, self.x_label)), Some((y_labels, self.y_label)), &layout, (TICK_PX, DESC_PX));
        label_axes(&main, &chart, &view, &ax, ink)?;
        let cell = |t: f64| if t.is_finite() { viridis((t - z0) / (z1 - z0)) } else { RGBColor(215, 215, 215) };
        let (xe, ye) = (&self.x_edges, &self.y_edges);
        let cells = self.z.iter().enumerate().flat_map(|(j, row)| row.iter().enumerate().map(move |(i, &v)| Rectangle::new([(xe[i], ye[j]), (xe[i + 1], ye[j + 1])], cell(v).filled())));
        chart.draw_series(cells).map_err(draw_err)?;

        // The colour bar: a chart of width 1 over z0..z1 with its axis on the right.
        let mut cb = ChartBuilder::on(&side);
        cb.margin_top(layout.top).margin_bottom(layout.bottom + layout.x_area).margin_left(10).margin_right(0).set_label_area_size(LabelAreaPosition::Right, cb_area);
        let mut bar = cb.build_cartesian_2d(0.0..1.0, z0..z1).map_err(draw_err)?;
        let mut mesh = bar.configure_mesh();
        mesh.disable_mesh().disable_x_axis().y_labels(z_labels).y_label_formatter(&blank).set_tick_mark_size(LabelAreaPosition::Right, 5).axis_style(AXIS).draw().map_err(draw_err)?;
        let steps = 128;
        bar.draw_series((0..steps).map(|k| {
            let a = z0 + (z1 - z0) * k as f64 / steps as f64;
            let b = z0 + (z1 - z0) * (k + 1) as f64 / steps as f64;
            Rectangle::new([(0.0, a), (1.0, b)], viridis((k as f64 + 0.5) / steps as f64).filled())
        }))
        .map_err(draw_err)?;
        bar.draw_series(std::iter::once(Rectangle::new([(0.0, z0), (1.0, z1)], AXIS.stroke_width(1)))).map_err(draw_err)?;
        let ax = AxisText { y_right: true, y_area: cb_area, x_area: 0, ..AxisText::new(None, Some((z_labels, self.z_label)), &layout, (TICK_PX, DESC_PX)) };
        label_axes(&side, &bar, &View { x: (0.0, 1.0), y: (z0, z1) }, &ax, ink)?;
        Ok(())
    }
}
