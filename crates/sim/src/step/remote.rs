//! Robots as processes: the synchronous step cut where a network cuts it, with the same results
//! to the bit.
//!
//! The world keeps a [`Simulation`] and, each step, runs everything but the robots' decisions:
//! [`Simulation::begin_remote_step`] rebuilds the grid, re-sorts and prepares the physics, and
//! returns what each robot is told of itself ([`RobotReport`]: its pose, its state, its rank in
//! the world's order) and the mines' volumes. Each robot publishes its signal
//! ([`SignalReport`], from its report), hears those of the robots around it, and decides alone
//! with a [`RemoteRobot`]: sensing of the heard signals, the behaviour's perception, Algorithm 1,
//! lines 7–9 and the physics' aim, the step's own code on a view of itself and what it heard,
//! into a [`Command`]. [`Simulation::finish_remote_step`] takes every robot's command and runs the
//! move, the exchange and the update.
//!
//! Why it is the same to the bit: a robot's generator is its own (seed, step, id); the signal
//! grid orders a cell's robots by id, so a grid of the heard robots alone visits the ones within
//! range in the world's order; the overlap check counts pairs by the world's order, which the
//! rank carries. A behaviour that senses its neighbours' own states
//! ([`Behaviour::SENSES_NEIGHBOURS`]) would need them on the network too: it is refused.
//!
//! ```
//! use altruist_sim::step::remote::{RemoteRobot, SignalReport};
//! use altruist_sim::{Extractor, Scenario, Simulation, builtin_raster};
//!
//! let mut scenario = Scenario::builtin("extractor").unwrap();
//! scenario.set_robot_count(12);
//! let mut alone = Simulation::new(&scenario).unwrap();
//! let mut world = Simulation::new(&scenario).unwrap();
//! let raster = builtin_raster(&scenario.world.map).unwrap().unwrap();
//! let mut robot = RemoteRobot::new(&scenario, raster, Extractor::new(&scenario)).unwrap();
//! for _ in 0..50 {
//!     alone.step(&mut ());
//!     let (reports, mines) = world.begin_remote_step().unwrap();
//!     let signals: Vec<SignalReport> = reports.iter().map(SignalReport::of).collect();
//!     // One RemoteRobot decides for all of them here; each robot process has its own.
//!     let commands: Vec<_> = reports.iter().map(|r| robot.decide(r, &signals, &mines)).collect();
//!     world.finish_remote_step(&commands, &mut ()).unwrap();
//! }
//! assert_eq!(alone.metrics(), world.metrics());
//! ```

use altruist_model::{Activity, Followed, Signal};
use glam::Vec2;
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::physics::dispatch::PhysicsModel;
use crate::physics::{MoveRequest, Physics};
use crate::scenario::Scenario;
use crate::scenario::world::World;
use crate::seeding::StepPriorities;
use crate::space::grid::NeighbourGrid;
use crate::space::ids::RobotId;
use crate::space::neighbours::BySlot;
use crate::space::raster::Raster;
use crate::space::robots::{Broadcast, Columns, RobotState};
use crate::step::behaviour::{Behaviour, Env};
use crate::step::plan::Plan;
use crate::step::sense::SenseContext;
use crate::step::sim::{Observer, Simulation, grid_and_physics};

/// What the world tells one robot at the start of a step: everything of its own the step reads.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotReport<S> {
    /// The step about to be computed (steps done before it).
    pub step: u64,
    /// The robot.
    pub robot_id: u32,
    /// Its place in the world's order of the robots this step (the overlap check counts a pair
    /// once, by this order).
    pub rank: u32,
    /// Its centre.
    pub position: Vec2,
    /// The architecture's part of its state (`P`, `I`, the followed call, …).
    pub state: RobotState,
    /// The behaviour's part (energy, load, heading, …).
    pub own: S,
    /// The signal it broadcasts this step (`I`, `ΔI`, `S`).
    pub signal: Signal,
    /// Whether it emits it.
    pub emitting: bool,
}

