//! Algorithm 1 line 8: sliding along obstacles (Fig. 3a, after Zeghal 1998).
//!
//! The paper cites the technique without giving it. Reading: when `V_goal` points into an obstacle
//! closer than the safety distance, `V_obs` cancels the component of `γ1·V_goal` along the
//! obstacle's normal, so that the robot slides along the tangent; it adds a small push away from the
//! obstacle that grows as the robot gets closer; and it keeps the side it chose until the obstacle is
//! passed, so that a robot heading straight at a wall does not dither.

use glam::Vec2;

/// The robot's memory of which way it slides: +1 to the left of the normal, −1 to the right,
/// 0 while no obstacle is near.
pub type SlideSide = i8;

/// Line 8: `V_obs` for a robot whose weighted goal is `weighted_goal = γ1·V_goal`, given the vector
/// `to_obstacle` from the robot to the nearest obstacle point (if any is within `safety_distance`).
/// `gamma_obstacle` is `γ2`, so that `γ1·V_goal + γ2·V_obs` has no component into the obstacle.
///
/// Returns `V_obs` and the side to remember for the next step.
pub fn sliding_vector(
    weighted_goal: Vec2,
    to_obstacle: Option<Vec2>,
    safety_distance: f32,
    push: f32,
    gamma_obstacle: f32,
    side: SlideSide,
) -> (Vec2, SlideSide) {
    let Some(to_obstacle) = to_obstacle else {
        return (Vec2::ZERO, 0);
    };
    let distance = to_obstacle.length();
    if distance >= safety_distance || distance <= f32::EPSILON || gamma_obstacle <= 0.0 {
        return (Vec2::ZERO, if distance >= safety_distance { 0 } else { side });
    }
    // Unit normal pointing from the obstacle to the robot.
    let normal = -to_obstacle / distance;
    let into = weighted_goal.dot(normal);
    let mut correction = Vec2::ZERO;
    let mut side = side;
    if into < 0.0 {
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
        if along.abs() < 0.5 * wanted {
            correction += tangent * (side as f32 * wanted - along);
        }
    }
    // The push away from the obstacle, growing as it gets closer.
    correction += normal * push * (1.0 - distance / safety_distance);
    (correction / gamma_obstacle, side)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_obstacle_no_correction() {
        assert_eq!(sliding_vector(Vec2::X, None, 1.0, 0.3, 1.0, 1), (Vec2::ZERO, 0));
        assert_eq!(sliding_vector(Vec2::X, Some(Vec2::new(2.0, 0.0)), 1.0, 0.3, 1.0, 1), (Vec2::ZERO, 0));
    }

    #[test]
    fn oblique_goal_into_wall_slides_along_tangent() {
        // Wall to the east at distance 0.5; goal (1, 1)/√2 heads into it.
        let goal = Vec2::new(1.0, 1.0).normalize();
        let (v_obs, side) = sliding_vector(goal, Some(Vec2::new(0.5, 0.0)), 1.0, 0.0, 1.0, 0);
        let total = goal + v_obs;
        assert!(total.x.abs() < 1e-6, "no component into the wall: {total}");
        assert!((total.y - goal.y).abs() < 1e-6, "tangent part kept");
        assert_eq!(side, -1, "sliding toward +y is the right-hand side of the normal (−1, 0)");
    }

    #[test]
    fn head_on_goal_slides_on_the_kept_side() {
        // Wall straight ahead (east): the goal has no tangent part, so the kept side decides.
        let goal = Vec2::X;
        let (v_obs, side) = sliding_vector(goal, Some(Vec2::new(0.5, 0.0)), 1.0, 0.0, 1.0, 1);
        let total = goal + v_obs;
        assert_eq!(side, 1);
        assert!(total.x.abs() < 1e-6);
        // normal = (−1, 0), tangent = normal.perp() = (0, −1); side +1 slides toward −y at speed 1.
        assert!((total.y + 1.0).abs() < 1e-6, "{total}");
    }

    #[test]
    fn goal_away_from_wall_only_gets_the_push() {
        let (v_obs, _) = sliding_vector(-Vec2::X, Some(Vec2::new(0.5, 0.0)), 1.0, 0.4, 1.0, 0);
        // push 0.4·(1 − 0.5) = 0.2 along the normal (−1, 0)
        assert!((v_obs - Vec2::new(-0.2, 0.0)).length() < 1e-6);
    }
}
