//! Ray acceleration: one bottom-level structure per shape (a BVH over a mesh's triangles, or an
//! analytic sphere / disk), and a static level: one tree over the merged triangles of the
//! meshes nobody edits and the joint boxes of the *proxy groups*, which the top level keeps.
//!
//! A group is one object together with its proxies: it has a joint box over all its
//! representations, and a ray that reaches that box asks the caller which representation to
//! test. Primary rays and unedited scenes always test representation 0, the original. Moving a
//! proxy refits the boxes above its group's leaf; the merged triangles are not rebuilt.

mod blas;
pub mod bvh2;
pub mod bvh4;
#[cfg(target_arch = "x86_64")]
pub mod bvh8;
mod refit;
mod stack;
mod static_level;
mod tlas;
mod triangle;

pub use blas::{Blas, Width};
pub use tlas::{GroupId, Representation, TopLevel};

use blas::Bottoms;
use pathspace_math::{Bounds3, Ray, Transform};
use pathspace_scene::{ObjectId, Scene, Shape};
use static_level::StaticLevel;
use triangle::TriAccel;

/// The closest intersection found along a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter of the hit.
    pub t: f32,
    /// Triangle index within the mesh (0 for analytic shapes).
    pub prim: u32,
    /// Barycentric coordinates (b1, b2) for triangles; unused for analytic shapes.
    pub uv: (f32, f32),
    /// The group (object) that was hit.
    pub group: GroupId,
    /// Which representation of the group (0 = original).
    pub rep: u16,
}

/// Which representation of a group a ray should test.
pub type RepChoice = Option<u16>;

/// Ray queries over a whole scene. Cloning shares the bottom levels (geometry is never
/// copied); the merged static level and the top level are copied.
#[derive(Clone)]
pub struct Accel {
    blas: std::sync::Arc<Bottoms>,
    merged: StaticLevel,
    top: TopLevel,
}

impl Accel {
    /// Build the bottom levels of every shape and a top level with one group per shape.
    pub fn build(scene: &Scene) -> Self {
        Self::build_with(scene, Width::Best)
    }

    /// [`Self::build`] with a chosen width for the triangle hierarchies (benchmarks, tests).
    pub fn build_with(scene: &Scene, width: Width) -> Self {
        let reps = scene
            .shapes
            .iter()
            .enumerate()
            .map(|(i, s)| {
                vec![Representation {
                    blas: i as u32,
                    to_world: None,
                    object: s.object,
                    shape: i as u32,
                }]
            })
            .collect();
        let source: Vec<TriAccel> = scene
            .shapes
            .iter()
            .enumerate()
            .filter_map(|(g, s)| match &s.shape {
                Shape::Mesh(m) => Some((g, m)),
                _ => None,
            })
            .flat_map(|(g, m)| {
                (0..m.triangle_count())
                    .map(move |i| TriAccel::new(m.triangle(i), i as u32, g as u32))
            })
            .collect();
        // Each shape's own tree is built when its group leaves the merged level (or when first
        // traced through the top level: the analytic shapes, which cost nothing to build).
        let blas = std::sync::Arc::new(Bottoms::new(
            scene.shapes.iter().map(|s| s.shape.clone()).collect(),
            width,
        ));
        let mut merged = StaticLevel::new(source, scene.shapes.len(), width);
        let top = TopLevel::build(&blas, reps, &|g| merged.contains(g));
        merged.sync(top.traced_boxes());
        Self { blas, merged, top }
    }

    /// Bottom-level structure of shape `i`.
    pub fn blas(&self, i: usize) -> &Blas {
        self.blas.get(i as u32)
    }

    /// The top level (groups and their representations).
    pub fn top_level(&self) -> &TopLevel {
        &self.top
    }

    /// Replace the representations of a group and rebuild the top level (a group that was
    /// traced already is refitted in the static level, not rebuilt).
    pub fn set_representations(&mut self, group: GroupId, reps: Vec<Representation>) {
        self.update(vec![(group, reps)], []);
    }

