//! altruist-experiments
