//! Figures for the `brace` CLI: line, x-y (equal aspect), multi-panel, grouped-bar and heat-map
//! charts written as PNG + SVG, and GIF animations of stick arms.
//!
//! Built on plotters without its default features, so no system fonts are looked up (font-kit):
//! DejaVu Sans (regular and bold, `assets/`, Bitstream Vera licence) is embedded in the binary and
//! registered once as "sans-serif".
//!
//! Two plotters 0.3.7 shortcomings are worked around here:
//! - Its ab_glyph text renderer ignores each glyph's left side bearing, so PNG text comes out
//!   unevenly spaced ("tim e"). For bitmaps every text is drawn glyph by glyph, each moved right by
//!   its bearing (read from the embedded font's `glyf` table); tick labels, axis titles and legends
//!   are therefore drawn by this module, not by plotters' mesh and legend code. SVG text is left to
//!   the viewer's renderer.
//! - Its GIF writer quantises every 640x480 frame with NeuQuant (~25 ms a frame). Animations are
//!   rendered into an RGB buffer, mapped through a fixed 256-colour palette and encoded here, only
//!   the changed rectangle of each frame (~3 ms a frame).
//!
//! Robustness: no function panics on empty or non-finite data. Non-finite points are skipped and
//! break a line there; a constant series gets a range around its value; no data at all gives empty
//! axes over 0..1. Shape mismatches (x and y of different lengths, a heat map's rows not matching
//! its axes) are errors.

// Not every chart is wired into a subcommand yet.
#![allow(dead_code)]

use anyhow::{Context, Result, anyhow, bail};
use plotters::coord::Shift;
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::FontTransform;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

pub use plotters::style::RGBColor;

static DEJAVU_SANS: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static DEJAVU_SANS_BOLD: &[u8] = include_bytes!("../assets/DejaVuSans-Bold.ttf");

/// The font family every figure uses (registered from the embedded DejaVu Sans).
const FONT: &str = "sans-serif";
const TITLE_PX: u32 = 24;
const PANEL_TITLE_PX: u32 = 18;
const DESC_PX: u32 = 17;
const TICK_PX: u32 = 15;
const LEGEND_PX: u32 = 15;
const MARKER_PX: u32 = 14;

/// Size of a line, x-y, bar or heat-map figure.
const FIG_SIZE: (u32, u32) = (1000, 640);
/// Height of one panel of [`multi_panel`].
const PANEL_H: u32 = 290;
/// Size of an [`arm_animation`] frame.
const GIF_SIZE: (u32, u32) = (640, 480);

const GRID: RGBColor = RGBColor(222, 222, 222);
const GRID_LIGHT: RGBColor = RGBColor(243, 243, 243);
const AXIS: RGBColor = RGBColor(90, 90, 90);

/// Register the embedded fonts with plotters, once per process.
fn ensure_fonts() -> Result<()> {
    static DONE: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU_SANS)
            .map_err(|_| "DejaVuSans.ttf".to_string())?;
        plotters::style::register_font(FONT, FontStyle::Bold, DEJAVU_SANS_BOLD)
            .map_err(|_| "DejaVuSans-Bold.ttf".to_string())?;
        Ok(())
    })
    .clone()
    .map_err(|f| anyhow!("embedded font {f} could not be loaded"))
}

fn draw_err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plot drawing failed: {e}")
}

// ---------------------------------------------------------------------------------------------
// Public types
// ---------------------------------------------------------------------------------------------

/// The Okabe-Ito colour-blind-safe palette, ordered for contrast on white (yellow last).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(230, 159, 0),   // orange
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(0, 0, 0),       // black
    RGBColor(240, 228, 66),  // yellow
];

/// Colour `i` of [`PALETTE`], cycling.
pub fn palette(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Style {
    #[default]
    Solid,
    Dashed,
    Dotted,
    /// Markers only, no line.
    Points,
}

/// One data series: `x[i]` against `y[i]`. Colour: `colour` if set, else [`palette`] of the
/// series' index in the slice it is passed in.
#[derive(Clone, Copy, Debug)]
pub struct Series<'a> {
    pub label: &'a str,
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub style: Style,
    pub colour: Option<RGBColor>,
}

impl<'a> Series<'a> {
    /// A solid line in the palette colour of its index.
    pub fn new(label: &'a str, x: &'a [f64], y: &'a [f64]) -> Self {
        Self {
            label,
            x,
            y,
            style: Style::Solid,
            colour: None,
        }
    }
    pub fn style(mut self, style: Style) -> Self {
        self.style = style;
        self
    }
    pub fn colour(mut self, colour: RGBColor) -> Self {
        self.colour = Some(colour);
        self
    }
}

/// A labelled point drawn as a black triangle (e.g. an elbow bracing point).
#[derive(Clone, Copy, Debug)]
pub struct Marker<'a> {
    pub label: &'a str,
    pub x: f64,
    pub y: f64,
}

/// One panel of a [`multi_panel`] figure.
#[derive(Clone, Debug)]
pub struct Panel<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: Vec<Series<'a>>,
}

/// One arm in one animation frame.
#[derive(Clone, Debug)]
pub struct ArmPose {
    pub label: String,
    /// Polyline from the base through every joint to the hand (the last point).
    pub joints: Vec<(f64, f64)>,
    /// Index into [`PALETTE`].
    pub colour: usize,
}

/// One animation frame: the time shown in the title and every arm's pose. Arms are matched across
/// frames by their position in `arms` (for the hand's trace).
#[derive(Clone, Debug)]
pub struct Frame {
    pub t: f64,
    pub arms: Vec<ArmPose>,
}

/// The static part of an [`arm_animation`].
#[derive(Clone, Copy, Debug)]
pub struct Scene<'a> {
    /// The desired hand path, drawn dashed.
    pub desired: &'a [(f64, f64)],
    /// Height of the table surface, drawn as a thick grey hatched line.
    pub table_y: Option<f64>,
    /// Labelled points, e.g. the elbow's bracing points.
    pub markers: &'a [Marker<'a>],
    pub x_label: &'a str,
    pub y_label: &'a str,
}

impl Default for Scene<'_> {
    fn default() -> Self {
        Self {
            desired: &[],
            table_y: None,
            markers: &[],
            x_label: "x (m)",
            y_label: "y (m)",
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Public functions
// ---------------------------------------------------------------------------------------------

/// Line chart of `series` against a shared x axis; writes `<path_stem>.png` (1000x640) and
/// `<path_stem>.svg`. A legend is drawn when there is more than one series.
pub fn line_chart(
    path_stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    single_panel(path_stem, title, x_label, y_label, series, &[], false)
}

/// Like [`line_chart`] but with equal scaling of x and y (a circle looks round), and `markers`
/// drawn as labelled black triangles. For a hand's path against the desired one.
pub fn xy_chart(
    path_stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    markers: &[Marker],
) -> Result<()> {
    single_panel(path_stem, title, x_label, y_label, series, markers, true)
}

/// One untitled panel under the figure's title.
fn single_panel(
    path_stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    markers: &[Marker],
    equal_aspect: bool,
) -> Result<()> {
    let fig = LinesFigure {
        title,
        panels: vec![PanelSpec { title: None, x_label, y_label, series, markers, equal_aspect, y_labels: 8 }],
    };
    write_png_svg(path_stem, FIG_SIZE, &fig)
}

/// Panels stacked vertically under one title, each a line chart with its own title, axes and
/// legend; writes PNG (1000 wide, 290 px per panel) and SVG.
pub fn multi_panel(path_stem: &Path, title: &str, panels: &[Panel]) -> Result<()> {
    let specs: Vec<PanelSpec> = panels
        .iter()
        .map(|p| PanelSpec {
            title: Some(p.title),
            x_label: p.x_label,
            y_label: p.y_label,
            series: &p.series,
            markers: &[],
            equal_aspect: false,
            y_labels: 5,
        })
        .collect();
    let h = (TITLE_PX + 20 + PANEL_H * panels.len() as u32).max(FIG_SIZE.1 / 2);
    write_png_svg(
        path_stem,
        (FIG_SIZE.0, h),
        &LinesFigure {
            title,
            panels: specs,
        },
    )
}

/// Grouped bar chart: one cluster per category, one bar per group in it (`groups[g].1[c]` is
/// group g's value for category c). Non-finite values leave a gap. Writes PNG and SVG.
pub fn bar_chart(
    path_stem: &Path,
    title: &str,
    y_label: &str,
    categories: &[&str],
    groups: &[(&str, &[f64])],
) -> Result<()> {
    for (name, values) in groups {
        if values.len() != categories.len() {
            bail!(
                "bar chart {title:?}: group {name:?} has {} values for {} categories",
                values.len(),
                categories.len()
            );
        }
    }
    write_png_svg(
        path_stem,
        FIG_SIZE,
        &BarFigure {
            title,
            y_label,
            categories,
            groups,
        },
    )
}

/// Heat map of `z[j][i]` at (`xs[i]`, `ys[j]`) (one row per y), cells centred on the given
/// coordinates (which must be strictly increasing), viridis colours with a colour bar labelled
/// `z_label`. Non-finite cells are light grey. Writes PNG and SVG.
#[allow(clippy::too_many_arguments)]
pub fn heat_map(
    path_stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    z_label: &str,
    xs: &[f64],
    ys: &[f64],
    z: &[Vec<f64>],
) -> Result<()> {
    if z.len() != ys.len() {
        bail!(
            "heat map {title:?}: {} rows of z for {} y values",
            z.len(),
            ys.len()
        );
    }
    if let Some((j, row)) = z.iter().enumerate().find(|(_, r)| r.len() != xs.len()) {
        bail!(
            "heat map {title:?}: row {j} of z has {} values for {} x values",
            row.len(),
            xs.len()
        );
    }
    let x_edges = cell_edges(xs).with_context(|| format!("heat map {title:?}: x values"))?;
    let y_edges = cell_edges(ys).with_context(|| format!("heat map {title:?}: y values"))?;
    let fig = HeatFigure {
        title,
        x_label,
        y_label,
        z_label,
        x_edges,
        y_edges,
        z,
    };
    write_png_svg(path_stem, FIG_SIZE, &fig)
}

/// Animated GIF (640x480, looping, `frame_ms` per frame, rounded to 10 ms) of stick arms over a
/// static scene, with each hand's trace so far. The view shows at least `bounds` = ([xmin, xmax],
/// [ymin, ymax]), widened to equal aspect; invalid bounds are replaced by the data's extent.
/// Anything outside is clipped. No frames gives a one-frame GIF of the scene.
pub fn arm_animation(
    path: &Path,
    title: &str,
    scene: &Scene,
    frames: &[Frame],
    bounds: ([f64; 2], [f64; 2]),
    frame_ms: u32,
) -> Result<()> {
    ensure_fonts()?;
    create_parent(path)?;
    write_animation(path, title, scene, frames, bounds, frame_ms)
        .with_context(|| format!("writing {}", path.display()))
}

// ---------------------------------------------------------------------------------------------
// Output plumbing
// ---------------------------------------------------------------------------------------------

/// How text reaches the backend: glyph by glyph with corrected bearings (bitmaps), or as whole
/// strings for the viewer to lay out (SVG).
#[derive(Clone, Copy, Debug)]
struct Ink {
    per_glyph: bool,
}

const BITMAP: Ink = Ink { per_glyph: true };
const VECTOR: Ink = Ink { per_glyph: false };

/// Something that can be drawn on any backend (so PNG and SVG share one drawing code).
trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, ink: Ink) -> Result<()>;
}

