//! A 4-wide BVH collapsed from a [`Bvh2`] (the SAH tree with its grandchildren pulled up,
//! Wald et al. 2008): each node tests its four child boxes with one set of SIMD operations,
//! and hit children are visited nearest first (by closest-hit queries).

use crate::blas::LeafVisitor;
use crate::bvh2::{Bvh2, ROBUST_EXIT};
use crate::refit::{Lane, WideNodes};
use crate::stack::{self, Entry};
use arrayvec::ArrayVec;
use pathspace_math::glam::{BVec4A, Vec4};
use pathspace_math::{Bounds3, Ray, Vec3};

/// Four child boxes in structure-of-arrays layout plus their references.
#[derive(Clone, Copy, Debug)]
struct Node4 {
    min: [Vec4; 3],
    max: [Vec4; 3],
    /// Interior child: node index; leaf child: first primitive.
    child: [u32; 4],
    /// 0 for an interior child, else the leaf's primitive count.
    count: [u32; 4],
    /// Which lanes hold a child.
    valid: u32,
}

/// A 4-wide BVH; primitive indices refer to the build input, like [`Bvh2::indices`].
#[derive(Clone, Debug, Default)]
pub struct Bvh4 {
    nodes: Vec<Node4>,
    /// Primitive indices in leaf order.
    pub indices: Vec<u32>,
    /// The root is a single leaf (tiny inputs): (first, count).
    root_leaf: Option<(u32, u32)>,
    bounds: Option<Bounds3>,
}

/// Traversal stack capacity. A node pushes at most 4 entries and pops one, so the stack holds
/// at most 3·depth + 1 entries; the SAH build caps the binary depth at 64 + log2(n) ≤ 85, and
/// collapsing never deepens the tree.
const STACK: usize = 256;

impl Bvh4 {
    /// Collapse a binary BVH.
    pub fn from_bvh2(b: &Bvh2) -> Self {
        let mut out = Bvh4 {
            nodes: vec![],
            indices: b.indices.clone(),
            root_leaf: None,
            bounds: None,
        };
        if let Some((bounds, root_leaf)) = b.wide_root() {
            (out.bounds, out.root_leaf) = (Some(bounds), root_leaf);
            if root_leaf.is_none() {
                out.collapse(b, 0);
            }
        }
        out
    }

    fn collapse(&mut self, b: &Bvh2, n: usize) -> u32 {
        let kids = b.wide_children(n, 4);
        let index = self.nodes.len();
        let inf = Vec4::splat(f32::INFINITY);
        self.nodes.push(Node4 {
            min: [inf; 3],
            max: [-inf; 3],
            child: [0; 4],
            count: [0; 4],
            valid: 0,
        });
        for (lane, &k) in kids.iter().enumerate() {
            let c = &b.nodes[k];
            let child = if c.count > 0 {
                c.offset
            } else {
                self.collapse(b, k)
            };
            let nd = &mut self.nodes[index];
            for axis in 0..3 {
                nd.min[axis][lane] = c.bounds.min[axis];
                nd.max[axis][lane] = c.bounds.max[axis];
            }
            nd.child[lane] = child;
            nd.count[lane] = c.count;
            nd.valid |= 1 << lane;
        }
        index as u32
    }

    /// World box of everything.
    pub fn bounds(&self) -> Bounds3 {
        self.bounds.unwrap_or(Bounds3::EMPTY)
    }

