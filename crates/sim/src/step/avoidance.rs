//! Collision avoidance as a layer over a behaviour: [`WithAvoidance`] runs behaviour `B` as it is
//! and lets an [`Avoidance`] replace the displacement the architecture asks for (line 9's `V`)
//! before the physics executes it. ORCA for the `orca` robot type (`altruist-orca`) is one.

use std::fmt::Debug;
use std::marker::PhantomData;

use altruist_model::fast::selection::TaskLanes;
use altruist_model::{Activity, Decision, Motion, TaskSet};
use glam::Vec2;

use crate::scenario::Scenario;
use crate::scenario::world::World;
use crate::seeding::StepRng;
use crate::space::ids::RobotId;
use crate::space::neighbours::{LANES, f32x8};
use crate::space::robots::{RobotState, RobotsView};
use crate::step::behaviour::{
    BatchPass, Behaviour, Effects, Env, ExchangeRobots, FastPaths, LaneRobots, Moved, Sensing,
};
use crate::step::metrics::SwarmMetrics;

/// What replaces a robot's displacement: a collision-avoidance layer for robots of behaviour `B`.
/// It reads the robot's neighbours (the step senses them for it). Like every hook it runs in
/// parallel over the robots and must be a pure function of its arguments.
pub trait Avoidance<B: Behaviour>: Clone + Debug + Send + Sync {
    /// The displacement the robot asks the physics for, given the behaviour's (`displacement`,
    /// at most `robots.speed` long) for `decision`; it may note what it did in `scratch`.
    fn avoid(
        &self,
        env: &Env<'_>,
        robot: &Sensing<'_, B::State>,
        decision: &Decision,
        displacement: Vec2,
        scratch: &mut B::Scratch,
    ) -> Vec2;

    /// What the move means for `P` and `I`, before the behaviour's update: a layer that holds a
    /// robot back without the physics refusing its move may count it as hindered. (default: as
    /// it is)
    fn moved(&self, _moved: &mut Moved) {}
}

/// Robots of behaviour `B` whose displacement `A` replaces. Every other hook is `B`'s, and so
/// are its speed paths ([`Avoiding`]).
#[derive(Clone, Debug)]
pub struct WithAvoidance<B, A> {
    /// The robots' behaviour.
    pub behaviour: B,
    /// The avoidance layer.
    pub avoidance: A,
}

impl<B: Behaviour, A: Avoidance<B>> Behaviour for WithAvoidance<B, A> {
    type Tasks = B::Tasks;
    type Candidates = B::Candidates;
    type State = B::State;
    type Scratch = B::Scratch;
    type Metrics = B::Metrics;
    type Tally = B::Tally;
    type Fast = Avoiding<B::Fast>;
    const SENSES_NEIGHBOURS: bool = true;
    const SATISFACTION: bool = B::SATISFACTION;

    #[inline]
    fn tasks(&self) -> &B::Tasks {
        self.behaviour.tasks()
    }

    fn start(&self, scenario: &Scenario, robot_id: RobotId, rng: &mut StepRng) -> (Activity, B::State) {
        self.behaviour.start(scenario, robot_id, rng)
    }

    #[inline]
    fn perceive(
        &self,
        env: &Env<'_>,
        robot: &Sensing<'_, B::State>,
        rng: &mut StepRng,
        scratch: &mut B::Scratch,
    ) -> <B::Tasks as TaskSet>::Perception {
        self.behaviour.perceive(env, robot, rng, scratch)
    }

    #[inline]
    fn decided(&self, robot: &Sensing<'_, B::State>, decision: &Decision, scratch: &mut B::Scratch) -> bool {
        self.behaviour.decided(robot, decision, scratch)
    }

    #[inline]
    fn takes_part(&self, activity: Activity, scratch: &B::Scratch) -> bool {
        self.behaviour.takes_part(activity, scratch)
    }

    #[inline]
    fn steered(&self, decision: &Decision, motion: &Motion, scratch: &mut B::Scratch) {
        self.behaviour.steered(decision, motion, scratch);
    }

    #[inline]
    fn avoid(
        &self,
        env: &Env<'_>,
        robot: &Sensing<'_, B::State>,
        decision: &Decision,
        displacement: Vec2,
        scratch: &mut B::Scratch,
    ) -> Vec2 {
        let displacement = self.behaviour.avoid(env, robot, decision, displacement, scratch);
        self.avoidance.avoid(env, robot, decision, displacement, scratch)
    }

    fn exchange(
        &mut self,
        scenario: &Scenario,
        world: &mut World,
        robots: &mut ExchangeRobots<'_, B::State, B::Scratch>,
        metrics: &mut B::Metrics,
    ) {
        self.behaviour.exchange(scenario, world, robots, metrics);
    }

    #[inline]
    fn update(&self, env: &Env<'_>, robot: &Moved, own: &mut B::State, scratch: &B::Scratch) -> Effects {
        let mut moved = *robot;
        self.avoidance.moved(&mut moved);
        self.behaviour.update(env, &moved, own, scratch)
    }

    #[inline]
    fn tally(&self, tally: &mut B::Tally, state: &RobotState, own: &B::State) {
        self.behaviour.tally(tally, state, own);
    }

    fn metrics(
        &self,
        world: &World,
        swarm: &SwarmMetrics,
        tally: &B::Tally,
        robots: RobotsView<'_, B::State>,
        metrics: &mut B::Metrics,
    ) {
        self.behaviour.metrics(world, swarm, tally, robots, metrics);
    }

    fn sanitize(&self, scenario: &Scenario, own: &mut B::State) {
        self.behaviour.sanitize(scenario, own);
    }
}

/// The speed paths of [`WithAvoidance`]: `F`, those of the behaviour under the layer.
#[derive(Clone, Copy, Debug)]
pub struct Avoiding<F>(PhantomData<F>);

impl<B, A, F> FastPaths<WithAvoidance<B, A>> for Avoiding<F>
where
    B: Behaviour<Fast = F>,
    A: Avoidance<B>,
    F: FastPaths<B>,
{
    const IN_LANES: bool = F::IN_LANES;
    const IN_BATCHES: bool = F::IN_BATCHES;

    #[inline(always)]
    fn shown(layered: &WithAvoidance<B, A>, state: &RobotState, own: &B::State) -> Vec2 {
        F::shown(&layered.behaviour, state, own)
    }

    #[inline(always)]
    fn evaluate_lanes<R>(
        layered: &WithAvoidance<B, A>,
        env: &Env<'_>,
        robots: &LaneRobots<'_, B::State>,
        rngs: &mut [StepRng; LANES],
        scratch: &mut [B::Scratch; LANES],
        then: impl FnOnce(&[TaskLanes<f32x8>]) -> R,
    ) -> Option<R> {
        F::evaluate_lanes(&layered.behaviour, env, robots, rngs, scratch, then)
    }

    fn sense_batches(layered: &WithAvoidance<B, A>, pass: &BatchPass<'_, B::State>, out: &mut [B::Scratch]) {
        F::sense_batches(&layered.behaviour, pass, out);
    }
}
