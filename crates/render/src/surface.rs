//! The dissatisfaction surface `Z(X,Y)` of §4.2: minus the sum of the emitted `I` signals, each
//! spread over its range as the model perceives it ([`altruist_sim::model::signal_spread`]).
//! Peaks (red) are blocking zones, pits (blue) attractive zones.

use std::path::Path;

use altruist_sim::model::dissatisfaction_grid;
use altruist_sim::{Frame, Raster};
use glam::Vec2;
use plotters::prelude::*;

use crate::RenderError;
use crate::draw::{fill_circle, fill_rect, paint_map, stroke_circle};
use crate::font::{cap_height, draw_text};
use crate::palette::{MUTED_TEXT, OBSTACLE_COLOUR, TEXT, VECTOR, WHITE, surface_colour};
use crate::picture::{Picture, Viewport};
use crate::plot::{font, plot, rgb};

/// `Z` sampled at the centres of a grid of square cells over the world.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceGrid {
    /// Cells across.
    pub columns: u32,
    /// Cells up.
    pub rows: u32,
    /// Side of a cell, world units.
    pub cell: f32,
    /// `Z` at each cell's centre, row by row, row 0 at the bottom (world `y` grows up).
    pub values: Vec<f32>,
}

impl SurfaceGrid {
    /// `Z` of `frame` on a grid of `cell`-sized squares covering `world_size`.
    ///
    /// Each emitting robot adds `−I · spread(distance)` to the cells within its signal range, in
    /// the robots' order, so a value equals [`Frame::dissatisfaction_at`] at the cell's centre.
    pub fn new(frame: &Frame, world_size: Vec2, cell: f32) -> SurfaceGrid {
        let cell = if cell.is_finite() && cell > 0.0 { cell } else { 1.0 };
        let columns = ((world_size.x / cell).ceil() as u32).max(1);
        let rows = ((world_size.y / cell).ceil() as u32).max(1);
        let emitted = frame.robots.iter().filter(|r| r.emitting).map(|r| (r.position, r.signal.intensity));
        let values = dissatisfaction_grid(columns, rows, Vec2::splat(cell), emitted, frame.signal_range);
        SurfaceGrid { columns, rows, cell, values }
    }

    /// `Z` of `frame` with one value per cell of `raster`.
    pub fn of_raster(frame: &Frame, raster: &Raster) -> SurfaceGrid {
        SurfaceGrid::new(frame, raster.world_size(), raster.cell_size())
    }

    /// The centre of cell `(column, row)`, world units.
    pub fn centre(&self, column: u32, row: u32) -> Vec2 {
        Vec2::new((column as f32 + 0.5) * self.cell, (row as f32 + 0.5) * self.cell)
    }

    /// `Z` at cell `(column, row)` (0 outside the grid).
    pub fn value(&self, column: u32, row: u32) -> f32 {
        if column < self.columns && row < self.rows { self.values[(row * self.columns + column) as usize] } else { 0.0 }
    }

    /// `Z` at the cell holding world point `p` (0 outside the grid).
    pub fn at(&self, p: Vec2) -> f32 {
        if p.x < 0.0 || p.y < 0.0 {
            return 0.0;
        }
        self.value((p.x / self.cell) as u32, (p.y / self.cell) as u32)
    }

    /// The lowest value (the deepest pit), 0 for a flat surface.
    pub fn min(&self) -> f32 {
        self.values.iter().copied().fold(0.0, f32::min)
    }

    /// The highest value (the highest peak), 0 for a flat surface.
    pub fn max(&self) -> f32 {
        self.values.iter().copied().fold(0.0, f32::max)
    }

    /// The half-range of the colour scale: the largest `|Z|`, or 1 for a flat surface.
    pub fn limit(&self) -> f32 {
        let l = self.max().max(-self.min());
        if l > 1e-6 { l } else { 1.0 }
    }
}

/// How the surface is drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceOptions {
    /// Largest width of the heat map panel, pixels (default 1000); the 3-D view below it is as wide.
    pub max_width: u32,
    /// Largest height of the heat map's map, pixels (default 700).
    pub max_height: u32,
    /// Mark every robot on the heat map with a small dark dot, ringed when it emits (default true).
    pub show_robots: bool,
    /// Draw the 3-D view under the heat map (default true).
    pub view_3d: bool,
    /// Height of the 3-D view, pixels (default 640).
    pub view_3d_height: u32,
    /// Cells along the longer side of the 3-D mesh (default 100).
    pub mesh_cells: u32,
    /// Turn of the 3-D view around the vertical axis, radians (default 0.55).
    pub yaw: f64,
    /// Tilt of the 3-D view, radians (default 0.45).
    pub pitch: f64,
    /// Half-range of the colour scale and of the 3-D `Z` axis; `None` (default) takes the largest
    /// `|Z|` of the frame. Fix it to compare the frames of one run.
    pub limit: Option<f32>,
}

