//! An 8-wide BVH collapsed from a [`Bvh2`], traversed with AVX2: each node tests its eight
//! child boxes in one set of 256-bit operations (Wald et al. 2008; Embree's BVH8, Wald et al.
//! 2014). It exists only on x86-64 CPUs with AVX2, checked at run time when it is
//! built; elsewhere the 4-wide [`crate::bvh4::Bvh4`] is used.

use crate::blas::LeafVisitor;
use crate::bvh2::{Bvh2, ROBUST_EXIT};
use crate::refit::{Lane, WideNodes};
use crate::stack::{self, Entry};
use arrayvec::ArrayVec;
use pathspace_math::glam::Vec3A;
use pathspace_math::{Bounds3, Ray, Vec3};
use std::arch::x86_64::*;

/// Eight child boxes in structure-of-arrays layout plus their references.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct Node8 {
    min: [__m256; 3],
    max: [__m256; 3],
    /// Interior child: node index; leaf child: its reference (first primitive, or what
    /// [`Bvh8::remap_leaves`] made of it).
    child: [u32; 8],
    /// 0 for an interior child or an empty lane, else the leaf's primitive count.
    count: [u8; 8],
}

/// An 8-wide BVH; primitive indices refer to the build input, like [`Bvh2::indices`].
#[derive(Clone, Debug)]
pub struct Bvh8 {
    nodes: Vec<Node8>,
    /// Primitive indices in leaf order.
    pub indices: Vec<u32>,
    /// The root is a single leaf (tiny inputs): (first, count).
    root_leaf: Option<(u32, u32)>,
    bounds: Option<Bounds3>,
}

/// Traversal stack capacity: a node pushes at most 8 entries and pops one, so the stack holds
/// at most 7·depth + 1 entries, and collapsing never deepens the tree, whose binary depth the
/// SAH build caps at 64 + log2(n) ≤ 85 (see [`crate::bvh4`]). The storage is left
/// uninitialised, so the bound costs nothing.
const STACK: usize = 7 * 85 + 1;

/// Whether this CPU can run the 8-wide traversal.
pub fn supported() -> bool {
    is_x86_feature_detected!("avx2")
}

fn lanes(v: [f32; 8]) -> __m256 {
    // SAFETY: `[f32; 8]` and `__m256` have the same size (32 bytes) and every bit pattern is
    // valid for both; `__m256` is a plain value type whose use needs no CPU feature.
    unsafe { std::mem::transmute::<[f32; 8], __m256>(v) }
}

fn array(v: __m256) -> [f32; 8] {
    // SAFETY: as in `lanes`, the other way.
    unsafe { std::mem::transmute::<__m256, [f32; 8]>(v) }
}

impl WideNodes for Bvh8 {
    const WIDTH: usize = 8;
    fn node_count(&self) -> usize {
        self.nodes.len()
    }
    fn lane(&self, n: usize, lane: usize) -> Option<Lane> {
        let node = &self.nodes[n];
        let (min, max) = (node.min.map(array), node.max.map(array));
        // An empty lane has an inverted box.
        (min[0][lane] <= max[0][lane]).then(|| Lane {
            child: node.child[lane],
            count: node.count[lane] as u32,
            bounds: Bounds3 {
                min: Vec3::new(min[0][lane], min[1][lane], min[2][lane]),
                max: Vec3::new(max[0][lane], max[1][lane], max[2][lane]),
            },
        })
    }
    fn set_lane_bounds(&mut self, n: usize, lane: usize, b: Bounds3) {
        let node = &mut self.nodes[n];
        let (mut min, mut max) = (node.min.map(array), node.max.map(array));
        for axis in 0..3 {
            min[axis][lane] = b.min[axis];
            max[axis][lane] = b.max[axis];
        }
        (node.min, node.max) = (min.map(lanes), max.map(lanes));
    }
    fn root_leaf(&self) -> Option<(u32, u32)> {
        self.root_leaf
    }
    fn set_bounds(&mut self, b: Bounds3) {
        self.bounds = Some(b);
    }
}

