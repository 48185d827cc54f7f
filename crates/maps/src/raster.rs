//! Decoded images (PGM or PNG, told apart by their first bytes) and per-pixel classification.

use std::io::Cursor;

use image::codecs::png::PngDecoder;
use image::{DynamicImage, ImageDecoder, Limits};

use crate::error::{MapError, MapErrorKind};
use crate::pgm::{PgmImage, parse_pgm};
use crate::{CellKind, check_dimensions};

/// The 8-byte signature every PNG file starts with.
const PNG_SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";

/// Most memory the PNG decoder may allocate (a 2^28-cell 8-bit RGBA image fits).
const PNG_MAX_ALLOC: u64 = 1 << 30;

/// A decoded image, kept in its decoder's sample layout.
pub(crate) struct Raster {
    pub(crate) width: u32,
    pub(crate) height: u32,
    data: RasterData,
}

enum RasterData {
    Pgm(PgmImage),
    Png(DynamicImage),
}

/// One pixel in raw sample units (`0..=max`); grey images have equal red, green and blue.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Pixel {
    pub(crate) rgb: [f64; 3],
    pub(crate) alpha: Option<f64>,
    /// The sample value of full intensity (255 for 8-bit images, the PGM maxval...).
    pub(crate) max: f64,
}

impl Pixel {
    /// Mean of red, green and blue, in sample units (map_server's "shade" before scaling).
    pub(crate) fn rgb_mean(&self) -> f64 {
        let [r, g, b] = self.rgb;
        if r == g && g == b { r } else { (r + g + b) / 3.0 }
    }

    /// Rec. 709 luminance on a 0..=255 scale.
    pub(crate) fn luminance_255(&self) -> f64 {
        let [r, g, b] = self.rgb;
        let linear_mix = if r == g && g == b { r } else { 0.2126 * r + 0.7152 * g + 0.0722 * b };
        if self.max == 255.0 { linear_mix } else { linear_mix * 255.0 / self.max }
    }
}

/// Decodes PNG or PGM bytes, refusing sizes above [`crate::MAX_CELLS`] before decoding pixels.
pub(crate) fn decode_image(bytes: &[u8]) -> Result<Raster, MapError> {
    if bytes.starts_with(PNG_SIGNATURE) {
        decode_png(bytes)
    } else if bytes.first() == Some(&b'P') {
        let image = parse_pgm(bytes)?;
        Ok(Raster { width: image.width, height: image.height, data: RasterData::Pgm(image) })
    } else {
        Err(MapError::new(MapErrorKind::UnknownImageFormat))
    }
}

fn png_error(err: image::ImageError) -> MapError {
    MapError::new(MapErrorKind::Png { message: err.to_string() })
}

/// Refuses a `PLTE` chunk whose length is not 3 to 768 bytes in whole entries (PNG spec §11.2.3),
/// which the png crate (0.18.1) does not check and then panics on (found by fuzzing).
fn check_png_palette(bytes: &[u8]) -> Result<(), MapError> {
    let mut i = PNG_SIGNATURE.len();
    while let (Some(len), Some(kind)) = (bytes.get(i..i + 4), bytes.get(i + 4..i + 8)) {
        let Ok(len) = <[u8; 4]>::try_from(len) else { break };
        let n = u32::from_be_bytes(len) as usize;
        if kind == b"PLTE" && (n == 0 || !n.is_multiple_of(3) || n > 768) {
            let message = format!("the PLTE chunk holds {n} bytes: expected 1 to 256 entries of 3 bytes");
            return Err(MapError::new(MapErrorKind::Png { message }));
        }
        if kind == b"IDAT" || kind == b"IEND" {
            break;
        }
        match i.checked_add(12).and_then(|j| j.checked_add(n)) {
            Some(next) => i = next,
            None => break,
        }
    }
    Ok(())
}

