//! The random walk every integrator builds its sub-paths with (after pbrt-v4's `RandomWalk`
//! with its `TransportMode`, and Tungsten's `TraceBase`): the path tracer's camera paths, the
//! light tracer's light paths, and SPPM's eye and photon passes all step one [`SubPath`]. It
//! owns the per-vertex state — throughput β, the relative IOR η for Russian roulette, the
//! layers' automaton, the edit state (retargets of the walk's side and proxy choices, one
//! automaton), the vertex the current segment starts from — and the three steps: [`next`]
//! (find the next vertex: proxy picks, link rules on the light's segment, retargets),
//! [`scatter`] (sample the BSDF in the walk's transport mode, classify the vertex, step every
//! automaton once, update β with the adjoint correction for shading normals), and
//! [`roulette`].
//!
//! [`next`]: SubPath::next
//! [`scatter`]: SubPath::scatter
//! [`roulette`]: SubPath::roulette

use crate::bsdf::{Bsdf, Lobe, Mode};
use crate::edit_state::EditState;
use crate::interaction::SurfaceInteraction;
use crate::layers::{EYE, LayerValues, Layers, light_token, scatter_token};
use crate::retarget::Retargeted;
use crate::scene::RenderScene;
use arrayvec::ArrayVec;
use pathspace_edit::FrameEdits;
use pathspace_math::ray::spawn_ray;
use pathspace_math::{Pcg32, Ray, Rgb, Vec3};
use pathspace_paths::{Direction, MatchState, Token};
use pathspace_scene::ObjectId;

/// Where a sub-path goes next.
pub enum Next {
    /// The ray left the scene.
    Miss,
    /// The path ends here without light: a retargeted segment left the scene, or a light link
    /// removes every path with this first segment.
    Lost,
    /// The next vertex.
    Hit(Vertex),
}

/// A vertex found by [`SubPath::next`].
pub struct Vertex {
    /// Surface geometry.
    pub si: SurfaceInteraction,
    /// Its BSDF.
    pub bsdf: Bsdf,
    /// Whether a retarget moved it (an identity map does not).
    pub moved: bool,
    /// Whether some retarget applied at it (identity maps included).
    pub touched: bool,
}

/// What [`SubPath::scatter`] sampled.
pub struct Scattered {
    /// The ray leaving the vertex.
    pub ray: Ray,
    /// Its direction (world).
    pub wi: Vec3,
    /// The vertex's token.
    pub token: Token,
    /// The lobe sampled.
    pub lobe: Lobe,
    /// Solid-angle density of the sample.
    pub pdf: f32,
}

/// The layers and a sub-path's state in their automaton.
#[derive(Clone, Copy)]
pub struct Class<'a> {
    /// The layers.
    pub layers: &'a Layers,
    /// The state after the vertices so far.
    pub state: MatchState,
    dir: Direction,
}

impl<'a> Class<'a> {
    fn start(layers: &'a Layers, dir: Direction, first: Token) -> Self {
        let set = &layers.set;
        Self {
            layers,
            state: set.step(dir, set.start(dir), first),
            dir,
        }
    }

    /// Add `value`, carried by the path so far closed with `tail`, to the layers it matches.
    #[inline]
    pub fn add(&self, tail: &[Token], value: Rgb, out: &mut LayerValues) {
        let set = &self.layers.set;
        let s = tail
            .iter()
            .fold(self.state, |s, &t| set.step(self.dir, s, t));
        self.layers.add(self.dir, s, value, out);
    }
}

