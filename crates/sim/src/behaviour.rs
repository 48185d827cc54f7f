//! The seam between the synchronous step and what the robots do.
//!
//! The step owns what the paper's architecture needs of every robot — position, `P`, the signal
//! `I`, the followed call, the sliding side — and runs sensing of the signals, Algorithm 1
//! (`select`, `motion`), the move and the §4.1 updates of `P` and `I`. A [`Behaviour`] supplies the
//! rest: its primitive behaviours (a [`TaskSet`]), its own per-robot state, what a robot perceives
//! of the world, what happens at the end of a move (energy, material, …), an optional serial
//! exchange (shared resources, in robot-id order) and its totals.
//!
//! The extractor robots of §4.1 are the first implementation ([`crate::Extractor`]).

use std::fmt::Debug;

use altruist_model::{Activity, Candidate, Decision, Interaction, Motion, TaskSet};
use glam::Vec2;
use rand_pcg::Pcg32;

use crate::grid::NeighbourGrid;
use crate::ids::{RobotId, Slot};
use crate::metrics::SwarmMetrics;
use crate::robots::{Columns, RobotState, RobotsView};
use crate::scenario::Scenario;
use crate::sense::Plan;
use crate::world::World;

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
pub struct Sensing<'a, B: Behaviour> {
    /// Its id.
    pub robot_id: RobotId,
    /// Its centre.
    pub position: Vec2,
    /// The step's part of its state.
    pub state: &'a RobotState,
    /// The behaviour's part of its state.
    pub own: &'a B::State,
    /// The other robots around it, as published at the end of the last step.
    pub neighbours: Neighbours<'a, B>,
}

/// One neighbour as a robot senses it.
#[derive(Clone, Copy, Debug)]
pub struct Neighbour<'a, S> {
    /// Its id.
    pub robot_id: RobotId,
    /// Vector from the sensing robot to it.
    pub offset: Vec2,
    /// `|offset|²`.
    pub distance_squared: f32,
    /// The step's part of its state.
    pub state: &'a RobotState,
    /// The behaviour's part of its state.
    pub own: &'a S,
}

/// The neighbour queries of one sensing robot (the step's uniform grid; nothing is allocated).
pub struct Neighbours<'a, B: Behaviour> {
    pub(crate) grid: &'a NeighbourGrid,
    pub(crate) robots: &'a Columns<B>,
    pub(crate) me: u32,
    pub(crate) origin: Vec2,
    pub(crate) periodic: bool,
}

impl<B: Behaviour> Neighbours<'_, B> {
    /// Calls `f` for every other robot within `radius`, in an order fixed by positions and ids.
    /// Only for behaviours with [`Behaviour::SENSES_NEIGHBOURS`] (otherwise the grid may be stale).
    #[inline]
    pub fn for_each_within(&self, radius: f32, mut f: impl FnMut(Neighbour<'_, B::State>)) {
        let robots = self.robots;
        let mut visit = |j: u32, offset: Vec2, d2: f32| {
            if j != self.me {
                let k = j as usize;
                f(Neighbour {
                    robot_id: robots.ids[k],
                    offset,
                    distance_squared: d2,
                    state: &robots.states[k],
                    own: &robots.own[k],
                });
            }
        };
        if self.periodic {
            self.grid.for_each_within_periodic(self.origin, radius, &mut visit);
        } else {
            self.grid.for_each_within(self.origin, radius, |j, q, d2| visit(j, q - self.origin, d2));
        }
    }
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
pub struct ExchangeRobots<'a, B: Behaviour> {
    pub(crate) ids: &'a [RobotId],
    pub(crate) plans: &'a mut [Plan<B::Scratch>],
    pub(crate) own: &'a mut [B::State],
}

impl<B: Behaviour> ExchangeRobots<'_, B> {
    /// The same robots as seen by another behaviour with the same per-robot state and scratch,
    /// borrowed for the call (a behaviour that wraps another, such as `altruist_orca::Orca` around
    /// the [`Extractor`](crate::Extractor), hands its exchange on).
    pub fn cast<C: Behaviour<State = B::State, Scratch = B::Scratch>>(&mut self) -> ExchangeRobots<'_, C> {
        ExchangeRobots { ids: self.ids, plans: &mut *self.plans, own: &mut *self.own }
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
    pub fn scratch(&self, slot: Slot) -> &B::Scratch {
        &self.plans[slot.index()].scratch
    }

    /// Its scratch and its state, to change.
    pub fn get_mut(&mut self, slot: Slot) -> (&mut B::Scratch, &mut B::State) {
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

    /// Whether [`Behaviour::perceive`] reads [`Sensing::neighbours`]: the step then builds the
    /// neighbour grid every step, even for robots without signals. (default: false)
    const SENSES_NEIGHBOURS: bool = false;

    /// The primitive behaviours.
    fn tasks(&self) -> &Self::Tasks;

    /// The activity and state every robot starts with; `rng` is the run's start stream, drawn in
    /// robot-id order.
    fn start(&self, scenario: &Scenario, robot_id: RobotId, rng: &mut Pcg32) -> (Activity, Self::State);

    /// Sense: what the robot perceives for its task set (the signals are sensed by the step).
    /// `rng` is the robot's generator for this step.
    fn perceive(
        &self,
        env: &Env<'_>,
        robot: &Sensing<'_, Self>,
        rng: &mut Pcg32,
        scratch: &mut Self::Scratch,
    ) -> <Self::Tasks as TaskSet>::Perception;

    /// After lines 1–6: note what the decision means for the behaviour; `false` forbids the move
    /// (a robot out of energy). (default: may move)
    fn decided(&self, _robot: &Sensing<'_, Self>, _decision: &Decision, _scratch: &mut Self::Scratch) -> bool {
        true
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
        _robot: &Sensing<'_, Self>,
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
        _robots: &mut ExchangeRobots<'_, Self>,
        _metrics: &mut Self::Metrics,
    ) {
    }

    /// The end of a robot's step: its own state after the move, and what `P` and `I` follow.
    fn update(&self, env: &Env<'_>, robot: &Moved, own: &mut Self::State, scratch: &Self::Scratch) -> Effects;

    /// The totals at the end of a step; `swarm` holds the architecture's own.
    fn metrics(&self, world: &World, swarm: &SwarmMetrics, robots: RobotsView<'_, Self>, metrics: &mut Self::Metrics);

    /// Brings a state set from outside (a lesson, a test) into range. (default: as it is)
    fn sanitize(&self, _scenario: &Scenario, _own: &mut Self::State) {}
}
