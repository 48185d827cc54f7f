//! The sim's seeds: SplitMix64 (its one home is the model's `seeding`), the counter-based generator of
//! a robot at a step, and the seeded move priorities. Everything that derives a seed from another
//! (robots, placement, runs of an experiment) goes through [`mix`], so the streams of a run are a
//! pure function of its seed.

use std::convert::Infallible;

use rand::{Rng, SeedableRng, TryRng};
use rand_pcg::Pcg32;

/// The generator a robot draws from, at a step ([`robot_rng`]) or at the start: PCG-32 under a
/// type of the sim's own, so that a behaviour needs no generator crate of its own. It is a `rand`
/// generator (`rand::Rng`, and `rand::RngExt` for `random_range` and the like).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StepRng(Pcg32);

impl StepRng {
    /// The generator of a seed (as `rand`'s `SeedableRng::seed_from_u64` for PCG-32).
    pub fn seed_from_u64(seed: u64) -> StepRng {
        StepRng(Pcg32::seed_from_u64(seed))
    }
}

impl TryRng for StepRng {
    type Error = Infallible;

    #[inline(always)]
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        Ok(self.0.next_u32())
    }

    #[inline(always)]
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        Ok(self.0.next_u64())
    }

    #[inline(always)]
    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        self.0.fill_bytes(dst);
        Ok(())
    }
}

/// One SplitMix64 step, the output for state `z + 2⁶⁴/φ`: the model's `splitmix64`.
pub use altruist_model::seeding::splitmix64 as mix;

/// The generator of robot `robot_id` at step `step` of a run seeded `seed`: a counter-based
/// stream, so no generator state is stored per robot and any thread may draw for any robot.
#[inline]
pub fn robot_rng(seed: u64, step: u64, robot_id: u32) -> StepRng {
    StepRng(Pcg32::new(mix(seed ^ mix(step ^ mix(robot_id as u64))), (robot_id as u64) << 1 | 1))
}

/// The priority of robot `robot_id` in the move conflicts of step `step`: a seeded hash, fair
/// across robots and steps, identical whatever the threads.
#[inline]
pub fn priority(seed: u64, step: u64, robot_id: u32) -> u64 {
    StepPriorities::new(seed, step).of(robot_id)
}

/// The move priorities of one step ([`priority`]), with the part that does not depend on the
/// robot hashed once for the step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StepPriorities(u64);

impl StepPriorities {
    /// The priorities of step `step` of a run seeded `seed`.
    #[inline]
    pub fn new(seed: u64, step: u64) -> StepPriorities {
        StepPriorities(mix(seed.wrapping_add(0xA5A5_5A5A)) ^ mix(step))
    }

    /// The priority of robot `robot_id`.
    #[inline]
    pub fn of(self, robot_id: u32) -> u64 {
        mix(self.0 ^ (robot_id as u64).wrapping_mul(0x2545_F491_4F6C_DD1D))
    }
}

/// The seed of a run-level stream named by `tag` (start headings, placement): `mix(seed ^ tag)`.
#[inline]
pub fn stream_seed(seed: u64, tag: u64) -> u64 {
    mix(seed ^ tag)
}

/// Tag of the start-state stream (initial headings).
pub const START_STREAM: u64 = 0x0053_5441_5254;
/// Tag of the placement stream (start positions).
pub const PLACEMENT_STREAM: u64 = 0x0050_4C41_4345;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mix_matches_splitmix64_reference_values() {
        // SplitMix64 from state 0: the first output is mix(0) = 0xE220A8397B1DCDAF.
        assert_eq!(mix(0), 0xE220_A839_7B1D_CDAF);
        assert_ne!(mix(1), mix(2));
    }

    #[test]
    fn step_priorities_are_the_priority_function() {
        // By hand for seed 0, step 0, robot 0: mix(mix(0xA5A55A5A) ^ mix(0) ^ 0).
        assert_eq!(priority(0, 0, 0), mix(mix(0xA5A5_5A5A) ^ mix(0)));
        let p = StepPriorities::new(7, 11);
        for robot_id in [0, 1, 5, 1_000_000, u32::MAX] {
            assert_eq!(p.of(robot_id), priority(7, 11, robot_id));
        }
        assert_ne!(p.of(1), StepPriorities::new(7, 12).of(1));
    }

    #[test]
    fn robot_streams_differ_by_robot_and_step() {
        use rand::RngExt;
        let a: u32 = robot_rng(1, 5, 3).random();
        let b: u32 = robot_rng(1, 5, 4).random();
        let c: u32 = robot_rng(1, 6, 3).random();
        assert!(a != b && a != c);
        assert_eq!(a, robot_rng(1, 5, 3).random::<u32>());
    }
}
