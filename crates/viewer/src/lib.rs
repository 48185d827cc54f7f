//! altruist-viewer
