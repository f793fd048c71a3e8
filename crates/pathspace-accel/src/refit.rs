//! Refitting a wide tree's boxes above some of its leaves (a proxy moved within its group):
//! the tree's shape stays, and only the paths from the root to those leaves are walked.

use pathspace_math::Bounds3;

/// One child slot of a wide node.
#[derive(Clone, Copy)]
pub(crate) struct Lane {
    /// Interior child: node index; leaf: its reference.
    pub child: u32,
    /// 0 for an interior child, else the leaf's primitive count.
    pub count: u32,
    /// The child's box.
    pub bounds: Bounds3,
}

/// What a refit reads and writes of a wide tree (the 4- and 8-wide ones).
pub(crate) trait WideNodes {
    /// Children per node.
    const WIDTH: usize;
    /// Number of nodes (the root is node 0).
    fn node_count(&self) -> usize;
    /// Lane `lane` of node `n`, `None` where it holds no child.
    fn lane(&self, n: usize, lane: usize) -> Option<Lane>;
    /// Set the box of lane `lane` of node `n`.
    fn set_lane_bounds(&mut self, n: usize, lane: usize, b: Bounds3);
    /// The root as a single leaf (tiny trees): (reference, count).
    fn root_leaf(&self) -> Option<(u32, u32)>;
    /// Set the whole tree's box.
    fn set_bounds(&mut self, b: Bounds3);
}

/// Per node, the lanes under which some leaf `pick(reference)` is true: the paths that
/// [`refit_leaves`] walks.
pub(crate) fn lanes_to<T: WideNodes>(tree: &T, pick: &impl Fn(u32) -> bool) -> Vec<u8> {
    fn mark<T: WideNodes>(t: &T, n: usize, pick: &impl Fn(u32) -> bool, out: &mut [u8]) -> bool {
        for lane in 0..T::WIDTH {
            let below = t.lane(n, lane).is_some_and(|l| match l.count {
                0 => mark(t, l.child as usize, pick, out),
                _ => pick(l.child),
            });
            out[n] |= u8::from(below) << lane;
        }
        out[n] != 0
    }
    let mut marked = vec![0u8; tree.node_count()];
    if tree.node_count() > 0 {
        mark(tree, 0, pick, &mut marked);
    }
    marked
}

/// Give the leaves for which `f(reference, count)` has a new box that box, and recompute the
/// nodes' boxes above them, walking only the lanes `marked` marks (from [`lanes_to`] for
/// those leaves).
pub(crate) fn refit_leaves<T: WideNodes>(
    tree: &mut T,
    marked: &[u8],
    f: &impl Fn(u32, u32) -> Option<Bounds3>,
) {
    fn node<T: WideNodes>(
        t: &mut T,
        n: usize,
        marked: &[u8],
        f: &impl Fn(u32, u32) -> Option<Bounds3>,
    ) -> Bounds3 {
        let mut total = Bounds3::EMPTY;
        for lane in 0..T::WIDTH {
            let Some(l) = t.lane(n, lane) else { continue };
            let b = match l.count {
                _ if marked[n] & (1 << lane) == 0 => l.bounds,
                0 => node(t, l.child as usize, marked, f),
                c => f(l.child, c).unwrap_or(l.bounds),
            };
            t.set_lane_bounds(n, lane, b);
            total = total.union(b);
        }
        total
    }
    if let Some((reference, count)) = tree.root_leaf() {
        if let Some(b) = f(reference, count) {
            tree.set_bounds(b);
        }
    } else if tree.node_count() > 0 {
        let b = node(tree, 0, marked, f);
        tree.set_bounds(b);
    }
}
