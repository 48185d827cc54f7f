//! The altruism vector (eq. 1), its multi-agent sum (eq. 2), and the one-pass reading of the
//! perceived signals that Algorithm 1 needs (lines 4, 5 and 7).

use glam::Vec2;
use serde::{Deserialize, Serialize};

use crate::signal::Signal;

/// Eq. 1: the altruism vector of robot B relative to robot A,
/// `ϑ_B/A = k · S(ΔI_A) · |I_A| / ‖AB‖² · BA`.
///
/// `to_a` is the vector from B to A (the paper's `BA`, not normalised), so the magnitude is
/// `k·|I_A| / ‖AB‖`: a rising signal (`S = +1`) pulls B toward A, a falling one pushes it away.
/// `min_distance` bounds `‖AB‖` from below so that the field stays finite.
pub fn altruism_vector(k: f32, sign_of_variation: f32, signal: f32, to_a: Vec2, min_distance: f32) -> Vec2 {
    let d2 = to_a.length_squared().max(min_distance * min_distance);
    to_a * (k * sign_of_variation * signal.abs() / d2)
}

/// Eq. 2: the multi-agent altruism vector, the sum of eq. 1 over the perceived acquaintances.
pub fn altruism_sum<'a>(k: f32, min_distance: f32, signals: impl IntoIterator<Item = &'a PerceivedSignal>) -> Vec2 {
    signals
        .into_iter()
        .fold(Vec2::ZERO, |acc, s| acc + altruism_vector(k, s.signal.sign, s.signal.intensity, s.offset, min_distance))
}

/// One neighbour's broadcast as a robot perceives it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerceivedSignal {
    /// Who emits it (used to follow the same signal across steps, line 4).
    pub source: u32,
    /// Vector from the perceiving robot B to the emitter (`Bj` in eq. 2).
    pub offset: Vec2,
    /// The emitter's `I`, `ΔI` and `S` at the current step.
    pub signal: Signal,
}

/// The perceived signals, read in one pass without storing them: what Algorithm 1 needs of them.
///
/// Fold every perceived signal in with [`SignalSummary::add`]; the result does not depend on the
/// order of the signals (ties for the strongest go to the lowest `source`, or, in a summary made
/// with [`SignalSummary::with_random_ties`], to the emitter of lowest seeded key; the repulsion sum
/// is order-dependent only in its last bits, so callers that need bit-identical results feed the
/// signals in a fixed order).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SignalSummary {
    /// Line 5: the signal with the largest `|I|`.
    pub strongest: Option<PerceivedSignal>,
    /// Line 5 for a robot that is itself calling: the repulsive signal with the largest `|I|`.
    pub strongest_repulsive: Option<PerceivedSignal>,
    /// Line 4: the signal of the robot currently followed, if it is still perceived.
    pub followed: Option<PerceivedSignal>,
    /// Line 7: `V_alt = Σ_R ϑ`, eq. 2 over the repulsive signals (`S(ΔI) < 0`) only.
    pub repulsion: Vec2,
    /// How many signals were perceived.
    pub count: u32,
    /// Ties between equally strong signals: `None`, the lowest `source`; `Some(salt)`, the lowest
    /// [`tie_key`]`(salt, source)`, a seeded random order of the emitters.
    pub tie_salt: Option<u64>,
}

/// The key that orders emitters for a random tie break: a fixed bijective mix (SplitMix64's
/// finaliser) of `salt` and `source`, so that every salt gives a different pseudo-random order.
pub fn tie_key(salt: u64, source: u32) -> u64 {
    crate::seeding::mix64(salt ^ (source as u64).wrapping_mul(crate::seeding::GAMMA))
}

impl SignalSummary {
    /// The summary of a robot that perceives no signal (and draws no tie salt): the default.
    pub const EMPTY: SignalSummary = SignalSummary {
        strongest: None,
        strongest_repulsive: None,
        followed: None,
        repulsion: Vec2::ZERO,
        count: 0,
        tie_salt: None,
    };

