//! Small drawing helpers over tiny-skia.

use altruist_sim::Raster;
use tiny_skia::{FillRule, LineCap, Paint, PathBuilder, Pixmap, Rect, Stroke, Transform};

use crate::palette::{FREE_COLOUR, OBSTACLE_COLOUR};
use crate::picture::Viewport;

fn paint(colour: [u8; 3], alpha: u8) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(colour[0], colour[1], colour[2], alpha);
    p.anti_alias = true;
    p
}

pub(crate) fn fill_circle(pixmap: &mut Pixmap, x: f32, y: f32, r: f32, colour: [u8; 3], alpha: u8) {
    if let Some(path) = PathBuilder::from_circle(x, y, r) {
        pixmap.fill_path(&path, &paint(colour, alpha), FillRule::Winding, Transform::identity(), None);
    }
}

pub(crate) fn stroke_circle(pixmap: &mut Pixmap, x: f32, y: f32, r: f32, width: f32, colour: [u8; 3], alpha: u8) {
    if let Some(path) = PathBuilder::from_circle(x, y, r) {
        let stroke = Stroke { width, ..Stroke::default() };
        pixmap.stroke_path(&path, &paint(colour, alpha), &stroke, Transform::identity(), None);
    }
}

pub(crate) fn line(pixmap: &mut Pixmap, from: (f32, f32), to: (f32, f32), width: f32, colour: [u8; 3]) {
    let mut pb = PathBuilder::new();
    pb.move_to(from.0, from.1);
    pb.line_to(to.0, to.1);
    if let Some(path) = pb.finish() {
        let stroke = Stroke { width, line_cap: LineCap::Round, ..Stroke::default() };
        pixmap.stroke_path(&path, &paint(colour, 255), &stroke, Transform::identity(), None);
    }
}

pub(crate) fn fill_polygon(pixmap: &mut Pixmap, points: &[(f32, f32)], colour: [u8; 3]) {
    let mut pb = PathBuilder::new();
    for (i, &(x, y)) in points.iter().enumerate() {
        if i == 0 { pb.move_to(x, y) } else { pb.line_to(x, y) }
    }
    pb.close();
    if let Some(path) = pb.finish() {
        pixmap.fill_path(&path, &paint(colour, 255), FillRule::Winding, Transform::identity(), None);
    }
}

/// A filled sector from twelve o'clock, clockwise, over `fraction` of the disc.
pub(crate) fn fill_sector(pixmap: &mut Pixmap, x: f32, y: f32, r: f32, fraction: f32, colour: [u8; 3]) {
    let fraction = fraction.clamp(0.0, 1.0);
    if fraction >= 0.999 {
        fill_circle(pixmap, x, y, r, colour, 255);
        return;
    }
    if fraction <= 0.001 {
        return;
    }
    let steps = ((64.0 * fraction).ceil() as usize).max(2);
    let mut points = vec![(x, y)];
    for k in 0..=steps {
        let a = std::f32::consts::TAU * fraction * k as f32 / steps as f32;
        points.push((x + r * a.sin(), y - r * a.cos()));
    }
    fill_polygon(pixmap, &points, colour);
}

pub(crate) fn fill_rect(pixmap: &mut Pixmap, x: f32, y: f32, w: f32, h: f32, colour: [u8; 3]) {
    if let Some(rect) = Rect::from_xywh(x, y, w, h) {
        let mut p = paint(colour, 255);
        p.anti_alias = false;
        pixmap.fill_rect(rect, &p, Transform::identity(), None);
    }
}

/// Sets one pixel, if it is inside.
pub(crate) fn put(pixmap: &mut Pixmap, x: i64, y: i64, colour: [u8; 3]) {
    if x < 0 || y < 0 || x >= pixmap.width() as i64 || y >= pixmap.height() as i64 {
        return;
    }
    let i = (y as usize * pixmap.width() as usize + x as usize) * 4;
    let d = pixmap.data_mut();
    d[i..i + 3].copy_from_slice(&colour);
    d[i + 3] = 255;
}

/// Paints the map: each pixel takes the colour of the cell under its centre, through `colour_of`
/// for free cells (obstacles are always [`OBSTACLE_COLOUR`]).
pub(crate) fn paint_map(pixmap: &mut Pixmap, raster: &Raster, v: &Viewport, mut free: impl FnMut(u32, u32) -> [u8; 3]) {
    let s = raster.cell_size();
    let w = pixmap.width() as usize;
    let data = pixmap.data_mut();
    for py in 0..v.height {
        let wy = v.to_world(0.0, (v.top + py) as f32 + 0.5).y;
        let cy = (wy / s).floor() as i64;
        for px in 0..v.width {
            let wx = v.to_world((v.left + px) as f32 + 0.5, 0.0).x;
            let cx = (wx / s).floor() as i64;
            let c = if raster.is_blocked(cx, cy) { OBSTACLE_COLOUR } else { free(px, py) };
            let i = ((v.top + py) as usize * w + (v.left + px) as usize) * 4;
            data[i..i + 3].copy_from_slice(&c);
            data[i + 3] = 255;
        }
    }
}

/// The plain map: obstacles dark, free cells light.
pub(crate) fn paint_plain_map(pixmap: &mut Pixmap, raster: &Raster, v: &Viewport) {
    paint_map(pixmap, raster, v, |_, _| FREE_COLOUR);
}
