//! Distribution functions: Student's t (CDF, quantile), the standard normal, and the regularized
//! incomplete beta function they rest on.
//!
//! Relative accuracy is better than 1e-12 over the ranges the experiments use (tested against values
//! computed with 50-digit arithmetic). Degrees of freedom may be any positive real, including
//! `f64::INFINITY` (the normal limit); below about 0.1 df, quantiles of extreme tails beyond
//! `1e150` are out of reach of `f64` arithmetic here and come out too small.

use super::StatsError;

/// From this many degrees of freedom on, and while `t² ≤ EXPANSION_RATIO·df`, the t distribution
/// is evaluated through its Cornish–Fisher expansion around the normal (error below 1e-15 there),
/// where the continued fraction of the incomplete beta converges slowly and loses digits.
const EXPANSION_MIN_DF: f64 = 1e4;
const EXPANSION_RATIO: f64 = 0.003;
const EPS: f64 = 1e-16;
const TINY: f64 = 1e-300;
const LN_SQRT_2PI: f64 = 0.918_938_533_204_672_8;

/// `ln Γ(x)` for `x > 0` (Lanczos, g = 7, 9 terms; relative error about 1e-15).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x)Γ(1−x) = π / sin(πx).
        let s = (std::f64::consts::PI * x).sin();
        return (std::f64::consts::PI / s.abs()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    LN_SQRT_2PI + (x + 0.5) * t.ln() - t + a.ln()
}

/// Stirling remainder `δ(x) = ln Γ(x) − [(x − ½) ln x − x + ½ ln 2π]`, for `x ≥ 10`.
fn stirling_delta(x: f64) -> f64 {
    let r = 1.0 / (x * x);
    (1.0 / 12.0 - r * (1.0 / 360.0 - r * (1.0 / 1260.0 - r * (1.0 / 1680.0 - r / 1188.0)))) / x
}

/// `ln B(a, b)`, written so that a large argument does not cancel the digits of a small one.
fn ln_beta(a: f64, b: f64) -> f64 {
    let (p, q) = if a < b { (a, b) } else { (b, a) };
    if q < 10.0 {
        return ln_gamma(p) + ln_gamma(q) - ln_gamma(p + q);
    }
    // ln Γ(q) − ln Γ(p+q) by Stirling with the remainders kept apart.
    let diff = -(q - 0.5) * (p / q).ln_1p() - p * (p + q).ln() + p + stirling_delta(q) - stirling_delta(p + q);
    ln_gamma(p) + diff
}

/// `ln x` when `x` is given together with its complement `y = 1 − x` (both exact).
fn ln_with_complement(x: f64, y: f64) -> f64 {
    if x > 0.5 { (-y).ln_1p() } else { x.ln() }
}

/// Continued fraction of the incomplete beta function (modified Lentz).
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    const MAX_ITER: usize = 100_000;
    let qab = a + b;
    let qap = a + 1.0;
    let qam = a - 1.0;
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..=MAX_ITER {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < EPS {
            break;
        }
    }
    h
}

/// `I_x(a, b)` with `y = 1 − x` passed exactly, so that tails near 1 keep their digits.
fn inc_beta_xy(x: f64, y: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if y <= 0.0 {
        return 1.0;
    }
    let ln_front = a * ln_with_complement(x, y) + b * ln_with_complement(y, x) - ln_beta(a, b);
    if x < (a + 1.0) / (a + b + 2.0) {
        ln_front.exp() * beta_cf(a, b, x) / a
    } else {
        1.0 - ln_front.exp() * beta_cf(b, a, y) / b
    }
}

/// The regularized incomplete beta function `I_x(a, b)`, for `0 ≤ x ≤ 1`, `a, b > 0`.
pub fn regularized_incomplete_beta(x: f64, a: f64, b: f64) -> Result<f64, StatsError> {
    if !(0.0..=1.0).contains(&x) {
        return Err(StatsError::InvalidArgument { name: "x", value: x });
    }
    for (name, v) in [("a", a), ("b", b)] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(StatsError::InvalidArgument { name, value: v });
        }
    }
    Ok(inc_beta_xy(x, 1.0 - x, a, b))
}

