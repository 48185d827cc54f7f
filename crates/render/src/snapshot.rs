//! Snapshots of a frame, like the paper's Fig. 5.

use std::path::Path;

use altruist_sim::{ACTIVITY_NAMES, Frame, Raster};

use crate::RenderError;
use crate::draw::{fill_circle, fill_polygon, fill_rect, fill_sector, line, paint_plain_map, put, stroke_circle};
use crate::font::{cap_height, draw_text, text_width};
use crate::palette::{
    ACTIVITY_COLOURS, BASE_COLOUR, BASE_OUTLINE, MINE_COLOUR, MINE_EMPTY, MUTED_TEXT, RING_ATTRACTIVE, RING_REPULSIVE,
    TEXT, VECTOR, WHITE, activity_colour, darker,
};
use crate::picture::{Picture, Viewport};

/// How a snapshot is drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct SnapshotOptions {
    /// Largest width of the map, pixels (default 1200). The scale is the largest whole number of
    /// pixels per cell that fits, or a fraction of a pixel per cell for very large maps.
    pub max_width: u32,
    /// Largest height of the map, pixels (default 900).
    pub max_height: u32,
    /// A velocity vector is drawn as the displacement of this many steps (default 4): the last
    /// step's displacement is at most the robot's speed, too short to see at its true length.
    pub velocity_scale: f32,
    /// Draw a ring of the signal range around every emitting robot: blue for an attractive
    /// (`I > 0`) signal, orange for a repulsive one (default false).
    pub signal_rings: bool,
    /// Draw the legend strip below the map (default true): the step number and totals, then the
    /// colour of every task.
    pub legend: bool,
    /// Write each mine's remaining volume beside it (default true).
    pub mine_labels: bool,
}

impl Default for SnapshotOptions {
    fn default() -> Self {
        SnapshotOptions {
            max_width: 1200,
            max_height: 900,
            velocity_scale: 4.0,
            signal_rings: false,
            legend: true,
            mine_labels: true,
        }
    }
}

const LEGEND_TEXT: f32 = 14.0;
const LEGEND_ROW: u32 = 22;
const LEGEND_PAD: u32 = 8;
const LABEL_TEXT: f32 = 12.0;

/// Draws snapshots of frames of one world: the map is painted once, each frame on a copy of it.
#[derive(Clone, Debug)]
pub struct SnapshotRenderer {
    options: SnapshotOptions,
    viewport: Viewport,
    /// The painted map alone: what is drawn on it stays inside it.
    map: Picture,
    /// The whole picture (map and legend) without the frame's robots and numbers.
    background: Picture,
    /// Baseline of the legend's first row (the step and totals), when there is a legend.
    status_baseline: Option<f32>,
    /// Side of a map cell, world units (a robot of the pixel world fills one).
    cell_size: f32,
}

impl SnapshotRenderer {
    /// Prepares snapshots of the world of `raster`.
    pub fn new(raster: &Raster, options: &SnapshotOptions) -> Result<SnapshotRenderer, RenderError> {
        let viewport = Viewport::fit(raster, options.max_width, options.max_height);
        let legend = if options.legend { Some(legend_layout(viewport.width, options.signal_rings)) } else { None };
        let legend_height = legend.as_ref().map_or(0, |l| l.height);
        let mut background = Picture::filled(viewport.width, viewport.height + legend_height, WHITE)?;
        paint_plain_map(&mut background.pixmap, raster, &viewport);
        let mut status_baseline = None;
        if let Some(l) = legend {
            let top = viewport.height as f32;
            fill_rect(&mut background.pixmap, 0.0, top, viewport.width as f32, 1.0, MUTED_TEXT);
            for e in &l.entries {
                let cy = top + e.row_centre;
                let r = 5.0;
                match e.swatch {
                    Swatch::Dot(c) => {
                        fill_circle(&mut background.pixmap, e.x + r, cy, r, c, 255);
                        stroke_circle(&mut background.pixmap, e.x + r, cy, r - 0.5, 1.0, darker(c, 0.55), 255);
                    }
                    Swatch::Ring(c) => stroke_circle(&mut background.pixmap, e.x + r, cy, r, 1.5, c, 255),
                    Swatch::Mine => {
                        fill_circle(&mut background.pixmap, e.x + r, cy, r, MINE_EMPTY, 255);
                        fill_sector(&mut background.pixmap, e.x + r, cy, r, 0.6, MINE_COLOUR);
                        stroke_circle(&mut background.pixmap, e.x + r, cy, r, 1.2, MINE_COLOUR, 255);
                    }
                    Swatch::Base => {
                        fill_circle(&mut background.pixmap, e.x + r, cy, r, BASE_COLOUR, 255);
                        stroke_circle(&mut background.pixmap, e.x + r, cy, r, 1.2, BASE_OUTLINE, 255);
                    }
                }
                let baseline = cy + cap_height(LEGEND_TEXT) / 2.0;
                draw_text(&mut background.pixmap, &e.label, e.x + 2.0 * r + 5.0, baseline, LEGEND_TEXT, TEXT);
            }
            status_baseline = Some(top + LEGEND_PAD as f32 + LEGEND_ROW as f32 / 2.0 + cap_height(LEGEND_TEXT) / 2.0);
        }
        background.viewport = Some(viewport);
        let mut map = Picture::filled(viewport.width, viewport.height, WHITE)?;
        map.paste(&background, 0, 0);
        Ok(SnapshotRenderer {
            options: options.clone(),
            viewport,
            map,
            background,
            status_baseline,
            cell_size: raster.cell_size(),
        })
    }

