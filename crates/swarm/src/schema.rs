//! The messages, version [`SCHEMA_VERSION`], and their encoding: postcard (serde's compact binary
//! format: varints, no field names) of an [`Envelope`], the version first. A message that does not
//! decode, or carries another version, is a [`SchemaError`]: counted and dropped by the receiver.
//!
//! ```
//! use altruist_swarm::schema::{decode, encode, Message};
//! let bytes = encode(&Message::Go { step: 3 });
//! assert_eq!(decode(&bytes).unwrap(), Message::Go { step: 3 });
//! assert!(decode(b"\xff\xff garbage").is_err());
//! ```

use altruist_sim::step::remote::{Command, RobotReport, SignalReport};
use altruist_sim::{ExtractorScratch, ExtractorState};
use serde::{Deserialize, Serialize};

use altruist_sim::model::Vec2;

/// The version of the messages below; a receiver drops any other.
pub const SCHEMA_VERSION: u16 = 1;

/// What travels on a key: the version, then one message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// [`SCHEMA_VERSION`] of the sender.
    pub version: u16,
    /// The message.
    pub message: Message,
}

/// Every message of a run (see docs/DISTRIBUTED.md for the keys each travels on).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Message {
    /// World → one robot, `perception/<id>`: its state at the start of `report.step`, the mines'
    /// volumes, and how many signals it must hear this step (the lock-step barrier).
    Perception {
        /// The robot's report.
        report: RobotReport<WireState>,
        /// Each mine's volume left, in the scenario's order.
        mines: Vec<f32>,
        /// Signals of other robots in the cells it hears.
        expected: u32,
    },
    /// Robot → world, `ready/<id>`: it is subscribed to its perception (sent once, at start).
    Hello {
        /// The robot.
        robot_id: u32,
    },
    /// Robot → world, `ready/<id>`: it subscribed to the cells of its perception of `step`.
    Ready {
        /// The step.
        step: u64,
        /// The robot.
        robot_id: u32,
    },
    /// World → every robot, `go`: every robot subscribed; publish the signals of `step`.
    Go {
        /// The step.
        step: u64,
    },
    /// Robot → its neighbours, `signal/<cx>/<cy>/<id>`: its broadcast.
    Signal(SignalReport),
    /// Robot → world, `command/<id>`: its decision.
    Command(Command<WireScratch>),
    /// World → every robot, `stop`: the run is over.
    Stop,
}

/// Encodes `message` in an envelope of [`SCHEMA_VERSION`].
pub fn encode(message: &Message) -> Vec<u8> {
    // Serialising plain data into a Vec cannot fail.
    postcard::to_allocvec(&Envelope { version: SCHEMA_VERSION, message: message.clone() }).unwrap_or_default()
}

/// Why bytes were dropped.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SchemaError {
    /// Not an envelope of any version.
    #[error("not a message: {0}")]
    Malformed(String),
    /// An envelope of another version.
    #[error("schema version {got}, this build reads {SCHEMA_VERSION}")]
    Version {
        /// The sender's version.
        got: u16,
    },
}

/// Decodes an envelope of [`SCHEMA_VERSION`] (trailing bytes are an error).
pub fn decode(bytes: &[u8]) -> Result<Message, SchemaError> {
    let (version, _) = postcard::take_from_bytes::<u16>(bytes).map_err(|e| SchemaError::Malformed(e.to_string()))?;
    if version != SCHEMA_VERSION {
        return Err(SchemaError::Version { got: version });
    }
    let (envelope, rest) =
        postcard::take_from_bytes::<Envelope>(bytes).map_err(|e| SchemaError::Malformed(e.to_string()))?;
    if !rest.is_empty() {
        return Err(SchemaError::Malformed(format!("{} bytes after the message", rest.len())));
    }
    Ok(envelope.message)
}

/// [`ExtractorState`] on the wire, field for field.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WireState {
    /// Explore heading.
    pub heading: Vec2,
    /// Energy.
    pub energy: f32,
    /// Load.
    pub load: f32,
    /// The mine it is at.
    pub mine: u32,
    /// Blocked last move.
    pub hindered: bool,
    /// Slid last step.
    pub slid: bool,
}

impl From<ExtractorState> for WireState {
    fn from(s: ExtractorState) -> WireState {
        WireState {
            heading: s.heading,
            energy: s.energy,
            load: s.load,
            mine: s.mine,
            hindered: s.hindered,
            slid: s.slid,
        }
    }
}

impl From<WireState> for ExtractorState {
    fn from(s: WireState) -> ExtractorState {
        ExtractorState {
            heading: s.heading,
            energy: s.energy,
            load: s.load,
            mine: s.mine,
            hindered: s.hindered,
            slid: s.slid,
        }
    }
}

/// [`ExtractorScratch`] on the wire, field for field.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WireScratch {
    /// Heading after this step's turn.
    pub heading: Vec2,
    /// Inside an empty mine.
    pub in_empty_mine: bool,
    /// The usable mine it stands in.
    pub at_mine: u32,
    /// The mine it loads at.
    pub load_mine: u32,
    /// Extracted this step.
    pub extracted: f32,
    /// Slid this step.
    pub slid: bool,
}

impl From<ExtractorScratch> for WireScratch {
    fn from(s: ExtractorScratch) -> WireScratch {
        WireScratch {
            heading: s.heading,
            in_empty_mine: s.in_empty_mine,
            at_mine: s.at_mine,
            load_mine: s.load_mine,
            extracted: s.extracted,
            slid: s.slid,
        }
    }
}

impl From<WireScratch> for ExtractorScratch {
    fn from(s: WireScratch) -> ExtractorScratch {
        ExtractorScratch {
            heading: s.heading,
            in_empty_mine: s.in_empty_mine,
            at_mine: s.at_mine,
            load_mine: s.load_mine,
            extracted: s.extracted,
            slid: s.slid,
        }
    }
}

/// A report with its own state in either form.
pub fn map_report<A, B>(r: &RobotReport<A>, f: impl FnOnce(A) -> B) -> RobotReport<B>
where
    A: Copy,
{
    RobotReport {
        step: r.step,
        robot_id: r.robot_id,
        rank: r.rank,
        position: r.position,
        state: r.state,
        own: f(r.own),
        signal: r.signal,
        emitting: r.emitting,
    }
}

/// A command with its scratch in either form.
pub fn map_command<A, B>(c: &Command<A>, f: impl FnOnce(A) -> B) -> Command<B>
where
    A: Copy,
{
    Command {
        step: c.step,
        robot_id: c.robot_id,
        origin: c.origin,
        goal: c.goal,
        activity: c.activity,
        followed: c.followed,
        rising_call: c.rising_call,
        side: c.side,
        wall_cut: c.wall_cut,
        overlaps: c.overlaps,
        scratch: f(c.scratch),
        target: c.target,
        priority: c.priority,
        wants_move: c.wants_move,
        takes_part: c.takes_part,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn another_version_and_trailing_bytes_are_refused() {
        let mut bytes = encode(&Message::Stop);
        assert_eq!(decode(&bytes), Ok(Message::Stop));
        bytes.push(0);
        assert!(matches!(decode(&bytes), Err(SchemaError::Malformed(_))));
        let other = postcard::to_allocvec(&Envelope { version: 2, message: Message::Stop }).unwrap();
        assert_eq!(decode(&other), Err(SchemaError::Version { got: 2 }));
        assert!(decode(&[]).is_err());
    }
}
