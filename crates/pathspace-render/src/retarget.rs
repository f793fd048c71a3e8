//! Path retargeting at render time (paper §5.1, DESIGN.md "Edits"): which retarget edits of a
//! frame apply at a vertex, applied one after another in stack order, and the re-tracing of a
//! moved segment — straight, or bent along a quadratic curve through a control point (paper
//! fig. 5). Shared by every estimator that builds sub-paths in an edit's direction: SPPM's photon
//! and eye passes, the light tracer (light side) and the path tracer (eye side).
//!
//! The vertex that completes a filter is tested with a *probe* token: the kind its BSDF gives (D
//! on diffuse or glossy surfaces, S on purely specular ones) and no event, since its own lobe
//! is sampled only after it has (or has not) moved.

use crate::interaction::SurfaceInteraction;
use crate::scene::RenderScene;
use pathspace_edit::{FrameEdit, FrameEdits, RetargetMode, Side};
use pathspace_math::ray::spawn_ray;
use pathspace_math::{Mat4, Ray, Vec3};
use pathspace_paths::{Direction, Event, Kind, MatchState, Token};

/// The probe token of a vertex on `object` whose BSDF is `smooth` (has a non-delta lobe).
#[inline]
pub fn probe(object: pathspace_scene::ObjectId, smooth: bool) -> Token {
    let kind = if smooth { Kind::D } else { Kind::S };
    Token::new(kind, Event::None, object.0)
}

/// A bend: control point and number of straight pieces.
pub type Bend = Option<(Vec3, u32)>;

/// What retargeting did to a vertex.
pub enum Retargeted {
    /// No edit moved it.
    Unchanged,
    /// It moved: the first hit of the re-traced segment.
    Moved(SurfaceInteraction),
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
        let mask = edits
            .edits
            .iter()
            .enumerate()
            .filter(|(_, (_, e))| matches!(e, FrameEdit::Retarget { side: s, .. } if *s == side))
            .fold(0u64, |m, (i, _)| m | 1 << i);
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

    /// Consume a vertex with token `t` at `p`.
    #[inline]
    pub fn step(&self, s: MatchState, t: Token, p: Vec3) -> MatchState {
        let f = self.edits;
        f.filters
            .step_at(self.dir, s, t, p.to_array(), &|r, q| f.in_region(r, q))
    }

    /// The first retarget edit from index `from` on (stack order) that applies at a vertex with
    /// probe token `probe` at `p` after state `s`: its index, map and bend.
    fn applicable(
        &self,
        s: MatchState,
        probe: Token,
        p: Vec3,
        from: usize,
    ) -> Option<(usize, &'a Mat4, Bend)> {
        let done = self
            .edits
            .filters
            .completed(self.dir, self.step(s, probe, p));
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

    /// Whether some edit would move a vertex (probe token `probe` at `p`, after state `s`).
    #[inline]
    pub fn touches(&self, s: MatchState, probe: Token, p: Vec3) -> bool {
        self.applicable(s, probe, p, 0).is_some()
    }

    /// Whether some edit would move a vertex of the sub-path that starts with `first` and goes
    /// on through `vertices` (probe token, token of the lobe sampled there, position), in this
    /// side's reading order.
    pub fn touches_path(
        &self,
        first: Token,
        vertices: impl Iterator<Item = (Token, Token, Vec3)>,
    ) -> bool {
        let mut s = self.start(first);
        for (probe, token, p) in vertices {
            if self.touches(s, probe, p) {
                return true;
            }
            s = self.step(s, token, p);
        }
        false
    }

    /// Apply the edits to vertex `si`, reached from `prev` (position, normal; a zero normal for
    /// points in free space such as point lights and the pinhole): each applicable edit, in stack
    /// order, maps the current vertex x to y = T(x), re-aims the segment from `prev` at y and
    /// lands at the first hit, where the later edits are tested in turn. `smooth` tells whether a
    /// hit's BSDF has a non-delta lobe (its probe kind).
    pub fn apply(
        &self,
        scene: &RenderScene,
        s: MatchState,
        si: &SurfaceInteraction,
        smooth: bool,
        prev: (Vec3, Vec3),
        smooth_at: &dyn Fn(&SurfaceInteraction) -> bool,
    ) -> Retargeted {
        let mut current: Option<SurfaceInteraction> = None;
        let (mut from, mut smooth) = (0, smooth);
        loop {
            let x = current.as_ref().unwrap_or(si);
            let Some((i, t, bend)) = self.applicable(s, probe(x.object, smooth), x.p, from) else {
                break;
            };
            from = i + 1;
            let target = t.transform_point3(x.p);
            // An identity map leaves the vertex (and the image) exactly as it was.
            if target == x.p {
                continue;
            }
            match retrace(scene, prev, target, bend) {
                Some(hit) => {
                    smooth = smooth_at(&hit);
                    current = Some(hit);
                }
                None => return Retargeted::Lost,
            }
        }
        match current {
            Some(hit) => Retargeted::Moved(hit),
            None => Retargeted::Unchanged,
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
