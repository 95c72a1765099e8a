//! Text in the PNG figures, set glyph by glyph at the positions the font gives.
//!
//! plotters 0.3.7 rasterises `ab_glyph` text itself (`style/font/ab_glyph.rs`, `draw`): it
//! truncates each glyph's pen position to a whole pixel (`x_shift as i32`) and places the glyph's
//! ink there, dropping its left side bearing (the outline's `px_bounds().min.x`). At the report's
//! 15–18 px every letter then lands up to a pixel off its place, independently of its neighbours,
//! and gaps of 1–2 px become visibly uneven: "tim e". (The advance widths it lays labels out with
//! are right.) [`GlyphText`] wraps the bitmap backend and sets text in the report's font
//! ([`FONT`], DejaVu Sans) itself: the pen advances by the glyph advance plus
//! kerning in floating point and each glyph is rasterised at its fractional position. The SVG
//! figures need none of this: their text is one `<text>` element per string, set by the viewer.
//!
//! Needs `ab_glyph` and `plotters-backend` as dependencies of this crate (both are already in
//! the lock file through plotters); until they are, this file is not a module of the crate.

use std::sync::OnceLock;

use ab_glyph::{point, Font, FontRef, ScaleFont};
use plotters::prelude::DrawingBackend;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind, FontStyle,
};

/// Font family name used by every figure (registered from the bundled DejaVu Sans by
/// [`crate::plots::register_fonts`]).
pub const FONT: &str = "sans-serif";

/// The bundled DejaVu face for a plotters font style (oblique for italic, as registered).
fn face(style: FontStyle) -> Option<&'static FontRef<'static>> {
    static FACES: OnceLock<[Option<FontRef<'static>>; 3]> = OnceLock::new();
    let faces = FACES.get_or_init(|| {
        [
            FontRef::try_from_slice(dejavu::sans::regular()).ok(),
            FontRef::try_from_slice(dejavu::sans::bold()).ok(),
            FontRef::try_from_slice(dejavu::sans::oblique()).ok(),
        ]
    });
    let i = match style {
        FontStyle::Normal => 0,
        FontStyle::Bold => 1,
        FontStyle::Oblique | FontStyle::Italic => 2,
    };
    faces[i].as_ref()
}

/// A glyph's coverage pixels: `(x, y, coverage)` relative to the start of the text's box, with
/// the baseline where plotters puts it (half the size below the top), and the box width.
pub fn rasterise(font: &FontRef<'_>, size: f32, text: &str) -> (Vec<(i32, i32, f32)>, f32) {
    let scaled = font.as_scaled(size);
    let mut pixels = Vec::new();
    let mut pen = 0.0f32;
    let mut prev = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            pen += scaled.kern(p, id);
        }
        prev = Some(id);
        let glyph = id.with_scale_and_position(size, point(pen, size / 2.0));
        if let Some(outline) = font.outline_glyph(glyph) {
            let min = outline.px_bounds().min;
            outline
                .draw(|x, y, c| pixels.push((min.x as i32 + x as i32, min.y as i32 + y as i32, c)));
        }
        pen += scaled.h_advance(id);
    }
    (pixels, pen)
}

/// A backend whose text in the report's font is set by [`rasterise`]; everything else is `B`'s.
pub struct GlyphText<B>(pub B);

impl<B: DrawingBackend> DrawingBackend for GlyphText<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.blit_bitmap(pos, size, src)
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let font = match face(style.style()) {
            Some(f) if style.family().as_str() == FONT => f,
            _ => return self.0.draw_text(text, style, pos),
        };
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let size = style.size() as f32;
        let (pixels, width) = rasterise(font, size, text);
        // The box plotters lays labels out with (ab_glyph.rs `estimate_layout`): the advance
        // width and size / 1.24 high.
        let (w, h) = (width as i32, (size as f64 / 1.24) as i32);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -w,
            HPos::Center => -w / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -h / 2,
            VPos::Bottom => -h,
        };
        let trans = style.transform();
        let (bw, bh) = self.get_size();
        for (x, y, c) in pixels {
            let (x, y) = trans.transform(x + dx, y + dy);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if x >= 0 && x < bw as i32 && y >= 0 && y < bh as i32 {
                let ink = BackendColor {
                    alpha: color.alpha * c.clamp(0.0, 1.0) as f64,
                    rgb: color.rgb,
                };
                self.0.draw_pixel((x, y), ink)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::*;

    /// `text` at `size` px on a white bitmap, through [`GlyphText`] or plotters' own drawing;
    /// the darkness (0–255 summed over rows) of each column.
    fn column_ink(text: &str, size: f64, fixed: bool) -> Vec<f64> {
        crate::plots::register_fonts().unwrap();
        let (w, h) = (400usize, 60usize);
        let mut buf = vec![255u8; w * h * 3];
        {
            let style: TextStyle = (FONT, size).into_font().color(&BLACK);
            let backend = BitMapBackend::with_buffer(&mut buf, (w as u32, h as u32));
            if fixed {
                let root = GlyphText(backend).into_drawing_area();
                root.draw_text(text, &style, (10, 10)).unwrap();
                root.present().unwrap();
            } else {
                let root = backend.into_drawing_area();
                root.draw_text(text, &style, (10, 10)).unwrap();
                root.present().unwrap();
            }
        }
        let mut cols = vec![0.0; w];
        for (i, px) in buf.chunks(3).enumerate() {
            cols[i % w] += 255.0 - px[0] as f64;
        }
        cols
    }

    /// The ink-weighted centre of each run of inked columns (one per stem of "iiii…").
    fn stem_centres(cols: &[f64]) -> Vec<f64> {
        let mut out = Vec::new();
        let (mut mass, mut moment) = (0.0, 0.0);
        for (x, &c) in cols.iter().enumerate() {
            if c > 0.0 {
                mass += c;
                moment += c * x as f64;
            } else if mass > 0.0 {
                out.push(moment / mass);
                (mass, moment) = (0.0, 0.0);
            }
        }
        out
    }

    /// Largest deviation of the distance between neighbouring stems from its mean.
    fn spacing_error(text: &str, fixed: bool) -> f64 {
        let c = stem_centres(&column_ink(text, 20.0, fixed));
        assert_eq!(c.len(), text.len(), "one stem per letter: {c:?}");
        let d: Vec<f64> = c.windows(2).map(|w| w[1] - w[0]).collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        d.iter().map(|x| (x - mean).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn equal_letters_are_set_at_equal_distances() {
        // "i" advances 4.77 px at 20 px: plotters truncates each pen position to a whole pixel,
        // so its stems stand 4 or 5 px apart; set by the font they are 4.77 px apart each.
        let text = "iiiiiiiiii";
        let fixed = spacing_error(text, true);
        assert!(fixed < 0.2, "GlyphText: stems off by up to {fixed} px");
        let plain = spacing_error(text, false);
        assert!(
            plain > 0.5,
            "plotters' own text: stems off by up to {plain} px"
        );
    }
}