/// A sub-path being built from the eye (radiance) or from a light (importance).
#[derive(Clone, Copy)]
pub struct SubPath<'a> {
    /// Radiance (camera paths) or importance (light paths).
    pub mode: Mode,
    /// Throughput of the vertices so far (light paths: without the emitted power).
    pub beta: Rgb,
    /// Product of the relative IORs crossed (roulette uses β·η², as Mitsuba 3).
    pub eta: f32,
    /// Scattering vertices so far.
    pub bounces: u32,
    /// The layers' automaton, when the render has layers.
    pub class: Option<Class<'a>>,
    /// The edit state, when edits read the path as it is built.
    pub edits: Option<EditState<'a>>,
    /// Where the current segment starts: position and geometric normal (zero for points in
    /// free space: the pinhole, point lights).
    pub from: (Vec3, Vec3),
    /// The object of the vertex the current segment starts from (`None`: the eye or a light).
    pub from_object: Option<ObjectId>,
    /// The light a light path starts from.
    pub light: Option<ObjectId>,
    /// Whether some retarget applied at a vertex so far (identity maps included).
    pub touched: bool,
}

impl<'a> SubPath<'a> {
    fn new(mode: Mode, from: (Vec3, Vec3), light: Option<ObjectId>) -> Self {
        Self {
            mode,
            beta: Rgb::ONE,
            eta: 1.0,
            bounces: 0,
            class: None,
            edits: None,
            from,
            from_object: None,
            light,
            touched: false,
        }
    }

    /// A camera path starting at `origin`.
    pub fn eye(
        scene: &'a RenderScene,
        origin: Vec3,
        layers: Option<&'a Layers>,
        edits: Option<&'a FrameEdits>,
    ) -> Self {
        let dir = Direction::FromEye;
        Self {
            class: layers.map(|l| Class::start(l, dir, EYE)),
            edits: EditState::start(scene, edits, dir, EYE),
            ..Self::new(Mode::Radiance, (origin, Vec3::ZERO), None)
        }
    }

    /// A light path leaving light object `light` at `p` (surface normal `n`, zero for points).
    pub fn from_light(
        scene: &'a RenderScene,
        light: ObjectId,
        (p, n): (Vec3, Vec3),
        layers: Option<&'a Layers>,
        edits: Option<&'a FrameEdits>,
    ) -> Self {
        let dir = Direction::FromLight;
        let first = light_token(light);
        Self {
            class: layers.map(|l| Class::start(l, dir, first)),
            edits: EditState::start(scene, edits, dir, first),
            ..Self::new(Mode::Importance, (p, n), Some(light))
        }
    }

