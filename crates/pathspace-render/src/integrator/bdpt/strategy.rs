//! BDPT's strategies: the contribution of each (s, t) pair of sub-path prefixes (pbrt-v4
//! `ConnectBDPT`), split per lobe at the connection's two vertices where layers or edits read
//! the path, and the edit rules that decide which strategies may build a full path
//! (`docs/bdpt.md`):
//!
//! - a vertex that a light-side retarget touches (moves, or maps by the identity) at light
//!   index k may only be built from the light: strategies with s ≤ k get no weight, and a
//!   strategy that builds such a vertex from the eye finds a path the edit moves elsewhere
//!   (its contribution is 0, as in the path tracer);
//! - eye-side retargets mirror this: a vertex touched at eye index k needs t > k;
//! - a first segment that passes through objects the light's shadow links let light through
//!   can only be sampled from the light (s ≥ 1);
//! - layers and colour edits classify the full path; proxies: each sub-path picked
//!   independently, the connecting segment picks in the joined choices, and the path counts
//!   only where the picks agree, with the product of the weights (as SPPM joins its photons).

use super::mis::{self, Allowed, VertexPdfs};
use super::vertex::{
    Escaped, LightOrigin, PathVertex, VertexKind, area_density, eval_lobes, facing,
    light_origin_pdf,
};
use super::{Bdpt, Strategies};
use crate::bsdf::{Lobe, LobeValues, Mode};
use crate::camera::PerspectiveCamera;
use crate::integrator::light::{connection_ray, seen_as_original};
use crate::layers::{EYE, LayerValues, MAX_LAYERS, light_token, scatter_token};
use crate::retarget::Probe;
use crate::scene::RenderScene;
use arrayvec::ArrayVec;
use pathspace_math::ray::spawn_ray_to;
use pathspace_math::sampling::power_heuristic;
use pathspace_math::{Pcg32, Rgb, Vec2, Vec3};
use pathspace_paths::Token;

/// Most vertices of a full path.
const MAX_FULL: usize = 2 * super::vertex::MAX_VERTICES;

/// One sample's two sub-paths and what combining them needs.
pub struct Sample<'s, 'a> {
    pub bdpt: &'s Bdpt<'a>,
    pub scene: &'a RenderScene,
    pub camera: &'s PerspectiveCamera,
    pub cam: &'s [PathVertex<'a>],
    pub light: &'s [PathVertex<'a>],
    pub origin: Option<LightOrigin>,
    /// Layers or edits read the full paths (their tokens): without them no strategy builds
    /// its path's nodes.
    pub reads_paths: bool,
}

/// A full path's vertex as the edit rules read it, in light order.
#[derive(Clone, Copy)]
struct Node {
    token: Token,
    p: Vec3,
    probe: Option<Probe>,
    /// The walk that built it applied a retarget of its side here.
    touched: bool,
}

/// One lobe pair's share of a strategy: its value and the tokens of the two connection
/// vertices (`None` where the vertex is the eye or a light).
#[derive(Clone, Copy)]
struct Share {
    value: Rgb,
    q: Option<Token>,
    p: Option<Token>,
}

