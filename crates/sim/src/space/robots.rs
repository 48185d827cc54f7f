//! The robots' data by column, in memory slots: positions, the step's state, the behaviour's state
//! and the published signals, with the two maps between robot ids and slots. Robots are kept in the
//! neighbour grid's cell order (re-sorted every few steps) so that neighbours lie together in
//! memory; nothing the step computes depends on that order.

use altruist_model::{Activity, Followed, Signal};
use glam::Vec2;

use crate::space::ids::{RobotId, Slot};

/// What a robot broadcasts, as its neighbours sense it (the front buffer of the signals).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Broadcast {
    pub signal: Signal,
    pub emitting: bool,
}

/// The part of a robot's state that the architecture itself needs (Algorithm 1, `P`, `I`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RobotState {
    /// Displacement in the last step (`V_motion`).
    pub velocity: Vec2,
    /// `P`.
    pub personal: f32,
    /// `I`, `ΔI`, `S` as computed at the end of the last step.
    pub signal: Signal,
    /// The signal followed while altruistic.
    pub followed: Option<Followed>,
    /// `task_c`.
    pub activity: Activity,
    /// Sliding side memory (line 8).
    pub side: i8,
    /// Whether `I` is emitted.
    pub emitting: bool,
    /// The last step was cut short by a wall.
    pub wall_cut: bool,
    /// The last altruistic move was blocked (line 4's trap rule, see MODEL.md).
    pub altruism_blocked: bool,
}

impl RobotState {
    /// A robot at rest in `activity`: no velocity, `P = 0`, silent.
    pub fn at_rest(activity: Activity) -> RobotState {
        RobotState {
            velocity: Vec2::ZERO,
            personal: 0.0,
            signal: Signal::default(),
            followed: None,
            activity,
            side: 0,
            emitting: false,
            wall_cut: false,
            altruism_blocked: false,
        }
    }
}

/// The columns of the robots' data, slot by slot.
#[derive(Clone, Debug)]
pub(crate) struct Columns<S> {
    pub positions: Vec<Vec2>,
    pub states: Vec<RobotState>,
    pub own: Vec<S>,
    pub broadcast: Vec<Broadcast>,
    /// The robot id of each slot.
    pub ids: Vec<RobotId>,
    /// The slot of each robot id.
    pub slots: Vec<Slot>,
    /// Slots already moved by the re-sort along cycles (scratch bitset).
    sorted: Vec<u64>,
    /// The re-sort's rings of values still to be moved, a column each (scratch; at most
    /// [`PERMUTE_WINDOW`] entries).
    rings: Rings<S>,
}

/// Slots a robot may move back at a re-sort for each column to be rewritten in one pass in slot
/// order (`permute_in_window`); beyond it, robots move along the permutation's cycles.
const PERMUTE_WINDOW: usize = 1 << 16;

/// Robots from which the re-sort rewrites the columns in one pass: below, the columns stay in the
/// caches and the cycles cost less (measured on extractor-large, serial: 0.08 against 0.13 ms at
/// 10,000 robots, equal at 100,000, 10.5 against 7.8 ms at 300,000).
const PERMUTE_IN_ONE_PASS_FROM: usize = 1 << 17;

/// One ring a column, for [`permute_in_window`].
#[derive(Clone, Debug)]
struct Rings<S> {
    positions: Vec<Vec2>,
    states: Vec<RobotState>,
    own: Vec<S>,
    broadcast: Vec<Broadcast>,
    ids: Vec<RobotId>,
}

impl<S> Default for Rings<S> {
    fn default() -> Self {
        Rings { positions: Vec::new(), states: Vec::new(), own: Vec::new(), broadcast: Vec::new(), ids: Vec::new() }
    }
}

impl<S: Copy + Send + Sync> Columns<S> {
    pub fn new(positions: Vec<Vec2>, states: Vec<RobotState>, own: Vec<S>) -> Columns<S> {
        let n = positions.len();
        Columns {
            broadcast: vec![Broadcast::default(); n],
            ids: (0..n as u32).map(RobotId).collect(),
            slots: (0..n as u32).map(Slot).collect(),
            sorted: Vec::with_capacity(n.div_ceil(64)),
            rings: Rings::default(),
            positions,
            states,
            own,
        }
    }

