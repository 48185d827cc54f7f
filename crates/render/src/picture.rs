//! An opaque RGBA picture, the world-to-pixel mapping of its map, and PNG encoding.

use std::path::Path;

use altruist_sim::Raster;
use glam::Vec2;
use image::ImageEncoder;
use image::codecs::png::PngEncoder;
use tiny_skia::{Color, Pixmap};

use crate::RenderError;
use crate::io::write_whole;

/// Largest side of any picture, pixels.
pub(crate) const MAX_SIDE: u32 = 16_384;

/// Where the world lands in a picture: world `(x, y)` (y up) is pixel
/// `(left + x·scale, top + (world height − y)·scale)` (y down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Viewport {
    /// Pixels per world unit.
    pub scale: f32,
    /// Pixel column of the world's left edge.
    pub left: u32,
    /// Pixel row of the world's top edge.
    pub top: u32,
    /// Width of the map, pixels.
    pub width: u32,
    /// Height of the map, pixels.
    pub height: u32,
    /// The world's extent, world units.
    pub world_size: Vec2,
}

impl Viewport {
    /// The largest scale at which `raster` fits in `max_width × max_height` pixels: a whole number
    /// of pixels per cell when at least one fits, otherwise a fraction of a pixel per cell.
    pub fn fit(raster: &Raster, max_width: u32, max_height: u32) -> Viewport {
        let (max_width, max_height) = (max_width.clamp(1, MAX_SIDE), max_height.clamp(1, MAX_SIDE));
        let (cw, ch) = (raster.width() as f32, raster.height() as f32);
        let per_cell = (max_width as f32 / cw).min(max_height as f32 / ch);
        let per_cell = if per_cell >= 1.0 { per_cell.floor() } else { per_cell };
        let width = ((cw * per_cell).round() as u32).clamp(1, max_width);
        let height = ((ch * per_cell).round() as u32).clamp(1, max_height);
        Viewport {
            scale: per_cell / raster.cell_size(),
            left: 0,
            top: 0,
            width,
            height,
            world_size: raster.world_size(),
        }
    }

    /// The same mapping moved to `(left, top)`.
    pub fn at(self, left: u32, top: u32) -> Viewport {
        Viewport { left, top, ..self }
    }

    /// The pixel coordinates (not rounded) of a world point.
    pub fn to_pixel(&self, p: Vec2) -> (f32, f32) {
        (self.left as f32 + p.x * self.scale, self.top as f32 + (self.world_size.y - p.y) * self.scale)
    }

    /// The world point at pixel coordinates `(x, y)`.
    pub fn to_world(&self, x: f32, y: f32) -> Vec2 {
        Vec2::new((x - self.left as f32) / self.scale, self.world_size.y - (y - self.top as f32) / self.scale)
    }

    /// Whether pixel `(x, y)` lies on the map.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        x >= self.left && y >= self.top && x < self.left + self.width && y < self.top + self.height
    }
}

/// An opaque picture in memory, with the viewport of its map when it has one.
#[derive(Clone, Debug, PartialEq)]
pub struct Picture {
    pub(crate) pixmap: Pixmap,
    pub(crate) viewport: Option<Viewport>,
}

