//! The browser viewer's protocol, in one place for its two transports: the axum server
//! (`altruist-viewer`, one WebSocket per tab) and the WebAssembly module (`altruist-web`, one Web
//! Worker per page). Both drive the same [`Session`], so the page cannot tell them apart and they
//! send the same bytes for the same commands.
//!
//! * **Page → server**: JSON text messages, one [`Command`] each, tagged by `"cmd"`, parsed and
//!   range-checked by [`Command::parse`] against the [`Caps`].
//! * **Server → page**: JSON text messages ([`ServerMessage`]: `hello`, `state`, `robot`, `export`,
//!   `error`) and binary messages: a frame ([`encode_frame`]), the map ([`encode_raster`]) and the
//!   `Z(X, Y)` grid ([`encode_z_grid`]). The `hello` message carries the colours of [`palette`].
//! * [`Session`] is one tab's simulation without I/O: it takes commands and the time (in
//!   milliseconds, from any clock), steps when [`Session::tick`] is called and
//!   [`Session::wait_ms`] says it is due, and queues what it sends: replies in order
//!   ([`Session::next_output`]) and the latest frame ([`Session::take_published`]). Flow control
//!   (at most [`FRAME_WINDOW`] frames the page has not acknowledged) is the transport's.
//!
//! The crate depends on the simulator and serde only (no async runtime, no HTTP, no images) and
//! builds for `wasm32-unknown-unknown` without wasm-bindgen.
//!
//! ```
//! use altruist_protocol::{Caps, FrameHeader, Origin, Outgoing, Received, Session};
//! use altruist_sim::Scenario;
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let corridor = Scenario::builtin("corridor").ok_or("no corridor")?;
//! let mut session = Session::start(Origin::new(corridor), Caps::default(), 0.0)?;
//! // hello, the map, the state; then the first frame.
//! let first: Vec<Outgoing> = std::iter::from_fn(|| session.next_output()).collect();
//! assert_eq!(first.len(), 3);
//! assert!(session.take_published().is_some());
//!
//! assert_eq!(session.command_text(r#"{"cmd":"step","count":20}"#, 1.0), Received::Handled);
//! let Some(Outgoing::Text(state)) = session.next_output() else { panic!("a state") };
//! assert!(state.contains(r#""step":20"#) && state.contains(r#""playing":false"#));
//! let frame = session.take_published().ok_or("a frame")?;
//! assert_eq!(FrameHeader::decode(&frame.frame).ok_or("decodes")?.step, 20);
//!
//! // A refused command is answered with an error, and the run goes on.
//! session.command_text(r#"{"cmd":"fly"}"#, 2.0);
//! assert!(matches!(session.next_output(), Some(Outgoing::Text(t)) if t.contains(r#""code":"malformed""#)));
//! # Ok(())
//! # }
//! ```

#![forbid(unsafe_code)]
// Library code reports errors; it never unwraps (tests may).
#![cfg_attr(not(test), deny(clippy::unwrap_used))]
#![warn(missing_docs)]

mod messages;
pub mod palette;
mod session;

pub use messages::*;
pub use session::{
    BuildError, DEFAULT_RATE, MAX_LOG_ROWS, Origin, Outgoing, Published, Received, Session, build, check_scenario,
};

/// The colours of the activity kinds, indexed by [`altruist_sim::activity_index`], and of the
/// `Z(X, Y)` overlay: the pictures' own (`altruist-render` draws with them), so the page and the
/// pictures agree. The page receives them in its `hello` message.
pub use palette::{ACTIVITY_COLOURS, SURFACE_STOPS};

/// The viewer's page, as `altruist serve` serves it and `altruist web DIR` writes it: one copy for
/// both transports.
pub mod page {
    /// `index.html`.
    pub const INDEX_HTML: &str = include_str!("../assets/index.html");
    /// `viewer.js`: the page's code (it speaks this crate's messages).
    pub const VIEWER_JS: &str = include_str!("../assets/viewer.js");
    /// `viewer.css`.
    pub const VIEWER_CSS: &str = include_str!("../assets/viewer.css");
}

/// The memory limit of [`Caps::max_memory`] and its refusal, shared with the command line.
pub use altruist_io::budget::{MemoryLimit, OverMemory};

/// Limits that keep a session's memory and work bounded: the server's, or the page's own.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct Caps {
    /// Most robots in one simulation. (default: 20,000)
    pub max_robots: u32,
    /// Most live simulations, one per open tab; more tabs get an error. (default: 16; the page
    /// without a server: 1, see [`Caps::one_page`])
    pub max_simulations: usize,
    /// Longest message accepted from a page, bytes (a scenario TOML must fit). Longer ones get an
    /// error; ones longer than [`Caps::transport_limit`] close the connection. (default: 64 KiB)
    pub max_message_bytes: usize,
    /// Most cells in a map. (default: 2^24)
    pub max_map_cells: u64,
    /// The memory a simulation may take, checked with the command line's estimate and message
    /// (`altruist_sim::scenario::capacity::simulation_estimate`, [`MemoryLimit::check`]) before it
    /// is built. (default: the process's budget, [`MemoryLimit::process_default`]; `altruist
    /// serve` passes its `--max-memory`; 2 GiB in the browser, which reports no limit)
    pub max_memory: MemoryLimit,
}

impl Default for Caps {
    fn default() -> Self {
        Caps {
            max_robots: 20_000,
            max_simulations: 16,
            max_message_bytes: 64 * 1024,
            max_map_cells: 1 << 24,
            max_memory: MemoryLimit::process_default(),
        }
    }
}

impl Caps {
    /// The caps of the page without a server: the defaults, with one simulation (the page's own).
    pub fn one_page() -> Caps {
        Caps { max_simulations: 1, ..Caps::default() }
    }

    /// The WebSocket layer's own limit: 16 × `max_message_bytes`, at least 1 MiB. A message
    /// between the two limits is refused with an error message; one above this closes the
    /// connection.
    pub fn transport_limit(&self) -> usize {
        self.max_message_bytes.saturating_mul(16).max(1 << 20)
    }
}

/// The colours of the map and the signals, as in the pictures; sent in the `hello` message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transport_limit_is_above_the_message_cap() {
        let c = Caps::default();
        assert!(c.transport_limit() >= 16 * c.max_message_bytes);
        assert_eq!(Caps::one_page().max_simulations, 1);
        assert_eq!(Caps { max_simulations: 16, ..Caps::one_page() }, Caps::default());
    }
}
