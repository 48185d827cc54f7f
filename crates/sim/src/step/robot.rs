//! The narrow seam: a kind of robot in a handful of items.
//!
//! A [`Robot`] is the [`TaskSet`] of its primitive behaviours (the model's), has its own per-robot
//! state, and answers three questions: how a robot starts, what it perceives, and what the end of
//! its move does to its state and to its interactive satisfaction `I`. The step does the rest for
//! it — the signals, Algorithm 1, the vectors, the moves, `P` and `I` — exactly as for the paper's
//! robots. Every `Robot` is a [`Behaviour`], the full seam, whose other hooks (a serial exchange
//! for shared resources, totals) keep their defaults, with no speed path; a robot that needs them
//! implements [`Behaviour`] itself, as [`crate::Extractor`] does. Totals of a `Robot` are read
//! from [`crate::Simulation::robots`] or through an [`crate::Observer`].
//!
//! ```
//! use altruist_sim::model::{Activity, Candidate, Interaction, PersonalRule, TaskInfo, TaskSet, Vec2};
//! use altruist_sim::{Moved, Robot, RobotId, Scenario, Sensing, Simulation, StepRng};
//!
//! /// One task: head east.
//! #[derive(Clone, Copy, Debug)]
//! struct East;
//! impl TaskSet for East {
//!     type Perception = ();
//!     fn tasks(&self) -> &[TaskInfo] {
//!         &[TaskInfo { name: "east", survival: false, motion: true, personal: PersonalRule::Relaxation }]
//!     }
//!     fn evaluate(&self, _: &(), out: &mut [Candidate]) {
//!         out[0] = Candidate { motion: true, triggered: true, intensity: 0.5, goal: Vec2::X, ..Default::default() };
//!     }
//! }
//! impl Robot for East {
//!     type State = u32; // steps it was hindered
//!     fn start(&self, _: RobotId, _: &mut StepRng) -> (Activity, u32) {
//!         (Activity::Task(0), 0)
//!     }
//!     fn perceive(&self, _: &Sensing<'_, Self::State>, _: &mut StepRng, _: &mut u32) {}
//!     fn update(&self, moved: &Moved, hindered: &mut u32) -> Interaction {
//!         *hindered += moved.hindered as u32;
//!         if moved.hindered { Interaction::Hindered } else { Interaction::None }
//!     }
//! }
//!
//! let mut scenario = Scenario::builtin("extractor").unwrap();
//! scenario.robots.count = 20;
//! let mut sim = Simulation::with_behaviour(&scenario, East).unwrap();
//! sim.run(100, &mut ());
//! assert_eq!(sim.swarm_metrics().overlaps, 0);
//! ```

use std::fmt::Debug;

use altruist_model::{Activity, Candidate, Interaction, TaskSet};

use crate::scenario::Scenario;
use crate::scenario::world::World;
use crate::seeding::StepRng;
use crate::space::ids::RobotId;
use crate::space::robots::RobotsView;
use crate::step::behaviour::{Behaviour, Effects, Env, Moved, Scalar, Sensing};
use crate::step::metrics::SwarmMetrics;

/// The most primitive behaviours a [`Robot`]'s task set may list.
pub const ROBOT_MAX_TASKS: usize = 16;

/// A kind of robot: its primitive behaviours (it is their [`TaskSet`], at most
/// [`ROBOT_MAX_TASKS`]), its own state, and three hooks (see the [module](self)).
///
/// The hooks run in parallel over the robots, on the state at the end of the last step: each must
/// be a pure function of its arguments, drawing only from the generator it is given, for runs to be
/// deterministic.
pub trait Robot: TaskSet + Clone + Debug + Send + Sync {
    /// The robot's own state (a heading, a waypoint, a count, …).
    type State: Copy + Debug + PartialEq + Send + Sync;

    /// Whether [`Robot::perceive`] reads [`Sensing::neighbours`]: the step then keeps the
    /// neighbour grid fresh for it. Reading them without it fails a debug assertion.
    /// (default: false)
    const SENSES_NEIGHBOURS: bool = false;

    /// The activity and state a robot starts with; `rng` is the run's start stream, drawn in
    /// robot-id order.
    fn start(&self, robot_id: RobotId, rng: &mut StepRng) -> (Activity, Self::State);

    /// What the robot perceives for its task set (the step senses the signals). `next` starts as a
    /// copy of its state and becomes its state at the end of the step, before
    /// [`Robot::update`]: the state its neighbours read changes only between steps.
    fn perceive(&self, robot: &Sensing<'_, Self::State>, rng: &mut StepRng, next: &mut Self::State)
    -> Self::Perception;

    /// The end of the robot's step: its state after the move, and which §4.1 rule gives `I`.
    fn update(&self, moved: &Moved, own: &mut Self::State) -> Interaction;
}

impl<R: Robot> Behaviour for R {
    type Tasks = R;
    type Candidates = [Candidate; ROBOT_MAX_TASKS];
    type State = R::State;
    type Scratch = Option<R::State>;
    type Metrics = ();
    type Tally = ();
    type Fast = Scalar;
    const SENSES_NEIGHBOURS: bool = R::SENSES_NEIGHBOURS;

    #[inline]
    fn tasks(&self) -> &R {
        self
    }

    fn start(&self, _: &Scenario, robot_id: RobotId, rng: &mut StepRng) -> (Activity, R::State) {
        Robot::start(self, robot_id, rng)
    }

    #[inline]
    fn perceive(
        &self,
        _: &Env<'_>,
        robot: &Sensing<'_, Self::State>,
        rng: &mut StepRng,
        next: &mut Option<R::State>,
    ) -> R::Perception {
        let mut state = *robot.own;
        let perception = Robot::perceive(self, robot, rng, &mut state);
        *next = Some(state);
        perception
    }

    #[inline]
    fn update(&self, _: &Env<'_>, moved: &Moved, own: &mut R::State, next: &Option<R::State>) -> Effects {
        if let Some(next) = next {
            *own = *next;
        }
        Effects::interaction(Robot::update(self, moved, own))
    }

    fn metrics(&self, _: &World, _: &SwarmMetrics, _: &(), _: RobotsView<'_, Self::State>, _: &mut ()) {}
}
