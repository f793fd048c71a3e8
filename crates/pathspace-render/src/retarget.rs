//! Path retargeting at render time (paper §5.1, DESIGN.md "Edits"): which retarget edits of a
//! frame apply at a vertex, applied one after another in stack order, and the re-tracing of a
//! moved segment — straight, or bent along a quadratic curve through a control point (paper
//! fig. 5). Shared by every estimator that builds sub-paths in an edit's direction: SPPM's photon
//! and eye passes, the light tracer (light side) and the path tracer (eye side).
//!
//! The vertex that completes a filter is tested before it scatters (its own lobe is sampled only
//! after it has, or has not, moved), so it is tested as a *probe*: with a token for each lobe its
//! BSDF has (kind and event), and a filter completes there when it completes with any of them.
//! `D^R_floor@P` and `D_floor@P` therefore both move photons landing on a diffuse floor, and
//! `G_floor` those landing on a glossy one.

use crate::bsdf::{Bsdf, Lobe};
use crate::interaction::SurfaceInteraction;
use crate::layers::lobe_token;
use crate::scene::RenderScene;
use pathspace_edit::{FrameEdit, FrameEdits, RetargetMode, Side};
use pathspace_math::ray::spawn_ray;
use pathspace_math::{Mat4, Ray, Vec3};
use pathspace_paths::{Direction, MatchState, RegionBits, Token};
use pathspace_scene::ObjectId;

/// A vertex as a retarget filter sees it before it scatters: its object and the lobes it could
/// scatter by.
#[derive(Clone, Copy, Debug)]
pub struct Probe {
    /// The object hit.
    pub object: ObjectId,
    /// The lobes of its BSDF.
    pub lobes: &'static [Lobe],
}

impl Probe {
    /// The probe of a vertex on `object` with BSDF `bsdf`.
    #[inline]
    pub fn new(object: ObjectId, bsdf: &Bsdf) -> Self {
        Self {
            object,
            lobes: bsdf.lobes(),
        }
    }
}

/// A bend: control point and number of straight pieces.
pub type Bend = Option<(Vec3, u32)>;

/// What retargeting did to a vertex.
pub enum Retargeted {
    /// No edit applies there.
    Untouched,
    /// Some edit applied; `moved`: the vertex is now the first hit of the re-traced segment.
    /// Where every map that applied was the identity the vertex stays, but the path still
    /// counts as retargeted, so that the estimators that exclude and the ones that add
    /// retargeted paths agree on the set, whatever the transform.
    Touched {
        /// Whether the vertex moved.
        moved: bool,
    },
    /// The re-traced segment left the scene.
    Lost,
}

/// One side's retarget edits of a frame, ready to test vertices.
#[derive(Clone, Copy, Debug)]
pub struct Retargets<'a> {
    /// The frame's edits (their filters step the sub-path's state).
    pub edits: &'a FrameEdits,
    dir: Direction,
    /// Bit i: edit i is a retarget on this side.
    mask: u64,
}

impl<'a> Retargets<'a> {
    /// The retargets of `edits` on `side`; `None` when there are none.
    pub fn new(edits: &'a FrameEdits, side: Side) -> Option<Self> {
        let mask = edits.retargets_on(side);
        let dir = match side {
            Side::Light => Direction::FromLight,
            Side::Eye => Direction::FromEye,
        };
        (mask != 0).then_some(Self { edits, dir, mask })
    }

    /// State of a sub-path that begins with `first` (its light or the eye).
    #[inline]
    pub fn start(&self, first: Token) -> MatchState {
        let f = &self.edits.filters;
        f.step(self.dir, f.start(self.dir), first)
    }

    /// Whether some edit could still move a later vertex of a sub-path in state `s`.
    #[inline]
    pub fn may_apply_later(&self, s: MatchState) -> bool {
        self.edits.filters.may_ever_complete(self.dir, s) & self.mask != 0
    }

    /// The filters' regions that contain `p`.
    #[inline]
    pub fn regions(&self, p: Vec3) -> RegionBits {
        self.edits.regions_at(self.dir, p)
    }

    /// Consume a vertex with token `t` in the regions `rb`.
    #[inline]
    pub fn step_in(&self, s: MatchState, t: Token, rb: RegionBits) -> MatchState {
        self.edits.filters.step_in(self.dir, s, t, rb)
    }

    /// Consume a vertex with token `t` at `p`.
    #[inline]
    pub fn step(&self, s: MatchState, t: Token, p: Vec3) -> MatchState {
        self.step_in(s, t, self.regions(p))
    }