impl Picture {
    /// A picture of `width × height` pixels filled with `colour`.
    pub(crate) fn filled(width: u32, height: u32, colour: [u8; 3]) -> Result<Picture, RenderError> {
        if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
            return Err(RenderError::Size { width, height, why: "each side must be 1 to 16384 pixels" });
        }
        let mut pixmap = Pixmap::new(width, height).ok_or(RenderError::Size {
            width,
            height,
            why: "the picture cannot be allocated",
        })?;
        pixmap.fill(Color::from_rgba8(colour[0], colour[1], colour[2], 255));
        Ok(Picture { pixmap, viewport: None })
    }

    /// A picture from packed RGB bytes (what plotters' bitmap backend draws into).
    pub(crate) fn from_rgb(width: u32, height: u32, rgb: &[u8]) -> Result<Picture, RenderError> {
        let mut p = Picture::filled(width, height, [255, 255, 255])?;
        for (dst, src) in p.pixmap.data_mut().chunks_exact_mut(4).zip(rgb.chunks_exact(3)) {
            dst[..3].copy_from_slice(src);
            dst[3] = 255;
        }
        Ok(p)
    }

    /// Width, pixels.
    pub fn width(&self) -> u32 {
        self.pixmap.width()
    }

    /// Height, pixels.
    pub fn height(&self) -> u32 {
        self.pixmap.height()
    }

    /// Where the world's map lies in this picture, if it shows one.
    pub fn viewport(&self) -> Option<Viewport> {
        self.viewport
    }

    /// The colour of pixel `(x, y)` (row 0 at the top); black outside the picture.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        self.pixmap.pixel(x, y).map_or([0, 0, 0], |c| [c.red(), c.green(), c.blue()])
    }

    /// The pixels as packed RGB bytes, row 0 at the top.
    pub fn to_rgb(&self) -> Vec<u8> {
        self.pixmap.data().chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
    }

    /// The picture as a PNG file's bytes.
    pub fn to_png(&self) -> Result<Vec<u8>, RenderError> {
        encode_png(self.width(), self.height(), &self.to_rgb())
    }

    /// Writes the picture as a PNG file, whole.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<(), RenderError> {
        write_whole(path.as_ref(), &self.to_png()?)
    }

    /// Copies `other` into this picture with its top-left corner at `(left, top)`.
    pub(crate) fn paste(&mut self, other: &Picture, left: u32, top: u32) {
        let (w, h) = (self.width() as usize, self.height() as usize);
        let (ow, oh) = (other.width() as usize, other.height() as usize);
        let (l, t) = (left as usize, top as usize);
        let src = other.pixmap.data();
        let dst = self.pixmap.data_mut();
        for y in 0..oh.min(h.saturating_sub(t)) {
            let n = ow.min(w.saturating_sub(l));
            let d = ((t + y) * w + l) * 4;
            dst[d..d + n * 4].copy_from_slice(&src[y * ow * 4..(y * ow + n) * 4]);
        }
    }
}

/// Encodes packed RGB bytes as PNG.
pub(crate) fn encode_png(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>, RenderError> {
    let mut out = Vec::new();
    PngEncoder::new(&mut out).write_image(rgb, width, height, image::ExtendedColorType::Rgb8)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_uses_whole_pixels_per_cell_and_flips_y() {
        let raster = Raster::new(160, 100, 1.0).unwrap();
        let v = Viewport::fit(&raster, 1200, 900);
        assert_eq!((v.scale, v.width, v.height), (7.0, 1120, 700));
        assert_eq!(v.to_pixel(Vec2::new(0.0, 100.0)), (0.0, 0.0));
        assert_eq!(v.to_pixel(Vec2::new(1.0, 0.0)), (7.0, 700.0));
        assert_eq!(v.to_world(7.0, 700.0), Vec2::new(1.0, 0.0));
        let half = Raster::new(160, 100, 0.5).unwrap();
        assert_eq!(Viewport::fit(&half, 1200, 900).scale, 14.0);
        let big = Raster::new(4000, 1000, 1.0).unwrap();
        let v = Viewport::fit(&big, 1200, 900);
        assert_eq!((v.width, v.height), (1200, 300));
    }

    #[test]
    fn png_round_trips() {
        let mut p = Picture::filled(3, 2, [10, 20, 30]).unwrap();
        let q = Picture::filled(1, 1, [200, 0, 0]).unwrap();
        p.paste(&q, 2, 1);
        let decoded = image::load_from_memory(&p.to_png().unwrap()).unwrap().to_rgb8();
        assert_eq!(decoded.dimensions(), (3, 2));
        assert_eq!(decoded.get_pixel(0, 0).0, [10, 20, 30]);
        assert_eq!(decoded.get_pixel(2, 1).0, [200, 0, 0]);
        assert!(Picture::filled(0, 4, [0, 0, 0]).is_err());
    }
}
