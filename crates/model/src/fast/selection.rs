//! Algorithm 1's lines 1–3 for eight robots at once: the scan of [`crate::selection::lines_1_to_3`]
//! over candidates in lanes, giving each lane the [`TaskChoice`] the scalar code gives that robot
//! alone, to the bit (a proptest below checks it). Lines 4–6 stay scalar
//! ([`crate::selection::lines_4_to_6`]): they read each robot's own signals.

use glam::Vec2;
use wide::CmpEq;

use super::lanes::{LANES, Lane, Vec2Lanes, f32x8, mask_bits};
use crate::selection::{Activity, Candidate, ChosenTask, TaskChoice, TaskId};

/// [`current_task`]'s value for an activity that is not a primitive behaviour.
pub const NOT_A_TASK: f32 = -1.0;

/// The current activity as [`scan_lanes`] takes it: the task id, or [`NOT_A_TASK`].
#[inline(always)]
pub fn current_task(activity: Activity) -> f32 {
    match activity {
        Activity::Task(id) => id as f32,
        Activity::Altruism | Activity::Idle => NOT_A_TASK,
    }
}

/// One candidate in lanes: its static description, and in each lane its `Cond`, `Int` and goal
/// vector. In one lane (`L = f32`) it is a [`Candidate`].
#[derive(Clone, Copy, Debug)]
pub struct TaskLanes<L: Lane> {
    /// Which behaviour.
    pub task: TaskId,
    /// A function for survival.
    pub survival: bool,
    /// A motion task.
    pub motion: bool,
    /// `Cond(task)` in each lane.
    pub triggered: L::Mask,
    /// `Int(task)` in each lane.
    pub intensity: L,
    /// `V_task` in each lane.
    pub goal: Vec2Lanes<L>,
}

impl TaskLanes<f32x8> {
    /// Lane `l` as the candidate that robot would evaluate alone.
    pub fn lane(&self, l: usize) -> Candidate {
        Candidate {
            task: self.task,
            survival: self.survival,
            motion: self.motion,
            triggered: mask_bits(self.triggered) >> l & 1 != 0,
            intensity: self.intensity.as_array_ref()[l],
            goal: self.goal.lane(l),
        }
    }
}

/// One candidate picked in each lane by [`scan_lanes`] (`found` false: none).
#[derive(Clone, Copy, Debug)]
pub struct PickLanes<L: Lane> {
    /// A candidate was picked.
    pub found: L::Mask,
    /// Its position in the candidates, as a float.
    pub index: L,
    /// Its `Int`.
    pub intensity: L,
}

impl<L: Lane> PickLanes<L> {
    #[inline(always)]
    fn none() -> Self {
        PickLanes { found: L::mask(false), index: L::splat(0.0), intensity: L::splat(0.0) }
    }

    #[inline(always)]
    fn take(&mut self, take: L::Mask, index: L, c: &TaskLanes<L>) {
        self.found = self.found | take;
        self.index = L::select(take, index, self.index);
        self.intensity = L::select(take, c.intensity, self.intensity);
    }
}

/// What lines 1–3 need of the candidates, read in one pass, in each lane.
#[derive(Clone, Copy, Debug)]
pub struct ScanLanes<L: Lane> {
    /// Line 1: the first triggered survival function.
    pub survival: PickLanes<L>,
    /// The current task, when it is a triggered primitive behaviour.
    pub current: PickLanes<L>,
    /// Line 2: the strongest triggered primitive behaviour (ties: the first listed).
    pub strongest: PickLanes<L>,
}

/// The scan of lines 1–3 over `candidates` (in their order), with `current` the current task's id
/// as a float ([`NOT_A_TASK`] for none).
#[inline(always)]
pub fn scan_lanes<L: Lane>(candidates: &[TaskLanes<L>], current: L) -> ScanLanes<L> {
    let mut out = ScanLanes { survival: PickLanes::none(), current: PickLanes::none(), strongest: PickLanes::none() };
    for (index, c) in candidates.iter().enumerate() {
        // A candidate triggered in no lane takes nothing (and most are not, most of the time).
        if !L::any(c.triggered) {
            continue;
        }
        let index = L::splat(index as f32);
        if c.survival {
            let take = c.triggered & L::not(out.survival.found);
            out.survival.take(take, index, c);
            continue;
        }
        let is_current = c.triggered & L::not(out.current.found) & current.eq(L::splat(c.task as f32));
        out.current.found = out.current.found | is_current;
        out.current.index = L::select(is_current, index, out.current.index);
        let stronger = c.triggered & (L::not(out.strongest.found) | out.strongest.intensity.lt(c.intensity));
        out.strongest.take(stronger, index, c);
    }
    out
}

/// Lines 1–3 in each lane: a survival function, else `task_n` and `F`.
#[derive(Clone, Copy, Debug)]
pub struct TaskChoiceLanes<L: Lane> {
    /// Line 1 decided (`index` is a survival function, `intensity` its `Int`).
    pub survival: L::Mask,
    /// `task_n` exists (always, when `survival`).
    pub chosen: L::Mask,
    /// `task_n`'s position in the candidates, as a float.
    pub index: L,
    /// `F` (line 3), or the survival function's `Int`.
    pub intensity: L,
}

