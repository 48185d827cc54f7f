//! One tab's simulation on a blocking thread: the protocol's [`Session`] driven by a channel of
//! commands and the clock, its replies forwarded in order and its latest frame published for the
//! connection to send when the page has acknowledged enough frames.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, RecvTimeoutError, TryRecvError};
use std::time::{Duration, Instant};

use altruist_protocol::{Command, ServerMessage, Session, quote};
use axum::body::Bytes;
use tokio::sync::{mpsc, watch};

/// A message for the connection to send, in order.
#[derive(Debug)]
pub(crate) enum Outgoing {
    /// JSON text.
    Text(String),
    /// A binary message (the raster).
    Binary(Bytes),
}

/// The latest frame and what goes with it.
#[derive(Debug, Default)]
pub(crate) struct Published {
    /// The encoded frame.
    pub frame: Bytes,
    /// The `Z` grid, when the overlay is on.
    pub z: Option<Bytes>,
    /// The selected robot, as a JSON `robot` message.
    pub robot: Option<String>,
}

/// Runs `body` (a tab's session), and when it panics logs the panic on stderr and tells the tab
/// with an `internal` error before its connection closes; a panic never ends silently.
pub(crate) fn guarded(out: &mpsc::Sender<Outgoing>, body: impl FnOnce()) {
    if let Err(panic) = catch_unwind(AssertUnwindSafe(body)) {
        let what = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "no message".to_string());
        eprintln!("altruist viewer: the simulation of a tab panicked: {what}");
        let message = format!(
            "the simulation stopped on an internal error ({}); it was logged on the server. Reload to start a new one.",
            quote(&what)
        );
        let _ = out.blocking_send(Outgoing::Text(ServerMessage::error("internal", message).to_json()));
    }
}

/// Sends what `session` queued: its replies, then its latest frame; `false` when the connection
/// is gone.
fn forward(
    session: &mut Session,
    out: &mpsc::Sender<Outgoing>,
    frames: &watch::Sender<Option<Arc<Published>>>,
) -> bool {
    while let Some(message) = session.next_output() {
        let message = match message {
            altruist_protocol::Outgoing::Text(t) => Outgoing::Text(t),
            altruist_protocol::Outgoing::Binary(b) => Outgoing::Binary(Bytes::from(b)),
        };
        if out.blocking_send(message).is_err() {
            return false;
        }
    }
    if let Some(p) = session.take_published() {
        let published = Published { frame: Bytes::from(p.frame), z: p.z.map(Bytes::from), robot: p.robot };
        frames.send_replace(Some(Arc::new(published)));
    }
    !out.is_closed()
}

/// Runs one tab's `make_session` (given the time, ms) until the connection goes away (its command
/// sender is dropped or its outgoing receiver closed).
pub(crate) fn run(
    make_session: impl FnOnce(f64) -> Session,
    commands: Receiver<Command>,
    out: mpsc::Sender<Outgoing>,
    frames: watch::Sender<Option<Arc<Published>>>,
) {
    let start = Instant::now();
    let ms = move || start.elapsed().as_secs_f64() * 1000.0;
    let mut session = make_session(ms());
    if !forward(&mut session, &out, &frames) {
        return;
    }
    loop {
        let received = match session.wait_ms(ms()) {
            None => commands.recv().map_err(|_| RecvTimeoutError::Disconnected),
            Some(wait) if wait > 0.0 => commands.recv_timeout(Duration::from_secs_f64(wait / 1000.0)),
            Some(_) => commands.try_recv().map_err(|e| match e {
                TryRecvError::Empty => RecvTimeoutError::Timeout,
                TryRecvError::Disconnected => RecvTimeoutError::Disconnected,
            }),
        };
        match received {
            Ok(command) => session.command(command, ms()),
            Err(RecvTimeoutError::Disconnected) => return,
            Err(RecvTimeoutError::Timeout) => session.tick(ms(), ms),
        }
        if !forward(&mut session, &out, &frames) {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_in_the_session_is_logged_and_told_to_the_tab() {
        let (tx, mut rx) = mpsc::channel(4);
        guarded(&tx, || panic!("{}", "boom ".repeat(40)));
        let Some(Outgoing::Text(t)) = rx.try_recv().ok() else { panic!("no message to the tab") };
        let v: serde_json::Value = serde_json::from_str(&t).unwrap();
        assert_eq!(v["type"], "error");
        assert_eq!(v["code"], "internal");
        let m = v["message"].as_str().unwrap();
        assert!(m.contains("boom boom") && m.contains("(200 characters)"), "{m}");
        // A session that ends normally says nothing.
        guarded(&tx, || {});
        assert!(rx.try_recv().is_err());
    }
}
