//! A live viewer of the satisfaction–altruism robots in the browser.
//!
//! [`serve`] starts a local HTTP server (axum + tokio) whose page — HTML, JavaScript and CSS
//! embedded in the binary, nothing fetched from the network — draws the world on a canvas and
//! drives a simulation running in the server. Each WebSocket connection (each browser tab) owns
//! its own [`altruist_sim::Simulation`], stepped on a blocking thread at the rate the page asks
//! for; frames go out in a compact binary form ([`protocol::encode_frame`]) and only the latest
//! one is kept for sending, so the step rate and the frame rate are decoupled: a slow page gets
//! fewer frames, never a queue, and never slows the simulation.
//!
//! Every message from the page is parsed and range-checked ([`protocol::Command::parse`]); a bad
//! one gets an `error` message and the connection goes on. [`Caps`] bound the robots per
//! simulation, the live simulations (tabs) and the size of a message.
//!
//! Use [`bind`] to learn the address before serving (port 0 picks a free one):
//!
//! ```
//! use altruist_viewer::{ServeConfig, bind, is_loopback};
//!
//! # #[tokio::main(flavor = "current_thread")]
//! # async fn main() -> Result<(), altruist_viewer::ViewerError> {
//! let mut config = ServeConfig::default(); // 127.0.0.1:8080, the extractor scenario
//! config.port = 0;
//! config.caps.max_simulations = 4;
//! assert!(is_loopback(&config.host));
//! let server = bind(config).await?;
//! assert!(server.url().starts_with("http://127.0.0.1:"));
//! // server.run().await? serves until the process ends.
//! # Ok(())
//! # }
//! ```
//!
//! The protocol is described in [`protocol`] and in `docs/VIEWER.md`.

#![forbid(unsafe_code)]
// Library code reports errors; it never unwraps (tests may).
#![cfg_attr(not(test), deny(clippy::unwrap_used))]
#![warn(missing_docs)]

pub mod protocol;
mod server;
mod session;

use std::future::Future;
use std::net::{IpAddr, SocketAddr};

use altruist_sim::{MapSpec, Raster, Scenario, SimError};

/// The memory limit of [`Caps::max_memory`] and its refusal, shared with the command line.
pub use altruist_io::budget::{MemoryLimit, OverMemory};
pub use server::Server;

use altruist_sim::palette;
/// The colours of the activity kinds, indexed by [`altruist_sim::activity_index`], and of the
/// `Z(X, Y)` overlay: the pictures' own (`altruist_sim::palette`, which `altruist-render` draws
/// with), so the page and the pictures agree. The page receives them in its `hello` message.
pub use altruist_sim::palette::{ACTIVITY_COLOURS, SURFACE_STOPS};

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

/// Limits that keep the server's memory and work bounded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct Caps {
    /// Most robots in one simulation. (default: 20,000)
    pub max_robots: u32,
    /// Most live simulations, one per open tab; more tabs get an error. (default: 16)
    pub max_simulations: usize,
    /// Longest message accepted from a page, bytes (a scenario TOML must fit). Longer ones get an
    /// error; ones longer than [`Caps::transport_limit`] close the connection. (default: 64 KiB)
    pub max_message_bytes: usize,
    /// Most cells in a map. (default: 2^24)
    pub max_map_cells: u64,
    /// The memory a simulation may take, checked with the command line's estimate and message
    /// (`altruist_sim::capacity::simulation_estimate`, [`MemoryLimit::check`]) before it is
    /// built. (default: the process's budget, [`MemoryLimit::process_default`]; `altruist serve`
    /// passes its `--max-memory`)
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
    /// The WebSocket layer's own limit: 16 × `max_message_bytes`, at least 1 MiB. A message
    /// between the two limits is refused with an error message; one above this closes the
    /// connection.
    pub fn transport_limit(&self) -> usize {
        self.max_message_bytes.saturating_mul(16).max(1 << 20)
    }
}

/// How to serve.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct ServeConfig {
    /// Address or name to bind. (default: `127.0.0.1`; see [`is_loopback`])
    pub host: String,
    /// Port; 0 picks a free one. (default: 8080)
    pub port: u16,
    /// The scenario each new tab starts with. (default: the built-in `extractor`)
    pub scenario: Scenario,
    /// The map of `scenario` when it names a map file, loaded by the caller (`altruist-maps`).
    pub raster: Option<Raster>,
    /// Limits.
    pub caps: Caps,
    /// A secret every page load and WebSocket must carry (`?token=…`); required, or
    /// `allowed_hosts`, when `host` is not loopback. (default: none)
    pub token: Option<String>,
    /// The `Host` names (without port) accepted when `host` is not loopback; empty accepts any
    /// name, then only with `token`. (default: empty)
    pub allowed_hosts: Vec<String>,
}

impl Default for ServeConfig {
    fn default() -> Self {
        ServeConfig::new(Scenario::builtin("extractor").unwrap_or_else(altruist_sim::scenario::extractor))
    }
}

