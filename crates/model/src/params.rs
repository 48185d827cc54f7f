//! The model's parameters: plain data, validated once where they enter.

use alloc::string::String;

use serde::{Deserialize, Serialize};

/// A parameter outside the range the model is defined on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamError {
    /// `name` holds `value`, which is outside `allowed`.
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// Dotted name of the field, as in a scenario file.
        name: String,
        /// The rejected value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
}

impl ParamError {
    /// The error for field `name` with `value` outside `allowed`.
    pub fn out_of_range(name: impl Into<String>, value: f64, allowed: &'static str) -> Self {
        ParamError::OutOfRange { name: name.into(), value, allowed }
    }
}

/// Checks `lo <= value <= hi` (and finiteness) for field `name`.
pub fn check_range(name: &str, value: f32, lo: f32, hi: f32, allowed: &'static str) -> Result<(), ParamError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ParamError::out_of_range(name, value as f64, allowed))
    }
}

/// Checks `value > 0` (and finiteness) for field `name`.
pub fn check_positive(name: &str, value: f32) -> Result<(), ParamError> {
    if value.is_finite() && value > 0.0 { Ok(()) } else { Err(ParamError::out_of_range(name, value as f64, "> 0")) }
}

/// Gains and rates of the satisfaction–altruism model (paper §2–§4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelParams {
    /// Altruistic factor `α` in `[0, 1]` (§2.1, Algorithm 1 line 6). (default: 0.7)
    pub alpha: f32,
    /// Gain `k` of the altruism vector, eq. 1. (default: 2.0)
    pub k_altruism: f32,
    /// Rate `K` of the personal-satisfaction relaxation, in `(0, 1)` (§4.1). (default: 0.2)
    pub k_personal: f32,
    /// Rate `K'` of the interactive-satisfaction rise and fall, in `(0, 1)` (§4.1). (default: 0.2)
    pub k_interactive: f32,
    /// Rate at which a silent robot's `I` tends to 0, in `(0, 1]`: `I ← I·(1 − rate)` (§4.1, reading). (default: 0.2)
    pub k_interactive_relax: f32,
    /// Weight `γ1` of `V_goal`, Algorithm 1 line 9. (default: 1.0)
    pub gamma_goal: f32,
    /// Weight `γ2` of `V_obs`, Algorithm 1 line 9. (default: 1.0)
    pub gamma_obstacle: f32,
    /// Weight `γ3` of `V_alt`, Algorithm 1 line 9. (default: 1.0)
    pub gamma_altruism: f32,
    /// `|V_alt|` is capped at this fraction of `|V_goal|` ("in practice `V_alt` is shorter than
    /// `V_goal`", §3.2). (default: 0.8)
    pub altruism_cap: f32,
    /// Distance below which eq. 1 treats `‖AB‖` as this value, so the field stays finite. (default: 0.5)
    pub min_signal_distance: f32,
    /// Inside this distance of an obstacle `V_obs` acts (line 8). (default: 1.0)
    pub obstacle_safety_distance: f32,
    /// Gain of the push away from an obstacle inside the safety distance (line 8, reading). (default: 0.3)
    pub obstacle_push: f32,
    /// When line 8's push acts: [`Push::Sliding`], while the robot slides (its drive points into
    /// the obstacle), or [`Push::Always`], at every step inside the safety distance. (default: "sliding")
    pub push: Push,
    /// §2.3: a robot that follows a rising call relays it, emitting `I = I_p/2`; `false` makes
    /// followers silent (for the recruitment study). (default: true)
    pub relay_calls: bool,
    /// Line 4's test: [`Line4::Sign`], as printed, compares the signs of the followed signal's
    /// variation `ΔI_c` at `t` and `t − T` (a zero variation has sign 0 and matches nothing);
    /// [`Line4::Continuity`] compares `S`, the sign with eq. 1's continuity rule. (default: "sign")
    pub line4: Line4,
    /// Option for line 4: an altruistic task whose move was blocked last step ends and is selected
    /// anew (lines 5–6 may choose it again); `false` is line 4 as printed. (default: false)
    pub trap_rule: bool,
    /// Eq. 1 as the goal of an altruistic robot: [`Eq1::Velocity`], the vector itself with its gain
    /// `k` ("defines a force field", "generates a component of its velocity vector"), or
    /// [`Eq1::Direction`], its direction at the task's full speed. (default: "velocity")
    pub eq1: Eq1,
    /// Option for line 8: when the tangential part of the goal is below half its length, slide on
    /// the kept side at the full requested speed; `false` is the plain projection of Zeghal & Ferber
    /// (the normal component cancelled, nothing added). (default: false)
    pub slide_boost: bool,
    /// Line 5's `Max(|I_1|, |I_2|, …)` when several signals are equally strong:
    /// [`Ties::Random`] picks one at random (from the generator passed to the caller),
    /// [`Ties::LowestId`] the lowest emitter id. (default: "random")
    pub ties: Ties,
    /// Reading of §4.1 "no interaction": `false`, a robot whose `I` relaxes toward 0 is silent;
    /// `true`, it keeps emitting the relaxing `I` while it is not 0. (default: false)
    pub emit_relaxing: bool,
}

