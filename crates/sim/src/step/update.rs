//! Update: after the moves, every robot's behaviour settles its own state (energy, material) and
//! says which §4.1 rule gives `I`; the step then updates `P` and `I` and publishes the new signal
//! into the back buffer, which neighbours sense at the next step.

use altruist_model::{Activity, ModelParams, Outcome, TaskSet, interactive_update, personal_rule_of, personal_update};

use crate::physics::{MoveOutcome, MoveRequest, Physics};
use crate::space::robots::{Broadcast, RobotState};
use crate::step::behaviour::{Behaviour, Env, Moved};
use crate::step::metrics::SwarmTally;
use crate::step::plan::Plan;

/// What the update reads.
pub(crate) struct UpdateContext<'a, B: Behaviour, P: Physics> {
    pub env: Env<'a>,
    pub physics: &'a P,
    pub behaviour: &'a B,
    pub positions: &'a [glam::Vec2],
    pub plans: &'a [Plan<B::Scratch>],
    pub requests: &'a [MoveRequest],
    pub outcomes: &'a [MoveOutcome],
    /// Whether the step's totals are computed: without, only the overlaps are tallied.
    pub totals: bool,
}

impl<B: Behaviour, P: Physics> UpdateContext<'_, B, P> {
    /// `P`, `I` and the behaviour's state of the robot in slot `i` after the move (§4.1).
    /// The robot is added to `tally` (its new state, and the overlaps its sensing counted) and
    /// to the behaviour's `behaviour_tally` (only the overlaps unless [`UpdateContext::totals`]).
    #[inline(always)]
    pub fn update(
        &self,
        i: usize,
        s: &mut RobotState,
        own: &mut B::State,
        published: &mut Broadcast,
        (tally, behaviour_tally): &mut (SwarmTally, B::Tally),
    ) {
        let sc = self.env.scenario;
        let (model, r): (&ModelParams, _) = (&sc.model, &sc.robots);
        let (plan, mv) = (&self.plans[i], &self.outcomes[i]);
        let p = self.positions[i];
        let displacement = self.physics.displacement(plan.origin, p);
        let moved = displacement.length() > sc.step.still_fraction * r.speed;
        let after = Moved {
            position: p,
            displacement,
            moved,
            activity: plan.activity,
            hindered: self.requests[i].wants_move && !mv.accepted && mv.blocked_by_robot,
            rising_call: plan.rising_call.filter(|_| model.relay_calls),
        };
        let effects = self.behaviour.update(&self.env, &after, own, &plan.scratch);

        // A behaviour whose robots never read `P` and `I` keeps them as they start, and emits
        // nothing (it has no signals: checked when the simulation is built).
        if B::SATISFACTION {
            // Personal satisfaction.
            let outcome = Outcome {
                moved,
                motion: displacement,
                goal: plan.goal,
                extracted: effects.extracted,
                rate: effects.rate,
            };
            let rule = personal_rule_of(self.behaviour.tasks().tasks(), plan.activity);
            s.personal = personal_update(rule, s.personal, &outcome, model.k_personal);

            // Interactive satisfaction.
            let (intensity, emitting) = interactive_update(
                s.signal.intensity,
                effects.interaction,
                model.k_interactive,
                model.k_interactive_relax,
                model.emit_relaxing,
            );
            s.signal = s.signal.advance(intensity);
            s.emitting = emitting && sc.features.signals;
        }

        s.velocity = displacement;
        s.activity = plan.activity;
        s.followed = plan.followed;
        s.side = plan.side;
        s.wall_cut = plan.wall_cut;
        s.altruism_blocked = plan.activity == Activity::Altruism && !moved;
        // Publish: the back buffer becomes what neighbours sense next step.
        *published = Broadcast { signal: s.signal, emitting: s.emitting };
        if self.totals {
            tally.add(s, plan.overlaps);
            self.behaviour.tally(behaviour_tally, s, own);
        } else {
            tally.add_overlaps(plan.overlaps);
        }
    }
}
