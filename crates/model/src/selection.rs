//! Algorithm 1, lines 1–6: which task the robot performs now and its goal vector.
//!
//! Behaviour is data: the caller evaluates its primitive behaviours into [`Candidate`]s
//! (`Cond`, `Int`, survival or not, motion or static, and the task's own goal vector), the
//! perceived signals into a [`SignalSummary`], and [`select`] decides. No world is needed to test it.

use glam::Vec2;
use serde::{Deserialize, Serialize};

use crate::altruism::{PerceivedSignal, SignalSummary, altruism_vector};
use crate::params::ModelParams;

/// Index of a primitive behaviour in the caller's task set (see [`crate::TaskSet`]).
pub type TaskId = u8;

/// What a robot is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Activity {
    /// One of the task set's primitive behaviours.
    Task(TaskId),
    /// The altruistic behaviour: following the altruism vector of one signal (lines 4–6).
    Altruism,
    /// No behaviour is triggered (a task set in which nothing always holds).
    Idle,
}

/// One primitive behaviour, evaluated on the robot's current perceptions (§3.1). The default is
/// task 0, not triggered.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Candidate {
    /// Which behaviour.
    pub task: TaskId,
    /// A function for survival: it pre-empts every other task (subsumption). Survival candidates
    /// are listed in priority order.
    pub survival: bool,
    /// A motion task (it has a goal vector), rather than a static action.
    pub motion: bool,
    /// `Cond(task)`: its release conditions hold.
    pub triggered: bool,
    /// `Int(task)` in `[0, 1]`.
    pub intensity: f32,
    /// `V_task`, the task's goal vector, when it is a motion.
    pub goal: Vec2,
}

/// The signal an altruistic robot follows, remembered from one step to the next (line 4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Followed {
    /// The emitter.
    pub source: u32,
    /// `S(ΔI_c)` as perceived at the previous step.
    pub sign: f32,
}

/// What the robot knows of itself when it selects (the algorithm's `Data`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelectionState {
    /// `task_c`.
    pub current: Activity,
    /// The signal followed, when `current` is [`Activity::Altruism`].
    pub followed: Option<Followed>,
    /// `P`, the personal satisfaction.
    pub personal: f32,
    /// Reading for line 4: the altruistic move was blocked last step. An altruistic task then ends
    /// and is selected anew, so that two robots cannot hold each other in it for ever (the
    /// continuity of `S` would otherwise keep a blocked robot's falling sign alive).
    pub altruism_blocked: bool,
    /// Reading for line 5: the robot's own emitted signal is an attractive call (it loads at a
    /// mine, or relays a call). Such a robot is itself the attraction; answering another call would
    /// pull caller and relay toward each other and dissolve both, so it answers repulsive signals
    /// only (line 4 still continues a call it already follows).
    pub calling: bool,
}

/// Which line of Algorithm 1 decided.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Line {
    /// Line 1: a survival function.
    Survival,
    /// Line 4: the altruistic task goes on.
    Continue,
    /// Line 6: altruism replaces the candidate task.
    Altruism,
    /// Lines 3 and 6 (else branch): the candidate task `task_n`.
    Task,
}

/// The outcome of lines 1–6.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    /// The new `task_c`.
    pub activity: Activity,
    /// `V_goal` (zero for a static action).
    pub goal: Vec2,
    /// Whether the activity is a motion (lines 7–9 apply).
    pub motion: bool,
    /// The followed signal when the activity is altruism.
    pub followed: Option<Followed>,
    /// The followed signal's current reading, for the relay rule `I = I_p/2` (§4.1).
    pub call: Option<PerceivedSignal>,
    /// `F`, the intensity of the candidate task's selection (line 3).
    pub intensity: f32,
    /// The line that decided.
    pub line: Line,
}

/// Lines 2–3: the triggered non-survival task of largest `Int` (ties: the first listed).
pub fn strongest_task(candidates: &[Candidate]) -> Option<&Candidate> {
    scan(candidates, Activity::Idle).strongest
}

