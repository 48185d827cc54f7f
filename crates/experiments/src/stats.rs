//! Descriptive statistics of a sample, Student-t confidence intervals, the improvement of one robot
//! type over a reference with its interval, and Welch's test for telling two types apart.
//!
//! # Which improvement interval is reported
//!
//! [`improvement`] reports the **Fieller** interval ([`improvement_fieller`]). The improvement
//! `100·(1 − mean_x/mean_ref)` is a ratio of two independent means; Fieller's construction inverts
//! the exact t test of `mean_x − ρ·mean_ref = 0`, so it is exact when the two means are normal
//! (true to a very good approximation with hundreds of runs), asymmetric where the ratio is, and
//! it says plainly when the reference mean is too noisy for a bounded interval. It is closed-form
//! and needs no seed. The delta method ([`improvement_delta`]) is its first-order, symmetric
//! approximation, and the percentile bootstrap ([`improvement_bootstrap`]) a distribution-free
//! cross-check whose result depends on the seed and slightly under-covers for small samples. With
//! 500 runs per type, intervals about 8 points wide, the three ends agree to a few tenths of a
//! point (tested).

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::seeding::SplitMix64;

pub mod dist;

pub use dist::{
    normal_cdf, normal_quantile, regularized_incomplete_beta, student_t_cdf, student_t_quantile, student_t_two_sided_p,
};

/// Errors of the statistics functions.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum StatsError {
    /// The sample has no value.
    #[error("empty sample")]
    Empty,
    /// The sample has fewer values than the statistic needs.
    #[error("need at least {needed} values, got {got}")]
    TooFewValues {
        /// Values needed.
        needed: usize,
        /// Values given.
        got: usize,
    },
    /// A value of the sample is NaN or infinite.
    #[error("value {value} at index {index} is not finite")]
    NonFinite {
        /// Position in the sample.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A probability or confidence level outside its range.
    #[error("probability {0} outside its range")]
    InvalidProbability(f64),
    /// Degrees of freedom not strictly positive.
    #[error("degrees of freedom {0} must be > 0")]
    InvalidDegreesOfFreedom(f64),
    /// Another argument outside its domain.
    #[error("argument {name} = {value} outside its domain")]
    InvalidArgument {
        /// Argument name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The reference mean (or one of its resamples) is zero: no relative improvement.
    #[error("the reference mean is zero")]
    ZeroReferenceMean,
    /// The reference mean is not significantly different from zero: Fieller's interval is
    /// unbounded.
    #[error("the reference mean is too uncertain for a bounded interval of the ratio")]
    UnboundedRatio,
    /// A bootstrap with zero resamples.
    #[error("the bootstrap needs at least one resample")]
    NoResamples,
}

/// A closed interval `[low, high]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// Lower end.
    pub low: f64,
    /// Upper end.
    pub high: f64,
}

impl Interval {
    /// `center ± half_width`.
    pub fn around(center: f64, half_width: f64) -> Self {
        Self { low: center - half_width, high: center + half_width }
    }

    /// Whether `v` lies in the interval (ends included).
    pub fn contains(&self, v: f64) -> bool {
        self.low <= v && v <= self.high
    }

    /// `high − low`.
    pub fn width(&self) -> f64 {
        self.high - self.low
    }
}

/// Descriptive statistics of a sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Number of values.
    pub count: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (divisor `n − 1`); `None` for a single value.
    pub sd: Option<f64>,
    /// Median (mean of the two middle values for an even count).
    pub median: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// 95 % confidence interval of the mean (Student's t, `n − 1` df); `None` for a single value.
    pub ci95: Option<Interval>,
}