/// [`crate::selection::lines_1_to_3`] from the scan, in each lane.
#[inline(always)]
pub fn lines_1_to_3_lanes<L: Lane>(scan: &ScanLanes<L>, personal: L) -> TaskChoiceLanes<L> {
    let ScanLanes { survival, current, strongest: best } = scan;
    // (Some(m), Some(c)) if Int(m) ≤ P: c with P; (Some(m), _): m with Int(m); (None, _): P.
    let keep_current = current.found & (L::not(best.found) | best.intensity.le(personal));
    let index = L::select(keep_current, current.index, best.index);
    let f = L::select(best.found & L::not(keep_current), best.intensity, personal);
    let s = survival.found;
    TaskChoiceLanes {
        survival: s,
        chosen: s | best.found | current.found,
        index: L::select(s, survival.index, index),
        intensity: L::select(s, survival.intensity, f),
    }
}

impl TaskChoiceLanes<f32x8> {
    /// Each lane's choice among `candidates` (those the scan read), as the scalar code gives it.
    #[inline(always)]
    pub fn lanes(&self, candidates: &[TaskLanes<f32x8>]) -> [TaskChoice; LANES] {
        let zero = f32x8::ZERO;
        let (mut task, mut x, mut y, mut motion) = (zero, zero, zero, zero);
        for (k, c) in candidates.iter().enumerate() {
            let here = self.index.cmp_eq(f32x8::splat(k as f32));
            task = here.blend(f32x8::splat(c.task as f32), task);
            if c.motion {
                (x, y, motion) = (here.blend(c.goal.x, x), here.blend(c.goal.y, y), motion | here);
            }
        }
        let (task, x, y) = (task.as_array_ref(), x.as_array_ref(), y.as_array_ref());
        let (motion, survival, chosen) = (mask_bits(motion), mask_bits(self.survival), mask_bits(self.chosen));
        let intensity = self.intensity.as_array_ref();
        core::array::from_fn(|l| TaskChoice {
            survival: survival >> l & 1 != 0,
            task: (chosen >> l & 1 != 0).then(|| ChosenTask {
                task: task[l] as TaskId,
                motion: motion >> l & 1 != 0,
                goal: Vec2::new(x[l], y[l]),
            }),
            intensity: intensity[l],
        })
    }
}

#[cfg(test)]
mod tests {
    use std::vec::Vec;

    use super::*;
    use crate::selection::lines_1_to_3;
    use proptest::prelude::*;

    /// A candidate's static description and, in each of the eight lanes, its `Cond`, `Int` and goal.
    fn candidate_lanes() -> impl Strategy<Value = TaskLanes<f32x8>> {
        let intensity = prop_oneof![Just(0.0f32), Just(0.3), Just(0.5), Just(1.0), -1.0f32..1.0];
        (
            0u8..6,
            any::<bool>(),
            any::<bool>(),
            proptest::array::uniform8((any::<bool>(), intensity, -2.0f32..2.0, -2.0f32..2.0)),
        )
            .prop_map(|(task, survival, motion, lanes)| {
                let triggered = f32x8::from(lanes.map(|l| if l.0 { 1.0f32 } else { 0.0 })).cmp_eq(f32x8::ONE);
                TaskLanes {
                    task,
                    survival,
                    motion,
                    triggered,
                    intensity: f32x8::from(lanes.map(|l| l.1)),
                    goal: Vec2Lanes::new(f32x8::from(lanes.map(|l| l.2)), f32x8::from(lanes.map(|l| l.3))),
                }
            })
    }

    fn activity() -> impl Strategy<Value = Activity> {
        prop_oneof![(0u8..7).prop_map(Activity::Task), Just(Activity::Altruism), Just(Activity::Idle)]
    }

    proptest! {
        /// Lines 1–3 in lanes are, lane by lane and to the bit, what the scalar algorithm gives
        /// each robot alone.
        #[test]
        fn lines_1_to_3_in_lanes_are_the_scalar_lines_in_every_lane(
            candidates in proptest::collection::vec(candidate_lanes(), 0..8),
            current in proptest::array::uniform8(activity()),
            personal in proptest::array::uniform8(prop_oneof![Just(0.3f32), Just(0.5), -1.0f32..1.0]),
        ) {
            let scan = scan_lanes(&candidates, f32x8::from(current.map(current_task)));
            let choices = lines_1_to_3_lanes(&scan, f32x8::from(personal)).lanes(&candidates);
            for l in 0..LANES {
                let alone: Vec<Candidate> = candidates.iter().map(|c| c.lane(l)).collect();
                let want = lines_1_to_3(&alone, current[l], personal[l]);
                let got = choices[l];
                let bits = |c: &TaskChoice| {
                    (c.survival, c.intensity.to_bits(), c.task.map(|t| (t.task, t.motion, t.goal.x.to_bits(), t.goal.y.to_bits())))
                };
                prop_assert_eq!(bits(&got), bits(&want), "lane {}", l);
            }
        }
    }
}
