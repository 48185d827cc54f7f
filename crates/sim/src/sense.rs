//! Sense and decide: every robot reads the published state of step `t` — the signals of its
//! neighbours, what its behaviour perceives — and runs Algorithm 1 (lines 1–6 `select`, lines 7–9
//! `motion`) into a plan and a move request. Robots read only what the previous step published, so
//! they may be visited in any order and on any thread.

use altruist_model::{
    Activity, Followed, PerceivedSignal, SelectionState, SignalSummary, TaskSet, Ties, motion, select,
};
use glam::Vec2;
use rand::Rng;

use crate::behaviour::{Behaviour, BySlot, Env, Neighbours, Sensing, senses_in_batches};
use crate::grid::NeighbourGrid;
use crate::ids::RobotId;
use crate::physics::{MoveRequest, Physics};
use crate::robots::{Broadcast, Columns};
use crate::seeding::{StepPriorities, robot_rng};

/// A robot's decision for this step, handed from sensing to the update (scratch, reused).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Plan<S> {
    pub origin: Vec2,
    pub goal: Vec2,
    pub activity: Activity,
    pub followed: Option<Followed>,
    /// The followed call's `I_p`, when it is rising (for the relay rule).
    pub rising_call: Option<f32>,
    pub side: i8,
    pub wall_cut: bool,
    /// Robots closer than a diameter, of higher slot (the overlap invariant).
    pub overlaps: u32,
    pub scratch: S,
}

impl<S: Default> Default for Plan<S> {
    fn default() -> Self {
        Plan {
            origin: Vec2::ZERO,
            goal: Vec2::ZERO,
            activity: Activity::Idle,
            followed: None,
            rising_call: None,
            side: 0,
            wall_cut: false,
            overlaps: 0,
            scratch: S::default(),
        }
    }
}

/// What sensing reads: the published state of the step.
pub(crate) struct SenseContext<'a, B: Behaviour, P: Physics> {
    pub env: Env<'a>,
    pub behaviour: &'a B,
    pub physics: &'a P,
    pub robots: &'a Columns<B>,
    /// The signal grid (cells of the signal range), built on the current positions.
    pub grid: &'a NeighbourGrid,
    /// The positions and behaviour states in `grid`'s slot order (empty unless it senses its
    /// neighbours).
    pub by_slot: &'a BySlot<B::State>,
    /// What each robot sensed in its batch, in slot order, and each robot's slot (empty unless
    /// the behaviour senses in batches).
    pub batch_scratch: &'a [B::Scratch],
    pub slot_of_robot: &'a [u32],
    /// The grid that answers contact queries: the physics' own in dense worlds, else `grid`.
    pub contacts: &'a NeighbourGrid,
    /// The world wraps around: queries see across the edges.
    pub periodic: bool,
    /// The step's move priorities.
    pub priorities: StepPriorities,
}

