//! The synchronous step: every robot senses the state of step `t` and decides (in parallel, on
//! read-only state), the moves are resolved in rounds, then every robot updates `P`, `I`, energy
//! and load. Signals are double-buffered: robots sense the published `broadcast` of step `t`
//! while their new signals are written apart and published at the end of the step, so the order
//! in which robots are processed cannot matter.

use altruist_model::{
    Activity, Candidate, ExtractorEvents, ExtractorPerception, ExtractorTask, ExtractorTasks, Features, Followed,
    MineSighting, ModelParams, Outcome, PerceivedSignal, SelectionState, Signal, SignalSummary, TaskSet,
    extractor::{explore_heading, extractor_interaction, random_heading},
    interactive_update, motion, personal_rule_of, personal_update, select,
};
use glam::Vec2;
use rand::RngExt;
use rand::SeedableRng;
use rand_pcg::Pcg32;
use rayon::prelude::*;

use crate::SimError;
use crate::frame::{Frame, Metrics, MineFrame, Observer, RobotFrame, activity_index};
use crate::grid::NeighbourGrid;
use crate::raster::Raster;
use crate::scenario::{RobotParams, Scenario, StepParams, WallReaction};
use crate::world::{World, builtin_raster};

const NO_MINE: u32 = u32::MAX;

/// What a robot broadcasts, as its neighbours sense it (the front buffer).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Broadcast {
    signal: Signal,
    emitting: bool,
}

/// One robot's own state (besides its position).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotState {
    /// Displacement in the last step (`V_motion`).
    pub velocity: Vec2,
    /// Explore heading (unit).
    pub heading: Vec2,
    /// `P`.
    pub personal: f32,
    /// `I`, `ΔI`, `S` as computed at the end of the last step.
    pub signal: Signal,
    /// Energy `E`.
    pub energy: f32,
    /// Load `V`.
    pub load: f32,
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
    /// The last altruistic move was blocked (ends the altruistic task, see MODEL.md).
    pub altruism_blocked: bool,
    /// The mine it is at (`u32::MAX` for none).
    pub mine: u32,
}

/// A robot's decision for this step (scratch, reused every step).
#[derive(Clone, Copy, Debug)]
struct Plan {
    /// Rank in move conflicts (higher wins); set only when `wants_move`.
    priority: u64,
    origin: Vec2,
    target: Vec2,
    goal: Vec2,
    heading: Vec2,
    activity: Activity,
    followed: Option<Followed>,
    rising_call: Option<f32>,
    side: i8,
    wants_move: bool,
    wall_cut: bool,
    in_empty_mine: bool,
    load_mine: u32,
    overlaps: u32,
    extracted: f32,
}

impl Default for Plan {
    fn default() -> Self {
        Plan {
            priority: 0,
            origin: Vec2::ZERO,
            target: Vec2::ZERO,
            goal: Vec2::ZERO,
            heading: Vec2::X,
            activity: Activity::Idle,
            followed: None,
            rising_call: None,
            side: 0,
            wants_move: false,
            wall_cut: false,
            in_empty_mine: false,
            load_mine: NO_MINE,
            overlaps: 0,
            extracted: 0.0,
        }
    }
}

/// Per-robot flags of the move resolution.
#[derive(Clone, Copy, Debug, Default)]
struct MoveFlags {
    pending: bool,
    accepted: bool,
    blocked_by_robot: bool,
    /// Refused for the rest of the step (still pending for the others; see `resolve_moves`).
    stuck: bool,
}

/// Bytes per robot of a simulation, by kind (see [`Simulation::memory_per_robot`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryPerRobot {
    /// What persists from step to step: position, [`RobotState`], published signal, id maps.
    pub state: usize,
    /// Rewritten every step: the decision, the move resolution's flags and lists.
    pub scratch: usize,
    /// The neighbour grids' per-robot arrays (robot index, position copy, cell).
    pub grids: usize,
}

/// The outcome of one round of the move resolution for one pending robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Verdict {
    /// Not asked yet this step.
    New,
    /// The target is clear: the robot moves.
    Accepted,
    /// Refused by the position of this pending robot (a slot), which may still move: ask again
    /// next round if it has.
    Retry(u32),
    /// Refused for good: it would be refused in every later round of this step.
    Refused,
}

/// A running simulation of one scenario.
#[derive(Clone, Debug)]
pub struct Simulation {
    scenario: Scenario,
    world: World,
    tasks: ExtractorTasks,
    /// The robots' data, slot by slot: robots are stored in the grid's cell order (re-sorted every
    /// `StepParams::sort_every` steps), so slot `k` holds robot `ids[k]`.
    positions: Vec<Vec2>,
    states: Vec<RobotState>,
    broadcast: Vec<Broadcast>,
    /// The robot id of each slot.
    ids: Vec<u32>,
    /// The slot of each robot id.
    slots: Vec<u32>,
    /// Slots already moved by the re-sort (scratch bitset).
    sorted: Vec<u64>,
    grid: NeighbourGrid,
    /// A finer grid for the contact queries of the move resolution, when robots are dense enough
    /// that the signal grid's cells hold many of them (the corridor); `None`: use `grid`.
    contact_grid: Option<NeighbourGrid>,
    plans: Vec<Plan>,
    moves: Vec<MoveFlags>,
    /// The robots whose move is still pending in the current round (scratch).
    pending: Vec<u32>,
    /// The verdict on each of `pending` this round (scratch).
    verdicts: Vec<Verdict>,
    loaders: Vec<u32>,
    step: u64,
    metrics: Metrics,
    parallel: bool,
    /// Tests: resolve moves by the plain rounds, without the shortcuts.
    #[cfg(test)]
    reference_resolution: bool,
}

/// Read-only access to the robots. They are stored in memory order, which is not the order of
/// their ids: look a robot up by id with [`RobotsView::position`] and [`RobotsView::state`], or
/// visit all with [`RobotsView::iter`].
#[derive(Clone, Copy, Debug)]
pub struct RobotsView<'a> {
    positions: &'a [Vec2],
    states: &'a [RobotState],
    ids: &'a [u32],
    slots: &'a [u32],
}