    pub fn view(&self) -> RobotsView<'_, S> {
        self.view_on(false)
    }

    /// A view whose [`RobotsView::tally`] runs on rayon's pool when `parallel`.
    pub fn view_on(&self, parallel: bool) -> RobotsView<'_, S> {
        RobotsView {
            positions: &self.positions,
            states: &self.states,
            own: &self.own,
            ids: &self.ids,
            slots: &self.slots,
            parallel,
        }
    }

    /// Re-orders the slots by `order` (slot `j` receives the robot of slot `order[j]`). Between
    /// two re-sorts robots drift only a little in the order, so for many robots, when none moves
    /// back by [`PERMUTE_WINDOW`] slots or more, each column is rewritten in one pass in slot
    /// order, the values still to be moved kept in a ring; otherwise (few robots, or the first
    /// sort of a run) each robot's data moves once along the cycles of the permutation. Both
    /// give the same columns.
    pub fn permute(&mut self, order: &[u32]) {
        let limit = if order.len() >= PERMUTE_IN_ONE_PASS_FROM { PERMUTE_WINDOW } else { 0 };
        self.permute_within(order, limit);
    }

    /// [`Columns::permute`] with rings of fewer than `limit` entries.
    fn permute_within(&mut self, order: &[u32], limit: usize) {
        // The largest move back, read only when a ring may be used.
        let back = match limit {
            0 => usize::MAX,
            _ => order.iter().enumerate().map(|(j, &from)| j.saturating_sub(from as usize)).max().unwrap_or(0),
        };
        if back < limit {
            let window = (back + 1).next_power_of_two();
            self.permute_in_window(order, window);
        } else {
            self.permute_along_cycles(order);
        }
        for (k, &robot_id) in self.ids.iter().enumerate() {
            self.slots[robot_id.index()] = Slot(k as u32);
        }
    }

    /// [`Columns::permute`] of the slots' data (not the slot map) in one pass in slot order: the
    /// old data of each slot is kept in the rings (of `window` entries, a power of two) as the
    /// slot is rewritten, so a robot that moves back by less than `window` slots is still there
    /// when its new slot comes; one that moves forward is still in place.
    fn permute_in_window(&mut self, order: &[u32], window: usize) {
        let Columns { positions, states, own, broadcast, ids, rings, .. } = self;
        let Some(&first) = ids.first() else {
            return;
        };
        let Rings {
            positions: ring_positions,
            states: ring_states,
            own: ring_own,
            broadcast: ring_broadcast,
            ids: ring_ids,
        } = rings;
        ring_positions.clear();
        ring_positions.resize(window, positions[0]);
        ring_states.clear();
        ring_states.resize(window, states[0]);
        ring_own.clear();
        ring_own.resize(window, own[0]);
        ring_broadcast.clear();
        ring_broadcast.resize(window, broadcast[0]);
        ring_ids.clear();
        ring_ids.resize(window, first);
        let mask = window - 1;
        for (j, &from) in order.iter().enumerate() {
            let from = from as usize;
            let held = (positions[j], states[j], own[j], broadcast[j], ids[j]);
            if from > j {
                (positions[j], states[j], own[j], broadcast[j], ids[j]) =
                    (positions[from], states[from], own[from], broadcast[from], ids[from]);
            } else if from < j {
                let k = from & mask;
                (positions[j], states[j], own[j], broadcast[j], ids[j]) =
                    (ring_positions[k], ring_states[k], ring_own[k], ring_broadcast[k], ring_ids[k]);
            }
            let k = j & mask;
            (ring_positions[k], ring_states[k], ring_own[k], ring_broadcast[k], ring_ids[k]) = held;
        }
    }

    /// [`Columns::permute`] of the slots' data (not the slot map), each robot's moved once along
    /// the cycles of the permutation.
    fn permute_along_cycles(&mut self, order: &[u32]) {
        let n = order.len();
        self.sorted.clear();
        self.sorted.resize(n.div_ceil(64), 0);
        let Columns { positions, states, own, broadcast, ids, sorted, .. } = self;
        for start in 0..n {
            if sorted[start / 64] >> (start % 64) & 1 == 1 || order[start] as usize == start {
                continue;
            }
            let held = (positions[start], states[start], own[start], broadcast[start], ids[start]);
            let mut j = start;
            loop {
                sorted[j / 64] |= 1 << (j % 64);
                let from = order[j] as usize;
                if from == start {
                    (positions[j], states[j], own[j], broadcast[j], ids[j]) = held;
                    break;
                }
                positions[j] = positions[from];
                states[j] = states[from];
                own[j] = own[from];
                broadcast[j] = broadcast[from];
                ids[j] = ids[from];
                j = from;
            }
        }
    }
}

