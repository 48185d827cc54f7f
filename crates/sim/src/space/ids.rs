//! The two index spaces of the simulator, kept apart by type: a robot's [`RobotId`] is its name for
//! the whole run (frames, signals, generators, priorities); its [`Slot`] is where its data sits in
//! memory now, which changes whenever the robots are re-sorted into grid-cell order.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// A robot's stable id, `0..robots` in start order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct RobotId(pub u32);

/// The memory slot of a robot's data in the simulator's columns (private to the step's layout).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Slot(pub u32);

impl RobotId {
    /// As an index into by-id arrays.
    #[inline]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl Slot {
    /// As an index into the columns.
    #[inline]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl From<u32> for RobotId {
    fn from(id: u32) -> RobotId {
        RobotId(id)
    }
}

impl From<RobotId> for u32 {
    fn from(id: RobotId) -> u32 {
        id.0
    }
}

impl std::fmt::Display for RobotId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "robot {}", self.0)
    }
}

/// Items from which [`indices_where`] runs on rayon's pool (below it, one thread is faster).
pub(crate) const INDICES_PARALLEL_FROM: usize = 65_536;

/// Ranges the items are cut into when [`indices_where`] runs on rayon's pool.
const INDICES_PARTS: usize = 16;

/// `to(i)` for every index `i` of `items` that `keep`s, in ascending order, into `out` (cleared
/// first). With `parallel`, from [`INDICES_PARALLEL_FROM`] items, each of 16 ranges counts its
/// indices and then writes them at its offset of `out`: the same list, without allocating once
/// `out` has grown.
pub(crate) fn indices_where<T: Sync, O: Copy + Send>(
    items: &[T],
    keep: impl Fn(&T) -> bool + Sync,
    to: impl Fn(u32) -> O + Sync,
    parallel: bool,
    out: &mut Vec<O>,
) {
    out.clear();
    let n = items.len();
    if !parallel || n < INDICES_PARALLEL_FROM {
        // Every index written, the cursor advanced past the kept ones: no branch to mispredict.
        out.resize(n, to(0));
        let mut kept = 0;
        for (i, item) in (0..n as u32).zip(items) {
            out[kept] = to(i);
            kept += keep(item) as usize;
        }
        out.truncate(kept);
        return;
    }
    let per = n.div_ceil(INDICES_PARTS);
    let mut counts = [0usize; INDICES_PARTS];
    items.par_chunks(per).zip(&mut counts[..]).for_each(|(range, count)| {
        *count = range.iter().filter(|item| keep(item)).count();
    });
    out.resize(counts.iter().sum::<usize>(), to(0));
    let mut parts: [&mut [O]; INDICES_PARTS] = std::array::from_fn(|_| &mut [][..]);
    let mut rest = &mut out[..];
    for (part, &count) in parts.iter_mut().zip(&counts) {
        (*part, rest) = std::mem::take(&mut rest).split_at_mut(count);
    }
    items.par_chunks(per).zip(&mut parts[..]).enumerate().for_each(|(k, (range, part))| {
        let first = (k * per) as u32;
        let kept = (first..).zip(range).filter(|(_, item)| keep(item)).map(|(i, _)| to(i));
        part.iter_mut().zip(kept).for_each(|(entry, index)| *entry = index);
    });
}

/// The slots whose flag is not 0, in ascending order, into `out` (cleared first): eight flags at
/// a time on one thread, where few are set; by [`indices_where`] on rayon's pool with `parallel`
/// from [`INDICES_PARALLEL_FROM`] flags.
pub(crate) fn flagged_slots(flags: &[u8], parallel: bool, out: &mut Vec<Slot>) {
    if parallel && flags.len() >= INDICES_PARALLEL_FROM {
        indices_where(flags, |&flag| flag != 0, Slot, true, out);
        return;
    }
    out.clear();
    let mut chunks = flags.chunks_exact(8);
    let mut first = 0u32;
    let mut push_set = |chunk: &[u8], first: u32| {
        out.extend((first..).zip(chunk).filter(|(_, flag)| **flag != 0).map(|(slot, _)| Slot(slot)));
    };
    for chunk in &mut chunks {
        if chunk.iter().fold(0u8, |any, &flag| any | flag) != 0 {
            push_set(chunk, first);
        }
        first += 8;
    }
    push_set(chunks.remainder(), first);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_indices_found_in_parts_are_those_of_one_pass() {
        // Sizes around the parallel threshold, the ranges' cuts and the flags' words, with every
        // kind of pattern: none kept, all kept, the first and last only, every third.
        let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().expect("a pool");
        for n in [0, 1, 7, 8, 9, 100, INDICES_PARALLEL_FROM - 1, INDICES_PARALLEL_FROM, 70_001, 100_000] {
            let patterns: [&dyn Fn(usize) -> bool; 4] =
                [&|_| false, &|_| true, &|i| i == 0 || i + 1 == n, &|i| i % 3 == 1];
            for keep in patterns {
                let items: Vec<bool> = (0..n).map(keep).collect();
                let flags: Vec<u8> = items.iter().map(|&b| b as u8 * 3).collect();
                let expected: Vec<Slot> = (0..n as u32).filter(|&i| items[i as usize]).map(Slot).collect();
                for parallel in [false, true] {
                    let mut out = vec![Slot(7); 3];
                    pool.install(|| indices_where(&items, |&b| b, Slot, parallel, &mut out));
                    assert_eq!(out, expected, "{n} items, parallel {parallel}");
                    out.push(Slot(7));
                    pool.install(|| flagged_slots(&flags, parallel, &mut out));
                    assert_eq!(out, expected, "{n} flags, parallel {parallel}");
                }
            }
        }
    }
}