/// When line 8's push away from an obstacle acts (see [`ModelParams::push`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Push {
    /// While the robot slides: its drive points into the obstacle (Fig. 3a's situation).
    Sliding,
    /// At every step inside the safety distance, whatever the drive.
    Always,
}

/// Line 4's comparison (see [`ModelParams::line4`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Line4 {
    /// `sign(ΔI_c(t)) = sign(ΔI_c(t − T))`, as printed: a zero variation matches nothing.
    Sign,
    /// `S(ΔI_c(t)) = S(ΔI_c(t − T))`, with `S`'s continuity rule: a zero variation keeps the last sign.
    Continuity,
}

/// What eq. 1 gives an altruistic robot as `V_goal` (see [`ModelParams::eq1`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Eq1 {
    /// The vector `k·S·|I|/‖AB‖²·BA` itself: a velocity of magnitude `k|I|/‖AB‖`.
    Velocity,
    /// Its direction, at the task's full speed (a unit goal vector).
    Direction,
}

/// How line 5 chooses among equally strong signals (see [`ModelParams::ties`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Ties {
    /// At random: a seeded key per emitter, drawn by the perceiver from its generator.
    Random,
    /// The lowest emitter id.
    LowestId,
}

impl Default for ModelParams {
    fn default() -> Self {
        ModelParams {
            alpha: 0.7,
            k_altruism: 2.0,
            k_personal: 0.2,
            k_interactive: 0.2,
            k_interactive_relax: 0.2,
            gamma_goal: 1.0,
            gamma_obstacle: 1.0,
            gamma_altruism: 1.0,
            altruism_cap: 0.8,
            min_signal_distance: 0.5,
            obstacle_safety_distance: 1.0,
            obstacle_push: 0.3,
            push: Push::Sliding,
            relay_calls: true,
            line4: Line4::Sign,
            trap_rule: false,
            eq1: Eq1::Velocity,
            slide_boost: false,
            ties: Ties::Random,
            emit_relaxing: false,
        }
    }
}

impl ModelParams {
    /// Checks every field against the range the model is defined on.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_range("model.alpha", self.alpha, 0.0, 1.0, "0 ≤ alpha ≤ 1")?;
        check_range("model.k_altruism", self.k_altruism, 0.0, f32::MAX, "≥ 0")?;
        check_range("model.k_personal", self.k_personal, f32::MIN_POSITIVE, 0.999_999, "0 < k_personal < 1")?;
        check_range("model.k_interactive", self.k_interactive, f32::MIN_POSITIVE, 0.999_999, "0 < k_interactive < 1")?;
        check_range(
            "model.k_interactive_relax",
            self.k_interactive_relax,
            f32::MIN_POSITIVE,
            1.0,
            "0 < k_interactive_relax ≤ 1",
        )?;
        check_range("model.gamma_goal", self.gamma_goal, 0.0, f32::MAX, "≥ 0")?;
        check_range("model.gamma_obstacle", self.gamma_obstacle, 0.0, f32::MAX, "≥ 0")?;
        check_range("model.gamma_altruism", self.gamma_altruism, 0.0, f32::MAX, "≥ 0")?;
        check_range("model.altruism_cap", self.altruism_cap, 0.0, f32::MAX, "≥ 0")?;
        check_positive("model.min_signal_distance", self.min_signal_distance)?;
        check_positive("model.obstacle_safety_distance", self.obstacle_safety_distance)?;
        check_range("model.obstacle_push", self.obstacle_push, 0.0, f32::MAX, "≥ 0")?;
        Ok(())
    }
}

/// Which mechanisms of the architecture a robot uses. The corridor study's four robot types
/// (§4.2) switch them on cumulatively.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Features {
    /// Slide along obstacles with `V_obs` (Algorithm 1 line 8). (default: true)
    pub sliding: bool,
    /// Emit the interactive-satisfaction signal `I` at all (§2.1). (default: true)
    pub signals: bool,
    /// Take the altruism vector as goal behaviour (Algorithm 1 lines 4–6). (default: true)
    pub altruism_goal: bool,
    /// Add the repulsive signals to the motion, `V_alt` (Algorithm 1 line 7). (default: true)
    pub repulsion: bool,
}

impl Default for Features {
    fn default() -> Self {
        Features { sliding: true, signals: true, altruism_goal: true, repulsion: true }
    }
}

#[cfg(test)]
mod tests {
    use std::string::ToString;

    use super::*;

    #[test]
    fn defaults_validate_and_alpha_out_of_range_is_named() {
        assert!(ModelParams::default().validate().is_ok());
        let bad = ModelParams { alpha: 1.5, ..ModelParams::default() };
        let err = bad.validate().unwrap_err().to_string();
        assert_eq!(err, "model.alpha = 1.5 is out of range: allowed 0 ≤ alpha ≤ 1");
        let nan = ModelParams { k_altruism: f32::NAN, ..ModelParams::default() };
        assert!(nan.validate().is_err());
    }
}