impl Bvh8 {
    /// Collapse a binary BVH; `None` when the CPU lacks AVX2.
    pub fn from_bvh2(b: &Bvh2) -> Option<Self> {
        if !supported() {
            return None;
        }
        let mut out = Bvh8 {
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
        Some(out)
    }

    fn collapse(&mut self, b: &Bvh2, n: usize) -> u32 {
        let kids = b.wide_children(n, 8);
        let index = self.nodes.len();
        // Empty lanes get an inverted box, which no ray enters.
        let mut min = [[f32::INFINITY; 8]; 3];
        let mut max = [[f32::NEG_INFINITY; 8]; 3];
        let mut child = [0u32; 8];
        let mut count = [0u8; 8];
        let zero = lanes([0.0; 8]);
        self.nodes.push(Node8 {
            min: [zero; 3],
            max: [zero; 3],
            child,
            count,
        });
        for (lane, &k) in kids.iter().enumerate() {
            let c = &b.nodes[k];
            for axis in 0..3 {
                min[axis][lane] = c.bounds.min[axis];
                max[axis][lane] = c.bounds.max[axis];
            }
            // Leaves hold at most a handful of primitives (the builders cap them far below 256).
            count[lane] = u8::try_from(c.count).expect("leaf of at most 255 primitives");
            child[lane] = if c.count > 0 {
                c.offset
            } else {
                self.collapse(b, k)
            };
        }
        self.nodes[index] = Node8 {
            min: min.map(lanes),
            max: max.map(lanes),
            child,
            count,
        };
        index as u32
    }

    /// World box of everything.
    pub fn bounds(&self) -> Bounds3 {
        self.bounds.unwrap_or(Bounds3::EMPTY)
    }

    /// Replace every leaf reference (first, count) by `f(first, count)`, as
    /// [`crate::bvh4::Bvh4::remap_leaves`] does.
    pub fn remap_leaves(&mut self, mut f: impl FnMut(u32, u32) -> u32) {
        if let Some((first, count)) = self.root_leaf {
            self.root_leaf = Some((f(first, count), count));
        }
        for n in &mut self.nodes {
            for lane in 0..8 {
                if n.count[lane] > 0 {
                    n.child[lane] = f(n.child[lane], n.count[lane] as u32);
                }
            }
        }
    }

    /// Visit leaves front to back: `leaf.visit(reference, count, t_max)` returns the new
    /// t_max, or `None` to stop.
    #[inline]
    pub fn traverse_leaves<V: LeafVisitor>(&self, ray: &Ray, leaf: &mut V) {
        if let Some((first, count)) = self.root_leaf {
            leaf.visit(first, count, ray.t_max);
            return;
        }
        if self.nodes.is_empty() {
            return;
        }
        // SAFETY: a `Bvh8` is only made by `from_bvh2`, which returns `None` unless this CPU
        // has AVX2, the feature `traverse_avx2` is compiled for.
        unsafe { self.traverse_avx2(ray, leaf) }
    }

    #[target_feature(enable = "avx2")]
    fn traverse_avx2<V: LeafVisitor>(&self, ray: &Ray, leaf: &mut V) {
        let mut t_max = ray.t_max;
        // Slabs as t = (plane − o)·(1/d). A direction component below the smallest normal float
        // becomes ± that first: its reciprocal stays finite (8.5e37), so the slab is a huge (or
        // infinite) interval around the origin's side, the limit of the exact one, and no 0·∞
        // NaN enters the min/max (Embree's rcp_safe, whose 1e-18 bound made slabs ~1e18 long:
        // too short for hits that far away). (The one-FMA form
        // plane·(1/d) − o·(1/d) cancels catastrophically for grazing rays far from the origin:
        // it disagreed with the 4-wide tree on 0.4% of the shadow rays along the ceiling of
        // Mitsuba's Cornell box.)
        // On one SSE register: the three divisions are one.
        let d = Vec3A::from(ray.d);
        let tiny = Vec3A::splat(f32::MIN_POSITIVE);
        let d = Vec3A::select(d.abs().cmplt(tiny), tiny.copysign(d), d);
        let inv = d.recip().to_array();
        let o = [ray.o.x, ray.o.y, ray.o.z];
        let inv8 = inv.map(|v| _mm256_set1_ps(v));
        let o8 = o.map(|v| _mm256_set1_ps(v));
        // Rays with a negative direction component meet the max plane first: choosing near
        // and far planes per axis up front saves a min and a max per axis and node.
        // The sign is the reciprocal's: a direction component of −0 has a negative one.
        let neg = inv.map(|v| v < 0.0);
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
            let mut tnear = _mm256_setzero_ps();
            let mut tfar = _mm256_set1_ps(t_max);
            for a in 0..3 {
                let (near, far) = if neg[a] {
                    (node.max[a], node.min[a])
                } else {
                    (node.min[a], node.max[a])
                };
                let t0 = _mm256_mul_ps(_mm256_sub_ps(near, o8[a]), inv8[a]);
                let t1 = _mm256_mul_ps(_mm256_sub_ps(far, o8[a]), inv8[a]);
                tnear = _mm256_max_ps(tnear, t0);
                tfar = _mm256_min_ps(tfar, t1);
            }
            let tfar = _mm256_mul_ps(tfar, _mm256_set1_ps(ROBUST_EXIT));
            let hit = _mm256_cmp_ps::<_CMP_LE_OQ>(tnear, tfar);
            let mask = _mm256_movemask_ps(hit) as u32;
            if mask == 0 {
                current = stack.pop();
                continue;
            }
            let mut dist = [0.0f32; 8];
            // SAFETY: `dist` is 8 f32s, the 32 bytes an unaligned 256-bit store writes.
            unsafe { _mm256_storeu_ps(dist.as_mut_ptr(), tnear) };
            current = stack::next(&mut stack, mask, V::ORDERED, |lane| {
                (node.child[lane], node.count[lane] as u32, dist[lane])
            });
        }
    }
}
