//! The generic core of the experiments of *altruist*: per-run seeds and statistics.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod seeding;
pub mod stats;