impl<'a> RobotsView<'a> {
    /// Number of robots.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there is no robot.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The centre of robot `robot_id` (panics on an unknown id, like indexing).
    pub fn position(&self, robot_id: u32) -> Vec2 {
        self.positions[self.slots[robot_id as usize] as usize]
    }

    /// The state of robot `robot_id` (panics on an unknown id, like indexing).
    pub fn state(&self, robot_id: u32) -> &'a RobotState {
        &self.states[self.slots[robot_id as usize] as usize]
    }

    /// Every robot as `(robot_id, centre, state)`, in memory order.
    pub fn iter(&self) -> impl Iterator<Item = (u32, Vec2, &'a RobotState)> + 'a {
        let (ids, positions, states) = (self.ids, self.positions, self.states);
        ids.iter().zip(positions).zip(states).map(|((&id, &p), s)| (id, p, s))
    }

    /// The centres in memory order (for bulk use where ids do not matter).
    pub fn positions(&self) -> &'a [Vec2] {
        self.positions
    }

    /// The states in memory order (for bulk use where ids do not matter).
    pub fn states(&self) -> &'a [RobotState] {
        self.states
    }
}

fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The generator of robot `robot` at step `step` of a run seeded `seed`: a counter-based stream,
/// so that no generator state is stored per robot and any thread may draw for any robot.
fn robot_rng(seed: u64, step: u64, robot: u32) -> Pcg32 {
    Pcg32::new(mix(seed ^ mix(step ^ mix(robot as u64))), (robot as u64) << 1 | 1)
}

/// The priority of robot `robot` in the move conflicts of step `step`: a seeded hash, fair
/// across robots and steps, identical whatever the threads.
fn priority(seed: u64, step: u64, robot: u32) -> u64 {
    mix(mix(seed.wrapping_add(0xA5A5_5A5A)) ^ mix(step) ^ (robot as u64).wrapping_mul(0x2545_F491_4F6C_DD1D))
}

impl Simulation {
    /// A simulation of `scenario`, whose map must be built in (extractor, corridor, ASCII).
    pub fn new(scenario: &Scenario) -> Result<Simulation, SimError> {
        match builtin_raster(&scenario.world.map)? {
            Some(raster) => Simulation::with_raster(scenario, raster),
            None => Err(SimError::MapNotLoaded),
        }
    }

    /// A simulation of `scenario` on `raster` (a loaded map file).
    pub fn with_raster(scenario: &Scenario, raster: Raster) -> Result<Simulation, SimError> {
        scenario.validate().map_err(SimError::Param)?;
        let world = World::new(scenario, raster)?;
        let r = &scenario.robots;
        let n = r.count as usize;
        let positions = place_robots(scenario, &world)?;
        let mut rng = Pcg32::seed_from_u64(mix(scenario.seed ^ 0x0053_5441_5254));
        let states: Vec<RobotState> = (0..n)
            .map(|_| RobotState {
                velocity: Vec2::ZERO,
                heading: random_heading(&mut rng),
                personal: 0.0,
                signal: Signal::default(),
                energy: r.energy_max,
                load: 0.0,
                followed: None,
                activity: Activity::Task(ExtractorTask::Explore.id()),
                side: 0,
                emitting: false,
                wall_cut: false,
                altruism_blocked: false,
                mine: NO_MINE,
            })
            .collect();
        let grid_cell = r.signal_range.max(2.0 * r.radius + r.speed);
        let grid = NeighbourGrid::new(world.raster.world_size(), grid_cell);
        let contact_grid = contact_cell(r, world.raster.free_count(), world.raster.cell_size(), grid_cell)
            .map(|cell| NeighbourGrid::new(world.raster.world_size(), cell));
        let mut sim = Simulation {
            tasks: ExtractorTasks { params: scenario.extractor },
            positions,
            broadcast: vec![Broadcast::default(); n],
            states,
            ids: (0..n as u32).collect(),
            slots: (0..n as u32).collect(),
            sorted: Vec::with_capacity(n.div_ceil(64)),
            grid,
            contact_grid,
            plans: vec![Plan::default(); n],
            moves: vec![MoveFlags::default(); n],
            pending: Vec::with_capacity(n),
            verdicts: Vec::with_capacity(n),
            loaders: vec![0; world.mines.len()],
            step: 0,
            metrics: Metrics::default(),
            parallel: n >= 4096,
            #[cfg(test)]
            reference_resolution: false,
            scenario: scenario.clone(),
            world,
        };
        sim.update_metrics(0);
        Ok(sim)
    }

