//! The top level: a BVH over proxy groups. Each leaf entry is a group — one object
//! and its proxies — with a joint box over all its representations; the caller decides per ray
//! which representation to test once the ray reaches that box (paper §5.2, appendix A).

use crate::blas::Bottoms;
use crate::bvh2::{BoxA, Bvh2};
use crate::bvh4::Bvh4;
use crate::{Hit, RepChoice};
use pathspace_math::glam::Vec3A;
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

/// The top level's tree over the traced groups.
#[derive(Clone)]
enum GroupTree {
    /// Everything is in the merged static level (no proxies, moves or shadow links).
    Empty,
    /// One group (often an analytic shape): its joint box alone. (A wide tree of one group
    /// is a bare leaf, which its traversal visits without testing the box, and a ray must
    /// pick in a group only once it reaches that box.)
    One(u32, BoxA),
    /// Four-wide: a scene has a handful of traced groups, whose boxes one node tests together.
    Wide(Bvh4),
}

/// Top-level BVH over groups.
#[derive(Clone)]
pub struct TopLevel {
    groups: Vec<Vec<Representation>>,
    /// Each group's representations' world boxes.
    rep_bounds: Vec<Vec<Bounds3>>,
    group_bounds: Vec<Bounds3>,
    /// Tree over the traced groups; its primitive `k` is group `traced[k]`.
    tree: GroupTree,
    traced: Vec<u32>,
    world: Bounds3,
}

