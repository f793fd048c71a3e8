//! The top level: the proxy groups. Each group — one object and its proxies — has a joint box
//! over all its representations, a leaf of the static level's tree; the caller decides per ray
//! which representation to test once the ray reaches that box (paper §5.2, appendix A), and
//! this level traces it.

use crate::blas::Bottoms;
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

/// The groups, their representations and boxes (the boxes of the traced ones are leaves of
/// the static level's tree).
#[derive(Clone)]
pub struct TopLevel {
    groups: Vec<Vec<Representation>>,
    /// Each group's representations' world boxes.
    rep_bounds: Vec<Vec<Bounds3>>,
    group_bounds: Vec<Bounds3>,
    /// The groups traced through this level (not merged), in group order.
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
    /// Groups for which `merged` is true are merged triangles of the static level, not traced.
    pub(crate) fn build(
        blas: &Bottoms,
        groups: Vec<Vec<Representation>>,
        merged: &dyn Fn(GroupId) -> bool,
    ) -> Self {
        let mut t = Self {
            groups,
            rep_bounds: vec![],
            group_bounds: vec![],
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

    /// Replace a group's representations; [`Self::rebuild`] brings the boxes up to date.
    pub(crate) fn replace(&mut self, g: GroupId, reps: Vec<Representation>) {
        self.groups[g.0 as usize] = reps;
    }

    /// Recompute the joint boxes and the traced groups (cheap: one entry per object).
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
    }

    /// The traced groups and their joint boxes, in group order: the static level's group
    /// leaves.
    pub(crate) fn traced_boxes(&self) -> Vec<(u32, Bounds3)> {
        (self.traced.iter())
            .map(|&g| (g, self.group_bounds[g as usize]))
            .collect()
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

    /// Closest hit before `t_max` on the representation of group `g` that `choose` picks, once
    /// the ray has reached the group's joint box.
    #[inline(always)]
    pub(crate) fn visit(
        &self,
        blas: &Bottoms,
        ray: &Ray,
        g: GroupId,
        t_max: f32,
        choose: &mut impl FnMut(GroupId, &[Representation]) -> RepChoice,
    ) -> Option<Hit> {
        let reps = &self.groups[g.0 as usize];
        let ri = choose(g, reps)?;
        let rep = &reps[ri as usize];
        let mut local = Self::local_ray(ray, rep);
        local.t_max = t_max;
        let (t, prim, u, v) = blas.get(rep.blas).intersect(&local)?;
        Some(Hit {
            t,
            prim,
            uv: (u, v),
            group: g,
            rep: ri,
        })
    }

    /// Whether the representation of group `g` that `choose` picks blocks the ray, once the
    /// ray has reached the group's joint box.
    #[inline(always)]
    pub(crate) fn visit_occluded(
        &self,
        blas: &Bottoms,
        ray: &Ray,
        g: GroupId,
        choose: &mut impl FnMut(GroupId, &[Representation]) -> RepChoice,
    ) -> bool {
        let reps = &self.groups[g.0 as usize];
        choose(g, reps).is_some_and(|ri| {
            let rep = &reps[ri as usize];
            blas.get(rep.blas).occluded(&Self::local_ray(ray, rep))
        })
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
}
