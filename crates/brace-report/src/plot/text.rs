//! Text: the embedded fonts, their metrics (from ab_glyph) and text placement.
//!
//! plotters 0.3.7's ab_glyph renderer ignores each glyph's left side bearing, so bitmap text comes
//! out unevenly spaced ("tim e"). On bitmaps every text is therefore drawn glyph by glyph, each
//! moved right by the left edge of its outline; SVG text is left to the viewer's renderer.

use super::{Ink, Result, draw_err};
use crate::Error;
use ab_glyph::{Font, FontRef};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontTransform;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static DEJAVU_SANS_BOLD: &[u8] = include_bytes!("../../assets/DejaVuSans-Bold.ttf");

/// The font family every figure uses (registered from the embedded DejaVu Sans).
const FONT: &str = "sans-serif";

/// Register the embedded fonts with plotters, once per process.
pub(super) fn ensure_fonts() -> Result<()> {
    static DONE: OnceLock<std::result::Result<(), &'static str>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU_SANS).map_err(|_| "DejaVuSans.ttf")?;
        plotters::style::register_font(FONT, FontStyle::Bold, DEJAVU_SANS_BOLD).map_err(|_| "DejaVuSans-Bold.ttf")?;
        Ok(())
    })
    .clone()
    .map_err(Error::Font)
}

/// What placing glyphs needs of a font, read by ab_glyph (ttf-parser).
pub(super) struct Metrics {
    font: FontRef<'static>,
    /// Outline left edges already looked up (ab_glyph builds a glyph's whole outline to give it).
    x_min: Mutex<HashMap<char, Option<f64>>>,
    /// ab_glyph scales a font so that ascent - descent is the pixel size: that height in font units.
    pub units_per_px_size: f64,
    /// Ascent as a fraction of that size.
    pub ascent: f64,
    /// plotters' SVG backend writes `font-size` as size / 1.24, i.e. smaller than ab_glyph draws
    /// the same size in a bitmap (ascent - descent is 1.164 em in DejaVu Sans); SVG text is scaled
    /// by this so both look alike and match the measured layout.
    pub svg_scale: f64,
}

impl Metrics {
    fn new(data: &'static [u8]) -> Option<Self> {
        let font = FontRef::try_from_slice(data).ok()?;
        let (asc, desc) = (font.ascent_unscaled() as f64, font.descent_unscaled() as f64);
        let size = (asc - desc).max(1.0);
        let em = font.units_per_em()? as f64;
        Some(Self { units_per_px_size: size, ascent: asc / size, svg_scale: 1.24 * em / size, font, x_min: Mutex::default() })
    }

    /// The left edge of the glyph's outline in font units; None for a glyph without outline (space).
    pub fn x_min(&self, c: char) -> Option<f64> {
        let look_up = || self.font.outline(self.font.glyph_id(c)).map(|o| o.bounds.min.x as f64);
        match self.x_min.lock() {
            Ok(mut known) => *known.entry(c).or_insert_with(look_up),
            Err(_) => look_up(),
        }
    }
}

pub(super) fn metrics(bold: bool) -> Option<&'static Metrics> {
    static FONTS: [OnceLock<Option<Metrics>>; 2] = [OnceLock::new(), OnceLock::new()];
    FONTS[bold as usize].get_or_init(|| Metrics::new(if bold { DEJAVU_SANS_BOLD } else { DEJAVU_SANS })).as_ref()
}

/// Text rotation: none, reading upwards (a y axis title), or reading downwards.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Rot { None, Up, Down }

/// How to draw one text: size, weight, anchor, rotation, colour.
#[derive(Clone, Copy)]
pub(super) struct Txt {
    px: u32,
    bold: bool,
    h: HPos,
    v: VPos,
    rot: Rot,
    colour: RGBColor,
}

