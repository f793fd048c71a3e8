//! Unidirectional path tracing with next-event estimation and MIS, with Mitsuba 3's `path`
//! semantics: `max_depth` counts segments (1 = emitters seen directly, 2 = direct light), the
//! last extension ray still collects emission, Russian roulette from `rr_depth` with
//! q = min(max(throughput) · η², 0.95). With layers, the eye-side path class is stepped through
//! the layers' automaton vertex by vertex, and every contribution is filed under its class.
//!
//! Edits (paper §5.1.1): eye-side retargets move vertices as the camera path is built, in the
//! direction they are defined. Light-side retargets cannot be applied from the eye, so every
//! path that one of them would move is left out here and rendered by the light tracer (see
//! [`crate::session`]); the two estimators then partition path space.

use super::direct::{emission_weight, sample_light_ray};
use super::{PathSettings, PixelIntegrator};
use crate::bsdf::{Bsdf, Mode};
use crate::camera::PerspectiveCamera;
use crate::integrator::vertex::{Next, next_vertex};
use crate::interaction::SurfaceInteraction;
use crate::layers::{EYE, LayerValues, Layers, light_token, scatter_token};
use crate::proxy::ProxyPath;
use crate::retarget::{Retargets, probe};
use crate::scene::RenderScene;
use arrayvec::ArrayVec;
use pathspace_edit::{FrameEdits, Side};
use pathspace_math::ray::spawn_ray;
use pathspace_math::{Pcg32, Ray, Rgb, Vec2, Vec3};
use pathspace_paths::{Direction, MAX_PATH, MatchState, Token};

/// The path tracer.
#[derive(Clone, Copy, Debug)]
pub struct PathTracer<'a> {
    /// Depth limits.
    pub settings: PathSettings,
    /// Retarget edits of the frame.
    pub edits: PathEdits<'a>,
}

/// The retargets a path tracer consults.
#[derive(Clone, Copy, Debug, Default)]
pub struct PathEdits<'a> {
    /// Eye-side retargets, applied while the camera path is built.
    pub eye: Option<Retargets<'a>>,
    /// Light-side retargets: paths they would move are excluded (the light tracer has them).
    pub light: Option<Retargets<'a>>,
    /// The frame's edits (their filters decide which proxies a path may see).
    pub frame: Option<&'a FrameEdits>,
    /// Shadow rays trace the proxy representation their path owns instead of picking one at
    /// random (lower variance; see [`ProxyPath::occluded_owned`]).
    pub owned_shadows: bool,
}

impl<'a> PathEdits<'a> {
    /// The retargets of a frame's edits.
    pub fn of(edits: &'a FrameEdits) -> Self {
        Self {
            eye: Retargets::new(edits, Side::Eye),
            light: Retargets::new(edits, Side::Light),
            frame: Some(edits),
            owned_shadows: true,
        }
    }
}

/// A camera-path vertex as a light-side filter sees it: probe token, the token of the lobe
/// the path scattered by, and the position.
#[derive(Clone, Copy)]
struct Vertex {
    probe: Token,
    token: Token,
    p: Vec3,
}

/// Whether a light-side retarget would move a vertex of the path that reaches light `light`
/// through `last` (probe, token of the lobe used there, position) and then the camera path's
/// earlier vertices.
fn moved_by(r: &Retargets, light: Token, last: Option<Vertex>, path: &[Vertex]) -> bool {
    let vertices = last.iter().chain(path.iter().rev());
    r.touches_path(light, vertices.map(|v| (v.probe, v.token, v.p)))
}

/// Where the previous bounce was, for MIS on emission found by BSDF sampling.
#[derive(Clone, Copy)]
struct PrevVertex {
    p: Vec3,
    bsdf_pdf: f32,
    delta: bool,
}

/// The layers and this path's state in their eye-side automaton.
struct Classifier<'a> {
    layers: &'a Layers,
    state: MatchState,
}

impl Classifier<'_> {
    /// File `value`, carried by the path so far closed with `last`, under its layers.
    #[inline]
    fn add(&self, last: Token, value: Rgb, out: &mut LayerValues) {
        let s = self.layers.set.step(Direction::FromEye, self.state, last);
        self.layers.add(Direction::FromEye, s, value, out);
    }
}