impl Default for SurfaceOptions {
    fn default() -> Self {
        SurfaceOptions {
            max_width: 1000,
            max_height: 700,
            show_robots: true,
            view_3d: true,
            view_3d_height: 640,
            mesh_cells: 100,
            yaw: 0.55,
            pitch: 0.45,
            limit: None,
        }
    }
}

const TITLE_TEXT: f32 = 17.0;
const SMALL_TEXT: f32 = 13.0;
const MARGIN: u32 = 12;
const TITLE_ROW: u32 = 40;
const BAR_GAP: u32 = 16;
const BAR_WIDTH: u32 = 18;
const BAR_LABELS: u32 = 96;

fn limit_of(grid: &SurfaceGrid, options: &SurfaceOptions) -> f32 {
    match options.limit {
        Some(l) if l.is_finite() && l > 0.0 => l,
        _ => grid.limit(),
    }
}

/// The heat map of `Z` over the map with its colour bar. Its [`Picture::viewport`] gives where
/// world points land.
pub fn surface_heatmap(frame: &Frame, raster: &Raster, options: &SurfaceOptions) -> Result<Picture, RenderError> {
    let extra = 2 * MARGIN + BAR_GAP + BAR_WIDTH + BAR_LABELS;
    let map_max = options.max_width.saturating_sub(extra).max(1);
    let v = Viewport::fit(raster, map_max, options.max_height).at(MARGIN, TITLE_ROW);
    let width = v.width + extra;
    let height = TITLE_ROW + v.height.max(120) + MARGIN + 22;
    let mut picture = Picture::filled(width, height, WHITE)?;
    // One sample per pixel, at the pixel's centre.
    let grid = SurfaceGrid::new(frame, v.world_size, 1.0 / v.scale);
    let limit = limit_of(&grid, options);
    let rows = grid.rows;
    paint_map(&mut picture.pixmap, raster, &v, |px, py| {
        let row = rows.saturating_sub(1 + py);
        surface_colour(grid.value(px, row) / limit)
    });
    let pm = &mut picture.pixmap;

    if options.show_robots {
        let r = (frame.robot_radius * v.scale * 0.6).max(1.0);
        // On the pixel world a robot is a cell: a square of 0.6 of it.
        let half = (0.3 * raster.cell_size() * v.scale).max(1.0);
        for robot in &frame.robots {
            let (x, y) = v.to_pixel(robot.position);
            if frame.pixel_world {
                fill_rect(pm, x - half, y - half, 2.0 * half, 2.0 * half, VECTOR);
                continue;
            }
            fill_circle(pm, x, y, r, VECTOR, 255);
            if robot.emitting && r >= 1.5 {
                stroke_circle(pm, x, y, r + 1.0, 1.0, WHITE, 255);
            }
        }
    }

    let title = format!("Dissatisfaction surface Z(X,Y) = −Σ I at step {}", frame.step);
    draw_text(pm, &title, MARGIN as f32, 26.0, TITLE_TEXT, TEXT);
    let note = "red peaks: blocking zones · blue pits: attractive zones · dark: obstacles · dots: robots";
    draw_text(pm, note, MARGIN as f32, (TITLE_ROW + v.height + MARGIN + 12) as f32, SMALL_TEXT, MUTED_TEXT);

    // The colour bar: +limit at the top, −limit at the bottom.
    let (bx, by, bh) = ((v.left + v.width + BAR_GAP) as f32, v.top as f32, v.height.max(120) as f32);
    for k in 0..bh as u32 {
        let t = 1.0 - 2.0 * (k as f32 + 0.5) / bh;
        fill_rect(pm, bx, by + k as f32, BAR_WIDTH as f32, 1.0, surface_colour(t));
    }
    let lx = bx + BAR_WIDTH as f32 + 6.0;
    let h = cap_height(SMALL_TEXT);
    for (t, label) in
        [(1.0, format!("{limit:+.2} peak")), (0.0, "0".to_string()), (-1.0, format!("{:+.2} pit", -limit))]
    {
        let y = (by + (1.0 - t) / 2.0 * bh).clamp(by + h, by + bh);
        let baseline = if t > 0.5 {
            by + h
        } else if t < -0.5 {
            by + bh
        } else {
            y + h / 2.0
        };
        fill_rect(pm, bx + BAR_WIDTH as f32, y.clamp(by, by + bh - 1.0), 4.0, 1.0, TEXT);
        draw_text(pm, &label, lx, baseline, SMALL_TEXT, TEXT);
    }
    picture.viewport = Some(v);
    Ok(picture)
}

