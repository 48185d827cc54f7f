//! altruist-sim