impl Summary {
    /// Summarises a sample of finite values (at least one).
    pub fn of(sample: &[f64]) -> Result<Self, StatsError> {
        check_sample(sample, 1)?;
        let m = Moments::of(sample);
        let mut sorted = sample.to_vec();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let median = if n % 2 == 1 { sorted[n / 2] } else { 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]) };
        let (sd, ci95) = if n >= 2 {
            let sd = m.var.sqrt();
            let t = student_t_quantile(0.975, (n - 1) as f64)?;
            (Some(sd), Some(Interval::around(m.mean, t * sd / (n as f64).sqrt())))
        } else {
            (None, None)
        };
        Ok(Self { count: n, mean: m.mean, sd, median, min: sorted[0], max: sorted[n - 1], ci95 })
    }

    /// Standard error of the mean, `sd/√n`; `None` for a single value.
    pub fn std_error(&self) -> Option<f64> {
        self.sd.map(|sd| sd / (self.count as f64).sqrt())
    }
}

/// Confidence interval of the mean at `level` (e.g. `0.95`), Student's t with `n − 1` df.
pub fn mean_confidence_interval(sample: &[f64], level: f64) -> Result<Interval, StatsError> {
    if !(level > 0.0 && level < 1.0) {
        return Err(StatsError::InvalidProbability(level));
    }
    check_sample(sample, 2)?;
    let m = Moments::of(sample);
    let t = student_t_quantile(0.5 + 0.5 * level, m.n - 1.0)?;
    Ok(Interval::around(m.mean, t * (m.var / m.n).sqrt()))
}

/// Result of Welch's two-sample t test (unequal variances), two-sided.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WelchTest {
    /// `(mean_a − mean_b) / √(s_a²/n_a + s_b²/n_b)`.
    pub t: f64,
    /// Welch–Satterthwaite degrees of freedom.
    pub df: f64,
    /// Two-sided p-value.
    pub p_value: f64,
}

impl WelchTest {
    /// Whether the two means differ at significance level `alpha` (`p < alpha`).
    pub fn significant_at(&self, alpha: f64) -> bool {
        self.p_value < alpha
    }
}

/// Welch's t test of equal means, two-sided; each sample needs two values.
///
/// When both samples are constant, `t` is `0` (equal means, `p = 1`) or `±∞` (`p = 0`), and `df`
/// is `n_a + n_b − 2`.
pub fn welch_t_test(a: &[f64], b: &[f64]) -> Result<WelchTest, StatsError> {
    check_sample(a, 2)?;
    check_sample(b, 2)?;
    let (ma, mb) = (Moments::of(a), Moments::of(b));
    let (va, vb) = (ma.var / ma.n, mb.var / mb.n);
    let se2 = va + vb;
    let diff = ma.mean - mb.mean;
    if se2 == 0.0 {
        let df = ma.n + mb.n - 2.0;
        return Ok(if diff == 0.0 {
            WelchTest { t: 0.0, df, p_value: 1.0 }
        } else {
            WelchTest { t: diff.signum() * f64::INFINITY, df, p_value: 0.0 }
        });
    }
    let t = diff / se2.sqrt();
    let df = satterthwaite(&[(va, ma.n - 1.0), (vb, mb.n - 1.0)]);
    let p_value = student_t_two_sided_p(t, df)?;
    Ok(WelchTest { t, df, p_value })
}

/// How an improvement interval was computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum ImprovementMethod {
    /// Fieller's interval for a ratio of independent means (the reported one).
    Fieller,
    /// Delta method: first-order, symmetric.
    Delta,
    /// Percentile bootstrap, each sample resampled independently.
    Bootstrap {
        /// Number of resamples.
        resamples: u32,
        /// Seed of the resampling generator.
        seed: u64,
    },
}

/// Improvement of a type over a reference, `100·(mean_ref − mean_x)/mean_ref` percent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Improvement {
    /// Point estimate, in percent.
    pub percent: f64,
    /// 95 % interval, in percent.
    pub ci95: Interval,
    /// How the interval was computed.
    pub method: ImprovementMethod,
}

/// The reported improvement of `x` over `reference`: Fieller's interval (see the module doc).
pub fn improvement(reference: &[f64], x: &[f64]) -> Result<Improvement, StatsError> {
    improvement_fieller(reference, x)
}

