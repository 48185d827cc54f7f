//! The extractor's candidates (Fig. 4) and explore turn in lanes: [`ExtractorTasks::evaluate_lanes`]
//! is [`crate::TaskSet::evaluate`] of [`ExtractorTasks`] for eight robots, and
//! [`turned_heading_lanes`] and [`unit_at_angle_lanes`] are [`crate::extractor::turned_heading`]
//! and [`crate::extractor::unit_at_angle`], each to the bit (proptests below).

use wide::f64x4;

use super::lanes::{LANES, Lane, Vec2Lanes, f32x8};
use super::selection::TaskLanes;
use crate::extractor::{ExtractorTask, ExtractorTasks, INFO, sin_cos_kernel, unit_at_angle};

/// What an extractor robot perceives, in lanes: [`crate::ExtractorPerception`] with
/// the mine sighting as a mask, its closeness and the unit vector to it.
#[derive(Clone, Copy, Debug)]
pub struct ExtractorSenses<L: Lane> {
    /// The current task is recharge or move-to-base.
    pub recharging: L::Mask,
    /// Energy `E`.
    pub energy: L,
    /// `E_max`.
    pub energy_max: L,
    /// The energy the way back to the base needs.
    pub energy_to_base: L,
    /// Volume in the container, `V`.
    pub load: L,
    /// `V_max`.
    pub load_max: L,
    /// Inside the base.
    pub at_base: L::Mask,
    /// Unit direction to the base.
    pub to_base: Vec2Lanes<L>,
    /// At a mine that is not empty.
    pub at_mine: L::Mask,
    /// A usable mine is perceived.
    pub sees_mine: L::Mask,
    /// Its [`crate::MineSighting::closeness`] (0 when none).
    pub closeness: L,
    /// The unit vector to it (zero when none).
    pub to_mine: Vec2Lanes<L>,
    /// The explore heading (unit).
    pub heading: Vec2Lanes<L>,
}

impl ExtractorTasks {
    /// `Cond`, `Int` and the goal vector of the seven behaviours (Fig. 4, as `READING.md` reads
    /// it), in lanes; [`crate::TaskSet::evaluate`] gives each lane alone.
    #[inline(always)]
    pub fn evaluate_lanes<L: Lane>(&self, p: &ExtractorSenses<L>) -> [TaskLanes<L>; 7] {
        let q = &self.params;
        let (zero, one) = (L::splat(0.0), L::splat(1.0));
        let has_load = p.load.gt(zero);
        let full = p.load.ge(p.load_max);
        let put = |task: ExtractorTask, triggered: L::Mask, intensity: L, goal: Vec2Lanes<L>| {
            let info = INFO[task as usize];
            TaskLanes {
                task: task.id(),
                survival: info.survival,
                motion: info.motion,
                triggered,
                intensity: intensity.clamp(zero, one),
                goal,
            }
        };
        let below_max = p.energy.lt(p.energy_max);
        let recharge = p.at_base & below_max & (p.recharging | p.energy.lt(L::splat(q.recharge_below) * p.energy_max));
        let move_to_base = L::not(p.at_base) & p.energy.lt(L::splat(q.energy_margin) * p.energy_to_base);
        let far = L::splat(q.mine_intensity_far);
        let fill = L::select(p.load_max.gt(zero), p.load / p.load_max, one);
        let empty = L::splat(q.return_intensity_empty);
        [
            put(ExtractorTask::Recharge, recharge, one, Vec2Lanes::zero()),
            put(ExtractorTask::MoveToBase, move_to_base, one, p.to_base),
            put(ExtractorTask::Explore, L::mask(true), L::splat(q.explore_intensity), p.heading),
            put(
                ExtractorTask::MoveToMine,
                p.sees_mine & L::not(p.at_mine) & L::not(full),
                far + (one - far) * p.closeness,
                p.to_mine,
            ),
            put(ExtractorTask::LoadContainer, p.at_mine & L::not(full), one, Vec2Lanes::zero()),
            put(
                ExtractorTask::ReturnToBase,
                has_load & L::not(p.at_base) & (full | L::not(p.at_mine)),
                empty + (one - empty) * fill,
                p.to_base,
            ),
            put(ExtractorTask::Unload, p.at_base & has_load, one, Vec2Lanes::zero()),
        ]
    }
}