fn decode_png(bytes: &[u8]) -> Result<Raster, MapError> {
    check_png_palette(bytes)?;
    let mut limits = Limits::default();
    limits.max_alloc = Some(PNG_MAX_ALLOC);
    let decoder = PngDecoder::with_limits(Cursor::new(bytes), limits).map_err(png_error)?;
    let (width, height) = decoder.dimensions();
    check_dimensions(u64::from(width), u64::from(height))?;
    // The png crate (0.18.1) panics on some malformed palette images (a tRNS longer than the
    // palette): contain it, so that a bad file is an error like any other.
    let decoded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| DynamicImage::from_decoder(decoder)));
    let image = match decoded {
        Ok(result) => result.map_err(png_error)?,
        Err(_) => {
            let message = "the PNG decoder failed on this file (malformed palette or transparency chunks)".to_string();
            return Err(MapError::new(MapErrorKind::Png { message }));
        }
    };
    Ok(Raster { width, height, data: RasterData::Png(image) })
}

impl Raster {
    /// Classifies every pixel in row-major order (row 0 = top).
    pub(crate) fn classify(&self, mut classify: impl FnMut(&Pixel) -> CellKind) -> Result<Vec<CellKind>, MapError> {
        let f = &mut classify;
        let cells = match &self.data {
            RasterData::Pgm(image) => classify_samples(&image.samples, 1, f64::from(image.maxval), f),
            RasterData::Png(image) => match image {
                DynamicImage::ImageLuma8(buffer) => classify_samples(buffer.as_raw(), 1, 255.0, f),
                DynamicImage::ImageLumaA8(buffer) => classify_samples(buffer.as_raw(), 2, 255.0, f),
                DynamicImage::ImageRgb8(buffer) => classify_samples(buffer.as_raw(), 3, 255.0, f),
                DynamicImage::ImageRgba8(buffer) => classify_samples(buffer.as_raw(), 4, 255.0, f),
                DynamicImage::ImageLuma16(buffer) => classify_samples(buffer.as_raw(), 1, 65535.0, f),
                DynamicImage::ImageLumaA16(buffer) => classify_samples(buffer.as_raw(), 2, 65535.0, f),
                DynamicImage::ImageRgb16(buffer) => classify_samples(buffer.as_raw(), 3, 65535.0, f),
                DynamicImage::ImageRgba16(buffer) => classify_samples(buffer.as_raw(), 4, 65535.0, f),
                other => classify_samples(other.to_rgba16().as_raw(), 4, 65535.0, f),
            },
        };
        let expected = (self.width as usize).checked_mul(self.height as usize);
        if expected != Some(cells.len()) {
            let message = format!("decoded {} pixels for a {} x {} image", cells.len(), self.width, self.height);
            return Err(MapError::new(MapErrorKind::Png { message }));
        }
        Ok(cells)
    }
}

fn classify_samples<T: Copy + Into<f64>>(
    samples: &[T],
    channels: usize,
    max: f64,
    classify: &mut impl FnMut(&Pixel) -> CellKind,
) -> Vec<CellKind> {
    samples
        .chunks_exact(channels)
        .map(|chunk| {
            let value = |i: usize| chunk.get(i).map_or(0.0, |&sample| sample.into());
            let pixel = match channels {
                1 | 2 => Pixel { rgb: [value(0); 3], alpha: (channels == 2).then(|| value(1)), max },
                _ => Pixel { rgb: [value(0), value(1), value(2)], alpha: (channels == 4).then(|| value(3)), max },
            };
            classify(&pixel)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn luminance_of_grey_is_exact_and_colour_uses_rec_709() {
        let grey = Pixel { rgb: [127.0; 3], alpha: None, max: 255.0 };
        assert_eq!(grey.luminance_255(), 127.0);
        let green = Pixel { rgb: [0.0, 255.0, 0.0], alpha: None, max: 255.0 };
        assert!((green.luminance_255() - 0.7152 * 255.0).abs() < 1e-9);
        let sixteen_bit_white = Pixel { rgb: [65535.0; 3], alpha: None, max: 65535.0 };
        assert_eq!(sixteen_bit_white.luminance_255(), 255.0);
    }

    #[test]
    fn unknown_leading_bytes_are_refused() {
        let err = decode_image(b"GIF89a").err().map(|e| e.to_string());
        assert_eq!(err.as_deref(), Some("unrecognised image format: expected PNG or PGM (P2/P5) data"));
    }
}