    /// The first retarget edit from index `from` on (stack order) that applies at a vertex with
    /// probe token `probe` at `p` (in the filters' regions `rb`) after state `s`: its index, map
    /// and bend.
    fn applicable(
        &self,
        s: MatchState,
        probe: Probe,
        (p, rb): (Vec3, RegionBits),
        from: usize,
    ) -> Option<(usize, &'a Mat4, Bend)> {
        let f = &self.edits.filters;
        if f.may_complete(self.dir, s) & self.mask & (u64::MAX << from.min(63)) == 0 {
            return None;
        }
        let done = probe.lobes.iter().fold(0u64, |m, &lobe| {
            let t = lobe_token(lobe, probe.object);
            m | f.completed(self.dir, self.step_in(s, t, rb))
        });
        let mut m = done & self.mask & (u64::MAX << from.min(63));
        while m != 0 {
            let i = m.trailing_zeros() as usize;
            m &= m - 1;
            let Some((
                _,
                FrameEdit::Retarget {
                    mode,
                    region,
                    transform,
                    bend,
                    ..
                },
            )) = self.edits.edits.get(i)
            else {
                continue;
            };
            if *mode == RetargetMode::Region
                && !region.is_some_and(|r| self.edits.regions[r].contains(p))
            {
                continue;
            }
            return Some((i, transform, *bend));
        }
        None
    }

    /// Whether some edit would move a vertex (`probe` at `p`, after state `s`).
    #[inline]
    pub fn touches(&self, s: MatchState, probe: Probe, p: Vec3) -> bool {
        self.applicable(s, probe, (p, self.regions(p)), 0).is_some()
    }

    /// Whether some edit would move a vertex of the sub-path that starts with `first` and goes
    /// on through `vertices` (probe, token of the lobe sampled there, position), in this
    /// side's reading order.
    pub fn touches_path(
        &self,
        first: Token,
        vertices: impl Iterator<Item = (Probe, Token, Vec3)>,
    ) -> bool {
        let mut s = self.start(first);
        for (probe, token, p) in vertices {
            let rb = self.regions(p);
            if self.applicable(s, probe, (p, rb), 0).is_some() {
                return true;
            }
            s = self.step_in(s, token, rb);
        }
        false
    }

    /// Apply the edits to vertex `si` with BSDF `bsdf`, reached from `prev` (position, normal;
    /// a zero normal for points in free space such as point lights and the pinhole): each
    /// applicable edit, in stack order, maps the current vertex x to y = T(x), re-aims the
    /// segment from `prev` at y and lands at the first hit, where the later edits are tested in
    /// turn. A moved vertex replaces `si` and `bsdf` (`bsdf_at` gives a re-traced hit's). Also
    /// returns the filters' regions at the vertex the path goes on from where they were
    /// needed, for its next step.
    pub fn apply(
        &self,
        scene: &RenderScene,
        s: MatchState,
        si: &mut SurfaceInteraction,
        bsdf: &mut Bsdf,
        prev: (Vec3, Vec3),
        bsdf_at: &dyn Fn(&SurfaceInteraction) -> Bsdf,
    ) -> (Retargeted, Option<RegionBits>) {
        // No vertex here can complete a filter: nothing to test (the common case).
        if self.edits.filters.may_complete(self.dir, s) & self.mask == 0 {
            return (Retargeted::Untouched, None);
        }
        let (mut from, mut touched, mut moved) = (0, false, false);
        loop {
            let rb = self.regions(si.p);
            let probe = Probe::new(si.object, bsdf);
            let Some((i, t, bend)) = self.applicable(s, probe, (si.p, rb), from) else {
                let r = if touched {
                    Retargeted::Touched { moved }
                } else {
                    Retargeted::Untouched
                };
                return (r, Some(rb));
            };
            from = i + 1;
            touched = true;
            let target = t.transform_point3(si.p);
            // An identity map leaves the vertex (and the image) exactly as it was.
            if target == si.p {
                continue;
            }
            match retrace(scene, prev, target, bend) {
                Some(hit) => {
                    *bsdf = bsdf_at(&hit);
                    *si = hit;
                    moved = true;
                }
                None => return (Retargeted::Lost, None),
            }
        }
    }
}

/// Trace from `prev` (position, normal) towards `target`, straight or along a quadratic curve
/// through the bend's control point; the first hit, which need not be at the target (an
/// occluder catches the segment, an empty target lets it fly on).
pub fn retrace(
    scene: &RenderScene,
    prev: (Vec3, Vec3),
    target: Vec3,
    bend: Bend,
) -> Option<SurfaceInteraction> {
    let (a, n) = prev;
    let start = |d: Vec3| {
        if n == Vec3::ZERO {
            Ray::new(a, d)
        } else {
            spawn_ray(a, n, d)
        }
    };
    let Some((control, pieces)) = bend.filter(|b| b.1 > 1) else {
        let d = (target - a).try_normalize()?;
        return scene.intersect(&start(d));
    };
    // Quadratic Bézier B(u) = (1−u)² a + 2u(1−u) q + u² b through the control point c at
    // u = ½: q = 2c − (a + b)/2.
    let q = 2.0 * control - 0.5 * (a + target);
    let at = |u: f32| (1.0 - u) * (1.0 - u) * a + 2.0 * u * (1.0 - u) * q + u * u * target;
    let mut from = a;
    for k in 1..=pieces {
        let to = at(k as f32 / pieces as f32);
        let d = (to - from).try_normalize();
        let Some(d) = d else { continue };
        let mut ray = if k == 1 { start(d) } else { Ray::new(from, d) };
        // Every piece but the last ends at its curve point; the last flies on to the first hit.
        if k < pieces {
            ray.t_max = (to - ray.o).length();
        }
        if let Some(hit) = scene.intersect(&ray) {
            return Some(hit);
        }
        from = to;
    }
    None
}
