//! Personal, empathy and interactive satisfaction (§2.1, §4.1).
//!
//! `P` measures the progress of the robot's own task, `E` is the mean `P` of its acquaintances,
//! `Sat = (1 − α)·P + α·E`. `I` is the interactive satisfaction, the only thing a robot broadcasts.

use glam::Vec2;

/// §2.1: the instantaneous satisfaction `Sat = (1 − α)·P + α·E`.
pub fn satisfaction(alpha: f32, personal: f32, empathy: f32) -> f32 {
    (1.0 - alpha) * personal + alpha * empathy
}

/// §2.1: the empathy satisfaction `E`, the mean personal satisfaction of the acquaintances
/// (0 when there are none: nobody to feel for).
pub fn empathy(acquaintance_personal: impl IntoIterator<Item = f32>) -> f32 {
    let (sum, count) = acquaintance_personal.into_iter().fold((0.0f32, 0u32), |(s, n), p| (s + p, n + 1));
    if count == 0 { 0.0 } else { sum / count as f32 }
}

/// §4.1, moving tasks with a goal (move-to-base, move-to-mine, return-to-base):
/// `P = −1` if the robot could not move, else `cos(V_motion, V_goal)`.
pub fn personal_progress(moved: bool, motion: Vec2, goal: Vec2) -> f32 {
    if !moved {
        return -1.0;
    }
    let denom = motion.length() * goal.length();
    if denom <= f32::EPSILON {
        // A robot that moved with no goal direction has made no progress either way.
        return 0.0;
    }
    (motion.dot(goal) / denom).clamp(-1.0, 1.0)
}

/// §4.1, other tasks involving moves: `P ← P + K·(0.5 − P)` when the robot can move (P rises to
/// 0.5), else `P ← P − K·(1 + P)` (P falls to −1).
pub fn personal_relaxation(previous: f32, k: f32, moved: bool) -> f32 {
    if moved { previous + k * (0.5 - previous) } else { previous - k * (1.0 + previous) }
}

/// §4.1, load-container: `P = e(t)/r`, the real extraction rate over the robot's own rate.
pub fn personal_extraction(extracted: f32, rate: f32) -> f32 {
    if rate <= 0.0 { 0.0 } else { (extracted / rate).clamp(-1.0, 1.0) }
}

/// §4.1, other static actions in progress: `P = 1`.
pub const PERSONAL_STATIC: f32 = 1.0;

/// §4.1, at an exploitable mine: `I ← I + K'·(1 − I)` (I rises to 1: an attractive call).
pub fn interactive_rise(previous: f32, k: f32) -> f32 {
    previous + k * (1.0 - previous)
}

/// §4.1, hindered by robots, or the mine is empty or saturated: `I ← I − K'·(1 + I)`
/// (I falls to −1: a repulsive signal).
pub fn interactive_fall(previous: f32, k: f32) -> f32 {
    previous - k * (1.0 + previous)
}

/// §4.1 and §2.3, following an increasing call `I_p`: `I = I_p / 2` (the relay is weaker, so
/// recruitment dies out with distance).
pub fn interactive_relay(call: f32) -> f32 {
    call / 2.0
}

/// §4.1, no interaction: `I` is not emitted and tends to 0. The paper gives no rate; this reading
/// decays geometrically, `I ← I·(1 − rate)`.
pub fn interactive_relax(previous: f32, rate: f32) -> f32 {
    previous * (1.0 - rate)
}

/// What happened to a robot this step, as far as its interactive satisfaction is concerned (§4.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Interaction {
    /// Loading at a mine that serves it fully: `I` rises, emitted.
    AtExploitableMine,
    /// Hindered by other robots, or its mine is empty or saturated: `I` falls, emitted.
    Hindered,
    /// Following the increasing call `I_p` of another robot: `I = I_p/2`, emitted.
    Relaying(f32),
    /// None of these: `I` is not emitted and relaxes to 0.
    None,
}