    /// The edit state when the scene has proxies (what contributions are weighted by).
    #[inline]
    pub fn proxies(&self) -> Option<&EditState<'a>> {
        self.edits.as_ref().filter(|e| e.has_proxies())
    }

    /// The proxy weight of the full path that ends with `tail`.
    #[inline]
    pub fn proxy_weight(&self, tail: &[(Token, Option<Vec3>)]) -> f32 {
        self.proxies().map_or(1.0, |e| e.own_weight(tail))
    }

    /// Whether light `light` illuminates the vertex the current segment starts from directly
    /// (light links).
    #[inline]
    pub fn lit_by(&self, scene: &RenderScene, light: ObjectId) -> bool {
        scene.links.lights(light, self.from_object)
    }

    /// The next vertex along `ray`. Primary rays see original representations only (the
    /// vertex they find picks among the proxies that coincide with it there, see
    /// [`EditState::pick_primary`]); every other ray picks representations for the path. On a light path's first segment, shadow
    /// links let the segment pass the objects that cast no shadow from its light, and light
    /// links end paths whose first surface the light does not illuminate. Then this side's
    /// retargets move the vertex.
    #[inline(always)]
    pub fn next(&mut self, scene: &RenderScene, ray: &Ray, rng: &mut Pcg32) -> Next {
        let first = self.bounces == 0;
        // Without edits, and past a light path's first segment where links apply, the vertex
        // is the closest hit as it is: its geometry is built where the vertex is returned. (The
        // general path below gives the same vertex through an `Option` it copies out of:
        // without this branch the path tracer took 3% more instructions and 9% more time.)
        let unlinked = !first || self.light.is_none() || scene.links.is_empty();
        if self.edits.is_none() && (self.mode == Mode::Radiance || unlinked) {
            let Some(hit) = scene.accel.intersect(ray) else {
                return Next::Miss;
            };
            let si = scene.interaction(ray, &hit);
            let bsdf = scene.bsdf(&si);
            return Next::Hit(Vertex {
                si,
                bsdf,
                moved: false,
                touched: false,
            });
        }
        let found = match (self.mode, first) {
            (Mode::Radiance, true) => scene.intersect(ray),
            (Mode::Importance, true) if !scene.links.is_empty() => {
                self.first_light_segment(scene, ray, rng)
            }
            _ => match &mut self.edits {
                Some(e) => e.intersect(scene, ray, &[], rng),
                None => scene.intersect(ray),
            },
        };
        let Some(mut si) = found else {
            return Next::Miss;
        };
        if first
            && self.mode == Mode::Radiance
            && let Some(e) = &mut self.edits
        {
            e.pick_primary(scene, ray, &si, rng);
        }
        let mut bsdf = scene.bsdf(&si);
        let (mut moved, mut touched) = (false, false);
        if let Some(e) = &mut self.edits {
            match e.retarget(scene, &mut si, &mut bsdf, self.from) {
                Retargeted::Untouched => {}
                Retargeted::Touched { moved: m } => {
                    self.touched = true;
                    touched = true;
                    moved = m;
                }
                Retargeted::Lost => return Next::Lost,
            }
        }
        if first
            && let Some(light) = self.light
            && !scene.links.lights(light, Some(si.object))
        {
            return Next::Lost;
        }
        Next::Hit(Vertex {
            si,
            bsdf,
            moved,
            touched,
        })
    }

    /// The first vertex of a light path where shadow links apply: the segment from the light
    /// ends on any surface of an object that casts no shadow from it (each is lit) or on the
    /// first surface beyond them. One of these k + 1 endpoints is picked uniformly and β is
    /// weighted by k + 1, so every one of them receives the light's full share.
    fn first_light_segment(
        &mut self,
        scene: &RenderScene,
        ray: &Ray,
        rng: &mut Pcg32,
    ) -> Option<SurfaceInteraction> {
        /// Most surfaces of linked objects considered along one segment.
        const MAX_PASSED: usize = 8;
        let skip = self.light.map_or(&[][..], |l| scene.links.shadowless(l));
        let mut hit = |r: &Ray, skip: &[u32], rng: &mut Pcg32| match &mut self.edits {
            Some(e) => e.intersect(scene, r, skip, rng),
            None => scene.intersect_skipping(r, skip),
        };
        let h = hit(ray, &[], rng)?;
        if !skip.contains(&h.object.0) {
            return Some(h);
        }
        let beyond = hit(ray, skip, rng);
        let t_end = beyond
            .as_ref()
            .map_or(f32::INFINITY, |b| (b.p - ray.o).length());
        let mut passed: ArrayVec<SurfaceInteraction, MAX_PASSED> = ArrayVec::new();
        passed.push(h);
        while !passed.is_full() {
            let last = &passed[passed.len() - 1];
            let r = spawn_ray(last.p, last.ng, ray.d);
            match hit(&r, &[], rng) {
                Some(n) if skip.contains(&n.object.0) && (n.p - ray.o).length() < t_end => {
                    passed.push(n)
                }
                _ => break,
            }
        }
        let k = passed.len() + 1;
        let pick = ((rng.next_f32() * k as f32) as usize).min(k - 1);
        self.beta *= k as f32;
        if pick < passed.len() {
            Some(passed.swap_remove(pick))
        } else {
            beyond
        }
    }

    /// Sample the BSDF at vertex `si` in the walk's transport mode, classify the vertex, and
    /// step every automaton with its token; `None` when the sample fails or the path can no
    /// longer be valid. β takes the sample's weight and, for light paths, the adjoint
    /// correction for shading normals.
    #[inline(always)]
    pub fn scatter(
        &mut self,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        rng: &mut Pcg32,
    ) -> Option<Scattered> {
        let wo = si.to_local(si.wo);
        let (u1, u2) = (rng.next_f32(), rng.next_2d());
        let bs = bsdf.sample(wo, u1, u2, self.mode)?;
        let wi = si.to_world(bs.wi);
        let token = scatter_token(bs.lobe, si.wo, wi, si.ng, si.object);
        if let Some(c) = &mut self.class {
            c.state = c.layers.set.step(c.dir, c.state, token);
        }
        if let Some(e) = &mut self.edits {
            e.step(token, si.p);
            // A proxy was picked whose filter this path can no longer match.
            if e.doomed() {
                return None;
            }
            // No edit reads the rest of this path: build it as without edits.
            if e.inert() {
                self.edits = None;
            }
        }
        let correction = match self.mode {
            Mode::Radiance => 1.0,
            Mode::Importance => shading_correction(si.wo, wi, si.frame.n, si.ng),
        };
        self.beta *= bs.weight * correction;
        self.eta *= bs.eta;
        self.from = (si.p, si.ng);
        self.from_object = Some(si.object);
        self.bounces += 1;
        Some(Scattered {
            ray: spawn_ray(si.p, si.ng, wi),
            wi,
            token,
            lobe: bs.lobe,
            pdf: bs.pdf,
        })
    }

    /// Russian roulette from `rr_depth` bounces on, with q = min(max(β) · η², 0.95) (Mitsuba
    /// 3's `path`); false when the path ends (also when β is zero).
    #[inline(always)]
    pub fn roulette(&mut self, rng: &mut Pcg32, rr_depth: u32) -> bool {
        let t_max = self.beta.max_element();
        if self.bounces >= rr_depth {
            let q = (t_max * self.eta * self.eta).min(0.95);
            if rng.next_f32() >= q {
                return false;
            }
            self.beta /= q;
        }
        t_max > 0.0
    }
}