    /// Where the world lands in the pictures (the map is at the top left).
    pub fn viewport(&self) -> Viewport {
        self.viewport
    }

    /// Width and height of the pictures, pixels (the map and the legend below it).
    pub fn size(&self) -> (u32, u32) {
        (self.background.width(), self.background.height())
    }

    /// The snapshot of `frame`.
    pub fn render(&self, frame: &Frame) -> Picture {
        let mut map = self.map.clone();
        let v = self.viewport;
        let scale = v.scale;
        let pm = &mut map.pixmap;

        // The base.
        let (bx, by) = v.to_pixel(frame.base_position);
        let br = (frame.base_radius * scale).max(2.0);
        fill_circle(pm, bx, by, br, BASE_COLOUR, 255);
        stroke_circle(pm, bx, by, br, 1.5, BASE_OUTLINE, 255);
        if br >= 14.0 {
            let w = text_width("base", LABEL_TEXT);
            draw_text(pm, "base", bx - w / 2.0, by + cap_height(LABEL_TEXT) / 2.0, LABEL_TEXT, BASE_OUTLINE);
        }

        // The mines, each filled in proportion to what is left.
        for m in &frame.mines {
            let (mx, my) = v.to_pixel(m.position);
            let r = (m.radius * scale).max(2.0);
            let fraction = if m.initial_volume > 0.0 { m.volume / m.initial_volume } else { 0.0 };
            fill_circle(pm, mx, my, r, MINE_EMPTY, 255);
            fill_sector(pm, mx, my, r, fraction, MINE_COLOUR);
            stroke_circle(pm, mx, my, r, 1.5, MINE_COLOUR, 255);
        }

        // Signal rings under the robots.
        if self.options.signal_rings {
            let rr = frame.signal_range * scale;
            for r in frame.robots.iter().filter(|r| r.emitting) {
                let (x, y) = v.to_pixel(r.position);
                let c = if r.signal.intensity >= 0.0 { RING_ATTRACTIVE } else { RING_REPULSIVE };
                stroke_circle(pm, x, y, rr, 1.0, c, 130);
            }
        }

        // Velocity vectors, then the robots on top of their own vectors. On the pixel world a
        // robot is the cell it stands on: the vectors start at its edge, as at a disc's.
        let radius = if frame.pixel_world { 0.5 * self.cell_size * scale } else { frame.robot_radius * scale };
        let width = (radius * 0.4).clamp(1.0, 2.5);
        for r in &frame.robots {
            let (x, y) = v.to_pixel(r.position);
            let d = r.velocity * self.options.velocity_scale * scale;
            let length = d.length();
            if !length.is_finite() || length < radius.max(0.5) + 1.5 {
                continue;
            }
            let dir = (d.x / length, -d.y / length);
            let tip = (x + dir.0 * length, y + dir.1 * length);
            let head = (3.0 + 1.5 * width).min((length - radius).max(0.0) * 0.6);
            let neck = (tip.0 - dir.0 * head, tip.1 - dir.1 * head);
            line(pm, (x, y), neck, width, VECTOR);
            if head >= 2.0 {
                let side = (-dir.1 * head * 0.5, dir.0 * head * 0.5);
                fill_polygon(
                    pm,
                    &[tip, (neck.0 + side.0, neck.1 + side.1), (neck.0 - side.0, neck.1 - side.1)],
                    VECTOR,
                );
            }
        }
        for r in &frame.robots {
            let (x, y) = v.to_pixel(r.position);
            let c = activity_colour(r.activity);
            if frame.pixel_world && radius >= 0.75 {
                // The cell, with a darker edge of one pixel when it is large enough to see one.
                let side = 2.0 * radius;
                if side >= 5.0 {
                    fill_rect(pm, x - radius, y - radius, side, side, darker(c, 0.55));
                    fill_rect(pm, x - radius + 1.0, y - radius + 1.0, side - 2.0, side - 2.0, c);
                } else {
                    fill_rect(pm, x - radius, y - radius, side, side, c);
                }
            } else if radius >= 1.5 {
                fill_circle(pm, x, y, radius, c, 255);
                if radius >= 2.5 {
                    stroke_circle(pm, x, y, radius - 0.5, 1.0, darker(c, 0.55), 255);
                }
            } else {
                // One pixel per robot (two when the robot is at least a pixel wide), like Fig. 5.
                let side = if radius >= 0.5 { 2 } else { 1 };
                let (x0, y0) = ((x - side as f32 / 2.0).round() as i64, (y - side as f32 / 2.0).round() as i64);
                for dy in 0..side {
                    for dx in 0..side {
                        put(pm, x0 + dx, y0 + dy, c);
                    }
                }
            }
        }

        // Labels on top of everything.
        if self.options.mine_labels {
            for m in &frame.mines {
                let (mx, my) = v.to_pixel(m.position);
                let r = (m.radius * scale).max(2.0);
                if r < 4.0 {
                    continue;
                }
                let text = format!("{:.1}", m.volume.max(0.0));
                let w = text_width(&text, LABEL_TEXT);
                let mut x = mx + r + 4.0;
                if x + w + 2.0 > (v.left + v.width) as f32 {
                    x = mx - r - 4.0 - w;
                }
                let h = cap_height(LABEL_TEXT);
                fill_rect(pm, x - 2.0, my - h / 2.0 - 3.0, w + 4.0, h + 6.0, WHITE);
                draw_text(pm, &text, x, my + h / 2.0, LABEL_TEXT, MINE_COLOUR);
            }
        }
        let mut picture = self.background.clone();
        picture.paste(&map, 0, 0);
        let pm = &mut picture.pixmap;
        if let Some(baseline) = self.status_baseline {
            let m = &frame.metrics;
            let status = format!(
                "step {}    delivered {:.1}    robots {}    emitting {}",
                frame.step,
                m.delivered,
                frame.robots.len(),
                frame.robots.iter().filter(|r| r.emitting).count()
            );
            draw_text(pm, &status, LEGEND_PAD as f32, baseline, LEGEND_TEXT + 1.0, TEXT);
        }
        picture
    }
}