fn with_suffix(stem: &Path, ext: &str) -> PathBuf {
    // Append rather than `with_extension`, so "fig.r0.25" keeps its ".25".
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

fn create_parent(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    Ok(())
}

fn write_png_svg<F: Figure>(stem: &Path, size: (u32, u32), fig: &F) -> Result<()> {
    ensure_fonts()?;
    create_parent(stem)?;
    let png = with_suffix(stem, "png");
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        fig.draw(&root, BITMAP)
            .with_context(|| format!("drawing {}", png.display()))?;
        root.present()
            .map_err(draw_err)
            .with_context(|| format!("writing {}", png.display()))?;
    }
    let svg = with_suffix(stem, "svg");
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        fig.draw(&root, VECTOR)
            .with_context(|| format!("drawing {}", svg.display()))?;
        root.present()
            .map_err(draw_err)
            .with_context(|| format!("writing {}", svg.display()))?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Text
// ---------------------------------------------------------------------------------------------

/// The little of a TrueType font needed to place glyphs: character to glyph (cmap format 4) and
/// each glyph's outline left edge (`glyf` xMin), in font units.
struct GlyphEdges {
    data: &'static [u8],
    cmap4: usize,
    loca: usize,
    glyf: usize,
    long_loca: bool,
    /// ab_glyph scales a font so that ascent - descent is the pixel size.
    units_per_px_size: f64,
    /// Ascent as a fraction of that size.
    ascent: f64,
    /// plotters' SVG backend writes `font-size` as size / 1.24, i.e. smaller than ab_glyph draws
    /// the same size in a bitmap (ascent - descent is 1.164 em in DejaVu Sans); SVG text is scaled
    /// by this so both look alike and match the measured layout.
    svg_scale: f64,
}

fn be16(d: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_be_bytes([*d.get(at)?, *d.get(at + 1)?]))
}

fn be32(d: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_be_bytes([
        *d.get(at)?,
        *d.get(at + 1)?,
        *d.get(at + 2)?,
        *d.get(at + 3)?,
    ]))
}

impl GlyphEdges {
    fn parse(data: &'static [u8]) -> Option<Self> {
        let n = be16(data, 4)? as usize;
        let table = |tag: &[u8]| {
            (0..n).find_map(|i| {
                let r = 12 + 16 * i;
                (data.get(r..r + 4)? == tag)
                    .then(|| be32(data, r + 8))
                    .flatten()
                    .map(|o| o as usize)
            })
        };
        let head = table(b"head")?;
        let hhea = table(b"hhea")?;
        let cmap = table(b"cmap")?;
        let os2 = table(b"OS/2");
        let (mut asc, mut desc) = (be16(data, hhea + 4)? as i16, be16(data, hhea + 6)? as i16);
        // ttf-parser (under ab_glyph) prefers the typographic metrics when the font asks for it.
        if let Some(os2) = os2.filter(|&o| be16(data, o + 62).is_some_and(|f| f & 0x80 != 0)) {
            asc = be16(data, os2 + 68)? as i16;
            desc = be16(data, os2 + 70)? as i16;
        }
        let subtables = be16(data, cmap + 2)? as usize;
        let cmap4 = (0..subtables).find_map(|i| {
            let r = cmap + 4 + 8 * i;
            let (platform, encoding) = (be16(data, r)?, be16(data, r + 2)?);
            let off = cmap + be32(data, r + 4)? as usize;
            ((platform == 3 && encoding == 1 || platform == 0) && be16(data, off)? == 4)
                .then_some(off)
        })?;
        Some(Self {
            data,
            cmap4,
            loca: table(b"loca")?,
            glyf: table(b"glyf")?,
            long_loca: be16(data, head + 50)? == 1,
            units_per_px_size: (asc as f64 - desc as f64).max(1.0),
            ascent: asc as f64 / (asc as f64 - desc as f64).max(1.0),
            svg_scale: 1.24 * be16(data, head + 18)? as f64 / (asc as f64 - desc as f64).max(1.0),
        })
    }

    fn glyph_id(&self, c: char) -> Option<u16> {
        let c = u32::from(c);
        if c > 0xFFFF {
            return Some(0);
        }
        let c = c as u16;
        let d = self.data;
        let t = self.cmap4;
        let segs = be16(d, t + 6)? as usize / 2;
        let ends = t + 14;
        let starts = ends + 2 * segs + 2;
        let deltas = starts + 2 * segs;
        let ranges = deltas + 2 * segs;
        for s in 0..segs {
            if be16(d, ends + 2 * s)? < c {
                continue;
            }
            let start = be16(d, starts + 2 * s)?;
            if start > c {
                return Some(0);
            }
            let delta = be16(d, deltas + 2 * s)?;
            let range = be16(d, ranges + 2 * s)? as usize;
            if range == 0 {
                return Some(c.wrapping_add(delta));
            }
            let g = be16(d, ranges + 2 * s + range + 2 * (c - start) as usize)?;
            return Some(if g == 0 { 0 } else { g.wrapping_add(delta) });
        }
        Some(0)
    }

    /// The glyph's outline left edge in font units; None for a glyph without outline (space).
    fn x_min(&self, c: char) -> Option<i16> {
        let g = self.glyph_id(c)? as usize;
        let (a, b) = if self.long_loca {
            (
                be32(self.data, self.loca + 4 * g)? as usize,
                be32(self.data, self.loca + 4 * g + 4)? as usize,
            )
        } else {
            (
                2 * be16(self.data, self.loca + 2 * g)? as usize,
                2 * be16(self.data, self.loca + 2 * g + 2)? as usize,
            )
        };
        if b <= a {
            return None;
        }
        Some(be16(self.data, self.glyf + a + 2)? as i16)
    }
}

fn glyph_edges(bold: bool) -> Option<&'static GlyphEdges> {
    static REGULAR: OnceLock<Option<GlyphEdges>> = OnceLock::new();
    static BOLD: OnceLock<Option<GlyphEdges>> = OnceLock::new();
    if bold {
        BOLD.get_or_init(|| GlyphEdges::parse(DEJAVU_SANS_BOLD))
            .as_ref()
    } else {
        REGULAR
            .get_or_init(|| GlyphEdges::parse(DEJAVU_SANS))
            .as_ref()
    }
}

/// Text rotation: none, reading upwards (a y axis title), or reading downwards.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Rot {
    None,
    Up,
    Down,
}

/// How to draw one text: size, weight, anchor, rotation, colour.
#[derive(Clone, Copy)]
struct Txt {
    px: u32,
    bold: bool,
    h: HPos,
    v: VPos,
    rot: Rot,
    colour: RGBColor,
}

impl Txt {
    fn new(px: u32) -> Self {
        Self {
            px,
            bold: false,
            h: HPos::Left,
            v: VPos::Top,
            rot: Rot::None,
            colour: BLACK,
        }
    }
    fn bold(mut self) -> Self {
        self.bold = true;
        self
    }
    fn at(mut self, h: HPos, v: VPos) -> Self {
        self.h = h;
        self.v = v;
        self
    }
    fn rot(mut self, rot: Rot) -> Self {
        self.rot = rot;
        self
    }
    fn font(&self) -> FontDesc<'static> {
        // The tuple form: `.into_font().style(Bold)` draws regular glyphs in PNG (0.3.7).
        let f = if self.bold {
            (FONT, self.px as f64, FontStyle::Bold).into_font()
        } else {
            (FONT, self.px as f64).into_font()
        };
        f.transform(match self.rot {
            Rot::None => FontTransform::None,
            Rot::Up => FontTransform::Rotate270,
            Rot::Down => FontTransform::Rotate90,
        })
    }
}

fn text_size(text: &str, px: u32) -> (u32, u32) {
    (FONT, px as f64)
        .into_font()
        .box_size(text)
        .unwrap_or((text.len() as u32 * px / 2, px))
}

