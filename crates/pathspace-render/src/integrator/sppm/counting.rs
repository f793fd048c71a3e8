//! A stable counting sort (Knuth, TAOCP vol. 3 §5.2, distribution counting) run in parallel:
//! the items, which come in sources (the photon chunks, the points' parts), are first
//! distributed by key range, source by source in parallel (an MSD radix pass); then each key
//! range counts and places its own items, in source order, into its own share of the output.
//! Every item is read a fixed number of times whatever the number of ranges, and the result
//! is the serial sort's whatever the number of threads. The hash grid sorts its entries by
//! bucket with it, the photon pass its landings by space key.

use rayon::prelude::*;
use std::ops::Range;

/// Keys `0..keys` split into ranges of a power-of-two width, about one per thread (at most 64).
pub struct KeyRanges {
    keys: usize,
    /// log2 of a range's width.
    shift: u32,
    ranges: usize,
}

/// Storage a sort reuses from call to call: each source's (key, item index) pairs, one list
/// per key range.
#[derive(Default)]
pub struct SortScratch {
    lists: Vec<Vec<Vec<(u32, u32)>>>,
}

/// The items' distribution over the key ranges, from [`KeyRanges::plan`].
pub struct Plan<'a> {
    scratch: &'a SortScratch,
    /// Each source's keys.
    keys: Vec<&'a [u32]>,
    /// Each range's slots in the sorted order.
    pub slots: Vec<Range<usize>>,
    /// Number of items.
    pub total: usize,
}

impl Plan<'_> {
    /// Call `f(key, index)` for each of range `r`'s items in source `s`, in order.
    #[inline]
    fn for_each(&self, r: usize, s: usize, mut f: impl FnMut(u32, usize)) {
        if self.slots.len() > 1 {
            for &(k, i) in &self.scratch.lists[s][r] {
                f(k, i as usize);
            }
        } else {
            for (i, &k) in self.keys[s].iter().enumerate() {
                f(k, i);
            }
        }
    }
}

impl KeyRanges {
    /// Ranges over `keys` keys, one per thread of the current pool.
    pub fn new(keys: usize) -> Self {
        Self::with_ranges(keys, rayon::current_num_threads())
    }

    /// Ranges over `keys` keys, about `ranges` of them.
    pub fn with_ranges(keys: usize, ranges: usize) -> Self {
        let width = keys
            .div_ceil(ranges.clamp(1, 64))
            .max(1)
            .next_power_of_two();
        Self {
            keys,
            shift: width.trailing_zeros(),
            ranges: keys.div_ceil(width).max(1),
        }
    }

    fn range(&self, r: usize) -> Range<usize> {
        (r << self.shift).min(self.keys)..((r + 1) << self.shift).min(self.keys)
    }

    /// Distribute items over the key ranges, in `scratch`: `keys[s][i]` (< the sort's `keys`)
    /// is the key of item `i` of source `s`.
    pub fn plan<'a>(&self, scratch: &'a mut SortScratch, keys: Vec<&'a [u32]>) -> Plan<'a> {
        let (n_ranges, shift) = (self.ranges, self.shift);
        scratch.lists.resize_with(keys.len(), Vec::new);
        // With one range every source is already in order: nothing to distribute.
        if n_ranges > 1 {
            (scratch.lists.par_iter_mut().zip(&keys)).for_each(|(lists, &keys)| {
                lists.resize_with(n_ranges, Vec::new);
                lists.iter_mut().for_each(Vec::clear);
                for (i, &k) in keys.iter().enumerate() {
                    lists[(k >> shift) as usize].push((k, i as u32));
                }
            });
        }
        let mut slots = Vec::with_capacity(n_ranges);
        let mut total = 0;
        for r in 0..n_ranges {
            let count: usize = if n_ranges > 1 {
                scratch.lists.iter().map(|l| l[r].len()).sum()
            } else {
                keys.iter().map(|k| k.len()).sum()
            };
            slots.push(total..total + count);
            total += count;
        }
        Plan {
            scratch,
            keys,
            slots,
            total,
        }
    }