/// §4.1: the new `I` and whether it is emitted this step. `emit_relaxing` is the reading that a
/// relaxing `I` is still emitted while it is not 0 (`ModelParams::emit_relaxing`).
#[inline]
pub fn interactive_update(
    previous: f32,
    interaction: Interaction,
    k: f32,
    relax_rate: f32,
    emit_relaxing: bool,
) -> (f32, bool) {
    let (value, emitted) = match interaction {
        Interaction::AtExploitableMine => (interactive_rise(previous, k), true),
        Interaction::Hindered => (interactive_fall(previous, k), true),
        Interaction::Relaying(call) => (interactive_relay(call), true),
        Interaction::None => (interactive_relax(previous, relax_rate), false),
    };
    let value = value.clamp(-1.0, 1.0);
    (value, emitted || (emit_relaxing && value != 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sat_mixes_personal_and_empathy_by_alpha() {
        // (1 - 0.7)·0.5 + 0.7·(-1) = 0.15 - 0.7 = -0.55
        assert!((satisfaction(0.7, 0.5, -1.0) - (-0.55)).abs() < 1e-6);
        assert_eq!(satisfaction(0.0, 0.25, 1.0), 0.25);
        assert_eq!(satisfaction(1.0, 0.25, 1.0), 1.0);
    }

    #[test]
    fn empathy_is_the_mean_and_zero_alone() {
        assert!((empathy([1.0, 0.0, -0.4]) - 0.2).abs() < 1e-6);
        assert_eq!(empathy([]), 0.0);
    }

    #[test]
    fn progress_is_cosine_or_minus_one() {
        assert_eq!(personal_progress(false, Vec2::X, Vec2::X), -1.0);
        assert!((personal_progress(true, Vec2::new(1.0, 1.0), Vec2::X) - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-6);
        assert!((personal_progress(true, Vec2::new(-2.0, 0.0), Vec2::X) + 1.0).abs() < 1e-6);
    }

    #[test]
    fn relaxation_goes_to_half_or_minus_one() {
        // 0 + 0.2·(0.5 − 0) = 0.1
        assert!((personal_relaxation(0.0, 0.2, true) - 0.1).abs() < 1e-6);
        // 0 − 0.2·(1 + 0) = −0.2
        assert!((personal_relaxation(0.0, 0.2, false) + 0.2).abs() < 1e-6);
        // fixed points
        assert!((personal_relaxation(0.5, 0.2, true) - 0.5).abs() < 1e-6);
        assert!((personal_relaxation(-1.0, 0.2, false) + 1.0).abs() < 1e-6);
    }

    #[test]
    fn extraction_is_rate_ratio() {
        assert!((personal_extraction(0.05, 0.1) - 0.5).abs() < 1e-6);
        assert_eq!(personal_extraction(0.1, 0.1), 1.0);
    }

    #[test]
    fn interactive_rules_by_hand() {
        // 0.5 + 0.2·(1 − 0.5) = 0.6
        assert!((interactive_rise(0.5, 0.2) - 0.6).abs() < 1e-6);
        // 0.5 − 0.2·(1 + 0.5) = 0.2
        assert!((interactive_fall(0.5, 0.2) - 0.2).abs() < 1e-6);
        assert_eq!(interactive_relay(0.8), 0.4);
        // 0.5·(1 − 0.2) = 0.4
        assert!((interactive_relax(0.5, 0.2) - 0.4).abs() < 1e-6);
        assert!(!interactive_update(0.5, Interaction::None, 0.2, 0.2, false).1);
        // The emit_relaxing reading: 0.5·(1 − 0.2) = 0.4, still emitted; a silent 0 stays silent.
        assert_eq!(interactive_update(0.5, Interaction::None, 0.2, 0.2, true), (0.4, true));
        assert!(!interactive_update(0.0, Interaction::None, 0.2, 0.2, true).1);
        assert_eq!(interactive_update(0.5, Interaction::Relaying(0.6), 0.2, 0.2, false), (0.3, true));
    }
}
