//! The top level: a binned-SAH BVH over proxy groups. Each leaf entry is a group — one object
//! and its proxies — with a joint box over all its representations; the caller decides per ray
//! which representation to test once the ray reaches that box (paper §5.2, appendix A).

use crate::blas::Blas;
use crate::{Hit, RepChoice};
use pathspace_math::{Bounds3, Ray, Transform, Vec3};
use pathspace_scene::ObjectId;

/// Index of a group (one per scene shape, in scene order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct GroupId(pub u32);

/// One way to show a group's object: the original or a proxy (an affine copy sharing the BLAS).
#[derive(Clone, Debug, PartialEq)]
pub struct Representation {
    /// The bottom level it instances.
    pub blas: u32,
    /// Object → world; `None` when the BLAS is already in world space.
    pub to_world: Option<Transform>,
    /// Object id that paths record when they hit this representation.
    pub object: ObjectId,
    /// Scene shape whose material and emission apply.
    pub shape: u32,
}

#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Bounds3,
    /// Leaf: first entry in `order`; interior: index of the second child (the first follows).
    offset: u32,
    /// Number of groups in a leaf; 0 for interior nodes.
    count: u32,
}

/// Top-level BVH over groups.
pub struct TopLevel {
    groups: Vec<Vec<Representation>>,
    group_bounds: Vec<Bounds3>,
    nodes: Vec<Node>,
    order: Vec<u32>,
}

const BINS: usize = 12;
const MAX_LEAF: usize = 2;

fn rep_bounds(blas: &[Blas], rep: &Representation) -> Bounds3 {
    let b = blas[rep.blas as usize].bounds();
    match &rep.to_world {
        None => b,
        Some(t) => Bounds3::from_points((0..8).map(|i| {
            t.point(Vec3::new(
                if i & 1 == 0 { b.min.x } else { b.max.x },
                if i & 2 == 0 { b.min.y } else { b.max.y },
                if i & 4 == 0 { b.min.z } else { b.max.z },
            ))
        })),
    }
}

impl TopLevel {
    /// Build over groups of representations.
    pub fn build(blas: &[Blas], groups: Vec<Vec<Representation>>) -> Self {
        let mut t = Self { groups, group_bounds: vec![], nodes: vec![], order: vec![] };
        t.rebuild(blas);
        t
    }

    /// Representations of a group.
    pub fn group(&self, g: GroupId) -> &[Representation] {
        &self.groups[g.0 as usize]
    }

    /// Number of groups.
    pub fn group_count(&self) -> usize {
        self.groups.len()
    }

    /// Joint world box of a group.
    pub fn group_bounds(&self, g: GroupId) -> Bounds3 {
        self.group_bounds[g.0 as usize]
    }

    /// World bounds of everything.
    pub fn bounds(&self) -> Bounds3 {
        self.nodes.first().map_or(Bounds3::EMPTY, |n| n.bounds)
    }

    /// Replace a group's representations and rebuild the hierarchy.
    pub fn set_representations(&mut self, blas: &[Blas], g: GroupId, reps: Vec<Representation>) {
        self.groups[g.0 as usize] = reps;
        self.rebuild(blas);
    }

    /// Recompute joint boxes and rebuild the tree (cheap: one entry per object).
    pub fn rebuild(&mut self, blas: &[Blas]) {
        self.group_bounds = self.groups.iter().map(|reps| reps.iter().fold(Bounds3::EMPTY, |b, r| b.union(rep_bounds(blas, r)))).collect();
        self.order = (0..self.groups.len() as u32).filter(|&g| !self.group_bounds[g as usize].is_empty()).collect();
        self.nodes.clear();
        if !self.order.is_empty() {
            let n = self.order.len();
            self.build_node(0, n);
        }
    }