impl Txt {
    pub fn new(px: u32) -> Self {
        Self { px, bold: false, h: HPos::Left, v: VPos::Top, rot: Rot::None, colour: BLACK }
    }
    pub fn bold(self) -> Self {
        Self { bold: true, ..self }
    }
    pub fn at(self, h: HPos, v: VPos) -> Self {
        Self { h, v, ..self }
    }
    pub fn rot(self, rot: Rot) -> Self {
        Self { rot, ..self }
    }
    fn font(&self) -> FontDesc<'static> {
        // The tuple form: `.into_font().style(Bold)` draws regular glyphs in PNG (0.3.7).
        let f = if self.bold { (FONT, self.px as f64, FontStyle::Bold).into_font() } else { (FONT, self.px as f64).into_font() };
        f.transform(match self.rot { Rot::None => FontTransform::None, Rot::Up => FontTransform::Rotate270, Rot::Down => FontTransform::Rotate90 })
    }
}

/// Width and height of `text` at `px` (regular weight).
pub(super) fn text_size(text: &str, px: u32) -> (u32, u32) {
    (FONT, px as f64).into_font().box_size(text).unwrap_or((text.len() as u32 * px / 2, px))
}

/// Draw `text` anchored at `pos` (relative to `area`). On bitmaps each glyph is drawn on its own,
/// moved right by its left side bearing, which plotters' ab_glyph renderer drops.
pub(super) fn put_text<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str, t: Txt, pos: (i32, i32), ink: Ink) -> Result<()> {
    if text.is_empty() {
        return Ok(());
    }
    let (font, m) = (t.font(), metrics(t.bold));
    let (true, Some(m)) = (ink.per_glyph, m) else {
        let font = font.resize(t.px as f64 * m.map_or(1.0, |m| m.svg_scale));
        let style = TextStyle::from(font).color(&t.colour).pos(Pos::new(t.h, t.v));
        return area.draw_text(text, &style, pos).map_err(draw_err);
    };
    let ((x0, _), (x1, _)) = font.layout_box(text).map_err(draw_err)?;
    let w = x1 - x0;
    let dx = match t.h { HPos::Left => 0, HPos::Right => -w, HPos::Center => -w / 2 };
    // plotters' ab_glyph puts the baseline at half the size below the text origin; anchor the
    // box from ascender to descender line instead (plotters' own box is 1/1.24 of the size tall,
    // which leaves centred text 0.2 of the size too high).
    let size = t.px as f64;
    let baseline = match t.v { VPos::Top => m.ascent * size, VPos::Center => (m.ascent - 0.5) * size, VPos::Bottom => (m.ascent - 1.0) * size };
    let dy = (baseline - 0.5 * size).round() as i32;
    let trans = font.get_transform();
    let style = TextStyle::from(font.clone()).color(&t.colour).pos(Pos::new(HPos::Left, VPos::Top));
    let scale = t.px as f64 / m.units_per_px_size;
    for (i, c) in text.char_indices() {
        let Some(x_min) = m.x_min(c) else { continue };
        let pen = if i == 0 { 0 } else { font.layout_box(&text[..i]).map_err(draw_err)?.1.0 };
        let bearing = (x_min * scale).floor() as i32;
        let (ox, oy) = trans.transform(pen + bearing + dx - x0, dy);
        area.draw_text(&text[i..i + c.len_utf8()], &style, (pos.0 + ox, pos.1 + oy)).map_err(draw_err)?;
    }
    Ok(())
}

/// Split a strip off the top of `area` and write `text` centred in it in bold; returns the rest.
pub(super) fn split_title<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str, px: u32, ink: Ink) -> Result<DrawingArea<DB, Shift>> {
    let h = px + px / 2 + 8;
    let (top, rest) = area.split_vertically(h);
    let (w, _) = top.dim_in_pixel();
    put_text(&top, text, Txt::new(px).bold().at(HPos::Center, VPos::Center), (w as i32 / 2, h as i32 / 2), ink)?;
    Ok(rest)
}
