//! The synchronous step: every robot senses the state of step `t` and decides (in parallel, on
//! read-only state), the physics resolves the moves, the behaviour's serial exchange runs in id
//! order, then every robot updates `P`, `I` and its own state. Signals are double-buffered: robots
//! sense the published broadcast of step `t` while their new signals are written apart and
//! published at the end of the step, so the order in which robots are processed cannot matter.

use crate::seeding::StepRng;
use altruist_model::{Features, ModelParams};
use glam::Vec2;
use rayon::prelude::*;

use crate::SimError;
use crate::physics::continuous::ContinuousDiscs;
use crate::physics::dispatch::PhysicsModel;
use crate::physics::periodic::PeriodicPoints;
use crate::physics::pixel::PixelGrid;
use crate::physics::{MoveContext, MoveRequest, Physics};
use crate::scenario::placement::place_robots;
use crate::scenario::world::{World, builtin_raster};
use crate::scenario::{PhysicsKind, Scenario};
use crate::seeding::{START_STREAM, StepPriorities, stream_seed};
use crate::space::grid::NeighbourGrid;
use crate::space::ids::{RobotId, Slot};
use crate::space::neighbours::{BySlot, LANES};
use crate::space::raster::Raster;
use crate::space::robots::{Broadcast, Columns, RobotState, RobotsView};
use crate::space::simd::{SimdError, SimdPath};
use crate::step::behaviour::{BatchPass, Behaviour, Env, ExchangeRobots, FastPaths, in_batches, in_lanes};
use crate::step::metrics::{Merge, SwarmMetrics, SwarmTally};
use crate::step::network::SignalNetwork;
use crate::step::plan::Plan;
use crate::step::sense::SenseContext;
use crate::step::update::UpdateContext;

/// Re-sort the robots into grid-cell order every this many steps, unless told otherwise.
pub const DEFAULT_SORT_EVERY: u32 = 16;

/// The signal grid (cells of the signal range, or of a move when that is longer) and the
/// scenario's physics on `world`: what a simulation and a robot deciding elsewhere
/// (`step/remote.rs`) both sense and aim with.
pub(super) fn grid_and_physics(scenario: &Scenario, world: &World) -> (NeighbourGrid, PhysicsModel) {
    let r = &scenario.robots;
    let grid_cell = r.signal_range.max(2.0 * r.radius + r.speed);
    let grid = NeighbourGrid::new(world.raster.world_size(), grid_cell);
    let physics = match scenario.world.physics {
        PhysicsKind::Continuous => PhysicsModel::Continuous(ContinuousDiscs::new(world, r, grid_cell)),
        PhysicsKind::Periodic => PhysicsModel::Periodic(PeriodicPoints::new(world, r)),
        PhysicsKind::Pixel => {
            PhysicsModel::Pixel(PixelGrid::new(world, r, scenario.world.pixel_speed, scenario.world.pixel_moves))
        }
    };
    (grid, physics)
}

/// Bytes per robot of a simulation, by kind (see [`Simulation::memory_per_robot`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryPerRobot {
    /// What persists from step to step: position, both parts of the state, published signal, id
    /// maps.
    pub state: usize,
    /// Rewritten every step: the plan, the move request, the physics' per-robot arrays (and what a
    /// robot sensed in its batch, with its slot, for a behaviour that senses in batches).
    pub scratch: usize,
    /// The neighbour grids' per-robot arrays (robot index, position copy, cell), and the
    /// positions' and behaviour states' copy in slot order for a behaviour that senses its
    /// neighbours.
    pub grids: usize,
}

/// A running simulation of one scenario, with robots of behaviour `B` (the extractor robots of
/// §4.1 unless said otherwise).
#[derive(Clone, Debug)]
pub struct Simulation<B: Behaviour> {
    pub(super) scenario: Scenario,
    pub(super) world: World,
    pub(super) behaviour: B,
    pub(super) robots: Columns<B::State>,
    /// The signal grid: cells of the signal range, rebuilt every step (ordered by id in a cell).
    grid: NeighbourGrid,
    /// The positions and behaviour states in the signal grid's slot order, for a behaviour that
    /// senses its neighbours (empty otherwise).
    by_slot: BySlot<B::State>,
    /// What each robot sensed in its batch, in slot order, and each robot's slot (for a behaviour
    /// that senses in batches; empty otherwise).
    batch_scratch: Vec<B::Scratch>,
    slot_of_robot: Vec<u32>,
    pub(super) physics: PhysicsModel,
    pub(super) plans: Vec<Plan<B::Scratch>>,
    pub(super) requests: Vec<MoveRequest>,
    /// Whether each robot takes part in this step's exchange ([`Behaviour::takes_part`]: 1, else
    /// 0), and the slots of those that do.
    pub(super) takes_part: Vec<u8>,
    taking_part: Vec<Slot>,
    pub(super) step: u64,
    swarm: SwarmMetrics,
    metrics: B::Metrics,
    parallel: bool,
    /// Sense in SIMD lanes where the behaviour can ([`crate::fast::Lanes`]).
    lanes: bool,
    /// The instruction set of the batch scan ([`crate::fast::Batches`]).
    simd: SimdPath,
    sort_every: u32,
    /// A step begun by `begin_remote_step` waits for its commands (`step/remote.rs`).
    pub(super) remote_begun: bool,
    /// The network the signals travel over, when it is not the paper's ideal one.
    pub(super) network: Option<SignalNetwork>,
    /// How many times the robots were re-ordered (their ids, the signal grid's keys, moved to
    /// other slots): a grid rebuilt on the same count may keep its slots.
    reorders: u64,
}

