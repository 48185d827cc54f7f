//! Algorithm 1, lines 1–6: which task the robot performs now and its goal vector.
//!
//! Behaviour is data: the caller evaluates its primitive behaviours into [`Candidate`]s
//! (`Cond`, `Int`, survival or not, motion or static, and the task's own goal vector), the
//! perceived signals into a [`SignalSummary`], and [`select`] decides. No world is needed to test it.

use glam::Vec2;
use serde::{Deserialize, Serialize};

use crate::altruism::{PerceivedSignal, SignalSummary, altruism_vector};
use crate::params::{Eq1, Line4, ModelParams};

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

impl Candidate {
    /// A motion task `task` (not a survival function): `Cond`, `Int` and its goal vector `V_task`.
    pub const fn motion(task: TaskId, triggered: bool, intensity: f32, goal: Vec2) -> Candidate {
        Candidate { task, survival: false, motion: true, triggered, intensity, goal }
    }

    /// A static action `task` (not a survival function): `Cond` and `Int`.
    pub const fn action(task: TaskId, triggered: bool, intensity: f32) -> Candidate {
        Candidate { task, survival: false, motion: false, triggered, intensity, goal: Vec2::ZERO }
    }
}

/// The signal an altruistic robot follows, remembered from one step to the next (line 4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Followed {
    /// The emitter.
    pub source: u32,
    /// `S(ΔI_c)` as perceived at the previous step.
    pub sign: f32,
    /// `sign(ΔI_c)` as perceived at the previous step, without `S`'s continuity rule: −1, 0 or +1
    /// (line 4 as printed).
    #[serde(default)]
    pub trend: f32,
}

/// `sign(x)` as line 4 prints it: −1, 0 or +1 (0 for a zero variation).
pub fn plain_sign(x: f32) -> f32 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Line 4's test: whether the followed signal, remembered as `followed` and perceived now as
/// `seen`, "keeps the same sign of variation" under the reading `line4`.
pub fn keeps_sign(line4: Line4, followed: &Followed, seen: &PerceivedSignal) -> bool {
    match line4 {
        Line4::Sign => {
            let now = plain_sign(seen.signal.variation);
            now != 0.0 && now == followed.trend
        }
        Line4::Continuity => seen.signal.sign != 0.0 && seen.signal.sign == followed.sign,
    }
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
    /// The altruistic move was blocked last step. With the trap rule (`model.trap_rule`, an
    /// option) an altruistic task then ends and is selected anew.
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

/// What lines 1–6 use of a candidate: its id, whether it is a motion, and its goal vector (zero
/// for a static action).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChosenTask {
    /// Its id.
    pub task: TaskId,
    /// A motion.
    pub motion: bool,
    /// `V_task` for a motion, else zero.
    pub goal: Vec2,
}

impl ChosenTask {
    /// Candidate `c`, as [`select`] uses it.
    #[inline(always)]
    pub fn of(c: &Candidate) -> ChosenTask {
        ChosenTask { task: c.task, motion: c.motion, goal: if c.motion { c.goal } else { Vec2::ZERO } }
    }
}

/// The outcome of lines 1–3: the task to perform unless altruism replaces it, and `F`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskChoice {
    /// Line 1 decided: `task` is the first triggered survival function.
    pub survival: bool,
    /// `task_n` (or the survival function); `None` when no task is triggered.
    pub task: Option<ChosenTask>,
    /// `F` (line 3), or the survival function's `Int`.
    pub intensity: f32,
}

/// Line 2: `task_m`, the triggered non-survival task of largest `Int` (ties: the first listed).
#[inline]
pub fn strongest_task(candidates: &[Candidate]) -> Option<&Candidate> {
    let mut task_m: Option<&Candidate> = None;
    for c in candidates.iter().filter(|c| c.triggered && !c.survival) {
        if task_m.is_none_or(|m| m.intensity < c.intensity) {
            task_m = Some(c);
        }
    }
    task_m
}