impl PathTracer<'_> {
    /// A path tracer without edits.
    pub fn new(settings: PathSettings) -> Self {
        Self {
            settings,
            edits: PathEdits::default(),
        }
    }

    /// Radiance along `ray` (pbrt's `Li`); with `layers`, also its split by path class.
    pub fn li(
        &self,
        scene: &RenderScene,
        mut ray: Ray,
        rng: &mut Pcg32,
        layers: Option<&Layers>,
        out: &mut LayerValues,
    ) -> Rgb {
        let mut class = layers.map(|l| Classifier {
            layers: l,
            state: l
                .set
                .step(Direction::FromEye, l.set.start(Direction::FromEye), EYE),
        });
        let mut result = Rgb::ZERO;
        let mut throughput = Rgb::ONE;
        let mut eta = 1.0f32;
        let mut prev: Option<PrevVertex> = None;
        let mut depth = 0u32;
        let (eye_edits, light_edits) = (self.edits.eye, self.edits.light);
        let mut eye_state = eye_edits.map(|r| r.start(EYE));
        // Where the current segment starts (an eye-side retarget re-aims it).
        let (mut from_p, mut from_n) = (ray.o, Vec3::ZERO);
        // The camera path's vertices, for the light-side exclusion test.
        let mut path: ArrayVec<Vertex, MAX_PATH> = ArrayVec::new();
        // Proxy choices; the primary ray sees originals only.
        let mut linked = ProxyPath::start(scene, self.edits.frame, Direction::FromEye, EYE);
        loop {
            let proxies = linked.as_mut().filter(|_| depth > 0);
            let retarget = eye_edits.as_ref().zip(eye_state);
            let next = next_vertex(scene, &ray, proxies, retarget, (from_p, from_n), rng);
            let (si, bsdf) = match next {
                Next::Hit(si, bsdf, moved) => {
                    // Only this direction reaches a moved vertex: no MIS with light sampling
                    // for emission found there.
                    if moved && let Some(pv) = &mut prev {
                        pv.delta = true;
                    }
                    (si, bsdf)
                }
                Next::Lost => break,
                Next::Miss => {
                    for &li in &scene.lights.environment {
                        let le = scene.lights.lights[li as usize].le_environment(ray.d);
                        let w = match prev {
                            Some(pv) if !pv.delta => emission_weight(
                                scene,
                                li as usize,
                                pv.p,
                                pv.bsdf_pdf,
                                ray.o + ray.d,
                                -ray.d,
                            ),
                            _ => 1.0,
                        };
                        let light = light_token(scene.lights.objects[li as usize]);
                        if light_edits.is_some_and(|r| moved_by(&r, light, None, &path)) {
                            continue;
                        }
                        let w = w * linked.map_or(1.0, |l| l.weight(&l.choices, &[(light, None)]));
                        let c = throughput * le * w;
                        result += c;
                        if let Some(cl) = &class {
                            cl.add(light, c, out);
                        }
                    }
                    break;
                }
            };
            if let Some((light, le)) = scene.emitted(&si)
                && !light_edits.is_some_and(|r| moved_by(&r, light_token(si.object), None, &path))
            {
                let w = match prev {
                    Some(pv) if !pv.delta => {
                        emission_weight(scene, light, pv.p, pv.bsdf_pdf, si.p, si.frame.n)
                    }
                    _ => 1.0,
                };
                let token = light_token(si.object);
                let w = w * linked.map_or(1.0, |l| l.weight(&l.choices, &[(token, None)]));
                let c = throughput * le * w;
                result += c;
                if let Some(cl) = &class {
                    cl.add(light_token(si.object), c, out);
                }
            }
            if self.settings.max_depth.is_some_and(|m| depth + 1 >= m) {
                break;
            }
            let wo = si.to_local(si.wo);
            let smooth = bsdf.has_smooth();
            if smooth && !scene.lights.is_empty() {
                let edits = (linked.as_ref(), light_edits.as_ref(), &path[..]);
                result += self.direct(scene, &si, &bsdf, edits, rng, throughput, &class, out);
            }
            let u1 = rng.next_f32();
            let u2 = rng.next_2d();
            let Some(bs) = bsdf.sample(wo, u1, u2, Mode::Radiance) else {
                break;
            };
            let wi = si.to_world(bs.wi);
            let token = scatter_token(bs.lobe, si.wo, wi, si.ng, si.object);
            if let Some(cl) = &mut class {
                cl.state = cl.layers.set.step(Direction::FromEye, cl.state, token);
            }
            if let (Some(r), Some(st)) = (eye_edits, &mut eye_state) {
                *st = r.step(*st, token, si.p);
            }
            if let Some(l) = &mut linked {
                l.step(token, si.p);
                // A proxy was picked whose filter this path can no longer match.
                if l.doomed() {
                    break;
                }
            }
            if light_edits.is_some() {
                // Longer paths cannot be classified; Russian roulette makes them vanishingly
                // rare.
                if path.is_full() {
                    break;
                }
                path.push(Vertex {
                    probe: probe(si.object, smooth),
                    token,
                    p: si.p,
                });
            }
            (from_p, from_n) = (si.p, si.ng);
            throughput *= bs.weight;
            eta *= bs.eta;
            prev = Some(PrevVertex {
                p: si.p,
                bsdf_pdf: bs.pdf,
                delta: bs.is_delta(),
            });
            ray = spawn_ray(si.p, si.ng, wi);
            depth += 1;
            let t_max = throughput.max_element();
            if depth >= self.settings.rr_depth {
                let q = (t_max * eta * eta).min(0.95);
                if rng.next_f32() >= q {
                    break;
                }
                throughput /= q;
            }
            if t_max == 0.0 {
                break;
            }
        }
        result
    }
}