/// Draw `text` anchored at `pos` (relative to `area`). On bitmaps each glyph is drawn on its own,
/// moved right by its left side bearing, which plotters' ab_glyph renderer drops.
fn put_text<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    t: Txt,
    pos: (i32, i32),
    ink: Ink,
) -> Result<()> {
    if text.is_empty() {
        return Ok(());
    }
    let font = t.font();
    let edges = glyph_edges(t.bold);
    let (true, Some(edges)) = (ink.per_glyph, edges) else {
        let scale = edges.map_or(1.0, |e| e.svg_scale);
        let font = font.resize(t.px as f64 * scale);
        let style = TextStyle::from(font)
            .color(&t.colour)
            .pos(Pos::new(t.h, t.v));
        return area.draw_text(text, &style, pos).map_err(draw_err);
    };
    let ((x0, _), (x1, _)) = font.layout_box(text).map_err(draw_err)?;
    let w = x1 - x0;
    let dx = match t.h {
        HPos::Left => 0,
        HPos::Right => -w,
        HPos::Center => -w / 2,
    };
    // plotters' ab_glyph puts the baseline at half the size below the text origin; anchor the
    // box from ascender to descender line instead (plotters' own box is 1/1.24 of the size tall,
    // which leaves centred text 0.2 of the size too high).
    let size = t.px as f64;
    let baseline = match t.v {
        VPos::Top => edges.ascent * size,
        VPos::Center => (edges.ascent - 0.5) * size,
        VPos::Bottom => (edges.ascent - 1.0) * size,
    };
    let dy = (baseline - 0.5 * size).round() as i32;
    let trans = font.get_transform();
    let style = TextStyle::from(font.clone())
        .color(&t.colour)
        .pos(Pos::new(HPos::Left, VPos::Top));
    let scale = t.px as f64 / edges.units_per_px_size;
    for (i, c) in text.char_indices() {
        let Some(x_min) = edges.x_min(c) else {
            continue;
        };
        let pen = if i == 0 {
            0
        } else {
            font.layout_box(&text[..i]).map_err(draw_err)?.1.0
        };
        let bearing = (x_min as f64 * scale).floor() as i32;
        let (ox, oy) = trans.transform(pen + bearing + dx - x0, dy);
        area.draw_text(&text[i..i + c.len_utf8()], &style, (pos.0 + ox, pos.1 + oy))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// Split a strip off the top of `area` and write `text` centred in it in bold; returns the rest.
fn split_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    px: u32,
    ink: Ink,
) -> Result<DrawingArea<DB, Shift>> {
    let h = px + px / 2 + 8;
    let (top, rest) = area.split_vertically(h);
    let (w, _) = top.dim_in_pixel();
    let t = Txt::new(px).bold().at(HPos::Center, VPos::Center);
    put_text(&top, text, t, (w as i32 / 2, h as i32 / 2), ink)?;
    Ok(rest)
}

// ---------------------------------------------------------------------------------------------
// Ranges and ticks
// ---------------------------------------------------------------------------------------------

/// Extent of the finite values, if any.
fn finite_extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A drawable range from a data extent: `frac` of the span added on each side; a constant value
/// gets +-10 % of itself (+-1 around zero); no data gives 0..1.
fn padded_range(extent: Option<(f64, f64)>, frac: f64) -> Result<(f64, f64)> {
    let (lo, hi) = match extent {
        None => return Ok((0.0, 1.0)),
        Some(e) => e,
    };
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
fn ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    RangedCoordf64::from(lo..hi).key_points(n.max(2))
}

/// Tick label formatter with the same number of decimals on every tick of an axis, switching to
/// scientific notation for very large or very small magnitudes.
fn tick_formatter(lo: f64, hi: f64, n: usize) -> impl Fn(&f64) -> String {
    let kp = ticks(lo, hi, n);
    let step = if kp.len() >= 2 {
        (kp[1] - kp[0]).abs()
    } else {
        (hi - lo).abs()
    };
    let step = if step > 0.0 && step.is_finite() {
        step
    } else {
        1.0
    };
    let mag = lo.abs().max(hi.abs());
    let sci = !(1e-3..1e5).contains(&mag);
    let exp = if sci && mag > 0.0 {
        mag.log10().floor() as i32
    } else {
        0
    };
    let step_exp = (step.log10() + 1e-9).floor() as i32;
    let decimals = if sci {
        (exp - step_exp).clamp(0, 6)
    } else {
        (-step_exp).clamp(0, 10)
    } as usize;
    move |v: &f64| {
        // Snap values that are zero up to rounding, so no "-0.00" or "3e-17".
        let v = if v.abs() < step * 1e-6 { 0.0 } else { *v };
        if sci && v != 0.0 {
            format!("{:.*}e{}", decimals, v / 10f64.powi(exp), exp)
        } else {
            format!("{v:.decimals$}")
        }
    }
}

/// Widest tick label (in pixels) an axis over lo..hi with `n` labels will show.
fn max_tick_width(lo: f64, hi: f64, n: usize) -> u32 {
    let f = tick_formatter(lo, hi, n);
    ticks(lo, hi, n)
        .iter()
        .map(|v| text_size(&f(v), TICK_PX).0)
        .max()
        .unwrap_or(0)
}

/// Split a series into runs of consecutive finite points.
fn finite_runs(x: &[f64], y: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut runs = vec![];
    let mut cur = vec![];
    for (&a, &b) in x.iter().zip(y) {
        if a.is_finite() && b.is_finite() {
            cur.push((a, b));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

// ---------------------------------------------------------------------------------------------
// Layout, axes, legends
// ---------------------------------------------------------------------------------------------

/// Pixel layout of one chart inside its area: margins and label-area sizes.
#[derive(Clone, Copy, Debug)]
struct Layout {
    top: u32,
    right: u32,
    left: u32,
    bottom: u32,
    x_area: u32,
    y_area: u32,
}

impl Layout {
    fn plot_px(&self, area: (u32, u32)) -> (f64, f64) {
        let w = area.0 as f64 - (self.left + self.right + self.y_area) as f64;
        let h = area.1 as f64 - (self.top + self.bottom + self.x_area) as f64;
        (w.max(10.0), h.max(10.0))
    }
    fn build<'a, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
        view: &View,
    ) -> Result<Chart2d<'a, DB>> {
        ChartBuilder::on(area)
            .margin_top(self.top)
            .margin_right(self.right)
            .margin_left(self.left)
            .margin_bottom(self.bottom)
            .x_label_area_size(self.x_area)
            .y_label_area_size(self.y_area)
            .build_cartesian_2d(view.x.0..view.x.1, view.y.0..view.y.1)
            .map_err(draw_err)
    }
}

/// Layout for an axis pair with tick labels over the given ranges.
fn axis_layout(
    x: (f64, f64),
    y: (f64, f64),
    x_labels: usize,
    y_labels: usize,
    tick_px: u32,
    desc_px: u32,
) -> Layout {
    let tick_h = text_size("0123456789", tick_px).1;
    let desc_h = text_size("Ag", desc_px).1;
    let scale = tick_px as f64 / TICK_PX as f64;
    let y_w = (max_tick_width(y.0, y.1, y_labels) as f64 * scale) as u32;
    let x_w = (max_tick_width(x.0, x.1, x_labels) as f64 * scale) as u32;
    Layout {
        top: tick_h / 2 + 6,
        right: (x_w / 2 + 8).max(16),
        left: 8,
        bottom: 6,
        x_area: tick_h + desc_h + 24,
        y_area: y_w + 14 + desc_h + 12,
    }
}

/// A range pair.
#[derive(Clone, Copy, Debug, PartialEq)]
struct View {
    x: (f64, f64),
    y: (f64, f64),
}

impl View {
    /// Widen one axis so a data unit is as long in x as in y on a plot of `px` pixels.
    fn equalise(&mut self, px: (f64, f64)) {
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
    fn normalise(&self, p: (f64, f64)) -> (f64, f64) {
        (
            (p.0 - self.x.0) / (self.x.1 - self.x.0),
            (p.1 - self.y.0) / (self.y.1 - self.y.0),
        )
    }
    fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= self.x.0 && p.0 <= self.x.1 && p.1 >= self.y.0 && p.1 <= self.y.1
    }
}

type Chart2d<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Grid lines and tick marks without labels (plotters would draw the labels with misplaced
/// glyphs; [`label_axes`] draws them).
fn draw_grid<DB: DrawingBackend>(
    chart: &mut Chart2d<DB>,
    x_labels: usize,
    y_labels: usize,
    x_grid: bool,
) -> Result<()> {
    let blank = |_: &f64| String::new();
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(x_labels)
        .y_labels(y_labels)
        .x_label_formatter(&blank)
        .y_label_formatter(&blank)
        .bold_line_style(GRID)
        .light_line_style(GRID_LIGHT)
        .max_light_lines(4)
        .axis_style(AXIS);
    if !x_grid {
        mesh.disable_x_mesh();
    }
    mesh.draw().map_err(draw_err)
}

/// Tick labels and axis titles around a chart's plot rectangle.
struct AxisText<'s> {
    /// (number of labels, title) of the x axis, if it is labelled.
    x: Option<(usize, &'s str)>,
    /// (number of labels, title) of the y axis, if it is labelled.
    y: Option<(usize, &'s str)>,
    /// The y axis is on the right (a colour bar).
    y_right: bool,
    tick_px: u32,
    desc_px: u32,
    /// Width of the y label area and height of the x label area, for the titles' places.
    y_area: u32,
    x_area: u32,
}

fn label_axes<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &Chart2d<DB>,
    view: &View,
    ax: &AxisText,
    ink: Ink,
) -> Result<()> {
    let base = area.get_base_pixel();
    let plot = chart.plotting_area().strip_coord_spec();
    let pb = plot.get_base_pixel();
    let (pw, ph) = plot.dim_in_pixel();
    let (rx, ry, pw, ph) = (pb.0 - base.0, pb.1 - base.1, pw as i32, ph as i32);
    let tick = Txt::new(ax.tick_px);
    let desc = Txt::new(ax.desc_px);
    if let Some((n, title)) = ax.x {
        let f = tick_formatter(view.x.0, view.x.1, n);
        for v in ticks(view.x.0, view.x.1, n) {
            let px = chart.backend_coord(&(v, view.y.0)).0 - base.0;
            put_text(
                area,
                &f(&v),
                tick.at(HPos::Center, VPos::Top),
                (px, ry + ph + 10),
                ink,
            )?;
        }
        let at = (rx + pw / 2, ry + ph + ax.x_area as i32 - 4);
        put_text(area, title, desc.at(HPos::Center, VPos::Bottom), at, ink)?;
    }
    if let Some((n, title)) = ax.y {
        let f = tick_formatter(view.y.0, view.y.1, n);
        for v in ticks(view.y.0, view.y.1, n) {
            let py = chart.backend_coord(&(view.x.0, v)).1 - base.1;
            if ax.y_right {
                put_text(
                    area,
                    &f(&v),
                    tick.at(HPos::Left, VPos::Center),
                    (rx + pw + 10, py),
                    ink,
                )?;
            } else {
                put_text(
                    area,
                    &f(&v),
                    tick.at(HPos::Right, VPos::Center),
                    (rx - 10, py),
                    ink,
                )?;
            }
        }
        if ax.y_right {
            let at = (rx + pw + ax.y_area as i32 - 2, ry + ph / 2);
            put_text(
                area,
                title,
                desc.at(HPos::Center, VPos::Top).rot(Rot::Down),
                at,
                ink,
            )?;
        } else {
            let at = (rx - ax.y_area as i32 + 2, ry + ph / 2);
            put_text(
                area,
                title,
                desc.at(HPos::Center, VPos::Top).rot(Rot::Up),
                at,
                ink,
            )?;
        }
    }
    Ok(())
}

/// A legend entry's sample.
#[derive(Clone, Copy, Debug)]
enum Glyph {
    Line(Style, RGBColor),
    Thick(RGBColor),
    Bar(RGBColor),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Corner {
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
    UpperMiddle,
    LowerMiddle,
}

const LEGEND_PAD: f64 = 7.0;
const LEGEND_GLYPH: f64 = 28.0;
const LEGEND_GAP: f64 = 6.0;
const LEGEND_INSET: f64 = 6.0;

fn legend_row(px: u32) -> f64 {
    (px as f64 * 1.45).round()
}

/// How a legend is laid out: text size, and entries in a column or in one row (for short plots).
#[derive(Clone, Copy, Debug)]
struct LegendStyle {
    px: u32,
    horizontal: bool,
}

const LEGEND_COL_GAP: f64 = 16.0;

/// Legend box size in pixels and each entry's (glyph x, row centre y) inside it.
fn legend_slots(labels: &[&str], ls: LegendStyle) -> ((f64, f64), Vec<(f64, f64)>) {
    let row = legend_row(ls.px);
    let widths: Vec<f64> = labels
        .iter()
        .map(|l| text_size(l, ls.px).0 as f64)
        .collect();
    let entry = |w: f64| LEGEND_GLYPH + LEGEND_GAP + w;
    if ls.horizontal {
        let mut x = LEGEND_PAD;
        let mut slots = vec![];
        for &w in &widths {
            slots.push((x, LEGEND_PAD + 0.5 * row));
            x += entry(w) + LEGEND_COL_GAP;
        }
        let w = if widths.is_empty() {
            2.0 * LEGEND_PAD
        } else {
            x - LEGEND_COL_GAP + LEGEND_PAD
        };
        ((w, 2.0 * LEGEND_PAD + row), slots)
    } else {
        let w = widths.iter().copied().fold(0.0, f64::max);
        let slots = (0..labels.len())
            .map(|k| (LEGEND_PAD, LEGEND_PAD + row * (k as f64 + 0.5)))
            .collect();
        (
            (
                2.0 * LEGEND_PAD + entry(w),
                2.0 * LEGEND_PAD + labels.len() as f64 * row,
            ),
            slots,
        )
    }
}

fn legend_size(labels: &[&str], ls: LegendStyle) -> (f64, f64) {
    legend_slots(labels, ls).0
}

/// A one-row legend for plots too short for a column, when the row fits.
fn legend_style(labels: &[&str], plot_px: (f64, f64)) -> LegendStyle {
    let row = LegendStyle {
        px: LEGEND_PX,
        horizontal: true,
    };
    let horizontal =
        plot_px.1 < 360.0 && labels.len() > 1 && legend_size(labels, row).0 <= 0.7 * plot_px.0;
    LegendStyle {
        px: LEGEND_PX,
        horizontal,
    }
}

/// Points along polylines in normalised plot coordinates, dense enough to find empty corners.
fn sample_polylines(
    runs: &[Vec<(f64, f64)>],
    view: &View,
    points_only: bool,
    out: &mut Vec<(f64, f64)>,
) {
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
fn place_legend(
    samples: &[(f64, f64)],
    view: &mut View,
    plot_px: (f64, f64),
    legend: (f64, f64),
    may_widen: bool,
) -> Corner {
    use Corner::*;
    let (lw, lh) = (legend.0 / plot_px.0, legend.1 / plot_px.1);
    let (ix, iy) = (LEGEND_INSET / plot_px.0, LEGEND_INSET / plot_px.1);
    let (cx, cy) = (8.0 / plot_px.0, 8.0 / plot_px.1);
    let count = |x0: f64, y0: f64| {
        samples
            .iter()
            .filter(|p| {
                p.0 >= x0 - cx && p.0 <= x0 + lw + cx && p.1 >= y0 - cy && p.1 <= y0 + lh + cy
            })
            .count()
    };
    let cands = [
        (UpperRight, 1.0 - ix - lw, 1.0 - iy - lh),
        (UpperLeft, ix, 1.0 - iy - lh),
        (LowerRight, 1.0 - ix - lw, iy),
        (LowerLeft, ix, iy),
        (UpperMiddle, 0.5 - lw / 2.0, 1.0 - iy - lh),
        (LowerMiddle, 0.5 - lw / 2.0, iy),
    ];
    let (best, hits) = cands
        .iter()
        .map(|&(pos, x0, y0)| (pos, count(x0, y0)))
        .min_by_key(|&(_, c)| c)
        .unwrap_or((UpperRight, 0));
    if hits == 0 || !may_widen || lh >= 0.5 {
        return best;
    }
    let band = lh + iy + 2.0 * cy;
    let span = view.y.1 - view.y.0;
    view.y.1 = view.y.0 + span / (1.0 - band);
    UpperRight
}

fn draw_glyph<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    g: Glyph,
    x: i32,
    y: i32,
) -> Result<()> {
    let w = LEGEND_GLYPH as i32 - 2;
    match g {
        Glyph::Line(Style::Solid, c) => area.draw(&PathElement::new(
            vec![(x, y), (x + w, y)],
            c.stroke_width(2),
        )),
        Glyph::Line(Style::Dashed, c) => {
            area.draw(&PathElement::new(
                vec![(x, y), (x + 9, y)],
                c.stroke_width(2),
            ))
            .map_err(draw_err)?;
            area.draw(&PathElement::new(
                vec![(x + 15, y), (x + w, y)],
                c.stroke_width(2),
            ))
        }
        Glyph::Line(Style::Dotted, c) => {
            for k in 0..4 {
                area.draw(&Circle::new((x + 2 + 7 * k, y), 1.5, c.filled()))
                    .map_err(draw_err)?;
            }
            Ok(())
        }
        Glyph::Line(Style::Points, c) => area.draw(&Circle::new((x + w / 2, y), 3.5, c.filled())),
        Glyph::Thick(c) => area.draw(&PathElement::new(
            vec![(x, y), (x + w, y)],
            c.stroke_width(5),
        )),
        Glyph::Bar(c) => area.draw(&Rectangle::new(
            [(x + 6, y - 6), (x + 20, y + 6)],
            c.filled(),
        )),
    }
    .map_err(draw_err)
}

/// A legend box in a corner of the chart's plot area.
fn draw_legend<DB: DrawingBackend>(
    chart: &Chart2d<DB>,
    corner: Corner,
    entries: &[(&str, Glyph)],
    ls: LegendStyle,
    ink: Ink,
) -> Result<()> {
    if entries.is_empty() {
        return Ok(());
    }
    let plot = chart.plotting_area().strip_coord_spec();
    let (pw, ph) = plot.dim_in_pixel();
    let labels: Vec<&str> = entries.iter().map(|e| e.0).collect();
    let ((w, h), slots) = legend_slots(&labels, ls);
    let (pw, ph) = (pw as f64, ph as f64);
    let x0 = match corner {
        Corner::UpperLeft | Corner::LowerLeft => LEGEND_INSET,
        Corner::UpperRight | Corner::LowerRight => pw - w - LEGEND_INSET,
        Corner::UpperMiddle | Corner::LowerMiddle => (pw - w) / 2.0,
    };
    let y0 = match corner {
        Corner::UpperLeft | Corner::UpperRight | Corner::UpperMiddle => LEGEND_INSET,
        _ => ph - h - LEGEND_INSET,
    };
    let (x0, y0, x1, y1) = (x0 as i32, y0 as i32, (x0 + w) as i32, (y0 + h) as i32);
    plot.draw(&Rectangle::new(
        [(x0, y0), (x1, y1)],
        WHITE.mix(0.92).filled(),
    ))
    .map_err(draw_err)?;
    plot.draw(&Rectangle::new(
        [(x0, y0), (x1, y1)],
        RGBColor(170, 170, 170).stroke_width(1),
    ))
    .map_err(draw_err)?;
    for ((label, glyph), (sx, sy)) in entries.iter().zip(slots) {
        let (gx, cy) = (x0 + sx as i32, y0 + sy as i32);
        draw_glyph(&plot, *glyph, gx, cy)?;
        let tx = gx + (LEGEND_GLYPH + LEGEND_GAP) as i32;
        put_text(
            &plot,
            label,
            Txt::new(ls.px).at(HPos::Left, VPos::Center),
            (tx, cy),
            ink,
        )?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Line / x-y / multi-panel charts
// ---------------------------------------------------------------------------------------------

struct PanelSpec<'s, 'a> {
    title: Option<&'s str>,
    x_label: &'s str,
    y_label: &'s str,
    series: &'s [Series<'a>],
    markers: &'s [Marker<'a>],
    equal_aspect: bool,
    y_labels: usize,
}

struct LinesFigure<'s, 'a> {
    title: &'s str,
    panels: Vec<PanelSpec<'s, 'a>>,
}

impl Figure for LinesFigure<'_, '_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, ink: Ink) -> Result<()> {
        let body = split_title(root, self.title, TITLE_PX, ink)?;
        if self.panels.is_empty() {
            return Ok(());
        }
        let areas: Vec<_> = body
            .split_evenly((self.panels.len(), 1))
            .into_iter()
            .zip(&self.panels)
            .map(|(a, spec)| match spec.title {
                Some(t) => split_title(&a, t, PANEL_TITLE_PX, ink),
                None => Ok(a),
            })
            .collect::<Result<_>>()?;
        // Stacked panels share one y label width, so their plots line up.
        let mut y_area = 0;
        for pass in 0..3 {
            let plans = self
                .panels
                .iter()
                .zip(&areas)
                .map(|(spec, a)| plan_line_panel(spec, a.dim_in_pixel(), y_area))
                .collect::<Result<Vec<_>>>()?;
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
struct LinePlan {
    runs: Vec<Vec<Vec<(f64, f64)>>>,
    view: View,
    layout: Layout,
    corner: Corner,
    legend_style: LegendStyle,
}

const LINE_X_LABELS: usize = 10;

fn plan_line_panel(spec: &PanelSpec, dims: (u32, u32), y_area_min: u32) -> Result<LinePlan> {
    for s in spec.series {
        if s.x.len() != s.y.len() {
            bail!(
                "series {:?} has {} x values but {} y values",
                s.label,
                s.x.len(),
                s.y.len()
            );
        }
    }
    let runs: Vec<Vec<Vec<(f64, f64)>>> =
        spec.series.iter().map(|s| finite_runs(s.x, s.y)).collect();
    let markers: Vec<(f64, f64)> = spec
        .markers
        .iter()
        .map(|m| (m.x, m.y))
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    let all = || runs.iter().flatten().flatten().chain(&markers).copied();
    let x_ext = finite_extent(all().map(|p| p.0));
    let y_ext = finite_extent(all().map(|p| p.1));
    let x_pad = if spec.equal_aspect { 0.05 } else { 0.0 };

    let show_legend = spec.series.len() > 1;
    let labels: Vec<&str> = spec.series.iter().map(|s| s.label).collect();
    let mut corner = Corner::UpperRight;
    let mut view = View {
        x: padded_range(x_ext, x_pad)?,
        y: padded_range(y_ext, 0.05)?,
    };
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
        let mut v = View {
            x: padded_range(x_ext, x_pad)?,
            y: padded_range(y_ext, 0.05)?,
        };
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
    Ok(LinePlan {
        runs,
        view,
        layout,
        corner,
        legend_style,
    })
}

fn draw_line_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    spec: &PanelSpec,
    plan: &LinePlan,
    ink: Ink,
) -> Result<()> {
    let LinePlan {
        runs,
        view,
        layout,
        corner,
        legend_style,
    } = plan;
    let (view, layout, corner, x_labels) = (*view, *layout, *corner, LINE_X_LABELS);
    let show_legend = spec.series.len() > 1;
    let area = area.clone();
    let mut chart = layout.build(&area, &view)?;
    draw_grid(&mut chart, x_labels, spec.y_labels, true)?;
    let ax = AxisText {
        x: Some((x_labels, spec.x_label)),
        y: Some((spec.y_labels, spec.y_label)),
        y_right: false,
        tick_px: TICK_PX,
        desc_px: DESC_PX,
        y_area: layout.y_area,
        x_area: layout.x_area,
    };
    label_axes(&area, &chart, &view, &ax, ink)?;

    // A zero line helps with signed quantities (errors, torques).
    if view.y.0 < 0.0 && view.y.1 > 0.0 && !spec.equal_aspect {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(view.x.0, 0.0), (view.x.1, 0.0)],
                RGBColor(150, 150, 150).stroke_width(1),
            )))
            .map_err(draw_err)?;
    }

    let mut entries = vec![];
    for (i, (s, s_runs)) in spec.series.iter().zip(runs).enumerate() {
        let colour = s.colour.unwrap_or_else(|| palette(i));
        draw_styled_runs(&mut chart, s_runs, s.style, colour)?;
        entries.push((s.label, Glyph::Line(s.style, colour)));
    }
    draw_markers(&area, &mut chart, spec.markers, &view, ink)?;
    if show_legend {
        draw_legend(&chart, corner, &entries, *legend_style, ink)?;
    }
    Ok(())
}

