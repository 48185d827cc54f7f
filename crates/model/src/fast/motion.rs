//! Algorithm 1's lines 7–9 for eight robots at once, where they read nothing of a robot but its
//! goal: line 9 ([`crate::combine`]) in lanes, to the bit.

use super::lanes::{Lane, Vec2Lanes};
use crate::params::ModelParams;

/// [`crate::combine`] in lanes: each component as `γ1·goal + γ2·obs + γ3·alt`, added left to
/// right.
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

/// [`crate::motion()`]'s `V` for eight robots at once when lines 7 and 8 are off
/// ([`crate::lines_7_and_8_off`]): line 9 with `V_obs = V_alt = 0`.
#[inline(always)]
pub fn velocity_of_goal_lanes<L: Lane>(params: &ModelParams, goal: Vec2Lanes<L>) -> Vec2Lanes<L> {
    combine_lanes(params, goal, Vec2Lanes::zero(), Vec2Lanes::zero())
}

#[cfg(test)]
mod tests {
    use glam::Vec2;

    use super::*;
    use crate::fast::lanes::f32x8;
    use crate::params::Features;
    use crate::{combine, lines_7_and_8_off, motion, motion_of_goal};

    #[test]
    fn the_combination_in_lanes_gives_each_robot_its_own_to_the_bit() {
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
        let (g1, g2, g3) = (p.gamma_goal, p.gamma_obstacle, p.gamma_altruism);
        assert_eq!(got.lane(0).x, g1 * 0.3 + g2 * 0.0 + g3 * -0.7);
        // A goal of −0 with the other vectors +0: −0·0.8 + (−0) + 0 = +0.
        assert_eq!(got.lane(1).x.to_bits(), 0.0f32.to_bits());
    }

    #[test]
    fn with_lines_7_and_8_off_the_motion_is_line_9_of_the_goal_in_lanes_too() {
        let p = ModelParams { gamma_goal: 0.9, gamma_obstacle: -0.5, gamma_altruism: 0.3, ..ModelParams::default() };
        let gx = [0.3f32, -0.0, 1.0, -2.5, 7.0, 0.0, -1e20, 0.125];
        let gy = [-0.7f32, 0.0, 0.0, -0.0, 1e-3, -0.0, 4.0, 5.5];
        let lanes = velocity_of_goal_lanes(&p, Vec2Lanes::new(f32x8::from(gx), f32x8::from(gy)));
        let mut off = 0;
        for (sliding, signals, repulsion, altruism_goal) in
            (0..16).map(|b| (b & 1 != 0, b & 2 != 0, b & 4 != 0, b & 8 != 0))
        {
            let f = Features { sliding, signals, altruism_goal, repulsion };
            assert_eq!(lines_7_and_8_off(&f), !(sliding || (signals && repulsion)), "{f:?}");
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
}
