//! Per-run seeds and a small deterministic generator.
//!
//! Every run of a batch gets its own seed from [`run_seed`]`(base_seed, run_index)`, a function of
//! those two numbers alone: a run can be replayed on its own, and results do not depend on the
//! number of threads or on the order in which runs finish.

pub use altruist_model::seeding::{GAMMA, mix64};

/// The seed of run `run_index` of a batch with seed `base_seed`.
///
/// It is output number `run_index` (from 0) of a SplitMix64 stream whose state starts at
/// `mix64(base_seed)`: `mix64(mix64(base_seed) + (run_index + 1)·GAMMA)` (wrapping). Mixing the
/// base first keeps nearby base seeds from giving shifted copies of the same stream. For a fixed
/// base seed, distinct run indices always give distinct seeds (both steps are bijections).
pub const fn run_seed(base_seed: u64, run_index: u64) -> u64 {
    mix64(mix64(base_seed).wrapping_add(run_index.wrapping_add(1).wrapping_mul(GAMMA)))
}

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny, fast, seedable generator, good enough for
/// resampling. Not cryptographic.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator whose first output is `mix64(seed + GAMMA)`.
    pub const fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GAMMA);
        mix64(self.state)
    }

    /// A uniform integer in `0..n` without bias (Lemire's multiply-and-reject); `n = 0` gives 0.
    pub fn next_below(&mut self, n: u64) -> u64 {
        if n == 0 {
            return 0;
        }
        let threshold = n.wrapping_neg() % n;
        loop {
            let m = u128::from(self.next_u64()) * u128::from(n);
            if (m as u64) >= threshold {
                return (m >> 64) as u64;
            }
        }
    }

    /// A uniform `f64` in `[0, 1)` with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn splitmix_matches_reference_stream() {
        // Reference outputs of SplitMix64 seeded with 1234567 (from the published C code).
        let mut g = SplitMix64::new(1_234_567);
        let got: Vec<u64> = (0..5).map(|_| g.next_u64()).collect();
        assert_eq!(
            got,
            [
                6_457_827_717_110_365_317,
                3_203_168_211_198_807_973,
                9_817_491_932_198_370_423,
                4_593_380_528_125_082_431,
                16_408_922_859_458_223_821,
            ]
        );
    }

    #[test]
    fn run_seed_is_stable() {
        // Pinned: a change here changes every recorded experiment.
        assert_eq!(run_seed(0, 0), PINNED[0]);
        assert_eq!(run_seed(0, 1), PINNED[1]);
        assert_eq!(run_seed(1, 0), PINNED[2]);
        assert_eq!(run_seed(42, 499), PINNED[3]);
        assert_eq!(run_seed(u64::MAX, u64::MAX), PINNED[4]);
    }

    /// Computed independently (Python, arbitrary-precision integers masked to 64 bits).
    const PINNED: [u64; 5] = [
        16_294_208_416_658_607_535,
        7_960_286_522_194_355_700,
        13_830_413_928_045_401_970,
        8_743_692_593_357_945_004,
        5_476_333_178_966_447_588,
    ];

    #[test]
    fn run_seed_is_stream_of_mixed_base() {
        let mut g = SplitMix64::new(mix64(7));
        for i in 0..10 {
            assert_eq!(run_seed(7, i), g.next_u64());
        }
    }

    #[test]
    fn run_seeds_distinct_for_nearby_inputs() {
        let mut seen = HashSet::new();
        for base in 0..64 {
            for run in 0..256 {
                assert!(seen.insert(run_seed(base, run)), "collision {base} {run}");
            }
        }
    }

    #[test]
    fn run_seed_avalanche() {
        // Flipping one input bit flips about half the output bits, on average.
        let mut total = 0u32;
        let mut count = 0u32;
        for base in 0..32u64 {
            for bit in 0..64 {
                let a = run_seed(base, 5);
                total += (a ^ run_seed(base ^ (1 << bit), 5)).count_ones();
                total += (a ^ run_seed(base, 5 ^ (1 << bit))).count_ones();
                count += 2;
            }
        }
        let mean = f64::from(total) / f64::from(count);
        assert!((mean - 32.0).abs() < 0.5, "mean flipped bits {mean}");
    }

    #[test]
    fn next_below_stays_in_range_and_is_uniform() {
        let mut g = SplitMix64::new(9);
        let mut counts = [0u32; 7];
        for _ in 0..70_000 {
            let v = g.next_below(7);
            counts[v as usize] += 1;
        }
        for c in counts {
            assert!((9_500..10_500).contains(&c), "{counts:?}");
        }
        assert_eq!(g.next_below(0), 0);
        assert_eq!(g.next_below(1), 0);
    }

    #[test]
    fn next_f64_in_unit_interval() {
        let mut g = SplitMix64::new(3);
        for _ in 0..10_000 {
            let v = g.next_f64();
            assert!((0.0..1.0).contains(&v));
        }
    }
}
