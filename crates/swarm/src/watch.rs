//! A watcher of a decentralised run: a Zenoh client of the world's session that subscribes to
//! every signal of a swarm (`altruist/<swarm>/signal/**`: a viewer, not a robot, so the whole
//! swarm) and keeps each robot's last one, with the step it came from and when it came.
//!
//! [`Table`] is the bookkeeping alone (no network: [`Table::record`] takes a key and the bytes);
//! [`Watcher`] feeds one from a subscription. A message that does not decode as a [`Signal`] of
//! [`crate::schema::SCHEMA_VERSION`], or whose key does not name its robot, is counted in
//! [`Snapshot::malformed`] and dropped, never a panic.
//!
//! ```
//! use std::time::Instant;
//! use altruist_swarm::schema::{encode, Message};
//! use altruist_swarm::watch::Table;
//! use altruist_sim::step::remote::SignalReport;
//! use altruist_sim::model::{Signal, Vec2};
//!
//! let mut table = Table::new("demo");
//! let s = SignalReport { step: 7, robot_id: 2, rank: 0, position: Vec2::new(1.0, 2.0),
//!                        signal: Signal { intensity: 0.5, variation: 0.1, sign: 1.0 }, emitting: true };
//! let now = Instant::now();
//! table.record("altruist/demo/signal/0/0/2", &encode(&Message::Signal(s)), now);
//! table.record("altruist/demo/signal/0/0/3", b"garbage", now);
//! let snap = table.snapshot(now);
//! assert_eq!((snap.newest_step, snap.malformed, snap.robots.len()), (Some(7), 1, 1));
//! assert_eq!((snap.robots[0].step, snap.robots[0].age_steps, snap.robots[0].x), (7, 0, 1.0));
//! ```
//!
//! [`Signal`]: crate::schema::Message::Signal

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use altruist_sim::step::remote::SignalReport;
use serde::Serialize;
use zenoh::Wait;
use zenoh::pubsub::Subscriber;

use crate::SwarmError;
use crate::keys::Keys;
use crate::net::{Role, open};
use crate::schema::{Message, decode};

/// One robot's last signal as a table row: what it published, the cell its key named, and how far
/// behind the newest signal it is.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// The robot.
    pub robot_id: u32,
    /// The step its last signal is for.
    pub step: u64,
    /// The cell `(cx, cy)` of the key it came under.
    pub cell: [u32; 2],
    /// Its centre at the start of `step`, x.
    pub x: f32,
    /// Its centre at the start of `step`, y.
    pub y: f32,
    /// `I`.
    pub intensity: f32,
    /// `ΔI`.
    pub variation: f32,
    /// `S(ΔI)`.
    pub sign: f32,
    /// Whether it emits.
    pub emitting: bool,
    /// Steps behind the newest signal heard (of any robot): `newest_step - step`.
    pub age_steps: u64,
    /// Seconds since this signal came.
    pub age_seconds: f64,
}

/// The table at one moment.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Snapshot {
    /// The swarm watched.
    pub swarm: String,
    /// The newest step any signal was for (`None` before the first).
    pub newest_step: Option<u64>,
    /// Signals taken into the table.
    pub signals: u64,
    /// Messages dropped: not a signal of this schema version, or under a key that does not name
    /// the robot or a cell.
    pub malformed: u64,
    /// Each robot heard, by id.
    pub robots: Vec<Row>,
}

#[derive(Clone, Copy, Debug)]
struct Last {
    signal: SignalReport,
    cell: [u32; 2],
    at: Instant,
}

/// Every robot's last signal, fed key by key.
#[derive(Clone, Debug)]
pub struct Table {
    swarm: String,
    prefix: String,
    last: BTreeMap<u32, Last>,
    newest: Option<u64>,
    signals: u64,
    malformed: u64,
}

impl Table {
    /// An empty table for swarm `swarm`.
    pub fn new(swarm: &str) -> Table {
        Table {
            swarm: swarm.to_string(),
            prefix: format!("altruist/{swarm}/signal/"),
            last: BTreeMap::new(),
            newest: None,
            signals: 0,
            malformed: 0,
        }
    }

    /// `(cx, cy, id)` of a signal key of this swarm.
    fn parse_key(&self, key: &str) -> Option<(u32, u32, u32)> {
        let mut parts = key.strip_prefix(&self.prefix)?.split('/');
        let cx = parts.next()?.parse().ok()?;
        let cy = parts.next()?.parse().ok()?;
        let id = parts.next()?.parse().ok()?;
        parts.next().is_none().then_some((cx, cy, id))
    }

    /// Takes the message `bytes` that came under `key` at `now`: a signal replaces its robot's
    /// row unless the row holds a later step; anything else is counted as malformed.
    pub fn record(&mut self, key: &str, bytes: &[u8], now: Instant) {
        let signal = match (self.parse_key(key), decode(bytes)) {
            (Some((cx, cy, id)), Ok(Message::Signal(s))) if s.robot_id == id => Some((s, [cx, cy])),
            _ => None,
        };
        let Some((signal, cell)) = signal else {
            self.malformed += 1;
            return;
        };
        self.signals += 1;
        self.newest = Some(self.newest.map_or(signal.step, |n| n.max(signal.step)));
        match self.last.get(&signal.robot_id) {
            Some(last) if last.signal.step > signal.step => {}
            _ => {
                self.last.insert(signal.robot_id, Last { signal, cell, at: now });
            }
        }
    }

