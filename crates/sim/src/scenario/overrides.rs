//! `--set KEY=VALUE` on a scenario: the dotted path of a scenario field (`model.alpha`,
//! `robots.wall_reaction`, `world.map.width`, `world.mines[0].radius`) and a TOML value.
//!
//! The rules of `altruist run --set` and `altruist experiment --set`: unknown keys and values of the wrong type
//! are refused, integers are accepted where a float is expected, bare words are strings
//! (`robots.wall_reaction=reflect`), and the result is validated as a whole scenario.
//!
//! ```
//! use altruist_sim::scenario::overrides::apply_set;
//! use altruist_sim::{Scenario, WallReaction};
//!
//! let s = Scenario::builtin("corridor").unwrap();
//! let s = apply_set(&s, "robots.wall_reaction=reflect")?;
//! assert_eq!(s.robots.wall_reaction, WallReaction::Reflect);
//! let s = apply_set(&s, "robots.signal_range=4")?;
//! assert_eq!(s.robots.signal_range, 4.0);
//! assert!(apply_set(&s, "robots.bogus=1").is_err());
//! # Ok::<(), altruist_sim::scenario::overrides::OverrideError>(())
//! ```

use crate::Scenario;

/// A `KEY=VALUE` override that cannot be applied.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("--set `{assignment}`: {message}")]
pub struct OverrideError {
    /// The override as given.
    pub assignment: String,
    /// What is wrong, on one line.
    pub message: String,
}

fn err(assignment: &str, message: impl Into<String>) -> OverrideError {
    OverrideError { assignment: assignment.to_owned(), message: message.into() }
}

/// Splits `KEY=VALUE` into its trimmed key and value.
pub fn split_assignment(assignment: &str) -> Result<(&str, &str), OverrideError> {
    match assignment.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim(), v.trim())),
        _ => Err(err(assignment, "expected KEY=VALUE, e.g. robots.signal_range=4")),
    }
}

/// Applies one `KEY=VALUE` override to `scenario` and validates the result.
pub fn apply_set(scenario: &Scenario, assignment: &str) -> Result<Scenario, OverrideError> {
    let (key, value) = split_assignment(assignment)?;
    if key == "robots.type" {
        // Optional (absent from the serialised scenario), and it sets the features too.
        let name = value.trim_matches('"');
        let Some(kind) = crate::RobotKind::from_name(name) else {
            return Err(err(
                assignment,
                format!("unknown robot type `{name}`: expected one of {}", crate::RobotKind::names()),
            ));
        };
        let mut s = scenario.clone();
        s.robots.robot_type = Some(kind);
        s.features = kind.features();
        s.validate().map_err(|e| err(assignment, e.to_string()))?;
        return Ok(s);
    }
    let mut root = toml::Value::try_from(scenario).map_err(|e| err(assignment, e.to_string()))?;
    // The ideal network is left out of a written scenario: its keys are there to be set all the same.
    if let Some(table) = root.as_table_mut()
        && !table.contains_key("network")
    {
        let network = toml::Value::try_from(scenario.network).map_err(|e| err(assignment, e.to_string()))?;
        table.insert("network".into(), network);
    }
    let mut slot = &mut root;
    for part in key.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((n, rest)) => match rest.strip_suffix(']').and_then(|i| i.parse::<usize>().ok()) {
                Some(i) => (n, Some(i)),
                None => return Err(err(assignment, format!("bad index in `{part}`"))),
            },
            None => (part, None),
        };
        slot = match slot.as_table_mut().and_then(|t| t.get_mut(name)) {
            Some(v) => v,
            None => return Err(err(assignment, format!("unknown parameter `{key}`"))),
        };
        if let Some(i) = index {
            slot = match slot.as_array_mut().and_then(|a| a.get_mut(i)) {
                Some(v) => v,
                None => return Err(err(assignment, format!("no element {i} in `{name}`"))),
            };
        }
    }
    let parsed = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| toml::Value::String(value.into())),
        Err(_) => toml::Value::String(value.into()),
    };
    let same_kind = std::mem::discriminant(&*slot) == std::mem::discriminant(&parsed)
        || matches!((&*slot, &parsed), (toml::Value::Float(_), toml::Value::Integer(_)));
    if !same_kind {
        return Err(err(assignment, format!("`{value}` is not a {}", slot.type_str())));
    }
    *slot = match (&*slot, parsed) {
        (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
        (_, v) => v,
    };
    let text = toml::to_string(&root).map_err(|e| err(assignment, e.to_string()))?;
    Scenario::from_toml_str(&text).map_err(|e| err(assignment, out_of_type(key, value, e.message)))
}

