//! Algorithm 1, lines 7–9: the motion vector of a moving action.

use glam::Vec2;

use crate::params::{Features, ModelParams};
use crate::sliding::{SlideParams, SlideSide, sliding_vector};

/// "In practice, this vector `V_alt` is shorter than `V_goal`" (§3.2): `V_alt` scaled down, if
/// needed, to `cap·|V_goal|`.
pub fn cap_altruism(v_alt: Vec2, v_goal: Vec2, cap: f32) -> Vec2 {
    v_alt.clamp_length_max(cap * v_goal.length())
}

/// Line 9: `V = γ1·V_goal + γ2·V_obs + γ3·V_alt` (eight robots at once:
/// [`crate::fast::motion::combine_lanes`]).
pub fn combine(params: &ModelParams, v_goal: Vec2, v_obs: Vec2, v_alt: Vec2) -> Vec2 {
    params.gamma_goal * v_goal + params.gamma_obstacle * v_obs + params.gamma_altruism * v_alt
}

/// The three vectors of a moving action and their combination.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// `V_goal` (lines 1–6).
    pub goal: Vec2,
    /// `V_obs` (line 8).
    pub obstacle: Vec2,
    /// `V_alt` (line 7), already capped.
    pub altruism: Vec2,
    /// `V` (line 9).
    pub velocity: Vec2,
    /// The sliding side to remember.
    pub side: SlideSide,
    /// Line 8 slid the robot: its drive pointed into an obstacle within the safety distance.
    pub slid: bool,
}

/// Whether line 7 runs: the altruism vector of the repulsive signals, which needs both.
#[inline(always)]
fn line_7_on(features: &Features) -> bool {
    features.repulsion && features.signals
}

/// Whether lines 7 and 8 are both off: [`motion`] then gives `V_alt = V_obs = 0` and `V` from
/// line 9 alone, a function of the goal
/// ([`crate::fast::motion::velocity_of_goal_lanes`]).
#[inline(always)]
pub fn lines_7_and_8_off(features: &Features) -> bool {
    !line_7_on(features) && !features.sliding
}

/// The [`Motion`] that [`motion`] gives a goal when lines 7 and 8 are off, its `V` computed
/// (by [`crate::fast::motion::velocity_of_goal_lanes`]).
#[inline(always)]
pub fn motion_of_goal(goal: Vec2, velocity: Vec2) -> Motion {
    Motion { goal, obstacle: Vec2::ZERO, altruism: Vec2::ZERO, velocity, side: 0, slid: false }
}

/// Lines 7–9 for a moving action: `repulsion` is eq. 2 over the repulsive signals (from
/// [`crate::SignalSummary::repulsion`]), `to_obstacle` the vector to the nearest obstacle point
/// within the safety distance. Features switch lines 7 and 8 off.
#[inline(always)]
pub fn motion(
    params: &ModelParams,
    features: &Features,
    goal: Vec2,
    repulsion: Vec2,
    to_obstacle: Option<Vec2>,
    side: SlideSide,
) -> Motion {
    // Line 7.
    let altruism = if line_7_on(features) { cap_altruism(repulsion, goal, params.altruism_cap) } else { Vec2::ZERO };
    // Line 8: the sliding acts on the goal with the signal drive added, so that neither pushes the
    // robot into the obstacle.
    let (obstacle, side, slid) = if features.sliding {
        let drive = params.gamma_goal * goal + params.gamma_altruism * altruism;
        sliding_vector(drive, to_obstacle, &SlideParams::of(params), side)
    } else {
        (Vec2::ZERO, 0, false)
    };
    // Line 9.
    let velocity = combine(params, goal, obstacle, altruism);
    Motion { goal, obstacle, altruism, velocity, side, slid }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combination_is_weighted_sum() {
        let p = ModelParams { gamma_goal: 2.0, gamma_obstacle: 0.5, gamma_altruism: 0.25, ..ModelParams::default() };
        let v = combine(&p, Vec2::X, Vec2::Y, Vec2::new(4.0, 4.0));
        // 2·(1,0) + 0.5·(0,1) + 0.25·(4,4) = (3, 1.5)
        assert!((v - Vec2::new(3.0, 1.5)).length() < 1e-6);
    }

    #[test]
    fn v_alt_is_shorter_than_v_goal() {
        let capped = cap_altruism(Vec2::new(10.0, 0.0), Vec2::new(0.0, 2.0), 0.8);
        assert!((capped - Vec2::new(1.6, 0.0)).length() < 1e-6);
        let small = cap_altruism(Vec2::new(0.1, 0.0), Vec2::new(0.0, 2.0), 0.8);
        assert_eq!(small, Vec2::new(0.1, 0.0));
    }

    #[test]
    fn features_switch_lines_7_and_8_off() {
        let p = ModelParams::default();
        let none = Features { sliding: false, signals: false, altruism_goal: false, repulsion: false };
        let m = motion(&p, &none, Vec2::X, Vec2::new(0.0, 5.0), Some(Vec2::new(0.5, 0.0)), 0);
        assert_eq!(m.velocity, Vec2::X);
        let all = Features::default();
        let m = motion(&p, &all, Vec2::X, Vec2::new(0.0, 0.5), None, 0);
        assert_eq!(m.altruism, Vec2::new(0.0, 0.5));
        assert_eq!(m.velocity, Vec2::new(1.0, 0.5));
    }
}