    /// Fill `starts` (made `keys + 1` long) with the slot where each key's items begin in the
    /// sorted order (the number of items at the end), and write every item, in order, at the
    /// next slot of its key: `write(part, slot, (s, i))`, where `parts[r]` is the output's
    /// share `plan.slots[r]` and `slot` counts from that share's first.
    pub fn place<P: Send>(
        &self,
        plan: &Plan,
        starts: &mut Vec<u32>,
        parts: Vec<P>,
        write: impl Fn(&mut P, usize, (usize, usize)) + Sync,
    ) {
        starts.clear();
        starts.resize(self.keys + 1, 0);
        starts[self.keys] = plan.total as u32;
        let slots: Vec<Range<usize>> = (0..self.ranges).map(|r| self.range(r)).collect();
        let key_parts = split_mut(&mut starts[..self.keys], &slots);
        let sources = plan.keys.len();
        (parts.into_par_iter().zip(key_parts)).enumerate().for_each(
            |(r, (mut part, range_starts))| {
                let first = self.range(r).start;
                let base = plan.slots[r].start as u32;
                for s in 0..sources {
                    plan.for_each(r, s, |k, _| range_starts[k as usize - first] += 1);
                }
                // Counts → exclusive prefix sums from the range's first slot.
                let mut sum = base;
                for c in range_starts.iter_mut() {
                    (*c, sum) = (sum, sum + *c);
                }
                let mut cursor: Vec<u32> = range_starts.iter().map(|&c| c - base).collect();
                for s in 0..sources {
                    plan.for_each(r, s, |k, i| {
                        let slot = &mut cursor[k as usize - first];
                        write(&mut part, *slot as usize, (s, i));
                        *slot += 1;
                    });
                }
            },
        );
    }
}

/// `out` split into the parts `slots` give (consecutive ranges from its start).
pub fn split_mut<'a, T>(mut out: &'a mut [T], slots: &[Range<usize>]) -> Vec<&'a mut [T]> {
    slots
        .iter()
        .map(|s| {
            let (part, tail) = std::mem::take(&mut out).split_at_mut(s.len());
            out = tail;
            part
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::{KeyRanges, SortScratch, split_mut};
    use pathspace_math::Pcg32;

    /// Whatever the number of ranges, the sort is the serial stable sort by key, and `starts`
    /// holds where each key's items begin.
    #[test]
    fn the_sort_is_the_serial_stable_sort_for_any_number_of_ranges() {
        let mut rng = Pcg32::new(3, 7);
        // Uneven sources, one empty; keys crowding a few values and spread over the rest.
        let sources: Vec<Vec<u32>> = [500, 0, 37, 1200, 3]
            .iter()
            .map(|&n| {
                (0..n)
                    .map(|_| match rng.next_u32() % 3 {
                        0 => 7,
                        _ => rng.next_u32() % 1000,
                    })
                    .collect()
            })
            .collect();
        let mut expected: Vec<(u32, usize, usize)> = (sources.iter().enumerate())
            .flat_map(|(s, keys)| keys.iter().enumerate().map(move |(i, &k)| (k, s, i)))
            .collect();
        expected.sort_by_key(|&(k, _, _)| k);
        let mut scratch = SortScratch::default();
        for ranges in [1, 2, 3, 7, 16, 64, 1000] {
            let sort = KeyRanges::with_ranges(1000, ranges);
            let plan = sort.plan(&mut scratch, sources.iter().map(|k| &k[..]).collect());
            assert_eq!(plan.total, expected.len());
            let mut out = vec![(u32::MAX, 0, 0); plan.total];
            let mut starts = vec![];
            let parts = split_mut(&mut out, &plan.slots);
            sort.place(&plan, &mut starts, parts, |part, slot, (s, i)| {
                part[slot] = (sources[s][i], s, i);
            });
            assert_eq!(out, expected, "{ranges} ranges");
            assert_eq!(starts.len(), 1001);
            for (k, &start) in starts[..1000].iter().enumerate() {
                let first = expected.partition_point(|e| e.0 < k as u32);
                assert_eq!(start as usize, first, "key {k}, {ranges} ranges");
            }
            assert_eq!(starts[1000] as usize, expected.len());
        }
    }
}
