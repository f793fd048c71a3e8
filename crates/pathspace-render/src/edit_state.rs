//! A sub-path's edit state: where its vertices put the edit filters' automaton, read in the
//! direction the sub-path is built, and its proxy choices. One state serves every edit kind
//! that reads the filters while the path is built — the retargets of the walk's side and the
//! proxies — so the automaton is stepped once per vertex.

use crate::bsdf::Bsdf;
use crate::interaction::SurfaceInteraction;
use crate::proxy::{Choices, ProxyTable};
use crate::retarget::{Retargeted, Retargets};
use crate::scene::{RenderScene, skip_or};
use pathspace_accel::GroupId;
use pathspace_edit::{FrameEdits, Side};
use pathspace_math::{Pcg32, Ray, Vec3};
use pathspace_paths::{Direction, MatchState, RegionBits, Token};

/// The edit state of one sub-path (small and `Copy`).
#[derive(Clone, Copy)]
pub struct EditState<'a> {
    table: &'a ProxyTable,
    frame: &'a FrameEdits,
    dir: Direction,
    state: MatchState,
    /// The retargets of this walk's side.
    retargets: Option<Retargets<'a>>,
    /// The representation choices so far.
    pub choices: Choices,
    /// The filters' regions at the last vertex retargeting looked at (its position), which
    /// the step from that vertex reuses.
    at: Option<(Vec3, RegionBits)>,
}

impl<'a> EditState<'a> {
    /// The state of a sub-path read in direction `dir` that starts with `first` (its light, or
    /// the eye); `None` when no edit reads the path as it is built (no retargets of this side,
    /// no proxies).
    pub fn start(
        scene: &'a RenderScene,
        frame: Option<&'a FrameEdits>,
        dir: Direction,
        first: Token,
    ) -> Option<Self> {
        let frame = frame?;
        let side = match dir {
            Direction::FromLight => Side::Light,
            Direction::FromEye => Side::Eye,
        };
        let retargets = Retargets::new(frame, side);
        if retargets.is_none() && scene.proxies.is_empty() {
            return None;
        }
        let f = &frame.filters;
        let e = Self {
            table: &scene.proxies,
            frame,
            dir,
            state: f.step(dir, f.start(dir), first),
            retargets,
            choices: Choices::new(),
            at: None,
        };
        (!e.inert()).then_some(e)
    }

    /// True when nothing reads this state any more: no proxies, and no retarget of this side
    /// can move a later vertex (the rest of the path is built as without edits).
    #[inline]
    pub fn inert(&self) -> bool {
        self.table.is_empty()
            && self
                .retargets
                .is_none_or(|r| !r.may_apply_later(self.state))
    }

    /// True when the scene has proxies (the path picks representations).
    #[inline]
    pub fn has_proxies(&self) -> bool {
        !self.table.is_empty()
    }

    /// Consume a vertex with token `t` at `p`.
    #[inline]
    pub fn step(&mut self, t: Token, p: Vec3) {
        self.state = self.advance(self.state, t, Some(p));
    }

    #[inline(always)]
    fn advance(&self, s: MatchState, t: Token, p: Option<Vec3>) -> MatchState {
        let f = self.frame;
        // The dead state stays dead whatever comes next.
        if f.filters.alive(self.dir, s) == 0 {
            return s;
        }
        match p {
            Some(p) => {
                let rb = match self.at {
                    Some((q, rb)) if q == p => rb,
                    _ => f.regions_at(self.dir, p),
                };
                f.filters.step_in(self.dir, s, t, rb)
            }
            None => f.filters.step(self.dir, s, t),
        }
    }

    /// Apply this side's retargets to vertex `si` (BSDF `bsdf`), reached from `from`; a moved
    /// vertex replaces both.
    #[inline]
    pub fn retarget(
        &mut self,
        scene: &RenderScene,
        si: &mut SurfaceInteraction,
        bsdf: &mut Bsdf,
        from: (Vec3, Vec3),
    ) -> Retargeted {
        let Some(r) = &self.retargets else {
            return Retargeted::Untouched;
        };
        let (result, rb) = r.apply(scene, self.state, si, bsdf, from, &|h| scene.bsdf(h));
        self.at = rb.map(|rb| (si.p, rb));
        result
    }

    /// Closest surface along a ray of this path, picking representations as it meets groups
    /// and skipping the objects in `skip`.
    #[inline]
    pub fn intersect(
        &mut self,
        scene: &RenderScene,
        ray: &Ray,
        skip: &[u32],
        rng: &mut Pcg32,
    ) -> Option<SurfaceInteraction> {
        if self.table.is_empty() {
            return scene.intersect_skipping(ray, skip);
        }
        let alive = self.alive();
        let (table, choices) = (self.table, &mut self.choices);
        let hit = scene.accel.intersect_with(ray, &mut |g, reps| {
            skip_or(reps, skip, 0)?;
            Some(choices.choose(g, reps, rng, table, alive))
        })?;
        Some(scene.interaction(ray, &hit))
    }

