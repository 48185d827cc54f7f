//! The four robot types of the corridor study (§4.2) as presets of [`Features`]: one home for the
//! experiments, the viewer and anyone comparing them. The types are cumulative, each switching on
//! one more mechanism than the one before.

use serde::{Deserialize, Serialize};

use crate::params::Features;

/// A robot type of §4.2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RobotType {
    /// A random walk: no sliding, no signals.
    Random,
    /// Sliding along obstacles.
    Sliding,
    /// Sliding, signals, and the altruism vector as goal behaviour.
    AltruismGoal,
    /// Everything: also the repulsive signals added to the motion.
    Repulsion,
}

/// The four types with their names, in the paper's order.
pub const ROBOT_TYPES: [(&str, Features); 4] = [
    ("random", RobotType::Random.features()),
    ("sliding", RobotType::Sliding.features()),
    ("altruism-goal", RobotType::AltruismGoal.features()),
    ("repulsion", RobotType::Repulsion.features()),
];

impl RobotType {
    /// All types, in the paper's order.
    pub const ALL: [RobotType; 4] =
        [RobotType::Random, RobotType::Sliding, RobotType::AltruismGoal, RobotType::Repulsion];

    /// The features this type switches on.
    pub const fn features(self) -> Features {
        let (sliding, signals, altruism_goal, repulsion) = match self {
            RobotType::Random => (false, false, false, false),
            RobotType::Sliding => (true, false, false, false),
            RobotType::AltruismGoal => (true, true, true, false),
            RobotType::Repulsion => (true, true, true, true),
        };
        Features { sliding, signals, altruism_goal, repulsion }
    }

    /// The type whose features are exactly `features`, if any.
    pub fn of(features: Features) -> Option<RobotType> {
        RobotType::ALL.into_iter().find(|t| t.features() == features)
    }

    /// Its name, as in files and messages (`"altruism-goal"`, …).
    pub const fn name(self) -> &'static str {
        match self {
            RobotType::Random => "random",
            RobotType::Sliding => "sliding",
            RobotType::AltruismGoal => "altruism-goal",
            RobotType::Repulsion => "repulsion",
        }
    }

    /// The type named `name`, if any.
    pub fn from_name(name: &str) -> Option<RobotType> {
        RobotType::ALL.into_iter().find(|t| t.name() == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn types_are_cumulative_and_round_trip() {
        let on = |f: Features| [f.sliding, f.signals, f.altruism_goal, f.repulsion].iter().filter(|b| **b).count();
        assert_eq!(RobotType::ALL.map(|t| on(t.features())), [0, 1, 3, 4]);
        for (k, t) in RobotType::ALL.into_iter().enumerate() {
            assert_eq!(RobotType::of(t.features()), Some(t));
            assert_eq!(RobotType::from_name(t.name()), Some(t));
            assert_eq!(ROBOT_TYPES[k], (t.name(), t.features()));
        }
        // The default features are the full architecture.
        assert_eq!(RobotType::of(Features::default()), Some(RobotType::Repulsion));
        let custom = Features { sliding: false, signals: true, altruism_goal: false, repulsion: true };
        assert_eq!(RobotType::of(custom), None);
        assert_eq!(RobotType::from_name("flying"), None);
    }
}