impl<B: Behaviour> Simulation<B> {
    /// A simulation of `scenario` with robots of `behaviour`, on the scenario's built-in map.
    pub fn with_behaviour(scenario: &Scenario, behaviour: B) -> Result<Simulation<B>, SimError> {
        match builtin_raster(&scenario.world.map)? {
            Some(raster) => Simulation::with_behaviour_on(scenario, raster, behaviour),
            None => Err(SimError::MapNotLoaded),
        }
    }

    /// A simulation of `scenario` with robots of `behaviour`, on `raster`.
    pub fn with_behaviour_on(scenario: &Scenario, raster: Raster, behaviour: B) -> Result<Simulation<B>, SimError> {
        scenario.validate().map_err(SimError::Param)?;
        let tasks = altruist_model::TaskSet::tasks(Behaviour::tasks(&behaviour)).len();
        let capacity = B::Candidates::default().as_ref().len();
        if tasks > capacity {
            return Err(SimError::TooManyTasks { tasks, capacity });
        }
        let signals = scenario.features.signals;
        if !B::SATISFACTION && (tasks > 1 || signals) {
            return Err(SimError::SatisfactionRead { tasks, signals });
        }
        // Fail fast, before O(robots) work, when the start area cannot hold the robots.
        crate::scenario::capacity::check_start_capacity(scenario, &raster)?;
        let world = World::new(scenario, raster)?;
        let r = &scenario.robots;
        let n = r.count as usize;
        let positions = place_robots(scenario, &world)?;
        let mut rng = StepRng::seed_from_u64(stream_seed(scenario.seed, START_STREAM));
        let (states, own): (Vec<RobotState>, Vec<B::State>) = (0..n as u32)
            .map(|robot_id| {
                let (activity, own) = behaviour.start(scenario, RobotId(robot_id), &mut rng);
                (RobotState::at_rest(activity), own)
            })
            .unzip();
        let (grid, physics) = grid_and_physics(scenario, &world);
        let network = SignalNetwork::new(scenario.network, scenario.seed, n);
        if network.is_some() && physics.periodic() {
            return Err(SimError::Param(altruist_model::ParamError::out_of_range(
                "network.delay",
                scenario.network.delay as f64,
                "the ideal network (loss 0, delay 0) on a periodic world",
            )));
        }
        let mut sim = Simulation {
            behaviour,
            robots: Columns::new(positions, states, own),
            grid,
            by_slot: BySlot::default(),
            batch_scratch: Vec::new(),
            slot_of_robot: Vec::new(),
            physics,
            plans: vec![Plan::default(); n],
            requests: vec![MoveRequest::default(); n],
            takes_part: vec![0; n],
            // Room for every robot from the start: the exchange's list never grows in a step.
            taking_part: Vec::with_capacity(n),
            step: 0,
            swarm: SwarmMetrics::default(),
            metrics: B::Metrics::default(),
            parallel: n >= 4096,
            lanes: true,
            simd: SimdPath::detect(),
            sort_every: DEFAULT_SORT_EVERY,
            reorders: 0,
            remote_begun: false,
            network,
            scenario: scenario.clone(),
            world,
        };
        let mut tally = (SwarmTally::of(&sim.robots.states), B::Tally::default());
        for (s, own) in sim.robots.states.iter().zip(&sim.robots.own) {
            sim.behaviour.tally(&mut tally.1, s, own);
        }
        sim.finish_metrics(tally, true);
        Ok(sim)
    }

