//! A binary BVH over boxes: binned SAH build over all three axes (Wald 2007), with costs
//! counted in leaf blocks, and ordered, stack-based traversal with SIMD slab tests. Both
//! levels use it: triangles of the static level and meshes, and the proxy groups of the top
//! level.

use arrayvec::ArrayVec;
use pathspace_math::{Bounds3, Ray, Vec3A};

/// A box in SIMD layout.
#[derive(Clone, Copy, Debug)]
pub struct BoxA {
    /// Lower corner.
    pub min: Vec3A,
    /// Upper corner.
    pub max: Vec3A,
}

impl BoxA {
    /// From a `Bounds3`.
    pub fn new(b: &Bounds3) -> Self {
        Self {
            min: Vec3A::from(b.min),
            max: Vec3A::from(b.max),
        }
    }

    /// The empty box: inverted, so that any union replaces it.
    pub const EMPTY: Self = Self {
        min: Vec3A::INFINITY,
        max: Vec3A::NEG_INFINITY,
    };

    /// Half the surface area (0 for the empty box).
    pub fn half_area(&self) -> f32 {
        let d = (self.max - self.min).max(Vec3A::ZERO);
        d.x * d.y + d.y * d.z + d.z * d.x
    }

    /// The smallest box holding both.
    #[inline(always)]
    pub fn union(&self, o: &BoxA) -> Self {
        Self {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// The smallest box holding this one and a point.
    #[inline(always)]
    pub fn grow(&self, p: Vec3A) -> Self {
        Self {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// Entry distance of a ray (origin `o`, reciprocal direction `inv_d`) within (0, t_max).
    /// SSE min/max return the second operand on NaN (0 · ∞ for axis-parallel rays through a
    /// slab face), which never widens the interval (Williams et al. 2005).
    #[inline(always)]
    pub fn hit(&self, o: Vec3A, inv_d: Vec3A, t_max: f32) -> Option<f32> {
        let t0 = (self.min - o) * inv_d;
        let t1 = (self.max - o) * inv_d;
        let tmin = t0.min(t1).max_element().max(0.0);
        let tmax = t0.max(t1).min_element().min(t_max) * ROBUST_EXIT;
        (tmin <= tmax).then_some(tmin)
    }
}

#[derive(Clone, Copy, Debug)]
pub(crate) struct Node {
    pub(crate) bounds: BoxA,
    /// Leaf: first index into `indices`; interior: index of the second child (the first follows).
    pub(crate) offset: u32,
    /// Primitives in a leaf; 0 for interior nodes.
    pub(crate) count: u32,
}

/// A binary BVH; primitives are referred to by their index in the build input.
#[derive(Clone, Debug, Default)]
pub struct Bvh2 {
    pub(crate) nodes: Vec<Node>,
    /// Primitive indices in leaf order.
    pub indices: Vec<u32>,
}

/// Factor on a slab test's exit distance that covers its rounding errors, 1 + 2γ₃ (Ize 2013;
/// pbrt-v4 §6.8.2): without it a ray through the shared edge of two walls could miss both
/// walls' zero-thickness boxes.
pub(crate) const ROBUST_EXIT: f32 =
    1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// Bins per axis of the SAH sweep (at most; a node of n primitives gets n, but at least
/// `MIN_BINS`).
const BINS: usize = 32;
const MIN_BINS: usize = 4;

/// A side's SAH weight: its primitives in leaf blocks of `max_leaf`, ⌈c / max_leaf⌉ (a shift
/// for the power-of-two sizes the builders use: a division here was an eighth of the build).
#[inline(always)]
fn blocks(c: usize, max_leaf: usize) -> f32 {
    let n = if max_leaf.is_power_of_two() {
        (c + max_leaf - 1) >> max_leaf.trailing_zeros()
    } else {
        c.div_ceil(max_leaf)
    };
    n as f32
}
/// SAH cost of a binary node relative to testing one leaf block (a SIMD packet of up to four
/// triangles). The wide trees test two (4-wide) or three (8-wide) binary levels in one node
/// test, which costs about as much as a packet, so a binary node costs a fraction of one.
/// Measured (cachegrind): 0.25 gave the fewest instructions per path-tracer sample on Mitsuba's
/// Cornell box (9305 against 9317 for 0.125 and 9636 for 0.375 and 1.0) and per SPPM
/// iteration on the caustic box (882 M for 0.125–0.375, 920 M for 0.5 and 1.0).
const TRAVERSAL_COST: f32 = 0.25;
/// Depth after which splits are by count only (at most log2(n) more levels follow).
const MAX_DEPTH: usize = 64;
/// Traversal stack size: MAX_DEPTH plus log2 of any realistic primitive count.
const STACK: usize = 128;

impl Bvh2 {
    /// Build over primitive boxes; leaves hold at most `max_leaf` primitives.
    pub fn build(bounds: &[Bounds3], max_leaf: usize) -> Self {
        Self::build_parallel_from(bounds, max_leaf, PARALLEL_MIN)
    }

    /// [`Self::build`], building the halves of subtrees of `parallel_min` or more primitives
    /// in parallel.
    fn build_parallel_from(bounds: &[Bounds3], max_leaf: usize, parallel_min: usize) -> Self {
        let mut indices: Vec<u32> = (0..bounds.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * bounds.len());
        if !bounds.is_empty() {
            let boxes: Vec<BoxA> = bounds.iter().map(BoxA::new).collect();
            let centers: Vec<Vec3A> = bounds.iter().map(|b| Vec3A::from(b.center())).collect();
            let input = Input {
                boxes: &boxes,
                centers: &centers,
                max_leaf: max_leaf.max(1),
                parallel_min,
            };
            input.build_node(&mut nodes, &mut indices, 0, 0);
        }
        Bvh2 { nodes, indices }
    }

    /// One tree over two: `a`'s primitives, then `b`'s (its primitive indices moved past
    /// `a_prims`, the size of `a`'s input), each tree kept as it is under a new root.
    pub(crate) fn join(a: Bvh2, b: Bvh2, a_prims: u32) -> Bvh2 {
        let shift = |mut t: Bvh2, node_base: u32, index_base: u32, prim_base: u32| {
            for n in &mut t.nodes {
                n.offset += if n.count > 0 { index_base } else { node_base };
            }
            t.indices.iter_mut().for_each(|i| *i += prim_base);
            t
        };
        if a.is_empty() {
            return shift(b, 0, 0, a_prims);
        }
        if b.is_empty() {
            return a;
        }
        let (na, ia) = (a.nodes.len() as u32, a.indices.len() as u32);
        let bounds = a.nodes[0].bounds.union(&b.nodes[0].bounds);
        let (a, b) = (shift(a, 1, 0, 0), shift(b, 1 + na, ia, a_prims));
        let mut nodes = Vec::with_capacity(1 + a.nodes.len() + b.nodes.len());
        nodes.push(Node {
            bounds,
            offset: 1 + na,
            count: 0,
        });
        nodes.extend(a.nodes);
        nodes.extend(b.nodes);
        let mut indices = a.indices;
        indices.extend(b.indices);
        Bvh2 { nodes, indices }
    }

    /// True when there is nothing to trace.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// World box of everything.
    pub fn bounds(&self) -> Bounds3 {
        self.nodes.first().map_or(Bounds3::EMPTY, |n| Bounds3 {
            min: n.bounds.min.into(),
            max: n.bounds.max.into(),
        })
    }

    /// How a wide tree collapsed from this one starts: its bounds and, for a tree that is a
    /// single leaf, that leaf (first, count); `None` when there is nothing to trace.
    pub(crate) fn wide_root(&self) -> Option<(Bounds3, Option<(u32, u32)>)> {
        let root = self.nodes.first()?;
        Some((
            self.bounds(),
            (root.count > 0).then_some((root.offset, root.count)),
        ))
    }

    /// The nodes that become the children of interior node `n` in a `width`-wide tree
    /// collapsed from this one (Wald et al. 2008): its children, with the interior one of
    /// largest surface area opened into its own two until there are `width` (or only leaves).
    pub(crate) fn wide_children(&self, n: usize, width: usize) -> ArrayVec<usize, 8> {
        let area = |k: usize| self.nodes[k].bounds.half_area();
        let mut kids = ArrayVec::new();
        kids.push(n + 1);
        kids.push(self.nodes[n].offset as usize);
        while kids.len() < width.min(8) {
            let open = kids
                .iter()
                .enumerate()
                .filter(|(_, k)| self.nodes[**k].count == 0)
                .max_by(|a, c| area(*a.1).total_cmp(&area(*c.1)))
                .map(|(i, _)| i);
            let Some(i) = open else { break };
            let k = kids.swap_remove(i);
            kids.push(k + 1);
            kids.push(self.nodes[k].offset as usize);
        }
        kids
    }

    /// Visit leaves front to back. `leaf(primitive, t_max)` returns the new t_max (a closer hit
    /// shrinks it) or `None` to stop at once (any-hit queries).
    #[inline(always)]
    pub fn traverse(&self, ray: &Ray, mut leaf: impl FnMut(u32, f32) -> Option<f32>) {
        if self.nodes.is_empty() {
            return;
        }
        let o = Vec3A::from(ray.o);
        let inv_d = Vec3A::from(ray.d).recip();
        let mut t_max = ray.t_max;
        // ArrayVec: a zero-filled array here costs a memset per ray.
        let mut stack: ArrayVec<(u32, f32), STACK> = ArrayVec::new();
        let Some(t0) = self.nodes[0].bounds.hit(o, inv_d, t_max) else {
            return;
        };
        let mut current = (0u32, t0);
        loop {
            let (ni, t_enter) = current;
            if t_enter <= t_max {
                let node = &self.nodes[ni as usize];
                if node.count > 0 {
                    for &p in
                        &self.indices[node.offset as usize..(node.offset + node.count) as usize]
                    {
                        match leaf(p, t_max) {
                            Some(t) => t_max = t,
                            None => return,
                        }
                    }
                } else {
                    let (a, b) = (ni + 1, node.offset);
                    let ta = self.nodes[a as usize].bounds.hit(o, inv_d, t_max);
                    let tb = self.nodes[b as usize].bounds.hit(o, inv_d, t_max);
                    match (ta, tb) {
                        (Some(x), Some(y)) => {
                            let (near, far) = if x <= y {
                                ((a, x), (b, y))
                            } else {
                                ((b, y), (a, x))
                            };
                            stack.push(far);
                            current = near;
                            continue;
                        }
                        (Some(x), None) => {
                            current = (a, x);
                            continue;
                        }
                        (None, Some(y)) => {
                            current = (b, y);
                            continue;
                        }
                        (None, None) => {}
                    }
                }
            }
            match stack.pop() {
                Some(next) => current = next,
                None => return,
            }
        }
    }
}

/// What a build reads: the primitives' boxes and centres, and the leaf size.
struct Input<'a> {
    boxes: &'a [BoxA],
    centers: &'a [Vec3A],
    max_leaf: usize,
    parallel_min: usize,
}

/// Subtrees with at least this many primitives build their two halves in parallel.
const PARALLEL_MIN: usize = 4096;

impl Input<'_> {
    /// Append the subtree over `indices` (which start at `first` in the whole index list) to
    /// `nodes` in depth-first order, as its own node, its left subtree, then its right one;
    /// returns its node index. Halves built in parallel go into their own vectors, which are
    /// then appended with their interior offsets moved, so the tree is the same node for node
    /// whatever the thread count.
    fn build_node(
        &self,
        nodes: &mut Vec<Node>,
        indices: &mut [u32],
        first: usize,
        depth: usize,
    ) -> usize {
        let (mut node_box, mut cbox) = (BoxA::EMPTY, BoxA::EMPTY);
        for &i in indices.iter() {
            node_box = node_box.union(&self.boxes[i as usize]);
            cbox = cbox.grow(self.centers[i as usize]);
        }
        let index = nodes.len();
        let n = indices.len();
        nodes.push(Node {
            bounds: node_box,
            offset: first as u32,
            count: n as u32,
        });
        if n <= 1 {
            return index;
        }
        let max_leaf = self.max_leaf;
        let mut mid = None;
        // Past MAX_DEPTH only median splits are made, so the traversal stack cannot overflow.
        if depth < MAX_DEPTH
            && let Some(split) = Split::best(indices, self.boxes, self.centers, &cbox, max_leaf)
        {
            // Leaves are tested `max_leaf` primitives at a time (the triangles' SIMD packets),
            // so costs count blocks, not primitives (Embree's builders do the same).
            let area = node_box.half_area();
            let leaf_cost = area * blocks(n, max_leaf);
            let split_cost = TRAVERSAL_COST * area + split.cost;
            if n > max_leaf || split_cost < leaf_cost {
                let mut i = 0;
                for j in 0..n {
                    if split.left(self.centers[indices[j] as usize]) {
                        indices.swap(i, j);
                        i += 1;
                    }
                }
                mid = Some(i);
            }
        }
        let mid = match mid {
            Some(m) => m,
            None if n <= max_leaf => return index,
            // All centres coincide (or no useful split): halve the list.
            None => n / 2,
        };
        let (left, right) = indices.split_at_mut(mid);
        let right_root = if n >= self.parallel_min {
            let (l, r) = rayon::join(
                || self.subtree(left, first, depth + 1),
                || self.subtree(right, first + mid, depth + 1),
            );
            append(nodes, l);
            let right_root = nodes.len();
            append(nodes, r);
            right_root
        } else {
            self.build_node(nodes, left, first, depth + 1);
            self.build_node(nodes, right, first + mid, depth + 1)
        };
        nodes[index].offset = right_root as u32;
        nodes[index].count = 0;
        index
    }

    /// A subtree in a vector of its own (interior offsets relative to it).
    fn subtree(&self, indices: &mut [u32], first: usize, depth: usize) -> Vec<Node> {
        let mut nodes = Vec::with_capacity(2 * indices.len());
        self.build_node(&mut nodes, indices, first, depth);
        nodes
    }
}

/// Append a subtree built on its own, moving its interior offsets to where it now starts.
fn append(nodes: &mut Vec<Node>, subtree: Vec<Node>) {
    let base = nodes.len() as u32;
    nodes.extend(subtree.into_iter().map(|mut n| {
        if n.count == 0 {
            n.offset += base;
        }
        n
    }));
}

/// A binned SAH split (Wald 2007) over all three axes of a node's centroid box.
struct Split {
    axis: usize,
    /// Lower end and bins per unit length of the centroid box along `axis`.
    lo: f32,
    scale: f32,
    /// Bins along the axis, and the bin from which primitives go right.
    bins: usize,
    bin: usize,
    /// Σ half area × blocks of both sides.
    cost: f32,
}

impl Split {
    /// The cheapest split of `indices` by bins of their centres, or `None` when every axis
    /// has all centres in one bin.
    fn best(
        indices: &[u32],
        boxes: &[BoxA],
        centers: &[Vec3A],
        cbox: &BoxA,
        max_leaf: usize,
    ) -> Option<Split> {
        // Small nodes get fewer bins: the sweep's cost is per bin, and for a handful of
        // primitives it was most of the build.
        let nbins = indices.len().clamp(MIN_BINS, BINS);
        let ext = cbox.max - cbox.min;
        let scale = Vec3A::select(
            ext.cmpgt(Vec3A::ZERO),
            Vec3A::splat(nbins as f32) / ext,
            Vec3A::ZERO,
        );
        let mut bins = [[(BoxA::EMPTY, 0usize); BINS]; 3];
        for &i in indices {
            let b = ((centers[i as usize] - cbox.min) * scale).to_array();
            for axis in 0..3 {
                let bin = &mut bins[axis][(b[axis] as usize).min(nbins - 1)];
                bin.0 = bin.0.union(&boxes[i as usize]);
                bin.1 += 1;
            }
        }
        let mut best: Option<Split> = None;
        for (axis, bins) in bins.iter().enumerate() {
            if scale[axis] == 0.0 {
                continue;
            }
            // Sweep from the right to get suffix costs, then from the left.
            let mut right = [0.0f32; BINS];
            let (mut rb, mut rc) = (BoxA::EMPTY, 0);
            for k in (1..nbins).rev() {
                rb = rb.union(&bins[k].0);
                rc += bins[k].1;
                right[k] = if rc == 0 {
                    -1.0
                } else {
                    rb.half_area() * blocks(rc, max_leaf)
                };
            }
            let (mut lb, mut lc) = (BoxA::EMPTY, 0);
            for k in 1..nbins {
                lb = lb.union(&bins[k - 1].0);
                lc += bins[k - 1].1;
                if lc == 0 || right[k] < 0.0 {
                    continue;
                }
                let cost = lb.half_area() * blocks(lc, max_leaf) + right[k];
                if best.as_ref().is_none_or(|b| cost < b.cost) {
                    best = Some(Split {
                        axis,
                        lo: cbox.min[axis],
                        scale: scale[axis],
                        bins: nbins,
                        bin: k,
                        cost,
                    });
                }
            }
        }
        best
    }

    /// Whether a primitive with this centre goes left.
    #[inline(always)]
    fn left(&self, c: Vec3A) -> bool {
        (((c[self.axis] - self.lo) * self.scale) as usize).min(self.bins - 1) < self.bin
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathspace_math::{Pcg32, Vec3};

    fn random_boxes(n: usize) -> Vec<Bounds3> {
        let mut rng = Pcg32::new(5, 9);
        (0..n)
            .map(|_| {
                let c = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 10.0;
                let h = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 0.2;
                Bounds3::new(c - h, c + h)
            })
            .collect()
    }

    fn in_pool(threads: usize, f: impl FnOnce() -> Bvh2 + Send) -> Bvh2 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool")
            .install(f)
    }

    #[test]
    fn the_tree_does_not_depend_on_the_thread_count() {
        // Large enough that several levels build their halves in parallel; the reference is
        // built in one vector, with no subtree built on its own.
        let boxes = random_boxes(6 * PARALLEL_MIN);
        let one = Bvh2::build_parallel_from(&boxes, 4, usize::MAX);
        for threads in [1, 2, 3, 8] {
            let many = in_pool(threads, || Bvh2::build(&boxes, 4));
            assert_eq!(one.indices, many.indices, "{threads} threads");
            assert_eq!(one.nodes.len(), many.nodes.len(), "{threads} threads");
            for (a, b) in one.nodes.iter().zip(&many.nodes) {
                assert_eq!(
                    (a.bounds.min, a.bounds.max, a.offset, a.count),
                    (b.bounds.min, b.bounds.max, b.offset, b.count),
                    "{threads} threads"
                );
            }
        }
    }

    #[test]
    fn every_primitive_lies_in_one_leaf_within_its_ancestors_boxes() {
        let boxes = random_boxes(3 * PARALLEL_MIN);
        let bvh = Bvh2::build(&boxes, 4);
        let mut seen = vec![0u32; boxes.len()];
        // (node, the box of its parent), depth first.
        let mut todo = vec![(0usize, bvh.nodes[0].bounds)];
        while let Some((n, parent)) = todo.pop() {
            let node = &bvh.nodes[n];
            let b = node.bounds;
            assert!(b.min.cmpge(parent.min).all() && b.max.cmple(parent.max).all());
            if node.count > 0 {
                assert!(node.count <= 4, "leaf of {}", node.count);
                let first = node.offset as usize;
                for &p in &bvh.indices[first..first + node.count as usize] {
                    let pb = BoxA::new(&boxes[p as usize]);
                    assert!(pb.min.cmpge(b.min).all() && pb.max.cmple(b.max).all());
                    seen[p as usize] += 1;
                }
            } else {
                todo.push((n + 1, b));
                todo.push((node.offset as usize, b));
            }
        }
        assert!(
            seen.iter().all(|&k| k == 1),
            "each primitive in exactly one leaf"
        );
    }
}
