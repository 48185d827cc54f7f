//! A scenario as TOML text: [`Scenario::from_toml_str`] with errors that give the line and
//! column, and [`Scenario::to_toml_string`].

use altruist_model::ParamError;

use crate::scenario::Scenario;
use crate::scenario::explain::param_error;
use crate::scenario::robot_kind::features_conflict;

/// A scenario text that is not valid TOML or not a valid scenario.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{line}:{column}: {message}")]
pub struct ScenarioParseError {
    /// 1-based line of the offending text (0 when unknown).
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// What is wrong, on one line.
    pub message: String,
}

impl Scenario {
    /// Parses a scenario from TOML text (unknown keys refused) and checks its values.
    pub fn from_toml_str(text: &str) -> Result<Scenario, ScenarioParseError> {
        let mut scenario: Scenario = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map_or((0, 0), |span| line_column(text, span.start));
            ScenarioParseError { line, column, message: one_line(e.message()) }
        })?;
        settle(&mut scenario, text).map_err(|message| {
            let (line, column) = locate_key(text, "robots.type");
            ScenarioParseError { line, column, message }
        })?;
        scenario.validate().map_err(|e| {
            let key = match &e {
                ParamError::OutOfRange { name, .. } => name.clone(),
                _ => String::new(),
            };
            let (line, column) = locate_key(text, &key);
            ScenarioParseError { line, column, message: param_error(&e, &scenario) }
        })?;
        Ok(scenario)
    }

    /// The complete scenario as TOML, every parameter written out; [`Scenario::from_toml_str`]
    /// reads it back unchanged.
    pub fn to_toml_string(&self) -> String {
        // Serialising plain data with string keys cannot fail.
        toml::to_string(self).unwrap_or_default()
    }
}

fn one_line(message: &str) -> String {
    message.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// 1-based line and column of byte `offset` in `text`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// Where the dotted `key` (`model.alpha`, `world.mines[1].volume`) is set in `text`, as well as a
/// line scan can tell: the line of its last segment inside its table.
fn locate_key(text: &str, key: &str) -> (usize, usize) {
    let mut parts: Vec<&str> = key.split('.').collect();
    let Some(last) = parts.pop() else { return (0, 0) };
    let last = last.split('[').next().unwrap_or(last);
    let table = parts.join(".");
    let table = table.split('[').next().unwrap_or("").to_string();
    let mut current = String::new();
    for (n, raw) in text.lines().enumerate() {
        let l = raw.trim();
        if let Some(name) = l.strip_prefix("[[").and_then(|r| r.strip_suffix("]]")) {
            current = name.trim().to_string();
        } else if let Some(name) = l.strip_prefix('[').and_then(|r| r.strip_suffix(']')) {
            current = name.trim().to_string();
        } else if let Some((k, _)) = l.split_once('=') {
            let k = k.trim();
            let full = if current.is_empty() { k.to_string() } else { format!("{current}.{k}") };
            let want = if table.is_empty() { last.to_string() } else { format!("{table}.{last}") };
            if full == want || (table.is_empty() && k == last) {
                let column = raw.find(k).map_or(1, |c| c + 1);
                return (n + 1, column);
            }
        }
    }
    (0, 0)
}

/// After parsing a scenario: a paper type without a `[features]` table sets the features; ORCA
/// sets its own; a `[features]` table that disagrees with the type is refused.
fn settle(scenario: &mut Scenario, text: &str) -> Result<(), String> {
    let Some(kind) = scenario.robots.robot_type else { return Ok(()) };
    let has_features_table = toml::from_str::<toml::Table>(text).is_ok_and(|t| t.contains_key("features"));
    if !has_features_table {
        scenario.features = kind.features();
    }
    match features_conflict(Some(kind), scenario.features) {
        Some(message) => Err(message),
        None => Ok(()),
    }
}

#[cfg(test)]
mod parse_tests {
    use super::*;

    #[test]
    fn shown_toml_reads_back_unchanged() {
        for name in Scenario::builtin_names() {
            let s = Scenario::builtin(name).unwrap();
            assert_eq!(Scenario::from_toml_str(&s.to_toml_string()).unwrap(), s);
        }
    }

    #[test]
    fn errors_carry_line_and_column() {
        let text = crate::scenario::extractor().to_toml_string().replace("alpha = 0.7", "alpha = 1.5");
        let e = Scenario::from_toml_str(&text).unwrap_err();
        let line = text.lines().position(|l| l.starts_with("alpha")).unwrap() + 1;
        assert_eq!((e.line, e.column), (line, 1));
        assert_eq!(e.message, "model.alpha = 1.5 is out of range: allowed 0 ≤ alpha ≤ 1");
        let e = Scenario::from_toml_str("name = \"x\"\nbogus = 3\n").unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.message.contains("unknown field `bogus`"), "{}", e.message);
        let e = Scenario::from_toml_str("name = [").unwrap_err();
        assert_eq!(e.line, 1);
    }
}