    /// Runs the sense and move phases on rayon's pool (`true`) or on this thread. The results are
    /// the same to the bit. (default: parallel from 4,096 robots)
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
    }

    /// The scenario being run (with any live changes).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The world: map, base, mines.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The robots.
    pub fn robots(&self) -> RobotsView<'_> {
        RobotsView { positions: &self.positions, states: &self.states, ids: &self.ids, slots: &self.slots }
    }

    /// Steps done.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Totals at the end of the last step.
    pub fn metrics(&self) -> &Metrics {
        &self.metrics
    }

    /// Changes the model's parameters from the next step on.
    pub fn set_model_params(&mut self, model: ModelParams) -> Result<(), SimError> {
        model.validate().map_err(SimError::Param)?;
        self.scenario.model = model;
        Ok(())
    }

    /// Changes the features from the next step on.
    pub fn set_features(&mut self, features: Features) {
        self.scenario.features = features;
    }

    /// Replaces robot `robot_id`'s state (not its position), to set up a situation for a test or
    /// a lesson. Out-of-range values are clamped to the model's ranges.
    pub fn set_robot_state(&mut self, robot_id: u32, state: RobotState) {
        let r = &self.scenario.robots;
        let Some(&k) = self.slots.get(robot_id as usize) else {
            return;
        };
        if let Some(slot) = self.states.get_mut(k as usize) {
            let mut s = state;
            s.energy = s.energy.clamp(0.0, r.energy_max);
            s.load = s.load.clamp(0.0, r.load_max);
            s.personal = s.personal.clamp(-1.0, 1.0);
            s.signal.intensity = s.signal.intensity.clamp(-1.0, 1.0);
            *slot = s;
            self.broadcast[k as usize] = Broadcast { signal: s.signal, emitting: s.emitting };
        }
    }

    /// The state at the end of the last step.
    pub fn frame(&self) -> Frame {
        Frame {
            step: self.step,
            // In id order, whatever the memory order.
            robots: self
                .slots
                .iter()
                .enumerate()
                .map(|(robot_id, &k)| (robot_id, self.positions[k as usize], &self.states[k as usize]))
                .map(|(robot_id, position, s)| RobotFrame {
                    robot_id: robot_id as u32,
                    position,
                    velocity: s.velocity,
                    activity: s.activity,
                    personal: s.personal,
                    signal: s.signal,
                    emitting: s.emitting,
                    energy: s.energy,
                    load: s.load,
                })
                .collect(),
            mines: self
                .world
                .mines
                .iter()
                .map(|m| MineFrame {
                    position: m.position,
                    radius: m.radius,
                    volume: m.volume,
                    initial_volume: m.initial_volume,
                })
                .collect(),
            base_position: self.world.base.position,
            base_radius: self.world.base.radius,
            robot_radius: self.scenario.robots.radius,
            signal_range: self.scenario.robots.signal_range,
            metrics: self.metrics,
        }
    }

    /// Runs `steps` steps, reporting each to `observer`.
    pub fn run(&mut self, steps: u64, observer: &mut impl Observer) {
        for _ in 0..steps {
            self.step(observer);
        }
    }

    /// Counts the overlaps of the current state (robot pairs closer than a diameter, robots on an
    /// obstacle). The step counts them for the state it starts from; call this after the last step.
    pub fn overlaps_now(&mut self) -> u64 {
        self.grid.rebuild(&self.positions);
        let r = self.scenario.robots.radius;
        let contact2 = (2.0 * r) * (2.0 * r);
        let mut count = 0u64;
        for (i, &p) in self.positions.iter().enumerate() {
            self.grid.for_each_within(p, 2.0 * r, |j, _, d2| {
                if j as usize > i && d2 < contact2 {
                    count += 1;
                }
            });
            if !self.world.raster.disc_is_free(p, r) {
                count += 1;
            }
        }
        count
    }

    /// Bytes held per robot by the robots' state, the per-step scratch and the neighbour grids
    /// (the map and the grids' cell tables apart): [`Simulation::memory_per_robot`] summed.
    pub fn bytes_per_robot(&self) -> usize {
        let m = self.memory_per_robot();
        m.state + m.scratch + m.grids
    }

    /// Bytes of the neighbour grids' cell tables (they grow with the map, not the robots).
    pub fn grid_cell_table_bytes(&self) -> usize {
        self.grid.cell_table_bytes() + self.contact_grid.as_ref().map_or(0, NeighbourGrid::cell_table_bytes)
    }

    /// Bytes per robot by kind (the map and the grids' cell tables apart).
    pub fn memory_per_robot(&self) -> MemoryPerRobot {
        use std::mem::size_of;
        MemoryPerRobot {
            // Position, own state, published signal, id and the id's slot.
            state: size_of::<Vec2>() + size_of::<RobotState>() + size_of::<Broadcast>() + 2 * size_of::<u32>(),
            // Plan, move flags, the pending list with its verdicts, the re-sort's bit.
            scratch: size_of::<Plan>() + size_of::<MoveFlags>() + size_of::<u32>() + size_of::<Verdict>() + 1,
            grids: NeighbourGrid::bytes_per_robot() * (1 + self.contact_grid.is_some() as usize),
        }
    }

    /// One synchronous step: sense and decide, move, update.
    pub fn step(&mut self, observer: &mut impl Observer) {
        let every = self.scenario.step.sort_every as u64;
        let sort_now = every > 0 && self.step.is_multiple_of(every);
        // The signal grid serves the signals, the contacts when there is no contact grid, and the
        // re-sort; robots without signals in a dense world need only the contact grid.
        let signal_grid_needed = self.scenario.features.signals || self.contact_grid.is_none() || sort_now;
        #[cfg(test)]
        let signal_grid_needed = signal_grid_needed || self.reference_resolution;
        if signal_grid_needed {
            self.grid.rebuild(&self.positions);
        }
        if sort_now {
            self.sort_by_cell();
            self.grid.rebuild(&self.positions);
        }
        if let Some(g) = self.contact_grid.as_mut() {
            g.rebuild(&self.positions);
        }
        self.plan_all();
        #[cfg(test)]
        if self.reference_resolution {
            self.resolve_moves_reference();
        } else {
            self.resolve_moves();
        }
        #[cfg(not(test))]
        self.resolve_moves();
        self.exchange_material();
        self.update_all();
        self.step += 1;
        let overlaps: u64 = self.plans.iter().map(|p| p.overlaps as u64).sum();
        self.update_metrics(overlaps);
        observer.on_step(self);
    }

    /// Re-orders the robots' slots into the grid's cell order (the grid must be built on the
    /// current positions), moving each robot's data once along the cycles of the permutation.
    fn sort_by_cell(&mut self) {
        let order = self.grid.cell_order();
        let n = order.len();
        self.sorted.clear();
        self.sorted.resize(n.div_ceil(64), 0);
        let (positions, states, broadcast, ids, sorted) =
            (&mut self.positions, &mut self.states, &mut self.broadcast, &mut self.ids, &mut self.sorted);
        for start in 0..n {
            if sorted[start / 64] >> (start % 64) & 1 == 1 || order[start] as usize == start {
                continue;
            }
            // Slot j receives the robot of slot order[j]; the cycle closes on `start`.
            let held = (positions[start], states[start], broadcast[start], ids[start]);
            let mut j = start;
            loop {
                sorted[j / 64] |= 1 << (j % 64);
                let from = order[j] as usize;
                if from == start {
                    (positions[j], states[j], broadcast[j], ids[j]) = held;
                    break;
                }
                positions[j] = positions[from];
                states[j] = states[from];
                broadcast[j] = broadcast[from];
                ids[j] = ids[from];
                j = from;
            }
        }
        for (k, &robot_id) in self.ids.iter().enumerate() {
            self.slots[robot_id as usize] = k as u32;
        }
    }

    fn plan_all(&mut self) {
        let ctx = PlanContext {
            scenario: &self.scenario,
            world: &self.world,
            tasks: &self.tasks,
            positions: &self.positions,
            states: &self.states,
            broadcast: &self.broadcast,
            ids: &self.ids,
            grid: &self.grid,
            contacts: self.contact_grid.as_ref().unwrap_or(&self.grid),
            step: self.step,
        };
        let f = |(i, plan): (usize, &mut Plan)| *plan = ctx.plan(i as u32);
        if self.parallel {
            self.plans.par_iter_mut().with_min_len(512).enumerate().for_each(f);
        } else {
            self.plans.iter_mut().enumerate().for_each(f);
        }
    }

    fn resolve_moves(&mut self) {
        let r = &self.scenario.robots;
        let contact2 = (2.0 * r.radius) * (2.0 * r.radius);
        let reach = 2.0 * r.radius + r.speed + 1e-3;
        self.pending.clear();
        for (i, (m, plan)) in self.moves.iter_mut().zip(&self.plans).enumerate() {
            *m = MoveFlags { pending: plan.wants_move, ..MoveFlags::default() };
            if plan.wants_move {
                self.pending.push(i as u32);
            }
        }
        self.verdicts.clear();
        self.verdicts.resize(self.pending.len(), Verdict::New);
        for _ in 0..self.scenario.step.move_rounds {
            if self.pending.is_empty() {
                break;
            }
            // One pass per round: a pending robot moves if its target is clear of every robot where
            // it stands now, and of the target of every pending robot of higher priority. Two robots
            // that both move therefore never overlap, and a robot that moves never overlaps one that
            // stays. A refused robot is asked again next round only if what refused it may change:
            // the position of a robot that may still move. Refused by a robot that no longer moves,
            // or by a higher-priority target (which blocks while pending, and by its position once
            // moved), it would be refused in every later round; it is not asked again and stays
            // pending for the others, as if it had been. A robot to retry remembers one robot whose
            // position refused it: while that one has not moved, the answer is the same without
            // asking. Priorities are seeded hashes, computed once per moving robot.
            {
                let grid = self.contact_grid.as_ref().unwrap_or(&self.grid);
                let (positions, plans, moves, ids) = (&self.positions, &self.plans, &self.moves, &self.ids);
                let round = |(&i, verdict): (&u32, &mut Verdict)| {
                    if let Verdict::Retry(blocker) = *verdict {
                        let b = &moves[blocker as usize];
                        if b.pending {
                            // Still where it was: refused again, for good if it will never move.
                            *verdict = if b.stuck { Verdict::Refused } else { Verdict::Retry(blocker) };
                            return;
                        }
                    }
                    let t = plans[i as usize].target;
                    let mut retry = None;
                    let refused_for_good = grid.any_within(t, reach, |j, _, _| {
                        if j == i {
                            return false;
                        }
                        let (ju, other) = (j as usize, &moves[j as usize]);
                        if positions[ju].distance_squared(t) < contact2 {
                            // Only a robot that may still move can clear the way.
                            if !other.pending || other.stuck {
                                return true;
                            }
                            retry = retry.or(Some(j));
                            false
                        } else {
                            // A pending robot of higher priority aiming near `t` blocks it for the
                            // whole step: while pending by its target, once moved by its position.
                            other.pending
                                && plans[ju].target.distance_squared(t) < contact2
                                && (plans[ju].priority, ids[ju]) > (plans[i as usize].priority, ids[i as usize])
                        }
                    });
                    *verdict = match (refused_for_good, retry) {
                        (true, _) => Verdict::Refused,
                        (false, Some(blocker)) => Verdict::Retry(blocker),
                        (false, None) => Verdict::Accepted,
                    };
                };
                if self.parallel {
                    self.pending.par_iter().zip(self.verdicts.par_iter_mut()).with_min_len(512).for_each(round);
                } else {
                    self.pending.iter().zip(self.verdicts.iter_mut()).for_each(round);
                }
            }
            // Commit the accepted moves; the robots to retry stay pending for the next round.
            let mut kept = 0;
            for k in 0..self.pending.len() {
                let i = self.pending[k] as usize;
                let m = &mut self.moves[i];
                match self.verdicts[k] {
                    Verdict::Accepted => {
                        self.positions[i] = self.plans[i].target;
                        m.pending = false;
                        m.accepted = true;
                    }
                    Verdict::Refused => {
                        // Still pending for the others: its target keeps blocking the robots of
                        // lower priority that aim near it, as in every round.
                        m.blocked_by_robot = true;
                        m.stuck = true;
                    }
                    // (`New` cannot remain after a round; kept pending like a retry if it did.)
                    Verdict::Retry(_) | Verdict::New => {
                        m.blocked_by_robot = true;
                        self.pending[kept] = i as u32;
                        self.verdicts[kept] = self.verdicts[k];
                        kept += 1;
                    }
                }
            }
            self.pending.truncate(kept);
            self.verdicts.truncate(kept);
        }
    }

    /// The move resolution as specified, without its shortcuts: every pending robot is asked in
    /// every round, against every robot in reach (the reference the shortcuts must equal).
    #[cfg(test)]
    fn resolve_moves_reference(&mut self) {
        let r = &self.scenario.robots;
        let contact2 = (2.0 * r.radius) * (2.0 * r.radius);
        let reach = 2.0 * r.radius + r.speed + 1e-3;
        for (m, plan) in self.moves.iter_mut().zip(&self.plans) {
            *m = MoveFlags { pending: plan.wants_move, ..MoveFlags::default() };
        }
        let n = self.positions.len();
        for _ in 0..self.scenario.step.move_rounds {
            let accepted: Vec<bool> = (0..n)
                .map(|i| {
                    if !self.moves[i].pending {
                        return false;
                    }
                    let t = self.plans[i].target;
                    let mut clear = true;
                    self.grid.for_each_within(t, reach, |j, _, _| {
                        let j = j as usize;
                        if j != i
                            && (self.positions[j].distance_squared(t) < contact2
                                || (self.moves[j].pending
                                    && self.plans[j].target.distance_squared(t) < contact2
                                    && (self.plans[j].priority, self.ids[j]) > (self.plans[i].priority, self.ids[i])))
                        {
                            clear = false;
                        }
                    });
                    clear
                })
                .collect();
            for (i, &acc) in accepted.iter().enumerate() {
                let m = &mut self.moves[i];
                if acc {
                    self.positions[i] = self.plans[i].target;
                    m.pending = false;
                    m.accepted = true;
                } else if m.pending {
                    m.blocked_by_robot = true;
                }
            }
        }
    }

    /// Extraction at the mines (shared by the loaders when saturated), unloading, energy.
    fn exchange_material(&mut self) {
        let r = self.scenario.robots;
        self.loaders.iter_mut().for_each(|c| *c = 0);
        // The robots that load or unload, taken in id order: how a mine shared by several robots
        // is divided, and the totals, do not depend on the memory order.
        let unload = Activity::Task(ExtractorTask::Unload.id());
        self.pending.clear();
        for (k, plan) in self.plans.iter().enumerate() {
            if plan.load_mine != NO_MINE {
                self.loaders[plan.load_mine as usize] += 1;
            }
            if plan.load_mine != NO_MINE || plan.activity == unload {
                self.pending.push(k as u32);
            }
        }
        let ids = &self.ids;
        self.pending.sort_unstable_by_key(|&k| ids[k as usize]);
        for &k in &self.pending {
            let (plan, s) = (&mut self.plans[k as usize], &mut self.states[k as usize]);
            if plan.load_mine != NO_MINE {
                let mine = &mut self.world.mines[plan.load_mine as usize];
                let n = self.loaders[plan.load_mine as usize].max(1) as f32;
                let share = (mine.max_rate / n).min(r.extraction_rate);
                let e = share.min(mine.volume).min(r.load_max - s.load).max(0.0);
                mine.volume = (mine.volume - e).max(0.0);
                s.load += e;
                plan.extracted = e;
                self.metrics.extracted += e as f64;
            }
            if plan.activity == unload {
                let u = s.load.min(r.unload_rate);
                s.load -= u;
                self.metrics.delivered += u as f64;
            }
        }
    }

    fn update_all(&mut self) {
        let ctx = UpdateContext {
            robots: &self.scenario.robots,
            model: &self.scenario.model,
            features: &self.scenario.features,
            step_params: &self.scenario.step,
            tasks: &self.tasks,
            world: &self.world,
            positions: &self.positions,
            plans: &self.plans,
            moves: &self.moves,
        };
        let f = |(i, (s, b)): (usize, (&mut RobotState, &mut Broadcast))| ctx.update(i, s, b);
        if self.parallel {
            self.states.par_iter_mut().zip(self.broadcast.par_iter_mut()).with_min_len(512).enumerate().for_each(f);
        } else {
            self.states.iter_mut().zip(self.broadcast.iter_mut()).enumerate().for_each(f);
        }
    }

    fn update_metrics(&mut self, new_overlaps: u64) {
        let m = &mut self.metrics;
        m.step = self.step;
        m.overlaps += new_overlaps;
        m.activities = [0; crate::frame::ACTIVITY_KINDS];
        let (mut p, mut i, mut carried) = (0.0f64, 0.0f64, 0.0f64);
        let (mut emitting, mut at_mines, mut exhausted) = (0u32, 0u32, 0u32);
        for s in &self.states {
            p += s.personal as f64;
            i += s.signal.intensity as f64;
            carried += s.load as f64;
            emitting += s.emitting as u32;
            at_mines += (s.mine != NO_MINE) as u32;
            exhausted += (s.energy <= 0.0) as u32;
            m.activities[activity_index(s.activity)] += 1;
        }
        let n = self.states.len().max(1) as f64;
        m.mean_personal = p / n;
        m.mean_interactive = i / n;
        m.carried = carried;
        m.emitting = emitting;
        m.at_mines = at_mines;
        m.exhausted = exhausted;
        m.mine_volume_left = self.world.mine_volume_left();
        if at_mines > 0 && m.first_arrival.is_none() && self.step > 0 {
            m.first_arrival = Some(self.step);
        }
    }
}

