//! Sense and decide: every robot reads the published state of step `t` — the signals of its
//! neighbours, what its behaviour perceives — and runs Algorithm 1 (lines 1–6 `select`, lines 7–9
//! `motion`) into a plan and a move request. Robots read only what the previous step published, so
//! they may be visited in any order and on any thread.

use crate::seeding::StepRng;
use altruist_model::fast::lanes::LANE_INDEX;
use altruist_model::fast::lanes::Vec2Lanes;
use altruist_model::fast::lanes::{LANES, f32x8};
use altruist_model::fast::motion::velocity_of_goal_lanes;
use altruist_model::fast::selection::{current_task, lines_1_to_3_lanes, scan_lanes};
use altruist_model::selection::{TaskChoice, lines_4_to_6};
use altruist_model::{
    Decision, PerceivedSignal, SelectionState, SignalSummary, TaskSet, Ties, lines_7_and_8_off, motion, motion_of_goal,
    select,
};
use glam::Vec2;
use rand::Rng;
use wide::{CmpLe, CmpLt};

use crate::physics::{MoveRequest, Physics};
use crate::seeding::{StepPriorities, robot_rng};
use crate::space::grid::NeighbourGrid;
use crate::space::ids::RobotId;
use crate::space::neighbours::{BySlot, Neighbours};
use crate::space::robots::{Broadcast, Columns, RobotState};
use crate::step::behaviour::{Behaviour, Env, FastPaths, LaneRobots, Sensing, in_batches, in_lanes};
use crate::step::network::SignalNetwork;
use crate::step::plan::Plan;

/// What sensing reads: the published state of the step.
pub(crate) struct SenseContext<'a, B: Behaviour, P: Physics> {
    pub env: Env<'a>,
    pub behaviour: &'a B,
    pub physics: &'a P,
    pub robots: &'a Columns<B::State>,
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
    /// The step's move priorities, when the physics reads them ([`Physics::reads_priorities`]).
    pub priorities: Option<StepPriorities>,
    /// The lossy or late network the signals travel over (`None`: the paper's ideal one).
    pub network: Option<&'a SignalNetwork>,
}