    /// Visit leaf primitives front to back; `leaf(primitive, t_max)` returns the new t_max or
    /// `None` to stop (any-hit queries), as in [`Bvh2::traverse`].
    #[inline(always)]
    pub fn traverse(&self, ray: &Ray, leaf: impl FnMut(u32, f32) -> Option<f32>) {
        /// Each primitive of a leaf in turn.
        struct Each<'a, F>(&'a [u32], F);
        impl<F: FnMut(u32, f32) -> Option<f32>> LeafVisitor for Each<'_, F> {
            #[inline(always)]
            fn visit(&mut self, first: u32, count: u32, mut t_max: f32) -> Option<f32> {
                for &p in &self.0[first as usize..(first + count) as usize] {
                    t_max = (self.1)(p, t_max)?;
                }
                Some(t_max)
            }
        }
        self.traverse_leaves(ray, &mut Each(&self.indices, leaf));
    }

    /// Replace every leaf reference (first, count) by `f(first, count)`, e.g. the index of a
    /// SIMD packet holding that leaf's primitives; [`Self::traverse_leaves`] then passes it on.
    pub fn remap_leaves(&mut self, mut f: impl FnMut(u32, u32) -> u32) {
        if let Some((first, count)) = self.root_leaf {
            self.root_leaf = Some((f(first, count), count));
        }
        for n in &mut self.nodes {
            for lane in 0..4 {
                if n.valid & (1 << lane) != 0 && n.count[lane] > 0 {
                    n.child[lane] = f(n.child[lane], n.count[lane]);
                }
            }
        }
    }

    /// Visit leaves (front to back where `V::ORDERED`): `leaf.visit(reference, count, t_max)`
    /// gets the leaf's reference (its first index into `indices`, or what
    /// [`Self::remap_leaves`] made of it) and returns the new t_max, or `None` to stop.
    #[inline(always)]
    pub fn traverse_leaves<V: LeafVisitor>(&self, ray: &Ray, leaf: &mut V) {
        if let Some((first, count)) = self.root_leaf {
            leaf.visit(first, count, ray.t_max);
            return;
        }
        if self.nodes.is_empty() {
            return;
        }
        let o = [
            Vec4::splat(ray.o.x),
            Vec4::splat(ray.o.y),
            Vec4::splat(ray.o.z),
        ];
        let inv = [
            Vec4::splat(1.0 / ray.d.x),
            Vec4::splat(1.0 / ray.d.y),
            Vec4::splat(1.0 / ray.d.z),
        ];
        match &self.nodes[..] {
            [node] => single_node(node, &o, &inv, ray.t_max, leaf),
            _ => self.traverse_stack(&o, &inv, ray.t_max, leaf),
        }
    }

    /// Visit leaves with a traversal stack (any tree with nodes).
    #[inline(always)]
    fn traverse_stack<V: LeafVisitor>(
        &self,
        o: &[Vec4; 3],
        inv: &[Vec4; 3],
        mut t_max: f32,
        leaf: &mut V,
    ) {
        let mut stack: ArrayVec<Entry, STACK> = ArrayVec::new();
        let mut current = Some((0u32, 0u32, 0.0f32));
        while let Some((child, count, t_enter)) = current {
            if t_enter > t_max {
                current = stack.pop();
                continue;
            }
            if count > 0 {
                match leaf.visit(child, count, t_max) {
                    Some(t) => t_max = t,
                    None => return,
                }
                current = stack.pop();
                continue;
            }
            let node = &self.nodes[child as usize];
            let (mask, tmin) = node.hit(o, inv, t_max);
            current = stack::next(&mut stack, mask, V::ORDERED, |lane| {
                (node.child[lane], node.count[lane], tmin[lane])
            });
        }
    }
}

impl WideNodes for Bvh4 {
    const WIDTH: usize = 4;
    fn node_count(&self) -> usize {
        self.nodes.len()
    }
    fn lane(&self, n: usize, lane: usize) -> Option<Lane> {
        let node = &self.nodes[n];
        (node.valid & (1 << lane) != 0).then(|| Lane {
            child: node.child[lane],
            count: node.count[lane],
            bounds: Bounds3 {
                min: Vec3::new(node.min[0][lane], node.min[1][lane], node.min[2][lane]),
                max: Vec3::new(node.max[0][lane], node.max[1][lane], node.max[2][lane]),
            },
        })
    }
    fn set_lane_bounds(&mut self, n: usize, lane: usize, b: Bounds3) {
        let node = &mut self.nodes[n];
        for axis in 0..3 {
            node.min[axis][lane] = b.min[axis];
            node.max[axis][lane] = b.max[axis];
        }
    }
    fn root_leaf(&self) -> Option<(u32, u32)> {
        self.root_leaf
    }
    fn set_bounds(&mut self, b: Bounds3) {
        self.bounds = Some(b);
    }
}

impl Node4 {
    /// The lanes whose boxes the ray (origin `o`, reciprocal direction `inv`, splat) enters
    /// before `t_max`, and each lane's entry distance.
    #[inline(always)]
    fn hit(&self, o: &[Vec4; 3], inv: &[Vec4; 3], t_max: f32) -> (u32, Vec4) {
        let mut tmin = Vec4::ZERO;
        let mut tmax = Vec4::splat(t_max);
        for axis in 0..3 {
            let t0 = (self.min[axis] - o[axis]) * inv[axis];
            let t1 = (self.max[axis] - o[axis]) * inv[axis];
            tmin = tmin.max(t0.min(t1));
            tmax = tmax.min(t0.max(t1));
        }
        let hit: BVec4A = tmin.cmple(tmax * ROBUST_EXIT);
        (hit.bitmask() & self.valid, tmin)
    }
}