    /// Runs the sense, move and update phases on rayon's pool (`true`) or on this thread. The
    /// results are the same to the bit. (default: parallel from 4,096 robots)
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
    }

    /// Senses and plans eight robots at a time in SIMD lanes, where the behaviour can
    /// ([`crate::fast::Lanes`]), or every robot alone: the scalar reference. Results do
    /// not depend on it. (default: true)
    pub fn set_sensing_in_lanes(&mut self, lanes: bool) {
        self.lanes = lanes;
    }

    /// Runs the batch scan ([`crate::fast::Batches`]) on `path`'s instructions, or says that this
    /// CPU cannot. Results do not depend on it. (default: the widest the CPU has,
    /// [`SimdPath::detect`])
    pub fn set_simd_path(&mut self, path: SimdPath) -> Result<(), SimdError> {
        self.simd = path.checked()?;
        Ok(())
    }

    /// The instruction set the batch scan runs on.
    pub fn simd_path(&self) -> SimdPath {
        self.simd
    }

    /// Re-sorts the robots in memory into grid-cell order every `every` steps (0: never), for
    /// speed at large counts. Results do not depend on it. (default: 16)
    pub fn set_sort_every(&mut self, every: u32) {
        self.sort_every = every;
    }

    /// How often the robots are re-sorted in memory (0: never).
    pub fn sort_every(&self) -> u32 {
        self.sort_every
    }

    /// The scenario being run (with any live changes).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The world: map, base, mines.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The robots' behaviour.
    pub fn behaviour(&self) -> &B {
        &self.behaviour
    }

    /// The robots.
    pub fn robots(&self) -> RobotsView<'_, B::State> {
        self.robots.view()
    }

    /// Steps done.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// The behaviour's totals at the end of the last step.
    pub fn metrics(&self) -> &B::Metrics {
        &self.metrics
    }

    /// The architecture's totals at the end of the last step (in a [`Simulation::run`] of a
    /// behaviour with [`Behaviour::METRICS_OF_STATE`] whose observer reads no totals, the means
    /// and counts are those of its last step; `step` and `overlaps` are every step's).
    pub fn swarm_metrics(&self) -> &SwarmMetrics {
        &self.swarm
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

    /// Replaces robot `robot_id`'s architecture state (not its position), to set up a situation
    /// for a test or a lesson. Out-of-range values are clamped to the model's ranges.
    pub fn set_robot_state(&mut self, robot_id: impl Into<RobotId>, state: RobotState) {
        let Some(&k) = self.robots.slots.get(robot_id.into().index()) else {
            return;
        };
        let mut s = state;
        s.personal = s.personal.clamp(-1.0, 1.0);
        s.signal.intensity = s.signal.intensity.clamp(-1.0, 1.0);
        self.robots.states[k.index()] = s;
        self.robots.broadcast[k.index()] = Broadcast { signal: s.signal, emitting: s.emitting };
    }

    /// Replaces robot `robot_id`'s behaviour state (brought into range by the behaviour).
    pub fn set_robot_own(&mut self, robot_id: impl Into<RobotId>, own: B::State) {
        let Some(&k) = self.robots.slots.get(robot_id.into().index()) else {
            return;
        };
        let mut own = own;
        self.behaviour.sanitize(&self.scenario, &mut own);
        self.robots.own[k.index()] = own;
    }

    /// Runs `steps` steps, reporting each to `observer`. The behaviour's totals are computed at
    /// every step, except those of a behaviour that derives them from the state alone
    /// ([`Behaviour::METRICS_OF_STATE`]): on the steps whose observer reads them
    /// ([`Observer::wants_metrics`]) and on the last.
    pub fn run(&mut self, steps: u64, observer: &mut impl Observer<B>) {
        for k in 0..steps {
            let totals = !B::METRICS_OF_STATE || k + 1 == steps || observer.wants_metrics();
            self.step_with(observer, totals);
        }
    }

    /// Counts the overlaps of the current state (robot pairs closer than a diameter, robots on an
    /// obstacle). The step counts them for the state it starts from; call this after the last step.
    pub fn overlaps_now(&mut self) -> u64 {
        self.grid.rebuild(&self.robots.positions);
        let r = self.scenario.robots.radius;
        let contact2 = (2.0 * r) * (2.0 * r);
        let mut count = 0u64;
        for (i, &p) in self.robots.positions.iter().enumerate() {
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
        self.grid.cell_table_bytes() + self.physics.cell_table_bytes()
    }

    /// Bytes per robot by kind (the map and the grids' cell tables apart).
    pub fn memory_per_robot(&self) -> MemoryPerRobot {
        use std::mem::size_of;
        MemoryPerRobot {
            // Position, both parts of the state, published signal, id and the id's slot.
            state: size_of::<Vec2>()
                + size_of::<RobotState>()
                + size_of::<B::State>()
                + size_of::<Broadcast>()
                + 2 * size_of::<u32>()
                + self.network.as_ref().map_or(0, SignalNetwork::bytes_per_robot),
            // Plan, move request, the exchange's flag and list, the physics' arrays, the re-sort's bit.
            scratch: size_of::<Plan<B::Scratch>>()
                + size_of::<MoveRequest>()
                + size_of::<u8>()
                + size_of::<Slot>()
                + self.physics.bytes_per_robot()
                + 1
                + if in_batches::<B>() { size_of::<B::Scratch>() + size_of::<u32>() } else { 0 },
            // The grids' arrays, and the behaviour states' copy in slot order if it senses them.
            grids: NeighbourGrid::bytes_per_robot()
                + self.physics.grid_bytes_per_robot()
                + if B::SENSES_NEIGHBOURS { BySlot::<B::State>::bytes_per_robot(in_batches::<B>()) } else { 0 },
        }
    }

    /// One synchronous step: sense and decide, move, exchange, update, totals; then `observer` is
    /// told.
    pub fn step(&mut self, observer: &mut impl Observer<B>) {
        self.step_with(observer, true);
    }

    /// [`Simulation::step`], with the totals (but the overlaps) only if `totals`.
    fn step_with(&mut self, observer: &mut impl Observer<B>, totals: bool) {
        self.begin_step();
        self.sense_all();
        self.end_step(observer, totals);
    }

    /// The step before sensing: the signal grid, the re-sort, the physics' preparation, the
    /// batches. `step/remote.rs` runs it too, before the robots decide elsewhere.
    pub(super) fn begin_step(&mut self) {
        let sort_now = self.sort_every > 0 && self.step.is_multiple_of(self.sort_every as u64);
        // The signal grid serves the signals, the contacts when the physics has no grid of its
        // own, and the re-sort; robots without signals in a dense world need only the contacts.
        if self.scenario.features.signals || B::SENSES_NEIGHBOURS || self.physics.needs_step_grid() || sort_now {
            self.grid.rebuild_keyed_as(&self.robots.positions, &self.robots.ids, Some(self.reorders), self.parallel);
        }
        if sort_now {
            self.robots.permute(self.grid.cell_order());
            self.reorders += 1;
            self.grid.rebuild_keyed_as(&self.robots.positions, &self.robots.ids, Some(self.reorders), self.parallel);
        }
        if B::SENSES_NEIGHBOURS {
            let behaviour = &self.behaviour;
            let shown = |s: &RobotState, o: &B::State| B::Fast::shown(behaviour, s, o);
            let robots = (&self.robots.positions[..], &self.robots.states[..], &self.robots.own[..]);
            self.by_slot.copy(self.grid.cell_order(), robots, (shown, in_batches::<B>()), self.parallel);
        }
        self.physics.prepare(&self.robots.positions);
        if let Some(network) = &mut self.network {
            let robots = &self.robots;
            network.record(self.step, &robots.positions, &robots.ids, &robots.broadcast);
        }
        if in_batches::<B>() {
            self.sense_batches();
        }
    }

    /// The step after sensing, from the plans and move requests: move, exchange, update, totals
    /// (only the overlaps unless `totals`), then `observer` is told.
    pub(super) fn end_step(&mut self, observer: &mut impl Observer<B>, totals: bool) {
        let ctx = MoveContext {
            robots: &self.scenario.robots,
            ids: &self.robots.ids,
            grid: &self.grid,
            rounds: self.scenario.step.move_rounds,
            parallel: self.parallel,
        };
        self.physics.execute(&ctx, &self.requests, &mut self.robots.positions);
        self.exchange();
        let tally = self.update_all(totals);
        self.step += 1;
        self.finish_metrics(tally, totals);
        observer.on_step(self);
    }

    /// The behaviour's batch path ([`crate::fast::Batches`]) for every row of cells' robots, eight
    /// at a time, into `batch_scratch`.
    fn sense_batches(&mut self) {
        let n = self.robots.positions.len();
        let order = self.grid.cell_order();
        self.slot_of_robot.resize(n, 0);
        for (slot, &i) in order.iter().enumerate() {
            self.slot_of_robot[i as usize] = slot as u32;
        }
        self.batch_scratch.resize(n, B::Scratch::default());
        let pass = BatchPass {
            env: Env { scenario: &self.scenario, world: &self.world, step: self.step },
            grid: &self.grid,
            robots: &self.robots,
            by_slot: &self.by_slot,
            periodic: self.physics.periodic(),
            parallel: self.parallel,
            simd: self.simd,
        };
        B::Fast::sense_batches(&self.behaviour, &pass, &mut self.batch_scratch);
    }

    fn sense_all(&mut self) {
        let ctx = SenseContext {
            env: Env { scenario: &self.scenario, world: &self.world, step: self.step },
            behaviour: &self.behaviour,
            physics: &self.physics,
            robots: &self.robots,
            grid: &self.grid,
            by_slot: &self.by_slot,
            batch_scratch: &self.batch_scratch,
            slot_of_robot: &self.slot_of_robot,
            contacts: self.physics.contacts().unwrap_or(&self.grid),
            periodic: self.physics.periodic(),
            priorities: self.physics.reads_priorities().then(|| StepPriorities::new(self.scenario.seed, self.step)),
            network: self.network.as_ref(),
        };
        let (plans, requests, takes_part) = (&mut self.plans, &mut self.requests, &mut self.takes_part);
        // Eight robots at a time where it pays: a behaviour that evaluates in lanes, or signals to
        // sense in a bounded world (`SenseContext::sense_signals_lanes`).
        let signals_in_lanes = self.scenario.features.signals && !self.physics.periodic();
        if self.lanes && (in_lanes::<B>() || signals_in_lanes) {
            type Chunks<'a, S> = ((&'a mut [Plan<S>], &'a mut [MoveRequest]), &'a mut [u8]);
            let f = |(k, ((plans, requests), takes_part)): (usize, Chunks<'_, B::Scratch>)| {
                ctx.plan_lanes(k * LANES, plans, requests, takes_part);
            };
            if self.parallel {
                plans
                    .par_chunks_mut(LANES)
                    .zip(requests.par_chunks_mut(LANES))
                    .zip(takes_part.par_chunks_mut(LANES))
                    .with_min_len(64)
                    .enumerate()
                    .for_each(f);
            } else {
                plans
                    .chunks_mut(LANES)
                    .zip(requests.chunks_mut(LANES))
                    .zip(takes_part.chunks_mut(LANES))
                    .enumerate()
                    .for_each(f);
            }
            return;
        }
        type Outputs<'a, S> = ((&'a mut Plan<S>, &'a mut MoveRequest), &'a mut u8);
        let f = |(i, ((plan, request), takes_part)): (usize, Outputs<'_, B::Scratch>)| {
            *takes_part = ctx.plan(i, plan, request) as u8;
        };
        if self.parallel {
            plans
                .par_iter_mut()
                .zip(requests.par_iter_mut())
                .zip(takes_part.par_iter_mut())
                .with_min_len(512)
                .enumerate()
                .for_each(f);
        } else {
            plans.iter_mut().zip(requests.iter_mut()).zip(takes_part.iter_mut()).enumerate().for_each(f);
        }
    }

    fn exchange(&mut self) {
        crate::space::ids::flagged_slots(&self.takes_part, self.parallel, &mut self.taking_part);
        let Simulation { scenario, world, behaviour, robots, plans, metrics, parallel, taking_part, .. } = self;
        let mut view =
            ExchangeRobots { ids: &robots.ids, plans, own: &mut robots.own, taking_part, parallel: *parallel };
        behaviour.exchange(scenario, world, &mut view, metrics);
    }

    /// The update of every robot, with the architecture's and the behaviour's totals tallied as
    /// each robot is updated (one pass over the robots, on the threads of the update).
    fn update_all(&mut self, totals: bool) -> (SwarmTally, B::Tally) {
        let ctx = UpdateContext {
            env: Env { scenario: &self.scenario, world: &self.world, step: self.step },
            physics: &self.physics,
            behaviour: &self.behaviour,
            positions: &self.robots.positions,
            plans: &self.plans,
            requests: &self.requests,
            outcomes: self.physics.outcomes(),
            totals,
        };
        let (states, own, broadcast) = (&mut self.robots.states, &mut self.robots.own, &mut self.robots.broadcast);
        if self.parallel {
            states
                .par_iter_mut()
                .zip(own.par_iter_mut())
                .zip(broadcast.par_iter_mut())
                .with_min_len(512)
                .enumerate()
                .fold(<(SwarmTally, B::Tally)>::default, |mut tally, (i, ((s, o), b))| {
                    ctx.update(i, s, o, b, &mut tally);
                    tally
                })
                .reduce(<(SwarmTally, B::Tally)>::default, |(a, b), (c, d)| (a.merge(c), b.merge(d)))
        } else {
            let mut tally = <(SwarmTally, B::Tally)>::default();
            for (i, ((s, o), b)) in states.iter_mut().zip(own.iter_mut()).zip(broadcast.iter_mut()).enumerate() {
                ctx.update(i, s, o, b, &mut tally);
            }
            tally
        }
    }

    /// The totals at the end of the step: the architecture's from the update's tally, then the
    /// behaviour's (if `behaviour_totals`).
    fn finish_metrics(&mut self, (tally, behaviour_tally): (SwarmTally, B::Tally), totals: bool) {
        let overlaps = self.swarm.overlaps + tally.overlaps();
        if !totals {
            // The means and counts of the last step that computed them, with this step's count.
            (self.swarm.step, self.swarm.overlaps) = (self.step, overlaps);
            return;
        }
        self.swarm = tally.finish(self.step, overlaps);
        let Simulation { behaviour, world, swarm, robots, metrics, parallel, .. } = self;
        behaviour.metrics(world, swarm, &behaviour_tally, robots.view_on(*parallel), metrics);
    }
}

