//! The traversal stack of the wide trees ([`crate::bvh4`], [`crate::bvh8`]): entries are
//! (child, primitive count, entry distance), count 0 for an interior node. The entry being
//! visited stays out of the stack, so a node with one hit child — the common case in a tight
//! tree — goes on to it with no push and pop.

use arrayvec::ArrayVec;

/// A child to visit: (node index or leaf reference, primitive count (0: interior), entry
/// distance).
pub(crate) type Entry = (u32, u32, f32);

/// The entry to visit after a node whose hit children are the lanes set in `mask`
/// (`entry(lane)` makes each), or `None` when the traversal is done. Several hit children are
/// pushed far to near where `ordered` (closest-hit queries pop the nearest first); any-hit
/// queries take them as they come. ArrayVec leaves the storage uninitialised, which matters:
/// zeroing it cost more than a node test.
#[inline(always)]
pub(crate) fn next<const N: usize>(
    stack: &mut ArrayVec<Entry, N>,
    mut mask: u32,
    ordered: bool,
    entry: impl Fn(usize) -> Entry,
) -> Option<Entry> {
    if mask != 0 && mask & (mask - 1) == 0 {
        return Some(entry(mask.trailing_zeros() as usize));
    }
    let base = stack.len();
    while mask != 0 {
        let lane = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        let e = entry(lane);
        let mut j = stack.len();
        stack.push(e);
        // Insertion sort by hand: `ArrayVec::insert` calls memmove for these 1–7 moves.
        if ordered {
            while j > base && stack[j - 1].2 < e.2 {
                stack[j] = stack[j - 1];
                j -= 1;
            }
            stack[j] = e;
        }
    }
    stack.pop()
}
