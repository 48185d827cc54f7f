//! Colours: the activity palette and the map's (shared with the browser viewer through
//! `altruist_protocol::palette`), and the diverging colour scale of the dissatisfaction surface.

use altruist_sim::activity_index;
use altruist_sim::model::Activity;

/// The plain colour data live in `altruist_protocol::palette`, which sends them to the browser
/// viewer, so that the page shares them without this crate's drawing stack.
pub use altruist_protocol::palette::{
    ACTIVITY_COLOURS, BASE_COLOUR, BASE_OUTLINE, FREE_COLOUR, MINE_COLOUR, MINE_EMPTY, OBSTACLE_COLOUR,
    RING_ATTRACTIVE, RING_REPULSIVE, SURFACE_STOPS,
};

/// The colour of an activity.
pub fn activity_colour(activity: Activity) -> [u8; 3] {
    ACTIVITY_COLOURS[activity_index(activity)]
}

pub(crate) const TEXT: [u8; 3] = [25, 25, 25];
pub(crate) const MUTED_TEXT: [u8; 3] = [90, 90, 90];
pub(crate) const VECTOR: [u8; 3] = [20, 20, 20];
pub(crate) const WHITE: [u8; 3] = [255, 255, 255];

/// The exact colours a snapshot is drawn with (the GIF palette keeps each of them exactly).
pub(crate) fn fixed_colours() -> Vec<[u8; 3]> {
    let mut c = ACTIVITY_COLOURS.to_vec();
    c.extend([
        OBSTACLE_COLOUR,
        FREE_COLOUR,
        BASE_COLOUR,
        MINE_COLOUR,
        BASE_OUTLINE,
        MINE_EMPTY,
        TEXT,
        MUTED_TEXT,
        VECTOR,
        WHITE,
        RING_ATTRACTIVE,
        RING_REPULSIVE,
        [0, 0, 0],
    ]);
    c
}

/// The colour of a surface height `t` scaled to `[-1, 1]` (−1 deepest pit, +1 highest peak).
pub fn surface_colour(t: f32) -> [u8; 3] {
    let t = if t.is_finite() { t.clamp(-1.0, 1.0) } else { 0.0 };
    for pair in SURFACE_STOPS.windows(2) {
        let ((t0, c0), (t1, c1)) = (pair[0], pair[1]);
        if t <= t1 {
            let f = (t - t0) / (t1 - t0);
            return std::array::from_fn(|k| (c0[k] as f32 + (c1[k] as f32 - c0[k] as f32) * f).round() as u8);
        }
    }
    SURFACE_STOPS[SURFACE_STOPS.len() - 1].1
}

pub(crate) fn darker(c: [u8; 3], f: f32) -> [u8; 3] {
    c.map(|v| (v as f32 * f).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn surface_scale_runs_blue_white_red() {
        assert_eq!(surface_colour(-1.0), [33, 102, 172]);
        assert_eq!(surface_colour(0.0), [247, 247, 247]);
        assert_eq!(surface_colour(1.0), [178, 24, 43]);
        assert_eq!(surface_colour(7.0), surface_colour(1.0));
        assert_eq!(surface_colour(f32::NAN), surface_colour(0.0));
        let low = surface_colour(-0.8);
        assert!(low[2] > low[0]);
        let high = surface_colour(0.8);
        assert!(high[0] > high[2]);
    }
}