impl<B: Behaviour, P: Physics> SenseContext<'_, B, P> {
    /// Sense and decide for the robot in slot `i`, into its plan and move request (written in
    /// place: a returned pair would be copied twice); returns whether it takes part in the
    /// exchange.
    #[inline]
    pub fn plan(&self, i: usize, out_plan: &mut Plan<B::Scratch>, out_request: &mut MoveRequest) -> bool {
        let sc = self.env.scenario;
        let robots = self.robots;
        let robot_id = robots.ids[i];
        let mut rng = robot_rng(sc.seed, self.env.step, robot_id.0);
        if self.senses_nothing() {
            // What `sense_signals` gives then, without building and copying a summary.
            return self.plan_sensed(i, &mut rng, &SignalSummary::EMPTY, 0, out_plan, out_request);
        }
        let (summary, overlaps) = self.sense_signals(i, &mut rng);
        self.plan_sensed(i, &mut rng, &summary, overlaps, out_plan, out_request)
    }

    /// Whether a robot senses nothing of the others but what its behaviour asks for: no signals
    /// (over no network), and no contacts to count (a periodic world's points, or a physics that
    /// is not solid).
    #[inline(always)]
    fn senses_nothing(&self) -> bool {
        !self.env.scenario.features.signals && self.network.is_none() && (self.periodic || !self.physics.solid())
    }

    /// [`SenseContext::plan`] once the signals are sensed: what the behaviour perceives,
    /// Algorithm 1 and the physics' target.
    #[inline(always)]
    fn plan_sensed(
        &self,
        i: usize,
        rng: &mut StepRng,
        summary: &SignalSummary,
        overlaps: u32,
        out_plan: &mut Plan<B::Scratch>,
        out_request: &mut MoveRequest,
    ) -> bool {
        let sc = self.env.scenario;
        // What the behaviour perceives, and Algorithm 1, lines 1–6.
        let sensing = self.sensing(i);
        let mut scratch =
            if in_batches::<B>() { self.batch_scratch[self.slot_of_robot[i] as usize] } else { B::Scratch::default() };
        let perception = self.behaviour.perceive(&self.env, &sensing, rng, &mut scratch);
        let mut candidates = B::Candidates::default();
        // One candidate per task (the buffer may be longer: checked when the simulation is built).
        let tasks = self.behaviour.tasks();
        let n = tasks.tasks().len();
        tasks.evaluate(&perception, &mut candidates.as_mut()[..n]);
        let s = sensing.state;
        let decision =
            select(&self.selection_state(s), &candidates.as_ref()[..n], summary, &sc.model, self.altruism_enabled());
        self.finish(&sensing, rng, summary, overlaps, &decision, scratch, out_plan, out_request)
    }

    /// [`SenseContext::plan`] for the robots of slots `first..first + plans.len()` (at most
    /// [`LANES`]): their signals sensed in SIMD lanes where they lie close together
    /// ([`SenseContext::sense_signals_lanes`]), and their perception, candidates and lines 1–3 too
    /// when the behaviour evaluates in lanes ([`crate::fast::Lanes`]); to the bit what
    /// `plan` gives each robot.
    #[inline]
    pub fn plan_lanes(
        &self,
        first: usize,
        plans: &mut [Plan<B::Scratch>],
        requests: &mut [MoveRequest],
        takes_part: &mut [u8],
    ) {
        let sc = self.env.scenario;
        let robots = self.robots;
        let n = plans.len();
        let range = first..first + n;
        let mut rngs: [StepRng; LANES] = std::array::from_fn(|l| {
            let robot_id = robots.ids[(first + l).min(range.end - 1)];
            robot_rng(sc.seed, self.env.step, robot_id.0)
        });
        let mut summaries = [SignalSummary::default(); LANES];
        let mut overlaps = [0u32; LANES];
        // Sensing nothing: what `sense_signals` gives then, the empty summary and no overlaps.
        if !self.senses_nothing() && !self.sense_signals_lanes(first, n, &mut rngs, &mut summaries, &mut overlaps) {
            for l in 0..n {
                (summaries[l], overlaps[l]) = self.sense_signals(first + l, &mut rngs[l]);
            }
        }
        let lane_robots = LaneRobots {
            robot_ids: &robots.ids[range.clone()],
            positions: &robots.positions[range.clone()],
            states: &robots.states[range.clone()],
            own: &robots.own[range.clone()],
            around: self.neighbours(first, Vec2::ZERO),
        };
        // What each robot sensed in its batch, as `perceive` receives it.
        let mut scratch: [B::Scratch; LANES] = std::array::from_fn(|l| {
            if in_batches::<B>() && l < n {
                self.batch_scratch[self.slot_of_robot[first + l] as usize]
            } else {
                B::Scratch::default()
            }
        });
        let choices = if in_lanes::<B>() {
            let state = |l: usize| &robots.states[(first + l).min(range.end - 1)];
            let current = f32x8::from(std::array::from_fn::<f32, LANES, _>(|l| current_task(state(l).activity)));
            let personal = f32x8::from(std::array::from_fn::<f32, LANES, _>(|l| state(l).personal));
            B::Fast::evaluate_lanes(self.behaviour, &self.env, &lane_robots, &mut rngs, &mut scratch, |candidates| {
                lines_1_to_3_lanes(&scan_lanes(candidates, current), personal).lanes(candidates)
            })
        } else {
            None
        };
        let Some(choices) = choices else {
            for l in 0..n {
                let (plan, request) = (&mut plans[l], &mut requests[l]);
                takes_part[l] =
                    self.plan_sensed(first + l, &mut rngs[l], &summaries[l], overlaps[l], plan, request) as u8;
            }
            return;
        };
        // Lines 4–6, robot by robot (they read each robot's own signals).
        if lines_7_and_8_off(&sc.features) {
            // Lanes past the robots repeat the last one's decision.
            let decisions: [Decision; LANES] = std::array::from_fn(|l| {
                let l = l.min(n - 1);
                self.lines_4_to_6_of(first + l, &choices[l], &summaries[l])
            });
            self.finish_lanes(first, &mut rngs, &overlaps, &decisions, &mut scratch, plans, requests, takes_part);
            return;
        }
        for l in 0..n {
            let sensing = self.sensing(first + l);
            let decision = lines_4_to_6(
                &self.selection_state(sensing.state),
                &choices[l],
                &summaries[l],
                &sc.model,
                self.altruism_enabled(),
            );
            let (plan, request) = (&mut plans[l], &mut requests[l]);
            takes_part[l] =
                self.finish(&sensing, &mut rngs[l], &summaries[l], overlaps[l], &decision, scratch[l], plan, request)
                    as u8;
        }
    }

    /// Lines 4–6 for the robot in slot `i`, from its lines 1–3 and its signals.
    #[inline(always)]
    fn lines_4_to_6_of(&self, i: usize, choice: &TaskChoice, summary: &SignalSummary) -> Decision {
        let sc = self.env.scenario;
        lines_4_to_6(&self.selection_state(&self.robots.states[i]), choice, summary, &sc.model, self.altruism_enabled())
    }

    /// [`SenseContext::finish`] for the robots of [`SenseContext::plan_lanes`] when lines 7 and 8
    /// are off, so that their `V` and displacement depend on their goals alone: those in lanes,
    /// the behaviour's hooks and the physics' target robot by robot.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn finish_lanes(
        &self,
        first: usize,
        rngs: &mut [StepRng; LANES],
        overlaps: &[u32; LANES],
        decisions: &[Decision; LANES],
        scratch: &mut [B::Scratch; LANES],
        plans: &mut [Plan<B::Scratch>],
        requests: &mut [MoveRequest],
        takes_part: &mut [u8],
    ) {
        let sc = self.env.scenario;
        // Lines 7–9 (line 9 alone) for every lane, and at most the speed long; a robot that does
        // not move ignores its lane.
        let goal = |c: fn(Vec2) -> f32| f32x8::from(std::array::from_fn::<f32, LANES, _>(|l| c(decisions[l].goal)));
        let velocity = velocity_of_goal_lanes(&sc.model, Vec2Lanes::new(goal(|g| g.x), goal(|g| g.y)));
        let displacement = velocity.clamp_length_max(1.0).scale(f32x8::splat(sc.robots.speed));
        for (l, ((plan, request), takes_part)) in plans.iter_mut().zip(requests).zip(takes_part).enumerate() {
            let sensing = self.sensing(first + l);
            let decision = &decisions[l];
            let may_move = self.behaviour.decided(&sensing, decision, &mut scratch[l]);
            *takes_part = self.behaviour.takes_part(decision.activity, &scratch[l]) as u8;
            *plan = self.plan_of(&sensing, decision, overlaps[l], scratch[l]);
            *request = MoveRequest { target: sensing.position, priority: 0, wants_move: false };
            if decision.motion && may_move {
                let m = motion_of_goal(decision.goal, velocity.lane(l));
                plan.side = m.side;
                self.behaviour.steered(decision, &m, &mut plan.scratch);
                self.request(&sensing, &mut rngs[l], decision, displacement.lane(l), plan, request);
            }
        }
    }

    /// [`SenseContext::sense_signals`] for the robots of slots `first..first + n` at once, when
    /// they lie close together in a bounded world: the rows of grid cells around them are read
    /// once, each candidate measured from the `n` robots in SIMD lanes. Every robot sees its
    /// neighbours in the order of its own query (ascending grid slots), with the same offsets and
    /// `d²` to the bit. Returns false, having done nothing, when it does not apply.
    #[inline(always)]
    fn sense_signals_lanes(
        &self,
        first: usize,
        n: usize,
        rngs: &mut [StepRng; LANES],
        summaries: &mut [SignalSummary; LANES],
        overlaps: &mut [u32; LANES],
    ) -> bool {
        let sc = self.env.scenario;
        let (r, model, features) = (&sc.robots, &sc.model, &sc.features);
        if self.periodic || !features.signals || self.network.is_some() {
            return false;
        }
        let robots = self.robots;
        let positions = &robots.positions[first..first + n];
        let (mut lo, mut hi) = (positions[0], positions[0]);
        for &p in &positions[1..] {
            (lo, hi) = (lo.min(p), hi.max(p));
        }
        let range = r.signal_range;
        // Robots in consecutive slots lie along a row of cells (the step re-sorts them into cell
        // order): one scan of the box around them reads each candidate once, where their own
        // queries would read it up to three times. Spread ones are scanned one by one.
        let spread = hi - lo;
        if spread.x > LANE_SCAN_WIDTH * range || spread.y > LANE_SCAN_HEIGHT * range {
            return false;
        }
        let mut followed_source = [None; LANES];
        for l in 0..n {
            followed_source[l] = robots.states[first + l].followed.map(|f| f.source);
            summaries[l] = self.empty_summary(&mut rngs[l]);
        }
        let px = f32x8::from(std::array::from_fn::<f32, LANES, _>(|l| positions[l.min(n - 1)].x));
        let py = f32x8::from(std::array::from_fn::<f32, LANES, _>(|l| positions[l.min(n - 1)].y));
        let valid = f32x8::from(LANE_INDEX).cmp_lt(f32x8::splat(n as f32));
        let r2 = f32x8::splat(range * range);
        let contact2 = (2.0 * r.radius) * (2.0 * r.radius);
        let solid = self.physics.solid();
        let (broadcast, ids) = (&robots.broadcast, &robots.ids);
        let (slot_positions, entries) = (self.grid.slot_positions(), self.grid.cell_order());
        self.grid.for_each_block_range((lo, hi), range, false, |slots, _| {
            for k in slots {
                let q = slot_positions[k];
                let (dx, dy) = (f32x8::splat(q.x) - px, f32x8::splat(q.y) - py);
                let d2 = dx * dx + dy * dy;
                let mut bits = (d2.cmp_le(r2) & valid).move_mask() as u32;
                let j = entries[k];
                let own_lane = (j as usize).wrapping_sub(first);
                if own_lane < n {
                    bits &= !(1 << own_lane);
                }
                if bits == 0 {
                    continue;
                }
                let (dx, dy, d2) = (dx.to_array(), dy.to_array(), d2.to_array());
                let b = broadcast[j as usize];
                while bits != 0 {
                    let l = bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    if solid && j as usize > first + l && d2[l] < contact2 {
                        overlaps[l] += 1;
                    }
                    if b.emitting {
                        summaries[l].add(
                            PerceivedSignal {
                                source: ids[j as usize].0,
                                offset: Vec2::new(dx[l], dy[l]),
                                signal: b.signal,
                            },
                            followed_source[l],
                            model.k_altruism,
                            model.min_signal_distance,
                        );
                    }
                }
            }
        });
        true
    }

    /// Whether lines 4–6 run.
    #[inline(always)]
    fn altruism_enabled(&self) -> bool {
        let features = &self.env.scenario.features;
        features.signals && features.altruism_goal
    }

    /// What Algorithm 1 knows of the robot.
    #[inline(always)]
    fn selection_state(&self, s: &RobotState) -> SelectionState {
        SelectionState {
            current: s.activity,
            followed: s.followed,
            personal: s.personal,
            altruism_blocked: s.altruism_blocked,
            calling: s.emitting && s.signal.is_attractive(),
        }
    }

    /// The robot in slot `i` as its behaviour senses it.
    #[inline(always)]
    fn sensing(&self, i: usize) -> Sensing<'_, B::State> {
        let robots = self.robots;
        let p = robots.positions[i];
        let neighbours = self.neighbours(i, p);
        Sensing { robot_id: robots.ids[i], position: p, state: &robots.states[i], own: &robots.own[i], neighbours }
    }

    /// The other robots around the robot in slot `i`, at `origin`.
    #[inline(always)]
    fn neighbours(&self, i: usize, origin: Vec2) -> Neighbours<'_, B::State> {
        Neighbours {
            grid: self.grid,
            robots: self.robots,
            by_slot: self.by_slot,
            me: i as u32,
            origin,
            periodic: self.periodic,
            declared: B::SENSES_NEIGHBOURS,
        }
    }

    /// The signals the robot in slot `i` senses, and its overlaps (the invariant: no robot closer
    /// than a diameter; no robot can touch an obstacle, since every start position and accepted
    /// target is checked free). Draws line 5's tie salt from `rng` under that reading.
    #[inline(always)]
    fn sense_signals(&self, i: usize, rng: &mut StepRng) -> (SignalSummary, u32) {
        let sc = self.env.scenario;
        let (r, model, features) = (&sc.robots, &sc.model, &sc.features);
        let robots = self.robots;
        let p = robots.positions[i];
        let s = &robots.states[i];
        let contact2 = (2.0 * r.radius) * (2.0 * r.radius);
        let followed_source = s.followed.map(|f| f.source);
        let summary = self.empty_summary(rng);
        let sense_signals = features.signals;
        let (broadcast, ids) = (&robots.broadcast, &robots.ids);
        let me = i as u32;
        if let Some(network) = self.network {
            return self.sense_over(network, i, summary);
        }
        if self.senses_nothing() {
            return (summary, 0);
        }
        let solid = self.physics.solid();
        // Without signals only the contact check needs the neighbours: ask for those in contact.
        let (grid, range) = if sense_signals { (self.grid, r.signal_range) } else { (self.contacts, 2.0 * r.radius) };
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
        (visit.summary, visit.overlaps)
    }

    /// [`SenseContext::sense_signals`] over a lossy or late network: the contacts from the
    /// current positions, the signals from what arrives at this step (sent `delay` steps ago, from
    /// where its emitter was then, each message lost or not by the network's verdict).
    fn sense_over(&self, network: &SignalNetwork, i: usize, mut summary: SignalSummary) -> (SignalSummary, u32) {
        let sc = self.env.scenario;
        let (r, model) = (&sc.robots, &sc.model);
        let robots = self.robots;
        let p = robots.positions[i];
        let me = i as u32;
        let receiver = robots.ids[i].0;
        let contact2 = (2.0 * r.radius) * (2.0 * r.radius);
        let mut overlaps = 0u32;
        if self.physics.solid() {
            self.contacts.for_each_within(p, 2.0 * r.radius, |j, _, d2| {
                if j > me && d2 < contact2 {
                    overlaps += 1;
                }
            });
        }
        let Some(sent) = self.env.step.checked_sub(network.delay()) else {
            return (summary, overlaps);
        };
        if !sc.features.signals {
            return (summary, overlaps);
        }
        let Some((by_id, moved)) = network.arriving(self.env.step) else {
            return (summary, overlaps);
        };
        let followed_source = robots.states[i].followed.map(|f| f.source);
        let range2 = r.signal_range * r.signal_range;
        let (ids, broadcast) = (&robots.ids, &robots.broadcast);
        self.grid.for_each_within(p, r.signal_range + moved, |j, _, _| {
            if j == me {
                return;
            }
            let emitter = ids[j as usize].0;
            // Without a delay what arrives is the broadcast being sensed (`by_id` is empty).
            let (position, b) = match by_id.get(emitter as usize) {
                Some(published) => (published.position, published.broadcast),
                None => (robots.positions[j as usize], broadcast[j as usize]),
            };
            if !b.emitting || position.distance_squared(p) > range2 || network.lost(sent, receiver, emitter) {
                return;
            }
            summary.add(
                PerceivedSignal { source: emitter, offset: position - p, signal: b.signal },
                followed_source,
                model.k_altruism,
                model.min_signal_distance,
            );
        });
        (summary, overlaps)
    }

    /// A robot's summary before it senses any signal. Line 5's ties at random: a key per emitter,
    /// seeded by one draw from the robot's generator (drawn only under that reading and with
    /// signals, so `ties = "lowest-id"` leaves the generator's stream alone).
    #[inline(always)]
    fn empty_summary(&self, rng: &mut StepRng) -> SignalSummary {
        let sc = self.env.scenario;
        match sc.model.ties {
            Ties::Random if sc.features.signals => SignalSummary::with_random_ties(rng.next_u64()),
            _ => SignalSummary::default(),
        }
    }

    /// After lines 1–6: the behaviour's hooks, lines 7–9 and the physics' target, into the plan
    /// and the move request; returns whether the robot takes part in the exchange.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn finish(
        &self,
        sensing: &Sensing<'_, B::State>,
        rng: &mut StepRng,
        summary: &SignalSummary,
        overlaps: u32,
        decision: &Decision,
        mut scratch: B::Scratch,
        out_plan: &mut Plan<B::Scratch>,
        out_request: &mut MoveRequest,
    ) -> bool {
        let sc = self.env.scenario;
        let (r, model, features) = (&sc.robots, &sc.model, &sc.features);
        let (p, s) = (sensing.position, sensing.state);
        let may_move = self.behaviour.decided(sensing, decision, &mut scratch);
        let takes_part = self.behaviour.takes_part(decision.activity, &scratch);

        let mut plan = self.plan_of(sensing, decision, overlaps, scratch);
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
            self.behaviour.steered(decision, &m, &mut plan.scratch);
            let displacement = m.velocity.clamp_length_max(1.0) * r.speed;
            self.request(sensing, rng, decision, displacement, &mut plan, &mut request);
        }
        *out_plan = plan;
        *out_request = request;
        takes_part
    }

    /// The plan of a robot that decided `decision`, before lines 7–9.
    #[inline(always)]
    fn plan_of(
        &self,
        sensing: &Sensing<'_, B::State>,
        decision: &Decision,
        overlaps: u32,
        scratch: B::Scratch,
    ) -> Plan<B::Scratch> {
        Plan {
            origin: sensing.position,
            goal: decision.goal,
            activity: decision.activity,
            followed: decision.followed,
            rising_call: decision.call.filter(|c| c.signal.is_attractive()).map(|c| c.signal.intensity),
            side: sensing.state.side,
            wall_cut: false,
            overlaps,
            scratch,
        }
    }

    /// After lines 7–9, from the architecture's `displacement` (at most the speed long): the
    /// behaviour's avoidance, then the physics' target, into the plan and the move request.
    #[inline(always)]
    fn request(
        &self,
        sensing: &Sensing<'_, B::State>,
        rng: &mut StepRng,
        decision: &Decision,
        mut displacement: Vec2,
        plan: &mut Plan<B::Scratch>,
        request: &mut MoveRequest,
    ) {
        let p = sensing.position;
        if displacement.length_squared() > 0.0 {
            displacement = self.behaviour.avoid(&self.env, sensing, decision, displacement, &mut plan.scratch);
        }
        if displacement.length_squared() > 0.0 {
            let aim = self.physics.aim(self.env.world, &self.env.scenario.robots, p, displacement, rng);
            plan.wall_cut = aim.wall_cut;
            request.target = aim.target;
            request.wants_move = aim.target != p;
            if request.wants_move
                && let Some(priorities) = &self.priorities
            {
                request.priority = priorities.of(sensing.robot_id.0);
            }
        }
    }
}

/// [`SenseContext::sense_signals_lanes`] scans a batch at once when its robots lie within a box
/// of this many signal ranges across…
const LANE_SCAN_WIDTH: f32 = 16.0;
/// …and of this many down.
const LANE_SCAN_HEIGHT: f32 = 2.0;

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