impl<'s, 'a> Sample<'s, 'a> {
    /// Add every strategy: the pixel's value (and its layers in `out`); the light-tracing
    /// strategies go to `splat`.
    pub fn add_all(
        &self,
        escaped: Option<&Escaped<'a>>,
        rng: &mut Pcg32,
        out: &mut LayerValues,
        splat: &mut dyn FnMut(Vec2, Rgb, &LayerValues),
    ) -> Rgb {
        let max_segments = self
            .bdpt
            .settings
            .max_depth
            .map_or(usize::MAX, |m| m as usize);
        let mut result = Rgb::ZERO;
        let strategies = self.bdpt.strategies;
        // The light path's first segment passes objects its shadow links let light through.
        let passes =
            self.light.len() > 1 && self.first_segment_passes(&self.light[0], &self.light[1]);
        for t in 1..=self.cam.len() {
            if t >= 2 {
                if strategies.includes(0, t) {
                    result += self.hit_light(t, out);
                }
                // A light sample at the camera vertex (s = 1); its random numbers are drawn
                // whichever strategies are added, so the sub-paths do not change.
                if t <= max_segments {
                    result += self.sample_light(t, rng, out);
                }
            }
            for s in 1..=self.light.len() {
                if s + t - 1 > max_segments || (s == 1 && t >= 2) || !strategies.includes(s, t) {
                    continue;
                }
                if t == 1 {
                    self.splat_camera(s, passes, splat);
                } else {
                    result += self.connect(s, t, passes, rng, out);
                }
            }
        }
        if let Some(e) = escaped
            && strategies.includes(0, self.cam.len() + 1)
        {
            result += self.escaped(e, out);
        }
        result
    }