/// Serde's `invalid value: integer `N`, expected u32` for a whole number that does not fit its
/// field, in the words of every other range error: the value given and the range allowed.
fn out_of_type(key: &str, value: &str, message: String) -> String {
    let Some(rest) = message.strip_prefix("invalid value: integer `") else { return message };
    let Some((_, ty)) = rest.split_once("`, expected ") else { return message };
    let (low, high): (i128, i128) = match ty.trim() {
        "u8" => (0, u8::MAX.into()),
        "u16" => (0, u16::MAX.into()),
        "u32" => (0, u32::MAX.into()),
        "u64" | "usize" => (0, u64::MAX.into()),
        "i32" => (i32::MIN.into(), i32::MAX.into()),
        "i64" => (i64::MIN.into(), i64::MAX.into()),
        _ => return message,
    };
    let name = key.rsplit('.').next().unwrap_or(key);
    format!("{key} = {} is out of range: allowed {low} ≤ {name} ≤ {high}", value.trim())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::MapSpec;

    #[test]
    fn nested_enum_and_indexed_keys() {
        let s = Scenario::builtin("corridor").unwrap();
        let t = apply_set(&s, "world.map.width=4").unwrap();
        assert!(matches!(t.world.map, MapSpec::Corridor { width: 4, .. }));
        let t = apply_set(&s, "world.mines[0].radius=2").unwrap();
        assert_eq!(t.world.mines[0].radius, 2.0);
        let t = apply_set(&s, " robots.radius = 0.4 ").unwrap();
        assert_eq!(t.robots.radius, 0.4);
    }

    #[test]
    fn every_reading_is_a_key_with_the_argued_default() {
        use crate::{PixelMoves, PixelSpeed, WallReaction};
        use altruist_model::{Eq1, Line4, Push, SlideHeading, Ties};
        let s = Scenario::builtin("corridor").unwrap();
        let m = &s.model;
        assert_eq!(
            (m.line4, m.trap_rule, m.eq1, m.slide_boost, m.ties, m.push),
            (Line4::Sign, false, Eq1::Velocity, false, Ties::Random, Push::Sliding)
        );
        assert_eq!(s.extractor.slide_heading, SlideHeading::Tangent);
        assert_eq!(s.robots.robot_reaction, crate::RobotReaction::Keep);
        assert_eq!(s.robots.wall_reaction, WallReaction::Reflect);
        assert_eq!((s.world.pixel_speed, s.world.pixel_moves), (PixelSpeed::Probabilistic, PixelMoves::Synchronous));
        let mut t = s.clone();
        for set in [
            "model.line4=continuity",
            "model.trap_rule=true",
            "model.eq1=direction",
            "model.slide_boost=true",
            "model.ties=lowest-id",
            "model.push=always",
            "extractor.slide_heading=wall-reaction",
            "robots.robot_reaction=new-heading",
            "robots.wall_reaction=new-heading",
            "world.pixel_speed=whole-cell",
            "world.pixel_moves=chain",
        ] {
            t = apply_set(&t, set).unwrap();
        }
        let m = &t.model;
        assert_eq!(
            (m.line4, m.trap_rule, m.eq1, m.slide_boost, m.ties, m.push),
            (Line4::Continuity, true, Eq1::Direction, true, Ties::LowestId, Push::Always)
        );
        assert_eq!(t.extractor.slide_heading, SlideHeading::WallReaction);
        assert_eq!(t.robots.robot_reaction, crate::RobotReaction::NewHeading);
        assert_eq!(t.robots.wall_reaction, WallReaction::NewHeading);
        assert_eq!((t.world.pixel_speed, t.world.pixel_moves), (PixelSpeed::WholeCell, PixelMoves::Chain));
        assert!(apply_set(&s, "extractor.slide_heading=true").is_err(), "the old boolean is refused");
        let e = apply_set(&s, "model.line4=s").unwrap_err();
        assert!(e.to_string().starts_with("--set `model.line4=s`"), "{e}");
        assert!(apply_set(&s, "model.ties=first").is_err());
    }

    #[test]
    fn robot_type_sets_the_features_and_survives_a_round_trip() {
        let s = Scenario::builtin("corridor").unwrap();
        assert_eq!(s.robots.robot_type, None);
        assert!(!s.to_toml_string().contains("type = "), "no key without a type");
        let t = apply_set(&s, "robots.type=sliding").unwrap();
        assert_eq!(t.robots.robot_type, Some(crate::RobotKind::Sliding));
        assert_eq!(t.features, altruist_model::RobotType::Sliding.features());
        assert_eq!(Scenario::from_toml_str(&t.to_toml_string()).unwrap(), t);
        let o = apply_set(&s, "robots.type=orca").unwrap();
        assert_eq!(o.features, crate::ORCA_FEATURES);
        // A file with the type and no [features]: the type's; with a [features] that differs: refused.
        let text = s.to_toml_string();
        let without: String = {
            let mut t: toml::Table = toml::from_str(&text).unwrap();
            t.remove("features");
            t.get_mut("robots").unwrap().as_table_mut().unwrap().insert("type".into(), "random".into());
            toml::to_string(&t).unwrap()
        };
        assert_eq!(Scenario::from_toml_str(&without).unwrap().features, altruist_model::RobotType::Random.features());
        let both = text.replace("[robots]\n", "[robots]\ntype = \"random\"\n");
        let e = Scenario::from_toml_str(&both).unwrap_err();
        assert!(e.message.starts_with("robots.type = \"random\" sets the features"), "{}", e.message);
    }

    #[test]
    fn network_keys_are_set_although_the_ideal_network_is_not_written() {
        let s = Scenario::builtin("extractor").unwrap();
        let lossy = apply_set(&apply_set(&s, "network.loss=0.25").unwrap(), "network.delay=3").unwrap();
        assert_eq!((lossy.network.loss, lossy.network.delay), (0.25, 3));
        assert_eq!(apply_set(&lossy, "network.loss=0").unwrap().network.loss, 0.0);
        let e = apply_set(&s, "network.delay=17").unwrap_err();
        assert!(e.to_string().contains("network.delay"), "{e}");
        let e = apply_set(&s, "network.lose=0.1").unwrap_err();
        assert!(e.to_string().contains("unknown parameter `network.lose`"), "{e}");
    }

    #[test]
    fn refusals_say_why() {
        let s = Scenario::builtin("corridor").unwrap();
        let e = apply_set(&s, "robots.radius").unwrap_err();
        assert!(e.message.contains("expected KEY=VALUE"), "{e}");
        let e = apply_set(&s, "robots.nope=1").unwrap_err();
        assert!(e.message.contains("unknown parameter"), "{e}");
        let e = apply_set(&s, "robots.count=many").unwrap_err();
        assert!(e.message.contains("is not a integer"), "{e}");
        let e = apply_set(&s, "world.mines[3].radius=1").unwrap_err();
        assert!(e.message.contains("no element 3"), "{e}");
        let e = apply_set(&s, "model.alpha=2").unwrap_err();
        assert!(e.message.contains("out of range"), "{e}");
        let e = apply_set(&s, "robots.count=99999999999").unwrap_err();
        assert_eq!(e.message, "robots.count = 99999999999 is out of range: allowed 0 ≤ count ≤ 4294967295");
        let e = apply_set(&s, "robots.type=flying").unwrap_err();
        assert_eq!(
            e.message,
            "unknown robot type `flying`: expected one of random, sliding, altruism-goal, repulsion, orca"
        );
        let e = apply_set(&s, "robots.wall_reaction=bounce").unwrap_err();
        assert!(e.to_string().starts_with("--set `robots.wall_reaction=bounce`"), "{e}");
    }
}
