//! The step's speed paths, each equal to the robot-by-robot reference to the bit, as opt-in
//! traits: a behaviour implements one only if it has that path, and names it in
//! [`Behaviour::Fast`]: [`InLanes`] for [`Lanes`], [`InBatches`] for [`Batches`],
//! [`InBatchesAndLanes`] for both, [`Scalar`] for none.
//!
//! This room sits above `step`: the traits are written in the step's terms (a behaviour, its
//! [`Env`]), and the step reaches them only through [`FastPaths`], which it defines.

pub mod batch;

pub use crate::step::behaviour::{FastPaths, Scalar};

use altruist_model::fast::selection::TaskLanes;
use glam::Vec2;

use crate::fast::batch::SenseBatch;
use crate::seeding::StepRng;
use crate::space::neighbours::{LANES, f32x8};
use crate::space::robots::RobotState;
use crate::space::simd::{Isa, OnIsa};
use crate::step::behaviour::{BatchPass, Behaviour, Env, LaneRobots};

/// A behaviour that perceives and evaluates eight robots of consecutive slots at once; the step
/// then runs lines 1–3 of Algorithm 1 over them in SIMD lanes. Chosen by [`InLanes`].
pub trait Lanes: Behaviour {
    /// [`Behaviour::perceive`] and then the task set's `evaluate` for up to [`LANES`] robots at
    /// once, lane `l` for robot `l` of `robots`, handed to `then` (one [`TaskLanes`] per
    /// candidate, in `evaluate`'s order), whose result it returns. Each lane must get, to the
    /// bit, what those hooks give that robot, draw from `rngs[l]` what `perceive` draws, and
    /// leave `scratch[l]` as `perceive` would (it holds what `perceive` receives: the default,
    /// or what the robot sensed in its batch for [`InBatchesAndLanes`]).
    fn evaluate_lanes<R>(
        &self,
        env: &Env<'_>,
        robots: &LaneRobots<'_, Self::State>,
        rngs: &mut [StepRng; LANES],
        scratch: &mut [Self::Scratch; LANES],
        then: impl FnOnce(&[TaskLanes<f32x8>]) -> R,
    ) -> R;
}

/// A behaviour that senses its neighbours in batches: eight robots in consecutive slots of one
/// row of grid cells at a time, a SIMD lane each, every candidate neighbour read once for the
/// batch. Its robots show the lane scans a vector. Chosen by [`InBatches`]; only with
/// [`Behaviour::SENSES_NEIGHBOURS`].
pub trait Batches: Behaviour {
    /// The vector a robot shows its neighbours' lane scans (its last move, say), from its state
    /// at the end of the last step: [`CandidateLanes::shown`](batch::CandidateLanes::shown) and
    /// [`NeighbourLanes::shown`](crate::NeighbourLanes::shown) load it by lanes.
    fn shown(&self, state: &RobotState, own: &Self::State) -> Vec2;

    /// Write what robot `l` of `batch` senses into `scratch[l]`, which [`Behaviour::perceive`]
    /// then receives for it. The lanes are of the instruction set `K` the step runs on
    /// ([`crate::space::simd`]); mark the implementation and the closure it hands
    /// [`SenseBatch::for_each_candidate`] `#[inline(always)]`, so that the AVX2 path compiles them
    /// for AVX2 (a function that is not inlined runs without it: the same result, much slower).
    fn sense_batch<K: Isa>(&self, env: &Env<'_>, batch: &SenseBatch<'_, Self::State, K>, scratch: &mut [Self::Scratch]);
}

/// The lane path of a [`Lanes`] behaviour, as its [`Behaviour::Fast`].
#[derive(Clone, Copy, Debug)]
pub enum InLanes {}

impl<B: Lanes> FastPaths<B> for InLanes {
    const IN_LANES: bool = true;

    #[inline(always)]
    fn evaluate_lanes<R>(
        behaviour: &B,
        env: &Env<'_>,
        robots: &LaneRobots<'_, B::State>,
        rngs: &mut [StepRng; LANES],
        scratch: &mut [B::Scratch; LANES],
        then: impl FnOnce(&[TaskLanes<f32x8>]) -> R,
    ) -> Option<R> {
        Some(behaviour.evaluate_lanes(env, robots, rngs, scratch, then))
    }
}

/// The batch path of a [`Batches`] behaviour, as its [`Behaviour::Fast`].
#[derive(Clone, Copy, Debug)]
pub enum InBatches {}

impl<B: Batches> FastPaths<B> for InBatches {
    const IN_BATCHES: bool = {
        assert!(B::SENSES_NEIGHBOURS, "a behaviour that senses in batches must declare SENSES_NEIGHBOURS");
        true
    };

