//! The embedded font (DejaVu Sans) and text on pixmaps.
//!
//! The same TTF serves plotters' charts (registered through its `ab_glyph` support) and the text
//! drawn on tiny-skia pictures (rasterised here with `ab_glyph`), so no system font is needed.

use std::sync::{LazyLock, Once};

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use tiny_skia::Pixmap;

/// The TTF embedded in the binary: DejaVu Sans (Bitstream Vera licence, see [`FONT_LICENSE`]).
pub const FONT_TTF: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The font's licence and copyright notice, to be shipped with any copy of the font.
pub const FONT_LICENSE: &str = include_str!("../assets/DejaVuSans-LICENSE.txt");

/// The family name under which the font is registered with plotters (also registered as
/// `"sans-serif"`, plotters' default).
pub const FONT_FAMILY: &str = "DejaVu Sans";

static FONT: LazyLock<FontRef<'static>> =
    LazyLock::new(|| FontRef::try_from_slice(FONT_TTF).expect("the embedded DejaVu Sans parses"));

static REGISTER: Once = Once::new();

/// Registers the embedded font with plotters, once per process.
pub(crate) fn register_plotters_font() {
    REGISTER.call_once(|| {
        for name in [FONT_FAMILY, "sans-serif"] {
            if plotters::style::register_font(name, plotters::style::FontStyle::Normal, FONT_TTF).is_err() {
                panic!("the embedded DejaVu Sans is not a valid font");
            }
        }
    });
}

/// Width in pixels of `text` at `size` pixels.
pub(crate) fn text_width(text: &str, size: f32) -> f32 {
    let font = FONT.as_scaled(PxScale::from(size));
    let mut width = 0.0;
    let mut prev = None;
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            width += font.kern(p, id);
        }
        width += font.h_advance(id);
        prev = Some(id);
    }
    width
}

/// Height of a capital letter at `size` pixels (for centring text on a row).
pub(crate) fn cap_height(size: f32) -> f32 {
    FONT.as_scaled(PxScale::from(size)).ascent() * 0.72
}

/// Draws `text` with its left end at `x` and its baseline at `baseline`, blending `colour` into
/// the (opaque) pixmap by glyph coverage. Returns the text's width.
pub(crate) fn draw_text(pixmap: &mut Pixmap, text: &str, x: f32, baseline: f32, size: f32, colour: [u8; 3]) -> f32 {
    let font = FONT.as_scaled(PxScale::from(size));
    let (w, h) = (pixmap.width() as i32, pixmap.height() as i32);
    let data = pixmap.data_mut();
    let mut caret = x;
    let mut prev = None;
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            caret += font.kern(p, id);
        }
        let glyph = id.with_scale_and_position(PxScale::from(size), point(caret, baseline));
        if let Some(outline) = font.outline_glyph(glyph) {
            let bounds = outline.px_bounds();
            outline.draw(|gx, gy, coverage| {
                let px = bounds.min.x as i32 + gx as i32;
                let py = bounds.min.y as i32 + gy as i32;
                if px < 0 || py < 0 || px >= w || py >= h {
                    return;
                }
                let i = (py as usize * w as usize + px as usize) * 4;
                let a = coverage.clamp(0.0, 1.0);
                for k in 0..3 {
                    let dst = data[i + k] as f32;
                    data[i + k] = (colour[k] as f32 * a + dst * (1.0 - a)).round() as u8;
                }
            });
        }
        caret += font.h_advance(id);
        prev = Some(id);
    }
    caret - x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_inks_pixels_inside_its_box() {
        let mut pixmap = Pixmap::new(80, 30).unwrap();
        pixmap.fill(tiny_skia::Color::WHITE);
        let width = draw_text(&mut pixmap, "step 12", 4.0, 20.0, 14.0, [0, 0, 0]);
        assert!((width - text_width("step 12", 14.0)).abs() < 1e-3);
        assert!(width > 30.0 && width < 70.0, "{width}");
        let dark: Vec<(u32, u32)> = (0..30)
            .flat_map(|y| (0..80).map(move |x| (x, y)))
            .filter(|&(x, y)| pixmap.pixel(x, y).unwrap().red() < 128)
            .collect();
        assert!(dark.len() > 40, "{} dark pixels", dark.len());
        assert!(dark.iter().all(|&(x, y)| x >= 4 && (x as f32) <= 5.0 + width && y > 4 && y <= 24));
    }

    #[test]
    fn plotters_accepts_the_font() {
        register_plotters_font();
        register_plotters_font();
        assert!(FONT_LICENSE.contains("Bitstream"));
    }
}