    /// An empty summary that breaks ties between equally strong signals at random: `salt` is drawn
    /// by the perceiver from the generator it is given (line 5's reading, `model.ties = "random"`).
    pub fn with_random_ties(salt: u64) -> SignalSummary {
        SignalSummary { tie_salt: Some(salt), ..SignalSummary::default() }
    }

    /// Folds in one perceived signal. `followed_source` is the robot whose signal the perceiver
    /// follows (line 4), if any.
    #[inline]
    pub fn add(&mut self, s: PerceivedSignal, followed_source: Option<u32>, k: f32, min_distance: f32) {
        self.count += 1;
        if stronger(&s, self.strongest.as_ref(), self.tie_salt) {
            self.strongest = Some(s);
        }
        if s.signal.is_repulsive() && stronger(&s, self.strongest_repulsive.as_ref(), self.tie_salt) {
            self.strongest_repulsive = Some(s);
        }
        if followed_source == Some(s.source) {
            self.followed = Some(s);
        }
        if s.signal.is_repulsive() {
            self.repulsion += altruism_vector(k, s.signal.sign, s.signal.intensity, s.offset, min_distance);
        }
    }
}

/// Whether `s` beats `best` for line 5: larger `|I|`; ties to the lower source, or to the lower
/// [`tie_key`] when a salt is given.
#[inline]
fn stronger(s: &PerceivedSignal, best: Option<&PerceivedSignal>, salt: Option<u64>) -> bool {
    match best {
        None => true,
        Some(best) => {
            let (a, b) = (s.signal.intensity.abs(), best.signal.intensity.abs());
            // The tie break only on a tie (its keys are two hashes).
            a > b
                || (a == b
                    && match salt {
                        None => s.source < best.source,
                        Some(salt) => (tie_key(salt, s.source), s.source) < (tie_key(salt, best.source), best.source),
                    })
        }
    }
}

#[cfg(test)]
mod tests {
    use std::vec::Vec;

    use super::*;

    #[test]
    fn the_empty_summary_is_the_default_one() {
        // Two spellings (a constant for the step, a derived `Default` that compiles to zeroing).
        assert_eq!(SignalSummary::EMPTY, SignalSummary::default());
    }

    fn sig(source: u32, offset: Vec2, intensity: f32, sign: f32) -> PerceivedSignal {
        PerceivedSignal { source, offset, signal: Signal { intensity, variation: sign * 0.1, sign } }
    }

    #[test]
    fn eq1_magnitude_and_direction_by_hand() {
        // k = 2, S = +1, |I| = 0.5, BA = (3, 4): ‖BA‖² = 25, factor 2·0.5/25 = 0.04,
        // ϑ = (0.12, 0.16), magnitude k|I|/‖BA‖ = 1/5 = 0.2, pointing toward A.
        let v = altruism_vector(2.0, 1.0, 0.5, Vec2::new(3.0, 4.0), 0.5);
        assert!((v - Vec2::new(0.12, 0.16)).length() < 1e-6);
        assert!((v.length() - 0.2).abs() < 1e-6);
        // A falling signal pushes away, and the sign of I itself does not matter (|I|).
        let w = altruism_vector(2.0, -1.0, -0.5, Vec2::new(3.0, 4.0), 0.5);
        assert!((w + v).length() < 1e-6);
        // S = 0 (no variation yet): no force.
        assert_eq!(altruism_vector(2.0, 0.0, 0.9, Vec2::X, 0.5), Vec2::ZERO);
    }

    #[test]
    fn eq1_is_bounded_at_contact() {
        // ‖BA‖ = 0.1 < min 0.5: factor k|I|/0.25, so |ϑ| = 1·1·0.1/0.25 = 0.4.
        let v = altruism_vector(1.0, 1.0, 1.0, Vec2::new(0.1, 0.0), 0.5);
        assert!((v.x - 0.4).abs() < 1e-6);
        assert_eq!(altruism_vector(1.0, 1.0, 1.0, Vec2::ZERO, 0.5), Vec2::ZERO);
    }