/// A tree of one node, whose children are all leaves (a top level over a few groups, a mesh
/// of a few packets): its hit leaves visited in the stack traversal's order (the same
/// [`stack::next`], on a stack of four), without the full stack's frame and loop.
#[inline(always)]
fn single_node<V: LeafVisitor>(
    node: &Node4,
    o: &[Vec4; 3],
    inv: &[Vec4; 3],
    mut t_max: f32,
    leaf: &mut V,
) {
    let (mask, tmin) = node.hit(o, inv, t_max);
    let mut stack: ArrayVec<Entry, 4> = ArrayVec::new();
    let mut current = stack::next(&mut stack, mask, V::ORDERED, |lane| {
        (node.child[lane], node.count[lane], tmin[lane])
    });
    while let Some((child, count, t_enter)) = current {
        current = stack.pop();
        if t_enter > t_max {
            continue;
        }
        match leaf.visit(child, count, t_max) {
            Some(t) => t_max = t,
            None => return,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathspace_math::{Pcg32, Vec3};

    /// Records the leaves visited and shortens t_max as a closest-hit query would.
    struct Record<const ORDERED: bool>(Vec<u32>, Vec<f32>);
    impl<const O: bool> LeafVisitor for Record<O> {
        const ORDERED: bool = O;
        fn visit(&mut self, reference: u32, _: u32, t_max: f32) -> Option<f32> {
            self.0.push(reference);
            // Some leaves end the query, some shorten it, some leave it.
            match reference % 5 {
                0 if !O => None,
                1 | 2 => Some(t_max.min(self.1[reference as usize])),
                _ => Some(t_max),
            }
        }
    }

    /// A tree of one node visits its leaves in the stack traversal's order, for closest-hit
    /// and any-hit visitors, with ties in entry distance (equal boxes), rays from inside boxes,
    /// axis-parallel rays and t_max cut short by the leaves themselves.
    #[test]
    fn one_node_visits_leaves_as_the_stack_traversal_does() {
        let mut rng = Pcg32::new(11, 3);
        let mut cases = 0;
        for trial in 0..3000 {
            let n = 2 + trial % 3;
            let boxes: Vec<Bounds3> = (0..n)
                .map(|k| {
                    if k > 0 && rng.next_f32() < 0.3 {
                        // An equal box: the same entry distance as another lane's.
                        return Bounds3::new(Vec3::ZERO, Vec3::ONE);
                    }
                    let c = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0;
                    let h = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) + 0.5;
                    Bounds3::new(c - h, c + h)
                })
                .collect();
            let tree = Bvh4::from_bvh2(&Bvh2::build(&boxes, 1));
            assert_eq!(tree.nodes.len(), 1, "{n} boxes make one node");
            // Towards a point among the boxes, from outside or inside them.
            let o = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32() - 1.0) * 4.0;
            let at = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0;
            let mut d = at - o;
            if trial % 7 == 0 {
                d = Vec3::new(0.0, 0.0, d.z);
            }
            let ray = Ray::new(o, d.normalize());
            let o = [ray.o.x, ray.o.y, ray.o.z].map(Vec4::splat);
            let inv = [ray.d.x, ray.d.y, ray.d.z].map(|v| Vec4::splat(1.0 / v));
            let t: Vec<f32> = (0..n).map(|_| rng.next_f32() * 12.0).collect();
            let (mut a, mut b) = (
                Record::<true>(vec![], t.clone()),
                Record::<true>(vec![], t.clone()),
            );
            single_node(&tree.nodes[0], &o, &inv, ray.t_max, &mut a);
            tree.traverse_stack(&o, &inv, ray.t_max, &mut b);
            assert_eq!(a.0, b.0, "closest hit, trial {trial}");
            cases += (b.0.len() > 1) as u32;
            let (mut a, mut b) = (
                Record::<false>(vec![], t.clone()),
                Record::<false>(vec![], t),
            );
            single_node(&tree.nodes[0], &o, &inv, ray.t_max, &mut a);
            tree.traverse_stack(&o, &inv, ray.t_max, &mut b);
            assert_eq!(a.0, b.0, "any hit, trial {trial}");
        }
        // Many rays visit several leaves, so the order is tested.
        assert!(cases > 1000, "{cases}");
    }
}
