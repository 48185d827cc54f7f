//! Where a result came from: the `altruist` version and source commit, the full resolved
//! scenario, the overrides and the seed. It holds no timing, so two identical runs give the same
//! provenance byte for byte.

use altruist_sim::Scenario;
use serde::{Deserialize, Serialize};

/// The version of this build.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The commit this build was made from, when it was built from a git checkout (uncommitted
/// changes are not recorded).
pub fn source_commit() -> Option<&'static str> {
    option_env!("ALTRUIST_SOURCE_COMMIT")
}

/// The `provenance` group of every `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// `altruist` version.
    pub altruist_version: String,
    /// Source commit (`null` when not built from git).
    pub source_commit: Option<String>,
    /// What the scenario was given as: a built-in name or a file, and the map file.
    pub scenario_source: String,
    /// The resolved scenario: every parameter, after the overrides.
    pub scenario: Scenario,
    /// The `--set KEY=VALUE` overrides, in order.
    pub overrides: Vec<String>,
    /// The seed (of the run, or the base seed of a batch).
    pub seed: u64,
}

impl Provenance {
    /// The provenance of this build for `scenario`.
    pub fn new(source: &str, scenario: &Scenario, overrides: &[String], seed: u64) -> Provenance {
        Provenance {
            altruist_version: VERSION.to_owned(),
            source_commit: source_commit().map(str::to_owned),
            scenario_source: source.to_owned(),
            scenario: scenario.clone(),
            overrides: overrides.to_vec(),
            seed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_inputs_same_json() {
        let s = Scenario::builtin("corridor").unwrap();
        let a = serde_json::to_string(&Provenance::new("corridor", &s, &["model.alpha=0.5".into()], 3)).unwrap();
        let b = serde_json::to_string(&Provenance::new("corridor", &s, &["model.alpha=0.5".into()], 3)).unwrap();
        assert_eq!(a, b);
        assert!(a.contains("\"altruist_version\":\"0.1.0\""), "{a}");
        assert!(a.contains("\"overrides\":[\"model.alpha=0.5\"]"), "{a}");
        assert!(a.contains("\"k_altruism\""), "every parameter is there: {a}");
    }
}
