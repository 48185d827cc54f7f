//! The seam between the synchronous step and what the robots do.
//!
//! The step owns what the paper's architecture needs of every robot — position, `P`, the signal
//! `I`, the followed call, the sliding side — and runs sensing of the signals, Algorithm 1
//! (`select`, `motion`), the move and the §4.1 updates of `P` and `I`. A [`Behaviour`] supplies the
//! rest: its primitive behaviours (a [`TaskSet`]), its own per-robot state, what a robot perceives
//! of the world, what happens at the end of a move (energy, material, …), an optional serial
//! exchange (shared resources, in robot-id order) and its totals.
//!
//! The extractor robots of §4.1 are the first implementation ([`crate::Extractor`]). A robot that
//! needs none of the optional hooks implements the narrow [`crate::Robot`] instead, which is a
//! `Behaviour` with their defaults.
//!
//! Speed paths are opt-in traits of [`crate::fast`], above the step, chosen by the type that
//! [`Behaviour::Fast`] names, never by a flag; the step reaches them through [`FastPaths`]
//! ([`Scalar`]: none, every robot perceived alone).

use std::fmt::Debug;

use altruist_model::fast::selection::TaskLanes;
use altruist_model::{Activity, Candidate, Decision, Interaction, Motion, TaskSet};
use glam::Vec2;

use crate::scenario::Scenario;
use crate::scenario::world::World;
use crate::seeding::StepRng;
use crate::space::grid::NeighbourGrid;
use crate::space::ids::{RobotId, Slot};
use crate::space::neighbours::{BySlot, LANES, Neighbours, f32x8};
use crate::space::robots::{Columns, RobotState, RobotsView};
use crate::step::metrics::{Merge, SwarmMetrics};
use crate::step::plan::Plan;

/// What a behaviour's hooks may read of the run.
#[derive(Clone, Copy, Debug)]
pub struct Env<'a> {
    /// The scenario (its parameters; the behaviour's own are wherever it keeps them).
    pub scenario: &'a Scenario,
    /// The map, the base and the mines.
    pub world: &'a World,
    /// The step being computed (steps done before it).
    pub step: u64,
}

/// One robot as its behaviour senses it, at the start of the step.
pub struct Sensing<'a, S> {
    /// Its id.
    pub robot_id: RobotId,
    /// Its centre.
    pub position: Vec2,
    /// The step's part of its state.
    pub state: &'a RobotState,
    /// The behaviour's part of its state.
    pub own: &'a S,
    /// The other robots around it, as published at the end of the last step.
    pub neighbours: Neighbours<'a, S>,
}

/// One robot after the move, for its update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moved {
    /// Its centre now.
    pub position: Vec2,
    /// The executed displacement, `V_motion`.
    pub displacement: Vec2,
    /// Whether it counts as having moved (§4.1 "cannot move" below `still_fraction · speed`).
    pub moved: bool,
    /// The activity it performed this step.
    pub activity: Activity,
    /// It wanted to move and another robot blocked it.
    pub hindered: bool,
    /// The intensity `I_p` of the call it followed, when that call was rising and the scenario
    /// relays calls (§2.3).
    pub rising_call: Option<f32>,
}

/// What the behaviour reports of a robot's step, for `P` and `I` (§4.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Effects {
    /// Material extracted this step, `e(t)` (for the extraction rule of `P`).
    pub extracted: f32,
    /// The robot's own extraction rate `r`.
    pub rate: f32,
    /// Which rule gives `I` this step.
    pub interaction: Interaction,
}

impl Effects {
    /// No extraction; `I` by `interaction`.
    pub fn interaction(interaction: Interaction) -> Effects {
        Effects { extracted: 0.0, rate: 0.0, interaction }
    }
}

/// The robots as the serial exchange sees them: by memory slot, with their ids, this step's
/// activity, and mutable access to the behaviour's state and scratch.
pub struct ExchangeRobots<'a, S, X> {
    pub(crate) ids: &'a [RobotId],
    pub(crate) plans: &'a mut [Plan<X>],
    pub(crate) own: &'a mut [S],
    pub(crate) taking_part: &'a [Slot],
    pub(crate) parallel: bool,
}

impl<S, X> ExchangeRobots<'_, S, X> {
    /// The slots of the robots that take part in this step's exchange, by
    /// [`Behaviour::takes_part`], in ascending slot order (listed on the step's threads).
    pub fn taking_part(&self) -> &[Slot] {
        self.taking_part
    }

    /// Whether the step runs on rayon's pool: an exchange may then scan the robots in parallel,
    /// with the same result as on one thread.
    pub fn parallel(&self) -> bool {
        self.parallel
    }

    /// Number of robots.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// The id of the robot in `slot`.
    pub fn robot_id(&self, slot: Slot) -> RobotId {
        self.ids[slot.index()]
    }

    /// What the robot in `slot` does this step.
    pub fn activity(&self, slot: Slot) -> Activity {
        self.plans[slot.index()].activity
    }

    /// Its scratch from sensing.
    pub fn scratch(&self, slot: Slot) -> &X {
        &self.plans[slot.index()].scratch
    }

    /// Its scratch and its state, to change.
    pub fn get_mut(&mut self, slot: Slot) -> (&mut X, &mut S) {
        (&mut self.plans[slot.index()].scratch, &mut self.own[slot.index()])
    }
}