/// A robot's broadcast as its neighbours hear it: who, where, its signal.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SignalReport {
    /// The step it is for.
    pub step: u64,
    /// The emitter.
    pub robot_id: u32,
    /// Its rank in the world's order this step ([`RobotReport::rank`]).
    pub rank: u32,
    /// Its centre.
    pub position: Vec2,
    /// `I`, `ΔI`, `S`.
    pub signal: Signal,
    /// Whether it emits (a silent robot is still heard for the overlap check).
    pub emitting: bool,
}

impl SignalReport {
    /// What a robot told `report` publishes.
    pub fn of<S>(report: &RobotReport<S>) -> SignalReport {
        SignalReport {
            step: report.step,
            robot_id: report.robot_id,
            rank: report.rank,
            position: report.position,
            signal: report.signal,
            emitting: report.emitting,
        }
    }
}

/// A robot's decision for one step, as the world needs it for the move, the exchange and the
/// update: lines 1–9 of Algorithm 1 and the physics' target.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Command<X> {
    /// The step it is for.
    pub step: u64,
    /// The robot.
    pub robot_id: u32,
    /// Where it stood.
    pub origin: Vec2,
    /// `V_goal` of the chosen action.
    pub goal: Vec2,
    /// The chosen action.
    pub activity: Activity,
    /// The call it follows.
    pub followed: Option<Followed>,
    /// The followed call's `I_p`, when rising (the relay rule).
    pub rising_call: Option<f32>,
    /// Line 8's sliding side.
    pub side: i8,
    /// A wall cut the move short.
    pub wall_cut: bool,
    /// Robots closer than a diameter of a later rank (the overlap invariant: 0).
    pub overlaps: u32,
    /// What the behaviour's sensing hands on to the exchange and the update.
    pub scratch: X,
    /// The physics' target.
    pub target: Vec2,
    /// Its rank in move conflicts.
    pub priority: u64,
    /// The target differs from the origin.
    pub wants_move: bool,
    /// It takes part in the behaviour's exchange.
    pub takes_part: bool,
}

/// Why the world cannot take a step's commands, or a robot cannot decide.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum RemoteError {
    /// The behaviour senses its neighbours' own states, which the network does not carry.
    #[error("this behaviour senses its neighbours' states: it cannot decide from the signals alone")]
    SensesNeighbours,
    /// The scenario simulates a lossy or late network (`[network]`), which a real one replaces.
    #[error(
        "the scenario's [network] loses or delays signals in the simulator: robots as processes use the real network"
    )]
    SimulatedNetwork,
    /// No command came for a robot.
    #[error("no command for robot {robot} at step {step}")]
    Missing {
        /// The robot.
        robot: u32,
        /// The step.
        step: u64,
    },
    /// A command names a robot that does not exist, or comes twice.
    #[error("a command for robot {robot}, which is unknown or commanded twice")]
    Unexpected {
        /// The robot it names.
        robot: u32,
    },
    /// A command is for another step.
    #[error("robot {robot}'s command is for step {got}, the world is at step {want}")]
    WrongStep {
        /// The robot.
        robot: u32,
        /// The command's step.
        got: u64,
        /// The world's.
        want: u64,
    },
    /// `finish_remote_step` without `begin_remote_step`, or twice.
    #[error("the step was not begun: call begin_remote_step first")]
    NotBegun,
}

