//! Sums that do not depend on the order of their terms: each term is rounded once to a fixed point
//! of 2⁻³² and the integers are added, so any memory order, thread split or re-sort of the robots
//! gives the same total to the bit.

/// An order-independent sum of `f32` terms; each is clamped to ±2²⁶ and rounded toward zero to a
/// multiple of 2⁻³² (an error below 2.4·10⁻¹⁰ per term). The integer additions wrap, so they stay
/// associative and commutative, and the total is exact whenever its magnitude is below 2³¹.
///
/// A 64-bit accumulator: converting an `f64` to `i64` is one instruction, to `i128` a library call
/// (about 20 instructions a term, a tenth of the extractor's metrics pass at 10,000 robots).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ExactSum(i64);

const SCALE: f64 = 4_294_967_296.0; // 2^32
const LIMIT: f64 = 67_108_864.0; // 2^26

impl ExactSum {
    /// Adds one term (NaN counts as 0).
    #[inline]
    pub fn add(&mut self, x: f32) {
        let x = (x as f64).clamp(-LIMIT, LIMIT);
        // NaN survives the clamp; `as` turns it into 0.
        self.0 = self.0.wrapping_add((x * SCALE) as i64);
    }

    /// Adds another partial sum.
    #[inline]
    pub fn merge(&mut self, other: ExactSum) {
        self.0 = self.0.wrapping_add(other.0);
    }

    /// The total.
    pub fn value(self) -> f64 {
        self.0 as f64 / SCALE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_order_of_the_terms_does_not_matter() {
        let terms = [1.0e-7f32, 0.3, -0.7, 1.0, 3.0e-9, -1.0, 0.25, 0.1];
        let mut forward = ExactSum::default();
        terms.iter().for_each(|&t| forward.add(t));
        let mut backward = ExactSum::default();
        terms.iter().rev().for_each(|&t| backward.add(t));
        assert_eq!(forward, backward);
        // By hand: the terms add to 0.150000103 (up to f32 rounding of each term).
        let naive: f64 = terms.iter().map(|&t| t as f64).sum();
        assert!((forward.value() - naive).abs() < 8.0 * 2.4e-10);
    }

    #[test]
    fn nan_counts_as_zero_and_partial_sums_merge() {
        let mut a = ExactSum::default();
        a.add(f32::NAN);
        a.add(0.5);
        let mut b = ExactSum::default();
        b.add(0.25);
        a.merge(b);
        assert_eq!(a.value(), 0.75);
    }

    #[test]
    fn large_terms_are_clamped_and_sums_past_the_range_wrap_back() {
        let mut big = ExactSum::default();
        big.add(1.0e9);
        assert_eq!(big.value(), 67_108_864.0);
        // Intermediate totals beyond 2³¹ wrap, and come back once the total is in range again.
        let mut s = ExactSum::default();
        for _ in 0..64 {
            s.add(6.0e7);
        }
        for _ in 0..64 {
            s.add(-6.0e7);
        }
        s.add(0.5);
        assert_eq!(s.value(), 0.5);
        // A term is rounded toward zero at 2⁻³².
        let mut tiny = ExactSum::default();
        tiny.add(3.0 * 2f32.powi(-34));
        assert_eq!(tiny.value(), 0.0);
    }
}
