//! A stable counting sort (Knuth, TAOCP vol. 3 §5.2, distribution counting) run in parallel
//! over ranges of keys: each range reads every key in order and counts and places only its
//! own, so the result is the serial sort's whatever the number of ranges. The hash grid sorts
//! its entries by bucket with it, the photon pass its landings by space key.

use rayon::prelude::*;
use std::ops::Range;

/// Keys `0..keys` split into one range per thread (at most 16).
pub struct KeyRanges {
    keys: usize,
    ranges: usize,
}

impl KeyRanges {
    /// Ranges over `keys` keys.
    pub fn new(keys: usize) -> Self {
        Self {
            keys,
            ranges: rayon::current_num_threads().clamp(1, 16),
        }
    }

    fn range(&self, r: usize) -> Range<usize> {
        self.keys * r / self.ranges..self.keys * (r + 1) / self.ranges
    }

    /// Fill `starts` (made `keys + 1` long) with the slot where each key's items begin in the
    /// sorted order, and the number of items at the end, counting the keys of `keys()`.
    pub fn count<I: Iterator<Item = u32>>(
        &self,
        keys: impl Fn() -> I + Sync,
        starts: &mut Vec<u32>,
    ) {
        starts.clear();
        starts.resize(self.keys + 1, 0);
        // Key k's count goes to starts[k + 1]; summed within each range, then offset by the
        // ranges before.
        let mut counts = Vec::with_capacity(self.ranges);
        let mut rest = &mut starts[1..];
        for r in 0..self.ranges {
            let (part, tail) = rest.split_at_mut(self.range(r).len());
            counts.push(part);
            rest = tail;
        }
        let totals: Vec<u32> = counts
            .par_iter_mut()
            .enumerate()
            .map(|(r, c)| {
                let range = self.range(r);
                for k in keys().filter(|k| range.contains(&(*k as usize))) {
                    c[k as usize - range.start] += 1;
                }
                for b in 1..c.len() {
                    c[b] += c[b - 1];
                }
                c.last().copied().unwrap_or(0)
            })
            .collect();
        let mut offset = 0;
        for (c, t) in counts.iter_mut().zip(totals) {
            c.iter_mut().for_each(|s| *s += offset);
            offset += t;
        }
    }

    /// Each range's slots in the sorted order, from [`Self::count`]'s `starts`: the parts of
    /// the output that [`Self::place`] writes.
    pub fn slots(&self, starts: &[u32]) -> Vec<Range<usize>> {
        (0..self.ranges)
            .map(|r| {
                let range = self.range(r);
                starts[range.start] as usize..starts[range.end] as usize
            })
            .collect()
    }

    /// Write every item of `items()` (key, item), in order, at the next slot of its key:
    /// `write(part, slot, item)`, where `parts[r]` is the output's share [`Self::slots`] gives
    /// range r and `slot` counts from that share's first.
    pub fn place<P: Send, T, I: Iterator<Item = (u32, T)>>(
        &self,
        starts: &[u32],
        parts: Vec<P>,
        items: impl Fn() -> I + Sync,
        write: impl Fn(&mut P, usize, T) + Sync,
    ) {
        parts.into_par_iter().enumerate().for_each(|(r, mut part)| {
            let range = self.range(r);
            let first = starts[range.start];
            let mut cursor: Vec<u32> = starts[range.clone()].iter().map(|s| s - first).collect();
            for (k, item) in items().filter(|(k, _)| range.contains(&(*k as usize))) {
                let slot = &mut cursor[k as usize - range.start];
                write(&mut part, *slot as usize, item);
                *slot += 1;
            }
        });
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