/// Reports from a running simulation of robots of behaviour `B`. Metrics, traces, pictures and
/// the viewer are observers.
pub trait Observer<B: Behaviour> {
    /// Called after every step, with the state at the end of it.
    fn on_step(&mut self, _sim: &Simulation<B>) {}

    /// Whether [`Observer::on_step`] reads the totals ([`Simulation::metrics`], and the means
    /// and counts of [`Simulation::swarm_metrics`]), which [`Simulation::run`] may otherwise leave
    /// uncomputed until its last step ([`Behaviour::METRICS_OF_STATE`]). (default: true)
    fn wants_metrics(&self) -> bool {
        true
    }
}

/// No observer: it reads nothing.
impl<B: Behaviour> Observer<B> for () {
    fn wants_metrics(&self) -> bool {
        false
    }
}

impl<B: Behaviour, X: Observer<B>, Y: Observer<B>> Observer<B> for (X, Y) {
    fn on_step(&mut self, sim: &Simulation<B>) {
        self.0.on_step(sim);
        self.1.on_step(sim);
    }

    fn wants_metrics(&self) -> bool {
        self.0.wants_metrics() || self.1.wants_metrics()
    }
}

impl<B: Behaviour, O: Observer<B>> Observer<B> for Option<O> {
    fn on_step(&mut self, sim: &Simulation<B>) {
        if let Some(o) = self {
            o.on_step(sim);
        }
    }