fn rep_bounds(blas: &Bottoms, rep: &Representation) -> Bounds3 {
    let b = blas.bounds(rep.blas);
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
    /// Groups for which `merged` is true are traced elsewhere and left out of the tree.
    pub(crate) fn build(
        blas: &Bottoms,
        groups: Vec<Vec<Representation>>,
        merged: &dyn Fn(GroupId) -> bool,
    ) -> Self {
        let mut t = Self {
            groups,
            rep_bounds: vec![],
            group_bounds: vec![],
            tree: GroupTree::Empty,
            traced: vec![],
            world: Bounds3::EMPTY,
        };
        t.rebuild(blas, merged);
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

    /// World box of representation `ri` of group `g` (empty when there is none).
    pub fn representation_bounds(&self, g: GroupId, ri: u16) -> Bounds3 {
        (self.rep_bounds.get(g.0 as usize))
            .and_then(|b| b.get(ri as usize))
            .copied()
            .unwrap_or(Bounds3::EMPTY)
    }

    /// Joint world box of a group.
    pub fn group_bounds(&self, g: GroupId) -> Bounds3 {
        self.group_bounds[g.0 as usize]
    }

    /// World bounds of everything.
    pub fn bounds(&self) -> Bounds3 {
        self.world
    }

    /// Replace a group's representations and rebuild the hierarchy.
    pub(crate) fn set_representations(
        &mut self,
        blas: &Bottoms,
        g: GroupId,
        reps: Vec<Representation>,
        merged: &dyn Fn(GroupId) -> bool,
    ) {
        self.groups[g.0 as usize] = reps;
        self.rebuild(blas, merged);
    }

    /// Recompute joint boxes and rebuild the tree (cheap: one entry per object).
    pub(crate) fn rebuild(&mut self, blas: &Bottoms, merged: &dyn Fn(GroupId) -> bool) {
        self.rep_bounds = (self.groups.iter())
            .map(|reps| reps.iter().map(|r| rep_bounds(blas, r)).collect())
            .collect();
        self.group_bounds = (self.rep_bounds.iter())
            .map(|b| b.iter().fold(Bounds3::EMPTY, |a, b| a.union(*b)))
            .collect();
        self.world = self
            .group_bounds
            .iter()
            .fold(Bounds3::EMPTY, |a, b| a.union(*b));
        self.traced = (0..self.groups.len() as u32)
            .filter(|&g| !self.group_bounds[g as usize].is_empty() && !merged(GroupId(g)))
            .collect();
        let boxes: Vec<Bounds3> = self
            .traced
            .iter()
            .map(|&g| self.group_bounds[g as usize])
            .collect();
        self.tree = match self.traced[..] {
            [] => GroupTree::Empty,
            [g] => GroupTree::One(g, BoxA::new(&boxes[0])),
            // One group per leaf: the leaf's box is the group's joint box.
            _ => GroupTree::Wide(Bvh4::from_bvh2(&Bvh2::build(&boxes, 1))),
        };
    }

    /// Walk the tree, calling `leaf(group, ray_t_max)` for each group whose joint box the ray
    /// reaches; `leaf` returns a new t_max (closest hit) or `None` to stop (any hit).
    #[inline(always)]
    fn traverse(&self, ray: &Ray, mut leaf: impl FnMut(GroupId, f32) -> Option<f32>) {
        match &self.tree {
            GroupTree::Empty => {}
            GroupTree::One(g, b) => {
                let inv_d = Vec3A::from(ray.d).recip();
                if b.hit(Vec3A::from(ray.o), inv_d, ray.t_max).is_some() {
                    leaf(GroupId(*g), ray.t_max);
                }
            }
            GroupTree::Wide(bvh) => self.traverse_wide(bvh, ray, leaf),
        }
    }

    /// [`Self::traverse`] through the wide tree, out of line: its traversal stack takes a
    /// large frame, which the one-group case (every ray of a scene without proxies, where an
    /// analytic shape is the only traced group) would otherwise set up on each ray.
    #[inline(never)]
    fn traverse_wide(
        &self,
        bvh: &Bvh4,
        ray: &Ray,
        mut leaf: impl FnMut(GroupId, f32) -> Option<f32>,
    ) {
        bvh.traverse(ray, |k, t_max| {
            leaf(GroupId(self.traced[k as usize]), t_max)
        })
    }

    fn local_ray(ray: &Ray, rep: &Representation) -> Ray {
        match &rep.to_world {
            None => *ray,
            Some(t) => Ray::with_t_max(
                t.inv.transform_point3(ray.o),
                t.inv.transform_vector3(ray.d),
                ray.t_max,
            ),
        }
    }

    /// Closest hit.
    pub(crate) fn intersect(
        &self,
        blas: &Bottoms,
        ray: &Ray,
        choose: &mut impl FnMut(GroupId, &[Representation]) -> RepChoice,
    ) -> Option<Hit> {
        if self.traced.is_empty() {
            return None;
        }
        let mut best: Option<Hit> = None;
        self.traverse(ray, |g, t_max| {
            let reps = &self.groups[g.0 as usize];
            if let Some(ri) = choose(g, reps) {
                let rep = &reps[ri as usize];
                let mut local = Self::local_ray(ray, rep);
                local.t_max = t_max;
                if let Some((t, prim, u, v)) = blas.get(rep.blas).intersect(&local) {
                    best = Some(Hit {
                        t,
                        prim,
                        uv: (u, v),
                        group: g,
                        rep: ri,
                    });
                    return Some(t);
                }
            }
            Some(t_max)
        });
        best
    }

    /// Closest hit on representation `ri` of group `g` alone.
    pub(crate) fn intersect_representation(
        &self,
        blas: &Bottoms,
        ray: &Ray,
        g: GroupId,
        ri: u16,
    ) -> Option<Hit> {
        let rep = self.groups.get(g.0 as usize)?.get(ri as usize)?;
        let (t, prim, u, v) = blas.get(rep.blas).intersect(&Self::local_ray(ray, rep))?;
        Some(Hit {
            t,
            prim,
            uv: (u, v),
            group: g,
            rep: ri,
        })
    }

    /// Any hit before `ray.t_max`.
    pub(crate) fn occluded(
        &self,
        blas: &Bottoms,
        ray: &Ray,
        choose: &mut impl FnMut(GroupId, &[Representation]) -> RepChoice,
    ) -> bool {
        if self.traced.is_empty() {
            return false;
        }
        let mut hit = false;
        self.traverse(ray, |g, t_max| {
            let reps = &self.groups[g.0 as usize];
            if let Some(ri) = choose(g, reps) {
                let rep = &reps[ri as usize];
                if blas.get(rep.blas).occluded(&Self::local_ray(ray, rep)) {
                    hit = true;
                    return None;
                }
            }
            Some(t_max)
        });
        hit
    }
}
