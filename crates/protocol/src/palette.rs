//! The colours of the pictures and the browser viewer, as plain data: here, where the protocol
//! sends them in its `hello` message and where `altruist-render` takes them from, so that the page
//! and the pictures agree without the page pulling in the rendering stack. The array is sized by
//! the activity kinds, so the compiler checks that there is one colour per kind.

use altruist_sim::ACTIVITY_KINDS;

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
/// Ring of an emitting robot whose `I` is positive (attractive).
pub const RING_ATTRACTIVE: [u8; 3] = [0, 114, 178];
/// Ring of an emitting robot whose `I` is negative (repulsive).
pub const RING_REPULSIVE: [u8; 3] = [213, 94, 0];

/// The stops of the dissatisfaction surface's diverging scale, `t` from −1 (deepest pit) to +1
/// (highest peak): ColorBrewer's RdBu (reversed), colour-blind safe: blue pits, white zero, red
/// peaks.
pub const SURFACE_STOPS: [(f32, [u8; 3]); 7] = [
    (-1.0, [33, 102, 172]),
    (-0.6, [103, 169, 207]),
    (-0.25, [209, 229, 240]),
    (0.0, [247, 247, 247]),
    (0.25, [253, 219, 199]),
    (0.6, [239, 138, 98]),
    (1.0, [178, 24, 43]),
];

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
    fn surface_stops_rise_from_pit_to_peak() {
        assert!(SURFACE_STOPS.windows(2).all(|p| p[0].0 < p[1].0));
        assert_eq!((SURFACE_STOPS[0].0, SURFACE_STOPS[6].0), (-1.0, 1.0));
        assert_eq!(SURFACE_STOPS[3], (0.0, [247, 247, 247]));
    }
}
