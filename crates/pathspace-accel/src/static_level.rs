//! The static level: one BVH over the triangles of every mesh whose only representation is
//! its untransformed original. Most of a scene never gets a proxy; tracing it as one hierarchy
//! avoids testing many overlapping object boxes per ray (a room's walls overlap every ray). A
//! group that receives proxies leaves this level and is traced through the top level instead.

use crate::blas::TriangleBvh;
use crate::blas::{Width, build_triangle_bvh_with, intersect_triangle_bvh, occluded_triangle_bvh};
use crate::triangle::TriAccel;
use crate::{GroupId, Hit};
use pathspace_math::Ray;

/// Merged triangles of the static groups.
#[derive(Clone)]
pub struct StaticLevel {
    /// Every mergeable triangle, whether currently merged or not (source for rebuilds).
    source: Vec<TriAccel>,
    /// Which groups are currently merged.
    members: Vec<bool>,
    width: Width,
    bvh: Option<TriangleBvh>,
}

impl StaticLevel {
    /// Build over `source` triangles (each tagged with its group) for `groups` groups.
    pub fn new(source: Vec<TriAccel>, groups: usize, width: Width) -> Self {
        let mut members = vec![false; groups];
        for t in &source {
            members[t.group as usize] = true;
        }
        let mut s = Self {
            source,
            members,
            width,
            bvh: None,
        };
        s.rebuild();
        s
    }

    fn rebuild(&mut self) {
        let tris: Vec<TriAccel> = self
            .source
            .iter()
            .filter(|t| self.members[t.group as usize])
            .copied()
            .collect();
        self.bvh = (!tris.is_empty()).then(|| build_triangle_bvh_with(tris, self.width));
    }

    /// Whether a group is traced here.
    pub fn contains(&self, g: GroupId) -> bool {
        self.members[g.0 as usize]
    }

    /// Take a group out of the merged hierarchy (it is about to get proxies).
    pub fn remove(&mut self, g: GroupId) {
        if std::mem::replace(&mut self.members[g.0 as usize], false) {
            self.rebuild();
        }
    }

    /// Closest hit among merged triangles.
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        intersect_triangle_bvh(self.bvh.as_ref()?, ray).map(|h| Hit {
            t: h.t,
            prim: h.prim(),
            uv: h.uv(),
            group: GroupId(h.group()),
            rep: 0,
        })
    }

    /// Whether a merged triangle blocks the ray.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.bvh
            .as_ref()
            .is_some_and(|bvh| occluded_triangle_bvh(bvh, ray))
    }
}