/// The 3-D view of `Z`, `width` pixels wide: the mesh coloured like the heat map, grey over
/// obstacles.
pub fn surface_view_3d(
    frame: &Frame,
    raster: &Raster,
    options: &SurfaceOptions,
    width: u32,
) -> Result<Picture, RenderError> {
    let size = raster.world_size();
    let cell = size.x.max(size.y) / options.mesh_cells.clamp(4, 400) as f32;
    let grid = SurfaceGrid::new(frame, size, cell);
    // The colour scale of the heat map: the extremes of the fine grid.
    let limit = match options.limit {
        Some(l) if l.is_finite() && l > 0.0 => l,
        _ => SurfaceGrid::new(frame, size, raster.cell_size().min(cell)).limit(),
    } as f64;
    let (w, d) = (size.x as f64, size.y as f64);
    // Plotters draws both ground axes the same length: both span the longer side, so that the map
    // keeps its proportions, except that the shorter side fills at least a third of its axis (a
    // long corridor would otherwise be a thread). The map lies at the front left.
    let long = w.max(d);
    let (x_span, y_span) = (long.min(3.0 * w), long.min(3.0 * d));
    let (yaw, pitch) = (options.yaw, options.pitch);
    // The Z axis spans the surface and 0 with a margin, not more: a surface of peaks only does not
    // waste half the height on pits that are not there.
    let margin = 0.15 * limit;
    let z_lo = (grid.min() as f64).min(0.0) - margin;
    let z_hi = (grid.max() as f64).max(0.0) + margin;
    let step = frame.step;
    plot(width, options.view_3d_height.max(200), "the 3-D surface", |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(format!("Z(X,Y) at step {step}, in 3-D"), font(20))
            .margin(16)
            .margin_bottom(34)
            .build_cartesian_3d(0.0..x_span, z_lo..z_hi, (d - y_span)..d)?;
        chart.with_projection(|mut p| {
            p.yaw = yaw;
            p.pitch = pitch;
            p.scale = 0.85;
            p.into_matrix()
        });
        let grey = RGBColor(200, 200, 200);
        // Plotters' third axis points toward the viewer: it carries `d − Y`, so that the map is
        // seen from above the right way round (not mirrored), Y growing away from the viewer.
        let y_label = |z: &f64| format!("{:.0}", d - z);
        let x_label = |x: &f64| format!("{x:.0}");
        let z_label = |v: &f64| format!("{v:.2}");
        chart
            .configure_axes()
            .x_formatter(&x_label)
            .y_formatter(&z_label)
            .z_formatter(&y_label)
            .label_style(font(12))
            .light_grid_style(grey.mix(0.25))
            .max_light_lines(4)
            .x_labels(6)
            .y_labels(5)
            .z_labels(5)
            .draw()?;

        // Quads between neighbouring samples, the farthest first (painter's order).
        let spec = chart.as_coord_spec();
        let s = cell as f64;
        let mut quads = Vec::with_capacity((grid.columns as usize) * (grid.rows as usize));
        for row in 0..grid.rows.saturating_sub(1) {
            for column in 0..grid.columns.saturating_sub(1) {
                let corners = [(column, row), (column + 1, row), (column + 1, row + 1), (column, row + 1)];
                let points: Vec<(f64, f64, f64)> = corners
                    .iter()
                    .map(|&(c, r)| ((c as f64 + 0.5) * s, grid.value(c, r) as f64, d - (r as f64 + 0.5) * s))
                    .collect();
                let mean = points.iter().map(|p| p.1).sum::<f64>() / 4.0;
                let centre = grid.centre(column, row) + Vec2::splat(cell / 2.0);
                let cx = (centre.x / raster.cell_size()).floor() as i64;
                let cy = (centre.y / raster.cell_size()).floor() as i64;
                let colour = if raster.is_blocked(cx, cy) {
                    OBSTACLE_COLOUR.map(|v| v.saturating_add(90))
                } else {
                    surface_colour((mean / limit) as f32)
                };
                let depth = spec.projected_depth(&(centre.x as f64), &mean, &(d - centre.y as f64));
                quads.push((depth, points, colour));
            }
        }
        quads.sort_by_key(|q| std::cmp::Reverse(q.0));
        chart.draw_series(quads.into_iter().map(|(_, points, c)| Polygon::new(points, rgb(c).filled())))?;

        for (label, at) in [
            ("X", (x_span * 1.04, z_lo, d)),
            ("Z", (0.0, z_hi + margin * 0.5, d)),
            ("Y", (x_span * 1.02, z_lo, d - y_span * 1.04)),
        ] {
            chart.draw_series(std::iter::once(Text::new(label, at, font(16))))?;
        }
        Ok(())
    })
}

/// The heat map with the 3-D view below it (when [`SurfaceOptions::view_3d`]), as one picture.
pub fn surface_picture(frame: &Frame, raster: &Raster, options: &SurfaceOptions) -> Result<Picture, RenderError> {
    let heat = surface_heatmap(frame, raster, options)?;
    if !options.view_3d {
        return Ok(heat);
    }
    let width = heat.width().max(options.max_width.min(1000)).max(480);
    let view = surface_view_3d(frame, raster, options, width)?;
    let mut picture = Picture::filled(width, heat.height() + view.height(), WHITE)?;
    picture.paste(&heat, 0, 0);
    picture.paste(&view, 0, heat.height());
    picture.viewport = heat.viewport;
    Ok(picture)
}

/// Writes [`surface_picture`] as a PNG file, whole.
pub fn write_surface(
    frame: &Frame,
    raster: &Raster,
    options: &SurfaceOptions,
    path: impl AsRef<Path>,
) -> Result<(), RenderError> {
    surface_picture(frame, raster, options)?.write_png(path)
}