    #[inline(always)]
    fn shown(behaviour: &B, state: &RobotState, own: &B::State) -> Vec2 {
        behaviour.shown(state, own)
    }

    fn sense_batches(behaviour: &B, pass: &BatchPass<'_, B::State>, out: &mut [B::Scratch]) {
        sense_rows(behaviour, pass, 0..pass.grid.row_count(), out, 0);
    }
}

/// Both paths of a behaviour that senses in batches ([`Batches`]) and perceives and evaluates
/// in lanes ([`Lanes`]), as its [`Behaviour::Fast`]: the batches sense, then each eight robots
/// of consecutive slots perceive what their batches sensed, in lanes.
#[derive(Clone, Copy, Debug)]
pub enum InBatchesAndLanes {}

impl<B: Batches + Lanes> FastPaths<B> for InBatchesAndLanes {
    const IN_LANES: bool = true;
    const IN_BATCHES: bool = <InBatches as FastPaths<B>>::IN_BATCHES;

    #[inline(always)]
    fn shown(behaviour: &B, state: &RobotState, own: &B::State) -> Vec2 {
        <InBatches as FastPaths<B>>::shown(behaviour, state, own)
    }

    fn sense_batches(behaviour: &B, pass: &BatchPass<'_, B::State>, out: &mut [B::Scratch]) {
        <InBatches as FastPaths<B>>::sense_batches(behaviour, pass, out);
    }

    #[inline(always)]
    fn evaluate_lanes<R>(
        behaviour: &B,
        env: &Env<'_>,
        robots: &LaneRobots<'_, B::State>,
        rngs: &mut [StepRng; LANES],
        scratch: &mut [B::Scratch; LANES],
        then: impl FnOnce(&[TaskLanes<f32x8>]) -> R,
    ) -> Option<R> {
        <InLanes as FastPaths<B>>::evaluate_lanes(behaviour, env, robots, rngs, scratch, then)
    }
}

/// Slots under which a range of cells is sensed on one thread.
const BATCH_GRAIN: usize = 2048;

/// [`Batches::sense_batch`] for the robots of `rows`, eight at a time, into `out`, whose first
/// entry is slot `offset`; halves the rows on rayon's pool while they hold enough robots (no
/// allocation).
pub(crate) fn sense_rows<B: Batches>(
    behaviour: &B,
    pass: &BatchPass<'_, B::State>,
    rows: std::ops::Range<usize>,
    out: &mut [B::Scratch],
    offset: usize,
) {
    let grid = pass.grid;
    if pass.parallel && out.len() > BATCH_GRAIN && rows.len() > 1 {
        let mid = rows.start + rows.len() / 2;
        let split = grid.row_slots(mid).start;
        let (low, high) = out.split_at_mut(split - offset);
        rayon::join(
            || sense_rows(behaviour, pass, rows.start..mid, low, offset),
            || sense_rows(behaviour, pass, mid..rows.end, high, split),
        );
        return;
    }
    pass.simd.dispatch(Rows { behaviour, pass, rows, out, offset });
}

/// [`sense_rows`]' work on one thread, for [`SimdPath::dispatch`].
struct Rows<'a, 'p, B: Batches> {
    behaviour: &'a B,
    pass: &'a BatchPass<'p, B::State>,
    rows: std::ops::Range<usize>,
    out: &'a mut [B::Scratch],
    offset: usize,
}

impl<B: Batches> OnIsa for Rows<'_, '_, B> {
    type Output = ();

    #[inline(always)]
    fn run<K: Isa>(self, isa: K) {
        rows_on(isa, self.behaviour, self.pass, self.rows, self.out, self.offset);
    }
}

/// [`sense_rows`] on one thread, in lanes of `isa`: inlined into the function its dispatch
/// compiles for that instruction set.
#[inline(always)]
fn rows_on<B: Batches, K: Isa>(
    isa: K,
    behaviour: &B,
    pass: &BatchPass<'_, B::State>,
    rows: std::ops::Range<usize>,
    out: &mut [B::Scratch],
    offset: usize,
) {
    let grid = pass.grid;
    for row in rows {
        let slots = grid.row_slots(row);
        let mut first = slots.start;
        while first < slots.end {
            // Up to eight robots, within two cells' width of the first (a sparse row's robots
            // far apart would make the batch's block of candidates wide).
            let (x, reach) = (&pass.by_slot.x, 2.0 * grid.cell_size());
            let mut len = 1;
            while len < LANES && first + len < slots.end && x[first + len] - x[first] <= reach {
                len += 1;
            }
            let batch = SenseBatch::new(isa, grid, pass.robots, pass.by_slot, pass.periodic, first, len);
            behaviour.sense_batch(&pass.env, &batch, &mut out[first - offset..first - offset + len]);
            first += len;
        }
    }
}
