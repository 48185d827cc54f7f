//! Algorithm 1 line 8: sliding along obstacles (Fig. 3a, after Zeghal 1998).
//!
//! The paper cites the technique without giving it. Reading: when `V_goal` points into an obstacle
//! closer than the safety distance, `V_obs` cancels the component of `γ1·V_goal` along the
//! obstacle's normal, so that the robot slides along the tangent (the plain projection of the
//! sliding field in Zeghal 1998); it adds a small push away from the obstacle that grows as the
//! robot gets closer, while it slides (`model.push`; the push at every step near an obstacle is an
//! option). An option (`model.slide_boost`, off by default) goes beyond the projection:
//! when the tangential part is below half the requested speed, it slides on the side it chose
//! (kept until the obstacle is passed) at the full requested speed.

use glam::Vec2;

use crate::params::{ModelParams, Push};

/// The robot's memory of which way it slides: +1 to the left of the normal, −1 to the right,
/// 0 while no obstacle is near.
pub type SlideSide = i8;

/// Line 8's parameters, read once from [`ModelParams`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlideParams {
    /// Inside this distance of an obstacle `V_obs` acts (`model.obstacle_safety_distance`).
    pub safety_distance: f32,
    /// Gain of the push away from the obstacle (`model.obstacle_push`).
    pub push: f32,
    /// When the push acts (`model.push`).
    pub push_rule: Push,
    /// `γ2`, so that `γ1·V_goal + γ2·V_obs` has no component into the obstacle.
    pub gamma_obstacle: f32,
    /// `model.slide_boost`: slide at full speed on the kept side when the tangential part is small.
    pub boost: bool,
}

impl SlideParams {
    /// Line 8's parameters of `params`.
    #[inline]
    pub fn of(params: &ModelParams) -> SlideParams {
        SlideParams {
            safety_distance: params.obstacle_safety_distance,
            push: params.obstacle_push,
            push_rule: params.push,
            gamma_obstacle: params.gamma_obstacle,
            boost: params.slide_boost,
        }
    }
}

