//! What to do next, added to errors that would otherwise only say what is wrong: the nearest keys
//! for an unknown `--set` key, and the ways out when the robots do not fit the start area.

use altruist_sim::Scenario;
use altruist_sim::scenario::overrides::OverrideError;

/// The text of a refused `--set`, with the nearest known keys when the key is unknown.
pub fn override_error(e: &OverrideError) -> String {
    let Some(key) = e.message.strip_prefix("unknown parameter `").and_then(|k| k.strip_suffix('`')) else {
        return e.to_string();
    };
    let known = scenario_keys();
    let near = nearest(key, &known);
    if !near.is_empty() {
        let list: Vec<String> = near.iter().map(|k| format!("`{}`", with_indices_of(key, k))).collect();
        return format!("{e}; did you mean {}?", list.join(" or "));
    }
    // Nothing close: the keys of the deepest table the key does name, as the TOML reader lists them.
    let shape = shape_of(key);
    let mut prefix = shape.as_str();
    loop {
        let table = prefix.rsplit_once('.').map_or("", |(t, _)| t);
        let children: Vec<String> = children_of(table, &known).into_iter().map(|c| format!("`{c}`")).collect();
        if !children.is_empty() || table.is_empty() {
            let place = if table.is_empty() { String::from("a scenario") } else { format!("`{table}`") };
            return format!("{e}; {place} has {}", children.join(", "));
        }
        prefix = table;
    }
}

/// A simulator error, with the ways out when the robots do not fit their start area.
pub fn sim_error(e: &altruist_sim::SimError, scenario: &Scenario) -> String {
    let text = e.to_string();
    if !(text.contains("room for only") || text.contains("room for at most")) || !text.contains("robots") {
        return text;
    }
    let radius = scenario.world.start.radius;
    let wider = placed_of(&text)
        .filter(|&(placed, wanted)| placed > 0 && wanted > placed)
        .map(|(placed, wanted)| radius * (wanted as f32 / placed as f32).sqrt() * 1.15)
        .map_or_else(String::new, |r| format!(" (about {:.0} for these robots)", r.ceil()));
    format!(
        "{text}; use fewer robots (--robots), a larger start area with --set world.start.radius=R{wider}, \
         or --scenario extractor-large, made for 10,000 robots"
    )
}

/// `(placed, wanted)` from "... room for only P of N robots ..." (placement ran out of room) or
/// "... room for at most P robots of radius R, not N" (the start area's bound, checked first).
fn placed_of(text: &str) -> Option<(u64, u64)> {
    if let Some((_, rest)) = text.split_once("room for at most ") {
        let placed = rest.split_whitespace().next()?.parse().ok()?;
        let wanted = rest.rsplit_once("not ")?.1.trim().trim_end_matches(|c: char| !c.is_ascii_digit()).parse().ok()?;
        return Some((placed, wanted));
    }
    let rest = text.split_once("room for only ")?.1;
    let mut words = rest.split_whitespace();
    let placed = words.next()?.parse().ok()?;
    let _of = words.next()?;
    let wanted = words.next()?.parse().ok()?;
    Some((placed, wanted))
}

/// Every dotted key of the built-in scenarios, indices written `[]` (`world.mines[].volume`).
fn scenario_keys() -> Vec<String> {
    let mut keys = Vec::new();
    for name in Scenario::builtin_names() {
        if let Some(mut s) = Scenario::builtin(name)
            && let Ok(value) = {
                // The ideal network is not written: a lossy one names its keys.
                s.network = altruist_sim::NetworkParams { loss: 0.5, delay: 1 };
                serde_json::to_value(&s)
            }
        {
            flatten("", &value, &mut keys);
        }
    }
    keys.sort();
    keys.dedup();
    keys
}