    /// Vertex `i` (light order) of the path with light prefix `light` and `t` camera vertices.
    #[inline]
    fn z<'v>(
        light: &'v [PathVertex<'a>],
        cam: &'v [PathVertex<'a>],
        t: usize,
        i: usize,
    ) -> &'v PathVertex<'a> {
        let s = light.len();
        if i < s {
            &light[i]
        } else {
            &cam[s + t - 1 - i]
        }
    }

    /// Whether the segment from light vertex `l` to `x` passes objects that the light's
    /// shadow links let its light through (only the light can sample such a segment).
    fn first_segment_passes(&self, l: &PathVertex, x: &PathVertex) -> bool {
        let VertexKind::Light { index } = l.kind else {
            return false;
        };
        let object = self.scene.lights.objects[index];
        let links = &self.scene.links;
        !links.is_empty()
            && !links.shadowless(object).is_empty()
            && self.scene.occluded(&shadow_between(l, x))
    }

    /// MIS densities of the path with light prefix `light` (the connection's light end last)
    /// and `t` camera vertices, with the densities at the connection recomputed (pbrt-v4
    /// `MISWeight`); for s = 0 the camera path's last vertex is the light, `emitter`.
    fn pdfs(
        &self,
        light: &[PathVertex<'a>],
        t: usize,
        emitter: Option<usize>,
    ) -> ArrayVec<VertexPdfs, MAX_FULL> {
        let (s, cam) = (light.len(), &self.cam[..t]);
        let n = s + t;
        let mut z: ArrayVec<VertexPdfs, MAX_FULL> = (0..n)
            .map(|i| {
                let v = Self::z(light, cam, t, i);
                if i < s {
                    VertexPdfs {
                        light: v.pdf_fwd,
                        eye: v.pdf_rev,
                        delta: v.delta,
                    }
                } else {
                    VertexPdfs {
                        light: v.pdf_rev,
                        eye: v.pdf_fwd,
                        delta: v.delta,
                    }
                }
            })
            .collect();
        let (scene, camera) = (self.scene, self.camera);
        let pt = &cam[t - 1];
        let pt_minus = (t >= 2).then(|| &cam[t - 2]);
        z[s].delta = false;
        if s > 0 {
            let qs = &light[s - 1];
            let qs_minus = (s >= 2).then(|| &light[s - 2]);
            z[s].light = qs.pdf(scene, camera, qs_minus, pt);
            if let Some(pm) = pt_minus {
                z[s + 1].light = pt.pdf(scene, camera, Some(qs), pm);
            }
            z[s - 1].eye = pt.pdf(scene, camera, pt_minus, qs);
            z[s - 1].delta = false;
            if let Some(qm) = qs_minus {
                z[s - 2].eye = qs.pdf(scene, camera, Some(pt), qm);
            }
        } else if let Some(index) = emitter {
            z[0].light = light_origin_pdf(scene, index);
            if let Some(pm) = pt_minus {
                let light = &scene.lights.lights[index];
                let w = (pm.p - pt.p).normalize_or_zero();
                let dir = light.pdf_le(facing(pt.ng, w), w).1;
                z[1].light = area_density(dir, pt.p, pm.p, pm.ng);
            }
        }
        z
    }

    /// The weight of strategy s of the path `z` over the strategies `allowed`.
    fn weight(&self, z: &[VertexPdfs], s: usize, allowed: Allowed, delta_light: bool) -> f32 {
        match self.bdpt.strategies {
            Strategies::Unweighted { .. } => {
                if allowed.contains(s) {
                    1.0
                } else {
                    0.0
                }
            }
            _ => mis::weight(z, s, allowed, delta_light),
        }
    }

    /// The full path's nodes in light order, with the connection's tokens `q` (light end) and
    /// `p` (camera end).
    fn nodes(
        &self,
        light: &[PathVertex<'a>],
        t: usize,
        q: Option<Token>,
        p: Option<Token>,
    ) -> ArrayVec<Node, MAX_FULL> {
        let s = light.len();
        let cam = &self.cam[..t];
        if !self.reads_paths {
            return ArrayVec::new();
        }
        (0..s + t)
            .map(|i| {
                let v = Self::z(light, cam, t, i);
                let token = if i + 1 == s {
                    q.unwrap_or(v.token)
                } else if i == s && s == 0 {
                    // The camera path's emitter, read as the light.
                    v.surface()
                        .map_or(v.token, |(si, _)| light_token(si.object))
                } else if i == s {
                    p.unwrap_or(v.token)
                } else {
                    v.token
                };
                Node {
                    token,
                    p: v.p,
                    probe: v.surface().map(|(si, bsdf)| Probe::new(si.object, bsdf)),
                    touched: v.touched,
                }
            })
            .collect()
    }

    /// The strategies the edits allow for the full path `nodes` whose light prefix has `s`
    /// vertices (see the module's rules); `passes`: the first segment passes shadow-linked
    /// objects.
    fn allowed(&self, nodes: &[Node], n: usize, s: usize, passes: bool) -> Allowed {
        if self.bdpt.light_retargets.is_none() && self.bdpt.eye_retargets.is_none() && !passes {
            return Allowed::all(n);
        }
        let t = n - s;
        let mut a = Allowed::all(n);
        if passes {
            a.lo = 1;
        }
        // Sub-path length caps (the camera path has one vertex more).
        let cap = super::vertex::MAX_VERTICES;
        a.lo = a.lo.max(n.saturating_sub(cap));
        a.hi = a.hi.min(cap);
        if let Some(r) = &self.bdpt.light_retargets {
            let mut st = r.start(nodes[0].token);
            for (i, v) in nodes.iter().enumerate().take(n - 1).skip(1) {
                let touched = if i < s {
                    v.touched
                } else {
                    v.probe.is_some_and(|pr| r.touches(st, pr, v.p))
                };
                if touched {
                    a.lo = a.lo.max(i + 1);
                }
                st = r.step(st, v.token, v.p);
            }
        }
        if let Some(r) = &self.bdpt.eye_retargets {
            let mut st = r.start(EYE);
            for j in 1..n - 1 {
                let v = &nodes[n - 1 - j];
                let touched = if j < t {
                    v.touched
                } else {
                    v.probe.is_some_and(|pr| r.touches(st, pr, v.p))
                };
                if touched {
                    a.hi = a.hi.min(n - 1 - j);
                }
                st = r.step(st, v.token, v.p);
            }
        }
        a
    }

    /// Class tail of the full path for the camera vertex's class (t ≥ 2): the tokens from
    /// the connection's camera end to the light.
    fn eye_tail(nodes: &[Node], s: usize) -> ArrayVec<Token, MAX_FULL> {
        nodes[..=s].iter().rev().map(|n| n.token).collect()
    }

    /// The proxy tail of the full path read from the eye, from the connection's camera end.
    fn eye_proxy_tail(nodes: &[Node], s: usize) -> ArrayVec<(Token, Option<Vec3>), MAX_FULL> {
        nodes[..=s]
            .iter()
            .enumerate()
            .rev()
            .map(|(i, n)| (n.token, (i > 0).then_some(n.p)))
            .collect()
    }

    /// s = 0: camera vertex t − 1 is on an emitter.
    fn hit_light(&self, t: usize, out: &mut LayerValues) -> Rgb {
        let pt = &self.cam[t - 1];
        let Some((si, _)) = pt.surface() else {
            return Rgb::ZERO;
        };
        let Some((index, le)) = self.scene.emitted(si) else {
            return Rgb::ZERO;
        };
        let object = si.object;
        if !pt.walk.lit_by(self.scene, object) {
            return Rgb::ZERO;
        }
        let nodes = self.nodes(&[], t, None, None);
        let allowed = self.allowed(&nodes, t, 0, false);
        let z = self.pdfs(&[], t, Some(index));
        let w = self.weight(&z, 0, allowed, false);
        if w == 0.0 {
            return Rgb::ZERO;
        }
        let token = light_token(object);
        let c = pt.walk.beta * le * (w * pt.walk.proxy_weight(&[(token, None)]));
        if let Some(cl) = &pt.walk.class {
            cl.add(&[token], c, out);
        }
        c
    }

    /// The camera path's last ray left the scene: environment lights, weighted against light
    /// samples as in the path tracer (they start no light sub-paths).
    fn escaped(&self, e: &Escaped<'a>, out: &mut LayerValues) -> Rgb {
        let scene = self.scene;
        let mut result = Rgb::ZERO;
        for &li in &scene.lights.environment {
            let object = scene.lights.objects[li as usize];
            let light = light_token(object);
            if !e.walk.lit_by(scene, object) || self.light_side_touches(light, self.cam.len()) {
                continue;
            }
            let le = scene.lights.lights[li as usize].le_environment(e.ray.d);
            let w = if self.cam.len() >= 2 && e.pdf > 0.0 {
                let l = &scene.lights;
                let light_pdf = l.pmf(li as usize)
                    * l.lights[li as usize].pdf_li(e.ray.o, e.ray.o + e.ray.d, -e.ray.d);
                power_heuristic(e.pdf, light_pdf)
            } else {
                1.0
            };
            let w = match self.bdpt.strategies {
                Strategies::Unweighted { .. } => 1.0,
                _ => w,
            };
            let c = e.walk.beta * le * (w * e.walk.proxy_weight(&[(light, None)]));
            result += c;
            if let Some(cl) = &e.walk.class {
                cl.add(&[light], c, out);
            }
        }
        result
    }

    /// Whether a light-side retarget touches the path from light `light` through the first
    /// `t` camera vertices (all built from the eye), as the path tracer excludes it.
    fn light_side_touches(&self, light: Token, t: usize) -> bool {
        let Some(r) = &self.bdpt.light_retargets else {
            return false;
        };
        let vertices = self.cam[1..t].iter().rev().filter_map(|v| {
            v.surface()
                .map(|(si, bsdf)| (Probe::new(si.object, bsdf), v.token, v.p))
        });
        r.touches_path(light, vertices)
    }

    /// s = 1, t ≥ 2: a light sampled at camera vertex t − 1 (next-event estimation).
    fn sample_light(&self, t: usize, rng: &mut Pcg32, out: &mut LayerValues) -> Rgb {
        let scene = self.scene;
        let lights = &scene.lights;
        if lights.is_empty() {
            return Rgb::ZERO;
        }
        let (index, pmf, _) = lights.select(rng.next_f32());
        let u = rng.next_2d();
        let pt = &self.cam[t - 1];
        let Some((si, bsdf)) = pt.surface() else {
            return Rgb::ZERO;
        };
        if !bsdf.has_smooth() || !self.bdpt.strategies.includes(1, t) {
            return Rgb::ZERO;
        }
        let light = &lights.lights[index];
        let Some(ls) = light.sample_li(si.p, u, scene.radius) else {
            return Rgb::ZERO;
        };
        let object = lights.objects[index];
        if !scene.links.lights(object, Some(si.object)) {
            return Rgb::ZERO;
        }
        let f = eval_lobes(si, bsdf, si.wo, ls.wi, Mode::Radiance);
        if f.total() == Rgb::ZERO || ls.pdf == 0.0 {
            return Rgb::ZERO;
        }
        let mut shadow = spawn_ray_to(si.p, si.ng, ls.p);
        if ls.infinite {
            shadow.t_max = f32::INFINITY;
        }
        let skip = scene.links.shadowless(object);
        let mut choices = pt.walk.proxies().map(|e| e.choices);
        let blocked = match (pt.walk.proxies(), &mut choices) {
            (Some(e), Some(c)) => e.occluded(scene, &shadow, skip, c, rng),
            _ => scene.occluded_skipping(&shadow, skip),
        };
        if blocked {
            return Rgb::ZERO;
        }
        let passes = !skip.is_empty() && scene.occluded(&shadow);
        let base = pt.walk.beta * ls.li / (pmf * ls.pdf);
        let token = light_token(object);
        let origin = PathVertex {
            kind: VertexKind::Light { index },
            p: ls.p,
            ng: ls.n,
            walk: pt.walk,
            pdf_fwd: light_origin_pdf(scene, index),
            pdf_rev: 0.0,
            delta: false,
            token,
            touched: false,
        };
        let sampled = [origin];
        let infinite = light.is_infinite();
        let z = (!infinite).then(|| self.pdfs(&sampled, t, None));
        let mut result = Rgb::ZERO;
        let mut memo: Option<(Allowed, f32)> = None;
        for share in self.shares(None, Some((si, ls.wi, &f)), base) {
            let nodes = self.nodes(&sampled, t, None, share.p);
            let allowed = self.allowed(&nodes, 1 + t, 1, passes);
            let w = match (&z, memo) {
                (_, Some((a, w))) if a == allowed => w,
                (Some(z), _) => {
                    let w = self.weight(z, 1, allowed, light.is_delta_position());
                    memo = Some((allowed, w));
                    w
                }
                // A light at infinity: light samples against the camera path's escape.
                (None, _) => {
                    if !allowed.contains(1) || self.light_side_touches(token, t) {
                        0.0
                    } else if ls.delta
                        || matches!(self.bdpt.strategies, Strategies::Unweighted { .. })
                    {
                        1.0
                    } else {
                        let bsdf_pdf = bsdf.pdf(si.to_local(si.wo), si.to_local(ls.wi));
                        power_heuristic(pmf * ls.pdf, bsdf_pdf)
                    }
                }
            };
            if w == 0.0 {
                continue;
            }
            let tail = [(share.p.unwrap_or(token), Some(si.p)), (token, None)];
            let pw = match (pt.walk.proxies(), &choices) {
                (Some(e), Some(c)) => e.weight(c, &tail),
                _ => 1.0,
            };
            let c = share.value * (w * pw);
            if c == Rgb::ZERO {
                continue;
            }
            result += c;
            if let Some(cl) = &pt.walk.class {
                cl.add(&Self::eye_tail(&nodes, 1), c, out);
            }
        }
        result
    }

    /// s ≥ 2, t ≥ 2: light vertex s − 1 connected to camera vertex t − 1.
    fn connect(
        &self,
        s: usize,
        t: usize,
        passes: bool,
        rng: &mut Pcg32,
        out: &mut LayerValues,
    ) -> Rgb {
        let (qs, pt) = (&self.light[s - 1], &self.cam[t - 1]);
        let (Some((sq, bq)), Some((sp, bp)), Some(origin)) =
            (qs.surface(), pt.surface(), self.origin)
        else {
            return Rgb::ZERO;
        };
        if !bq.has_smooth() || !bp.has_smooth() {
            return Rgb::ZERO;
        }
        let d = pt.p - qs.p;
        let d2 = d.length_squared();
        let Some(w) = d.try_normalize() else {
            return Rgb::ZERO;
        };
        let fq = eval_lobes(sq, bq, sq.wo, w, Mode::Importance);
        let fp = eval_lobes(sp, bp, sp.wo, -w, Mode::Radiance);
        if fq.total() == Rgb::ZERO || fp.total() == Rgb::ZERO {
            return Rgb::ZERO;
        }
        // Proxies: the two sub-paths' picks joined, the connecting segment picking in them.
        let linked = qs.walk.proxies();
        let mut joined = match (linked, pt.walk.proxies()) {
            (Some(l), Some(e)) => match l.choices.join(&e.choices) {
                Some(j) => Some(j),
                None => return Rgb::ZERO,
            },
            _ => None,
        };
        let ray = shadow_between(qs, pt);
        let blocked = match (linked, &mut joined) {
            (Some(l), Some(j)) => l.occluded(self.scene, &ray, &[], j, rng),
            _ => self.scene.occluded(&ray),
        };
        if blocked {
            return Rgb::ZERO;
        }
        let base = origin.power * qs.walk.beta * pt.walk.beta / d2;
        let light = &self.light[..s];
        let z = self.pdfs(light, t, None);
        let delta_light = self.delta_light();
        let mut result = Rgb::ZERO;
        let mut memo: Option<(Allowed, f32)> = None;
        for share in self.shares(Some((sq, w, &fq)), Some((sp, -w, &fp)), base) {
            let nodes = self.nodes(light, t, share.q, share.p);
            let allowed = self.allowed(&nodes, s + t, s, passes);
            let wt = match memo {
                Some((a, w)) if a == allowed => w,
                _ => {
                    let w = self.weight(&z, s, allowed, delta_light);
                    memo = Some((allowed, w));
                    w
                }
            };
            if wt == 0.0 {
                continue;
            }
            let pw = match (pt.walk.proxies(), &joined) {
                (Some(e), Some(j)) => e.weight(j, &Self::eye_proxy_tail(&nodes, s)),
                _ => 1.0,
            };
            let c = share.value * (wt * pw);
            if c == Rgb::ZERO {
                continue;
            }
            result += c;
            if let Some(cl) = &pt.walk.class {
                cl.add(&Self::eye_tail(&nodes, s), c, out);
            }
        }
        result
    }

    /// Whether the light path starts at a point light or spot (which nothing can hit).
    fn delta_light(&self) -> bool {
        self.origin
            .is_some_and(|o| self.scene.lights.lights[o.index].is_delta_position())
    }

    /// t = 1: light vertex s − 1 connected to the camera (light tracing), splatted.
    fn splat_camera(&self, s: usize, passes: bool, splat: &mut dyn FnMut(Vec2, Rgb, &LayerValues)) {
        let (qs, Some(origin)) = (&self.light[s - 1], self.origin) else {
            return;
        };
        let Some(c) = self.camera.connect(qs.p) else {
            return;
        };
        let scene = self.scene;
        let (base, lobes) = match (&qs.kind, qs.surface()) {
            (_, Some((si, bsdf))) => {
                if !bsdf.has_smooth() || !(si.rep == 0 || seen_as_original(scene, si, c.position)) {
                    return;
                }
                let f = eval_lobes(si, bsdf, si.wo, c.wi, Mode::Importance);
                if f.total() == Rgb::ZERO || scene.occluded(&spawn_ray_to(si.p, si.ng, c.position))
                {
                    return;
                }
                (
                    origin.power * qs.walk.beta * c.importance,
                    Some((si, c.wi, f)),
                )
            }
            (VertexKind::Light { index }, None) => {
                let le = origin.positional * scene.lights.lights[*index].le_towards(qs.ng, c.wi);
                if le == Rgb::ZERO || scene.occluded(&connection_ray(qs.p, qs.ng, c.position)) {
                    return;
                }
                (le * c.importance, None)
            }
            _ => return,
        };
        let light = &self.light[..s];
        let z = self.pdfs(light, 1, None);
        let delta_light = self.delta_light();
        let mut memo: Option<(Allowed, f32)> = None;
        let mut total = Rgb::ZERO;
        let mut layers = [Rgb::ZERO; MAX_LAYERS];
        let q = lobes.as_ref().map(|(si, w, f)| (*si, *w, f));
        for share in self.shares(q, None, base) {
            let nodes = self.nodes(light, 1, share.q, None);
            let allowed = self.allowed(&nodes, s + 1, s, passes);
            let wt = match memo {
                Some((a, w)) if a == allowed => w,
                _ => {
                    let w = self.weight(&z, s, allowed, delta_light);
                    memo = Some((allowed, w));
                    w
                }
            };
            if wt == 0.0 {
                continue;
            }
            let pw = match share.q {
                Some(tok) => qs.walk.proxy_weight(&[(tok, Some(qs.p)), (EYE, None)]),
                None => 1.0,
            };
            let v = share.value * (wt * pw);
            if v == Rgb::ZERO {
                continue;
            }
            total += v;
            if let Some(cl) = &qs.walk.class {
                match share.q {
                    Some(tok) => cl.add(&[tok, EYE], v, &mut layers),
                    None => cl.add(&[EYE], v, &mut layers),
                }
            }
        }
        if total != Rgb::ZERO {
            splat(c.raster, total, &layers);
        }
    }

    /// The lobe pairs of a connection between `q` (light end: surface, direction to the other
    /// end, per-lobe values) and `p` (camera end), times `base` (always split, so that edits
    /// that change nothing leave the image bit-identical).
    fn shares(
        &self,
        q: Option<(&crate::interaction::SurfaceInteraction, Vec3, &LobeValues)>,
        p: Option<(&crate::interaction::SurfaceInteraction, Vec3, &LobeValues)>,
        base: Rgb,
    ) -> ArrayVec<Share, 4> {
        let mut out = ArrayVec::new();
        let split = |v: Option<(&crate::interaction::SurfaceInteraction, Vec3, &LobeValues)>| -> ArrayVec<(Option<Token>, Rgb), 2> {
            match v {
                None => [(None, Rgb::ONE)].into_iter().collect(),
                Some((si, w, f)) => f
                    .pairs()
                    .into_iter()
                    .filter_map(|(l, v)| l.map(|l: Lobe| (Some(scatter_token(l, si.wo, w, si.ng, si.object)), v)))
                    .filter(|(_, v)| *v != Rgb::ZERO)
                    .collect(),
            }
        };
        for (tq, fq) in split(q) {
            for (tp, fp) in split(p) {
                out.push(Share {
                    value: base * fq * fp,
                    q: tq,
                    p: tp,
                });
            }
        }
        out
    }
}

/// Shadow ray between two path vertices, offset at the ends that are surfaces.
fn shadow_between(a: &PathVertex, b: &PathVertex) -> pathspace_math::Ray {
    if a.ng == Vec3::ZERO {
        connection_ray(a.p, a.ng, b.p)
    } else {
        let mut r = spawn_ray_to(a.p, a.ng, b.p);
        if b.ng != Vec3::ZERO {
            // Stop short of the far surface by its own offset.
            let end = pathspace_math::ray::spawn_ray_to(b.p, b.ng, a.p).o;
            r.t_max = ((end - r.o).dot(r.d)).max(0.0);
        }
        r
    }
}
