//! altruist-maps
