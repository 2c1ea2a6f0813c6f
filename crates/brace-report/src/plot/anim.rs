//! Animation: stick arms over a static scene, each frame rendered into an RGB buffer and written
//! to a looping GIF by the `gif` crate.
//!
//! plotters' own GIF writer quantises every 640x480 frame with NeuQuant (~25 ms a frame). Frames
//! are instead mapped through a fixed 256-colour palette made for these charts, and only the
//! rectangle that changed since the previous frame is stored (~3 ms a frame).

use super::charts::draw_markers;
use super::layout::*;
use super::text::split_title;
use super::{AnimPanel, ArmPose, BITMAP, Frame, GIF_SIZE, LEGEND_PX, Marker, PALETTE, Result, Scene, Style, draw_err, palette};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::borrow::Cow;
use std::io::Write;
use std::path::Path;
use std::sync::OnceLock;

/// Clip the segment a-b to the view (Liang-Barsky); None if it lies outside.
pub(super) fn clip_segment(a: (f64, f64), b: (f64, f64), v: &View) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - v.x.0), (dx, v.x.1 - a.0), (-dy, a.1 - v.y.0), (dy, v.y.1 - a.1)] {
        if p == 0.0 && q < 0.0 {
            return None;
        } else if p < 0.0 {
            t0 = t0.max(q / p);
        } else if p != 0.0 {
            t1 = t1.min(q / p);
        }
    }
    if t0 > t1 {
        return None;
    }
    Some(((a.0 + t0 * dx, a.1 + t0 * dy), (a.0 + t1 * dx, a.1 + t1 * dy)))
}

/// The visible parts of a polyline (non-finite points break it).
pub(super) fn clip_polyline(pts: &[(f64, f64)], v: &View) -> Vec<Vec<(f64, f64)>> {
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    if pts.len() == 1 && finite(&pts[0]) && v.contains(pts[0]) {
        return vec![pts.to_vec()];
    }
    let (mut out, mut cur): (Vec<Vec<(f64, f64)>>, Vec<(f64, f64)>) = (vec![], vec![]);
    let mut flush = |cur: &mut Vec<(f64, f64)>| {
        if cur.len() > 1 {
            out.push(std::mem::take(cur));
        }
        cur.clear();
    };
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let clipped = if finite(&a) && finite(&b) { clip_segment(a, b, v) } else { None };
        match clipped {
            Some((p, q)) => {
                if cur.last() != Some(&p) {
                    flush(&mut cur);
                    cur.push(p);
                }
                cur.push(q);
                if q != b {
                    flush(&mut cur);
                }
            }
            None => flush(&mut cur),
        }
    }
    flush(&mut cur);
    out
}

/// Everything about an animation that does not change from frame to frame.
struct Stage<'s> {
    title: &'s str,
    scene: &'s Scene<'s>,
    view: View,
    layout: Layout,
    /// The desired path's visible parts, the legend's entries and its corner.
    desired: Vec<Vec<(f64, f64)>>,
    legend: Vec<(String, Glyph)>,
    corner: Corner,
}

const ANIM_TICK_PX: u32 = 13;
const ANIM_DESC_PX: u32 = 15;
const ANIM_TITLE_PX: u32 = 16;
const ANIM_LEGEND: LegendStyle = LegendStyle { px: LEGEND_PX - 2, horizontal: false };