impl PathTracer<'_> {
    /// Next-event estimation at `si`: one light sample, per lobe of the BSDF, left out where a
    /// light-side retarget would move the path, weighted by the path's proxy choices.
    #[allow(clippy::too_many_arguments)]
    fn direct(
        &self,
        scene: &RenderScene,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        (linked, light_edits, path): (Option<&ProxyPath>, Option<&Retargets>, &[Vertex]),
        rng: &mut Pcg32,
        throughput: Rgb,
        class: &Option<Classifier>,
        out: &mut LayerValues,
    ) -> Rgb {
        let wo = si.to_local(si.wo);
        let Some((d, shadow)) = sample_light_ray(scene, si, bsdf, wo, rng, true) else {
            return Rgb::ZERO;
        };
        let owned = self.edits.owned_shadows && linked.is_some();
        // The shadow ray is a segment of the path: it picks like the path, in a copy of its
        // choices — or, owned, tests what the full path owns (per lobe, below).
        let mut nee = linked.map(|l| l.choices);
        if !owned {
            let blocked = match (linked, &mut nee) {
                (Some(l), Some(c)) => l.occluded(scene, &shadow, c, rng),
                _ => scene.occluded(&shadow),
            };
            if blocked {
                return Rgb::ZERO;
            }
        }
        let light = light_token(scene.lights.objects[d.light]);
        let mut result = Rgb::ZERO;
        for (lobe, f) in d.f.values.iter().filter_map(|(l, f)| l.map(|l| (l, *f))) {
            let token = scatter_token(lobe, si.wo, d.wi, si.ng, si.object);
            let here = Vertex {
                probe: probe(si.object, true),
                token,
                p: si.p,
            };
            if light_edits.is_some_and(|r| moved_by(r, light, Some(here), path)) {
                continue;
            }
            let tail = [(token, Some(si.p)), (light, None)];
            let w = match (linked, &nee) {
                (Some(l), _) if owned => {
                    if l.occluded_owned(scene, &shadow, &tail) {
                        continue;
                    }
                    l.weight(&l.choices, &tail)
                }
                (Some(l), Some(c)) => l.weight(c, &tail),
                _ => 1.0,
            };
            if w == 0.0 {
                continue;
            }
            let c = throughput * f * d.li * w;
            result += c;
            if let Some(cl) = class {
                let s = cl.layers.set.step(Direction::FromEye, cl.state, token);
                Classifier {
                    layers: cl.layers,
                    state: s,
                }
                .add(light, c, out);
            }
        }
        result
    }
}

impl PixelIntegrator for PathTracer<'_> {
    fn sample(
        &self,
        scene: &RenderScene,
        camera: &PerspectiveCamera,
        p: Vec2,
        rng: &mut Pcg32,
        layers: Option<&Layers>,
        out: &mut LayerValues,
    ) -> Rgb {
        self.li(scene, camera.generate_ray(p), rng, layers, out)
    }
}