/// Algorithm 1, lines 1–3: a survival function, else `task_n` and `F`.
///
/// Reading of lines 2–3: the current task `task_c` stays (with `F = P`) only while it is a
/// primitive behaviour whose `Cond` holds; otherwise `task_m` is `task_n`, with `F = Int(task_m)`.
/// Inlined, so that a task set of known size (one task, say) runs it unrolled.
#[inline]
pub fn lines_1_to_3(candidates: &[Candidate], current: Activity, personal: f32) -> TaskChoice {
    // Line 1: "if survival function triggered": the first listed has priority (subsumption).
    if let Some(survival) = candidates.iter().find(|c| c.survival && c.triggered) {
        return TaskChoice { survival: true, task: Some(ChosenTask::of(survival)), intensity: survival.intensity };
    }
    // Line 2: task_m ← the triggered task of largest Int.
    let task_m = strongest_task(candidates);
    let task_c = match current {
        Activity::Task(id) => candidates.iter().find(|c| c.triggered && !c.survival && c.task == id),
        Activity::Altruism | Activity::Idle => None,
    };
    // Line 3: if Int(task_m) > P then task_n = task_m, F = Int(task_m); else task_n = task_c, F = P.
    let (task_n, f) = match (task_m, task_c) {
        (Some(m), Some(c)) if m.intensity <= personal => (Some(c), personal),
        (Some(m), _) => (Some(m), m.intensity),
        (None, c) => (c, personal),
    };
    TaskChoice { survival: false, task: task_n.map(ChosenTask::of), intensity: f }
}

/// Line 6's test: altruism wins exactly when `α·|I_max| > (1 − α)·F`.
pub fn altruism_wins(alpha: f32, strongest_signal: f32, intensity: f32) -> bool {
    alpha * strongest_signal.abs() > (1.0 - alpha) * intensity
}

/// Algorithm 1, lines 1–6: [`lines_1_to_3`], then [`lines_4_to_6`].
///
/// `altruism_enabled` switches lines 4–6 off (the corridor study's types 1 and 2).
#[inline(always)]
pub fn select(
    state: &SelectionState,
    candidates: &[Candidate],
    signals: &SignalSummary,
    params: &ModelParams,
    altruism_enabled: bool,
) -> Decision {
    let choice = lines_1_to_3(candidates, state.current, state.personal);
    lines_4_to_6(state, &choice, signals, params, altruism_enabled)
}