struct PlanContext<'a> {
    scenario: &'a Scenario,
    world: &'a World,
    tasks: &'a ExtractorTasks,
    positions: &'a [Vec2],
    states: &'a [RobotState],
    broadcast: &'a [Broadcast],
    ids: &'a [u32],
    grid: &'a NeighbourGrid,
    /// The grid that answers contact queries: the contact grid in dense worlds, else `grid`.
    contacts: &'a NeighbourGrid,
    step: u64,
}

impl PlanContext<'_> {
    /// Sense and decide (Algorithm 1) for robot `i`, on the state of step `t`.
    fn plan(&self, i: u32) -> Plan {
        let sc = self.scenario;
        let (r, model, features) = (&sc.robots, &sc.model, &sc.features);
        let p = self.positions[i as usize];
        let s = &self.states[i as usize];
        let robot_id = self.ids[i as usize];
        let mut rng = robot_rng(sc.seed, self.step, robot_id);

        // Sense the signals (and check the invariant: no robot closer than a diameter; no robot can
        // touch an obstacle, since every start position and accepted target is checked free).
        let contact2 = (2.0 * r.radius) * (2.0 * r.radius);
        let followed_source = s.followed.map(|f| f.source);
        let mut summary = SignalSummary::default();
        let mut overlaps = 0u32;
        let sense_signals = features.signals;
        let (broadcast, ids) = (self.broadcast, self.ids);
        // Without signals only the contact check needs the neighbours: ask for those in contact.
        let (grid, range) = if sense_signals { (self.grid, r.signal_range) } else { (self.contacts, 2.0 * r.radius) };
        grid.for_each_within(p, range, |j, q, d2| {
            if j == i {
                return;
            }
            if j > i && d2 < contact2 {
                overlaps += 1;
            }
            let b = broadcast[j as usize];
            if sense_signals && b.emitting {
                summary.add(
                    PerceivedSignal { source: ids[j as usize], offset: q - p, signal: b.signal },
                    followed_source,
                    model.k_altruism,
                    model.min_signal_distance,
                );
            }
        });

        // Sense the mines and the base.
        let mut sighting: Option<(f32, Vec2)> = None;
        let mut at_mine = NO_MINE;
        let mut in_empty_mine = false;
        for &k in self.world.mines_near(p) {
            let m = &self.world.mines[k as usize];
            let offset = m.position - p;
            let d = offset.length();
            if d <= m.radius {
                if m.volume > 0.0 {
                    at_mine = k;
                } else {
                    in_empty_mine = true;
                }
            }
            if m.volume > 0.0 && d <= r.perception_range + m.radius && sighting.is_none_or(|(best, _)| d < best) {
                sighting = Some((d, offset));
            }
        }
        let (to_base, base_distance) = self.world.base_signal_at(p);
        let at_base = p.distance(self.world.base.position) <= self.world.base.radius;
        let energy_to_base = base_distance * r.energy_per_distance + base_distance / r.speed * r.energy_per_step;

        // The explore heading: a correlated random walk, with the wall reaction after a cut step.
        let exploring = s.activity == Activity::Task(ExtractorTask::Explore.id());
        let heading = if exploring && s.wall_cut {
            match r.wall_reaction {
                WallReaction::NewHeading => random_heading(&mut rng),
                WallReaction::Reflect => match self.world.raster.nearest_obstacle(p, r.radius + r.speed) {
                    Some(to_wall) if to_wall.length_squared() > 0.0 => {
                        let n = to_wall.normalize();
                        let reflected = s.heading - 2.0 * s.heading.dot(n) * n;
                        explore_heading(reflected, sc.extractor.explore_turn, &mut rng)
                    }
                    _ => random_heading(&mut rng),
                },
                WallReaction::Keep => explore_heading(s.heading, sc.extractor.explore_turn, &mut rng),
            }
        } else {
            explore_heading(s.heading, sc.extractor.explore_turn, &mut rng)
        };

        let perception = ExtractorPerception {
            current: s.activity,
            energy: s.energy,
            energy_max: r.energy_max,
            energy_to_base,
            load: s.load,
            load_max: r.load_max,
            at_base,
            to_base,
            at_mine: at_mine != NO_MINE,
            mine: sighting.map(|(d, offset)| MineSighting {
                offset,
                closeness: (1.0 - d / (r.perception_range + 1e-6)).clamp(0.0, 1.0),
            }),
            heading,
        };
        let mut candidates =
            [Candidate { task: 0, survival: false, motion: false, triggered: false, intensity: 0.0, goal: Vec2::ZERO };
                7];
        self.tasks.evaluate(&perception, &mut candidates);
        let state = SelectionState {
            current: s.activity,
            followed: s.followed,
            personal: s.personal,
            altruism_blocked: s.altruism_blocked,
            calling: s.emitting && s.signal.is_attractive(),
        };
        let decision = select(&state, &candidates, &summary, model, features.signals && features.altruism_goal);
        let exploring_now = decision.activity == Activity::Task(ExtractorTask::Explore.id());

        let mut plan = Plan {
            priority: 0,
            origin: p,
            target: p,
            goal: decision.goal,
            heading,
            activity: decision.activity,
            followed: decision.followed,
            rising_call: decision.call.filter(|c| c.signal.is_attractive()).map(|c| c.signal.intensity),
            side: s.side,
            wants_move: false,
            wall_cut: false,
            in_empty_mine,
            load_mine: if decision.activity == Activity::Task(ExtractorTask::LoadContainer.id()) {
                at_mine
            } else {
                NO_MINE
            },
            overlaps,
            extracted: 0.0,
        };
        if decision.motion && s.energy > 0.0 {
            let reach = model.obstacle_safety_distance.max(r.radius + r.speed);
            let to_obstacle = self.world.raster.nearest_obstacle(p, reach);
            let m = motion(model, features, decision.goal, summary.repulsion, to_obstacle, s.side);
            plan.side = m.side;
            // Reading: an explorer that slides along an obstacle takes the sliding direction as its
            // new heading, so that the random walk goes on along the wall instead of pressing into it.
            if exploring_now && m.obstacle != Vec2::ZERO {
                plan.heading = m.velocity.normalize_or(heading);
            }
            let displacement = m.velocity.clamp_length_max(1.0) * r.speed;
            if displacement.length_squared() > 0.0 {
                // Stop at a wall, without sliding: sliding is the model's V_obs, not the physics'.
                let mut target = p;
                for scale in [1.0, 0.5, 0.25] {
                    let t = p + displacement * scale;
                    if self.world.raster.disc_is_free(t, r.radius) {
                        target = t;
                        break;
                    }
                    plan.wall_cut = true;
                }
                plan.target = target;
                plan.wants_move = target != p;
                if plan.wants_move {
                    plan.priority = priority(sc.seed, self.step, robot_id);
                }
            }
        }
        plan
    }
}