impl<B: Behaviour> Simulation<B> {
    /// Begins a step whose robots decide elsewhere: the grid, the re-sort and the physics'
    /// preparation, as [`Simulation::step`] does them. Returns each robot's report, in the world's
    /// order, and the mines' volumes; [`Simulation::finish_remote_step`] must follow.
    #[allow(clippy::type_complexity)]
    pub fn begin_remote_step(&mut self) -> Result<(Vec<RobotReport<B::State>>, Vec<f32>), RemoteError> {
        if B::SENSES_NEIGHBOURS {
            return Err(RemoteError::SensesNeighbours);
        }
        if self.network.is_some() {
            return Err(RemoteError::SimulatedNetwork);
        }
        self.begin_step();
        self.remote_begun = true;
        let robots = &self.robots;
        let reports = (0..robots.ids.len())
            .map(|i| RobotReport {
                step: self.step,
                robot_id: robots.ids[i].0,
                rank: i as u32,
                position: robots.positions[i],
                state: robots.states[i],
                own: robots.own[i],
                signal: robots.broadcast[i].signal,
                emitting: robots.broadcast[i].emitting,
            })
            .collect();
        Ok((reports, self.world.mines.iter().map(|m| m.volume).collect()))
    }

    /// Ends the step begun by [`Simulation::begin_remote_step`] with every robot's command (in
    /// any order): the move, the exchange, the update, then `observer` is told. Nothing changes
    /// when a command is missing, unknown, doubled or for another step.
    pub fn finish_remote_step(
        &mut self,
        commands: &[Command<B::Scratch>],
        observer: &mut impl Observer<B>,
    ) -> Result<(), RemoteError> {
        if !self.remote_begun {
            return Err(RemoteError::NotBegun);
        }
        let n = self.robots.ids.len();
        let mut seen = vec![false; n];
        for c in commands {
            if c.step != self.step {
                return Err(RemoteError::WrongStep { robot: c.robot_id, got: c.step, want: self.step });
            }
            match self.robots.slots.get(c.robot_id as usize) {
                Some(slot) if !seen[slot.index()] => seen[slot.index()] = true,
                _ => return Err(RemoteError::Unexpected { robot: c.robot_id }),
            }
        }
        if let Some(i) = seen.iter().position(|s| !s) {
            return Err(RemoteError::Missing { robot: self.robots.ids[i].0, step: self.step });
        }
        for c in commands {
            let i = self.robots.slots[c.robot_id as usize].index();
            self.plans[i] = Plan {
                origin: c.origin,
                goal: c.goal,
                activity: c.activity,
                followed: c.followed,
                rising_call: c.rising_call,
                side: c.side,
                wall_cut: c.wall_cut,
                overlaps: c.overlaps,
                scratch: c.scratch,
            };
            self.requests[i] = MoveRequest { target: c.target, priority: c.priority, wants_move: c.wants_move };
            self.takes_part[i] = c.takes_part as u8;
        }
        self.remote_begun = false;
        self.end_step(observer, true);
        Ok(())
    }
}

/// One robot deciding away from the world: the scenario, the map, the behaviour and the physics'
/// aim, and a view of itself and the robots it heard. Decides for any robot it is given the
/// report of (a process may run a few).
#[derive(Clone, Debug)]
pub struct RemoteRobot<B: Behaviour> {
    scenario: Scenario,
    world: World,
    behaviour: B,
    physics: PhysicsModel,
    grid: NeighbourGrid,
}

impl<B: Behaviour> RemoteRobot<B> {
    /// A robot of `behaviour` in `scenario`, on `raster` (the map the world plays on).
    pub fn new(scenario: &Scenario, raster: Raster, behaviour: B) -> Result<RemoteRobot<B>, SimError> {
        scenario.validate().map_err(SimError::Param)?;
        let world = World::new(scenario, raster)?;
        let (grid, physics) = grid_and_physics(scenario, &world);
        Ok(RemoteRobot { scenario: scenario.clone(), world, behaviour, physics, grid })
    }

    /// Whether this behaviour can decide from the signals alone (it does not sense its
    /// neighbours' own states).
    pub fn supported() -> bool {
        !B::SENSES_NEIGHBOURS
    }

    /// The cell of the signal grid `position` lies in, `(column, row)`: signals are published
    /// under their emitter's cell.
    pub fn cell_of(&self, position: Vec2) -> (u32, u32) {
        self.grid.cell_of(position)
    }

