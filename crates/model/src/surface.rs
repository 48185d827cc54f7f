//! The dissatisfaction surface `Z(X, Y)` of §4.2.
//!
//! `Z` is minus the sum of the emitted `I` signals. The paper does not say how a signal spreads over
//! its range; reading: each emitted signal counts fully at its emitter and linearly less to zero at
//! the edge of its range, `Z(x) = −Σ_j I_j · max(0, 1 − ‖x − x_j‖ / range)`. Peaks are blocking
//! zones (negative `I`), pits attractive zones (positive `I`).

use alloc::{vec, vec::Vec};

use glam::Vec2;

/// How much of a signal is felt at `distance` from its emitter (1 at the emitter, 0 at `range`).
pub fn signal_spread(distance: f32, range: f32) -> f32 {
    if range <= 0.0 { 0.0 } else { (1.0 - distance / range).max(0.0) }
}

/// `Z` at `point`, from the emitted signals as `(emitter position, I)`.
pub fn dissatisfaction_at(point: Vec2, emitted: impl IntoIterator<Item = (Vec2, f32)>, range: f32) -> f32 {
    -emitted.into_iter().map(|(at, intensity)| intensity * signal_spread(point.distance(at), range)).sum::<f32>()
}

/// `Z` at the centres of a `columns × rows` grid of `cell`-sized cells from the origin, row by row
/// from row 0 at the bottom: each emitter of `emitted` (position, `I`) adds `−I · spread` to the
/// cells within `range` only, in the emitters' order, so the cost is per emitter, not per emitter ×
/// cell, and each value equals [`dissatisfaction_at`] at the cell's centre.
pub fn dissatisfaction_grid(
    columns: u32,
    rows: u32,
    cell: Vec2,
    emitted: impl IntoIterator<Item = (Vec2, f32)>,
    range: f32,
) -> Vec<f32> {
    let mut values = vec![0f32; columns as usize * rows as usize];
    if columns == 0 || rows == 0 || range <= 0.0 || !(cell.x > 0.0 && cell.y > 0.0) {
        return values;
    }
    // libm's floor and ceil (`core` has none): exact, like std's.
    let span = |c: f32, side: f32, n: u32| {
        let lo = libm::floorf((c - range) / side - 0.5).max(0.0) as u32;
        let hi = (libm::ceilf((c + range) / side - 0.5).max(0.0) as u32).min(n - 1);
        lo..=hi
    };
    for (p, intensity) in emitted {
        for row in span(p.y, cell.y, rows) {
            for column in span(p.x, cell.x, columns) {
                let centre = Vec2::new((column as f32 + 0.5) * cell.x, (row as f32 + 0.5) * cell.y);
                let spread = signal_spread(centre.distance(p), range);
                if spread > 0.0 {
                    values[(row * columns + column) as usize] -= intensity * spread;
                }
            }
        }
    }
    values
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_equals_the_pointwise_surface() {
        // Two emitters of both signs, one off the grid's edge, on non-square cells.
        let emitted = [(Vec2::new(3.0, 2.0), 0.8), (Vec2::new(-1.0, 7.5), -0.6)];
        let (columns, rows, cell) = (8, 5, Vec2::new(1.5, 2.0));
        let grid = dissatisfaction_grid(columns, rows, cell, emitted, 4.0);
        let mut nonzero = 0;
        for row in 0..rows {
            for column in 0..columns {
                let centre = Vec2::new((column as f32 + 0.5) * cell.x, (row as f32 + 0.5) * cell.y);
                let want = dissatisfaction_at(centre, emitted, 4.0);
                let got = grid[(row * columns + column) as usize];
                assert!((want - got).abs() < 1e-6, "({column},{row}): {got} vs {want}");
                nonzero += (got != 0.0) as u32;
            }
        }
        assert!(nonzero > 10);
        // The cell holding the first emitter has its centre at (3.75, 3), 1.25 away:
        // −0.8 · (1 − 1.25/4) = −0.8 · 0.6875 = −0.55; the second emitter is out of range.
        assert!((grid[(row_of(3.0, 2.0) * columns + column_of(3.0, 1.5)) as usize] + 0.55).abs() < 1e-6);
        assert!(dissatisfaction_grid(0, 3, cell, emitted, 4.0).is_empty());
        assert!(dissatisfaction_grid(2, 2, cell, emitted, 0.0).iter().all(|v| *v == 0.0));
    }

    fn row_of(y: f32, side: f32) -> u32 {
        (y / side) as u32
    }
    fn column_of(x: f32, side: f32) -> u32 {
        (x / side) as u32
    }

    #[test]
    fn pit_at_attraction_peak_at_blocking() {
        let emitted = [(Vec2::ZERO, 0.8), (Vec2::new(10.0, 0.0), -0.6)];
        assert!((dissatisfaction_at(Vec2::ZERO, emitted, 4.0) + 0.8).abs() < 1e-6);
        assert!((dissatisfaction_at(Vec2::new(10.0, 0.0), emitted, 4.0) - 0.6).abs() < 1e-6);
        // half way to the edge of the first: −0.8·0.5
        assert!((dissatisfaction_at(Vec2::new(2.0, 0.0), emitted, 4.0) + 0.4).abs() < 1e-6);
        assert_eq!(dissatisfaction_at(Vec2::new(5.0, 0.0), emitted, 4.0), 0.0);
    }
}