/// What lines 1–3 need of the candidates, read in one pass.
struct Scan<'a> {
    /// Line 1: the first triggered survival function.
    survival: Option<&'a Candidate>,
    /// The current task, when it is a triggered primitive behaviour.
    current: Option<&'a Candidate>,
    /// Lines 2–3: the strongest triggered primitive behaviour (ties: the first listed).
    strongest: Option<&'a Candidate>,
}

fn scan(candidates: &[Candidate], current: Activity) -> Scan<'_> {
    let current_id = match current {
        Activity::Task(id) => Some(id),
        _ => None,
    };
    let mut out = Scan { survival: None, current: None, strongest: None };
    for c in candidates.iter().filter(|c| c.triggered) {
        if c.survival {
            out.survival = out.survival.or(Some(c));
            continue;
        }
        if out.current.is_none() && current_id == Some(c.task) {
            out.current = Some(c);
        }
        if out.strongest.is_none_or(|b| b.intensity < c.intensity) {
            out.strongest = Some(c);
        }
    }
    out
}

/// Line 6's test: altruism wins exactly when `α·|I_max| > (1 − α)·F`.
pub fn altruism_wins(alpha: f32, strongest_signal: f32, intensity: f32) -> bool {
    alpha * strongest_signal.abs() > (1.0 - alpha) * intensity
}

/// Algorithm 1, lines 1–6.
///
/// `altruism_enabled` switches lines 4–6 off (the corridor study's types 1 and 2).
pub fn select(
    state: &SelectionState,
    candidates: &[Candidate],
    signals: &SignalSummary,
    params: &ModelParams,
    altruism_enabled: bool,
) -> Decision {
    let Scan { survival, current, strongest: best } = scan(candidates, state.current);

    // Line 1: survival functions first, in priority order.
    if let Some(c) = survival {
        return task_decision(c, c.intensity, Line::Survival);
    }

    // Lines 2–3. Reading: the current task is a candidate only while its own `Cond` holds and it
    // is a primitive behaviour; otherwise the strongest triggered task is `task_n`.
    let (task_n, f) = match (best, current) {
        (Some(m), Some(c)) if m.intensity <= state.personal => (Some(c), state.personal),
        (Some(m), _) => (Some(m), m.intensity),
        (None, Some(c)) => (Some(c), state.personal),
        (None, None) => (None, state.personal),
    };

    if altruism_enabled {
        // Line 4: keep the altruistic task while its signal keeps the sign of its variation.
        if state.current == Activity::Altruism
            && !(params.trap_rule && state.altruism_blocked)
            && let (Some(followed), Some(seen)) = (state.followed, signals.followed)
            && seen.signal.sign != 0.0
            && seen.signal.sign == followed.sign
        {
            return altruism_decision(seen, f, params, Line::Continue);
        }
        // Lines 5–6.
        let strongest = if state.calling { signals.strongest_repulsive } else { signals.strongest };
        if let Some(strongest) = strongest
            && strongest.signal.sign != 0.0
            && altruism_wins(params.alpha, strongest.signal.intensity, f)
        {
            return altruism_decision(strongest, f, params, Line::Altruism);
        }
    }

    match task_n {
        Some(c) => task_decision(c, f, Line::Task),
        None => Decision {
            activity: Activity::Idle,
            goal: Vec2::ZERO,
            motion: false,
            followed: None,
            call: None,
            intensity: f,
            line: Line::Task,
        },
    }
}

fn task_decision(c: &Candidate, intensity: f32, line: Line) -> Decision {
    Decision {
        activity: Activity::Task(c.task),
        goal: if c.motion { c.goal } else { Vec2::ZERO },
        motion: c.motion,
        followed: None,
        call: None,
        intensity,
        line,
    }
}

