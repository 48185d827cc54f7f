//! Primitive behaviours as data (§3.1): a task set evaluates its behaviours into candidates, and
//! says which rule of §4.1 gives each one's personal satisfaction.

use glam::Vec2;
use serde::{Deserialize, Serialize};

use crate::satisfaction::{PERSONAL_STATIC, personal_extraction, personal_progress, personal_relaxation};
use crate::selection::{Activity, Candidate, TaskId};

/// Which of §4.1's rules computes `P` while a task runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum PersonalRule {
    /// Moving tasks with a goal: `−1` if stuck, else `cos(V_motion, V_goal)`.
    Progress,
    /// Other tasks involving moves: relax to 0.5 when moving, to −1 when not.
    Relaxation,
    /// Extraction: `P = e(t)/r`.
    Extraction,
    /// Other static actions: `P = 1`.
    Static,
}

/// Static description of one primitive behaviour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TaskInfo {
    /// Its name, in kebab case (`move-to-mine`).
    pub name: &'static str,
    /// A function for survival (pre-empts the others).
    pub survival: bool,
    /// A motion, rather than a static action.
    pub motion: bool,
    /// How its `P` is computed.
    pub personal: PersonalRule,
}

impl TaskInfo {
    /// A motion task named `name` (not a survival function) whose `P` follows `personal`.
    pub const fn motion(name: &'static str, personal: PersonalRule) -> TaskInfo {
        TaskInfo { name, survival: false, motion: true, personal }
    }

    /// A static action named `name` (not a survival function) whose `P` follows `personal`.
    pub const fn action(name: &'static str, personal: PersonalRule) -> TaskInfo {
        TaskInfo { name, survival: false, motion: false, personal }
    }
}

/// A set of primitive behaviours. Implement it to give robots behaviours of your own; the
/// extractor robots of §4.1 are [`crate::extractor::ExtractorTasks`].
pub trait TaskSet {
    /// What the robot perceives, as the behaviours need it.
    type Perception;
    /// The behaviours, indexed by [`TaskId`]; survival functions in priority order.
    fn tasks(&self) -> &[TaskInfo];
    /// `Cond`, `Int` and the goal vector of every behaviour, into `out` (one per task, same order).
    fn evaluate(&self, perception: &Self::Perception, out: &mut [Candidate]);
}

/// What happened when the robot acted, for its personal satisfaction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// It moved (the executed displacement was not (near) zero).
    pub moved: bool,
    /// The executed displacement, `V_motion`.
    pub motion: Vec2,
    /// The goal vector it was following, `V_goal`.
    pub goal: Vec2,
    /// Material extracted this step, `e(t)`.
    pub extracted: f32,
    /// The robot's own extraction rate `r`.
    pub rate: f32,
}

/// §4.1: the new `P` under `rule`. The altruistic behaviour and idleness follow the relaxation rule
/// ("other tasks involving moves").
#[inline]
pub fn personal_update(rule: PersonalRule, previous: f32, outcome: &Outcome, k: f32) -> f32 {
    let p = match rule {
        PersonalRule::Progress => personal_progress(outcome.moved, outcome.motion, outcome.goal),
        PersonalRule::Relaxation => personal_relaxation(previous, k, outcome.moved),
        PersonalRule::Extraction => personal_extraction(outcome.extracted, outcome.rate),
        PersonalRule::Static => PERSONAL_STATIC,
    };
    p.clamp(-1.0, 1.0)
}

/// The rule that gives `P` for `activity` in a task set.
#[inline]
pub fn personal_rule_of(tasks: &[TaskInfo], activity: Activity) -> PersonalRule {
    match activity {
        Activity::Task(id) => tasks.get(id as usize).map_or(PersonalRule::Relaxation, |t| t.personal),
        Activity::Altruism | Activity::Idle => PersonalRule::Relaxation,
    }
}

/// The name of `activity` in a task set (`altruism`, `idle`, or the task's own).
pub fn activity_name(tasks: &[TaskInfo], activity: Activity) -> &'static str {
    match activity {
        Activity::Task(id) => tasks.get(id as usize).map_or("unknown", |t| t.name),
        Activity::Altruism => "altruism",
        Activity::Idle => "idle",
    }
}

/// Whether `id` names a task of the set.
pub fn is_task(tasks: &[TaskInfo], id: TaskId) -> bool {
    (id as usize) < tasks.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn personal_update_dispatches_each_rule() {
        let o = Outcome { moved: true, motion: Vec2::X, goal: Vec2::Y, extracted: 0.03, rate: 0.1 };
        assert!(personal_update(PersonalRule::Progress, 0.9, &o, 0.2).abs() < 1e-6);
        assert!((personal_update(PersonalRule::Relaxation, 0.0, &o, 0.2) - 0.1).abs() < 1e-6);
        assert!((personal_update(PersonalRule::Extraction, 0.0, &o, 0.2) - 0.3).abs() < 1e-6);
        assert_eq!(personal_update(PersonalRule::Static, -1.0, &o, 0.2), 1.0);
    }
}