    /// Trace group `group` through the top level (out of the merged static hierarchy), so that
    /// queries can skip or choose it.
    pub fn make_dynamic(&mut self, group: GroupId) {
        self.update(vec![], [group]);
    }

    /// [`Self::set_representations`] for each of `reps` and [`Self::make_dynamic`] for each of
    /// `dynamic`, with one rebuild of the levels for all of them.
    pub fn update(
        &mut self,
        reps: Vec<(GroupId, Vec<Representation>)>,
        dynamic: impl IntoIterator<Item = GroupId>,
    ) {
        let mut changed = false;
        for (group, reps) in reps {
            if reps.len() != 1 || reps[0].to_world.is_some() {
                self.merged.remove(group);
            }
            self.build_bottoms(&reps);
            self.top.replace(group, reps);
            changed = true;
        }
        for group in dynamic {
            if self.merged.contains(group) {
                self.merged.remove(group);
                self.build_bottoms(self.top.group(group));
                changed = true;
            }
        }
        if changed {
            let merged = &self.merged;
            self.top.rebuild(&self.blas, &|g| merged.contains(g));
            self.merged.sync(self.top.traced_boxes());
        }
    }

    /// Build the bottom levels of representations now, on the thread that edits the scene,
    /// rather than in the first ray that meets them.
    fn build_bottoms(&self, reps: &[Representation]) {
        for r in reps {
            self.blas.get(r.blas);
        }
    }

    /// The representation that a hit belongs to.
    pub fn representation(&self, hit: &Hit) -> &Representation {
        &self.top.group(hit.group)[hit.rep as usize]
    }

    /// Object → world transform of the hit's representation (`None` = identity).
    pub fn hit_transform(&self, hit: &Hit) -> Option<&Transform> {
        self.representation(hit).to_world.as_ref()
    }

    /// Object hit.
    pub fn hit_object(&self, hit: &Hit) -> ObjectId {
        self.representation(hit).object
    }

    /// World bounds of everything.
    pub fn bounds(&self) -> Bounds3 {
        self.top.bounds()
    }

    /// Whether a group is traced in the merged static hierarchy (it has no proxies).
    pub fn is_static(&self, g: GroupId) -> bool {
        self.merged.contains(g)
    }

    /// Closest hit, testing only original representations.
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.intersect_with(ray, &mut |_, _| Some(0))
    }

    /// Closest hit, asking `choose(group, representations)` which representation to test when the
    /// ray reaches a group's joint box.
    #[inline(always)]
    pub fn intersect_with(
        &self,
        ray: &Ray,
        choose: &mut impl FnMut(GroupId, &[Representation]) -> RepChoice,
    ) -> Option<Hit> {
        let (top, blas) = (&self.top, &*self.blas);
        self.merged
            .intersect(ray, |g, t_max| top.visit(blas, ray, g, t_max, choose))
    }

    /// Closest hit on representation `rep` of group `g` alone, whatever else lies in front.
    pub fn intersect_representation(&self, ray: &Ray, g: GroupId, rep: u16) -> Option<Hit> {
        self.top.intersect_representation(&self.blas, ray, g, rep)
    }

    /// Whether anything blocks the ray before `ray.t_max` (originals only).
    #[inline(always)]
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.occluded_with(ray, &mut |_, _| Some(0))
    }

    /// Whether anything blocks the ray, choosing representations like [`Self::intersect_with`].
    #[inline(always)]
    pub fn occluded_with(
        &self,
        ray: &Ray,
        choose: &mut impl FnMut(GroupId, &[Representation]) -> RepChoice,
    ) -> bool {
        let (top, blas) = (&self.top, &*self.blas);
        self.merged
            .occluded(ray, |g| top.visit_occluded(blas, ray, g, choose))
    }
}

#[cfg(test)]
mod tests;