/// The stage of one panel of `size` pixels: its view (the bounds if usable, else everything there
/// is to show, widened to equal aspect), axes and legend.
fn stage<'s>(title: &'s str, scene: &'s Scene<'s>, frames: &[Frame], bounds: ([f64; 2], [f64; 2]), size: (u32, u32)) -> Result<Stage<'s>> {
    let valid = |r: [f64; 2]| r[0].is_finite() && r[1].is_finite() && r[1] > r[0];
    let points = || {
        let arms = frames.iter().flat_map(|f| f.arms.iter().flat_map(|a| a.joints.iter().copied()));
        arms.chain(scene.desired.iter().copied()).chain(scene.markers.iter().map(|m| (m.x, m.y))).filter(|p| p.0.is_finite() && p.1.is_finite())
    };
    let x = if valid(bounds.0) { (bounds.0[0], bounds.0[1]) } else { padded_range(finite_extent(points().map(|p| p.0)), 0.05)? };
    let y = if valid(bounds.1) { (bounds.1[0], bounds.1[1]) } else { padded_range(finite_extent(points().map(|p| p.1).chain(scene.table_y)), 0.05)? };
    let mut view = View { x, y };
    let dims = (size.0, size.1 - (ANIM_TITLE_PX + ANIM_TITLE_PX / 2 + 8));
    let (x_labels, y_labels) = (8, 8);
    let mut layout = axis_layout(view.x, view.y, x_labels, y_labels, ANIM_TICK_PX, ANIM_DESC_PX);
    for _ in 0..3 {
        let mut v = view;
        v.equalise(layout.plot_px(dims));
        layout = axis_layout(v.x, v.y, x_labels, y_labels, ANIM_TICK_PX, ANIM_DESC_PX);
        view = v;
    }
    view.equalise(layout.plot_px(dims));

    // Legend: every distinct (label, colour) of an arm in order of appearance, then the path.
    let mut legend: Vec<(String, Glyph)> = vec![];
    let mut seen: Vec<(&str, usize)> = vec![];
    for a in frames.iter().flat_map(|f| &f.arms) {
        if !a.label.is_empty() && !seen.contains(&(a.label.as_str(), a.colour)) {
            seen.push((a.label.as_str(), a.colour));
            legend.push((a.label.clone(), Glyph::Thick(palette(a.colour))));
        }
    }
    if !scene.desired.is_empty() {
        legend.push(("desired path".to_string(), Glyph::Line(Style::Dashed, RGBColor(60, 60, 60))));
    }
    if legend.len() < 2 {
        legend.clear();
    }
    let corner = if legend.is_empty() {
        Corner::UpperRight
    } else {
        let mut samples = vec![];
        for a in frames.iter().flat_map(|f| &f.arms) {
            sample_polylines(std::slice::from_ref(&a.joints), &view, false, &mut samples);
        }
        sample_polylines(&[scene.desired.to_vec()], &view, false, &mut samples);
        let labels: Vec<&str> = legend.iter().map(|l| l.0.as_str()).collect();
        let mut v = view;
        place_legend(&samples, &mut v, layout.plot_px(dims), legend_size(&labels, ANIM_LEGEND), false)
    };
    Ok(Stage { title, scene, view, layout, desired: clip_polyline(scene.desired, &view), legend, corner })
}

/// Panels side by side, each [`GIF_SIZE`], one frame of every panel per GIF frame (the panels'
/// frame lists have one length; a shorter one shows its last frame). `still`: a PNG of the last.
pub(super) fn write_animation(path: &Path, panels: &[AnimPanel], frame_ms: u32, still: Option<&Path>) -> Result<()> {
    let stages: Vec<Stage> = panels.iter().map(|p| stage(p.title, &p.scene, p.frames, p.bounds, GIF_SIZE)).collect::<Result<_>>()?;
    let size = (GIF_SIZE.0 * panels.len().max(1) as u32, GIF_SIZE.1);
    let (w, h) = (size.0 as usize, size.1 as usize);
    let file = std::fs::File::create(path).map_err(crate::error::io("creating", path))?;
    let mut gif = GifFrames::new(std::io::BufWriter::new(file), w, h)?;
    let delay_cs = ((frame_ms + 5) / 10).min(u16::MAX as u32) as u16;
    let mut rgb = vec![255u8; w * h * 3];
    let mut traces: Vec<Vec<Vec<(f64, f64)>>> = vec![vec![]; panels.len()];
    let n = panels.iter().map(|p| p.frames.len()).max().unwrap_or(0);
    let draw = |root: DrawingArea<BitMapBackend, Shift>, k: usize, traces: &[Vec<Vec<(f64, f64)>>]| -> Result<()> {
        let areas = if panels.len() == 1 { vec![root.clone()] } else { root.split_evenly((1, panels.len())) };
        for ((a, st), (p, tr)) in areas.iter().zip(&stages).zip(panels.iter().zip(traces)) {
            draw_frame(a, st, p.frames.get(k.min(p.frames.len().saturating_sub(1))), tr)?;
        }
        root.present().map_err(draw_err)
    };
    for k in 0..n.max(1) {
        for (p, tr) in panels.iter().zip(traces.iter_mut()) {
            if let Some(f) = p.frames.get(k) {
                tr.resize(tr.len().max(f.arms.len()), vec![]);
                for (i, a) in f.arms.iter().enumerate() {
                    tr[i].push(a.joints.last().copied().unwrap_or((f64::NAN, f64::NAN)));
                }
            }
        }
        draw(BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area(), k, &traces)?;
        gif.frame(&rgb, delay_cs)?;
    }
    gif.finish()?;
    if let Some(still) = still {
        draw(BitMapBackend::new(still, size).into_drawing_area(), n.saturating_sub(1), &traces)?;
    }
    Ok(())
}