    /// The cells a robot at `position` must hear: every cell that holds a point within the signal
    /// range (or a diameter, for the overlap check, when that is longer), in a periodic world
    /// across the edges.
    pub fn cells_heard(&self, position: Vec2) -> Vec<(u32, u32)> {
        let r = &self.scenario.robots;
        let reach = r.signal_range.max(2.0 * r.radius);
        self.grid.cells_within(position, reach, self.physics.periodic())
    }

    /// Decides for the robot of `me` from the signals it `heard` (its own may be among them; ones
    /// of other steps and duplicates are ignored) and the mines' volumes: what
    /// [`Simulation::step`] decides for it, to the bit, when `heard` holds every robot of
    /// [`RemoteRobot::cells_heard`].
    pub fn decide(&mut self, me: &RobotReport<B::State>, heard: &[SignalReport], mines: &[f32]) -> Command<B::Scratch> {
        for (mine, &volume) in self.world.mines.iter_mut().zip(mines) {
            mine.volume = volume;
        }
        // Itself and the robots it heard, in the world's order (the overlap check's pair order).
        let mut others: Vec<&SignalReport> =
            heard.iter().filter(|s| s.step == me.step && s.robot_id != me.robot_id).collect();
        others.sort_by_key(|s| (s.rank, s.robot_id));
        others.dedup_by_key(|s| s.robot_id);
        let n = others.len() + 1;
        let mine_at = others.partition_point(|s| s.rank < me.rank);
        let mut positions = Vec::with_capacity(n);
        let mut ids = Vec::with_capacity(n);
        let mut broadcast = Vec::with_capacity(n);
        for (k, s) in others.iter().enumerate() {
            if k == mine_at {
                positions.push(me.position);
                ids.push(RobotId(me.robot_id));
                broadcast.push(Broadcast { signal: me.signal, emitting: me.emitting });
            }
            positions.push(s.position);
            ids.push(RobotId(s.robot_id));
            broadcast.push(Broadcast { signal: s.signal, emitting: s.emitting });
        }
        if mine_at == others.len() {
            positions.push(me.position);
            ids.push(RobotId(me.robot_id));
            broadcast.push(Broadcast { signal: me.signal, emitting: me.emitting });
        }
        // The others' states are never read (the behaviour does not sense its neighbours).
        let mut columns = Columns::new(positions, vec![me.state; n], vec![me.own; n]);
        columns.broadcast = broadcast;
        columns.ids = ids;
        self.grid.rebuild_keyed(&columns.positions, &columns.ids);
        self.physics.prepare(&columns.positions);
        let by_slot = BySlot::default();
        let ctx = SenseContext {
            env: Env { scenario: &self.scenario, world: &self.world, step: me.step },
            behaviour: &self.behaviour,
            physics: &self.physics,
            robots: &columns,
            grid: &self.grid,
            by_slot: &by_slot,
            batch_scratch: &[],
            slot_of_robot: &[],
            contacts: self.physics.contacts().unwrap_or(&self.grid),
            periodic: self.physics.periodic(),
            priorities: self.physics.reads_priorities().then(|| StepPriorities::new(self.scenario.seed, me.step)),
            network: None,
        };
        let mut plan = Plan::default();
        let mut request = MoveRequest::default();
        let takes_part = ctx.plan(mine_at, &mut plan, &mut request);
        Command {
            step: me.step,
            robot_id: me.robot_id,
            origin: plan.origin,
            goal: plan.goal,
            activity: plan.activity,
            followed: plan.followed,
            rising_call: plan.rising_call,
            side: plan.side,
            wall_cut: plan.wall_cut,
            overlaps: plan.overlaps,
            scratch: plan.scratch,
            target: request.target,
            priority: request.priority,
            wants_move: request.wants_move,
            takes_part,
        }
    }
}
