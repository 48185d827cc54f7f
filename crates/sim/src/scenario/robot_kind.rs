//! The scenario key `robots.type`: which robots a run has, by the names the experiments use —
//! the four types of the corridor study (§4.2), presets of [`Features`], and `orca`, robots of
//! another behaviour (ORCA collision avoidance, crate `altruist-orca`, not in the paper).
//!
//! The key is optional: without it the robots are the paper's with the scenario's `[features]`
//! table as it is (every scenario before the key existed). With a paper type the type sets the
//! features; with `orca` the features are ORCA's pure preset (all mechanisms off), as in the
//! corridor experiment's fifth type. A scenario that gives both `robots.type` and a `[features]`
//! table that disagrees with it is refused.

use altruist_model::{Features, RobotType};
use serde::{Deserialize, Serialize};

/// A robot type of `robots.type` and `--robot-type`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RobotKind {
    /// A random walk: no sliding, no signals (§4.2).
    Random,
    /// Sliding along obstacles (§4.2).
    Sliding,
    /// Sliding, signals, and the altruism vector as goal behaviour (§4.2).
    AltruismGoal,
    /// The full architecture: also the repulsive signals (§4.2; the built-ins' features).
    Repulsion,
    /// ORCA collision avoidance with the task's goal as preferred velocity (not in the paper).
    Orca,
}

/// ORCA's features: none of the paper's mechanisms (ORCA avoids the robots and the walls).
pub const ORCA_FEATURES: Features = Features { sliding: false, signals: false, altruism_goal: false, repulsion: false };

impl RobotKind {
    /// Every type, the paper's four in its order, then ORCA.
    pub const ALL: [RobotKind; 5] =
        [RobotKind::Random, RobotKind::Sliding, RobotKind::AltruismGoal, RobotKind::Repulsion, RobotKind::Orca];

    /// Its name, as in files, flags and messages.
    pub const fn name(self) -> &'static str {
        match self {
            RobotKind::Random => "random",
            RobotKind::Sliding => "sliding",
            RobotKind::AltruismGoal => "altruism-goal",
            RobotKind::Repulsion => "repulsion",
            RobotKind::Orca => "orca",
        }
    }

    /// The type named `name`, if any.
    pub fn from_name(name: &str) -> Option<RobotKind> {
        RobotKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Every name, comma-separated (for messages).
    pub fn names() -> String {
        RobotKind::ALL.map(RobotKind::name).join(", ")
    }

    /// The paper's type, or `None` for ORCA.
    pub const fn paper_type(self) -> Option<RobotType> {
        match self {
            RobotKind::Random => Some(RobotType::Random),
            RobotKind::Sliding => Some(RobotType::Sliding),
            RobotKind::AltruismGoal => Some(RobotType::AltruismGoal),
            RobotKind::Repulsion => Some(RobotType::Repulsion),
            RobotKind::Orca => None,
        }
    }

    /// The features a scenario of this type has.
    pub const fn features(self) -> Features {
        match self.paper_type() {
            Some(t) => t.features(),
            None => ORCA_FEATURES,
        }
    }

    /// Whether the robots are ORCA's (another behaviour than the paper's extractor robots).
    pub const fn is_orca(self) -> bool {
        matches!(self, RobotKind::Orca)
    }
}

impl std::fmt::Display for RobotKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The message for a scenario whose `[features]` disagree with its `robots.type`, if they do.
pub fn features_conflict(kind: Option<RobotKind>, features: Features) -> Option<String> {
    let kind = kind?;
    (kind.features() != features).then(|| {
        format!(
            "robots.type = \"{kind}\" sets the features, but the scenario's [features] differ \
             ({features:?}); remove the [features] table or robots.type"
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_presets_match_the_paper() {
        for k in RobotKind::ALL {
            assert_eq!(RobotKind::from_name(k.name()), Some(k));
        }
        assert_eq!(RobotKind::names(), "random, sliding, altruism-goal, repulsion, orca");
        assert_eq!(RobotKind::Sliding.features(), RobotType::Sliding.features());
        assert_eq!(RobotKind::Orca.features(), ORCA_FEATURES);
        assert!(RobotKind::Orca.is_orca() && !RobotKind::Repulsion.is_orca());
        assert_eq!(RobotKind::from_name("flying"), None);
        assert!(features_conflict(Some(RobotKind::Random), Features::default()).is_some());
        assert!(features_conflict(Some(RobotKind::Repulsion), Features::default()).is_none());
        assert!(features_conflict(None, ORCA_FEATURES).is_none());
    }
}
