//! A binary BVH over boxes: binned SAH build (Wald 2007) and ordered, stack-based traversal
//! with SIMD slab tests. Both levels use it: triangles of the static level and meshes, and the
//! proxy groups of the top level.

use arrayvec::ArrayVec;
use pathspace_math::{Bounds3, Ray, Vec3, Vec3A};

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

    /// Half the surface area.
    pub fn half_area(&self) -> f32 {
        let d = self.max - self.min;
        d.x * d.y + d.y * d.z + d.z * d.x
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

const BINS: usize = 16;
/// SAH cost of a box test relative to a primitive test.
const TRAVERSAL_COST: f32 = 1.0;
/// Depth after which splits are by count only (at most log2(n) more levels follow).
const MAX_DEPTH: usize = 64;
/// Traversal stack size: MAX_DEPTH plus log2 of any realistic primitive count.
const STACK: usize = 128;

impl Bvh2 {
    /// Build over primitive boxes; leaves hold at most `max_leaf` primitives.
    pub fn build(bounds: &[Bounds3], max_leaf: usize) -> Self {
        let mut bvh = Bvh2 {
            nodes: Vec::with_capacity(2 * bounds.len()),
            indices: (0..bounds.len() as u32).collect(),
        };
        if !bounds.is_empty() {
            let centers: Vec<Vec3> = bounds.iter().map(|b| b.center()).collect();
            bvh.build_node(bounds, &centers, 0, bounds.len(), max_leaf.max(1), 0);
        }
        bvh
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

    fn build_node(
        &mut self,
        bounds: &[Bounds3],
        centers: &[Vec3],
        start: usize,
        end: usize,
        max_leaf: usize,
        depth: usize,
    ) -> usize {
        let node_box = self.indices[start..end]
            .iter()
            .fold(Bounds3::EMPTY, |b, &i| b.union(bounds[i as usize]));
        let index = self.nodes.len();
        let n = end - start;
        self.nodes.push(Node {
            bounds: BoxA::new(&node_box),
            offset: start as u32,
            count: n as u32,
        });
        if n <= 1 {
            return index;
        }
        let cbox = Bounds3::from_points(
            self.indices[start..end]
                .iter()
                .map(|&i| centers[i as usize]),
        );
        let axis = cbox.max_axis();
        let (lo, ext) = (cbox.min[axis], cbox.diagonal()[axis]);
        let mut mid = None;
        // Past MAX_DEPTH only median splits are made, so the traversal stack cannot overflow.
        if ext > 0.0 && depth < MAX_DEPTH {
            let scale = BINS as f32 / ext;
            let bin_of =
                |i: u32| (((centers[i as usize][axis] - lo) * scale) as usize).min(BINS - 1);
            let mut bins = [(Bounds3::EMPTY, 0usize); BINS];
            for &i in &self.indices[start..end] {
                let b = &mut bins[bin_of(i)];
                b.0 = b.0.union(bounds[i as usize]);
                b.1 += 1;
            }
            // Sweep from the right to get suffix areas, then from the left.
            let mut right = [(0.0f32, 0usize); BINS];
            let (mut rb, mut rc) = (Bounds3::EMPTY, 0);
            for k in (1..BINS).rev() {
                rb = rb.union(bins[k].0);
                rc += bins[k].1;
                right[k] = (rb.surface_area(), rc);
            }
            let (mut lb, mut lc) = (Bounds3::EMPTY, 0);
            let mut best = (f32::INFINITY, 0);
            for k in 1..BINS {
                lb = lb.union(bins[k - 1].0);
                lc += bins[k - 1].1;
                let (ra, rcount) = right[k];
                if lc == 0 || rcount == 0 {
                    continue;
                }
                let cost = lb.surface_area() * lc as f32 + ra * rcount as f32;
                if cost < best.0 {
                    best = (cost, k);
                }
            }
            let leaf_cost = node_box.surface_area() * n as f32;
            let split_cost = TRAVERSAL_COST * node_box.surface_area() + best.0;
            if best.1 > 0 && (n > max_leaf || split_cost < leaf_cost) {
                let part = &mut self.indices[start..end];
                let mut i = 0;
                for j in 0..part.len() {
                    if bin_of(part[j]) < best.1 {
                        part.swap(i, j);
                        i += 1;
                    }
                }
                mid = Some(start + i);
            }
        }
        let mid = match mid {
            Some(m) => m,
            None if n <= max_leaf => return index,
            // All centres coincide (or no useful split): halve the list.
            None => start + n / 2,
        };
        self.build_node(bounds, centers, start, mid, max_leaf, depth + 1);
        let right = self.build_node(bounds, centers, mid, end, max_leaf, depth + 1);
        self.nodes[index].offset = right as u32;
        self.nodes[index].count = 0;
        index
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
