//! The C ABI of the `.wasm` module, for `assets/altruist-worker.js`: one [`Bench`] per module
//! instance, bytes passed through two buffers the module owns (so no raw pointer is ever read):
//!
//! * `alt_input(len)` sizes the input buffer and returns its address; the worker writes UTF-8
//!   there, then calls `alt_start(now)` (the text is a built-in scenario's name or a scenario
//!   TOML) or `alt_command(now)` (the text is one JSON command);
//! * `alt_tick(now)` steps when due; `alt_wait_ms(now)` says when to call it again (−1: only
//!   after a command);
//! * `alt_next()` moves the next message into the output buffer and returns its kind (0: none,
//!   1: text, 2: binary); `alt_output_ptr()` and `alt_output_len()` tell where it is.
//!
//! Times are milliseconds (`performance.now()`); the module imports `env.now_ms` for the same
//! clock while it runs flat out.

use std::cell::RefCell;

use altruist_sim::Scenario;

use crate::{Bench, Caps, Outgoing};

#[link(wasm_import_module = "env")]
unsafe extern "C" {
    /// The worker's `performance.now()`.
    safe fn now_ms() -> f64;
}

#[derive(Default)]
struct Module {
    bench: Option<Bench>,
    input: Vec<u8>,
    output: Vec<u8>,
    /// Why the last `alt_start` failed.
    failure: Option<String>,
}

thread_local! {
    static MODULE: RefCell<Module> = RefCell::new(Module::default());
}

/// Sizes the input buffer to `len` bytes and returns its address.
#[unsafe(no_mangle)]
pub extern "C" fn alt_input(len: usize) -> *mut u8 {
    MODULE.with_borrow_mut(|m| {
        m.input.clear();
        m.input.resize(len, 0);
        m.input.as_mut_ptr()
    })
}

/// Starts the bench with the input (a built-in scenario's name, or a scenario TOML): 1 on
/// success; 0 with the reason as the next text message.
#[unsafe(no_mangle)]
pub extern "C" fn alt_start(now: f64) -> u32 {
    MODULE.with_borrow_mut(|m| {
        let text = String::from_utf8_lossy(&m.input).into_owned();
        let scenario = match Scenario::builtin(text.trim()) {
            Some(s) => Ok(s),
            None => Scenario::from_toml_str(&text).map_err(|e| format!("the scenario is not valid: {e}")),
        };
        match scenario.and_then(|s| Bench::new(s, Caps::one_page(), now).map_err(|e| e.to_string())) {
            Ok(bench) => {
                m.bench = Some(bench);
                m.failure = None;
                1
            }
            Err(e) => {
                m.failure = Some(e);
                0
            }
        }
    })
}

/// Handles the input as one command from the page.
#[unsafe(no_mangle)]
pub extern "C" fn alt_command(now: f64) {
    MODULE.with_borrow_mut(|m| {
        let text = String::from_utf8_lossy(&m.input).into_owned();
        if let Some(b) = m.bench.as_mut() {
            b.command(&text, now);
        }
    })
}

/// Steps if due and publishes a frame if due.
#[unsafe(no_mangle)]
pub extern "C" fn alt_tick(now: f64) {
    MODULE.with_borrow_mut(|m| {
        if let Some(b) = m.bench.as_mut() {
            b.tick(now, || now_ms());
        }
    })
}

/// Milliseconds until `alt_tick` has work; −1 when only a command can bring some.
#[unsafe(no_mangle)]
pub extern "C" fn alt_wait_ms(now: f64) -> f64 {
    MODULE.with_borrow(|m| m.bench.as_ref().and_then(|b| b.wait_ms(now)).unwrap_or(-1.0))
}

/// Moves the next message into the output buffer: 0 none, 1 text, 2 binary.
#[unsafe(no_mangle)]
pub extern "C" fn alt_next() -> u32 {
    MODULE.with_borrow_mut(|m| {
        let next = match m.failure.take() {
            Some(reason) => {
                let error = crate::protocol::ServerMessage::error("scenario", reason);
                Some(Outgoing::Text(error.to_json()))
            }
            None => m.bench.as_mut().and_then(Bench::next_message),
        };
        match next {
            None => {
                m.output.clear();
                0
            }
            Some(Outgoing::Text(t)) => {
                m.output = t.into_bytes();
                1
            }
            Some(Outgoing::Binary(b)) => {
                m.output = b;
                2
            }
        }
    })
}

/// Address of the output buffer.
#[unsafe(no_mangle)]
pub extern "C" fn alt_output_ptr() -> *const u8 {
    MODULE.with_borrow(|m| m.output.as_ptr())
}

/// Length of the output buffer, bytes.
#[unsafe(no_mangle)]
pub extern "C" fn alt_output_len() -> usize {
    MODULE.with_borrow(|m| m.output.len())
}