fn draw_frame<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, st: &Stage, frame: Option<&Frame>, traces: &[Vec<(f64, f64)>]) -> Result<()> {
    let (ink, view) = (BITMAP, &st.view);
    root.fill(&WHITE).map_err(draw_err)?;
    let heading = frame.filter(|f| f.t.is_finite()).map_or(st.title.to_string(), |f| format!("{}   t = {:.2} s", st.title, f.t));
    let body = split_title(root, &heading, ANIM_TITLE_PX, ink)?;
    let mut chart = st.layout.axes(&body, view, Some((8, st.scene.x_label)), (8, st.scene.y_label), true, (ANIM_TICK_PX, ANIM_DESC_PX), ink)?;

    // A filled outline (a table top seen in projection) under everything.
    if st.scene.outline.len() > 2 {
        chart.draw_series(std::iter::once(Polygon::new(st.scene.outline.to_vec(), RGBColor(228, 228, 228).filled()))).map_err(draw_err)?;
    }
    // The table: hatching below a thick grey line.
    if let Some(ty) = st.scene.table_y.filter(|y| y.is_finite() && *y >= view.y.0 && *y <= view.y.1) {
        let plot = chart.plotting_area().strip_coord_spec();
        let (pw, ph) = plot.dim_in_pixel();
        let (pw, ph, py) = (pw as i32, ph as i32, chart.backend_coord(&(view.x.0, ty)).1 - plot.get_base_pixel().1);
        let depth = 12.min(ph - py);
        let hatch = RGBColor(160, 160, 160).stroke_width(1);
        let mut x = 0;
        while depth > 0 && x < pw + depth {
            // A line from (x, py) down-left to (x - depth, py + depth), clipped to the plot.
            let (x0, y0) = if x < depth { (0, py + x) } else { (x - depth, py + depth) };
            let (x1, y1) = if x > pw { (pw, py + x - pw) } else { (x, py) };
            if x1 > x0 {
                plot.draw(&PathElement::new(vec![(x0, y0), (x1, y1)], hatch)).map_err(draw_err)?;
            }
            x += 8;
        }
        let line = PathElement::new(vec![(view.x.0, ty), (view.x.1, ty)], RGBColor(110, 110, 110).stroke_width(4));
        chart.draw_series(std::iter::once(line)).map_err(draw_err)?;
    }

    let dash = RGBColor(60, 60, 60).stroke_width(2);
    for run in &st.desired {
        chart.draw_series(DashedLineSeries::new(run.iter().copied(), 8, 5, dash)).map_err(draw_err)?;
    }
    if let Some(f) = frame {
        for (a, trace) in f.arms.iter().zip(traces) {
            let c = palette(a.colour).mix(0.55).stroke_width(2);
            for run in clip_polyline(trace, view) {
                chart.draw_series(LineSeries::new(run, c)).map_err(draw_err)?;
            }
        }
        for a in &f.arms {
            draw_arm(&mut chart, a, view)?;
        }
    }
    draw_markers(&body, &mut chart, st.scene.markers, view, ink)?;
    if let Some(f) = frame.filter(|f| !f.marks.is_empty()) {
        let marks: Vec<Marker> = f.marks.iter().map(|(l, x, y)| Marker { label: l, x: *x, y: *y }).collect();
        draw_markers(&body, &mut chart, &marks, view, ink)?;
    }
    let entries: Vec<(&str, Glyph)> = st.legend.iter().map(|(l, g)| (l.as_str(), *g)).collect();
    draw_legend(&chart, st.corner, &entries, ANIM_LEGEND, ink)?;
    Ok(())
}