    fn build_node(&mut self, start: usize, end: usize) -> usize {
        let gb = &self.group_bounds;
        let bounds = self.order[start..end].iter().fold(Bounds3::EMPTY, |b, &g| b.union(gb[g as usize]));
        let index = self.nodes.len();
        self.nodes.push(Node { bounds, offset: start as u32, count: (end - start) as u32 });
        if end - start <= MAX_LEAF {
            return index;
        }
        let centroids = Bounds3::from_points(self.order[start..end].iter().map(|&g| gb[g as usize].center()));
        let axis = centroids.max_axis();
        let (lo, ext) = (centroids.min[axis], centroids.diagonal()[axis]);
        let mid = if ext <= 0.0 {
            (start + end) / 2
        } else {
            // Binned SAH (Wald 2007).
            let bin_of = |g: u32| (((gb[g as usize].center()[axis] - lo) / ext * BINS as f32) as usize).min(BINS - 1);
            let mut bins = [(Bounds3::EMPTY, 0usize); BINS];
            for &g in &self.order[start..end] {
                let b = &mut bins[bin_of(g)];
                b.0 = b.0.union(gb[g as usize]);
                b.1 += 1;
            }
            let mut best = (f32::INFINITY, 1);
            for split in 1..BINS {
                let (l, r) = bins.split_at(split);
                let fold = |s: &[(Bounds3, usize)]| s.iter().fold((Bounds3::EMPTY, 0), |a, b| (a.0.union(b.0), a.1 + b.1));
                let ((lb, lc), (rb, rc)) = (fold(l), fold(r));
                if lc == 0 || rc == 0 {
                    continue;
                }
                let cost = lb.surface_area() * lc as f32 + rb.surface_area() * rc as f32;
                if cost < best.0 {
                    best = (cost, split);
                }
            }
            let split = best.1;
            let part = &mut self.order[start..end];
            let mut i = 0;
            for j in 0..part.len() {
                if bin_of(part[j]) < split {
                    part.swap(i, j);
                    i += 1;
                }
            }
            if i == 0 || i == part.len() { (start + end) / 2 } else { start + i }
        };
        self.build_node(start, mid);
        let right = self.build_node(mid, end);
        self.nodes[index].offset = right as u32;
        self.nodes[index].count = 0;
        index
    }

    /// Walk the tree, calling `leaf(group, ray_t_max)` for each group whose joint box the ray
    /// reaches; `leaf` returns a new t_max (closest hit) or `None` to stop (any hit).
    #[inline]
    fn traverse(&self, ray: &Ray, mut leaf: impl FnMut(GroupId, f32) -> Option<f32>) {
        if self.nodes.is_empty() {
            return;
        }
        let inv_d = ray.d.recip();
        let mut t_max = ray.t_max;
        let mut stack = [(0u32, 0.0f32); 64];
        let mut sp = 0;
        let probe = |b: &Bounds3, t_max: f32| b.intersect(&Ray::with_t_max(ray.o, ray.d, t_max), inv_d);
        let Some(t0) = probe(&self.nodes[0].bounds, t_max) else { return };
        stack[sp] = (0, t0);
        sp += 1;
        while sp > 0 {
            sp -= 1;
            let (ni, t_enter) = stack[sp];
            if t_enter > t_max {
                continue;
            }
            let node = &self.nodes[ni as usize];
            if node.count > 0 {
                for &g in &self.order[node.offset as usize..(node.offset + node.count) as usize] {
                    if probe(&self.group_bounds[g as usize], t_max).is_some() {
                        match leaf(GroupId(g), t_max) {
                            Some(t) => t_max = t,
                            None => return,
                        }
                    }
                }
                continue;
            }
            let (a, b) = (ni + 1, node.offset);
            let ta = probe(&self.nodes[a as usize].bounds, t_max);
            let tb = probe(&self.nodes[b as usize].bounds, t_max);
            // Push the far child first so the near one is visited first.
            let mut push = |n: u32, t: Option<f32>| {
                if let Some(t) = t {
                    stack[sp] = (n, t);
                    sp += 1;
                }
            };
            match (ta, tb) {
                (Some(x), Some(y)) if x <= y => {
                    push(b, tb);
                    push(a, ta);
                }
                _ => {
                    push(a, ta);
                    push(b, tb);
                }
            }
        }
    }

    fn local_ray(ray: &Ray, rep: &Representation) -> Ray {
        match &rep.to_world {
            None => *ray,
            Some(t) => Ray::with_t_max(t.inv.transform_point3(ray.o), t.inv.transform_vector3(ray.d), ray.t_max),
        }
    }

    /// Closest hit.
    pub fn intersect(&self, blas: &[Blas], ray: &Ray, choose: &mut impl FnMut(GroupId, &[Representation]) -> RepChoice) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        self.traverse(ray, |g, t_max| {
            let reps = &self.groups[g.0 as usize];
            if let Some(ri) = choose(g, reps) {
                let rep = &reps[ri as usize];
                let mut local = Self::local_ray(ray, rep);
                local.t_max = t_max;
                if let Some((t, prim, u, v)) = blas[rep.blas as usize].intersect(&local) {
                    best = Some(Hit { t, prim, uv: (u, v), group: g, rep: ri });
                    return Some(t);
                }
            }
            Some(t_max)
        });
        best
    }

    /// Any hit before `ray.t_max`.
    pub fn occluded(&self, blas: &[Blas], ray: &Ray, choose: &mut impl FnMut(GroupId, &[Representation]) -> RepChoice) -> bool {
        let mut hit = false;
        self.traverse(ray, |g, t_max| {
            let reps = &self.groups[g.0 as usize];
            if let Some(ri) = choose(g, reps) {
                let rep = &reps[ri as usize];
                if blas[rep.blas as usize].occluded(&Self::local_ray(ray, rep)) {
                    hit = true;
                    return None;
                }
            }
            Some(t_max)
        });
        hit
    }
}