impl ServeConfig {
    /// Serving `scenario` on 127.0.0.1:8080 with the default caps.
    pub fn new(scenario: Scenario) -> ServeConfig {
        ServeConfig {
            host: "127.0.0.1".into(),
            port: 8080,
            scenario,
            raster: None,
            caps: Caps::default(),
            token: None,
            allowed_hosts: Vec::new(),
        }
    }

    /// The same, with `raster` as the map of a scenario whose map is a file.
    pub fn with_raster(mut self, raster: Raster) -> ServeConfig {
        self.raster = Some(raster);
        self
    }
}

/// Why the viewer could not start or a scenario could not be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ViewerError {
    /// The address could not be bound.
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        /// What was asked for.
        addr: String,
        /// Why.
        source: std::io::Error,
    },
    /// Serving failed.
    #[error("server error: {0}")]
    Io(#[from] std::io::Error),
    /// The scenario is not valid.
    #[error("invalid scenario: {0}")]
    Scenario(String),
    /// The scenario's map is a file that was not loaded.
    #[error(
        "the scenario's map is a file ({0}); the browser cannot load map files: start `altruist serve --scenario FILE` with it instead"
    )]
    MapFile(String),
    /// More robots than the cap.
    #[error("{count} robots is above this server's cap of {cap}")]
    TooManyRobots {
        /// Asked for.
        count: u32,
        /// The cap.
        cap: u32,
    },
    /// A map larger than the cap.
    #[error("a map of {cells} cells is above this server's cap of {cap} cells")]
    MapTooLarge {
        /// Cells asked for.
        cells: u64,
        /// The cap.
        cap: u64,
    },
    /// The simulation would not fit the memory limit (the command line's message).
    #[error(transparent)]
    OverMemory(#[from] OverMemory),
    /// The simulation could not be built.
    #[error("cannot build the simulation: {0}")]
    Simulation(#[from] SimError),
    /// A non-loopback address without a token or host allow-list: any page in any browser that
    /// can reach the machine (DNS rebinding included) could drive the simulations.
    #[error(
        "serving on {host}, which is not a loopback address, needs a token (--token SECRET) or the host names to accept (--allow-host NAME)"
    )]
    Unprotected {
        /// The address asked for.
        host: String,
    },
    /// A token that cannot travel in a URL.
    #[error("the token must be 8 to 128 characters from A–Z, a–z, 0–9, '-', '_' and '.'")]
    BadToken,
}

/// Whether `host` (an IP address, possibly in brackets, or a name) is a loopback address:
/// `localhost`, `127.0.0.0/8` or `::1`.
///
/// ```
/// use altruist_viewer::is_loopback;
/// assert!(is_loopback("127.0.0.1") && is_loopback("localhost") && is_loopback("[::1]"));
/// assert!(!is_loopback("0.0.0.0") && !is_loopback("192.168.1.5") && !is_loopback("example.org"));
/// ```
pub fn is_loopback(host: &str) -> bool {
    let h = host.trim();
    let h = h.strip_prefix('[').and_then(|r| r.strip_suffix(']')).unwrap_or(h);
    if h.eq_ignore_ascii_case("localhost") || h.to_ascii_lowercase().ends_with(".localhost") {
        return true;
    }
    h.parse::<IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

/// Checks `scenario` against `caps` and validity before building it (`raster`: a loaded map).
pub(crate) fn check_scenario(scenario: &Scenario, raster: Option<&Raster>, caps: &Caps) -> Result<(), ViewerError> {
    // The command line's message for a value out of range (it quotes the value given).
    scenario.validate().map_err(|e| ViewerError::Scenario(altruist_sim::explain::param_error(&e, scenario)))?;
    if scenario.robots.count > caps.max_robots {
        return Err(ViewerError::TooManyRobots { count: scenario.robots.count, cap: caps.max_robots });
    }
    let cells = match (scenario.world.map.cells(), raster) {
        (_, Some(r)) => r.width() as u64 * r.height() as u64,
        (Some(c), None) => c,
        (None, None) => {
            let file = match &scenario.world.map {
                MapSpec::File { file } => file.clone(),
                _ => String::from("unknown"),
            };
            return Err(ViewerError::MapFile(file));
        }
    };
    if cells > caps.max_map_cells {
        return Err(ViewerError::MapTooLarge { cells, cap: caps.max_map_cells });
    }
    // The command line's estimate and limit (`altruist run` refuses the same scenario the same way).
    if let Some((what, bytes)) = altruist_sim::capacity::simulation_estimate(scenario, raster, 0) {
        caps.max_memory.check(&what, bytes)?;
    }
    Ok(())
}

/// Binds the address of `config` and checks its scenario (building it once), without serving
/// yet: [`Server::local_addr`] tells the address, [`Server::run`] serves.
pub async fn bind(config: ServeConfig) -> Result<Server, ViewerError> {
    Server::bind(config).await
}

/// Binds and serves until Ctrl-C.
pub async fn serve(config: ServeConfig) -> Result<(), ViewerError> {
    bind(config).await?.run_until(shutdown_signal()).await
}

async fn shutdown_signal() {
    if tokio::signal::ctrl_c().await.is_err() {
        // No signal handler: serve until the process is killed.
        std::future::pending::<()>().await;
    }
}

/// `host:port` as a URL authority (IPv6 in brackets).
pub(crate) fn authority(addr: SocketAddr) -> String {
    match addr {
        SocketAddr::V4(a) => format!("{}:{}", a.ip(), a.port()),
        SocketAddr::V6(a) => format!("[{}]:{}", a.ip(), a.port()),
    }
}

/// A future that never completes, for [`Server::run`].
pub(crate) fn never() -> impl Future<Output = ()> + Send + 'static {
    std::future::pending()
}