struct UpdateContext<'a> {
    robots: &'a RobotParams,
    model: &'a ModelParams,
    features: &'a Features,
    step_params: &'a StepParams,
    tasks: &'a ExtractorTasks,
    world: &'a World,
    positions: &'a [Vec2],
    plans: &'a [Plan],
    moves: &'a [MoveFlags],
}

impl UpdateContext<'_> {
    /// `P`, `I`, energy and the robot's memory after the move (§4.1).
    fn update(&self, i: usize, s: &mut RobotState, published: &mut Broadcast) {
        let (r, plan, mv) = (self.robots, &self.plans[i], &self.moves[i]);
        let p = self.positions[i];
        let displacement = p - plan.origin;
        let moved = displacement.length() > self.step_params.still_fraction * r.speed;

        // Energy: a running cost and a cost per distance; recharge at the base.
        s.energy -= r.energy_per_step + r.energy_per_distance * displacement.length();
        if plan.activity == Activity::Task(ExtractorTask::Recharge.id()) {
            s.energy += r.recharge_rate;
        }
        s.energy = s.energy.clamp(0.0, r.energy_max);

        // Personal satisfaction.
        let outcome = Outcome {
            moved,
            motion: displacement,
            goal: plan.goal,
            extracted: plan.extracted,
            rate: r.extraction_rate,
        };
        let rule = personal_rule_of(self.tasks.tasks(), plan.activity);
        s.personal = personal_update(rule, s.personal, &outcome, self.model.k_personal);

        // Interactive satisfaction.
        let loading = plan.load_mine != NO_MINE;
        let room_before = r.load_max - (s.load - plan.extracted);
        let wanted = r.extraction_rate.min(room_before);
        let served = loading && plan.extracted >= wanted * (1.0 - 1e-3);
        let events = ExtractorEvents {
            loading_served: served,
            mine_trouble: (loading && !served) || plan.in_empty_mine,
            hindered: plan.wants_move && !mv.accepted && mv.blocked_by_robot,
            rising_call: plan.rising_call.filter(|_| self.model.relay_calls),
        };
        let (intensity, emitting) = interactive_update(
            s.signal.intensity,
            extractor_interaction(&events),
            self.model.k_interactive,
            self.model.k_interactive_relax,
        );
        s.signal = s.signal.advance(intensity);
        s.emitting = emitting && self.features.signals;

        s.velocity = displacement;
        s.heading = plan.heading;
        s.activity = plan.activity;
        s.followed = plan.followed;
        s.side = plan.side;
        s.wall_cut = plan.wall_cut;
        s.altruism_blocked = plan.activity == Activity::Altruism && !moved;
        s.mine = self
            .world
            .mines_near(p)
            .iter()
            .copied()
            .find(|&k| {
                let m = &self.world.mines[k as usize];
                m.volume > 0.0 && p.distance(m.position) <= m.radius
            })
            .unwrap_or(NO_MINE);
        // Publish: the back buffer becomes what neighbours sense next step.
        *published = Broadcast { signal: s.signal, emitting: s.emitting };
    }
}

