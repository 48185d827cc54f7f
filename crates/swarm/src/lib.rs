//! Robots as processes: the extractor robots of Simonin, Liégeois & Rongier (DARS 2000) decided
//! each in a process of its own, over Zenoh, with a world process that plays the physics.
//!
//! A step in lock-step (`altruist_sim::step::remote` is the cut): the world sends each robot its
//! [`schema::Message::Perception`]; the robot subscribes to the signal cells around it and answers
//! `Ready`; once every robot is ready the world says `Go`; each robot publishes its signal under
//! its cell (`altruist/<swarm>/signal/<cx>/<cy>/<id>`), waits for the signals its perception says
//! it must hear, decides alone (`RemoteRobot::decide`: Algorithm 1 and the physics' aim) and sends
//! its command; the world moves, exchanges and updates. With no robot lost the run is the
//! in-process run to the bit (`tests/lockstep.rs`).
//!
//! On the free-running clock ([`run::Clock::Free`]) the world steps at a fixed period without
//! waiting, each robot decides on its latest perception and the signals it heard, and the world
//! moves each robot with the latest command it has of it, or keeps its last one
//! ([`run::replay`]; `tests/free.rs`).
//!
//! Under either clock a robot the world has heard nothing from for [`run::Options::lost_after`]
//! is lost: held still ([`run::still`]), never waited for again, left out of what the others
//! must hear, and named in the world's summary (`tests/lost.rs`). A message that does not decode
//! is counted and dropped.
//!
//! ```
//! use altruist_swarm::keys::Keys;
//! let keys = Keys::new("demo");
//! assert_eq!(keys.signal((3, 4), 17), "altruist/demo/signal/3/4/17");
//! assert_eq!(keys.signal_cell((3, 4)), "altruist/demo/signal/3/4/*");
//! ```

#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used))]
#![warn(missing_docs)]

pub mod keys;
pub mod net;
pub mod run;
pub mod schema;
pub mod watch;

use altruist_sim::{Frame, Scenario, Simulation};

/// Why a world or a robot stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SwarmError {
    /// No built-in scenario has this name.
    #[error("no built-in scenario `{0}`")]
    UnknownScenario(String),
    /// The scenario cannot be built.
    #[error(transparent)]
    Sim(#[from] altruist_sim::SimError),
    /// A step could not be taken.
    #[error(transparent)]
    Remote(#[from] altruist_sim::step::remote::RemoteError),
    /// Zenoh failed (a session, a declaration, a put).
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// An endpoint is not one Zenoh reads.
    #[error("bad endpoint `{endpoint}`: {reason}")]
    Endpoint {
        /// What was given.
        endpoint: String,
        /// Why not.
        reason: String,
    },
    /// A flag's value is not one the run can use.
    #[error("bad {flag} `{value}`: {reason}")]
    Flag {
        /// The flag.
        flag: &'static str,
        /// What was given.
        value: String,
        /// Why not.
        reason: &'static str,
    },
    /// Nothing came in time.
    #[error("timed out after {seconds} s waiting for {what}")]
    Timeout {
        /// What was awaited.
        what: String,
        /// How long.
        seconds: u64,
    },
}

impl SwarmError {
    pub(crate) fn zenoh(e: impl std::fmt::Display) -> SwarmError {
        SwarmError::Zenoh(e.to_string())
    }
}

/// FNV-1a over every number of a frame, bit for bit, in id order: the run's fingerprint, which the
/// world prints and the lock-step test compares with the in-process run's.
pub fn frame_hash(f: &Frame) -> u64 {
    let mut h = 0xCBF2_9CE4_8422_2325u64;
    let mut word = |w: u64| {
        for byte in w.to_le_bytes() {
            h ^= byte as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01B3);
        }
    };
    word(f.step);
    for r in &f.robots {
        word(r.robot_id as u64);
        for x in [r.position.x, r.position.y, r.velocity.x, r.velocity.y, r.personal, r.energy, r.load] {
            word(x.to_bits() as u64);
        }
        for x in [r.signal.intensity, r.signal.variation, r.signal.sign] {
            word(x.to_bits() as u64);
        }
        word(r.emitting as u64);
        word(altruist_sim::activity_index(r.activity) as u64);
    }
    for m in &f.mines {
        word(m.volume.to_bits() as u64);
    }
    for x in [f.metrics.delivered, f.metrics.extracted, f.metrics.carried] {
        word(x.to_bits());
    }
    word(f.metrics.overlaps);
    h
}

/// The scenario both kinds of process build: a built-in one, with `robots` robots and `seed`.
pub fn scenario(name: &str, robots: u32, seed: u64) -> Result<Scenario, SwarmError> {
    let mut scenario = Scenario::builtin(name).ok_or_else(|| SwarmError::UnknownScenario(name.to_string()))?;
    scenario.set_robot_count(robots);
    scenario.seed = seed;
    Ok(scenario)
}

/// The in-process run the lock-step run must equal: `steps` steps of `scenario`.
pub fn in_process(scenario: &Scenario, steps: u64) -> Result<Simulation<altruist_sim::Extractor>, SwarmError> {
    let mut sim = Simulation::new(scenario)?;
    sim.run(steps, &mut ());
    Ok(sim)
}