fn draw_styled_runs<DB: DrawingBackend>(
    chart: &mut Chart2d<DB>,
    runs: &[Vec<(f64, f64)>],
    style: Style,
    colour: RGBColor,
) -> Result<()> {
    let line = colour.stroke_width(2);
    for run in runs {
        let pts = run.iter().copied();
        match style {
            Style::Solid | Style::Dashed | Style::Dotted if run.len() == 1 => {
                chart
                    .draw_series(pts.map(|p| Circle::new(p, 2, colour.filled())))
                    .map_err(draw_err)?;
            }
            Style::Solid => {
                chart
                    .draw_series(LineSeries::new(pts, line))
                    .map_err(draw_err)?;
            }
            Style::Dashed => {
                chart
                    .draw_series(DashedLineSeries::new(pts, 9, 6, line))
                    .map_err(draw_err)?;
            }
            Style::Dotted => {
                chart
                    .draw_series(DottedLineSeries::new(pts, 0, 7, move |c| {
                        Circle::new(c, 1.5, colour.filled())
                    }))
                    .map_err(draw_err)?;
            }
            Style::Points => {
                chart
                    .draw_series(pts.map(|p| Circle::new(p, 2.5, colour.filled())))
                    .map_err(draw_err)?;
            }
        }
    }
    Ok(())
}