/// Line 6: `V_goal = ϑ_{I_max}`, eq. 1 toward (or away from) the emitter of the followed signal.
fn altruism_decision(s: PerceivedSignal, intensity: f32, params: &ModelParams, line: Line) -> Decision {
    Decision {
        activity: Activity::Altruism,
        goal: altruism_vector(
            params.k_altruism,
            s.signal.sign,
            s.signal.intensity,
            s.offset,
            params.min_signal_distance,
        ),
        motion: true,
        followed: Some(Followed { source: s.source, sign: s.signal.sign }),
        call: Some(s),
        intensity,
        line,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::Signal;

    const EXPLORE: TaskId = 0;
    const GO: TaskId = 1;
    const LOAD: TaskId = 2;
    const FLEE: TaskId = 3;

    fn cand(task: TaskId, survival: bool, motion: bool, triggered: bool, intensity: f32) -> Candidate {
        Candidate { task, survival, motion, triggered, intensity, goal: Vec2::new(task as f32 + 1.0, 0.0) }
    }

    fn state(current: Activity, personal: f32) -> SelectionState {
        SelectionState { current, followed: None, personal, altruism_blocked: false, calling: false }
    }

    fn signal(source: u32, intensity: f32, sign: f32) -> SignalSummary {
        let mut s = SignalSummary::default();
        s.add(
            PerceivedSignal {
                source,
                offset: Vec2::new(2.0, 0.0),
                signal: Signal { intensity, variation: sign, sign },
            },
            None,
            1.0,
            0.5,
        );
        s
    }

    fn params(alpha: f32) -> ModelParams {
        ModelParams { alpha, ..ModelParams::default() }
    }

    #[test]
    fn survival_preempts_everything_in_priority_order() {
        let cs = [
            cand(EXPLORE, false, true, true, 1.0),
            cand(FLEE, true, true, true, 0.1),
            cand(LOAD, true, false, true, 0.9),
        ];
        let strong = signal(9, 1.0, 1.0);
        let d = select(&state(Activity::Task(EXPLORE), 0.0), &cs, &strong, &params(1.0), true);
        assert_eq!(d.activity, Activity::Task(FLEE));
        assert_eq!(d.line, Line::Survival);
        assert_eq!(d.goal, Vec2::new(4.0, 0.0));
    }

    #[test]
    fn a_task_replaces_the_current_one_only_when_its_intensity_exceeds_p() {
        let cs = [cand(EXPLORE, false, true, true, 0.3), cand(GO, false, true, true, 0.6)];
        let none = SignalSummary::default();
        // Int(GO) = 0.6 > P = 0.5: GO replaces EXPLORE, F = 0.6.
        let d = select(&state(Activity::Task(EXPLORE), 0.5), &cs, &none, &params(0.7), true);
        assert_eq!((d.activity, d.intensity), (Activity::Task(GO), 0.6));
        // Int(GO) = 0.6 = P: not greater, EXPLORE stays, F = P.
        let d = select(&state(Activity::Task(EXPLORE), 0.6), &cs, &none, &params(0.7), true);
        assert_eq!((d.activity, d.intensity), (Activity::Task(EXPLORE), 0.6));
        // A current task whose Cond no longer holds is not kept.
        let cs2 = [cand(EXPLORE, false, true, true, 0.3), cand(LOAD, false, false, false, 1.0)];
        let d = select(&state(Activity::Task(LOAD), 1.0), &cs2, &none, &params(0.7), true);
        assert_eq!(d.activity, Activity::Task(EXPLORE));
    }

    #[test]
    fn altruism_wins_exactly_above_the_threshold() {
        // α = 0.5, F = Int(GO) = 0.6: altruism needs 0.5·|I| > 0.5·0.6, i.e. |I| > 0.6.
        let cs = [cand(GO, false, true, true, 0.6)];
        let above = select(&state(Activity::Task(GO), 0.0), &cs, &signal(4, 0.61, 1.0), &params(0.5), true);
        assert_eq!((above.activity, above.line), (Activity::Altruism, Line::Altruism));
        // V_goal = eq. 1: k=2 (default), S=+1, |I|=0.61, BA=(2,0): 2·0.61/4·(2,0) = (0.61, 0).
        assert!((above.goal - Vec2::new(0.61, 0.0)).length() < 1e-6);
        assert_eq!(above.followed, Some(Followed { source: 4, sign: 1.0 }));
        let below = select(&state(Activity::Task(GO), 0.0), &cs, &signal(4, 0.59, 1.0), &params(0.5), true);
        assert_eq!(below.activity, Activity::Task(GO));
        // Equality is not enough: α|I| = (1−α)F gives the task.
        assert!(!altruism_wins(0.5, 0.6, 0.6));
        assert!(altruism_wins(0.5, 0.600_001, 0.6));
        // With the altruism lines switched off, no signal wins.
        let off = select(&state(Activity::Task(GO), 0.0), &cs, &signal(4, 1.0, 1.0), &params(1.0), false);
        assert_eq!(off.activity, Activity::Task(GO));
    }

    #[test]
    fn line_4_continues_while_the_sign_holds_and_not_when_blocked() {
        // F = Int(GO) = 1.0 and α = 0.2 make line 6 impossible: only line 4 can keep altruism.
        let cs = [cand(GO, false, true, true, 1.0)];
        let mut st = state(Activity::Altruism, 0.0);
        st.followed = Some(Followed { source: 4, sign: 1.0 });
        let mut seen = SignalSummary::default();
        let sig = PerceivedSignal {
            source: 4,
            offset: Vec2::new(0.0, 2.0),
            signal: Signal { intensity: 0.3, variation: 0.0, sign: 1.0 },
        };
        seen.add(sig, Some(4), 1.0, 0.5);
        let d = select(&st, &cs, &seen, &params(0.2), true);
        assert_eq!((d.activity, d.line), (Activity::Altruism, Line::Continue));
        assert!(d.goal.y > 0.0, "toward the rising emitter");
        // The sign flipped: line 4 fails and line 6 does not pass, so the task comes back.
        let mut flipped = SignalSummary::default();
        flipped.add(PerceivedSignal { signal: Signal { sign: -1.0, ..sig.signal }, ..sig }, Some(4), 1.0, 0.5);
        assert_eq!(select(&st, &cs, &flipped, &params(0.2), true).activity, Activity::Task(GO));
        // Blocked last step: re-selected even though the sign holds.
        st.altruism_blocked = true;
        assert_eq!(select(&st, &cs, &seen, &params(0.2), true).activity, Activity::Task(GO));
        // Without the trap rule (line 4 as printed) the blocked altruist continues.
        let printed = ModelParams { trap_rule: false, ..params(0.2) };
        assert_eq!(select(&st, &cs, &seen, &printed, true).line, Line::Continue);
    }

    #[test]
    fn a_calling_robot_answers_only_repulsion() {
        let cs = [cand(LOAD, false, false, true, 1.0)];
        let mut st = state(Activity::Task(LOAD), 1.0);
        st.calling = true;
        // A strong attractive call does not pull a caller away: α = 0.9, 0.9·0.9 > 0.1·1.
        let d = select(&st, &cs, &signal(4, 0.9, 1.0), &params(0.9), true);
        assert_eq!(d.activity, Activity::Task(LOAD));
        // A strong repulsion does.
        let d = select(&st, &cs, &signal(4, -0.9, -1.0), &params(0.9), true);
        assert_eq!(d.activity, Activity::Altruism);
        assert!(d.goal.x < 0.0, "away from the emitter at +x");
    }

    #[test]
    fn strongest_task_prefers_first_on_ties_and_skips_survival() {
        let cs = [
            cand(FLEE, true, true, true, 1.0),
            cand(EXPLORE, false, true, true, 0.5),
            cand(GO, false, true, true, 0.5),
        ];
        assert_eq!(strongest_task(&cs).map(|c| c.task), Some(EXPLORE));
        let idle = select(
            &state(Activity::Idle, 0.0),
            &[cand(GO, false, true, false, 0.5)],
            &SignalSummary::default(),
            &params(0.5),
            true,
        );
        assert_eq!(idle.activity, Activity::Idle);
    }
}