/// Read-only access to the robots. They are stored in memory order, which is not the order of
/// their ids: look a robot up by id with [`RobotsView::position`], [`RobotsView::state`] and
/// [`RobotsView::own`], or visit all with [`RobotsView::iter`].
pub struct RobotsView<'a, S> {
    positions: &'a [Vec2],
    states: &'a [RobotState],
    own: &'a [S],
    ids: &'a [RobotId],
    slots: &'a [Slot],
    /// Tallies run on rayon's pool (the simulation steps in parallel).
    parallel: bool,
}

impl<S> Clone for RobotsView<'_, S> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<S> Copy for RobotsView<'_, S> {}

impl<'a, S: Sync> RobotsView<'a, S> {
    /// Number of robots.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there is no robot.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    fn slot(&self, robot_id: impl Into<RobotId>) -> usize {
        self.slots[robot_id.into().index()].index()
    }

    /// The centre of robot `robot_id` (panics on an unknown id, like indexing).
    pub fn position(&self, robot_id: impl Into<RobotId>) -> Vec2 {
        self.positions[self.slot(robot_id)]
    }

    /// The architecture's state of robot `robot_id` (panics on an unknown id, like indexing).
    pub fn state(&self, robot_id: impl Into<RobotId>) -> &'a RobotState {
        &self.states[self.slot(robot_id)]
    }

    /// The behaviour's state of robot `robot_id` (panics on an unknown id, like indexing).
    pub fn own(&self, robot_id: impl Into<RobotId>) -> &'a S {
        &self.own[self.slot(robot_id)]
    }

    /// Every robot as `(robot_id, centre, state)`, in memory order.
    pub fn iter(&self) -> impl Iterator<Item = (u32, Vec2, &'a RobotState)> + 'a {
        let (ids, positions, states) = (self.ids, self.positions, self.states);
        ids.iter().zip(positions).zip(states).map(|((&id, &p), s)| (id.0, p, s))
    }

    /// Every robot as `(robot_id, state, behaviour's state)`, in memory order.
    pub fn iter_own(&self) -> impl Iterator<Item = (u32, &'a RobotState, &'a S)> + 'a {
        let (ids, states, own) = (self.ids, self.states, self.own);
        ids.iter().zip(states).zip(own).map(|((&id, s), o)| (id.0, s, o))
    }

    /// Every robot in id order, as `(centre, state, behaviour's state)`.
    pub fn by_id(&self) -> impl Iterator<Item = (Vec2, &'a RobotState, &'a S)> + 'a {
        let (slots, positions, states, own) = (self.slots, self.positions, self.states, self.own);
        slots.iter().map(move |k| (positions[k.index()], &states[k.index()], &own[k.index()]))
    }

    /// The centres in memory order (for bulk use where ids do not matter).
    pub fn positions(&self) -> &'a [Vec2] {
        self.positions
    }

    /// The states in memory order (for bulk use where ids do not matter).
    pub fn states(&self) -> &'a [RobotState] {
        self.states
    }

    /// The behaviour's states in memory order (for bulk use where ids do not matter).
    pub fn own_states(&self) -> &'a [S] {
        self.own
    }

    /// The robot id of each memory slot.
    pub fn ids(&self) -> &'a [RobotId] {
        self.ids
    }

    /// Every robot folded into a tally by `add(tally, state, behaviour's state)`, the tallies of
    /// chunks of robots merged by `merge`: on rayon's pool when the simulation steps in parallel,
    /// else on this thread. For totals whose merge is exact and commutative (counts,
    /// [`crate::space::exact::ExactSum`]), so that the result depends neither on the split nor on the
    /// memory order.
    pub fn tally<T: Default + Send>(
        &self,
        add: impl Fn(&mut T, &RobotState, &S) + Sync,
        merge: impl Fn(T, T) -> T + Sync,
    ) -> T {
        use rayon::prelude::*;
        if self.parallel {
            self.states
                .par_iter()
                .zip(self.own.par_iter())
                .with_min_len(1024)
                .fold(T::default, |mut t, (s, o)| {
                    add(&mut t, s, o);
                    t
                })
                .reduce(T::default, &merge)
        } else {
            let mut t = T::default();
            self.states.iter().zip(self.own).for_each(|(s, o)| add(&mut t, s, o));
            t
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::behaviours::extractor::{ExtractorState, NO_MINE};
    use proptest::prelude::*;

    /// `n` robots whose every field tells their starting slot.
    fn columns(n: usize) -> Columns<ExtractorState> {
        let positions = (0..n).map(|k| Vec2::new(k as f32, -(k as f32))).collect();
        let states = (0..n).map(|k| RobotState { personal: k as f32, ..RobotState::at_rest(Activity::Idle) }).collect();
        let own = (0..n)
            .map(|k| ExtractorState {
                heading: Vec2::X,
                energy: k as f32,
                load: 0.0,
                mine: NO_MINE,
                hindered: k.is_multiple_of(2),
                slid: k % 3 == 0,
            })
            .collect();
        let mut c = Columns::new(positions, states, own);
        for (k, b) in c.broadcast.iter_mut().enumerate() {
            b.signal.intensity = k as f32;
        }
        c
    }

    /// An order that moves robots by up to `drift` slots, from `swaps` (positions, offsets).
    fn drifting(n: usize, swaps: &[(usize, usize)], drift: usize) -> Vec<u32> {
        let mut order: Vec<u32> = (0..n as u32).collect();
        for &(at, by) in swaps {
            let (a, b) = (at % n, (at % n + by % (drift + 1)).min(n - 1));
            order[a..=b].rotate_left(1);
        }
        order
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// The one-pass re-sort in rings and the re-sort along cycles both give every slot the
        /// data of the slot the order names, and the slot map its inverse.
        #[test]
        fn both_re_sorts_move_every_robot_where_the_order_says(
            n in 1usize..3000,
            swaps in proptest::collection::vec((0usize..3000, 0usize..3000), 0..60),
            drift in prop_oneof![Just(1usize), Just(7), Just(200), Just(5000)],
            shuffle in any::<bool>(),
        ) {
            let mut order = drifting(n, &swaps, drift);
            if shuffle {
                // Any permutation: long cycles, robots moving far back and forward.
                let mut state = (swaps.len() as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
                for k in (1..n).rev() {
                    state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
                    order.swap(k, (state >> 33) as usize % (k + 1));
                }
            }
            for limit in [0, usize::MAX] {
                let mut c = columns(n);
                c.permute_within(&order, limit);
                for (j, &from) in order.iter().enumerate() {
                    let from = from as usize;
                    prop_assert_eq!(c.positions[j], Vec2::new(from as f32, -(from as f32)));
                    prop_assert_eq!(c.states[j].personal, from as f32);
                    prop_assert_eq!(c.own[j].energy, from as f32);
                    prop_assert_eq!(c.own[j].hindered, from.is_multiple_of(2));
                    prop_assert_eq!(c.broadcast[j].signal.intensity, from as f32);
                    prop_assert_eq!(c.ids[j], RobotId(from as u32));
                    prop_assert_eq!(c.slots[from], Slot(j as u32));
                }
            }
        }
    }
}