/// Black triangles with their labels beside them (to the left in the right quarter).
fn draw_markers<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &mut Chart2d<DB>,
    markers: &[Marker],
    view: &View,
    ink: Ink,
) -> Result<()> {
    let shown: Vec<&Marker> = markers
        .iter()
        .filter(|m| view.contains((m.x, m.y)))
        .collect();
    chart
        .draw_series(
            shown
                .iter()
                .map(|m| TriangleMarker::new((m.x, m.y), 7, BLACK.filled())),
        )
        .map_err(draw_err)?;
    let base = area.get_base_pixel();
    for m in shown {
        let (px, py) = chart.backend_coord(&(m.x, m.y));
        let (px, py) = (px - base.0, py - base.1);
        let t = Txt::new(MARKER_PX);
        if view.normalise((m.x, m.y)).0 > 0.75 {
            put_text(
                area,
                m.label,
                t.at(HPos::Right, VPos::Bottom),
                (px - 9, py - 3),
                ink,
            )?;
        } else {
            put_text(
                area,
                m.label,
                t.at(HPos::Left, VPos::Bottom),
                (px + 9, py - 3),
                ink,
            )?;
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Grouped bars
// ---------------------------------------------------------------------------------------------

struct BarFigure<'s> {
    title: &'s str,
    y_label: &'s str,
    categories: &'s [&'s str],
    groups: &'s [(&'s str, &'s [f64])],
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
        let mut view = View {
            x: (-0.5, n as f64 - 0.5),
            y: (
                if lo < 0.0 { lo - 0.06 * span } else { 0.0 },
                if hi > 0.0 { hi + 0.06 * span } else { 0.0 },
            ),
        };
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
                    for i in 0..=4 {
                        for j in 0..=20 {
                            let x = x0 + (x1 - x0) * i as f64 / 4.0;
                            samples.push(view.normalise((x, v * j as f64 / 20.0)));
                        }
                    }
                }
            }
            corner = place_legend(
                &samples,
                &mut view,
                px,
                legend_size(&labels, legend_style(&labels, px)),
                true,
            );
            layout.y_area = axis_layout((0.0, 1.0), view.y, 2, y_labels, TICK_PX, DESC_PX).y_area;
        }

        let mut chart = layout.build(&area, &view)?;
        draw_grid(&mut chart, 0, y_labels, false)?;
        let ax = AxisText {
            x: None,
            y: Some((y_labels, self.y_label)),
            y_right: false,
            tick_px: TICK_PX,
            desc_px: DESC_PX,
            y_area: layout.y_area,
            x_area: layout.x_area,
        };
        label_axes(&area, &chart, &view, &ax, ink)?;

        let mut entries = vec![];
        for (k, (label, vals)) in self.groups.iter().enumerate() {
            let colour = palette(k);
            let rects = vals
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .map(|(c, &v)| {
                    let (x0, x1) = bar(c, k);
                    Rectangle::new([(x0, 0.0), (x1, v)], colour.filled())
                });
            chart.draw_series(rects).map_err(draw_err)?;
            entries.push((*label, Glyph::Bar(colour)));
        }
        if view.y.0 < 0.0 {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(view.x.0, 0.0), (view.x.1, 0.0)],
                    AXIS.stroke_width(1),
                )))
                .map_err(draw_err)?;
        }

        // Category names centred under their clusters, shrunk to fit their slot.
        let slot = layout.plot_px(dims).0 / n as f64 - 8.0;
        let widest = self
            .categories
            .iter()
            .map(|c| text_size(c, TICK_PX).0)
            .max()
            .unwrap_or(0) as f64;
        let px = if widest > slot {
            ((TICK_PX as f64 * slot / widest).floor() as u32).max(9)
        } else {
            TICK_PX
        };
        let base = area.get_base_pixel();
        for (c, name) in self.categories.iter().enumerate() {
            let (bx, by) = chart.backend_coord(&(c as f64, view.y.0));
            let t = Txt::new(px).at(HPos::Center, VPos::Top);
            put_text(&area, name, t, (bx - base.0, by - base.1 + 9), ink)?;
        }
        if show_legend {
            draw_legend(
                &chart,
                corner,
                &entries,
                legend_style(&labels, layout.plot_px(dims)),
                ink,
            )?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Heat map
// ---------------------------------------------------------------------------------------------

/// Viridis at 10 evenly spaced stops.
const VIRIDIS: [(u8, u8, u8); 10] = [
    (0x44, 0x01, 0x54),
    (0x48, 0x28, 0x78),
    (0x3e, 0x49, 0x89),
    (0x31, 0x68, 0x8e),
    (0x26, 0x82, 0x8e),
    (0x1f, 0x9e, 0x89),
    (0x35, 0xb7, 0x79),
    (0x6e, 0xce, 0x58),
    (0xb5, 0xde, 0x2b),
    (0xfd, 0xe7, 0x25),
];

fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + f * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Cell boundaries around strictly increasing centres (midpoints; end cells mirrored).
fn cell_edges(c: &[f64]) -> Result<Vec<f64>> {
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

struct HeatFigure<'s> {
    title: &'s str,
    x_label: &'s str,
    y_label: &'s str,
    z_label: &'s str,
    x_edges: Vec<f64>,
    y_edges: Vec<f64>,
    z: &'s [Vec<f64>],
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
        let view = View {
            x: edge_range(&self.x_edges),
            y: edge_range(&self.y_edges),
        };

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
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(x_labels)
            .y_labels(y_labels)
            .x_label_formatter(&|_| String::new())
            .y_label_formatter(&|_| String::new())
            .axis_style(AXIS)
            .draw()
            .map_err(draw_err)?;
        let ax = AxisText {
            x: Some((x_labels, self.x_label)),
            y: Some((y_labels, self.y_label)),
            y_right: false,
            tick_px: TICK_PX,
            desc_px: DESC_PX,
            y_area: layout.y_area,
            x_area: layout.x_area,
        };
        label_axes(&main, &chart, &view, &ax, ink)?;
        let cell = |t: f64| {
            if t.is_finite() {
                viridis((t - z0) / (z1 - z0))
            } else {
                RGBColor(215, 215, 215)
            }
        };
        let (xe, ye) = (&self.x_edges, &self.y_edges);
        let cells = self.z.iter().enumerate().flat_map(|(j, row)| {
            row.iter().enumerate().map(move |(i, &v)| {
                Rectangle::new([(xe[i], ye[j]), (xe[i + 1], ye[j + 1])], cell(v).filled())
            })
        });
        chart.draw_series(cells).map_err(draw_err)?;

        // The colour bar: a chart of width 1 over z0..z1 with its axis on the right.
        let mut cb = ChartBuilder::on(&side);
        cb.margin_top(layout.top)
            .margin_bottom(layout.bottom + layout.x_area)
            .margin_left(10)
            .margin_right(0)
            .set_label_area_size(LabelAreaPosition::Right, cb_area);
        let mut bar = cb.build_cartesian_2d(0.0..1.0, z0..z1).map_err(draw_err)?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(z_labels)
            .y_label_formatter(&|_| String::new())
            .set_tick_mark_size(LabelAreaPosition::Right, 5)
            .axis_style(AXIS)
            .draw()
            .map_err(draw_err)?;
        let steps = 128;
        bar.draw_series((0..steps).map(|k| {
            let a = z0 + (z1 - z0) * k as f64 / steps as f64;
            let b = z0 + (z1 - z0) * (k + 1) as f64 / steps as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                viridis((k as f64 + 0.5) / steps as f64).filled(),
            )
        }))
        .map_err(draw_err)?;
        bar.draw_series(std::iter::once(Rectangle::new(
            [(0.0, z0), (1.0, z1)],
            AXIS.stroke_width(1),
        )))
        .map_err(draw_err)?;
        let cb_view = View {
            x: (0.0, 1.0),
            y: (z0, z1),
        };
        let ax = AxisText {
            x: None,
            y: Some((z_labels, self.z_label)),
            y_right: true,
            tick_px: TICK_PX,
            desc_px: DESC_PX,
            y_area: cb_area,
            x_area: 0,
        };
        label_axes(&side, &bar, &cb_view, &ax, ink)?;
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Arm animation
// ---------------------------------------------------------------------------------------------

/// Clip the segment a-b to the view (Liang-Barsky); None if it lies outside.
fn clip_segment(a: (f64, f64), b: (f64, f64), v: &View) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - v.x.0),
        (dx, v.x.1 - a.0),
        (-dy, a.1 - v.y.0),
        (dy, v.y.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    Some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// The visible parts of a polyline (non-finite points break it).
fn clip_polyline(pts: &[(f64, f64)], v: &View) -> Vec<Vec<(f64, f64)>> {
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    if pts.len() == 1 && finite(&pts[0]) && v.contains(pts[0]) {
        return vec![pts.to_vec()];
    }
    let mut out: Vec<Vec<(f64, f64)>> = vec![];
    let mut cur: Vec<(f64, f64)> = vec![];
    let mut flush = |cur: &mut Vec<(f64, f64)>| {
        if cur.len() > 1 {
            out.push(std::mem::take(cur));
        }
        cur.clear();
    };
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let clipped = if finite(&a) && finite(&b) {
            clip_segment(a, b, v)
        } else {
            None
        };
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
    desired: Vec<Vec<(f64, f64)>>,
    legend: Vec<(String, Glyph)>,
    corner: Corner,
}

const ANIM_TICK_PX: u32 = 13;
const ANIM_DESC_PX: u32 = 15;
const ANIM_TITLE_PX: u32 = 16;
const ANIM_LEGEND: LegendStyle = LegendStyle {
    px: LEGEND_PX - 2,
    horizontal: false,
};

fn write_animation(
    path: &Path,
    title: &str,
    scene: &Scene,
    frames: &[Frame],
    bounds: ([f64; 2], [f64; 2]),
    frame_ms: u32,
) -> Result<()> {
    // The view: the bounds if usable, else everything there is to show.
    let valid = |r: [f64; 2]| r[0].is_finite() && r[1].is_finite() && r[1] > r[0];
    let points = || {
        frames
            .iter()
            .flat_map(|f| f.arms.iter().flat_map(|a| a.joints.iter().copied()))
            .chain(scene.desired.iter().copied())
            .chain(scene.markers.iter().map(|m| (m.x, m.y)))
            .filter(|p| p.0.is_finite() && p.1.is_finite())
    };
    let mut view = View {
        x: if valid(bounds.0) {
            (bounds.0[0], bounds.0[1])
        } else {
            padded_range(finite_extent(points().map(|p| p.0)), 0.05)?
        },
        y: if valid(bounds.1) {
            (bounds.1[0], bounds.1[1])
        } else {
            padded_range(
                finite_extent(points().map(|p| p.1).chain(scene.table_y)),
                0.05,
            )?
        },
    };
    let dims = (
        GIF_SIZE.0,
        GIF_SIZE.1 - (ANIM_TITLE_PX + ANIM_TITLE_PX / 2 + 8),
    );
    let (x_labels, y_labels) = (8, 8);
    let mut layout = axis_layout(
        view.x,
        view.y,
        x_labels,
        y_labels,
        ANIM_TICK_PX,
        ANIM_DESC_PX,
    );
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
        legend.push((
            "desired path".to_string(),
            Glyph::Line(Style::Dashed, RGBColor(60, 60, 60)),
        ));
    }
    if legend.len() < 2 {
        legend.clear();
    }
    let corner = if legend.is_empty() {
        Corner::UpperRight
    } else {
        let mut samples = vec![];
        for f in frames {
            for a in &f.arms {
                sample_polylines(std::slice::from_ref(&a.joints), &view, false, &mut samples);
            }
        }
        sample_polylines(&[scene.desired.to_vec()], &view, false, &mut samples);
        let labels: Vec<&str> = legend.iter().map(|l| l.0.as_str()).collect();
        let mut v = view;
        place_legend(
            &samples,
            &mut v,
            layout.plot_px(dims),
            legend_size(&labels, ANIM_LEGEND),
            false,
        )
    };
    let stage = Stage {
        title,
        scene,
        view,
        layout,
        desired: clip_polyline(scene.desired, &view),
        legend,
        corner,
    };

    let (w, h) = (GIF_SIZE.0 as usize, GIF_SIZE.1 as usize);
    let file = std::fs::File::create(path)?;
    let mut gif = GifWriter::new(std::io::BufWriter::new(file), w, h)?;
    let delay_cs = ((frame_ms + 5) / 10).min(u16::MAX as u32) as u16;
    let mut rgb = vec![255u8; w * h * 3];
    let mut traces: Vec<Vec<(f64, f64)>> = vec![];
    for k in 0..frames.len().max(1) {
        let frame = frames.get(k);
        if let Some(f) = frame {
            if traces.len() < f.arms.len() {
                traces.resize(f.arms.len(), vec![]);
            }
            for (i, a) in f.arms.iter().enumerate() {
                let hand = a.joints.last().copied().unwrap_or((f64::NAN, f64::NAN));
                traces[i].push(hand);
            }
        }
        {
            let root = BitMapBackend::with_buffer(&mut rgb, GIF_SIZE).into_drawing_area();
            draw_frame(&root, &stage, frame, &traces)?;
            root.present().map_err(draw_err)?;
        }
        gif.frame(&rgb, delay_cs)?;
    }
    gif.finish()?;
    Ok(())
}

