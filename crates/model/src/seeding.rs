//! SplitMix64's mix (Steele, Lea & Flood 2014), the one home of the bijection every seed of the
//! workspace goes through: the model's random tie order, the sim's robot streams and move
//! priorities, and the experiments' run seeds.

/// SplitMix64's increment, `2⁶⁴/φ` rounded to odd.
pub const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's finaliser (Stafford's "Mix13"): a bijection of `u64` with full avalanche.
#[inline]
pub const fn mix64(z: u64) -> u64 {
    let z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    let z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One SplitMix64 step from state `z`: the generator's output for the state `z + GAMMA`.
#[inline]
pub const fn splitmix64(z: u64) -> u64 {
    mix64(z.wrapping_add(GAMMA))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_gives_the_reference_outputs() {
        // The reference generator seeded with 0 (Vigna's splitmix64.c): its first three outputs.
        let outputs = [GAMMA, GAMMA.wrapping_mul(2), GAMMA.wrapping_mul(3)].map(mix64);
        assert_eq!(outputs, [0xE220_A839_7B1D_CDAF, 0x6E78_9E6A_A1B9_65F4, 0x06C4_5D18_8009_454F]);
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
        assert_eq!(mix64(0), 0);
    }
}
