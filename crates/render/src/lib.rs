//! altruist-render