fn flatten(prefix: &str, value: &serde_json::Value, out: &mut Vec<String>) {
    match value {
        serde_json::Value::Object(map) => {
            for (k, v) in map {
                let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                flatten(&key, v, out);
            }
        }
        serde_json::Value::Array(items) if items.iter().any(serde_json::Value::is_object) => {
            for item in items {
                flatten(&format!("{prefix}[]"), item, out);
            }
        }
        _ => out.push(prefix.to_owned()),
    }
}

/// `world.mines[3].volum` → `world.mines[].volum`.
fn shape_of(key: &str) -> String {
    let mut out = String::with_capacity(key.len());
    let mut in_index = false;
    for c in key.chars() {
        match c {
            '[' => {
                in_index = true;
                out.push('[');
            }
            ']' => {
                in_index = false;
                out.push(']');
            }
            _ if in_index => {}
            _ => out.push(c),
        }
    }
    out
}

/// `shape` (from [`nearest`]) with the indices the user wrote in `key`, `[0]` where there are none.
fn with_indices_of(key: &str, shape: &str) -> String {
    let mut indices = key.split('[').skip(1).filter_map(|s| s.split_once(']').map(|(i, _)| i));
    let mut out = String::new();
    for (i, part) in shape.split("[]").enumerate() {
        if i > 0 {
            out.push_str(&format!("[{}]", indices.next().unwrap_or("0")));
        }
        out.push_str(part);
    }
    out
}

/// The known keys closest to `key` by edit distance, at most three, none farther than a third of
/// its length.
fn nearest<'a>(key: &str, known: &'a [String]) -> Vec<&'a str> {
    let shape = shape_of(key);
    let limit = (shape.chars().count() / 3).clamp(1, 4);
    let mut scored: Vec<(usize, &str)> =
        known.iter().map(|k| (distance(&shape, k), k.as_str())).filter(|(d, _)| *d <= limit).collect();
    scored.sort();
    let best = scored.first().map_or(0, |(d, _)| *d);
    scored.into_iter().take_while(|(d, _)| *d == best).take(3).map(|(_, k)| k).collect()
}

/// The direct children of `table` among the known keys (`model` → `alpha`, `k_personal`, …).
fn children_of(table: &str, known: &[String]) -> Vec<String> {
    let mut children: Vec<String> = known
        .iter()
        .filter_map(|k| if table.is_empty() { Some(k.as_str()) } else { k.strip_prefix(table)?.strip_prefix('.') })
        .filter_map(|rest| rest.split(['.', '[']).next())
        .map(str::to_owned)
        .collect();
    children.dedup();
    children
}

/// Levenshtein distance over characters.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1).min(row[j] + 1).min(diagonal + usize::from(ca != *cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refused(assignment: &str) -> String {
        let s = Scenario::builtin("extractor").expect("built-in");
        override_error(&altruist_sim::scenario::overrides::apply_set(&s, assignment).expect_err("refused"))
    }

    #[test]
    fn unknown_keys_get_the_nearest_known_ones() {
        assert_eq!(distance("kitten", "sitting"), 3);
        assert!(refused("model.k_altruizm=1.5").ends_with("; did you mean `model.k_altruism`?"));
        assert!(refused("world.mines[1].volum=3").ends_with("did you mean `world.mines[1].volume`?"));
        let far = refused("model.zzzzzzzzzz=1");
        assert!(far.contains("; `model` has `alpha`,"), "{far}");
        let top = refused("qqqqqqqqq=1");
        assert!(top.contains("a scenario has `"), "{top}");
        let near = refused("network.lose=0.1");
        assert!(near.contains("`network.loss`"), "{near}");
        assert!(top.contains("`model`"), "{top}");
    }

    #[test]
    fn counts_are_read_from_the_placement_message() {
        assert_eq!(placed_of("the start area has room for only 188 of 10000 robots (x)"), Some((188, 10000)));
        assert_eq!(
            placed_of("the start area (x) has room for at most 402 robots of radius 0.45, not 10000"),
            Some((402, 10000))
        );
        assert_eq!(placed_of("no numbers here"), None);
    }
}