    #[test]
    fn eq2_is_the_sum_of_eq1() {
        let a = sig(1, Vec2::new(2.0, 0.0), 0.8, 1.0); // 1·0.8/4·(2,0) = (0.4, 0)
        let b = sig(2, Vec2::new(0.0, -1.0), 0.5, -1.0); // −1·0.5/1·(0,−1) = (0, 0.5)
        let v = altruism_sum(1.0, 0.5, [&a, &b]);
        assert!((v - Vec2::new(0.4, 0.5)).length() < 1e-6);
    }

    #[test]
    fn summary_keeps_strongest_followed_and_repulsion_only() {
        let mut s = SignalSummary::default();
        let attract = sig(7, Vec2::new(2.0, 0.0), 0.9, 1.0);
        let repel = sig(3, Vec2::new(0.0, 1.0), -0.5, -1.0);
        s.add(attract, Some(3), 1.0, 0.5);
        s.add(repel, Some(3), 1.0, 0.5);
        assert_eq!(s.count, 2);
        assert_eq!(s.strongest.map(|x| x.source), Some(7));
        assert_eq!(s.strongest_repulsive.map(|x| x.source), Some(3));
        assert_eq!(s.followed.map(|x| x.source), Some(3));
        // Only the repulsive one: −1·0.5/1·(0,1) = (0, −0.5).
        assert!((s.repulsion - Vec2::new(0.0, -0.5)).length() < 1e-6);
    }

    #[test]
    fn strongest_tie_goes_to_lowest_source_whatever_the_order() {
        let a = sig(5, Vec2::X, 0.5, 1.0);
        let b = sig(2, Vec2::Y, -0.5, -1.0);
        let mut s1 = SignalSummary::default();
        s1.add(a, None, 1.0, 0.5);
        s1.add(b, None, 1.0, 0.5);
        let mut s2 = SignalSummary::default();
        s2.add(b, None, 1.0, 0.5);
        s2.add(a, None, 1.0, 0.5);
        assert_eq!(s1.strongest.map(|x| x.source), Some(2));
        assert_eq!(s2.strongest.map(|x| x.source), Some(2));
    }

    #[test]
    fn random_ties_follow_the_seeded_key_whatever_the_order() {
        // Three signals of equal |I| = 0.5: the winner is the emitter of lowest tie_key(salt, ·),
        // whatever the order they come in, and different salts pick different emitters.
        let sigs = [sig(5, Vec2::X, 0.5, 1.0), sig(2, Vec2::Y, -0.5, -1.0), sig(9, -Vec2::X, 0.5, 1.0)];
        let mut winners = Vec::new();
        for salt in 0..64u64 {
            let expected = [5u32, 2, 9].into_iter().min_by_key(|&id| tie_key(salt, id)).unwrap();
            for order in [[0, 1, 2], [2, 1, 0], [1, 2, 0]] {
                let mut s = SignalSummary::with_random_ties(salt);
                for i in order {
                    s.add(sigs[i], None, 1.0, 0.5);
                }
                assert_eq!(s.strongest.map(|x| x.source), Some(expected), "salt {salt}");
                // The only repulsive one is the strongest repulsive, tie or not.
                assert_eq!(s.strongest_repulsive.map(|x| x.source), Some(2));
            }
            winners.push(expected);
        }
        // Each of the three wins for some salt (a tie is not always settled the same way), and a
        // stronger signal still beats every tie.
        for id in [5, 2, 9] {
            assert!(winners.contains(&id), "{id} never wins: {winners:?}");
        }
        let mut s = SignalSummary::with_random_ties(7);
        for x in sigs.iter().chain([&sig(11, Vec2::Y, 0.51, 1.0)]) {
            s.add(*x, None, 1.0, 0.5);
        }
        assert_eq!(s.strongest.map(|x| x.source), Some(11));
    }

    #[test]
    fn tie_key_is_splitmix64_of_salt_and_source() {
        // SplitMix64's finaliser of 0 is 0; of salt ^ source·golden for salt = 0, source = 1 it is
        // the first output of SplitMix64 seeded with 0, 0xE220A8397B1DCDAF.
        assert_eq!(tie_key(0, 0), 0);
        assert_eq!(tie_key(0, 1), 0xE220_A839_7B1D_CDAF);
    }
}