/// Line 8: `V_obs` for a robot whose weighted goal is `weighted_goal = γ1·V_goal`, given the vector
/// `to_obstacle` from the robot to the nearest obstacle point (if any is within the safety
/// distance), and the side it slid on last step.
///
/// Without the boost `V_obs` is the plain projection plus the push (while sliding, or at every step
/// near the obstacle under [`Push::Always`]).
///
/// Returns `V_obs`, the side to remember for the next step, and whether the robot slides (its
/// drive points into the obstacle, whose normal part `V_obs` cancels).
pub fn sliding_vector(
    weighted_goal: Vec2,
    to_obstacle: Option<Vec2>,
    p: &SlideParams,
    side: SlideSide,
) -> (Vec2, SlideSide, bool) {
    let Some(to_obstacle) = to_obstacle else {
        return (Vec2::ZERO, 0, false);
    };
    let distance = to_obstacle.length();
    if distance >= p.safety_distance || distance <= f32::EPSILON || p.gamma_obstacle <= 0.0 {
        return (Vec2::ZERO, if distance >= p.safety_distance { 0 } else { side }, false);
    }
    // Unit normal pointing from the obstacle to the robot.
    let normal = -to_obstacle / distance;
    let into = weighted_goal.dot(normal);
    let mut correction = Vec2::ZERO;
    let mut side = side;
    let sliding = into < 0.0;
    if sliding {
        // Cancel the normal component of the goal...
        correction -= normal * into;
        let tangent = normal.perp();
        let along = weighted_goal.dot(tangent);
        if side == 0 {
            side = if along >= 0.0 { 1 } else { -1 };
        }
        // ...and, when what is left would barely move the robot, slide on the side kept so far,
        // at the speed the goal asked for.
        let wanted = weighted_goal.length();
        if p.boost && along.abs() < 0.5 * wanted {
            correction += tangent * (side as f32 * wanted - along);
        }
    }
    // The push away from the obstacle, growing as it gets closer.
    if sliding || p.push_rule == Push::Always {
        correction += normal * p.push * (1.0 - distance / p.safety_distance);
    }
    (correction / p.gamma_obstacle, side, sliding)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `sliding_vector` with the safety distance, push gain, `γ2` and boost given, the push
    /// while sliding.
    fn slide(
        goal: Vec2,
        to: Option<Vec2>,
        safety: f32,
        push: f32,
        gamma: f32,
        side: SlideSide,
        boost: bool,
    ) -> (Vec2, SlideSide) {
        let p = SlideParams { safety_distance: safety, push, push_rule: Push::Sliding, gamma_obstacle: gamma, boost };
        let (v_obs, side, sliding) = sliding_vector(goal, to, &p, side);
        // Sliding is "the drive points into the obstacle within the safety distance".
        let into = to.is_some_and(|o| o.length() < safety && o.length() > f32::EPSILON && goal.dot(o) > 0.0);
        assert_eq!(sliding, into && gamma > 0.0, "goal {goal}, to {to:?}");
        (v_obs, side)
    }

    #[test]
    fn no_obstacle_no_correction() {
        assert_eq!(slide(Vec2::X, None, 1.0, 0.3, 1.0, 1, true), (Vec2::ZERO, 0));
        assert_eq!(slide(Vec2::X, Some(Vec2::new(2.0, 0.0)), 1.0, 0.3, 1.0, 1, false), (Vec2::ZERO, 0));
    }

    #[test]
    fn oblique_goal_into_wall_slides_along_tangent() {
        // Wall to the east at distance 0.5; goal (1, 1)/√2 heads into it.
        let goal = Vec2::new(1.0, 1.0).normalize();
        let (v_obs, side) = slide(goal, Some(Vec2::new(0.5, 0.0)), 1.0, 0.0, 1.0, 0, false);
        let total = goal + v_obs;
        assert!(total.x.abs() < 1e-6, "no component into the wall: {total}");
        assert!((total.y - goal.y).abs() < 1e-6, "tangent part kept");
        assert_eq!(side, -1, "sliding toward +y is the right-hand side of the normal (−1, 0)");
    }

    #[test]
    fn plain_projection_keeps_only_the_tangential_part() {
        // Wall to the east at 0.5, goal (0.9, 0.1) (length √0.82 ≈ 0.906): the projection leaves
        // (0, 0.1), however small, and adds nothing along the tangent.
        let goal = Vec2::new(0.9, 0.1);
        let (v_obs, side) = slide(goal, Some(Vec2::new(0.5, 0.0)), 1.0, 0.0, 1.0, 0, false);
        assert!((v_obs - Vec2::new(-0.9, 0.0)).length() < 1e-6, "{v_obs}");
        assert!((goal + v_obs - Vec2::new(0.0, 0.1)).length() < 1e-6);
        assert_eq!(side, -1);
        // Head on, the plain projection stops the robot (plus the push, here 0.4·(1 − 0.5) = 0.2).
        let (v_obs, _) = slide(Vec2::X, Some(Vec2::new(0.5, 0.0)), 1.0, 0.4, 1.0, 1, false);
        assert!((Vec2::X + v_obs - Vec2::new(-0.2, 0.0)).length() < 1e-6);
        // The boost option slides the oblique goal at full speed on the side chosen, −1:
        // tangent (0, −1)·(−1)·0.906 = (0, 0.906).
        let (v_obs, _) = slide(goal, Some(Vec2::new(0.5, 0.0)), 1.0, 0.0, 1.0, 0, true);
        assert!((goal + v_obs - Vec2::new(0.0, goal.length())).length() < 1e-6, "{}", goal + v_obs);
    }

    #[test]
    fn head_on_goal_slides_on_the_kept_side_with_the_boost() {
        // Wall straight ahead (east): the goal has no tangent part, so the kept side decides.
        let goal = Vec2::X;
        let (v_obs, side) = slide(goal, Some(Vec2::new(0.5, 0.0)), 1.0, 0.0, 1.0, 1, true);
        let total = goal + v_obs;
        assert_eq!(side, 1);
        assert!(total.x.abs() < 1e-6);
        // normal = (−1, 0), tangent = normal.perp() = (0, −1); side +1 slides toward −y at speed 1.
        assert!((total.y + 1.0).abs() < 1e-6, "{total}");
    }

    #[test]
    fn a_goal_away_from_the_wall_gets_the_push_only_under_the_always_rule() {
        let to = Some(Vec2::new(0.5, 0.0));
        // Moving away (or along) is not sliding: no V_obs under the default rule.
        assert_eq!(slide(-Vec2::X, to, 1.0, 0.4, 1.0, 0, false), (Vec2::ZERO, 0));
        assert_eq!(slide(Vec2::Y, to, 1.0, 0.4, 1.0, 0, false).0, Vec2::ZERO);
        // Push::Always: 0.4·(1 − 0.5) = 0.2 along the normal (−1, 0), sliding or not.
        let p =
            SlideParams { safety_distance: 1.0, push: 0.4, push_rule: Push::Always, gamma_obstacle: 1.0, boost: false };
        let (v_obs, _, sliding) = sliding_vector(-Vec2::X, to, &p, 0);
        assert!((v_obs - Vec2::new(-0.2, 0.0)).length() < 1e-6 && !sliding);
        let (v_obs, _, sliding) = sliding_vector(Vec2::Y, to, &p, 0);
        assert!((v_obs - Vec2::new(-0.2, 0.0)).length() < 1e-6 && !sliding);
    }
}
