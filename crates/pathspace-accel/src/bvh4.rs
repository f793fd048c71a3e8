//! A 4-wide BVH collapsed from a [`Bvh2`] (the SAH tree with its grandchildren pulled up,
//! Wald et al. 2008): each node tests its four child boxes with one set of SIMD operations,
//! and hit children are visited nearest first (by closest-hit queries).

use crate::blas::LeafVisitor;
use crate::bvh2::{Bvh2, ROBUST_EXIT};
use crate::stack::{self, Entry};
use arrayvec::ArrayVec;
use pathspace_math::glam::{BVec4A, Vec4};
use pathspace_math::{Bounds3, Ray};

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
        let mut t_max = ray.t_max;
        if let Some((first, count)) = self.root_leaf {
            leaf.visit(first, count, t_max);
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
            let mut tmin = Vec4::ZERO;
            let mut tmax = Vec4::splat(t_max);
            for axis in 0..3 {
                let t0 = (node.min[axis] - o[axis]) * inv[axis];
                let t1 = (node.max[axis] - o[axis]) * inv[axis];
                tmin = tmin.max(t0.min(t1));
                tmax = tmax.min(t0.max(t1));
            }
            let hit: BVec4A = tmin.cmple(tmax * ROBUST_EXIT);
            let mask = hit.bitmask() & node.valid;
            current = stack::next(&mut stack, mask, V::ORDERED, |lane| {
                (node.child[lane], node.count[lane], tmin[lane])
            });
        }
    }
}