/// The last heading (normalised; `+x` when zero) turned by the unit vector `unit`
/// ([`crate::extractor::turned_heading`] in lanes, to the bit).
#[inline(always)]
pub fn turned_heading_lanes<L: Lane>(heading: Vec2Lanes<L>, unit: Vec2Lanes<L>) -> Vec2Lanes<L> {
    let length_squared = heading.length_squared();
    let rcp = L::splat(1.0) / length_squared.sqrt();
    let some = length_squared.gt(L::splat(0.0));
    let h = Vec2Lanes::new(
        L::select(some, heading.x * rcp, L::splat(1.0)),
        L::select(some, heading.y * rcp, L::splat(0.0)),
    );
    // glam's `rotate`: (u.x·h.x − u.y·h.y, u.y·h.x + u.x·h.y).
    Vec2Lanes::new(unit.x * h.x - unit.y * h.y, unit.y * h.x + unit.x * h.y)
}

/// [`unit_at_angle`] in eight lanes, to the bit: the polynomials in `f64` lanes, the lanes outside
/// their range one by one.
#[inline]
pub fn unit_at_angle_lanes(angle: f32x8) -> Vec2Lanes<f32x8> {
    let a = angle.to_array();
    let (mut cos, mut sin) = ([0.0f32; LANES], [0.0f32; LANES]);
    for half in 0..2 {
        let x = f64x4::from(core::array::from_fn::<f64, 4, _>(|k| a[4 * half + k] as f64));
        let (c, s) = sin_cos_kernel(x, f64x4::splat);
        for k in 0..4 {
            (cos[4 * half + k], sin[4 * half + k]) = (c.as_array_ref()[k] as f32, s.as_array_ref()[k] as f32);
        }
    }
    for l in 0..LANES {
        let magnitude = a[l].to_bits() & 0x7fff_ffff;
        if !(0x3980_0000..=0x3f49_0fda).contains(&magnitude) {
            let v = unit_at_angle(a[l]);
            (cos[l], sin[l]) = (v.x, v.y);
        }
    }
    Vec2Lanes::new(f32x8::from(cos), f32x8::from(sin))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::altruism::SignalSummary;
    use crate::extractor::{ExtractorPerception, MineSighting};
    use crate::fast::lanes::mask_bits;
    use crate::fast::selection::{current_task, lines_1_to_3_lanes, scan_lanes};
    use crate::params::ModelParams;
    use crate::selection::{Activity, Candidate, lines_4_to_6, select};
    use crate::task::TaskSet;
    use glam::Vec2;
    use wide::CmpEq;

    proptest::proptest! {
        /// The turn in lanes is the scalar turn (glam's `normalize` and `rotate`) to the bit, in every lane.
        #[test]
        fn the_turn_in_lanes_is_glams_to_the_bit(
            hx in proptest::array::uniform8(-3.0f32..3.0),
            hy in proptest::array::uniform8(-3.0f32..3.0),
            angles in proptest::array::uniform8(-1.2f32..1.2),
            zero_lane in 0usize..8,
        ) {
            let (mut hx, mut hy) = (hx, hy);
            (hx[zero_lane], hy[zero_lane]) = (0.0, 0.0);
            let units = unit_at_angle_lanes(f32x8::from(angles));
            let turned = turned_heading_lanes(Vec2Lanes::new(f32x8::from(hx), f32x8::from(hy)), units);
            for l in 0..LANES {
                let unit = unit_at_angle(angles[l]);
                proptest::prop_assert_eq!(units.lane(l), unit);
                let want = crate::extractor::turned_heading(Vec2::new(hx[l], hy[l]), unit);
                let got = turned.lane(l);
                proptest::prop_assert_eq!((got.x.to_bits(), got.y.to_bits()), (want.x.to_bits(), want.y.to_bits()));
            }
        }

        /// Fig. 4's candidates and lines 1–3 in eight lanes give, lane by lane, what `evaluate`
        /// and `select` give each robot alone.
        #[test]
        fn the_candidates_and_lines_1_to_3_in_lanes_are_each_robots(
            robots in proptest::array::uniform8((
                (0u8..9, proptest::prop_oneof![proptest::strategy::Just(0.3f32), proptest::strategy::Just(1.0), -1.0f32..1.0]),
                (0.0f32..120.0, 0.0f32..40.0, proptest::prop_oneof![proptest::strategy::Just(0.0f32), proptest::strategy::Just(1.0), 0.0f32..1.2]),
                (proptest::bool::ANY, proptest::bool::ANY, proptest::option::of((-6.0f32..6.0, -6.0f32..6.0, 0.0f32..1.0))),
                (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0),
            )),
        ) {
            let tasks = ExtractorTasks::default();
            let perceptions = robots.map(|((current, _), (energy, to_base, load), (at_base, at_mine, mine), (bx, by, hx, hy))| {
                ExtractorPerception {
                    current: ExtractorTask::from_id(current).map_or(Activity::Altruism, |t| Activity::Task(t.id())),
                    energy,
                    energy_max: 100.0,
                    energy_to_base: to_base,
                    load,
                    load_max: 1.0,
                    at_base,
                    to_base: Vec2::new(bx, by),
                    at_mine,
                    mine: mine.map(|(x, y, closeness)| MineSighting { offset: Vec2::new(x, y), closeness }),
                    heading: Vec2::new(hx, hy),
                }
            });
            let lane = |f: &dyn Fn(&ExtractorPerception) -> f32| f32x8::from(perceptions.each_ref().map(f));
            let mask = |f: &dyn Fn(&ExtractorPerception) -> bool| {
                f32x8::from(perceptions.each_ref().map(|p| if f(p) { 1.0f32 } else { 0.0 })).cmp_eq(f32x8::ONE)
            };
            let to_mine = |p: &ExtractorPerception| p.mine.map_or(Vec2::ZERO, |m| m.offset.normalize_or_zero());
            let senses = ExtractorSenses {
                recharging: mask(&|p| matches!(p.current, Activity::Task(0 | 1))),
                energy: lane(&|p| p.energy),
                energy_max: f32x8::splat(100.0),
                energy_to_base: lane(&|p| p.energy_to_base),
                load: lane(&|p| p.load),
                load_max: f32x8::ONE,
                at_base: mask(&|p| p.at_base),
                to_base: Vec2Lanes::new(lane(&|p| p.to_base.x), lane(&|p| p.to_base.y)),
                at_mine: mask(&|p| p.at_mine),
                sees_mine: mask(&|p| p.mine.is_some()),
                closeness: lane(&|p| p.mine.map_or(0.0, |m| m.closeness)),
                to_mine: Vec2Lanes::new(lane(&|p| to_mine(p).x), lane(&|p| to_mine(p).y)),
                heading: Vec2Lanes::new(lane(&|p| p.heading.x), lane(&|p| p.heading.y)),
            };
            let in_lanes = tasks.evaluate_lanes(&senses);
            let personal = f32x8::from(robots.map(|((_, personal), ..)| personal));
            let current = f32x8::from(perceptions.map(|p| current_task(p.current)));
            let choice = lines_1_to_3_lanes(&scan_lanes(&in_lanes, current), personal);
            let choices = choice.lanes(&in_lanes);
            for l in 0..LANES {
                let p = &perceptions[l];
                let mut alone = [Candidate::default(); 7];
                tasks.evaluate(p, &mut alone);
                for (c, lanes) in alone.iter().zip(&in_lanes) {
                    let triggered = mask_bits(lanes.triggered) >> l & 1 != 0;
                    proptest::prop_assert_eq!(
                        (c.task, c.survival, c.motion, c.triggered, c.intensity.to_bits()),
                        (lanes.task, lanes.survival, lanes.motion, triggered, lanes.intensity.as_array_ref()[l].to_bits())
                    );
                    proptest::prop_assert_eq!(c.goal, Vec2::new(lanes.goal.x.as_array_ref()[l], lanes.goal.y.as_array_ref()[l]));
                }
                let state = crate::selection::SelectionState {
                    current: p.current,
                    followed: None,
                    personal: robots[l].0.1,
                    altruism_blocked: false,
                    calling: false,
                };
                let params = ModelParams::default();
                let none = SignalSummary::default();
                let want = select(&state, &alone, &none, &params, true);
                let got = lines_4_to_6(&state, &choices[l], &none, &params, true);
                proptest::prop_assert_eq!(got, want);
            }
        }
    }
}
