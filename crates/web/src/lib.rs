//! The altruist simulator for the viewer without a server: compiled to WebAssembly and run in a
//! Web Worker, it speaks the viewer's own protocol, so the page cannot tell it from
//! `altruist serve`.
//!
//! * [`protocol`] is the viewer's protocol (`altruist-protocol`, the server's too): the same
//!   commands, the same JSON messages, the same binary frames, and the same session loop, with
//!   none of the server's dependencies (axum, tokio).
//! * [`Bench`] is one tab's session without threads or timers of its own, with the server's flow
//!   control: the host hands it commands and the time, and collects the messages it would send.
//! * On `wasm32` a C-ABI module (`abi`) wraps one [`Bench`] for the worker
//!   (`assets/altruist-worker.js`); `assets/altruist-web.js` is the page's side, a transport with
//!   the WebSocket's shape.
//!
//! ```
//! use altruist_web::{Bench, Caps, Outgoing};
//! use altruist_sim::Scenario;
//!
//! let mut bench = Bench::new(Scenario::builtin("corridor").unwrap(), Caps::one_page(), 0.0).unwrap();
//! bench.command(r#"{"cmd":"step","count":20}"#, 0.0);
//! let texts = std::iter::from_fn(|| bench.next_message()).filter(|m| matches!(m, Outgoing::Text(_))).count();
//! assert_eq!(texts, 3); // hello, state, the state after the step
//! assert_eq!(bench.step_count(), 20);
//! ```

#![cfg_attr(not(test), deny(clippy::unwrap_used))]
#![warn(missing_docs)]

mod bench;
pub mod site;

#[cfg(target_arch = "wasm32")]
#[allow(unsafe_code)] // the module's C ABI: exported symbols and one imported clock
mod abi;

/// The viewer's protocol, from `altruist-protocol`: the module the server speaks too.
pub use altruist_protocol as protocol;

pub use altruist_protocol::{
    ACTIVITY_COLOURS, BuildError, Caps, MAP_COLOURS, MapColours, Outgoing, Published, SURFACE_STOPS,
};
pub use bench::Bench;
