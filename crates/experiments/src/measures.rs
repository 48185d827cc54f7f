//! Small summaries shared by the experiments: a sample's statistics as flat JSON fields, and the
//! Wilson interval of a proportion.

use serde::Serialize;

use crate::stats::{Summary, normal_quantile};

/// The `f64` whose shortest decimal form is that of `x` (`0.45f32` → `0.45`, not
/// `0.44999998807907104`), for readable JSON.
pub fn clean(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(f64::from(x))
}

/// A sample summarised for `summary.json` (all `None` for an empty sample).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    /// Values.
    pub n: usize,
    /// Mean.
    pub mean: Option<f64>,
    /// Standard deviation.
    pub sd: Option<f64>,
    /// Median.
    pub median: Option<f64>,
    /// 95 % interval of the mean (Student).
    pub ci95_low: Option<f64>,
    /// 95 % interval of the mean (Student).
    pub ci95_high: Option<f64>,
}

impl Stats {
    /// Summarises `sample` (finite values).
    pub fn of(sample: &[f64]) -> Stats {
        match Summary::of(sample) {
            Ok(s) => Stats {
                n: s.count,
                mean: Some(s.mean),
                sd: s.sd,
                median: Some(s.median),
                ci95_low: s.ci95.map(|c| c.low),
                ci95_high: s.ci95.map(|c| c.high),
            },
            Err(_) => Stats { n: 0, mean: None, sd: None, median: None, ci95_low: None, ci95_high: None },
        }
    }

    /// `mean [low, high]` with `digits` decimals, `–` when empty.
    pub fn text(&self, digits: usize) -> String {
        match (self.mean, self.ci95_low, self.ci95_high) {
            (Some(m), Some(l), Some(h)) => format!("{m:.digits$} [{l:.digits$}, {h:.digits$}]"),
            (Some(m), _, _) => format!("{m:.digits$}"),
            _ => "–".into(),
        }
    }
}

/// A proportion with its 95 % Wilson score interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Proportion {
    /// Successes.
    pub count: usize,
    /// Trials.
    pub of: usize,
    /// `count/of`.
    pub share: f64,
    /// Wilson 95 % interval.
    pub ci95_low: f64,
    /// Wilson 95 % interval.
    pub ci95_high: f64,
}

impl Proportion {
    /// `count` of `of`, with Wilson's 95 % interval (`of = 0` gives `[0, 1]`).
    pub fn new(count: usize, of: usize) -> Proportion {
        if of == 0 {
            return Proportion { count, of, share: 0.0, ci95_low: 0.0, ci95_high: 1.0 };
        }
        let n = of as f64;
        let p = count as f64 / n;
        let z = normal_quantile(0.975).unwrap_or(1.959_963_984_540_054);
        let z2 = z * z;
        let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
        let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
        Proportion {
            count,
            of,
            share: p,
            // The ends are exactly 0 and 1 at no and all successes; rounding would leave 1e-17.
            ci95_low: if count == 0 { 0.0 } else { (centre - half).clamp(0.0, 1.0) },
            ci95_high: if count >= of { 1.0 } else { (centre + half).clamp(0.0, 1.0) },
        }
    }

    /// `share % [low, high]`.
    pub fn text(&self) -> String {
        format!("{:.1} % [{:.1}, {:.1}]", 100.0 * self.share, 100.0 * self.ci95_low, 100.0 * self.ci95_high)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_by_hand() {
        // 8 of 20: p = 0.4, z = 1.96: centre (0.4 + 0.09604)/1.19208 = 0.41612,
        // half 1.96/1.19208·√(0.012 + 0.0024010) = 0.19730 → [0.2188, 0.6134].
        let p = Proportion::new(8, 20);
        assert!((p.ci95_low - 0.2188).abs() < 1e-3, "{p:?}");
        assert!((p.ci95_high - 0.6134).abs() < 1e-3, "{p:?}");
        let none = Proportion::new(0, 50);
        assert_eq!(none.ci95_low, 0.0);
        assert!(none.ci95_high > 0.05 && none.ci95_high < 0.08, "{none:?}");
        let all = Proportion::new(50, 50);
        assert_eq!(all.ci95_high, 1.0);
        assert_eq!(Proportion::new(0, 0).ci95_high, 1.0);
    }

    #[test]
    fn clean_keeps_the_short_form() {
        assert_eq!(clean(0.45), 0.45);
        assert_eq!(clean(0.1), 0.1);
        assert_eq!(clean(8.0), 8.0);
        assert_eq!(f64::from(0.45f32), 0.449_999_988_079_071_04);
    }

    #[test]
    fn stats_of_empty_and_known_sample() {
        assert_eq!(Stats::of(&[]).n, 0);
        assert_eq!(Stats::of(&[]).text(1), "–");
        let s = Stats::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!(s.mean, Some(5.0));
        assert!((s.ci95_low.unwrap() - 3.2125).abs() < 1e-3);
        assert_eq!(s.text(1), "5.0 [3.2, 6.8]");
    }
}