/// `erfc(x)`, through the incomplete gamma function `Γ(½, x²)/√π`.
fn erfc(x: f64) -> f64 {
    if x < 0.0 {
        return 2.0 - erfc(-x);
    }
    let u = x * x;
    if u == 0.0 {
        return 1.0;
    }
    let front = (-u + 0.5 * u.ln() - 0.5 * std::f64::consts::PI.ln()).exp();
    if u < 1.5 {
        // erf(x) = P(½, u), power series.
        let mut term = 1.0 / 0.5;
        let mut sum = term;
        let mut ap = 0.5;
        for _ in 0..200 {
            ap += 1.0;
            term *= u / ap;
            sum += term;
            if term.abs() < sum.abs() * EPS {
                break;
            }
        }
        1.0 - front * sum
    } else {
        // Q(½, u), continued fraction (modified Lentz).
        let a = 0.5;
        let mut b = u + 1.0 - a;
        let mut c = 1.0 / TINY;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..=500 {
            let i = i as f64;
            let an = -i * (i - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < TINY {
                d = TINY;
            }
            c = b + an / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < EPS {
                break;
            }
        }
        front * h
    }
}

/// Standard normal CDF `Φ(z)`.
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * erfc(-z / std::f64::consts::SQRT_2)
}

/// Standard normal upper tail `1 − Φ(z)`, accurate far into the tail.
fn normal_sf(z: f64) -> f64 {
    0.5 * erfc(z / std::f64::consts::SQRT_2)
}

fn normal_pdf(z: f64) -> f64 {
    (-0.5 * z * z - LN_SQRT_2PI).exp()
}

/// Acklam's rational approximation of `Φ⁻¹` (relative error about 1e-9), refined afterwards.
fn normal_quantile_rough(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] =
        [7.784_695_709_041_462e-3, 3.224_671_290_700_398e-1, 2.445_134_137_142_996, 3.754_408_661_907_416];
    const P_LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < P_LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p <= 1.0 - P_LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -tail((-2.0 * (-p).ln_1p()).sqrt())
    }
}

/// Standard normal quantile `Φ⁻¹(p)`; `p = 0` and `p = 1` give `∓∞`.
pub fn normal_quantile(p: f64) -> Result<f64, StatsError> {
    check_probability(p)?;
    Ok(normal_quantile_unchecked(p))
}

fn normal_quantile_unchecked(p: f64) -> f64 {
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    if p > 0.5 {
        return -normal_quantile_unchecked(1.0 - p);
    }
    // Halley steps on the lower tail (p ≤ ½, so z ≤ 0 and Φ(z) = sf(−z) keeps its digits).
    let mut z = normal_quantile_rough(p);
    for _ in 0..3 {
        let e = normal_sf(-z) - p;
        let u = e / normal_pdf(z);
        let step = u / (1.0 + 0.5 * z * u);
        z -= step;
        if step.abs() <= 1e-16 * z.abs().max(1e-300) {
            break;
        }
    }
    z
}

fn check_probability(p: f64) -> Result<(), StatsError> {
    if (0.0..=1.0).contains(&p) { Ok(()) } else { Err(StatsError::InvalidProbability(p)) }
}

fn check_df(df: f64) -> Result<(), StatsError> {
    // `df > 0` is false for NaN.
    if df > 0.0 { Ok(()) } else { Err(StatsError::InvalidDegreesOfFreedom(df)) }
}

/// Upper tail `P(T > u)` of Student's t for `u ≥ 0`.
fn t_sf_nonneg(u: f64, df: f64) -> f64 {
    if use_expansion(u * u, df) {
        return normal_sf(cornish_fisher_inverse(u, df));
    }
    if u == f64::INFINITY {
        return 0.0;
    }
    // x = df/(df+u²) and y = u²/(df+u²), each from a ratio ≤ 1 so neither overflows.
    let u2 = u * u;
    let (x, y) = if u2 > df {
        let r = df / u / u;
        (r / (1.0 + r), 1.0 / (1.0 + r))
    } else {
        let r = u2 / df;
        (1.0 / (1.0 + r), r / (1.0 + r))
    };
    0.5 * inc_beta_xy(x, y, 0.5 * df, 0.5)
}

fn t_pdf(t: f64, df: f64) -> f64 {
    if df == f64::INFINITY {
        return normal_pdf(t);
    }
    (-ln_beta(0.5 * df, 0.5) - 0.5 * df.ln() - 0.5 * (df + 1.0) * (t * t / df).ln_1p()).exp()
}

/// CDF of Student's t with `df > 0` degrees of freedom (real; `∞` is the normal).
pub fn student_t_cdf(t: f64, df: f64) -> Result<f64, StatsError> {
    check_df(df)?;
    if t.is_nan() {
        return Err(StatsError::InvalidArgument { name: "t", value: t });
    }
    Ok(if t < 0.0 { t_sf_nonneg(-t, df) } else { 1.0 - t_sf_nonneg(t, df) })
}