fn draw_arm<DB: DrawingBackend>(chart: &mut Chart2d<DB>, arm: &ArmPose, view: &View) -> Result<()> {
    let c = palette(arm.colour);
    for run in clip_polyline(&arm.joints, view) {
        chart.draw_series(LineSeries::new(run, c.stroke_width(5))).map_err(draw_err)?;
    }
    let n = arm.joints.len();
    for (i, &p) in arm.joints.iter().enumerate().filter(|(_, p)| p.0.is_finite() && p.1.is_finite() && view.contains(**p)) {
        // The base a dark square, the hand a dot, the joints rings.
        if i == 0 {
            chart.draw_series(std::iter::once(EmptyElement::at(p) + Rectangle::new([(-6, -6), (6, 6)], RGBColor(60, 60, 60).filled())))
        } else if i + 1 == n {
            chart.draw_series(std::iter::once(Circle::new(p, 5, c.filled())))
        } else {
            chart.draw_series(std::iter::once(EmptyElement::at(p) + Circle::new((0, 0), 4, WHITE.filled()) + Circle::new((0, 0), 4, c.stroke_width(2))))
        }
        .map_err(draw_err)?;
    }
    Ok(())
}

/// Palette index meaning "unchanged since the previous frame".
pub(super) const GIF_TRANSPARENT: u8 = 255;

/// A fixed 255-colour palette for these charts (white, greys, the Okabe-Ito colours blended
/// towards white for anti-aliased edges, and a coarse colour cube for the rest) with a lookup
/// table from 15-bit RGB to the nearest entry.
pub(super) struct GifPalette {
    pub colours: Vec<[u8; 3]>,
    pub lut: Vec<u8>,
}

pub(super) fn gif_palette() -> &'static GifPalette {
    static P: OnceLock<GifPalette> = OnceLock::new();
    P.get_or_init(|| {
        let mut colours: Vec<[u8; 3]> = vec![[255, 255, 255], [0, 0, 0]];
        colours.extend((1..34u32).map(|i| [(i * 255 / 34) as u8; 3]));
        let blend = |v: u8, a: f64| (v as f64 * a + 255.0 * (1.0 - a)).round() as u8;
        colours.extend(PALETTE.iter().flat_map(|c| [1.0, 0.8, 0.6, 0.45, 0.3, 0.15].map(|a| [blend(c.0, a), blend(c.1, a), blend(c.2, a)])));
        let (rb, gs) = ([0u8, 64, 128, 191, 255], [0u8, 51, 102, 153, 204, 255]);
        colours.extend(rb.into_iter().flat_map(|r| gs.into_iter().flat_map(move |g| rb.into_iter().map(move |b| [r, g, b]))));
        debug_assert!(colours.len() <= GIF_TRANSPARENT as usize);
        // Nearest by a weighted squared distance (green counts most, as the eye sees it).
        let nearest = |k: usize| {
            let rgb = [((k >> 10) & 31) << 3 | 4, ((k >> 5) & 31) << 3 | 4, (k & 31) << 3 | 4];
            let d = |c: &[u8; 3]| (0..3).map(|i| [2, 4, 3][i] * (c[i] as i32 - rgb[i] as i32).pow(2)).sum::<i32>();
            (0..colours.len()).min_by_key(|&i| d(&colours[i])).unwrap_or(0) as u8
        };
        let lut = (0..1usize << 15).map(nearest).collect();
        GifPalette { colours, lut }
    })
}