/// What a kind of robot does, besides the architecture the step runs for every robot.
///
/// Implement it (with a [`TaskSet`] for its primitive behaviours) to run robots of your own through
/// [`crate::Simulation::with_behaviour`]. Every hook but [`Behaviour::exchange`] runs in parallel
/// over the robots, on read-only state: it must be a pure function of its arguments (draw only from
/// the generator it is given) for runs to be deterministic.
pub trait Behaviour: Clone + Debug + Send + Sync {
    /// The primitive behaviours, evaluated into candidates for Algorithm 1.
    type Tasks: TaskSet;
    /// The candidate buffer, one entry per task: `[Candidate; N]` for `N` tasks.
    type Candidates: AsRef<[Candidate]> + AsMut<[Candidate]> + Default;
    /// The behaviour's own per-robot state (energy, load, a heading, …).
    type State: Copy + Debug + PartialEq + Send + Sync;
    /// What sensing hands on to the exchange and the update, per robot and step.
    type Scratch: Copy + Debug + Default + Send + Sync;
    /// The behaviour's totals.
    type Metrics: Copy + Debug + Default + PartialEq + Send + Sync;
    /// Partial totals over some robots, added up as the step updates each one
    /// ([`Behaviour::tally`], on the update's threads: no pass of their own over the robots) and
    /// merged in any order, for [`Behaviour::metrics`]; `()` for none.
    type Tally: Merge + Copy + Debug + Default + Send + Sync;
    /// Its speed paths ([`crate::fast`]): [`Scalar`] for none.
    type Fast: FastPaths<Self>;

    /// Whether [`Behaviour::perceive`] reads [`Sensing::neighbours`]: the step then builds the
    /// neighbour grid every step, even for robots without signals. (default: false)
    const SENSES_NEIGHBOURS: bool = false;

    /// Whether [`Behaviour::metrics`] derives the totals from its arguments alone, overwriting
    /// every field (nothing carried from step to step, nothing added by the exchange):
    /// [`crate::Simulation::run`] then computes them only on the steps an observer reads and on
    /// its last. (default: false)
    const METRICS_OF_STATE: bool = false;

    /// Whether the step updates each robot's satisfactions `P` and `I` (§4.1) after its move.
    /// Only a behaviour whose robots never read them may say false: one primitive behaviour, so
    /// that lines 1–3 have nothing to weigh, and no signals (checked when a simulation is built,
    /// [`crate::SimError::SatisfactionRead`]). Its robots keep the `P` and `I` they start with.
    /// (default: true)
    const SATISFACTION: bool = true;

    /// The primitive behaviours.
    fn tasks(&self) -> &Self::Tasks;

    /// The activity and state every robot starts with; `rng` is the run's start stream, drawn in
    /// robot-id order.
    fn start(&self, scenario: &Scenario, robot_id: RobotId, rng: &mut StepRng) -> (Activity, Self::State);

    /// Sense: what the robot perceives for its task set (the signals are sensed by the step).
    /// `rng` is the robot's generator for this step.
    fn perceive(
        &self,
        env: &Env<'_>,
        robot: &Sensing<'_, Self::State>,
        rng: &mut StepRng,
        scratch: &mut Self::Scratch,
    ) -> <Self::Tasks as TaskSet>::Perception;

    /// After lines 1–6: note what the decision means for the behaviour; `false` forbids the move
    /// (a robot out of energy). (default: may move)
    fn decided(&self, _robot: &Sensing<'_, Self::State>, _decision: &Decision, _scratch: &mut Self::Scratch) -> bool {
        true
    }

    /// Right after [`Behaviour::decided`], with the scratch it left: whether a robot that does
    /// `activity` takes part in this step's [`Behaviour::exchange`]. The exchange gets the slots
    /// of those that do ([`ExchangeRobots::taking_part`]) and may visit the others too.
    /// (default: no)
    #[inline]
    fn takes_part(&self, _activity: Activity, _scratch: &Self::Scratch) -> bool {
        false
    }

    /// After lines 7–9, for a moving action. (default: nothing)
    fn steered(&self, _decision: &Decision, _motion: &Motion, _scratch: &mut Self::Scratch) {}

    /// After lines 7–9: the displacement the robot asks the physics for, given the architecture's
    /// (`displacement`, at most `robots.speed` long and not zero) for `decision`. A
    /// collision-avoidance layer — ORCA for the `orca` robot type — replaces it here, and may note
    /// it in `scratch`. (default: as it is)
    #[inline]
    fn avoid(
        &self,
        _env: &Env<'_>,
        _robot: &Sensing<'_, Self::State>,
        _decision: &Decision,
        displacement: Vec2,
        _scratch: &mut Self::Scratch,
    ) -> Vec2 {
        displacement
    }

