//! The static level: one BVH over the triangles of every mesh whose only representation is
//! its untransformed original, with the joint box of each group traced through the top level
//! as a leaf of its own. Most of a scene never gets a proxy; tracing it as one hierarchy
//! avoids testing many overlapping object boxes per ray (a room's walls overlap every ray).
//! A group that receives proxies leaves the merged triangles and becomes one of the level's
//! group leaves: a ray that reaches its box asks the top level for the representation it
//! picks there, in the same front-to-back walk as the triangles (one traversal per ray, not
//! one for the triangles and another for the groups).

use crate::blas::TriangleBvh;
use crate::blas::{Width, build_level, intersect_level, occluded_level};
use crate::bvh2::BoxA;
use crate::triangle::TriAccel;
use crate::{GroupId, Hit};
use pathspace_math::glam::Vec3A;
use pathspace_math::{Bounds3, Ray};

/// Merged triangles of the static groups, and the traced groups' boxes.
#[derive(Clone)]
pub struct StaticLevel {
    /// Every mergeable triangle, whether currently merged or not (source for rebuilds).
    source: Vec<TriAccel>,
    /// Which groups are currently merged.
    members: Vec<bool>,
    width: Width,
    bvh: Option<TriangleBvh>,
    /// The traced groups, by leaf slot, with the boxes the tree was built for.
    groups: Vec<(u32, Bounds3)>,
    /// The only thing in the level, a traced group: tested by its box (a tree of one leaf is
    /// visited without a box test, and a ray must pick in a group only once it reaches it).
    lone: Option<(u32, BoxA)>,
    /// The merged triangles changed since the tree was built.
    dirty: bool,
}

impl StaticLevel {
    /// Over `source` triangles (each tagged with its group) for `groups` groups; built by the
    /// first [`Self::sync`].
    pub fn new(source: Vec<TriAccel>, groups: usize, width: Width) -> Self {
        let mut members = vec![false; groups];
        for t in &source {
            members[t.group as usize] = true;
        }
        Self {
            source,
            members,
            width,
            bvh: None,
            groups: vec![],
            lone: None,
            dirty: true,
        }
    }

    /// Bring the tree up to date with the merged groups and the traced groups' boxes
    /// (`traced`: group and joint box): rebuilt where the merged triangles or the traced
    /// groups changed, refitted where only the boxes moved (a proxy dragged in the editor,
    /// which must not rebuild the scene's static triangles).
    pub fn sync(&mut self, traced: Vec<(u32, Bounds3)>) {
        if !self.dirty && traced == self.groups {
            return;
        }
        let same_groups = self.groups.len() == traced.len()
            && self.groups.iter().zip(&traced).all(|(a, b)| a.0 == b.0);
        if !self.dirty && same_groups {
            if let Some(bvh) = &mut self.bvh {
                bvh.refit_groups(&traced.iter().map(|g| g.1).collect::<Vec<_>>());
            }
            if let Some((_, b)) = &mut self.lone {
                *b = BoxA::new(&traced[0].1);
            }
            self.groups = traced;
            return;
        }
        let tris: Vec<TriAccel> = self
            .source
            .iter()
            .filter(|t| self.members[t.group as usize])
            .copied()
            .collect();
        self.lone = None;
        self.bvh = None;
        if tris.is_empty() && traced.len() == 1 {
            self.lone = Some((traced[0].0, BoxA::new(&traced[0].1)));
        } else if !tris.is_empty() || !traced.is_empty() {
            let boxes: Vec<Bounds3> = traced.iter().map(|g| g.1).collect();
            self.bvh = Some(build_level(tris, &boxes, self.width));
        }
        self.groups = traced;
        self.dirty = false;
    }

    /// Whether a group is traced here.
    pub fn contains(&self, g: GroupId) -> bool {
        self.members[g.0 as usize]
    }

    /// Take a group out of the merged triangles (it is about to get proxies); the next
    /// [`Self::sync`] rebuilds the tree.
    pub fn remove(&mut self, g: GroupId) {
        self.dirty |= std::mem::replace(&mut self.members[g.0 as usize], false);
    }

    /// Closest hit among merged triangles; `group(g, t_max)` is asked in each traced group
    /// whose box the ray reaches before `t_max` and returns the group's hit closer than that.
    #[inline(always)]
    pub fn intersect(
        &self,
        ray: &Ray,
        mut group: impl FnMut(GroupId, f32) -> Option<Hit>,
    ) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut visit = |g: GroupId, t_max: f32| {
            if let Some(h) = group(g, t_max) {
                best = Some(h);
                return Some(h.t);
            }
            Some(t_max)
        };
        let near = match (&self.bvh, &self.lone) {
            (Some(bvh), _) => intersect_level(bvh, ray, |slot, t_max| {
                visit(GroupId(self.groups[slot as usize].0), t_max)
            })
            .map(|h| Hit {
                t: h.t,
                prim: h.prim(),
                uv: h.uv(),
                group: GroupId(h.group()),
                rep: 0,
            }),
            (None, Some((g, b))) => {
                if reaches(b, ray) {
                    visit(GroupId(*g), ray.t_max);
                }
                None
            }
            (None, None) => None,
        };
        // Each hit found shortened the query, so the later one is the closer.
        match (near, best) {
            (Some(n), Some(b)) => Some(if b.t < n.t { b } else { n }),
            (n, b) => n.or(b),
        }
    }

    /// Whether a merged triangle blocks the ray, or a traced group does: `blocked(g)` is asked
    /// in each traced group whose box the ray reaches.
    #[inline(always)]
    pub fn occluded(&self, ray: &Ray, mut blocked: impl FnMut(GroupId) -> bool) -> bool {
        match (&self.bvh, &self.lone) {
            (Some(bvh), _) => occluded_level(bvh, ray, |slot, t_max| {
                (!blocked(GroupId(self.groups[slot as usize].0))).then_some(t_max)
            }),
            (None, Some((g, b))) => reaches(b, ray) && blocked(GroupId(*g)),
            (None, None) => false,
        }
    }
}

/// Whether the ray enters the box before its t_max.
#[inline(always)]
fn reaches(b: &BoxA, ray: &Ray) -> bool {
    let inv_d = Vec3A::from(ray.d).recip();
    b.hit(Vec3A::from(ray.o), inv_d, ray.t_max).is_some()
}
