//! Figures: line, x-y (equal aspect), multi-panel, grouped-bar and heat-map charts written as
//! PNG + SVG, and GIF animations of stick arms.
//!
//! Built on plotters without its default features, so no system fonts are looked up (font-kit):
//! DejaVu Sans (regular and bold, `assets/`, Bitstream Vera licence) is embedded in the binary and
//! registered once as "sans-serif"; glyph metrics come from ab_glyph ([`text`]), GIF encoding
//! from the `gif` crate ([`anim`]). One drawing code serves both backends ([`Figure`]).
//! - [`text`]: fonts and text placement;
//! - [`layout`]: ranges, ticks, axes, legends;
//! - [`charts`]: line, x-y, multi-panel, bar and heat-map figures;
//! - [`anim`]: the arm animation.
//!
//! Robustness: no function panics on empty or non-finite data. Non-finite points are skipped and
//! break a line there; a constant series gets a range around its value; no data at all gives empty
//! axes over 0..1. Shape mismatches (x and y of different lengths, a heat map's rows not matching
//! its axes) are errors.

/// `return Err(Error::PlotData(format!(..)))`: data a figure cannot show.
macro_rules! bail {
    ($($t:tt)*) => {
        return Err($crate::Error::PlotData(format!($($t)*)))
    };
}

mod anim;
mod charts;
mod layout;
#[cfg(test)]
mod tests;
mod text;

use crate::error::{Context, Error, Result, io};
use charts::{BarFigure, HeatFigure, LinesFigure, PanelSpec, cell_edges};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

pub use plotters::style::RGBColor;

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

fn draw_err<E: std::fmt::Display>(e: E) -> Error {
    Error::Draw(e.to_string())
}

/// The Okabe-Ito colour-blind-safe palette, ordered for contrast on white (yellow last): blue,
/// vermillion, bluish green, orange, reddish purple, sky blue, black, yellow.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178), RGBColor(213, 94, 0), RGBColor(0, 158, 115), RGBColor(230, 159, 0),
    RGBColor(204, 121, 167), RGBColor(86, 180, 233), RGBColor(0, 0, 0), RGBColor(240, 228, 66),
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
        Self { label, x, y, style: Style::Solid, colour: None }
    }
    pub fn style(self, style: Style) -> Self {
        Self { style, ..self }
    }
    pub fn colour(self, colour: RGBColor) -> Self {
        Self { colour: Some(colour), ..self }
    }
}

/// A labelled point drawn as a black triangle (e.g. an elbow bracing point).
#[derive(Clone, Copy, Debug)]
pub struct Marker<'a> { pub label: &'a str, pub x: f64, pub y: f64 }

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
    /// Labelled points of this frame only (e.g. a braced point and its cone usage).
    pub marks: Vec<(String, f64, f64)>,
}

/// One panel of [`animation_panels`]: its title, scene, frames and view bounds (as [`arm_animation`]).
#[derive(Clone, Copy, Debug)]
pub struct AnimPanel<'a> {
    pub title: &'a str,
    pub scene: Scene<'a>,
    pub frames: &'a [Frame],
    pub bounds: ([f64; 2], [f64; 2]),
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
    /// A closed polygon filled light grey under everything (a table top in projection).
    pub outline: &'a [(f64, f64)],
    pub x_label: &'a str,
    pub y_label: &'a str,
}

impl Default for Scene<'_> {
    fn default() -> Self {
        Self { desired: &[], table_y: None, markers: &[], outline: &[], x_label: "x (m)", y_label: "y (m)" }
    }
}

/// Line chart of `series` against a shared x axis; writes `<path_stem>.png` (1000x640) and
/// `<path_stem>.svg`. A legend is drawn when there is more than one series.
pub fn line_chart(path_stem: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series]) -> Result<()> {
    single_panel(path_stem, title, x_label, y_label, series, &[], false)
}

/// Like [`line_chart`] but with equal scaling of x and y (a circle looks round), and `markers`
/// drawn as labelled black triangles. For a hand's path against the desired one.
pub fn xy_chart(path_stem: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series], markers: &[Marker]) -> Result<()> {
    single_panel(path_stem, title, x_label, y_label, series, markers, true)
}

/// One untitled panel under the figure's title.
fn single_panel(path_stem: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series], markers: &[Marker], equal_aspect: bool) -> Result<()> {
    let panels = vec![PanelSpec { title: None, x_label, y_label, series, markers, equal_aspect, y_labels: 8 }];
    write_png_svg(path_stem, FIG_SIZE, &LinesFigure { title, panels })
}

