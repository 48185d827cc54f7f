//! Colours: the activity palette (shared with the browser viewer), the map, and the diverging
//! colour scale of the dissatisfaction surface.

use altruist_sim::model::Activity;
use altruist_sim::{ACTIVITY_KINDS, activity_index};

/// The colour of each activity kind, indexed by [`altruist_sim::activity_index`] (names in
/// [`altruist_sim::ACTIVITY_NAMES`]).
///
/// Paul Tol's "muted" qualitative scheme, made to stay distinct under the common colour-vision
/// deficiencies, with a mid grey for idle: recharge olive, move-to-base cyan, explore indigo,
/// move-to-mine teal, load-container green, return-to-base sand, unload purple, altruism rose,
/// idle grey. For CSS: `rgb(r, g, b)` of each entry.
pub const ACTIVITY_COLOURS: [[u8; 3]; ACTIVITY_KINDS] = [
    [153, 153, 51],  // recharge: olive
    [136, 204, 238], // move-to-base: cyan
    [51, 34, 136],   // explore: indigo
    [68, 170, 153],  // move-to-mine: teal
    [17, 119, 51],   // load-container: green
    [221, 204, 119], // return-to-base: sand
    [170, 68, 153],  // unload: purple
    [204, 102, 119], // altruism: rose
    [119, 119, 119], // idle: grey
];

/// The colour of an activity.
pub fn activity_colour(activity: Activity) -> [u8; 3] {
    ACTIVITY_COLOURS[activity_index(activity)]
}

/// Obstacle cells.
pub const OBSTACLE_COLOUR: [u8; 3] = [58, 58, 66];
/// Free cells.
pub const FREE_COLOUR: [u8; 3] = [244, 243, 238];
/// The base's disc.
pub const BASE_COLOUR: [u8; 3] = [196, 214, 240];
/// A mine's outline and the filled part that shows its remaining volume.
pub const MINE_COLOUR: [u8; 3] = [150, 95, 40];
/// The base's outline.
pub const BASE_OUTLINE: [u8; 3] = [40, 70, 140];
/// The emptied part of a mine.
pub const MINE_EMPTY: [u8; 3] = [236, 222, 200];
pub(crate) const TEXT: [u8; 3] = [25, 25, 25];
pub(crate) const MUTED_TEXT: [u8; 3] = [90, 90, 90];
pub(crate) const VECTOR: [u8; 3] = [20, 20, 20];
pub(crate) const WHITE: [u8; 3] = [255, 255, 255];
/// Ring of an emitting robot whose `I` is positive (attractive).
pub const RING_ATTRACTIVE: [u8; 3] = [0, 114, 178];
/// Ring of an emitting robot whose `I` is negative (repulsive).
pub const RING_REPULSIVE: [u8; 3] = [213, 94, 0];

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

/// ColorBrewer's RdBu (reversed), a colour-blind-safe diverging scale: blue pits, white zero,
/// red peaks.
pub const SURFACE_STOPS: [(f32, [u8; 3]); 7] = [
    (-1.0, [33, 102, 172]),
    (-0.6, [103, 169, 207]),
    (-0.25, [209, 229, 240]),
    (0.0, [247, 247, 247]),
    (0.25, [253, 219, 199]),
    (0.6, [239, 138, 98]),
    (1.0, [178, 24, 43]),
];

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
    fn activity_colours_are_distinct_and_stand_out_from_the_map() {
        let dist = |a: [u8; 3], b: [u8; 3]| (0..3).map(|k| (a[k] as i32 - b[k] as i32).abs()).sum::<i32>();
        for (i, a) in ACTIVITY_COLOURS.iter().enumerate() {
            for b in &ACTIVITY_COLOURS[i + 1..] {
                assert!(dist(*a, *b) > 60, "{a:?} {b:?}");
            }
            assert!(dist(*a, FREE_COLOUR) > 60, "{a:?} on free space");
        }
    }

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
