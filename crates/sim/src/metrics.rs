//! The architecture's own totals, whatever the behaviour: they are computed by order-independent
//! sums, so they do not depend on the robots' memory order.

use serde::{Deserialize, Serialize};

use crate::exact::ExactSum;
use crate::robots::RobotState;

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
        let (mut p, mut i) = (ExactSum::default(), ExactSum::default());
        let (mut n, mut emitting, mut altruists) = (0u64, 0u32, 0u32);
        for s in states {
            p.add(s.personal);
            i.add(s.signal.intensity);
            emitting += s.emitting as u32;
            altruists += (s.activity == altruist_model::Activity::Altruism) as u32;
            n += 1;
        }
        let n = n.max(1) as f64;
        SwarmMetrics {
            step,
            overlaps,
            mean_personal: p.value() / n,
            mean_interactive: i.value() / n,
            emitting,
            altruists,
        }
    }
}