/// Checks the address's protection: a non-loopback `host` needs a token or an allow-list, and a
/// token must be URL-safe.
pub(crate) fn check_protection(config: &ServeConfig) -> Result<(), ViewerError> {
    if let Some(t) = &config.token {
        let ok = (8..=128).contains(&t.len())
            && t.bytes().all(|b| b.is_ascii_alphanumeric() || matches!(b, b'-' | b'_' | b'.'));
        if !ok {
            return Err(ViewerError::BadToken);
        }
    }
    if !is_loopback(&config.host) && config.token.is_none() && config.allowed_hosts.is_empty() {
        return Err(ViewerError::Unprotected { host: protocol::quote(&config.host) });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_public_address_needs_a_token_or_an_allow_list() {
        let mut c = ServeConfig::default();
        assert!(check_protection(&c).is_ok());
        c.host = "0.0.0.0".into();
        assert!(matches!(check_protection(&c), Err(ViewerError::Unprotected { .. })));
        c.allowed_hosts = vec!["lab.example".into()];
        assert!(check_protection(&c).is_ok());
        c.allowed_hosts.clear();
        c.token = Some("s3cret-token".into());
        assert!(check_protection(&c).is_ok());
        for bad in ["short", "has space in it", "quote\"d-token", &"x".repeat(129)] {
            c.token = Some(bad.to_string());
            assert!(matches!(check_protection(&c), Err(ViewerError::BadToken)), "{bad}");
        }
    }

    #[test]
    fn loopback_hosts() {
        for h in ["127.0.0.1", "127.3.4.5", "::1", "[::1]", "localhost", "LOCALHOST", "app.localhost"] {
            assert!(is_loopback(h), "{h}");
        }
        for h in ["0.0.0.0", "::", "10.0.0.1", "192.168.0.2", "example.org", "", "[::2]"] {
            assert!(!is_loopback(h), "{h}");
        }
    }

    #[test]
    fn scenarios_are_checked_against_the_caps() {
        let caps = Caps { max_robots: 40, max_map_cells: 10_000, ..Caps::default() };
        let mut s = Scenario::builtin("corridor").unwrap();
        assert!(check_scenario(&s, None, &caps).is_ok());
        s.robots.count = 41;
        assert!(matches!(check_scenario(&s, None, &caps), Err(ViewerError::TooManyRobots { count: 41, cap: 40 })));
        let s = Scenario::builtin("extractor").unwrap();
        assert!(matches!(
            check_scenario(&s, None, &Caps { max_map_cells: 10_000, ..Caps::default() }),
            Err(ViewerError::MapTooLarge { cells: 16_000, .. })
        ));
        let mut s = Scenario::builtin("extractor").unwrap();
        s.world.map = MapSpec::File { file: "maps/x.yaml".into() };
        let e = check_scenario(&s, None, &Caps::default()).unwrap_err();
        assert!(e.to_string().contains("maps/x.yaml"), "{e}");
        let mut s = Scenario::builtin("extractor").unwrap();
        s.model.alpha = 2.0;
        assert!(matches!(check_scenario(&s, None, &Caps::default()), Err(ViewerError::Scenario(_))));
        assert_eq!(
            check_scenario(&s, None, &Caps::default()).unwrap_err().to_string(),
            "invalid scenario: model.alpha = 2 is out of range: allowed 0 ≤ alpha ≤ 1"
        );
    }

    #[test]
    fn scenarios_are_checked_against_the_memory_limit() {
        let s = Scenario::builtin("extractor").unwrap();
        let caps = Caps { max_memory: MemoryLimit::flag(100_000), ..Caps::default() };
        let e = check_scenario(&s, None, &caps).unwrap_err();
        let (what, bytes) = altruist_sim::capacity::simulation_estimate(&s, None, 0).unwrap();
        assert!(bytes > 100_000);
        assert_eq!(e.to_string(), MemoryLimit::flag(100_000).check(&what, bytes).unwrap_err().to_string());
        assert!(e.to_string().contains("above --max-memory 100 KB"), "{e}");
        let caps = Caps { max_memory: MemoryLimit::flag(bytes), ..Caps::default() };
        assert!(check_scenario(&s, None, &caps).is_ok());
    }

    #[test]
    fn transport_limit_is_above_the_message_cap() {
        let c = Caps::default();
        assert!(c.transport_limit() >= 16 * c.max_message_bytes);
    }
}