    /// The pick of a camera path's first vertex `si`, found by the primary ray `ray` (which
    /// sees originals only): the vertex lies on the original and on every proxy of its object
    /// that coincides with the original there (an identity proxy), so it picks uniformly among
    /// those — a moved proxy is never seen, and an identity proxy is seen exactly as the light
    /// tracer's camera connections and SPPM's photons see it.
    pub fn pick_primary(
        &mut self,
        scene: &RenderScene,
        ray: &Ray,
        si: &SurfaceInteraction,
        rng: &mut Pcg32,
    ) {
        if self.table.is_empty() {
            return;
        }
        let g = GroupId(si.shape);
        let reps = scene.accel.top_level().group(g);
        if reps.len() == 1 {
            return;
        }
        let mut candidates = [0u16; crate::proxy::MAX_CHOICES];
        let mut n = 1;
        // Each proxy is tested alone (not traced through the scene), up to just past the
        // vertex: whether it has a surface there is all that is asked of it.
        let eps = 1e-4 * si.t.max(1.0);
        let window = Ray {
            t_max: ray.t_max.min(si.t + eps),
            ..*ray
        };
        // A hit within eps of the vertex lies within eps·|d| of it (twice that, and a
        // relative slack for rounding, to be safe): a proxy whose box is farther has none.
        let margin = 2.0 * eps * ray.d.length() + 1e-4 * (1.0 + si.p.abs().max_element());
        let top = scene.accel.top_level();
        for k in 1..reps.len() as u16 {
            if n == candidates.len() {
                break;
            }
            if !top.representation_bounds(g, k).near(si.p, margin) {
                continue;
            }
            let hit = scene.accel.intersect_representation(&window, g, k);
            if hit.is_some_and(|h| (h.t - si.t).abs() <= eps) {
                candidates[n] = k;
                n += 1;
            }
        }
        let alive = self.alive();
        self.choices
            .choose_among(g, &candidates[..n], rng, self.table, alive);
    }

    /// Whether a segment of this path is blocked (skipping the objects in `skip`), picking in
    /// `choices` (a copy of the path's for a shadow ray).
    #[inline]
    pub fn occluded(
        &self,
        scene: &RenderScene,
        ray: &Ray,
        skip: &[u32],
        choices: &mut Choices,
        rng: &mut Pcg32,
    ) -> bool {
        if self.table.is_empty() {
            return scene.occluded_skipping(ray, skip);
        }
        let alive = self.alive();
        scene.accel.occluded_with(ray, &mut |g, reps| {
            skip_or(reps, skip, 0)?;
            Some(choices.choose(g, reps, rng, self.table, alive))
        })
    }

    /// Whether the shadow ray `ray` that ends the path with `tail` is blocked (skipping the
    /// objects in `skip`), testing in each group the representation the full path owns (its
    /// earlier pick where it made one): the last segment's path is known, so instead of picking
    /// at random — and losing the paths that picked wrong — the valid representation is traced
    /// directly, with weight 1 (appendix A's "trace the valid representation", for the segment
    /// where it is decidable).
    pub fn occluded_owned(
        &self,
        scene: &RenderScene,
        ray: &Ray,
        skip: &[u32],
        tail: &[(Token, Option<Vec3>)],
    ) -> bool {
        if self.table.is_empty() {
            return scene.occluded_skipping(ray, skip);
        }
        let matched = self.frame.filters.matched(self.dir, self.close(tail));
        scene.accel.occluded_with(ray, &mut |g, reps| {
            skip_or(reps, skip, 0)?;
            Some(if reps.len() == 1 {
                0
            } else {
                self.choices
                    .pick(g.0)
                    .unwrap_or_else(|| self.table.owner(g.0, matched))
            })
        })
    }

    /// The filters (bit per edit) that some completion of the sub-path may still match: a
    /// full path through it matches none of the others.
    #[inline]
    pub fn alive(&self) -> u64 {
        self.frame.filters.alive(self.dir, self.state)
    }

    /// Whether no completion of the sub-path can be valid any more.
    #[inline]
    pub fn doomed(&self) -> bool {
        if self.table.is_empty() {
            return false;
        }
        let alive = self.alive();
        self.choices.doomed(self.table, alive)
    }

    fn close(&self, tail: &[(Token, Option<Vec3>)]) -> MatchState {
        tail.iter()
            .fold(self.state, |s, &(t, p)| self.advance(s, t, p))
    }

    /// The proxy weight of the full path that ends with `tail` (tokens with positions where
    /// regions apply) and picked `choices`: their weight when valid, else 0.
    #[inline]
    pub fn weight(&self, choices: &Choices, tail: &[(Token, Option<Vec3>)]) -> f32 {
        if self.table.is_empty() {
            return 1.0;
        }
        let matched = self.frame.filters.matched(self.dir, self.close(tail));
        if choices.valid(self.table, matched) {
            choices.weight
        } else {
            0.0
        }
    }

    /// The filters matched by the full path that ends with a vertex `t` in the regions `rb`
    /// and then the tokens `rest` (no regions apply to them): what [`EditState::weight`]
    /// reads, for callers that reuse it across paths with the same ending.
    #[inline]
    pub fn matched_after(
        &self,
        t: Token,
        rb: RegionBits,
        rest: impl Iterator<Item = Token>,
    ) -> u64 {
        let f = &self.frame.filters;
        let mut s = self.state;
        if f.alive(self.dir, s) != 0 {
            s = f.step_in(self.dir, s, t, rb);
            for e in rest {
                s = f.step(self.dir, s, e);
            }
        }
        f.matched(self.dir, s)
    }

    /// The proxy weight of a full path that picked `choices` and matches the filters
    /// `matched`: their weight when valid, else 0.
    #[inline]
    pub fn weight_matched(&self, choices: &Choices, matched: u64) -> f32 {
        if self.table.is_empty() {
            1.0
        } else if choices.valid(self.table, matched) {
            choices.weight
        } else {
            0.0
        }
    }

    /// [`EditState::weight`] with the path's own choices.
    #[inline]
    pub fn own_weight(&self, tail: &[(Token, Option<Vec3>)]) -> f32 {
        self.weight(&self.choices, tail)
    }
}
