//! The network the signals travel over: the paper's robots hear every signal within range, at
//! once and without loss (§2.1, "broadcast within a bounded distance"); a real network loses and
//! delays messages. These keys make loss and delay variables of an experiment (`altruist
//! experiment network`). Not part of the paper's model: the defaults are its ideal network.

use altruist_model::ParamError;
use altruist_model::params::check_range;
use serde::{Deserialize, Serialize};

/// Most steps a signal may take to arrive ([`NetworkParams::delay`]): the simulation keeps this
/// many published states per robot.
pub const MAX_DELAY: u32 = 16;

/// Loss and delay of the robots' signals (`[network]`; not in the paper).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetworkParams {
    /// Probability that a robot does not hear one signal of a neighbour in range: each message
    /// (emitter, receiver, step of emission) is lost independently, by a seeded hash that draws
    /// from no robot's generator. (default: 0)
    pub loss: f32,
    /// Steps a signal takes to arrive: at step `t` a robot hears what its neighbours broadcast at
    /// `t − delay` (their `I`, `ΔI` and position then), if that position lies within its signal
    /// range; in the first `delay` steps nothing has arrived. (default: 0)
    pub delay: u32,
}

impl Default for NetworkParams {
    fn default() -> Self {
        NetworkParams { loss: 0.0, delay: 0 }
    }
}

impl NetworkParams {
    /// The paper's network: nothing lost, nothing late.
    pub fn is_ideal(&self) -> bool {
        self.loss == 0.0 && self.delay == 0
    }

    /// Checks each value against its range.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_range("network.loss", self.loss, 0.0, 1.0, "0 ≤ value ≤ 1")?;
        if self.delay > MAX_DELAY {
            return Err(ParamError::out_of_range("network.delay", self.delay as f64, "0 ≤ value ≤ 16 (steps)"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_network_is_the_papers_ideal_one() {
        assert!(NetworkParams::default().is_ideal());
        assert!(!NetworkParams { loss: 0.1, delay: 0 }.is_ideal());
        assert!(!NetworkParams { loss: 0.0, delay: 1 }.is_ideal());
    }

    #[test]
    fn loss_and_delay_out_of_range_are_refused() {
        assert!(NetworkParams { loss: 1.0, delay: MAX_DELAY }.validate().is_ok());
        assert!(NetworkParams { loss: 1.01, delay: 0 }.validate().is_err());
        assert!(NetworkParams { loss: f32::NAN, delay: 0 }.validate().is_err());
        assert!(NetworkParams { loss: -0.1, delay: 0 }.validate().is_err());
        assert!(NetworkParams { loss: 0.0, delay: MAX_DELAY + 1 }.validate().is_err());
    }
}