/// The ingredients shared by the analytic intervals.
struct RatioParts {
    /// `mean_x / mean_ref`.
    rho: f64,
    mean_ref: f64,
    mean_x: f64,
    /// Squared standard errors of the means.
    v_ref: f64,
    v_x: f64,
    /// Two-sided 95 % t critical value at the Welch–Satterthwaite df of the ratio.
    t: f64,
}

impl RatioParts {
    fn of(reference: &[f64], x: &[f64]) -> Result<Self, StatsError> {
        check_sample(reference, 2)?;
        check_sample(x, 2)?;
        let (mr, mx) = (Moments::of(reference), Moments::of(x));
        if mr.mean == 0.0 {
            return Err(StatsError::ZeroReferenceMean);
        }
        let rho = mx.mean / mr.mean;
        let (v_ref, v_x) = (mr.var / mr.n, mx.var / mx.n);
        // Linearised variance of mean_x − ρ·mean_ref: its two parts and their df.
        let df = satterthwaite(&[(v_x, mx.n - 1.0), (rho * rho * v_ref, mr.n - 1.0)]);
        let t = student_t_quantile(0.975, df)?;
        Ok(Self { rho, mean_ref: mr.mean, mean_x: mx.mean, v_ref, v_x, t })
    }

    /// Improvement in percent from a ratio interval `[lo, hi]` of `mean_x/mean_ref`.
    fn improvement(&self, lo: f64, hi: f64, method: ImprovementMethod) -> Improvement {
        Improvement {
            percent: 100.0 * (1.0 - self.rho),
            ci95: Interval { low: 100.0 * (1.0 - hi), high: 100.0 * (1.0 - lo) },
            method,
        }
    }
}

/// Improvement with Fieller's 95 % interval for the ratio of two independent means.
///
/// The interval is the set of `ρ` for which `|mean_x − ρ·mean_ref| ≤ t·√(se_x² + ρ²·se_ref²)`;
/// `t` is Student's at the Welch–Satterthwaite df. Fails with [`StatsError::UnboundedRatio`]
/// when the reference mean is not significantly different from zero.
pub fn improvement_fieller(reference: &[f64], x: &[f64]) -> Result<Improvement, StatsError> {
    let p = RatioParts::of(reference, x)?;
    let t2 = p.t * p.t;
    // (m_r² − t²v_r)·ρ² − 2·m_x·m_r·ρ + (m_x² − t²v_x) ≤ 0.
    let a = p.mean_ref * p.mean_ref - t2 * p.v_ref;
    if a <= 0.0 {
        return Err(StatsError::UnboundedRatio);
    }
    let b = p.mean_x * p.mean_ref;
    let disc = t2 * (p.mean_x * p.mean_x * p.v_ref + p.v_x * a);
    let root = disc.max(0.0).sqrt();
    Ok(p.improvement((b - root) / a, (b + root) / a, ImprovementMethod::Fieller))
}

/// Improvement with the delta-method 95 % interval, `ρ ± t·√(se_x² + ρ²·se_ref²)/|mean_ref|`.
pub fn improvement_delta(reference: &[f64], x: &[f64]) -> Result<Improvement, StatsError> {
    let p = RatioParts::of(reference, x)?;
    let se = (p.v_x + p.rho * p.rho * p.v_ref).sqrt() / p.mean_ref.abs();
    let half = p.t * se;
    Ok(p.improvement(p.rho - half, p.rho + half, ImprovementMethod::Delta))
}

