//! Algorithm 1, lines 7–9: the motion vector of a moving action.

use glam::Vec2;

use crate::fast::lanes::{Lane, Vec2Lanes};
use crate::params::{Features, ModelParams};
use crate::sliding::{SlideParams, SlideSide, sliding_vector};

/// "In practice, this vector `V_alt` is shorter than `V_goal`" (§3.2): `V_alt` scaled down, if
/// needed, to `cap·|V_goal|`.
pub fn cap_altruism(v_alt: Vec2, v_goal: Vec2, cap: f32) -> Vec2 {
    v_alt.clamp_length_max(cap * v_goal.length())
}

/// Line 9: `V = γ1·V_goal + γ2·V_obs + γ3·V_alt`.
#[inline(always)]
pub fn combine(params: &ModelParams, v_goal: Vec2, v_obs: Vec2, v_alt: Vec2) -> Vec2 {
    combine_lanes::<f32>(params, v_goal.into(), v_obs.into(), v_alt.into()).into()
}

/// Line 9 in lanes ([`combine`] for one robot): each component as `γ1·goal + γ2·obs + γ3·alt`,
/// added left to right.
#[inline(always)]
pub fn combine_lanes<L: Lane>(
    params: &ModelParams,
    v_goal: Vec2Lanes<L>,
    v_obs: Vec2Lanes<L>,
    v_alt: Vec2Lanes<L>,
) -> Vec2Lanes<L> {
    let (g1, g2, g3) = (L::splat(params.gamma_goal), L::splat(params.gamma_obstacle), L::splat(params.gamma_altruism));
    Vec2Lanes::new(g1 * v_goal.x + g2 * v_obs.x + g3 * v_alt.x, g1 * v_goal.y + g2 * v_obs.y + g3 * v_alt.y)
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
/// line 9 alone, a function of the goal ([`velocity_of_goal_lanes`]).
#[inline(always)]
pub fn lines_7_and_8_off(features: &Features) -> bool {
    !line_7_on(features) && !features.sliding
}

/// [`motion`]'s `V` for eight robots at once when lines 7 and 8 are off
/// ([`lines_7_and_8_off`]): line 9 with `V_obs = V_alt = 0`.
#[inline(always)]
pub fn velocity_of_goal_lanes<L: Lane>(params: &ModelParams, goal: Vec2Lanes<L>) -> Vec2Lanes<L> {
    combine_lanes(params, goal, Vec2Lanes::zero(), Vec2Lanes::zero())
}

/// The [`Motion`] that [`motion`] gives a goal when lines 7 and 8 are off, its `V` computed
/// (by [`velocity_of_goal_lanes`]).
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
    fn the_combination_in_lanes_gives_each_robot_its_own_to_the_bit() {
        use crate::fast::lanes::f32x8;
        let p = ModelParams { gamma_goal: 0.8, gamma_obstacle: -1.0, gamma_altruism: 0.7, ..ModelParams::default() };
        let goal = [0.3f32, -0.0, 1e-30, -2.5, 7.0, 0.0, -1e20, 0.125];
        let obs = [0.0f32, 0.0, -3.0, 0.1, -0.0, 0.0, 4.0, 1.0 / 3.0];
        let alt = [-0.7f32, 0.0, 2.0, -0.0, 0.0, -0.0, 1e-3, 5.5];
        let lanes = |v: [f32; 8]| Vec2Lanes::new(f32x8::from(v), f32x8::from(v.map(|x| -2.0 * x)));
        let got = combine_lanes(&p, lanes(goal), lanes(obs), lanes(alt));
        for l in 0..8 {
            let v = |a: [f32; 8]| Vec2::new(a[l], -2.0 * a[l]);
            let want = combine(&p, v(goal), v(obs), v(alt));
            assert_eq!(got.lane(l).x.to_bits(), want.x.to_bits(), "lane {l}");
            assert_eq!(got.lane(l).y.to_bits(), want.y.to_bits(), "lane {l}");
        }
        // By hand, lane 0: 0.8·0.3 + (−1)·0 + 0.7·(−0.7) = 0.24 − 0.49.
        assert_eq!(got.lane(0).x, 0.8f32 * 0.3 + -1.0f32 * 0.0 + 0.7f32 * -0.7);
        // A goal of −0 with the other vectors +0: −0·0.8 + (−0) + 0 = +0.
        assert_eq!(got.lane(1).x.to_bits(), 0.0f32.to_bits());
    }

    #[test]
    fn with_lines_7_and_8_off_the_motion_is_line_9_of_the_goal_in_lanes_too() {
        use crate::fast::lanes::f32x8;
        let p = ModelParams { gamma_goal: 0.9, gamma_obstacle: -0.5, gamma_altruism: 0.3, ..ModelParams::default() };
        let gx = [0.3f32, -0.0, 1.0, -2.5, 7.0, 0.0, -1e20, 0.125];
        let gy = [-0.7f32, 0.0, 0.0, -0.0, 1e-3, -0.0, 4.0, 5.5];
        let lanes = velocity_of_goal_lanes(&p, Vec2Lanes::new(f32x8::from(gx), f32x8::from(gy)));
        let mut off = 0;
        for (sliding, signals, repulsion, altruism_goal) in
            (0..16).map(|b| (b & 1 != 0, b & 2 != 0, b & 4 != 0, b & 8 != 0))
        {
            let f = Features { sliding, signals, altruism_goal, repulsion };
            assert_eq!(lines_7_and_8_off(&f), !sliding && !(signals && repulsion), "{f:?}");
            if !lines_7_and_8_off(&f) {
                continue;
            }
            off += 1;
            for l in 0..8 {
                let goal = Vec2::new(gx[l], gy[l]);
                // Signals and an obstacle that lines 7 and 8 would read, were they on.
                let m = motion(&p, &f, goal, Vec2::new(0.4, -0.2), Some(Vec2::new(0.1, 0.0)), 1);
                let v = lanes.lane(l);
                assert_eq!(
                    (v.x.to_bits(), v.y.to_bits()),
                    (m.velocity.x.to_bits(), m.velocity.y.to_bits()),
                    "lane {l}"
                );
                assert_eq!(motion_of_goal(goal, v), m, "lane {l}, {f:?}");
            }
        }
        assert_eq!(off, 6, "sliding off, and signals or repulsion off");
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
