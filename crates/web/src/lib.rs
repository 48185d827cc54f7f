//! The altruist simulator for the viewer without a server: compiled to WebAssembly and run in a
//! Web Worker, it speaks the viewer's own protocol, so the page cannot tell it from
//! `altruist serve`.
//!
//! * [`protocol`] is the viewer's protocol module itself (`crates/viewer/src/protocol.rs`,
//!   compiled here too): the same commands, the same JSON messages, the same binary frames, with
//!   none of the server's dependencies (axum, tokio).
//! * [`Bench`] is one tab's simulation without threads or timers of its own: the host hands it
//!   commands and the time, and collects the messages it would send.
//! * On `wasm32` a C-ABI module (`abi`) wraps one [`Bench`] for the worker
//!   (`assets/altruist-worker.js`); `assets/altruist-web.js` is the page's side, a transport with
//!   the WebSocket's shape.
//!
//! ```
//! use altruist_web::{Bench, Caps, Outgoing};
//! use altruist_sim::Scenario;
//!
//! let mut bench = Bench::new(Scenario::builtin("corridor").unwrap(), Caps::default(), 0.0).unwrap();
//! bench.command(r#"{"cmd":"step","count":20}"#, 0.0);
//! let texts = std::iter::from_fn(|| bench.next_message()).filter(|m| matches!(m, Outgoing::Text(_))).count();
//! assert_eq!(texts, 3); // hello, state, the state after the step
//! assert_eq!(bench.step_count(), 20);
//! ```

#![cfg_attr(not(test), deny(clippy::unwrap_used))]
#![warn(missing_docs)]
// The viewer's protocol source is compiled in (`#[path]`); its doc links name the viewer's items.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::private_intra_doc_links)]

mod bench;
pub mod site;

#[cfg(target_arch = "wasm32")]
#[allow(unsafe_code)] // the module's C ABI: exported symbols and one imported clock
mod abi;

/// The viewer's protocol, compiled from the viewer's own source file so that the two can never
/// drift apart.
#[path = "../../viewer/src/protocol.rs"]
pub mod protocol;

pub use bench::{Bench, BenchError, Outgoing, Published};

/// The pictures' palette, compiled from `altruist-render`'s own source file: the constants
/// without the drawing crates (whose WebAssembly build would pull in wasm-bindgen).
#[path = "../../render/src/palette.rs"]
#[allow(dead_code)]
mod palette;

/// The colours of the activity kinds and of the `Z(X, Y)` overlay (the pictures' own), as the
/// viewer sends them.
pub use palette::{ACTIVITY_COLOURS, SURFACE_STOPS};

/// Limits on one simulation; the fields the viewer's [`protocol`] reads, with the viewer's
/// defaults.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct Caps {
    /// Most robots in one simulation. (default: 20,000)
    pub max_robots: u32,
    /// Most live simulations: one, the page's own. (default: 1)
    pub max_simulations: usize,
    /// Longest command accepted, bytes (a scenario TOML must fit). (default: 64 KiB)
    pub max_message_bytes: usize,
    /// Most cells in a map. (default: 2^24)
    pub max_map_cells: u64,
}

impl Default for Caps {
    fn default() -> Self {
        Caps { max_robots: 20_000, max_simulations: 1, max_message_bytes: 64 * 1024, max_map_cells: 1 << 24 }
    }
}

/// The colours of the map and the signals, as in the pictures; sent in the `hello` message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MapColours {
    /// Obstacle cells.
    pub obstacle: [u8; 3],
    /// Free cells.
    pub free: [u8; 3],
    /// The base's disc.
    pub base: [u8; 3],
    /// The base's outline.
    pub base_outline: [u8; 3],
    /// A mine's outline and the part that is left.
    pub mine: [u8; 3],
    /// The emptied part of a mine.
    pub mine_empty: [u8; 3],
    /// Ring of a robot emitting a positive (attractive) `I`.
    pub ring_attractive: [u8; 3],
    /// Ring of a robot emitting a negative (repulsive) `I`.
    pub ring_repulsive: [u8; 3],
}

/// The map colours the page uses.
pub const MAP_COLOURS: MapColours = MapColours {
    obstacle: palette::OBSTACLE_COLOUR,
    free: palette::FREE_COLOUR,
    base: palette::BASE_COLOUR,
    base_outline: palette::BASE_OUTLINE,
    mine: palette::MINE_COLOUR,
    mine_empty: palette::MINE_EMPTY,
    ring_attractive: palette::RING_ATTRACTIVE,
    ring_repulsive: palette::RING_REPULSIVE,
};