/// The snapshot of `frame` in the world of `raster` (for many frames of one world,
/// [`SnapshotRenderer`] paints the map only once).
pub fn snapshot(frame: &Frame, raster: &Raster, options: &SnapshotOptions) -> Result<Picture, RenderError> {
    Ok(SnapshotRenderer::new(raster, options)?.render(frame))
}

/// Writes the snapshot of `frame` as a PNG file, whole.
pub fn write_snapshot(
    frame: &Frame,
    raster: &Raster,
    options: &SnapshotOptions,
    path: impl AsRef<Path>,
) -> Result<(), RenderError> {
    SnapshotRenderer::new(raster, options)?.render(frame).write_png(path)
}

#[derive(Clone, Copy, Debug)]
enum Swatch {
    Dot([u8; 3]),
    Ring([u8; 3]),
    Mine,
    Base,
}

#[derive(Clone, Debug)]
struct LegendEntry {
    x: f32,
    row_centre: f32,
    swatch: Swatch,
    label: String,
}

struct LegendLayout {
    height: u32,
    entries: Vec<LegendEntry>,
}

/// The legend below a map `width` pixels wide: a status row, then the entries in rows.
fn legend_layout(width: u32, rings: bool) -> LegendLayout {
    let mut items: Vec<(Swatch, String)> =
        ACTIVITY_NAMES.iter().zip(ACTIVITY_COLOURS).map(|(n, c)| (Swatch::Dot(c), n.to_string())).collect();
    items.push((Swatch::Base, "base".into()));
    items.push((Swatch::Mine, "mine (filled part, number: volume left)".into()));
    if rings {
        items.push((Swatch::Ring(RING_ATTRACTIVE), "signal range, I > 0".into()));
        items.push((Swatch::Ring(RING_REPULSIVE), "signal range, I < 0".into()));
    }
    let pad = LEGEND_PAD as f32;
    let mut entries = Vec::new();
    let (mut x, mut row) = (pad, 1u32);
    for (swatch, label) in items {
        let w = 10.0 + 5.0 + text_width(&label, LEGEND_TEXT) + 16.0;
        if x > pad && x + w > width as f32 - pad {
            x = pad;
            row += 1;
        }
        let row_centre = pad + row as f32 * LEGEND_ROW as f32 + LEGEND_ROW as f32 / 2.0;
        entries.push(LegendEntry { x, row_centre, swatch, label });
        x += w;
    }
    LegendLayout { height: 2 * LEGEND_PAD + (row + 1) * LEGEND_ROW, entries }
}