    fn wants_metrics(&self) -> bool {
        self.as_ref().is_some_and(|o| o.wants_metrics())
    }
}

impl<B: Behaviour, O: Observer<B> + ?Sized> Observer<B> for &mut O {
    fn on_step(&mut self, sim: &Simulation<B>) {
        (**self).on_step(sim);
    }

    fn wants_metrics(&self) -> bool {
        (**self).wants_metrics()
    }
}

#[cfg(test)]
impl<B: Behaviour> Simulation<B> {
    fn discs(&self) -> &ContinuousDiscs {
        match &self.physics {
            PhysicsModel::Continuous(p) => p,
            _ => panic!("not continuous"),
        }
    }

    fn discs_mut(&mut self) -> &mut ContinuousDiscs {
        match &mut self.physics {
            PhysicsModel::Continuous(p) => p,
            _ => panic!("not continuous"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::behaviours::extractor::{Extractor, ExtractorState};

    /// Every robot's position and both parts of its state, by id.
    fn by_id(sim: &Simulation<Extractor>) -> Vec<(Vec2, RobotState, ExtractorState)> {
        sim.robots().by_id().map(|(p, s, own)| (p, *s, *own)).collect()
    }

    #[test]
    fn the_contact_grid_changes_no_result() {
        // The corridor is dense enough for a contact grid; without it the signal grid answers the
        // same contact queries, and every robot must end in the same state, to the bit. Without
        // signals the sensing step also asks the contact grid (for the contact check only).
        for signals in [true, false] {
            let mut scenario = crate::scenario::corridor_on(crate::PhysicsKind::Continuous);
            // A signal range of 8: the signal grid's cells are then wide enough for a contact
            // grid of its own (with the corridor's 3 the signal grid is fine enough itself).
            scenario.robots.signal_range = 8.0;
            scenario.features.signals = signals;
            let mut with = Simulation::new(&scenario).expect("builds");
            assert!(with.discs().has_contact_grid(), "the corridor should use a contact grid");
            let mut without = with.clone();
            without.discs_mut().drop_contact_grid();
            with.run(400, &mut ());
            without.run(400, &mut ());
            assert_eq!(by_id(&with), by_id(&without));
            assert_eq!(with.metrics().first_arrival, without.metrics().first_arrival);
        }
    }

    #[test]
    fn sparse_worlds_use_the_signal_grid_for_contacts() {
        let scenario = Scenario::builtin("extractor").expect("built in");
        assert!(!Simulation::new(&scenario).expect("builds").discs().has_contact_grid());
    }

    #[test]
    fn the_memory_order_changes_no_result_with_repulsion_on() {
        // Ids, generators and priorities follow the robots when they are re-sorted; the signal
        // grid visits a cell's robots by id and the totals are exact sums, so the repulsion of
        // eq. 2 and the metrics are added in an order that does not depend on memory either.
        for name in ["corridor", "extractor"] {
            let scenario = Scenario::builtin(name).expect("built in");
            assert!(scenario.features.repulsion && scenario.features.signals);
            let mut runs: Vec<Simulation<Extractor>> = [0, 1, 7, 16]
                .iter()
                .map(|&every| {
                    let mut sim = Simulation::new(&scenario).expect("builds");
                    sim.set_sort_every(every);
                    sim
                })
                .collect();
            for sim in &mut runs {
                sim.run(300, &mut ());
            }
            let n = scenario.robots.count;
            assert!(runs[1].robots.ids != (0..n).map(RobotId).collect::<Vec<_>>(), "{name}: re-ordered");
            for sim in &runs[1..] {
                assert_eq!(by_id(sim), by_id(&runs[0]), "{name} with sort_every {}", sim.sort_every());
                assert_eq!(sim.metrics(), runs[0].metrics(), "{name} with sort_every {}", sim.sort_every());
            }
            // Frames list the robots by id whatever the memory order.
            let frame = runs[1].frame();
            for (k, r) in frame.robots.iter().enumerate() {
                assert_eq!(r.robot_id, k as u32);
                assert_eq!(r.position, runs[0].robots().position(k as u32));
            }
        }
    }

    #[test]
    fn a_re_sort_puts_the_robots_in_cell_order_and_keeps_the_id_maps_inverse() {
        let mut s = Scenario::builtin("extractor-large").expect("built in");
        s.set_robot_count(2_000);
        let mut sim = Simulation::new(&s).expect("builds");
        sim.set_sort_every(5);
        sim.run(11, &mut ());
        for (slot, &id) in sim.robots.ids.iter().enumerate() {
            assert_eq!(sim.robots.slots[id.index()].index(), slot);
        }
        // Sorted at the start of step 10, one move ago (a move is at most 0.5, a cell is 8): along
        // the slots, the grid cell (row-major) almost never goes down.
        let cell = sim.grid.cell_size();
        let columns = (sim.world.raster.world_size().x / cell).ceil() as u64;
        let cell_of = |p: Vec2| (p.y / cell) as u64 * columns + (p.x / cell) as u64;
        let descents = sim.robots.positions.windows(2).filter(|w| cell_of(w[1]) < cell_of(w[0])).count();
        assert!(descents * 20 < sim.robots.ids.len(), "{descents} descents in {} slots", sim.robots.ids.len());
        let mut unsorted = Simulation::new(&s).expect("builds");
        unsorted.set_sort_every(0);
        let before = unsorted.robots.positions.windows(2).filter(|w| cell_of(w[1]) < cell_of(w[0])).count();
        assert!(before * 3 > unsorted.robots.ids.len(), "placement order is random: {before} descents");
    }

    #[test]
    fn the_shortcuts_of_the_move_resolution_change_no_move() {
        // Dense jams (the corridor, all four robot types) and the open extractor: the resolution
        // with its shortcuts (lists, refusals for good, remembered blockers) against the plain
        // rounds, to the bit.
        let corridor = crate::scenario::corridor_on(crate::PhysicsKind::Continuous);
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
            plain.discs_mut().reference = true;
            for step in 0..300 {
                fast.step(&mut ());
                plain.step(&mut ());
                assert_eq!(fast.robots.positions, plain.robots.positions, "{} at step {step}", s.name);
                assert_eq!(fast.robots.states, plain.robots.states, "{} at step {step}", s.name);
            }
        }
    }

    #[test]
    fn the_lanes_count_the_overlaps_that_robots_sensed_alone_count() {
        // Robots of slots 0..8 pulled together (one batch, scanned at once), six of them in a row
        // 0.3 apart: 12 pairs closer than a diameter.
        let s = Scenario::builtin("extractor").unwrap();
        let overlaps = |lanes: bool| {
            let mut sim = Simulation::new(&s).unwrap();
            sim.set_sensing_in_lanes(lanes);
            let p0 = sim.robots.positions[0];
            for k in 1..8 {
                let gap = if k < 6 { 0.3 } else { 2.0 };
                sim.robots.positions[k] = p0 + Vec2::new(gap * k as f32, 0.0);
            }
            sim.step(&mut ());
            sim.metrics().overlaps
        };
        assert_eq!(overlaps(false), 12);
        assert_eq!(overlaps(true), 12);
    }

    #[test]
    fn the_parallel_exchange_shares_the_mines_as_the_serial_one() {
        // 70,000 robots (the exchange's robots are listed in parallel from 65,536), every third one loading at a
        // mine (a few robots a mine, so that saturated mines are shared) or unloading: the
        // extraction, the loads and the totals must not depend on the threads.
        use crate::behaviours::extractor::NO_MINE;
        use altruist_model::{Activity, extractor::ExtractorTask};
        let mut s = Scenario::builtin("extractor-large").expect("built in");
        s.set_robot_count(70_000);
        let mut serial = Simulation::new(&s).expect("builds");
        let mines = serial.world.mines.len() as u32;
        assert!(mines > 100, "{mines} mines");
        let unload = Activity::Task(ExtractorTask::Unload.id());
        for k in 0..serial.plans.len() {
            let (plan, own) = (&mut serial.plans[k], &mut serial.robots.own[k]);
            own.load = (k % 11) as f32 * 0.3;
            match k % 6 {
                0 | 3 => plan.scratch.load_mine = (k as u32 / 6 * 7919) % mines,
                1 => plan.activity = unload,
                _ => plan.scratch.load_mine = NO_MINE,
            }
            serial.takes_part[k] = (plan.scratch.load_mine != NO_MINE || plan.activity == unload) as u8;
        }
        let mut parallel = serial.clone();
        serial.parallel = false;
        parallel.parallel = true;
        serial.exchange();
        parallel.exchange();
        let volumes =
            |sim: &Simulation<Extractor>| sim.world.mines.iter().map(|m| m.volume.to_bits()).collect::<Vec<_>>();
        let loads = |sim: &Simulation<Extractor>| sim.robots.own.iter().map(|o| o.load.to_bits()).collect::<Vec<_>>();
        let extracted =
            |sim: &Simulation<Extractor>| sim.plans.iter().map(|p| p.scratch.extracted.to_bits()).collect::<Vec<_>>();
        assert_eq!(volumes(&parallel), volumes(&serial));
        assert_eq!(loads(&parallel), loads(&serial));
        assert_eq!(extracted(&parallel), extracted(&serial));
        assert_eq!(parallel.metrics, serial.metrics);
        assert!(serial.metrics.extracted > 0.0 && serial.metrics.delivered > 0.0, "{:?}", serial.metrics);
        // Some mines were shared below their rate: not every loader got the full rate.
        let full = s.robots.extraction_rate.to_bits();
        assert!(extracted(&serial).iter().any(|&e| e != 0 && e != full));
    }

    #[test]
    fn the_periodic_world_wraps_moves_and_signals() {
        // An open 20 × 6 map on the periodic physics; explore headings do not turn.
        let mut s = Scenario::builtin("extractor").expect("built in");
        s.world.map = crate::MapSpec::Ascii { rows: vec![".".repeat(20); 6], cell_size: 1.0 };
        s.world.mines.clear();
        s.world.base = crate::BaseSpec { position: [10.0, 3.0], radius: 0.5 };
        s.world.physics = PhysicsKind::Periodic;
        s.extractor.explore_turn = 0.0;
        s.features.sliding = false;
        s.robots.radius = 0.3;
        s.robots.count = 2;
        let run = |positions: Vec<[f32; 2]>, heading: Vec2, signal: bool| {
            let mut s = s.clone();
            s.world.start.positions = positions;
            let mut sim = Simulation::new(&s).expect("builds");
            if signal {
                let mut a = *sim.robots().state(0);
                a.signal = altruist_model::Signal { intensity: -0.8, variation: -0.2, sign: -1.0 };
                a.emitting = true;
                sim.set_robot_state(0, a);
            }
            let mut own = *sim.robots().own(1);
            own.heading = heading;
            sim.set_robot_own(1, own);
            sim.step(&mut ());
            sim.robots().position(1)
        };
        // A move past the right edge comes back on the left: 19.6 + 0.5 = 20.1 → 0.1.
        let p = run(vec![[5.0, 3.0], [19.6, 3.0]], Vec2::X, false);
        assert!((p.x - 0.1).abs() < 1e-4 && (p.y - 3.0).abs() < 1e-6, "wrapped to {p}");
        // Robot 0 at x = 0.5 is 1 to the right of robot 1 at 19.5 across the edge: its falling
        // signal pushes robot 1, heading up, to the left (eq. 1 through the wrap).
        let silent = run(vec![[0.5, 3.0], [19.5, 2.0]], Vec2::Y, false);
        let pushed = run(vec![[0.5, 3.0], [19.5, 2.0]], Vec2::Y, true);
        assert_eq!(silent.x, 19.5);
        assert!(pushed.x < 19.5 - 0.05, "pushed to {pushed}");
    }
}