/// Improvement with a percentile-bootstrap 95 % interval: `resamples` times, each sample is
/// resampled with replacement (independently, same size) by a SplitMix64 generator seeded with
/// `seed`; the interval is the 2.5 % and 97.5 % quantiles (linear interpolation) of the
/// resampled improvements. The point estimate is that of the original samples.
pub fn improvement_bootstrap(
    reference: &[f64],
    x: &[f64],
    resamples: u32,
    seed: u64,
) -> Result<Improvement, StatsError> {
    check_sample(reference, 2)?;
    check_sample(x, 2)?;
    if resamples == 0 {
        return Err(StatsError::NoResamples);
    }
    let mean_ref = Moments::of(reference).mean;
    if mean_ref == 0.0 {
        return Err(StatsError::ZeroReferenceMean);
    }
    let percent = 100.0 * (1.0 - Moments::of(x).mean / mean_ref);
    let mut rng = SplitMix64::new(seed);
    let mut values = Vec::with_capacity(resamples as usize);
    for _ in 0..resamples {
        let mr = resampled_mean(reference, &mut rng);
        if mr == 0.0 {
            return Err(StatsError::ZeroReferenceMean);
        }
        let mx = resampled_mean(x, &mut rng);
        values.push(100.0 * (1.0 - mx / mr));
    }
    values.sort_by(f64::total_cmp);
    Ok(Improvement {
        percent,
        ci95: Interval { low: sorted_quantile(&values, 0.025), high: sorted_quantile(&values, 0.975) },
        method: ImprovementMethod::Bootstrap { resamples, seed },
    })
}

fn resampled_mean(sample: &[f64], rng: &mut SplitMix64) -> f64 {
    let n = sample.len() as u64;
    let sum: f64 = (0..n).map(|_| sample[rng.next_below(n) as usize]).sum();
    sum / n as f64
}