/// Adjoint correction for shading normals (Veach thesis eq. 5.19): importance scattered from
/// `wo` to `wi` at a point with shading normal `ns` and geometric normal `ng` is f(wo, wi) times
/// |wo·ns| |wi·ng| / (|wo·ng| |wi·ns|). Clamped at 10 against grazing geometric normals. Every
/// light path applies it where it scatters, and the light tracer where it connects to the
/// camera.
#[inline]
pub fn shading_correction(wo: Vec3, wi: Vec3, ns: Vec3, ng: Vec3) -> f32 {
    let denom = wo.dot(ng).abs() * wi.dot(ns).abs();
    if denom == 0.0 {
        0.0
    } else {
        (wo.dot(ns).abs() * wi.dot(ng).abs() / denom).min(10.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With the geometric and the shading normal equal, the correction is 1; with them apart,
    /// f*(wo→wi)·|wi·ns|·correction equals f(wi→wo)·|wi·ng|·|wo·ns|/|wo·ng| (the adjoint of a
    /// BSDF with shading normals, Veach eq. 5.17–5.19) for a Lambertian f.
    #[test]
    fn shading_correction_is_the_adjoint_factor() {
        let ng = Vec3::Z;
        let wo = Vec3::new(0.3, 0.1, 0.9).normalize();
        let wi = Vec3::new(-0.5, 0.2, 0.6).normalize();
        assert_eq!(shading_correction(wo, wi, ng, ng), 1.0);
        let ns = Vec3::new(0.2, -0.1, 1.0).normalize();
        let c = shading_correction(wo, wi, ns, ng);
        let expected = wo.dot(ns).abs() * wi.dot(ng).abs() / (wo.dot(ng).abs() * wi.dot(ns).abs());
        assert!((c - expected).abs() < 1e-6);
        // Swapping the roles of the two normals inverts it.
        let inv = shading_correction(wo, wi, ng, ns);
        assert!((c * inv - 1.0).abs() < 1e-5);
    }
}