    /// The table at `now`, robots by id.
    pub fn snapshot(&self, now: Instant) -> Snapshot {
        let newest = self.newest.unwrap_or(0);
        let robots = self
            .last
            .values()
            .map(|l| {
                let s = &l.signal;
                Row {
                    robot_id: s.robot_id,
                    step: s.step,
                    cell: l.cell,
                    x: s.position.x,
                    y: s.position.y,
                    intensity: s.signal.intensity,
                    variation: s.signal.variation,
                    sign: s.signal.sign,
                    emitting: s.emitting,
                    age_steps: newest.saturating_sub(s.step),
                    age_seconds: now.saturating_duration_since(l.at).as_secs_f64(),
                }
            })
            .collect();
        Snapshot {
            swarm: self.swarm.clone(),
            newest_step: self.newest,
            signals: self.signals,
            malformed: self.malformed,
            robots,
        }
    }
}

/// A live [`Table`] of a swarm's signals, fed by a Zenoh subscription to
/// `altruist/<swarm>/signal/**` (a client of the world's session on explicit endpoints; no
/// scouting). The world must be listening when it opens.
pub struct Watcher {
    table: Arc<Mutex<Table>>,
    session: zenoh::Session,
    subscriber: Subscriber<()>,
}

impl std::fmt::Debug for Watcher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Watcher").field("table", &self.table).finish_non_exhaustive()
    }
}

fn locked(table: &Mutex<Table>) -> MutexGuard<'_, Table> {
    // A panic elsewhere while holding the lock leaves a table that is still whole.
    table.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl Watcher {
    /// Connects to `endpoints` (e.g. `tcp/127.0.0.1:7447`), trying for up to `wait` while the
    /// world is not there yet, and subscribes to swarm `swarm`'s signals.
    pub fn open(endpoints: &[String], swarm: &str, wait: Duration) -> Result<Watcher, SwarmError> {
        if !Keys::valid_swarm(swarm) {
            return Err(SwarmError::Endpoint {
                endpoint: swarm.to_string(),
                reason: "a swarm name is one key chunk: no '/', '*', '$', '?' or '#'".into(),
            });
        }
        let session = open(Role::Robot, endpoints, wait)?;
        let table = Arc::new(Mutex::new(Table::new(swarm)));
        let fed = table.clone();
        let subscriber = session
            .declare_subscriber(Keys::new(swarm).all_signals())
            .callback(move |sample| {
                let bytes = sample.payload().to_bytes();
                locked(&fed).record(sample.key_expr().as_str(), &bytes, Instant::now());
            })
            .wait()
            .map_err(SwarmError::zenoh)?;
        Ok(Watcher { table, session, subscriber })
    }

    /// The table now.
    pub fn snapshot(&self) -> Snapshot {
        locked(&self.table).snapshot(Instant::now())
    }

    /// Undeclares the subscription and closes the session.
    pub fn close(self) -> Result<(), SwarmError> {
        self.subscriber.undeclare().wait().map_err(SwarmError::zenoh)?;
        self.session.close().wait().map_err(SwarmError::zenoh)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schema::encode;
    use altruist_sim::model::{Signal, Vec2};
    use std::time::Duration;

    fn signal(step: u64, robot_id: u32) -> Vec<u8> {
        encode(&Message::Signal(SignalReport {
            step,
            robot_id,
            rank: robot_id,
            position: Vec2::new(step as f32, robot_id as f32),
            signal: Signal { intensity: -0.25, variation: 0.0, sign: -1.0 },
            emitting: false,
        }))
    }

    #[test]
    fn rows_keep_the_latest_step_and_ages_count_from_the_newest() {
        let mut t = Table::new("s");
        let t0 = Instant::now();
        t.record("altruist/s/signal/1/2/0", &signal(4, 0), t0);
        t.record("altruist/s/signal/1/2/1", &signal(9, 1), t0);
        // A late signal of an older step does not replace a newer one.
        t.record("altruist/s/signal/1/2/1", &signal(8, 1), t0);
        let snap = t.snapshot(t0 + Duration::from_millis(1500));
        assert_eq!(snap.newest_step, Some(9));
        assert_eq!((snap.signals, snap.malformed), (3, 0));
        let rows: Vec<(u32, u64, u64, [u32; 2])> =
            snap.robots.iter().map(|r| (r.robot_id, r.step, r.age_steps, r.cell)).collect();
        assert_eq!(rows, vec![(0, 4, 5, [1, 2]), (1, 9, 0, [1, 2])]);
        assert_eq!(snap.robots[1].age_seconds, 1.5);
        assert_eq!((snap.robots[0].x, snap.robots[0].intensity, snap.robots[0].emitting), (4.0, -0.25, false));
    }

    #[test]
    fn what_is_not_a_signal_of_its_key_is_counted_and_dropped() {
        let mut t = Table::new("s");
        let now = Instant::now();
        for (key, bytes) in [
            ("altruist/s/signal/0/0/3", b"\xff\xff\xff".to_vec()),
            ("altruist/s/signal/0/0/3", Vec::new()),
            ("altruist/s/signal/0/0/4", signal(1, 3)), // the key names another robot
            ("altruist/s/signal/0/x/3", signal(1, 3)), // not a cell
            ("altruist/s/signal/0/0/3/9", signal(1, 3)), // too many chunks
            ("altruist/other/signal/0/0/3", signal(1, 3)), // another swarm
            ("altruist/s/signal/0/0/3", encode(&Message::Stop)), // not a signal
        ] {
            t.record(key, &bytes, now);
        }
        let snap = t.snapshot(now);
        assert_eq!((snap.malformed, snap.signals, snap.robots.len(), snap.newest_step), (7, 0, 0, None));
    }
}