fn draw_frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    st: &Stage,
    frame: Option<&Frame>,
    traces: &[Vec<(f64, f64)>],
) -> Result<()> {
    let ink = BITMAP;
    let view = &st.view;
    root.fill(&WHITE).map_err(draw_err)?;
    let heading = match frame {
        Some(f) if f.t.is_finite() => format!("{}   t = {:.2} s", st.title, f.t),
        _ => st.title.to_string(),
    };
    let body = split_title(root, &heading, ANIM_TITLE_PX, ink)?;
    let mut chart = st.layout.build(&body, view)?;
    draw_grid(&mut chart, 8, 8, true)?;
    let ax = AxisText {
        x: Some((8, st.scene.x_label)),
        y: Some((8, st.scene.y_label)),
        y_right: false,
        tick_px: ANIM_TICK_PX,
        desc_px: ANIM_DESC_PX,
        y_area: st.layout.y_area,
        x_area: st.layout.x_area,
    };
    label_axes(&body, &chart, view, &ax, ink)?;

    // The table: hatching below a thick grey line.
    if let Some(ty) = st
        .scene
        .table_y
        .filter(|y| y.is_finite() && *y >= view.y.0 && *y <= view.y.1)
    {
        let plot = chart.plotting_area().strip_coord_spec();
        let base = plot.get_base_pixel();
        let (pw, ph) = plot.dim_in_pixel();
        let (pw, ph) = (pw as i32, ph as i32);
        let py = chart.backend_coord(&(view.x.0, ty)).1 - base.1;
        let depth = 12.min(ph - py);
        let hatch = RGBColor(160, 160, 160).stroke_width(1);
        let mut x = 0;
        while depth > 0 && x < pw + depth {
            // A line from (x, py) down-left to (x - depth, py + depth), clipped to the plot.
            let (mut x0, mut y0, mut x1, mut y1) = (x - depth, py + depth, x, py);
            if x0 < 0 {
                y0 += x0;
                x0 = 0;
            }
            if x1 > pw {
                y1 += x1 - pw;
                x1 = pw;
            }
            if x1 > x0 {
                plot.draw(&PathElement::new(vec![(x0, y0), (x1, y1)], hatch))
                    .map_err(draw_err)?;
            }
            x += 8;
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(view.x.0, ty), (view.x.1, ty)],
                RGBColor(110, 110, 110).stroke_width(4),
            )))
            .map_err(draw_err)?;
    }

    let dash = RGBColor(60, 60, 60).stroke_width(2);
    for run in &st.desired {
        chart
            .draw_series(DashedLineSeries::new(run.iter().copied(), 8, 5, dash))
            .map_err(draw_err)?;
    }
    if let Some(f) = frame {
        for (a, trace) in f.arms.iter().zip(traces) {
            let c = palette(a.colour).mix(0.55).stroke_width(2);
            for run in clip_polyline(trace, view) {
                chart
                    .draw_series(LineSeries::new(run, c))
                    .map_err(draw_err)?;
            }
        }
        for a in &f.arms {
            draw_arm(&mut chart, a, view)?;
        }
    }
    draw_markers(&body, &mut chart, st.scene.markers, view, ink)?;
    let entries: Vec<(&str, Glyph)> = st.legend.iter().map(|(l, g)| (l.as_str(), *g)).collect();
    draw_legend(&chart, st.corner, &entries, ANIM_LEGEND, ink)?;
    Ok(())
}

fn draw_arm<DB: DrawingBackend>(chart: &mut Chart2d<DB>, arm: &ArmPose, view: &View) -> Result<()> {
    let c = palette(arm.colour);
    for run in clip_polyline(&arm.joints, view) {
        chart
            .draw_series(LineSeries::new(run, c.stroke_width(5)))
            .map_err(draw_err)?;
    }
    let n = arm.joints.len();
    for (i, &p) in arm.joints.iter().enumerate() {
        if !(p.0.is_finite() && p.1.is_finite() && view.contains(p)) {
            continue;
        }
        let res = if i == 0 {
            // The base: a dark square.
            chart.draw_series(std::iter::once(
                EmptyElement::at(p)
                    + Rectangle::new([(-6, -6), (6, 6)], RGBColor(60, 60, 60).filled()),
            ))
        } else if i + 1 == n {
            chart.draw_series(std::iter::once(Circle::new(p, 5, c.filled())))
        } else {
            chart.draw_series(std::iter::once(
                EmptyElement::at(p)
                    + Circle::new((0, 0), 4, WHITE.filled())
                    + Circle::new((0, 0), 4, c.stroke_width(2)),
            ))
        };
        res.map_err(draw_err)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// GIF encoding
// ---------------------------------------------------------------------------------------------

/// Palette index meaning "unchanged since the previous frame".
const GIF_TRANSPARENT: u8 = 255;

/// A fixed 255-colour palette for these charts (white, greys, the Okabe-Ito colours blended
/// towards white for anti-aliased edges, and a coarse colour cube for the rest) with a lookup
/// table from 15-bit RGB to the nearest entry.
struct GifPalette {
    colours: Vec<[u8; 3]>,
    lut: Vec<u8>,
}

fn gif_palette() -> &'static GifPalette {
    static P: OnceLock<GifPalette> = OnceLock::new();
    P.get_or_init(|| {
        let mut colours: Vec<[u8; 3]> = vec![[255, 255, 255], [0, 0, 0]];
        for i in 1..34u32 {
            let v = (i * 255 / 34) as u8;
            colours.push([v, v, v]);
        }
        for c in PALETTE {
            for a in [1.0, 0.8, 0.6, 0.45, 0.3, 0.15] {
                let m = |v: u8| (v as f64 * a + 255.0 * (1.0 - a)).round() as u8;
                colours.push([m(c.0), m(c.1), m(c.2)]);
            }
        }
        for r in [0u8, 64, 128, 191, 255] {
            for g in [0u8, 51, 102, 153, 204, 255] {
                for b in [0u8, 64, 128, 191, 255] {
                    colours.push([r, g, b]);
                }
            }
        }
        debug_assert!(colours.len() <= GIF_TRANSPARENT as usize);
        let lut = (0..1usize << 15)
            .map(|k| {
                let rgb = [
                    ((k >> 10) & 31) << 3 | 4,
                    ((k >> 5) & 31) << 3 | 4,
                    (k & 31) << 3 | 4,
                ];
                let d = |c: &[u8; 3]| {
                    let e = |i: usize| c[i] as i32 - rgb[i] as i32;
                    2 * e(0) * e(0) + 4 * e(1) * e(1) + 3 * e(2) * e(2)
                };
                (0..colours.len())
                    .min_by_key(|&i| d(&colours[i]))
                    .unwrap_or(0) as u8
            })
            .collect();
        GifPalette { colours, lut }
    })
}

/// A looping GIF89a written frame by frame: each frame is mapped through [`gif_palette`] and only
/// its changed rectangle is stored, unchanged pixels inside it transparent.
struct GifWriter<W: Write> {
    out: W,
    w: usize,
    h: usize,
    prev: Vec<u8>,
    cur: Vec<u8>,
    first: bool,
    lzw: Lzw,
}

impl<W: Write> GifWriter<W> {
    fn new(mut out: W, w: usize, h: usize) -> std::io::Result<Self> {
        let pal = gif_palette();
        out.write_all(b"GIF89a")?;
        out.write_all(&(w as u16).to_le_bytes())?;
        out.write_all(&(h as u16).to_le_bytes())?;
        // Global colour table of 256 entries, 8-bit colour resolution.
        out.write_all(&[0xF7, 0, 0])?;
        let mut table = [0u8; 768];
        for (i, c) in pal.colours.iter().enumerate() {
            table[3 * i..3 * i + 3].copy_from_slice(c);
        }
        out.write_all(&table)?;
        // Loop forever.
        out.write_all(b"\x21\xFF\x0BNETSCAPE2.0\x03\x01\x00\x00\x00")?;
        Ok(Self {
            out,
            w,
            h,
            prev: vec![0; w * h],
            cur: vec![0; w * h],
            first: true,
            lzw: Lzw::new(),
        })
    }

    /// Add a frame of packed RGB pixels shown for `delay_cs` hundredths of a second.
    fn frame(&mut self, rgb: &[u8], delay_cs: u16) -> std::io::Result<()> {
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
            for y in 0..h {
                let (a, b) = (
                    &self.cur[y * w..(y + 1) * w],
                    &self.prev[y * w..(y + 1) * w],
                );
                if a == b {
                    continue;
                }
                let l = a.iter().zip(b).position(|(p, q)| p != q).unwrap_or(0);
                let r = w - a
                    .iter()
                    .rev()
                    .zip(b.iter().rev())
                    .position(|(p, q)| p != q)
                    .unwrap_or(0);
                (x0, x1, y0, y1) = (x0.min(l), x1.max(r), y0.min(y), y + 1);
            }
            if x1 <= x0 {
                (x0, y0, x1, y1) = (0, 0, 1, 1);
            }
        }
        let transparent = !self.first;
        let (cur, prev) = (&self.cur, &self.prev);
        let pixels = (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| y * w + x))
            .map(|i| {
                if transparent && cur[i] == prev[i] {
                    GIF_TRANSPARENT
                } else {
                    cur[i]
                }
            });
        let mut data = Vec::with_capacity((x1 - x0) * (y1 - y0) / 4);
        self.lzw.encode(pixels, &mut data);

        let d = delay_cs.to_le_bytes();
        // Graphic control: keep the previous frame under this one, optional transparency.
        let flags = (1 << 2) | transparent as u8;
        self.out
            .write_all(&[0x21, 0xF9, 4, flags, d[0], d[1], GIF_TRANSPARENT, 0])?;
        self.out.write_all(&[0x2C])?;
        for v in [x0, y0, x1 - x0, y1 - y0] {
            self.out.write_all(&(v as u16).to_le_bytes())?;
        }
        self.out.write_all(&[0, 8])?; // no local colour table; LZW minimum code size 8
        for block in data.chunks(255) {
            self.out.write_all(&[block.len() as u8])?;
            self.out.write_all(block)?;
        }
        self.out.write_all(&[0])?;
        std::mem::swap(&mut self.cur, &mut self.prev);
        self.first = false;
        Ok(())
    }

    fn finish(mut self) -> std::io::Result<()> {
        self.out.write_all(&[0x3B])?;
        self.out.flush()
    }
}

/// GIF's variable-width LZW for 8-bit indices, with a dense (code, byte) -> code table.
struct Lzw {
    table: Vec<u16>,
    used: Vec<u32>,
}

impl Lzw {
    const CLEAR: u16 = 256;
    const END: u16 = 257;

    fn new() -> Self {
        Self {
            table: vec![0; 4096 * 256],
            used: Vec::with_capacity(4096),
        }
    }

    fn reset(&mut self) {
        for &slot in &self.used {
            self.table[slot as usize] = 0;
        }
        self.used.clear();
    }

    fn encode(&mut self, mut data: impl Iterator<Item = u8>, out: &mut Vec<u8>) {
        let (mut acc, mut nbits) = (0u32, 0u32);
        let mut put = |code: u16, size: u32, out: &mut Vec<u8>| {
            acc |= (code as u32) << nbits;
            nbits += size;
            while nbits >= 8 {
                out.push(acc as u8);
                acc >>= 8;
                nbits -= 8;
            }
        };
        let (mut size, mut next) = (9u32, 258u16);
        put(Self::CLEAR, size, out);
        if let Some(first) = data.next() {
            let mut cur = first as u16;
            for p in data {
                let slot = cur as usize * 256 + p as usize;
                let known = self.table[slot];
                if known != 0 {
                    cur = known;
                    continue;
                }
                put(cur, size, out);
                if next < 4096 {
                    // The decoder widens its codes once its table reaches 2^size entries.
                    if next as u32 == 1 << size {
                        size += 1;
                    }
                    self.table[slot] = next;
                    self.used.push(slot as u32);
                    next += 1;
                } else {
                    put(Self::CLEAR, size, out);
                    self.reset();
                    (size, next) = (9, 258);
                }
                cur = p as u16;
            }
            put(cur, size, out);
            // The decoder adds an entry after this code too, and may widen before the end code.
            if next < 4096 && next as u32 == 1 << size {
                size += 1;
            }
        }
        put(Self::END, size, out);
        if nbits > 0 {
            out.push(acc as u8);
        }
        self.reset();
    }
}

