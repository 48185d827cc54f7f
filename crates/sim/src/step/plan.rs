//! A robot's plan for the step: what sensing and Algorithm 1 decided, handed on to the move, the
//! exchange and the update.

use altruist_model::{Activity, Followed};
use glam::Vec2;

/// A robot's decision for this step, handed from sensing to the update (scratch, reused).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Plan<S> {
    pub origin: Vec2,
    pub goal: Vec2,
    pub activity: Activity,
    pub followed: Option<Followed>,
    /// The followed call's `I_p`, when it is rising (for the relay rule).
    pub rising_call: Option<f32>,
    pub side: i8,
    pub wall_cut: bool,
    /// Robots closer than a diameter, of higher slot (the overlap invariant).
    pub overlaps: u32,
    pub scratch: S,
}

impl<S: Default> Default for Plan<S> {
    fn default() -> Self {
        Plan {
            origin: Vec2::ZERO,
            goal: Vec2::ZERO,
            activity: Activity::Idle,
            followed: None,
            rising_call: None,
            side: 0,
            wall_cut: false,
            overlaps: 0,
            scratch: S::default(),
        }
    }
}