/// Panels stacked vertically under one title, each a line chart with its own title, axes and
/// legend; writes PNG (1000 wide, 290 px per panel) and SVG.
pub fn multi_panel(path_stem: &Path, title: &str, panels: &[Panel]) -> Result<()> {
    let specs: Vec<PanelSpec> =
        panels.iter().map(|p| PanelSpec { title: Some(p.title), x_label: p.x_label, y_label: p.y_label, series: &p.series, markers: &[], equal_aspect: false, y_labels: 5 }).collect();
    let h = (TITLE_PX + 20 + PANEL_H * panels.len() as u32).max(FIG_SIZE.1 / 2);
    write_png_svg(path_stem, (FIG_SIZE.0, h), &LinesFigure { title, panels: specs })
}

/// Grouped bar chart: one cluster per category, one bar per group in it (`groups[g].1[c]` is
/// group g's value for category c). Non-finite values leave a gap. Writes PNG and SVG.
pub fn bar_chart(path_stem: &Path, title: &str, y_label: &str, categories: &[&str], groups: &[(&str, &[f64])]) -> Result<()> {
    for (name, values) in groups {
        if values.len() != categories.len() {
            bail!("bar chart {title:?}: group {name:?} has {} values for {} categories", values.len(), categories.len());
        }
    }
    write_png_svg(path_stem, FIG_SIZE, &BarFigure { title, y_label, categories, groups })
}

/// Heat map of `z[j][i]` at (`xs[i]`, `ys[j]`) (one row per y), cells centred on the given
/// coordinates (which must be strictly increasing), viridis colours with a colour bar labelled
/// `z_label`. Non-finite cells are light grey. Writes PNG and SVG.
#[allow(clippy::too_many_arguments)]
pub fn heat_map(path_stem: &Path, title: &str, x_label: &str, y_label: &str, z_label: &str, xs: &[f64], ys: &[f64], z: &[Vec<f64>]) -> Result<()> {
    if z.len() != ys.len() {
        bail!("heat map {title:?}: {} rows of z for {} y values", z.len(), ys.len());
    }
    if let Some((j, row)) = z.iter().enumerate().find(|(_, r)| r.len() != xs.len()) {
        bail!("heat map {title:?}: row {j} of z has {} values for {} x values", row.len(), xs.len());
    }
    let x_edges = cell_edges(xs).with_context(|| format!("heat map {title:?}: x values"))?;
    let y_edges = cell_edges(ys).with_context(|| format!("heat map {title:?}: y values"))?;
    write_png_svg(path_stem, FIG_SIZE, &HeatFigure { title, x_label, y_label, z_label, x_edges, y_edges, z })
}

/// Animated GIF (640x480, looping, `frame_ms` per frame, rounded to 10 ms) of stick arms over a
/// static scene, with each hand's trace so far. The view shows at least `bounds` = ([xmin, xmax],
/// [ymin, ymax]), widened to equal aspect; invalid bounds are replaced by the data's extent.
/// Anything outside is clipped. No frames gives a one-frame GIF of the scene.
pub fn arm_animation(path: &Path, title: &str, scene: &Scene, frames: &[Frame], bounds: ([f64; 2], [f64; 2]), frame_ms: u32) -> Result<()> {
    animation_panels(path, &[AnimPanel { title, scene: *scene, frames, bounds }], frame_ms, None)
}

/// [`arm_animation`] of several panels side by side (each 640x480), e.g. an oblique and a top view
/// of a spatial arm projected; `still` also writes the last frame as a PNG.
pub fn animation_panels(path: &Path, panels: &[AnimPanel], frame_ms: u32, still: Option<&Path>) -> Result<()> {
    text::ensure_fonts()?;
    create_parent(path)?;
    anim::write_animation(path, panels, frame_ms, still).with_context(|| format!("writing {}", path.display()))
}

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
        std::fs::create_dir_all(dir).map_err(io("creating", dir))?;
    }
    Ok(())
}

fn write_png_svg<F: Figure>(stem: &Path, size: (u32, u32), fig: &F) -> Result<()> {
    text::ensure_fonts()?;
    create_parent(stem)?;
    let (png, svg) = (with_suffix(stem, "png"), with_suffix(stem, "svg"));
    render(BitMapBackend::new(&png, size).into_drawing_area(), fig, BITMAP, &png)?;
    render(SVGBackend::new(&svg, size).into_drawing_area(), fig, VECTOR, &svg)
}

/// Draw `fig` on a white `root` and write it to `path`.
fn render<DB: DrawingBackend, F: Figure>(root: DrawingArea<DB, Shift>, fig: &F, ink: Ink, path: &Path) -> Result<()> {
    root.fill(&WHITE).map_err(draw_err)?;
    fig.draw(&root, ink).with_context(|| format!("drawing {}", path.display()))?;
    root.present().map_err(draw_err).with_context(|| format!("writing {}", path.display()))
}