/// Quantile of sorted values with linear interpolation between order statistics (type 7).
fn sorted_quantile(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// Welch–Satterthwaite df of a sum of variance parts `(v_i, df_i)`; `∞` when the sum is zero.
fn satterthwaite(parts: &[(f64, f64)]) -> f64 {
    let total: f64 = parts.iter().map(|(v, _)| v).sum();
    let denom: f64 = parts.iter().map(|(v, df)| v * v / df).sum();
    if denom > 0.0 { total * total / denom } else { f64::INFINITY }
}

/// Count, mean and sample variance (two-pass).
struct Moments {
    n: f64,
    mean: f64,
    var: f64,
}

impl Moments {
    fn of(sample: &[f64]) -> Self {
        let n = sample.len() as f64;
        let mean = sample.iter().sum::<f64>() / n;
        let var = if sample.len() > 1 {
            sample.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        Self { n, mean, var }
    }
}

fn check_sample(sample: &[f64], needed: usize) -> Result<(), StatsError> {
    if sample.is_empty() {
        return Err(StatsError::Empty);
    }
    if sample.len() < needed {
        return Err(StatsError::TooFewValues { needed, got: sample.len() });
    }
    match sample.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(StatsError::NonFinite { index, value: sample[index] }),
        None => Ok(()),
    }
}

#[cfg(test)]
// Reference values keep the digits they were computed with.
#[allow(clippy::excessive_precision)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1.0)
    }

    /// Deterministic normal deviates (Box–Muller over SplitMix64).
    fn normals(seed: u64, n: usize, mean: f64, sd: f64) -> Vec<f64> {
        let mut g = SplitMix64::new(seed);
        (0..n)
            .map(|_| {
                let u1 = 1.0 - g.next_f64();
                let u2 = g.next_f64();
                mean + sd * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
            })
            .collect()
    }

    #[test]
    fn summary_of_textbook_sample() {
        let s = Summary::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).unwrap();
        assert_eq!(s.count, 8);
        assert_eq!(s.mean, 5.0);
        assert_eq!(s.median, 4.5);
        assert_eq!((s.min, s.max), (2.0, 9.0));
        let sd = s.sd.unwrap();
        // √(32/7).
        assert!(close(sd, 2.1380899352993950775, 1e-15));
        // 5 ± t(0.975, 7)·sd/√8, t = 2.3646242515927847379.
        let ci = s.ci95.unwrap();
        assert!(close(ci.low, 3.2125120817637895614, 1e-13), "{ci:?}");
        assert!(close(ci.high, 10.0 - 3.2125120817637895614, 1e-13), "{ci:?}");
        assert!(close(s.std_error().unwrap(), sd / 8f64.sqrt(), 1e-15));
        assert_eq!(mean_confidence_interval(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0], 0.95).unwrap(), ci);
    }

    #[test]
    fn summary_odd_single_and_errors() {
        let s = Summary::of(&[3.0, -1.0, 10.0]).unwrap();
        assert_eq!(s.median, 3.0);
        let one = Summary::of(&[7.5]).unwrap();
        assert_eq!((one.mean, one.median, one.sd, one.ci95), (7.5, 7.5, None, None));
        assert_eq!(Summary::of(&[]), Err(StatsError::Empty));
        assert!(matches!(Summary::of(&[1.0, f64::NAN]), Err(StatsError::NonFinite { index: 1, .. })));
        assert!(mean_confidence_interval(&[1.0], 0.95).is_err());
        assert!(mean_confidence_interval(&[1.0, 2.0], 1.0).is_err());
        let c = Summary::of(&[4.0; 5]).unwrap();
        assert_eq!(c.sd, Some(0.0));
        assert_eq!(c.ci95, Some(Interval::around(4.0, 0.0)));
    }

    #[test]
    fn wider_level_wider_interval() {
        let x = normals(1, 30, 10.0, 2.0);
        let a = mean_confidence_interval(&x, 0.9).unwrap();
        let b = mean_confidence_interval(&x, 0.99).unwrap();
        assert!(b.low < a.low && a.high < b.high);
    }

    /// R's `t.test(extra ~ group, data = sleep)`: t = −1.8608, df = 17.776, p = 0.07939
    /// (more digits from 50-digit arithmetic).
    #[test]
    fn welch_matches_r_sleep_example() {
        let g1 = [0.7, -1.6, -0.2, -1.2, -0.1, 3.4, 3.7, 0.8, 0.0, 2.0];
        let g2 = [1.9, 0.8, 1.1, 0.1, -0.1, 4.4, 5.5, 1.6, 4.6, 3.4];
        let w = welch_t_test(&g1, &g2).unwrap();
        assert!(close(w.t, -1.8608134674868531015, 1e-13), "{w:?}");
        assert!(close(w.df, 17.776473516178490143, 1e-13), "{w:?}");
        assert!(close(w.p_value, 0.079394140187358138337, 1e-12), "{w:?}");
        assert!(!w.significant_at(0.05));
        assert!(w.significant_at(0.1));
        let back = welch_t_test(&g2, &g1).unwrap();
        assert_eq!(back.t, -w.t);
        assert_eq!(back.p_value, w.p_value);
    }

    #[test]
    fn welch_degenerate_and_clear_cases() {
        let same = welch_t_test(&[3.0, 3.0], &[3.0, 3.0, 3.0]).unwrap();
        assert_eq!((same.t, same.df, same.p_value), (0.0, 3.0, 1.0));
        let apart = welch_t_test(&[3.0, 3.0], &[4.0, 4.0]).unwrap();
        assert_eq!((apart.t, apart.p_value), (f64::NEG_INFINITY, 0.0));
        let a = normals(2, 500, 226.0, 60.0);
        let b = normals(3, 500, 186.0, 50.0);
        assert!(welch_t_test(&a, &b).unwrap().p_value < 1e-10);
        assert!(welch_t_test(&[1.0], &[1.0, 2.0]).is_err());
    }

    #[test]
    fn welch_p_is_uniform_under_the_null() {
        // 2000 tests of two samples from the same law: about 5 % below 0.05.
        let rejected = (0..2000u64)
            .filter(|i| {
                let a = normals(2 * i + 100, 12, 0.0, 1.0);
                let b = normals(2 * i + 101, 7, 0.0, 3.0);
                welch_t_test(&a, &b).unwrap().p_value < 0.05
            })
            .count();
        assert!((70..=130).contains(&rejected), "{rejected} of 2000");
    }

    /// Reference: 50-digit arithmetic of the same definitions (improvement 13.0435 %, df 5.7605,
    /// t 2.4718).
    #[test]
    fn improvement_small_example() {
        let r = [200.0, 220.0, 240.0, 260.0];
        let x = [180.0, 190.0, 210.0, 220.0];
        let f = improvement_fieller(&r, &x).unwrap();
        assert!(close(f.percent, 13.043478260869565217, 1e-14));
        assert!(close(f.ci95.low, -4.4574614031470630208, 1e-12), "{f:?}");
        assert!(close(f.ci95.high, 27.131004149858500904, 1e-12), "{f:?}");
        assert_eq!(f.method, ImprovementMethod::Fieller);
        assert_eq!(improvement(&r, &x).unwrap(), f);
        let d = improvement_delta(&r, &x).unwrap();
        assert_eq!(d.percent, f.percent);
        assert!(close(d.ci95.low, -2.5064129948976830217, 1e-12), "{d:?}");
        assert!(close(d.ci95.high, 28.593369516636813456, 1e-12), "{d:?}");
    }

    #[test]
    fn fieller_ends_solve_the_defining_equation() {
        let r = normals(4, 25, 226.0, 70.0);
        let x = normals(5, 25, 190.0, 60.0);
        let (mr, mx) = (Moments::of(&r), Moments::of(&x));
        let p = RatioParts::of(&r, &x).unwrap();
        let f = improvement_fieller(&r, &x).unwrap();
        for pct in [f.ci95.low, f.ci95.high] {
            let rho = 1.0 - pct / 100.0;
            let lhs = (mx.mean - rho * mr.mean).powi(2);
            let rhs = p.t * p.t * (mx.var / mx.n + rho * rho * mr.var / mr.n);
            assert!(close(lhs, rhs, 1e-10), "{lhs} vs {rhs}");
        }
    }

    #[test]
    fn three_methods_agree_with_500_runs() {
        // The paper's scale: 500 runs per type, reference 226 iterations, type 17.5 % better.
        let r = normals(6, 500, 226.0, 80.0);
        let x = normals(7, 500, 186.4, 70.0);
        let f = improvement_fieller(&r, &x).unwrap();
        let d = improvement_delta(&r, &x).unwrap();
        let b = improvement_bootstrap(&r, &x, 4000, 99).unwrap();
        assert_eq!(f.percent, d.percent);
        assert!(close(f.percent, b.percent, 1e-12));
        for (u, v, tol) in [
            (f.ci95.low, d.ci95.low, 0.15),
            (f.ci95.high, d.ci95.high, 0.15),
            (f.ci95.low, b.ci95.low, 0.4),
            (f.ci95.high, b.ci95.high, 0.4),
        ] {
            assert!((u - v).abs() < tol, "{f:?} {d:?} {b:?}");
        }
        // A few points wide, as READING.md anticipates.
        assert!((4.0..12.0).contains(&f.ci95.width()), "{f:?}");
    }

    #[test]
    fn fieller_covers_about_95_percent() {
        // Small samples, noisy reference: the true improvement is 20 %.
        let covered = (0..1000u64)
            .filter(|i| {
                let r = normals(3 * i + 1_000, 15, 100.0, 30.0);
                let x = normals(3 * i + 1_001, 10, 80.0, 30.0);
                improvement_fieller(&r, &x).unwrap().ci95.contains(20.0)
            })
            .count();
        assert!((930..=970).contains(&covered), "{covered} of 1000");
    }

    #[test]
    fn bootstrap_is_deterministic() {
        let r = normals(8, 40, 226.0, 60.0);
        let x = normals(9, 40, 200.0, 60.0);
        let a = improvement_bootstrap(&r, &x, 1000, 5).unwrap();
        let b = improvement_bootstrap(&r, &x, 1000, 5).unwrap();
        let c = improvement_bootstrap(&r, &x, 1000, 6).unwrap();
        assert_eq!(a, b);
        assert_ne!(a.ci95, c.ci95);
        assert_eq!(a.method, ImprovementMethod::Bootstrap { resamples: 1000, seed: 5 });
        assert!(a.ci95.contains(a.percent));
        assert_eq!(improvement_bootstrap(&r, &x, 0, 5), Err(StatsError::NoResamples));
    }

    #[test]
    fn improvement_errors() {
        assert_eq!(improvement(&[-1.0, 1.0], &[1.0, 2.0]), Err(StatsError::ZeroReferenceMean));
        assert_eq!(improvement_fieller(&[-1.0, 1.0, -2.0, 2.1], &[1.0, 2.0]), Err(StatsError::UnboundedRatio));
        assert!(improvement_delta(&[-1.0, 1.0, -2.0, 2.1], &[1.0, 2.0]).is_ok());
        assert_eq!(improvement(&[1.0], &[1.0, 2.0]), Err(StatsError::TooFewValues { needed: 2, got: 1 }));
        assert!(matches!(
            improvement_bootstrap(&[1.0, 2.0], &[f64::INFINITY, 2.0], 10, 1),
            Err(StatsError::NonFinite { index: 0, .. })
        ));
    }

    #[test]
    fn improvement_serialises_with_its_method() {
        let imp = Improvement {
            percent: 5.9,
            ci95: Interval { low: 2.5, high: 9.25 },
            method: ImprovementMethod::Bootstrap { resamples: 10, seed: 3 },
        };
        let json = serde_json::to_string(&imp).unwrap();
        assert_eq!(
            json,
            r#"{"percent":5.9,"ci95":{"low":2.5,"high":9.25},"method":{"kind":"bootstrap","resamples":10,"seed":3}}"#
        );
        let back: Improvement = serde_json::from_str(&json).unwrap();
        assert_eq!(back, imp);
    }

    fn sample() -> impl Strategy<Value = Vec<f64>> {
        prop::collection::vec(-1e6..1e6f64, 2..60)
    }

    proptest! {
        #[test]
        fn summary_is_ordered(x in sample()) {
            let s = Summary::of(&x).unwrap();
            prop_assert!(s.min <= s.median && s.median <= s.max);
            let slack = 1e-9 * s.max.abs().max(s.min.abs()).max(1.0);
            prop_assert!(s.min - slack <= s.mean && s.mean <= s.max + slack);
            let ci = s.ci95.unwrap();
            prop_assert!(ci.low <= s.mean && s.mean <= ci.high);
        }

        #[test]
        fn improvement_is_scale_free(
            r in prop::collection::vec(50.0..500f64, 3..40),
            x in prop::collection::vec(50.0..500f64, 3..40),
            c in 0.01..100f64,
        ) {
            let rs: Vec<f64> = r.iter().map(|v| v * c).collect();
            let xs: Vec<f64> = x.iter().map(|v| v * c).collect();
            // Tiny, spread samples can leave the reference mean insignificant: then both fail.
            let (a, b) = match (improvement(&r, &x), improvement(&rs, &xs)) {
                (Ok(a), Ok(b)) => (a, b),
                (Err(StatsError::UnboundedRatio), Err(StatsError::UnboundedRatio)) => {
                    return Ok(());
                }
                other => return Err(TestCaseError::fail(format!("{other:?}"))),
            };
            prop_assert!(close(a.percent, b.percent, 1e-9));
            prop_assert!(close(a.ci95.low, b.ci95.low, 1e-8));
            prop_assert!(close(a.ci95.high, b.ci95.high, 1e-8));
            prop_assert!(a.ci95.contains(a.percent));
            let d = improvement_delta(&r, &x).unwrap();
            prop_assert!(d.ci95.contains(d.percent));
        }
    }
}