// ---------------------------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("brace-plot-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn assert_png_svg(stem: &Path) {
        let png = std::fs::read(with_suffix(stem, "png")).unwrap();
        assert!(
            png.starts_with(b"\x89PNG\r\n\x1a\n"),
            "{} is not a PNG",
            stem.display()
        );
        let svg = std::fs::read_to_string(with_suffix(stem, "svg")).unwrap();
        assert!(svg.contains("<svg"), "{} is not an SVG", stem.display());
        assert!(svg.len() > 200);
    }

    /// A minimal GIF reader for the files written here: returns the composed RGB frames.
    fn decode_gif(bytes: &[u8]) -> Vec<Vec<[u8; 3]>> {
        assert!(bytes.starts_with(b"GIF89a"));
        let w = u16::from_le_bytes([bytes[6], bytes[7]]) as usize;
        let h = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!(bytes[10], 0xF7);
        let pal: Vec<[u8; 3]> = (0..256)
            .map(|i| [bytes[13 + 3 * i], bytes[14 + 3 * i], bytes[15 + 3 * i]])
            .collect();
        let mut at = 13 + 768;
        let mut canvas = vec![[0u8; 3]; w * h];
        let mut frames = vec![];
        let mut transparent = None;
        loop {
            match bytes[at] {
                0x3B => break,
                0x21 => {
                    if bytes[at + 1] == 0xF9 {
                        transparent = (bytes[at + 3] & 1 == 1).then_some(bytes[at + 6]);
                    }
                    at += 2;
                    while bytes[at] != 0 {
                        at += 1 + bytes[at] as usize;
                    }
                    at += 1;
                }
                0x2C => {
                    let r =
                        |i: usize| u16::from_le_bytes([bytes[at + i], bytes[at + i + 1]]) as usize;
                    let (x0, y0, fw, fh) = (r(1), r(3), r(5), r(7));
                    assert_eq!(bytes[at + 9], 0, "no local table, not interlaced");
                    assert_eq!(bytes[at + 10], 8);
                    at += 11;
                    let mut data = vec![];
                    while bytes[at] != 0 {
                        let n = bytes[at] as usize;
                        data.extend_from_slice(&bytes[at + 1..at + 1 + n]);
                        at += 1 + n;
                    }
                    at += 1;
                    let idx = lzw_decode(&data);
                    assert_eq!(idx.len(), fw * fh);
                    for (k, &i) in idx.iter().enumerate() {
                        if Some(i) != transparent {
                            canvas[(y0 + k / fw) * w + x0 + k % fw] = pal[i as usize];
                        }
                    }
                    frames.push(canvas.clone());
                }
                b => panic!("unexpected GIF block {b:#x} at {at}"),
            }
        }
        frames
    }

    /// A textbook GIF LZW decoder (minimum code size 8), written independently of the encoder.
    fn lzw_decode(data: &[u8]) -> Vec<u8> {
        let mut out = vec![];
        let mut dict: Vec<Vec<u8>> = vec![];
        let reset = |dict: &mut Vec<Vec<u8>>| {
            *dict = (0..=255u8).map(|b| vec![b]).collect();
            dict.push(vec![]);
            dict.push(vec![]);
        };
        reset(&mut dict);
        let (mut size, mut pos) = (9usize, 0usize);
        let mut prev: Option<usize> = None;
        loop {
            let mut code = 0usize;
            for b in 0..size {
                let bit = (data[(pos + b) / 8] >> ((pos + b) % 8)) & 1;
                code |= (bit as usize) << b;
            }
            pos += size;
            if code == 256 {
                reset(&mut dict);
                size = 9;
                prev = None;
                continue;
            }
            if code == 257 {
                break;
            }
            let entry = match prev {
                None => {
                    out.extend_from_slice(&dict[code]);
                    prev = Some(code);
                    continue;
                }
                Some(p) => {
                    let entry = if code < dict.len() {
                        dict[code].clone()
                    } else {
                        assert_eq!(code, dict.len(), "LZW code out of range");
                        let mut e = dict[p].clone();
                        e.push(dict[p][0]);
                        e
                    };
                    if dict.len() < 4096 {
                        let mut n = dict[p].clone();
                        n.push(entry[0]);
                        dict.push(n);
                        if dict.len() == 1 << size && size < 12 {
                            size += 1;
                        }
                    }
                    entry
                }
            };
            out.extend_from_slice(&entry);
            prev = Some(code);
        }
        out
    }

    #[test]
    fn plot_lzw_round_trips() {
        let mut lzw = Lzw::new();
        let mut seed = 12345u64;
        let mut rand = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let cases: Vec<Vec<u8>> = vec![
            vec![],
            vec![7],
            vec![0; 100_000],
            (0..200_000).map(|_| (rand() % 256) as u8).collect(),
            (0..300_000)
                .map(|i| ((i / 37) % 5 + (rand() % 3) as usize) as u8)
                .collect(),
        ];
        for data in cases {
            let mut enc = vec![];
            lzw.encode(data.iter().copied(), &mut enc);
            assert_eq!(lzw_decode(&enc), data, "round trip of {} bytes", data.len());
        }
    }

    #[test]
    fn plot_glyph_metrics_match_plotters() {
        ensure_fonts().unwrap();
        for bold in [false, true] {
            let e = glyph_edges(bold).unwrap();
            // Glyphs start right of the pen by their bearing; a space has no outline.
            assert!(e.x_min('H').unwrap() > 0);
            assert_eq!(e.x_min(' '), None);
            assert!(e.glyph_id('A').unwrap() > 0);
            assert!(e.glyph_id('η').unwrap() > 0);
            assert_eq!(e.units_per_px_size, 2384.0);
        }
        // DejaVu Sans 'M': xMin 201 font units (= its hmtx left side bearing).
        assert_eq!(glyph_edges(false).unwrap().x_min('M'), Some(201));
        // ab_glyph's advance for "MMMMMMMMMM" at 1000 px, against the hhea scale used for bearings.
        let w = (FONT, 1000.0).into_font().box_size("MMMMMMMMMM").unwrap().0 as f64;
        let advance_m = 1767.0; // DejaVu Sans 'M' advance in font units
        assert!((w - 10.0 * advance_m * 1000.0 / 2384.0).abs() < 10.0, "{w}");
    }

    #[test]
    fn plot_tick_formatter_is_uniform_and_clean() {
        let f = tick_formatter(0.0, 1.0, 10);
        assert_eq!(f(&0.5), "0.5");
        assert_eq!(f(&1.0), "1.0");
        assert_eq!(f(&-1e-18), "0.0");
        let f = tick_formatter(0.0, 2e-4, 8);
        assert_eq!(f(&1e-4), "1.0e-4");
        let f = tick_formatter(-3.0, 7.0, 8);
        assert_eq!(f(&2.0), "2");
    }

    #[test]
    fn plot_ranges_survive_degenerate_data() {
        assert_eq!(padded_range(None, 0.05).unwrap(), (0.0, 1.0));
        let (lo, hi) = padded_range(Some((2.0, 2.0)), 0.05).unwrap();
        assert!(lo < 2.0 && hi > 2.0);
        let (lo, hi) = padded_range(Some((0.0, 0.0)), 0.05).unwrap();
        assert!(lo < 0.0 && hi > 0.0);
        assert!(padded_range(Some((-f64::MAX, f64::MAX)), 0.05).is_err());
        assert_eq!(
            finite_runs(&[0.0, 1.0, f64::NAN, 3.0], &[0.0, 1.0, 2.0, 3.0]).len(),
            2
        );
    }

    #[test]
    fn plot_clipping() {
        let v = View {
            x: (0.0, 1.0),
            y: (0.0, 1.0),
        };
        let runs = clip_polyline(&[(-1.0, 0.5), (0.5, 0.5), (2.0, 0.5), (2.0, 2.0)], &v);
        assert_eq!(runs, vec![vec![(0.0, 0.5), (0.5, 0.5), (1.0, 0.5)]]);
        assert!(clip_polyline(&[(2.0, 2.0), (3.0, 3.0)], &v).is_empty());
    }

    #[test]
    fn plot_line_and_xy_charts_write_png_and_svg() {
        let d = scratch("lines");
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.01).collect();
        let a: Vec<f64> = t.iter().map(|t| (2.0 * PI * t).sin()).collect();
        let b: Vec<f64> = t.iter().map(|t| 0.5 * (2.0 * PI * t).cos()).collect();
        let s = [
            Series::new("sin", &t, &a),
            Series::new("cos", &t, &b).style(Style::Dashed),
        ];
        line_chart(&d.join("line"), "Line", "t (s)", "q (rad)", &s).unwrap();
        assert_png_svg(&d.join("line"));
        let m = [Marker {
            label: "P1",
            x: 0.0,
            y: 0.0,
        }];
        xy_chart(&d.join("xy"), "XY", "x (m)", "y (m)", &s, &m).unwrap();
        assert_png_svg(&d.join("xy"));
        // A stem with a dot keeps it: "r0.25" must not become "r0.png".
        line_chart(&d.join("fig.r0.25"), "dots", "", "", &s).unwrap();
        assert_png_svg(&d.join("fig.r0.25"));
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn plot_degenerate_data_does_not_panic() {
        let d = scratch("degenerate");
        let nan = [f64::NAN, f64::NAN];
        let inf = [f64::INFINITY, 1.0, f64::NEG_INFINITY];
        let one = [1.0];
        let constant = [3.0, 3.0, 3.0];
        let x3 = [0.0, 1.0, 2.0];
        let empty: [f64; 0] = [];
        let cases: Vec<Vec<Series>> = vec![
            vec![],
            vec![Series::new("empty", &empty, &empty)],
            vec![
                Series::new("nan", &nan, &nan),
                Series::new("inf", &inf, &inf).style(Style::Points),
            ],
            vec![Series::new("one", &one, &one).style(Style::Dotted)],
            vec![
                Series::new("constant", &x3, &constant),
                Series::new("x", &x3, &x3).style(Style::Dashed),
            ],
        ];
        for (i, s) in cases.iter().enumerate() {
            let stem = d.join(format!("case{i}"));
            line_chart(&stem, "", "", "", s).unwrap();
            assert_png_svg(&stem);
            xy_chart(
                &stem,
                "t",
                "x",
                "y",
                s,
                &[Marker {
                    label: "nan",
                    x: f64::NAN,
                    y: 0.0,
                }],
            )
            .unwrap();
            assert_png_svg(&stem);
        }
        // Mismatched lengths are an error, not a panic.
        assert!(line_chart(&d.join("bad"), "", "", "", &[Series::new("bad", &x3, &one)]).is_err());
        multi_panel(&d.join("panels0"), "none", &[]).unwrap();
        assert_png_svg(&d.join("panels0"));
        bar_chart(&d.join("bars0"), "none", "", &[], &[]).unwrap();
        assert_png_svg(&d.join("bars0"));
        bar_chart(
            &d.join("bars1"),
            "nan",
            "",
            &["a", "b"],
            &[("g", &[f64::NAN, -1.0]), ("h", &[2.0, 1.0])],
        )
        .unwrap();
        assert_png_svg(&d.join("bars1"));
        assert!(bar_chart(&d.join("bars2"), "", "", &["a"], &[("g", &[1.0, 2.0])]).is_err());
        heat_map(&d.join("heat0"), "", "", "", "", &[], &[], &[]).unwrap();
        assert_png_svg(&d.join("heat0"));
        let z = vec![vec![f64::NAN, 1.0], vec![1.0, 1.0]];
        heat_map(
            &d.join("heat1"),
            "",
            "",
            "",
            "",
            &[0.0, 1.0],
            &[0.0, 1.0],
            &z,
        )
        .unwrap();
        assert_png_svg(&d.join("heat1"));
        assert!(
            heat_map(
                &d.join("heat2"),
                "",
                "",
                "",
                "",
                &[1.0, 0.0],
                &[0.0, 1.0],
                &z
            )
            .is_err()
        );
        assert!(heat_map(&d.join("heat3"), "", "", "", "", &[0.0], &[0.0, 1.0], &z).is_err());
        let g = d.join("anim0.gif");
        arm_animation(
            &g,
            "",
            &Scene::default(),
            &[],
            ([0.0, 0.0], [f64::NAN, 1.0]),
            50,
        )
        .unwrap();
        assert_eq!(decode_gif(&std::fs::read(&g).unwrap()).len(), 1);
        let frames = vec![Frame {
            t: f64::NAN,
            arms: vec![
                ArmPose {
                    label: "a".into(),
                    joints: vec![],
                    colour: 0,
                },
                ArmPose {
                    label: "b".into(),
                    joints: vec![(f64::NAN, 0.0), (5.0, 5.0), (50.0, 0.0)],
                    colour: 1,
                },
            ],
        }];
        arm_animation(
            &g,
            "x",
            &Scene::default(),
            &frames,
            ([0.0, 1.0], [0.0, 1.0]),
            50,
        )
        .unwrap();
        assert_eq!(decode_gif(&std::fs::read(&g).unwrap()).len(), 1);
        std::fs::remove_dir_all(&d).ok();
    }

    fn circle(n: usize, r: f64) -> (Vec<f64>, Vec<f64>) {
        let th: Vec<f64> = (0..=n).map(|i| 2.0 * PI * i as f64 / n as f64).collect();
        (
            th.iter().map(|a| 0.5 + r * a.cos()).collect(),
            th.iter().map(|a| 0.3 + r * a.sin()).collect(),
        )
    }

    fn example_frames(n: usize) -> Vec<Frame> {
        (0..n)
            .map(|k| {
                let a = 2.0 * PI * k as f64 / n as f64;
                let hand = (0.5 + 0.25 * a.cos(), 0.3 + 0.25 * a.sin());
                let elbow = (0.35, 0.45 + 0.05 * a.sin());
                let wrist = (
                    0.5 * (elbow.0 + hand.0) + 0.05,
                    0.5 * (elbow.1 + hand.1) + 0.05,
                );
                let braced = vec![(1.0, 0.0), (0.8, 0.0), (0.7 + 0.05 * a.cos(), 0.25), hand];
                Frame {
                    t: k as f64 * 0.05,
                    arms: vec![
                        ArmPose {
                            label: "arm".into(),
                            joints: vec![(0.0, 0.0), elbow, wrist, hand],
                            colour: 0,
                        },
                        ArmPose {
                            label: "bracing arm".into(),
                            joints: braced,
                            colour: 1,
                        },
                    ],
                }
            })
            .collect()
    }

    /// Writes one example of every figure into `dir`.
    fn write_examples(dir: &Path) -> Result<()> {
        let t: Vec<f64> = (0..=400).map(|i| i as f64 * 0.005).collect();
        let ex: Vec<f64> = t
            .iter()
            .map(|t| 2e-3 * (-2.0 * t).exp() * (9.0 * t).sin())
            .collect();
        let ey: Vec<f64> = t
            .iter()
            .map(|t| -1.5e-3 * (-1.5 * t).exp() * (7.0 * t).cos())
            .collect();
        let q: Vec<Vec<f64>> = (0..4)
            .map(|j| {
                t.iter()
                    .map(|t| (j as f64 + 1.0) * 0.3 * (PI * t + j as f64).sin())
                    .collect()
            })
            .collect();
        let t_sparse: Vec<f64> = t.iter().step_by(10).copied().collect();
        let q3_sparse: Vec<f64> = q[3].iter().step_by(10).copied().collect();
        let series = [
            Series::new("joint 1", &t, &q[0]),
            Series::new("joint 2", &t, &q[1]).style(Style::Dashed),
            Series::new("joint 3", &t, &q[2]).style(Style::Dotted),
            Series::new("joint 4 (samples)", &t_sparse, &q3_sparse).style(Style::Points),
        ];
        line_chart(
            &dir.join("line"),
            "Joint angles (all four styles)",
            "time t (s)",
            "joint angle q (rad)",
            &series,
        )?;

        let (cx, cy) = circle(300, 0.25);
        let th: Vec<f64> = (0..=300).map(|i| 2.0 * PI * i as f64 / 300.0).collect();
        let hx: Vec<f64> = th
            .iter()
            .map(|a| 0.5 + (0.25 + 0.01 * (3.0 * a).sin()) * a.cos())
            .collect();
        let hy: Vec<f64> = th
            .iter()
            .map(|a| 0.3 + (0.25 + 0.01 * (3.0 * a).sin()) * a.sin())
            .collect();
        let markers = [
            Marker {
                label: "bracing point A",
                x: 0.2,
                y: 0.0,
            },
            Marker {
                label: "bracing point B",
                x: 0.8,
                y: 0.0,
            },
        ];
        let desired = Series::new("desired", &cx, &cy)
            .style(Style::Dashed)
            .colour(RGBColor(60, 60, 60));
        xy_chart(
            &dir.join("xy"),
            "Hand path against the desired circle (r = 0.25 m)",
            "x (m)",
            "y (m)",
            &[desired, Series::new("hand", &hx, &hy)],
            &markers,
        )?;

        multi_panel(
            &dir.join("panels"),
            "Tracking error",
            &[
                Panel {
                    title: "e_x",
                    x_label: "t (s)",
                    y_label: "e_x (m)",
                    series: vec![Series::new("e_x", &t, &ex)],
                },
                Panel {
                    title: "e_y",
                    x_label: "t (s)",
                    y_label: "e_y (m)",
                    series: vec![
                        Series::new("braced", &t, &ey),
                        Series::new("unbraced", &t, &ex).style(Style::Dashed),
                    ],
                },
            ],
        )?;

        let cats = [
            "shoulder",
            "upper arm 1/3",
            "upper arm 2/3",
            "elbow",
            "forearm 1/2",
        ];
        let r1 = [0.62, 0.71, 0.78, 0.74, 0.55];
        let r2 = [0.58, 0.69, 0.80, 0.77, 0.60];
        let r3 = [0.50, 0.66, 0.76, 0.79, 0.64];
        bar_chart(
            &dir.join("bars"),
            "Efficiency per bracing position",
            "efficiency η",
            &cats,
            &[
                ("r = 0.20 m", &r1),
                ("r = 0.25 m", &r2),
                ("r = 0.30 m", &r3),
            ],
        )?;

        let xs: Vec<f64> = (0..30).map(|i| 0.2 + i as f64 * 0.02).collect();
        let ys: Vec<f64> = (0..20).map(|j| 0.1 + j as f64 * 0.02).collect();
        let z: Vec<Vec<f64>> = ys
            .iter()
            .map(|y| {
                xs.iter()
                    .map(|x| 40.0 * ((x - 0.5f64).powi(2) + (y - 0.3f64).powi(2)) + 1.0)
                    .collect()
            })
            .collect();
        heat_map(
            &dir.join("heat"),
            "Peak current over bracing point",
            "bracing x (m)",
            "bracing y (m)",
            "peak current (A)",
            &xs,
            &ys,
            &z,
        )?;

        // Awkward data: a constant with a gap, huge and tiny magnitudes, negative bars, 4 panels.
        let c: Vec<f64> = t
            .iter()
            .enumerate()
            .map(|(i, _)| {
                if (100..150).contains(&i) {
                    f64::NAN
                } else {
                    2.5
                }
            })
            .collect();
        line_chart(
            &dir.join("edge-constant"),
            "A constant with a gap",
            "t (s)",
            "u (V)",
            &[Series::new("u", &t, &c)],
        )?;
        let big: Vec<f64> = t.iter().map(|t| 3.2e6 * (1.0 + t)).collect();
        let tiny: Vec<f64> = t.iter().map(|t| 4e-6 * (3.0 * t).sin()).collect();
        multi_panel(
            &dir.join("edge-magnitudes"),
            "Huge and tiny magnitudes",
            &[
                Panel {
                    title: "big",
                    x_label: "t (s)",
                    y_label: "stiffness (N/m)",
                    series: vec![Series::new("k", &t, &big)],
                },
                Panel {
                    title: "tiny",
                    x_label: "t (s)",
                    y_label: "slip (m)",
                    series: vec![Series::new("s", &t, &tiny)],
                },
            ],
        )?;
        let neg_a = [0.3, -0.2, 0.1];
        let neg_b = [-0.4, f64::NAN, 0.25];
        bar_chart(
            &dir.join("edge-bars"),
            "Signed bars with a missing value",
            "Δ energy (J)",
            &["a", "b", "c"],
            &[("x", &neg_a), ("y", &neg_b)],
        )?;
        let currents: Vec<Vec<f64>> = (0..4)
            .map(|j| {
                t.iter()
                    .map(|t| (j as f64 + 1.0) * (2.0 * PI * t * (j as f64 + 1.0)).sin())
                    .collect()
            })
            .collect();
        let limits: Vec<f64> = t.iter().map(|_| 3.0).collect();
        let panels: Vec<Panel> = (0..4)
            .map(|j| Panel {
                title: ["joint 1", "joint 2", "joint 3", "joint 4"][j],
                x_label: "t (s)",
                y_label: "i (A)",
                series: vec![
                    Series::new("current", &t, &currents[j]),
                    Series::new("limit", &t, &limits)
                        .style(Style::Dashed)
                        .colour(RGBColor(120, 120, 120)),
                ],
            })
            .collect();
        multi_panel(&dir.join("panels4"), "Motor currents", &panels)?;

        let frames = example_frames(80);
        let path: Vec<(f64, f64)> = cx.iter().copied().zip(cy.iter().copied()).collect();
        let scene = Scene {
            desired: &path,
            table_y: Some(0.0),
            markers: &markers,
            ..Scene::default()
        };
        let t0 = std::time::Instant::now();
        arm_animation(
            &dir.join("arm.gif"),
            "Circle tracking",
            &scene,
            &frames,
            ([-0.1, 1.1], [-0.1, 0.7]),
            50,
        )?;
        eprintln!(
            "arm_animation: 80 frames in {:.3} s",
            t0.elapsed().as_secs_f64()
        );
        Ok(())
    }

    #[test]
    fn plot_every_figure_writes_its_files() {
        let d = scratch("examples");
        write_examples(&d).unwrap();
        for stem in ["line", "xy", "panels", "bars", "heat"] {
            assert_png_svg(&d.join(stem));
        }
        let frames = decode_gif(&std::fs::read(d.join("arm.gif")).unwrap());
        assert_eq!(frames.len(), 80);
        // Frames differ (the arm moves) and the background stays white in a corner.
        assert_ne!(frames[0], frames[40]);
        assert_eq!(frames[40][0], [255, 255, 255]);
        std::fs::remove_dir_all(&d).ok();
    }

    /// `cargo test -p brace-cli plot_examples -- --ignored` writes the examples to
    /// $BRACE_PLOT_EXAMPLES or /tmp/plot-examples for a person to look at, with a few animation
    /// frames as PNG.
    #[test]
    #[ignore]
    fn plot_examples() {
        let d = std::env::var_os("BRACE_PLOT_EXAMPLES")
            .map(PathBuf::from)
            .unwrap_or_else(|| "/tmp/plot-examples".into());
        std::fs::create_dir_all(&d).unwrap();
        write_examples(&d).unwrap();
        let frames = decode_gif(&std::fs::read(d.join("arm.gif")).unwrap());
        for k in [0, 30] {
            let rgb: Vec<u8> = frames[k].iter().flatten().copied().collect();
            let mut buf = rgb.clone();
            let path = d.join(format!("arm-frame{k}.png"));
            let root = BitMapBackend::new(&path, GIF_SIZE).into_drawing_area();
            root.draw(
                &plotters::element::BitMapElement::with_owned_buffer(
                    (0, 0),
                    GIF_SIZE,
                    std::mem::take(&mut buf),
                )
                .unwrap(),
            )
            .unwrap();
            root.present().unwrap();
        }
    }
}
