//! Range errors that quote the user: [`param_error`] words a [`ParamError`] of a scenario with the
//! values the user wrote (not a product computed from them, not an `f32` widened to 17 digits)
//! and the limit they break.

use altruist_model::ParamError;

use crate::scenario::{MAX_EXTRACTOR_TILES, MapSpec, Scenario};

/// Most cells of a corridor (`length × width`).
pub const MAX_CORRIDOR_CELLS: u64 = 1 << 26;

/// `262144` → `262,144`.
pub fn grouped(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// A value as the user wrote it: a float that came from an `f32` in its shortest `f32` form
/// (`1.1`, not `1.100000023841858`), a whole number without a fraction.
pub fn quoted(value: f64) -> String {
    if value.fract() == 0.0 && value.abs() < 9.0e15 {
        // Whole numbers (counts, steps) exactly, also above f32's 2^24.
        return format!("{}", value as i64);
    }
    let narrow = value as f32;
    if f64::from(narrow) == value || (narrow.is_finite() && f64::from(narrow).to_bits() == value.to_bits()) {
        narrow.to_string()
    } else {
        value.to_string()
    }
}

/// The message of `e`, an error of `scenario.validate()`, quoting the values of `scenario`.
pub fn param_error(e: &ParamError, scenario: &Scenario) -> String {
    let ParamError::OutOfRange { name, value, allowed } = e else { return e.to_string() };
    match (name.as_str(), &scenario.world.map) {
        ("world.map.tiles_x", MapSpec::Extractor { tiles_x, tiles_y }) => {
            let (x, y) = (u64::from(*tiles_x), u64::from(*tiles_y));
            if x == 0 || y == 0 {
                format!("world.map.tiles_x × tiles_y = {x} × {y}: each must be at least 1")
            } else {
                format!(
                    "world.map.tiles_x × tiles_y = {x} × {y} = {} tiles; at most {} (2^28 cells)",
                    grouped(x * y),
                    grouped(MAX_EXTRACTOR_TILES)
                )
            }
        }
        ("world.map.length", MapSpec::Corridor { length, width }) => {
            let (l, w) = (u64::from(*length), u64::from(*width));
            if l == 0 || w == 0 {
                format!("world.map.length × width = {l} × {w}: each must be at least 1")
            } else {
                format!(
                    "world.map.length × width = {l} × {w} = {} cells; at most {} (2^26)",
                    grouped(l * w),
                    grouped(MAX_CORRIDOR_CELLS)
                )
            }
        }
        ("robots.radius", _) if *allowed == "< half the signal range" => format!(
            "robots.radius = {} is out of range: allowed < half of robots.signal_range = {}, so < {}",
            quoted(*value),
            scenario.robots.signal_range,
            scenario.robots.signal_range / 2.0
        ),
        ("world.start.positions", _) => format!(
            "world.start.positions has {} positions for robots.count = {}: one position per robot",
            scenario.world.start.positions.len(),
            scenario.robots.count
        ),
        _ => format!("{name} = {} is out of range: allowed {allowed}", quoted(*value)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::overrides::apply_set;

    /// The message of `--set assignment` on the built-in `name`.
    fn refusal(name: &str, assignment: &str) -> String {
        apply_set(&Scenario::builtin(name).unwrap(), assignment).unwrap_err().message
    }

    #[test]
    fn numbers_read_as_written() {
        assert_eq!(grouped(262_144), "262,144");
        assert_eq!(grouped(16_777), "16,777");
        assert_eq!(grouped(999), "999");
        assert_eq!(quoted(f64::from(1.1f32)), "1.1");
        assert_eq!(quoted(262_144.0), "262144");
        assert_eq!(quoted(-0.5), "-0.5");
        assert_eq!(quoted(16_777_217.0), "16777217");
    }

    #[test]
    fn every_range_error_of_a_scenario_quotes_the_value_given() {
        // Each validate() refusal, with the value the user typed in the message.
        let cases = [
            (
                "extractor",
                "world.map.tiles_x=20000",
                "world.map.tiles_x × tiles_y = 20000 × 1 = 20,000 tiles; at most 16,777",
            ),
            ("extractor", "world.map.tiles_x=0", "world.map.tiles_x × tiles_y = 0 × 1: each must be at least 1"),
            ("corridor", "world.map.width=100000000", "world.map.length × width = "),
            ("extractor", "model.alpha=1.1", "model.alpha = 1.1 is out of range: allowed 0 ≤ alpha ≤ 1"),
            ("extractor", "model.k_personal=1.5", "model.k_personal = 1.5 is out of range"),
            ("extractor", "model.gamma_goal=-0.3", "model.gamma_goal = -0.3 is out of range: allowed ≥ 0"),
            ("extractor", "robots.count=0", "robots.count = 0 is out of range: allowed ≥ 1"),
            ("extractor", "robots.count=16777217", "robots.count = 16777217 is out of range: allowed ≤ 16777216"),
            ("extractor", "steps=0", "steps = 0 is out of range: allowed ≥ 1"),
            ("extractor", "robots.speed=-2.5", "robots.speed = -2.5 is out of range: allowed > 0"),
            ("extractor", "robots.energy_per_step=-0.1", "robots.energy_per_step = -0.1 is out of range: allowed ≥ 0"),
            (
                "extractor",
                "robots.radius=4.5",
                "robots.radius = 4.5 is out of range: allowed < half of robots.signal_range = 8, so < 4",
            ),
            ("extractor", "world.mines[0].volume=-7", "world.mines[0].volume = -7 is out of range: allowed ≥ 0"),
            ("extractor", "step.move_rounds=17", "step.move_rounds = 17 is out of range: allowed 1 ≤ value ≤ 16"),
            ("extractor", "step.still_fraction=1.25", "step.still_fraction = 1.25 is out of range"),
            ("extractor", "orca.neighbour_count=1001", "orca.neighbour_count = 1001 is out of range: allowed ≤ 1000"),
            ("extractor", "orca.max_speed=1.2", "orca.max_speed = 1.2 is out of range: allowed 0 < value ≤ 1"),
            ("extractor", "version=2", "version = 2 is out of range: allowed 1"),
        ];
        for (name, assignment, expected) in cases {
            let message = refusal(name, assignment);
            assert!(message.starts_with(expected), "{assignment}: {message}");
        }
        let s = Scenario::builtin("extractor").unwrap();
        let s = apply_set(&s, "world.map.tiles_y=512").unwrap();
        let message = apply_set(&s, "world.map.tiles_x=512").unwrap_err().message;
        assert_eq!(message, "world.map.tiles_x × tiles_y = 512 × 512 = 262,144 tiles; at most 16,777 (2^28 cells)");
    }
}