/// The side of the contact grid's cells, when robots are dense: a contact query's reach, so that
/// a query reads 2×2 to 3×3 small cells. Dense means less free space per robot than a quarter
/// of a signal cell; sparser worlds answer contact queries from the signal grid, whose cells then
/// hold about a robot each (a fine grid over them would cost memory for empty cells).
fn contact_cell(r: &RobotParams, free_cells: u64, cell_size: f32, grid_cell: f32) -> Option<f32> {
    let reach = 2.0 * r.radius + r.speed;
    let free_area = free_cells as f32 * cell_size * cell_size;
    let spacing = (free_area / r.count.max(1) as f32).sqrt();
    (spacing.is_finite() && spacing < 0.5 * grid_cell && reach < 0.5 * grid_cell).then_some(reach)
}

/// The first robot of each placement cell (`u32::MAX`: none): a dense table over the start area
/// when it has few cells per robot (small, crowded starts like the corridor's), else a hash map
/// of the cells in use (a start area over a whole large map).
enum CellHeads {
    Dense { x0: i64, y0: i64, columns: i64, rows: i64, heads: Vec<u32> },
    Sparse(std::collections::HashMap<(i64, i64), u32>),
}

impl CellHeads {
    fn new(lo: (i64, i64), hi: (i64, i64), robots: usize) -> CellHeads {
        let (columns, rows) = (hi.0 - lo.0 + 1, hi.1 - lo.1 + 1);
        let cells = columns.saturating_mul(rows);
        if (1..=16 * robots as i64 + 4096).contains(&cells) {
            CellHeads::Dense { x0: lo.0, y0: lo.1, columns, rows, heads: vec![u32::MAX; cells as usize] }
        } else {
            CellHeads::Sparse(std::collections::HashMap::with_capacity(robots))
        }
    }

