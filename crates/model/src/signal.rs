//! The broadcast signal: intensity `I`, its variation `ΔI` over `T`, and the sign `S` (§2.2).

use serde::{Deserialize, Serialize};

/// §2.2: `S(x(t)) = Sign(x(t))` if `x(t) ≠ 0`, else `Sign(x(t − T))` "to ensure continuity".
/// `previous` is the value this function returned at `t − T` (0 before any variation).
pub fn sign_of_variation(variation: f32, previous: f32) -> f32 {
    if variation > 0.0 {
        1.0
    } else if variation < 0.0 {
        -1.0
    } else {
        previous
    }
}

/// What a robot's broadcast carries at one step: `I(t)`, `ΔI(t)_T = I(t) − I(t − T)` and `S(ΔI)`.
/// With `T = 1` iteration (reading), one update per step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Signal {
    /// `I(t)`, in `[-1, 1]`.
    pub intensity: f32,
    /// `ΔI(t)_T`.
    pub variation: f32,
    /// `S(ΔI(t)_T)`: +1 attractive, −1 repulsive, 0 before the first variation.
    pub sign: f32,
}

impl Signal {
    /// The signal one period later, when `I` has become `intensity`.
    #[inline]
    pub fn advance(self, intensity: f32) -> Signal {
        let variation = intensity - self.intensity;
        Signal { intensity, variation, sign: sign_of_variation(variation, self.sign) }
    }

    /// An attractive call: `S(ΔI) > 0` (§2.2, `ΔI↗`).
    pub fn is_attractive(&self) -> bool {
        self.sign > 0.0
    }

    /// A repulsive signal: `S(ΔI) < 0` (§2.2, `ΔI↘`; Algorithm 1 line 7's set `R`).
    pub fn is_repulsive(&self) -> bool {
        self.sign < 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_keeps_previous_at_zero_variation() {
        assert_eq!(sign_of_variation(0.3, -1.0), 1.0);
        assert_eq!(sign_of_variation(-0.3, 1.0), -1.0);
        assert_eq!(sign_of_variation(0.0, -1.0), -1.0);
        assert_eq!(sign_of_variation(0.0, 1.0), 1.0);
        assert_eq!(sign_of_variation(0.0, 0.0), 0.0);
    }

    #[test]
    fn advance_computes_variation_and_sign() {
        let s = Signal::default().advance(0.2);
        assert_eq!(s, Signal { intensity: 0.2, variation: 0.2, sign: 1.0 });
        let s = s.advance(0.2);
        assert_eq!(s.variation, 0.0);
        assert_eq!(s.sign, 1.0, "continuity keeps the rising sign");
        let s = s.advance(-0.1);
        assert!(s.is_repulsive());
    }
}
