//! Plotters on an in-memory RGB buffer, with the embedded font.

use plotters::coord::Shift;
use plotters::drawing::DrawingAreaErrorKind;
use plotters::prelude::*;

use crate::RenderError;
use crate::font::register_plotters_font;
use crate::picture::Picture;

pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
pub(crate) type PlotError = DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>;
pub(crate) type PlotResult = Result<(), PlotError>;

/// Runs `draw` on a white `width × height` drawing area and returns the picture.
pub(crate) fn plot(
    width: u32,
    height: u32,
    what: &'static str,
    draw: impl FnOnce(&Area<'_>) -> PlotResult,
) -> Result<Picture, RenderError> {
    register_plotters_font();
    if width == 0 || height == 0 || width > crate::picture::MAX_SIDE || height > crate::picture::MAX_SIDE {
        return Err(RenderError::Size { width, height, why: "each side must be 1 to 16384 pixels" });
    }
    let mut buffer = vec![255u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (width, height)).into_drawing_area();
        let err = |e: PlotError| RenderError::Chart { what, message: e.to_string() };
        root.fill(&WHITE).map_err(err)?;
        draw(&root).map_err(err)?;
        root.present().map_err(err)?;
    }
    Picture::from_rgb(width, height, &buffer)
}

pub(crate) fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// The embedded font at `size` pixels.
pub(crate) fn font(size: u32) -> TextStyle<'static> {
    (crate::font::FONT_FAMILY, size).into_font().into()
}
