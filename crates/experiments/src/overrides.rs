//! `--set KEY=VALUE` on a scenario: the simulator's own override rules, re-exported so that the
//! experiments and the binary apply `--set` the same way.

pub use altruist_sim::scenario::overrides::*;
