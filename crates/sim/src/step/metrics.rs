//! The architecture's own totals, whatever the behaviour: they are computed by order-independent
//! sums, so they do not depend on the robots' memory order.

use serde::{Deserialize, Serialize};

use crate::space::exact::ExactSum;
use crate::space::robots::RobotState;

/// Totals of the architecture at the end of a step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SwarmMetrics {
    /// Steps done.
    pub step: u64,
    /// Robot pairs closer than a diameter seen so far (checked at every step; must be 0).
    pub overlaps: u64,
    /// Mean `P` over the robots now.
    pub mean_personal: f64,
    /// Mean `I` over the robots now.
    pub mean_interactive: f64,
    /// Robots emitting their signal now.
    pub emitting: u32,
    /// Robots in the altruistic behaviour now.
    pub altruists: u32,
}

impl SwarmMetrics {
    /// The totals over `states` after `step` steps, with `overlaps` seen so far.
    pub fn over<'a>(step: u64, overlaps: u64, states: impl IntoIterator<Item = &'a RobotState>) -> SwarmMetrics {
        SwarmTally::of(states).finish(step, overlaps)
    }
}

/// Partial totals over some robots that merge into the totals over all of them, in any order
/// and split (integer counts and [`ExactSum`]s): what a behaviour tallies in the update pass
/// ([`crate::Behaviour::Tally`]).
pub trait Merge {
    /// Both parts as one.
    fn merge(self, other: Self) -> Self;
}

/// No totals.
impl Merge for () {
    fn merge(self, _other: ()) {}
}

/// Partial totals of [`SwarmMetrics`] over some robots: the step adds each robot as it updates it
/// (no pass of its own over the robots) and merges the threads' tallies. Every part is an integer
/// or an [`ExactSum`], so the merged totals do not depend on the split or the order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct SwarmTally {
    personal: ExactSum,
    interactive: ExactSum,
    robots: u64,
    emitting: u32,
    altruists: u32,
    overlaps: u64,
}

impl SwarmTally {
    /// The tally of `states` (no overlaps counted).
    pub fn of<'a>(states: impl IntoIterator<Item = &'a RobotState>) -> SwarmTally {
        let mut tally = SwarmTally::default();
        states.into_iter().for_each(|s| tally.add(s, 0));
        tally
    }

    /// Adds one robot's state, and the overlaps its sensing counted.
    #[inline]
    pub fn add(&mut self, s: &RobotState, overlaps: u32) {
        self.personal.add(s.personal);
        self.interactive.add(s.signal.intensity);
        self.emitting += s.emitting as u32;
        self.altruists += (s.activity == altruist_model::Activity::Altruism) as u32;
        self.robots += 1;
        self.add_overlaps(overlaps);
    }

    /// Adds only the overlaps a robot's sensing counted (a step whose totals nobody reads).
    #[inline]
    pub fn add_overlaps(&mut self, overlaps: u32) {
        self.overlaps += overlaps as u64;
    }

    /// Adds another tally.
    #[inline]
    pub fn merge(mut self, other: SwarmTally) -> SwarmTally {
        self.personal.merge(other.personal);
        self.interactive.merge(other.interactive);
        self.robots += other.robots;
        self.emitting += other.emitting;
        self.altruists += other.altruists;
        self.overlaps += other.overlaps;
        self
    }

    /// The overlaps the tallied robots counted.
    pub fn overlaps(&self) -> u64 {
        self.overlaps
    }

    /// The totals after `step` steps, with `overlaps` seen so far.
    pub fn finish(self, step: u64, overlaps: u64) -> SwarmMetrics {
        let n = self.robots.max(1) as f64;
        SwarmMetrics {
            step,
            overlaps,
            mean_personal: self.personal.value() / n,
            mean_interactive: self.interactive.value() / n,
            emitting: self.emitting,
            altruists: self.altruists,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use altruist_model::Activity;

    #[test]
    fn split_tallies_merge_to_the_whole() {
        let mut states = vec![RobotState::at_rest(Activity::Idle); 7];
        for (k, s) in states.iter_mut().enumerate() {
            s.personal = 0.1 * k as f32 - 0.3;
            s.signal.intensity = -0.05 * k as f32;
            s.emitting = k % 2 == 0;
            if k % 3 == 0 {
                s.activity = Activity::Altruism;
            }
        }
        let whole = SwarmMetrics::over(5, 2, &states);
        let (mut a, mut b) = (SwarmTally::default(), SwarmTally::default());
        states[..3].iter().rev().for_each(|s| a.add(s, 1));
        states[3..].iter().for_each(|s| b.add(s, 0));
        let merged = b.merge(a);
        assert_eq!(merged.overlaps(), 3);
        assert_eq!(merged.finish(5, 2), whole);
        // By hand: P sums to −0.3·7 + 0.1·21 = 0; emitting 0, 2, 4, 6; altruists 0, 3, 6.
        assert!(whole.mean_personal.abs() < 1e-8);
        assert_eq!((whole.emitting, whole.altruists), (4, 3));
        assert!((whole.mean_interactive - (-0.05 * 21.0 / 7.0)).abs() < 1e-7);
    }
}
