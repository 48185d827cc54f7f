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
//! The protocol is described in [`protocol`] and in `docs/VIEWER.md`. [`live`] serves a run played
//! elsewhere (robots as processes): the last signal of each robot, from a source the caller feeds.

#![forbid(unsafe_code)]
// Library code reports errors; it never unwraps (tests may).
#![cfg_attr(not(test), deny(clippy::unwrap_used))]
#![warn(missing_docs)]

/// The protocol, from `altruist-protocol`: the same module the WebAssembly module speaks.
pub use altruist_protocol as protocol;
pub mod live;
mod server;
mod session;

use std::future::Future;
use std::net::{IpAddr, SocketAddr};

use altruist_sim::{Raster, Scenario};

/// The memory limit of [`Caps::max_memory`] and its refusal, shared with the command line.
pub use altruist_io::budget::{MemoryLimit, OverMemory};
pub use server::Server;

/// The colours the page receives in its `hello` message, and the caps, from `altruist-protocol`.
pub use altruist_protocol::{ACTIVITY_COLOURS, BuildError, Caps, MAP_COLOURS, MapColours, SURFACE_STOPS};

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
    /// The scenario cannot run: not valid, above the caps, or its map file not loaded.
    #[error(transparent)]
    Build(#[from] BuildError),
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
}
