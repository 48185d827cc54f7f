//! Sums that do not depend on the order of their terms: each term is rounded once to a fixed point
//! of 2⁻⁶⁴ and the integers are added, so any memory order, thread split or re-sort of the robots
//! gives the same total to the bit.

/// An order-independent sum of `f32` terms whose magnitudes stay below 2³⁰ each; each is rounded
/// toward zero to a multiple of 2⁻⁶⁴ (an error below 10⁻¹⁹ per term).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ExactSum(i128);

const SCALE: f64 = 18_446_744_073_709_551_616.0; // 2^64

impl ExactSum {
    /// Adds one term (NaN counts as 0; magnitudes are clamped to 2³⁰).
    #[inline]
    pub fn add(&mut self, x: f32) {
        let x = (x as f64).clamp(-1.073_741_824e9, 1.073_741_824e9);
        self.0 += (x * SCALE) as i128;
    }

    /// Adds another partial sum.
    #[inline]
    pub fn merge(&mut self, other: ExactSum) {
        self.0 += other.0;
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
        assert!((forward.value() - naive).abs() < 1e-15);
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
}
