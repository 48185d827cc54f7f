//! One tab's simulation driven from outside: the protocol's [`Session`], as the server drives it
//! (`crates/viewer/src/session.rs`), without threads, channels or a clock of its own. The host
//! (the Web Worker) passes each command and the current time in milliseconds, calls
//! [`Bench::tick`] when [`Bench::wait_ms`] says, and sends on whatever [`Bench::next_message`]
//! yields. Flow control is the one thing the bench adds: at most [`FRAME_WINDOW`] frames the page
//! has not acknowledged, as the server's connection keeps.

use std::collections::VecDeque;

use altruist_protocol::{BuildError, Caps, FRAME_WINDOW, Origin, Outgoing, Received, Session};
use altruist_sim::{Scenario, Simulation};

/// One tab's simulation and the frames the page may still be sent.
#[derive(Debug)]
pub struct Bench {
    session: Session,
    /// Frames the page may be sent before it acknowledges one.
    credits: u32,
    /// A published frame's messages, sent before the next reply.
    frame: VecDeque<Outgoing>,
}

impl Bench {
    /// A bench running `scenario` from time `now` (ms), playing at
    /// [`altruist_protocol::DEFAULT_RATE`], on this thread only (a page has no threads; the
    /// results are the same to the bit); its first messages (`hello`, the map, `state`) and first
    /// frame are queued.
    pub fn new(scenario: Scenario, caps: Caps, now: f64) -> Result<Bench, BuildError> {
        let mut session = Session::start(Origin::new(scenario), caps, now)?;
        session.set_parallel(false);
        Ok(Bench { session, credits: FRAME_WINDOW, frame: VecDeque::new() })
    }

    /// The running simulation.
    pub fn simulation(&self) -> &Simulation {
        self.session.simulation()
    }

    /// Steps done since the last reset.
    pub fn step_count(&self) -> u64 {
        self.session.simulation().step_count()
    }

    /// Handles one message from the page at time `now` (ms): a refused one queues an `error`
    /// message, as the server's connection does; an acknowledgement frees a frame's credit.
    pub fn command(&mut self, text: &str, now: f64) {
        if self.session.command_text(text, now) == Received::Acknowledged {
            self.credits = (self.credits + 1).min(FRAME_WINDOW);
        }
    }

    /// Steps if a step is due at `now` (ms) and publishes a frame if one is due. `clock` tells
    /// the time while running flat out, which stops after about 10 ms.
    pub fn tick(&mut self, now: f64, clock: impl FnMut() -> f64) {
        self.session.tick(now, clock);
    }

    /// Milliseconds from `now` until [`Bench::tick`] has work, `None` when only a command can
    /// bring some (paused, frame published).
    pub fn wait_ms(&self, now: f64) -> Option<f64> {
        self.session.wait_ms(now)
    }

    /// The next message for the page: replies in order, then the latest frame (with its `Z` grid
    /// and `robot` message) while the page has acknowledged enough frames.
    pub fn next_message(&mut self) -> Option<Outgoing> {
        if let Some(m) = self.frame.pop_front() {
            return Some(m);
        }
        if let Some(m) = self.session.next_output() {
            return Some(m);
        }
        if self.credits == 0 {
            return None;
        }
        let p = self.session.take_published()?;
        self.credits -= 1;
        self.frame.push_back(Outgoing::Binary(p.frame));
        self.frame.extend(p.z.map(Outgoing::Binary));
        self.frame.extend(p.robot.map(Outgoing::Text));
        self.frame.pop_front()
    }
}
