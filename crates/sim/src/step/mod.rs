//! The synchronous step and its seams: the [`behaviour::Behaviour`] a kind of robot implements
//! (or the narrow [`robot::Robot`]) and how the step reaches its speed paths, an avoidance layer
//! over it, sensing (`sense.rs`), the update (`update.rs`), the simulation that runs them
//! (`sim.rs`: sense → decide → move → exchange → update, signals double-buffered), its totals and
//! the observer it reports to; `remote.rs` cuts that step where a network would, for robots that
//! decide in processes of their own.

pub mod avoidance;
pub mod behaviour;
pub mod metrics;
pub(crate) mod network;
pub(crate) mod plan;
pub mod remote;
pub mod robot;
pub(crate) mod sense;
pub mod sim;
pub(crate) mod update;