/// Algorithm 1 from lines 1–3's outcome on: the survival function (line 1), or lines 4–6, else
/// `task_n`.
#[inline(always)]
pub fn lines_4_to_6(
    state: &SelectionState,
    choice: &TaskChoice,
    signals: &SignalSummary,
    params: &ModelParams,
    altruism_enabled: bool,
) -> Decision {
    let f = choice.intensity;
    let task_decision = |c: ChosenTask, line| Decision {
        activity: Activity::Task(c.task),
        goal: c.goal,
        motion: c.motion,
        followed: None,
        call: None,
        intensity: f,
        line,
    };

    // Line 1: a survival function; "if motion task then compute V_goal".
    if choice.survival
        && let Some(c) = choice.task
    {
        return task_decision(c, Line::Survival);
    }

    if altruism_enabled {
        // Line 4: "if task_c is altruism and sign(ΔI_c(t)) = sign(ΔI_c(t − T)) then continue task_c".
        if state.current == Activity::Altruism
            && !(params.trap_rule && state.altruism_blocked)
            && let (Some(followed), Some(seen)) = (state.followed, signals.followed)
            && keeps_sign(params.line4, &followed, &seen)
        {
            return altruism_decision(seen, f, params, Line::Continue);
        }
        // Line 5: I_max = Max(|I_1|, |I_2|, …) (a calling robot reads repulsions only).
        let strongest = if state.calling { &signals.strongest_repulsive } else { &signals.strongest };
        // Line 6: "if α·|I_max| > (1 − α)·F then V_goal = ϑ_{I_max}".
        if let Some(strongest) = strongest
            && strongest.signal.sign != 0.0
            && altruism_wins(params.alpha, strongest.signal.intensity, f)
        {
            return altruism_decision(*strongest, f, params, Line::Altruism);
        }
    }

    // Line 6, else: task_c = task_n; "if task_c is a motion then V_goal = V_task_c".
    match choice.task {
        Some(c) => task_decision(c, Line::Task),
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

/// Line 6: `V_goal = ϑ_{I_max}`, eq. 1 toward (or away from) the emitter of the followed signal;
/// under [`Eq1::Direction`] its direction only, as a unit vector (the task's full speed).
fn altruism_decision(s: PerceivedSignal, intensity: f32, params: &ModelParams, line: Line) -> Decision {
    let v = altruism_vector(params.k_altruism, s.signal.sign, s.signal.intensity, s.offset, params.min_signal_distance);
    Decision {
        activity: Activity::Altruism,
        goal: match params.eq1 {
            Eq1::Velocity => v,
            Eq1::Direction => v.normalize_or_zero(),
        },
        motion: true,
        followed: Some(Followed { source: s.source, sign: s.signal.sign, trend: plain_sign(s.signal.variation) }),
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
        assert_eq!(above.followed, Some(Followed { source: 4, sign: 1.0, trend: 1.0 }));
        let below = select(&state(Activity::Task(GO), 0.0), &cs, &signal(4, 0.59, 1.0), &params(0.5), true);
        assert_eq!(below.activity, Activity::Task(GO));
        // Equality is not enough: α|I| = (1−α)F gives the task.
        assert!(!altruism_wins(0.5, 0.6, 0.6));
        assert!(altruism_wins(0.5, 0.600_001, 0.6));
        // With the altruism lines switched off, no signal wins.
        let off = select(&state(Activity::Task(GO), 0.0), &cs, &signal(4, 1.0, 1.0), &params(1.0), false);
        assert_eq!(off.activity, Activity::Task(GO));
    }

    /// A robot in the altruistic task following emitter 4, which it saw last step with
    /// `S = sign` and `sign(ΔI) = trend`; the only candidate is GO with `Int = 1`, so `F = 1`.
    fn following(sign: f32, trend: f32) -> SelectionState {
        let mut st = state(Activity::Altruism, 0.0);
        st.followed = Some(Followed { source: 4, sign, trend });
        st
    }

    /// Emitter 4 perceived at (0, 2) with `I`, `ΔI` and `S`, as the followed signal.
    fn seen(intensity: f32, variation: f32, sign: f32) -> SignalSummary {
        let mut s = SignalSummary::default();
        let signal = Signal { intensity, variation, sign };
        s.add(PerceivedSignal { source: 4, offset: Vec2::new(0.0, 2.0), signal }, Some(4), 2.0, 0.5);
        s
    }

    const GO_ONLY: [Candidate; 1] =
        [Candidate { task: GO, survival: false, motion: true, triggered: true, intensity: 1.0, goal: Vec2::X }];

    #[test]
    fn line_4_as_printed_at_alpha_0_7_continues_while_sign_of_delta_i_holds() {
        // α = 0.7, F = 1: line 6 needs 0.7·|I| > 0.3, i.e. |I| > 3/7 ≈ 0.4286. With |I| = 0.3 only
        // line 4 can keep the altruistic task.
        let p = params(0.7);
        assert_eq!(p.line4, Line4::Sign, "line 4 as printed is the default");
        assert!(!p.trap_rule, "the trap rule is an option, off by default");
        // Falling at t−T (trend −1) and falling now (ΔI = −0.08): sign(−0.08) = sign(ΔI(t−T)) = −1,
        // continue; eq. 1 with k = 2, S = −1, |I| = 0.3, BA = (0, 2): 2·(−1)·0.3/4·(0, 2) = (0, −0.3).
        let d = select(&following(-1.0, -1.0), &GO_ONLY, &seen(-0.3, -0.08, -1.0), &p, true);
        assert_eq!((d.activity, d.line), (Activity::Altruism, Line::Continue));
        assert!((d.goal - Vec2::new(0.0, -0.3)).length() < 1e-6, "{}", d.goal);
        assert_eq!(d.followed, Some(Followed { source: 4, sign: -1.0, trend: -1.0 }));
        // Rising then rising: continue toward the emitter, (0, +0.3).
        let d = select(&following(1.0, 1.0), &GO_ONLY, &seen(0.3, 0.05, 1.0), &p, true);
        assert_eq!(d.line, Line::Continue);
        assert!((d.goal - Vec2::new(0.0, 0.3)).length() < 1e-6);
        // The variation changed sign: line 4 fails, line 6 fails (0.21 < 0.3), the task GO returns.
        let d = select(&following(1.0, 1.0), &GO_ONLY, &seen(0.3, -0.05, -1.0), &p, true);
        assert_eq!((d.activity, d.line), (Activity::Task(GO), Line::Task));
    }

    #[test]
    fn line_4_as_printed_stops_on_a_zero_variation_that_s_would_carry_on() {
        let p = params(0.7);
        // A relay whose I stays at 0.3 (ΔI = 0): S keeps +1 by continuity, but sign(0) = 0 matches
        // nothing, so line 4 fails; line 6 fails too (0.7·0.3 = 0.21 ≤ 0.3·1): back to GO.
        let flat = seen(0.3, 0.0, 1.0);
        let d = select(&following(1.0, 1.0), &GO_ONLY, &flat, &p, true);
        assert_eq!((d.activity, d.line), (Activity::Task(GO), Line::Task));
        // The same robot under the continuity reading carries on, for as long as I stays flat.
        let continuity = ModelParams { line4: Line4::Continuity, ..p };
        let d = select(&following(1.0, 1.0), &GO_ONLY, &flat, &continuity, true);
        assert_eq!(d.line, Line::Continue);
        // A zero variation remembered from t−T matches nothing either: trend 0, rising now.
        let d = select(&following(1.0, 0.0), &GO_ONLY, &seen(0.3, 0.05, 1.0), &p, true);
        assert_eq!(d.activity, Activity::Task(GO));
        // A signal saturated at I = −1 (ΔI = 0 in f32): line 4 fails, and line 6 chooses the
        // strongest signal afresh (0.7·1 > 0.3·1), now remembered with trend 0 — so next step line 4
        // fails again and the choice is made by line 6 at every step, not carried on by line 4.
        let d = select(&following(-1.0, -1.0), &GO_ONLY, &seen(-1.0, 0.0, -1.0), &p, true);
        assert_eq!((d.activity, d.line), (Activity::Altruism, Line::Altruism));
        assert_eq!(d.followed, Some(Followed { source: 4, sign: -1.0, trend: 0.0 }));
        // The followed robot no longer emits (not perceived): line 4 fails, no signal, GO.
        let d = select(&following(-1.0, -1.0), &GO_ONLY, &SignalSummary::default(), &p, true);
        assert_eq!(d.activity, Activity::Task(GO));
    }

    #[test]
    fn the_trap_rule_at_alpha_0_7_gives_back_the_same_altruism_at_line_6() {
        // The case: a blocked altruist whose followed neighbour has I = −1 (saturated,
        // S = −1). With the trap rule line 4 is skipped, but line 6 passes (0.7·1 > 0.3·1) and picks
        // the same signal again: same activity, same source, same vector. The rule cannot end the
        // task at the default α.
        let trap = ModelParams { trap_rule: true, line4: Line4::Continuity, ..params(0.7) };
        let mut st = following(-1.0, -1.0);
        st.altruism_blocked = true;
        let saturated = seen(-1.0, 0.0, -1.0);
        let d = select(&st, &GO_ONLY, &saturated, &trap, true);
        assert_eq!((d.activity, d.line), (Activity::Altruism, Line::Altruism));
        // Eq. 1: 2·(−1)·1/4·(0, 2) = (0, −1), the same as line 4 gives without the rule.
        assert!((d.goal - Vec2::new(0.0, -1.0)).length() < 1e-6, "{}", d.goal);
        let no_rule = ModelParams { trap_rule: false, ..trap };
        let kept = select(&st, &GO_ONLY, &saturated, &no_rule, true);
        assert_eq!(kept.line, Line::Continue);
        assert_eq!((kept.goal, kept.followed.map(|f| f.source)), (d.goal, d.followed.map(|f| f.source)));
        // Only where line 6 cannot pass does the rule end the task: α = 0.2, 0.2·1 ≤ 0.8·1.
        let low = ModelParams { alpha: 0.2, ..trap };
        assert_eq!(select(&st, &GO_ONLY, &saturated, &low, true).activity, Activity::Task(GO));
        // And not blocked: the rule does not act, line 4 (continuity) keeps the task.
        st.altruism_blocked = false;
        assert_eq!(select(&st, &GO_ONLY, &saturated, &low, true).line, Line::Continue);
    }

    #[test]
    fn eq1_as_a_direction_is_a_unit_goal() {
        // Line 6 at α = 0.5, F = 0.6 with |I| = 0.8 at BA = (0, 2): as a velocity, k = 2:
        // 2·0.8/4·(0, 2) = (0, 0.8); as a direction, (0, 1).
        let cs = [cand(GO, false, true, true, 0.6)];
        let st = state(Activity::Task(GO), 0.0);
        let v = select(&st, &cs, &seen(0.8, 0.1, 1.0), &params(0.5), true);
        assert!((v.goal - Vec2::new(0.0, 0.8)).length() < 1e-6);
        let dir = ModelParams { eq1: Eq1::Direction, ..params(0.5) };
        let d = select(&st, &cs, &seen(0.8, 0.1, 1.0), &dir, true);
        assert!((d.goal - Vec2::new(0.0, 1.0)).length() < 1e-6, "{}", d.goal);
        // A repulsion: away, still unit.
        let d = select(&st, &cs, &seen(-0.8, -0.1, -1.0), &dir, true);
        assert!((d.goal - Vec2::new(0.0, -1.0)).length() < 1e-6);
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