impl<B: Behaviour, P: Physics> SenseContext<'_, B, P> {
    /// Sense and decide for the robot in slot `i`, into its plan and move request (written in
    /// place: a returned pair would be copied twice); returns whether it takes part in the
    /// exchange.
    #[inline]
    pub fn plan(&self, i: usize, out_plan: &mut Plan<B::Scratch>, out_request: &mut MoveRequest) -> bool {
        let sc = self.env.scenario;
        let (r, model, features) = (&sc.robots, &sc.model, &sc.features);
        let robots = self.robots;
        let p = robots.positions[i];
        let s = &robots.states[i];
        let robot_id = robots.ids[i];
        let mut rng = robot_rng(sc.seed, self.env.step, robot_id.0);

        // Sense the signals (and check the invariant: no robot closer than a diameter; no robot can
        // touch an obstacle, since every start position and accepted target is checked free).
        let contact2 = (2.0 * r.radius) * (2.0 * r.radius);
        let followed_source = s.followed.map(|f| f.source);
        // Line 5's ties at random: a key per emitter, seeded by one draw from the robot's generator
        // (drawn only under that reading, so `ties = "lowest-id"` leaves the generator's stream alone).
        let summary = match model.ties {
            Ties::Random if features.signals => SignalSummary::with_random_ties(rng.next_u64()),
            _ => SignalSummary::default(),
        };
        let sense_signals = features.signals;
        let (broadcast, ids) = (&robots.broadcast, &robots.ids);
        let me = i as u32;
        // Without signals only the contact check needs the neighbours: ask for those in contact.
        let (grid, range) = if sense_signals { (self.grid, r.signal_range) } else { (self.contacts, 2.0 * r.radius) };
        let solid = self.physics.solid();
        let mut visit = NeighbourVisit {
            me,
            solid,
            contact2,
            sense_signals,
            followed_source,
            k_altruism: model.k_altruism,
            min_signal_distance: model.min_signal_distance,
            broadcast,
            ids,
            overlaps: 0,
            summary,
        };
        if self.periodic {
            if sense_signals {
                grid.for_each_within_periodic(p, range, |j, offset, d2| visit.visit(j, offset, d2));
            }
        } else {
            grid.for_each_within(p, range, |j, q, d2| visit.visit(j, q - p, d2));
        }
        let NeighbourVisit { summary, overlaps, .. } = visit;

        // What the behaviour perceives, and Algorithm 1, lines 1–6.
        let neighbours =
            Neighbours { grid: self.grid, robots, by_slot: self.by_slot, me, origin: p, periodic: self.periodic };
        let sensing = Sensing { robot_id, position: p, state: s, own: &robots.own[i], neighbours };
        let mut scratch = if senses_in_batches::<B>() {
            self.batch_scratch[self.slot_of_robot[i] as usize]
        } else {
            B::Scratch::default()
        };
        let perception = self.behaviour.perceive(&self.env, &sensing, &mut rng, &mut scratch);
        let mut candidates = B::Candidates::default();
        self.behaviour.tasks().evaluate(&perception, candidates.as_mut());
        let state = SelectionState {
            current: s.activity,
            followed: s.followed,
            personal: s.personal,
            altruism_blocked: s.altruism_blocked,
            calling: s.emitting && s.signal.is_attractive(),
        };
        let decision = select(&state, candidates.as_ref(), &summary, model, features.signals && features.altruism_goal);
        let may_move = self.behaviour.decided(&sensing, &decision, &mut scratch);
        let takes_part = self.behaviour.takes_part(decision.activity, &scratch);

        let mut plan = Plan {
            origin: p,
            goal: decision.goal,
            activity: decision.activity,
            followed: decision.followed,
            rising_call: decision.call.filter(|c| c.signal.is_attractive()).map(|c| c.signal.intensity),
            side: s.side,
            wall_cut: false,
            overlaps,
            scratch,
        };
        let mut request = MoveRequest { target: p, priority: 0, wants_move: false };
        // Lines 7–9, then the physics' target.
        if decision.motion && may_move {
            // The nearest obstacle serves only line 8's sliding: without it, no map query.
            let to_obstacle = if features.sliding {
                let reach = model.obstacle_safety_distance.max(r.radius + r.speed);
                self.env.world.raster.nearest_obstacle(p, reach)
            } else {
                None
            };
            let m = motion(model, features, decision.goal, summary.repulsion, to_obstacle, s.side);
            plan.side = m.side;
            self.behaviour.steered(&decision, &m, &mut plan.scratch);
            let mut displacement = m.velocity.clamp_length_max(1.0) * r.speed;
            if displacement.length_squared() > 0.0 {
                displacement = self.behaviour.avoid(&self.env, &sensing, &decision, displacement, &mut plan.scratch);
            }
            if displacement.length_squared() > 0.0 {
                let aim = self.physics.aim(self.env.world, r, p, displacement, &mut rng);
                plan.wall_cut = aim.wall_cut;
                request.target = aim.target;
                request.wants_move = aim.target != p;
                if request.wants_move {
                    request.priority = self.priorities.of(robot_id.0);
                }
            }
        }
        *out_plan = plan;
        *out_request = request;
        takes_part
    }
}

/// What a robot reads of one neighbour: the overlap check and the neighbour's published signal.
/// A method, not a closure shared by the two query paths, so that each inlines it.
struct NeighbourVisit<'a> {
    me: u32,
    solid: bool,
    contact2: f32,
    sense_signals: bool,
    followed_source: Option<u32>,
    k_altruism: f32,
    min_signal_distance: f32,
    broadcast: &'a [Broadcast],
    ids: &'a [RobotId],
    overlaps: u32,
    summary: SignalSummary,
}

impl NeighbourVisit<'_> {
    #[inline(always)]
    fn visit(&mut self, j: u32, offset: Vec2, d2: f32) {
        if j == self.me {
            return;
        }
        if self.solid && j > self.me && d2 < self.contact2 {
            self.overlaps += 1;
        }
        let b = self.broadcast[j as usize];
        if self.sense_signals && b.emitting {
            self.summary.add(
                PerceivedSignal { source: self.ids[j as usize].0, offset, signal: b.signal },
                self.followed_source,
                self.k_altruism,
                self.min_signal_distance,
            );
        }
    }
}