/// A looping GIF written frame by frame: each frame is mapped through [`gif_palette`] and only
/// its changed rectangle is stored, unchanged pixels inside it transparent.
pub(super) struct GifFrames<W: Write> {
    enc: gif::Encoder<W>,
    w: usize,
    h: usize,
    prev: Vec<u8>,
    cur: Vec<u8>,
    first: bool,
}

impl<W: Write> GifFrames<W> {
    pub(super) fn new(out: W, w: usize, h: usize) -> Result<Self> {
        let mut table = [0u8; 768];
        for (i, c) in gif_palette().colours.iter().enumerate() {
            table[3 * i..3 * i + 3].copy_from_slice(c);
        }
        let mut enc = gif::Encoder::new(out, w as u16, h as u16, &table)?;
        enc.set_repeat(gif::Repeat::Infinite)?;
        Ok(Self { enc, w, h, prev: vec![0; w * h], cur: vec![0; w * h], first: true })
    }

    /// Add a frame of packed RGB pixels shown for `delay_cs` hundredths of a second.
    pub(super) fn frame(&mut self, rgb: &[u8], delay_cs: u16) -> Result<()> {
        let lut = &gif_palette().lut;
        for (px, c) in self.cur.iter_mut().zip(rgb.chunks_exact(3)) {
            *px = lut[(c[0] as usize >> 3) << 10 | (c[1] as usize >> 3) << 5 | c[2] as usize >> 3];
        }
        let (w, h) = (self.w, self.h);
        // The rectangle that changed (all of it for the first frame; one pixel if nothing did).
        let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
        if self.first {
            (x0, y0, x1, y1) = (0, 0, w, h);
        } else {
            for y in (0..h).filter(|y| self.cur[y * w..(y + 1) * w] != self.prev[y * w..(y + 1) * w]) {
                let (a, b) = (&self.cur[y * w..(y + 1) * w], &self.prev[y * w..(y + 1) * w]);
                let l = a.iter().zip(b).position(|(p, q)| p != q).unwrap_or(0);
                let r = w - a.iter().rev().zip(b.iter().rev()).position(|(p, q)| p != q).unwrap_or(0);
                (x0, x1, y0, y1) = (x0.min(l), x1.max(r), y0.min(y), y + 1);
            }
            if x1 <= x0 {
                (x0, y0, x1, y1) = (0, 0, 1, 1);
            }
        }
        let transparent = !self.first;
        let (cur, prev) = (&self.cur, &self.prev);
        let pixels: Vec<u8> = (y0..y1).flat_map(|y| (x0..x1).map(move |x| y * w + x)).map(|i| if transparent && cur[i] == prev[i] { GIF_TRANSPARENT } else { cur[i] }).collect();
        // Keep the previous frame under this one; its unchanged pixels show through.
        let (left, top, width, height) = (x0 as u16, y0 as u16, (x1 - x0) as u16, (y1 - y0) as u16);
        let (dispose, transparent) = (gif::DisposalMethod::Keep, transparent.then_some(GIF_TRANSPARENT));
        let frame = gif::Frame { delay: delay_cs, dispose, transparent, left, top, width, height, buffer: Cow::Owned(pixels), ..gif::Frame::default() };
        self.enc.write_frame(&frame)?;
        std::mem::swap(&mut self.cur, &mut self.prev);
        self.first = false;
        Ok(())
    }

    pub(super) fn finish(self) -> Result<()> {
        self.enc.into_inner().and_then(|mut w| w.flush()).map_err(gif::EncodingError::from)?;
        Ok(())
    }
}
