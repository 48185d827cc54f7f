//! The dissatisfaction surface `Z(X, Y)` of §4.2.
//!
//! `Z` is minus the sum of the emitted `I` signals. The paper does not say how a signal spreads over
//! its range; reading: each emitted signal counts fully at its emitter and linearly less to zero at
//! the edge of its range, `Z(x) = −Σ_j I_j · max(0, 1 − ‖x − x_j‖ / range)`. Peaks are blocking
//! zones (negative `I`), pits attractive zones (positive `I`).

use glam::Vec2;

/// How much of a signal is felt at `distance` from its emitter (1 at the emitter, 0 at `range`).
pub fn signal_spread(distance: f32, range: f32) -> f32 {
    if range <= 0.0 { 0.0 } else { (1.0 - distance / range).max(0.0) }
}

/// `Z` at `point`, from the emitted signals as `(emitter position, I)`.
pub fn dissatisfaction_at(point: Vec2, emitted: impl IntoIterator<Item = (Vec2, f32)>, range: f32) -> f32 {
    -emitted.into_iter().map(|(at, intensity)| intensity * signal_spread(point.distance(at), range)).sum::<f32>()
}

#[cfg(test)]
mod tests {
    use super::*;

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