    /// After the moves, before the updates: a serial phase for what robots share (the mines),
    /// which must visit robots in id order for results not to depend on memory order. (default:
    /// nothing)
    fn exchange(
        &mut self,
        _scenario: &Scenario,
        _world: &mut World,
        _robots: &mut ExchangeRobots<'_, Self::State, Self::Scratch>,
        _metrics: &mut Self::Metrics,
    ) {
    }

    /// The end of a robot's step: its own state after the move, and what `P` and `I` follow.
    fn update(&self, env: &Env<'_>, robot: &Moved, own: &mut Self::State, scratch: &Self::Scratch) -> Effects;

    /// Adds a robot, as its update left it, to `tally`. (default: nothing)
    #[inline]
    fn tally(&self, _tally: &mut Self::Tally, _state: &RobotState, _own: &Self::State) {}

    /// The totals at the end of a step; `swarm` holds the architecture's own, `tally` the
    /// behaviour's over every robot.
    fn metrics(
        &self,
        world: &World,
        swarm: &SwarmMetrics,
        tally: &Self::Tally,
        robots: RobotsView<'_, Self::State>,
        metrics: &mut Self::Metrics,
    );

    /// Brings a state set from outside (a lesson, a test) into range. (default: as it is)
    fn sanitize(&self, _scenario: &Scenario, _own: &mut Self::State) {}
}

/// The speed paths the step takes for robots of behaviour `B`, as [`Behaviour::Fast`]. Each is
/// equal to the robot-by-robot reference to the bit; the defaults are that reference.
pub trait FastPaths<B: Behaviour> {
    /// The step perceives and evaluates eight robots at a time ([`FastPaths::evaluate_lanes`]).
    const IN_LANES: bool = false;

    /// The step senses the robots in batches before they perceive ([`FastPaths::sense_batches`])
    /// and copies the vector each shows ([`FastPaths::shown`]) for the lane scans.
    const IN_BATCHES: bool = false;

    /// The vector a robot shows its neighbours' lane scans. (default: zero)
    #[inline(always)]
    fn shown(_behaviour: &B, _state: &RobotState, _own: &B::State) -> Vec2 {
        Vec2::ZERO
    }

    /// The perception and candidates of up to [`LANES`] robots, handed to `then`, as
    /// [`crate::fast::Lanes::evaluate_lanes`]. (default: none, `then` not called)
    #[inline(always)]
    fn evaluate_lanes<R>(
        _behaviour: &B,
        _env: &Env<'_>,
        _robots: &LaneRobots<'_, B::State>,
        _rngs: &mut [StepRng; LANES],
        _scratch: &mut [B::Scratch; LANES],
        _then: impl FnOnce(&[TaskLanes<f32x8>]) -> R,
    ) -> Option<R> {
        None
    }

    /// What every robot senses in its batch, into `out` by grid slot. (default: nothing)
    #[inline(always)]
    fn sense_batches(_behaviour: &B, _pass: &BatchPass<'_, B::State>, _out: &mut [B::Scratch]) {}
}

/// No speed path: the step perceives every robot alone.
#[derive(Clone, Copy, Debug)]
pub enum Scalar {}

impl<B: Behaviour> FastPaths<B> for Scalar {}

/// Whether the step takes `B`'s lane path.
#[inline(always)]
pub(crate) const fn in_lanes<B: Behaviour>() -> bool {
    <B::Fast as FastPaths<B>>::IN_LANES
}

/// Whether the step takes `B`'s batch path.
#[inline(always)]
pub(crate) const fn in_batches<B: Behaviour>() -> bool {
    <B::Fast as FastPaths<B>>::IN_BATCHES
}

/// Up to [`LANES`] robots of consecutive slots, for the lane path: each slice holds one entry per
/// robot, robot `l` in lane `l`.
pub struct LaneRobots<'a, S> {
    /// Their ids.
    pub robot_ids: &'a [RobotId],
    /// Their centres.
    pub positions: &'a [Vec2],
    /// The step's part of their states.
    pub states: &'a [RobotState],
    /// The behaviour's part.
    pub own: &'a [S],
    /// The other robots around lane 0's robot (the queries of the others: [`LaneRobots::neighbours`]).
    pub(crate) around: Neighbours<'a, S>,
}

impl<'a, S> LaneRobots<'a, S> {
    /// The other robots around lane `l`'s robot, as [`Sensing::neighbours`] shows them to it.
    #[inline(always)]
    pub fn neighbours(&self, l: usize) -> Neighbours<'a, S> {
        Neighbours { me: self.around.me + l as u32, origin: self.positions[l], ..self.around }
    }

    /// How many robots (at most [`LANES`]).
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// No robots.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
}

/// What the batch pass reads: the run, the signal grid and the robots in its slot order.
pub struct BatchPass<'a, S> {
    pub(crate) env: Env<'a>,
    pub(crate) grid: &'a NeighbourGrid,
    pub(crate) robots: &'a Columns<S>,
    pub(crate) by_slot: &'a BySlot<S>,
    pub(crate) periodic: bool,
    pub(crate) parallel: bool,
    /// The instruction set of the batch scan's lanes.
    pub(crate) simd: crate::space::simd::SimdPath,
}