/// Two-sided tail probability `P(|T| ≥ |t|)` of Student's t, accurate for tiny values.
pub fn student_t_two_sided_p(t: f64, df: f64) -> Result<f64, StatsError> {
    check_df(df)?;
    if t.is_nan() {
        return Err(StatsError::InvalidArgument { name: "t", value: t });
    }
    Ok((2.0 * t_sf_nonneg(t.abs(), df)).min(1.0))
}

/// Quantile of Student's t: the `t` with `P(T ≤ t) = p`, for `df > 0` (real; `∞` allowed).
///
/// Closed forms for `df = 1, 2`; a Cornish–Fisher expansion for very large `df`; otherwise a
/// safeguarded Newton iteration on the log of the tail, to full double precision.
pub fn student_t_quantile(p: f64, df: f64) -> Result<f64, StatsError> {
    check_probability(p)?;
    check_df(df)?;
    if p == 0.0 {
        return Ok(f64::NEG_INFINITY);
    }
    if p == 1.0 {
        return Ok(f64::INFINITY);
    }
    if p == 0.5 {
        return Ok(0.0);
    }
    // Solve for the magnitude u ≥ 0 with upper tail q = min(p, 1 − p).
    let (q, sign) = if p < 0.5 { (p, -1.0) } else { (1.0 - p, 1.0) };
    Ok(sign * t_upper_quantile(q, df))
}

/// The `u > 0` with `P(T > u) = q`, `0 < q < ½`.
fn t_upper_quantile(q: f64, df: f64) -> f64 {
    if df == 1.0 {
        // Cauchy.
        return 1.0 / (std::f64::consts::PI * q).tan();
    }
    if df == 2.0 {
        let a = 4.0 * q * (1.0 - q);
        return (1.0 - 2.0 * q) * (2.0 / a).sqrt();
    }
    let z = -normal_quantile_unchecked(q);
    let cf = cornish_fisher(z, df);
    if use_expansion(z * z, df) {
        return cf;
    }
    // Bracket [lo, hi] with sf(lo) > q > sf(hi).
    let mut lo = 0.0;
    let mut hi = if cf.is_finite() && cf > 0.0 { cf } else { 1.0 };
    let mut guard = 0;
    while t_sf_nonneg(hi, df) > q && guard < 2000 {
        lo = hi;
        hi *= 2.0;
        guard += 1;
    }
    let ln_q = q.ln();
    let mut u = if cf > lo && cf < hi { cf } else { 0.5 * (lo + hi) };
    for _ in 0..200 {
        let s = t_sf_nonneg(u, df);
        if s > q {
            lo = u;
        } else {
            hi = u;
        }
        // g(u) = ln sf(u) − ln q, g'(u) = −pdf(u)/sf(u).
        let g = s.ln() - ln_q;
        let dg = -t_pdf(u, df) / s;
        let mut next = u - g / dg;
        if !(next > lo && next < hi && next.is_finite()) {
            next = 0.5 * (lo + hi);
        }
        let done = (next - u).abs() <= 4.0 * f64::EPSILON * u.abs();
        u = next;
        if done {
            break;
        }
    }
    u
}

/// Whether `(t² or z², df)` lies where the Cornish–Fisher expansion is exact to double precision.
fn use_expansion(square: f64, df: f64) -> bool {
    df >= EXPANSION_MIN_DF && square <= EXPANSION_RATIO * df
}

/// Cornish–Fisher expansion of the t quantile around the normal one (Abramowitz & Stegun 26.7.5).
fn cornish_fisher(z: f64, df: f64) -> f64 {
    cornish_fisher_with_slope(z, df).0
}

/// The expansion and its derivative in `z`.
fn cornish_fisher_with_slope(z: f64, df: f64) -> (f64, f64) {
    let z2 = z * z;
    let g1 = (z2 + 1.0) * z / 4.0;
    let g2 = ((5.0 * z2 + 16.0) * z2 + 3.0) * z / 96.0;
    let g3 = (((3.0 * z2 + 19.0) * z2 + 17.0) * z2 - 15.0) * z / 384.0;
    let g4 = ((((79.0 * z2 + 776.0) * z2 + 1482.0) * z2 - 1920.0) * z2 - 945.0) * z / 92160.0;
    let d1 = (3.0 * z2 + 1.0) / 4.0;
    let d2 = ((25.0 * z2 + 48.0) * z2 + 3.0) / 96.0;
    let d3 = (((21.0 * z2 + 95.0) * z2 + 51.0) * z2 - 15.0) / 384.0;
    let d4 = ((((711.0 * z2 + 5432.0) * z2 + 7410.0) * z2 - 5760.0) * z2 - 945.0) / 92160.0;
    let r = 1.0 / df;
    (z + r * (g1 + r * (g2 + r * (g3 + r * g4))), 1.0 + r * (d1 + r * (d2 + r * (d3 + r * d4))))
}