    fn get(&self, (x, y): (i64, i64)) -> u32 {
        match self {
            CellHeads::Dense { x0, y0, columns, rows, heads } => {
                let (dx, dy) = (x - x0, y - y0);
                if (0..*columns).contains(&dx) && (0..*rows).contains(&dy) {
                    heads[(dy * columns + dx) as usize]
                } else {
                    u32::MAX
                }
            }
            CellHeads::Sparse(map) => map.get(&(x, y)).copied().unwrap_or(u32::MAX),
        }
    }

    /// Makes `id` the first of its cell; returns the previous first.
    fn insert(&mut self, (x, y): (i64, i64), id: u32) -> u32 {
        match self {
            CellHeads::Dense { x0, y0, columns, heads, .. } => {
                let slot = &mut heads[((y - *y0) * *columns + (x - *x0)) as usize];
                std::mem::replace(slot, id)
            }
            CellHeads::Sparse(map) => map.insert((x, y), id).unwrap_or(u32::MAX),
        }
    }
}

/// Random, non-overlapping start positions on free space inside the start disc.
fn place_robots(scenario: &Scenario, world: &World) -> Result<Vec<Vec2>, SimError> {
    let r = &scenario.robots;
    let n = r.count as usize;
    let start = &scenario.world.start;
    let centre = Vec2::from(start.position);
    let size = world.raster.world_size();
    let contact2 = (2.0 * r.radius) * (2.0 * r.radius);
    if !start.positions.is_empty() {
        let placed: Vec<Vec2> = start.positions.iter().map(|&p| Vec2::from(p)).collect();
        for (k, &p) in placed.iter().enumerate() {
            if !world.raster.disc_is_free(p, r.radius) {
                return Err(SimError::Placement(format!(
                    "world.start.positions[{k}] = [{}, {}]: the robot would overlap an obstacle",
                    p.x, p.y
                )));
            }
            if let Some(j) = placed[..k].iter().position(|q| q.distance_squared(p) < contact2) {
                return Err(SimError::Placement(format!("world.start.positions[{k}] overlaps positions[{j}]")));
            }
        }
        return Ok(placed);
    }
    let lo = (centre - start.radius).max(Vec2::splat(r.radius));
    let hi = (centre + start.radius).min(size - r.radius);
    if !(lo.x < hi.x && lo.y < hi.y) {
        return Err(SimError::Placement(format!(
            "world.start (centre [{}, {}], radius {}) does not overlap the map",
            centre.x, centre.y, start.radius
        )));
    }
    let mut rng = Pcg32::seed_from_u64(mix(scenario.seed ^ 0x0050_4C41_4345));
    // Robots placed so far, bucketed by cells of one diameter in linked lists: insertion is O(1)
    // and a candidate checks the 3×3 cells around it, so placing a million robots costs about a
    // million checks (a grid over the whole map would be rebuilt again and again).
    let cell = (2.0 * r.radius).max(1e-3);
    let key =
        |p: Vec2| -> (i64, i64) { (crate::raster::floor_to_i64(p.x / cell), crate::raster::floor_to_i64(p.y / cell)) };
    let mut heads = CellHeads::new(key(lo), key(hi), n);
    let mut next: Vec<u32> = Vec::with_capacity(n);
    let mut placed: Vec<Vec2> = Vec::with_capacity(n);
    let budget = 200 * n as u64 + 10_000;
    let mut tries = 0u64;
    while placed.len() < n {
        tries += 1;
        if tries > budget {
            return Err(SimError::Placement(format!(
                "the start area has room for only {} of {} robots (world.start radius {})",
                placed.len(),
                n,
                start.radius
            )));
        }
        let q = Vec2::new(rng.random_range(lo.x..=hi.x), rng.random_range(lo.y..=hi.y));
        if q.distance(centre) > start.radius || !world.raster.disc_is_free(q, r.radius) {
            continue;
        }
        let (cx, cy) = key(q);
        let mut clear = true;
        'cells: for dy in -1..=1 {
            for dx in -1..=1 {
                let mut k = heads.get((cx + dx, cy + dy));
                while k != u32::MAX {
                    if placed[k as usize].distance_squared(q) < contact2 {
                        clear = false;
                        break 'cells;
                    }
                    k = next[k as usize];
                }
            }
        }
        if clear {
            let id = placed.len() as u32;
            placed.push(q);
            next.push(heads.insert((cx, cy), id));
        }
    }
    Ok(placed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_contact_grid_changes_no_result() {
        // The corridor is dense enough for a contact grid; without it the signal grid answers the
        // same contact queries, and every robot must end in the same state, to the bit. Without
        // signals the sensing step also asks the contact grid (for the contact check only).
        for signals in [true, false] {
            let mut scenario = Scenario::builtin("corridor").expect("built in");
            scenario.features.signals = signals;
            let mut with = Simulation::new(&scenario).expect("builds");
            assert!(with.contact_grid.is_some(), "the corridor should use a contact grid");
            let mut without = with.clone();
            without.contact_grid = None;
            with.run(400, &mut ());
            without.run(400, &mut ());
            assert_eq!(with.positions, without.positions);
            assert_eq!(with.states, without.states);
            assert_eq!(with.metrics().first_arrival, without.metrics().first_arrival);
        }
    }

    #[test]
    fn sparse_worlds_use_the_signal_grid_for_contacts() {
        let scenario = Scenario::builtin("extractor").expect("built in");
        assert!(Simulation::new(&scenario).expect("builds").contact_grid.is_none());
    }

    /// Every robot's position and state, by id.
    fn by_id(sim: &Simulation) -> Vec<(Vec2, RobotState)> {
        let robots = sim.robots();
        (0..robots.len() as u32).map(|id| (robots.position(id), *robots.state(id))).collect()
    }

    #[test]
    fn the_memory_order_changes_no_result_without_repulsion_sums() {
        // Ids, generators and priorities follow the robots when they are re-sorted; without the
        // repulsion sum of eq. 2 (whose order of addition follows memory) nothing else can tell.
        let mut scenario = Scenario::builtin("corridor").expect("built in");
        scenario.features.repulsion = false;
        let mut runs: Vec<Simulation> = [0, 1, 7, 16]
            .iter()
            .map(|&every| {
                let mut s = scenario.clone();
                s.step.sort_every = every;
                Simulation::new(&s).expect("builds")
            })
            .collect();
        for sim in &mut runs {
            sim.run(300, &mut ());
        }
        assert!(runs[1].ids != (0..30).collect::<Vec<u32>>(), "the robots were re-ordered");
        for sim in &runs[1..] {
            assert_eq!(by_id(sim), by_id(&runs[0]));
            assert_eq!(sim.metrics().first_arrival, runs[0].metrics().first_arrival);
        }
        // Frames list the robots by id whatever the memory order.
        let frame = runs[1].frame();
        for (k, r) in frame.robots.iter().enumerate() {
            assert_eq!(r.robot_id, k as u32);
            assert_eq!(r.position, runs[0].robots().position(k as u32));
        }
    }

    #[test]
    fn a_re_sort_puts_the_robots_in_cell_order_and_keeps_the_id_maps_inverse() {
        let mut s = Scenario::builtin("extractor-large").expect("built in");
        s.set_robot_count(2_000);
        s.step.sort_every = 5;
        let mut sim = Simulation::new(&s).expect("builds");
        sim.run(11, &mut ());
        for (slot, &id) in sim.ids.iter().enumerate() {
            assert_eq!(sim.slots[id as usize] as usize, slot);
        }
        // Sorted at the start of step 10, one move ago (a move is at most 0.5, a cell is 8): along
        // the slots, the grid cell (row-major) almost never goes down.
        let cell = sim.grid.cell_size();
        let columns = (sim.world.raster.world_size().x / cell).ceil() as u64;
        let cell_of = |p: Vec2| (p.y / cell) as u64 * columns + (p.x / cell) as u64;
        let descents = sim.positions.windows(2).filter(|w| cell_of(w[1]) < cell_of(w[0])).count();
        assert!(descents * 20 < sim.ids.len(), "{descents} descents in {} slots", sim.ids.len());
        let unsorted =
            Simulation::new(&Scenario { step: StepParams { sort_every: 0, ..s.step }, ..s.clone() }).expect("builds");
        let before = unsorted.positions.windows(2).filter(|w| cell_of(w[1]) < cell_of(w[0])).count();
        assert!(before * 3 > unsorted.ids.len(), "placement order is random: {before} descents");
    }

    #[test]
    fn the_shortcuts_of_the_move_resolution_change_no_move() {
        // Dense jams (the corridor, all four robot types) and the open extractor: the resolution
        // with its shortcuts (lists, refusals for good, remembered blockers) against the plain
        // rounds, to the bit.
        let corridor = Scenario::builtin("corridor").expect("built in");
        let mut cases = vec![Scenario::builtin("extractor").expect("built in")];
        for (sliding, signals, repulsion) in [(false, false, false), (true, false, false), (true, true, true)] {
            let mut s = corridor.clone();
            s.features.sliding = sliding;
            s.features.signals = signals;
            s.features.repulsion = repulsion;
            cases.push(s);
        }
        for s in cases {
            let mut fast = Simulation::new(&s).expect("builds");
            let mut plain = fast.clone();
            plain.reference_resolution = true;
            for step in 0..300 {
                fast.step(&mut ());
                plain.step(&mut ());
                assert_eq!(fast.positions, plain.positions, "{} at step {step}", s.name);
                assert_eq!(fast.states, plain.states, "{} at step {step}", s.name);
            }
        }
    }
}
