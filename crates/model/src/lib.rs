//! The satisfaction–altruism architecture of Simonin, Liégeois & Rongier, *An Architecture for
//! Reactive Cooperation of Mobile Distributed Robots* (DARS 2000), as pure functions and plain data.
//!
//! A robot has a personal satisfaction `P` (progress of its own task) and an interactive satisfaction
//! `I`, the only thing it broadcasts. A neighbour turns a rising `I` into an attraction and a falling
//! one into a repulsion, the altruism vector (eq. 1, summed by eq. 2). Algorithm 1 chooses between
//! the robot's own task and an altruistic one with the altruistic factor `α`, then combines
//! `V = γ1·V_goal + γ2·V_obs + γ3·V_alt` (line 9).
//!
//! Nothing here does I/O, reads a clock, spawns a thread or keeps a global: every random draw comes
//! from a generator passed in. The crate is `#![no_std]`, with `alloc` for two owned values (the
//! surface grid and an error's field name), and builds for a Cortex-M4F microcontroller
//! (`thumbv7em-none-eabihf`, `scripts/build-thumbv7em.sh`, which the test command runs): a
//! controller written against it runs on a small robot. Its float functions are libm's (glam's
//! `libm` feature, `libm::floorf`) or its own (`unit_at_angle`'s sine and cosine), the same code on
//! every target, so a robot computes what the simulator does; there is no feature to turn on.
//!
//! ```
//! use altruist_model::{altruism_vector, select, Activity, Candidate, ModelParams,
//!     PerceivedSignal, SelectionState, Signal, SignalSummary};
//! use glam::Vec2;
//!
//! // Eq. 1: a falling signal of robot A, 2 units east of B, pushes B west.
//! let v = altruism_vector(1.0, -1.0, 0.5, Vec2::new(2.0, 0.0), 0.5);
//! assert!(v.x < 0.0);
//!
//! // Algorithm 1: a strong rising call beats a weak task when α·|I| > (1−α)·F.
//! let explore = Candidate { task: 0, survival: false, motion: true, triggered: true,
//!     intensity: 0.3, goal: Vec2::Y };
//! let mut signals = SignalSummary::default();
//! let call = PerceivedSignal { source: 7, offset: Vec2::new(3.0, 0.0),
//!     signal: Signal { intensity: 0.8, variation: 0.1, sign: 1.0 } };
//! signals.add(call, None, 1.0, 0.5);
//! let state = SelectionState { current: Activity::Task(0), followed: None, personal: 0.3,
//!     altruism_blocked: false, calling: false };
//! let d = select(&state, &[explore], &signals, &ModelParams::default(), true);
//! assert_eq!(d.activity, Activity::Altruism);
//! assert!(d.goal.x > 0.0); // toward the caller
//! ```

// Always, tests too (they link std for themselves below): the code tested is the code shipped.
#![no_std]
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used))]
#![warn(missing_docs)]

extern crate alloc;
#[cfg(test)]
extern crate std;

pub mod altruism;
pub mod extractor;
pub mod fast;
pub mod motion;
pub mod params;
pub mod presets;
pub mod satisfaction;
pub mod seeding;
pub mod selection;
pub mod signal;
pub mod sliding;
pub mod surface;
pub mod task;

pub use altruism::{PerceivedSignal, SignalSummary, altruism_sum, altruism_vector};
pub use extractor::{
    ExtractorEvents, ExtractorParams, ExtractorPerception, ExtractorTask, ExtractorTasks, MineSighting, SlideHeading,
};
pub use motion::{Motion, cap_altruism, combine, lines_7_and_8_off, motion, motion_of_goal};
pub use params::{Eq1, Features, Line4, ModelParams, ParamError, Push, Ties};
pub use presets::{ROBOT_TYPES, RobotType};
pub use satisfaction::{Interaction, empathy, interactive_update, satisfaction};
pub use selection::{Activity, Candidate, Decision, Followed, Line, SelectionState, TaskId, altruism_wins, select};
pub use signal::{Signal, sign_of_variation};
pub use sliding::{SlideParams, SlideSide, sliding_vector};
pub use surface::{dissatisfaction_at, dissatisfaction_grid, signal_spread};
pub use task::{Outcome, PersonalRule, TaskInfo, TaskSet, activity_name, personal_rule_of, personal_update};

pub use glam::Vec2;