/// The normal deviate `z` whose Cornish–Fisher t quantile is `t` (Newton; the slope is ≈ 1).
fn cornish_fisher_inverse(t: f64, df: f64) -> f64 {
    let mut z = t;
    for _ in 0..50 {
        let (v, slope) = cornish_fisher_with_slope(z, df);
        let step = (v - t) / slope;
        z -= step;
        if step.abs() <= f64::EPSILON * z.abs() {
            break;
        }
    }
    z
}

#[cfg(test)]
// Reference values keep the digits they were computed with.
#[allow(clippy::excessive_precision)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs().max(1e-300)
    }

    /// Reference values computed with 50-digit arithmetic (mpmath 1.3: `betainc`, bisection).
    const T_QUANTILES: [(f64, f64, f64); 19] = [
        (0.975, 1.0, 12.706204736174693314),
        (0.975, 2.0, 4.3026527297494617894),
        (0.975, 3.0, 3.1824463052837084359),
        (0.975, 4.0, 2.7764451051977934898),
        (0.975, 9.0, 2.2621571627982049992),
        (0.975, 29.0, 2.0452296421327038745),
        (0.975, 499.0, 1.9647293909876886894),
        (0.975, 0.5, 164.5576734804882408),
        (0.975, 2.5, 3.5746548420036817607),
        (0.975, 17.776, 2.1028213103802212335),
        (0.975, 1e5, 1.9599877075346092587),
        (0.975, 1e6, 1.9599663568141066553),
        (0.975, 5e7, 1.9599640319854795906),
        (1e-10, 3.0, -2225.7692846830931927),
        (1e-10, 30.0, -9.377489780407143181),
        (0.9999, 7.0, 7.063432828157638827),
        (0.3, 5.0, -0.55942964446936078524),
        (0.6, 0.2, 0.65836297330764949955),
        (1e-300, 50.0, -6675289.0629439365206),
    ];

    const T_CDFS: [(f64, f64, f64); 9] = [
        (2.0, 5.0, 0.94903026058507082188),
        (-3.5, 12.3, 0.0021152676170170460022),
        (40.0, 3.0, 0.99998280965960542074),
        (1.5, 1e6, 0.93319264088160361538),
        (0.3, 0.7, 0.58538240681433246679),
        (-1e5, 1.0, 3.18309886173180342e-6),
        (8.0, 200.0, 0.999999999999950604),
        (1.5, 2e7, 0.9331927908386635266),
        (-0.05, 3e8, 0.48006119417827087162),
    ];

    #[test]
    fn t_quantile_matches_high_precision() {
        for (p, df, want) in T_QUANTILES {
            let got = student_t_quantile(p, df).unwrap();
            assert!(close(got, want, 1e-12), "p={p} df={df}: {got} vs {want}");
        }
    }

    #[test]
    fn t_cdf_matches_high_precision() {
        for (t, df, want) in T_CDFS {
            let got = student_t_cdf(t, df).unwrap();
            assert!(close(got, want, 1e-12), "t={t} df={df}: {got} vs {want}");
        }
    }

    #[test]
    fn t_two_sided_tiny_tails() {
        for (t, df, want) in [
            (12.0, 10.0, 2.9214088247699870879e-7),
            (-12.0, 10.0, 2.9214088247699870879e-7),
            (30.0, 100.0, 8.3803325586882921694e-52),
        ] {
            let got = student_t_two_sided_p(t, df).unwrap();
            assert!(close(got, want, 1e-11), "t={t} df={df}: {got} vs {want}");
        }
        assert_eq!(student_t_two_sided_p(0.0, 4.0).unwrap(), 1.0);
    }

    #[test]
    fn t_quantile_inverts_cdf() {
        for df in [0.3, 1.0, 1.7, 2.0, 3.0, 6.5, 40.0, 1e4, 1e8, f64::INFINITY] {
            for p in [1e-8, 0.001, 0.05, 0.2, 0.49, 0.51, 0.8, 0.975, 0.999] {
                let t = student_t_quantile(p, df).unwrap();
                let back = student_t_cdf(t, df).unwrap();
                assert!(close(back, p, 1e-11), "df={df} p={p}: t={t} cdf={back}");
            }
        }
    }

    #[test]
    fn t_quantile_symmetric_and_edges() {
        for df in [1.0, 3.0, 12.5] {
            let a = student_t_quantile(0.1, df).unwrap();
            let b = student_t_quantile(0.9, df).unwrap();
            assert!(close(-a, b, 1e-14));
        }
        assert_eq!(student_t_quantile(0.5, 3.0).unwrap(), 0.0);
        assert_eq!(student_t_quantile(0.0, 3.0).unwrap(), f64::NEG_INFINITY);
        assert_eq!(student_t_quantile(1.0, 3.0).unwrap(), f64::INFINITY);
        assert!(student_t_quantile(1.5, 3.0).is_err());
        assert!(student_t_quantile(f64::NAN, 3.0).is_err());
        assert!(student_t_quantile(0.9, 0.0).is_err());
        assert!(student_t_quantile(0.9, f64::NAN).is_err());
        assert!(student_t_cdf(f64::NAN, 3.0).is_err());
        assert_eq!(student_t_cdf(f64::INFINITY, 3.0).unwrap(), 1.0);
        assert_eq!(student_t_cdf(f64::NEG_INFINITY, 3.0).unwrap(), 0.0);
    }

    #[test]
    fn incomplete_beta_matches_high_precision() {
        for (x, a, b, want) in [
            (0.3, 2.5, 4.0, 0.35219758590676721388),
            (0.9, 50.0, 0.5, 0.0012041498325598130044),
            (0.01, 0.2, 0.3, 0.25719478162208704579),
            (0.5, 1000.0, 1000.0, 0.5),
            (0.02, 3.0, 200.0, 0.77065317626139080543),
        ] {
            let got = regularized_incomplete_beta(x, a, b).unwrap();
            assert!(close(got, want, 1e-12), "I_{x}({a},{b}) = {got} vs {want}");
        }
        assert_eq!(regularized_incomplete_beta(0.0, 2.0, 3.0).unwrap(), 0.0);
        assert_eq!(regularized_incomplete_beta(1.0, 2.0, 3.0).unwrap(), 1.0);
        assert!(regularized_incomplete_beta(1.1, 2.0, 3.0).is_err());
        assert!(regularized_incomplete_beta(0.5, -1.0, 3.0).is_err());
    }

    #[test]
    fn normal_matches_high_precision() {
        for (p, want) in
            [(0.975, 1.9599639845400542355), (1e-12, -7.0344838253011319298), (0.3, -0.52440051270804078404)]
        {
            let got = normal_quantile(p).unwrap();
            assert!(close(got, want, 1e-14), "p={p}: {got} vs {want}");
        }
        // Far in the tail the CDF's condition number is about z², hence the looser tolerance.
        for (z, want, rel) in [
            (-5.0, 2.8665157187919391167e-7, 1e-14),
            (1.0, 0.84134474606854294859, 1e-15),
            (-30.0, 4.9067139271481870595e-198, 1e-12),
        ] {
            let got = normal_cdf(z);
            assert!(close(got, want, rel), "z={z}: {got} vs {want}");
        }
    }

    #[test]
    fn ln_gamma_known_values() {
        // Γ(1) = Γ(2) = 1, Γ(½) = √π, Γ(10) = 9!.
        assert!(ln_gamma(1.0).abs() < 1e-15);
        assert!(ln_gamma(2.0).abs() < 1e-15);
        assert!(close(ln_gamma(0.5), 0.5 * std::f64::consts::PI.ln(), 1e-14));
        assert!(close(ln_gamma(10.0), 362_880f64.ln(), 1e-14));
    }

    #[test]
    fn t_quantile_matches_tables() {
        // Two-sided 95 % critical values (p = 0.975), printed tables to 3 decimals.
        for (df, want) in [
            (1.0, 12.706),
            (4.0, 2.776),
            (9.0, 2.262),
            (29.0, 2.045),
            (499.0, 1.965),
            (1e9, 1.960),
            (f64::INFINITY, 1.960),
        ] {
            let got = student_t_quantile(0.975, df).unwrap();
            assert!((got - want).abs() < 5e-4, "df={df}: {got} vs {want}");
        }
    }
}
