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
use super::walk::{Next, SubPath};
use super::{PathSettings, PixelIntegrator};
use crate::bsdf::Bsdf;
use crate::camera::PerspectiveCamera;
use crate::interaction::SurfaceInteraction;
use crate::layers::{LayerValues, Layers, light_token, scatter_token};
use crate::retarget::{Probe, Retargets};
use crate::scene::RenderScene;
use arrayvec::ArrayVec;
use pathspace_edit::{FrameEdits, Side};
use pathspace_math::{Pcg32, Ray, Rgb, Vec2, Vec3};
use pathspace_paths::{MAX_PATH, Token};
use pathspace_scene::LobeKind;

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
    /// Light-side retargets: paths they would move are excluded (the light tracer has them).
    pub light: Option<Retargets<'a>>,
    /// The frame's edits: eye-side retargets move vertices as the camera path is built, and
    /// their filters decide which proxies a path may see.
    pub frame: Option<&'a FrameEdits>,
    /// Shadow rays trace the proxy representation their path owns instead of picking one at
    /// random (lower variance; see [`crate::edit_state::EditState::occluded_owned`]).
    pub owned_shadows: bool,
}

impl<'a> PathEdits<'a> {
    /// The retargets of a frame's edits.
    pub fn of(edits: &'a FrameEdits) -> Self {
        Self {
            light: Retargets::new(edits, Side::Light),
            frame: Some(edits),
            owned_shadows: true,
        }
    }
}

/// A camera-path vertex as a light-side filter sees it: its probe, the token of the lobe the
/// path scattered by, and the position.
#[derive(Clone, Copy)]
struct Vertex {
    probe: Probe,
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
        let mut walk = SubPath::eye(scene, ray.o, layers, self.edits.frame);
        let mut result = Rgb::ZERO;
        let mut prev: Option<PrevVertex> = None;
        let light_edits = self.edits.light;
        // The camera path's vertices, for the light-side exclusion test.
        let mut path: ArrayVec<Vertex, MAX_PATH> = ArrayVec::new();
        loop {
            let (si, bsdf) = match walk.next(scene, &ray, rng) {
                Next::Hit(v) => {
                    // Only this direction reaches a moved vertex: no MIS with light sampling
                    // for emission found there.
                    if v.moved
                        && let Some(pv) = &mut prev
                    {
                        pv.delta = true;
                    }
                    (v.si, v.bsdf)
                }
                Next::Lost => break,
                Next::Miss => {
                    for &li in &scene.lights.environment {
                        let object = scene.lights.objects[li as usize];
                        let light = light_token(object);
                        if !walk.lit_by(scene, object)
                            || light_edits.is_some_and(|r| moved_by(&r, light, None, &path))
                        {
                            continue;
                        }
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
                        let c = walk.beta * le * (w * walk.proxy_weight(&[(light, None)]));
                        result += c;
                        if let Some(cl) = &walk.class {
                            cl.add(&[light], c, out);
                        }
                    }
                    break;
                }
            };
            if let Some((light, le)) = scene.emitted(&si) {
                let token = light_token(si.object);
                if walk.lit_by(scene, si.object)
                    && !light_edits.is_some_and(|r| moved_by(&r, token, None, &path))
                {
                    let w = match prev {
                        Some(pv) if !pv.delta => {
                            emission_weight(scene, light, pv.p, pv.bsdf_pdf, si.p, si.frame.n)
                        }
                        _ => 1.0,
                    };
                    let c = walk.beta * le * (w * walk.proxy_weight(&[(token, None)]));
                    result += c;
                    if let Some(cl) = &walk.class {
                        cl.add(&[token], c, out);
                    }
                }
            }
            if self
                .settings
                .max_depth
                .is_some_and(|m| walk.bounces + 1 >= m)
            {
                break;
            }
            if bsdf.has_smooth() && !scene.lights.is_empty() {
                result += self.direct(scene, &si, &bsdf, &walk, &path, rng, out);
            }
            let probe = Probe::new(si.object, &bsdf);
            let Some(s) = walk.scatter(&si, &bsdf, rng) else {
                break;
            };
            if light_edits.is_some() {
                // Longer paths cannot be classified; Russian roulette makes them vanishingly
                // rare.
                if path.is_full() {
                    break;
                }
                path.push(Vertex {
                    probe,
                    token: s.token,
                    p: si.p,
                });
            }
            prev = Some(PrevVertex {
                p: si.p,
                bsdf_pdf: s.pdf,
                delta: s.lobe.kind == LobeKind::Specular,
            });
            ray = s.ray;
            if !walk.roulette(rng, self.settings.rr_depth) {
                break;
            }
        }
        result
    }
}

impl PathTracer<'_> {
    /// Next-event estimation at `si`: one light sample, per lobe of the BSDF, left out where a
    /// light-side retarget would move the path or a light link says the light does not light
    /// this surface, weighted by the path's proxy choices. Shadow links let the shadow ray pass
    /// the objects that cast no shadow from the light; where one of them is in the way, BSDF
    /// sampling cannot find this path, so the sample takes the full weight instead of its MIS
    /// share.
    #[allow(clippy::too_many_arguments)]
    fn direct(
        &self,
        scene: &RenderScene,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        walk: &SubPath,
        path: &[Vertex],
        rng: &mut Pcg32,
        out: &mut LayerValues,
    ) -> Rgb {
        let wo = si.to_local(si.wo);
        let Some((d, shadow)) = sample_light_ray(scene, si, bsdf, wo, rng, true) else {
            return Rgb::ZERO;
        };
        let object = scene.lights.objects[d.light];
        if !scene.links.lights(object, Some(si.object)) {
            return Rgb::ZERO;
        }
        let skip = scene.links.shadowless(object);
        let linked = walk.proxies();
        // Nothing reads the lobes one by one (no retargets, proxies, layers or shadow links):
        // the contribution is their sum behind one shadow ray.
        if self.edits.light.is_none() && linked.is_none() && walk.class.is_none() && skip.is_empty()
        {
            if scene.occluded(&shadow) {
                return Rgb::ZERO;
            }
            // Summed as below, lobe by lobe, so that the image is the same either way.
            let mut result = Rgb::ZERO;
            for (lobe, f) in d.f.pairs() {
                if lobe.is_some() {
                    result += walk.beta * f * d.li;
                }
            }
            return result;
        }
        let owned = self.edits.owned_shadows && linked.is_some();
        // The shadow ray is a segment of the path: it picks like the path, in a copy of its
        // choices — or, owned, tests what the full path owns (per lobe, below).
        let mut nee = linked.map(|l| l.choices);
        if !owned {
            let blocked = match (linked, &mut nee) {
                (Some(l), Some(c)) => l.occluded(scene, &shadow, skip, c, rng),
                _ => scene.occluded_skipping(&shadow, skip),
            };
            if blocked {
                return Rgb::ZERO;
            }
        }
        let li = if !skip.is_empty() && scene.occluded(&shadow) {
            d.li_full
        } else {
            d.li
        };
        let light = light_token(object);
        let mut result = Rgb::ZERO;
        for (lobe, f) in
            d.f.pairs()
                .into_iter()
                .filter_map(|(l, f)| l.map(|l| (l, f)))
        {
            // Only edits and layers read the vertex's token.
            let token = || scatter_token(lobe, si.wo, d.wi, si.ng, si.object);
            if let Some(r) = &self.edits.light {
                let here = Vertex {
                    probe: Probe::new(si.object, bsdf),
                    token: token(),
                    p: si.p,
                };
                if moved_by(r, light, Some(here), path) {
                    continue;
                }
            }
            let tail = || [(token(), Some(si.p)), (light, None)];
            let w = match (linked, &nee) {
                (Some(l), _) if owned => {
                    let tail = tail();
                    if l.occluded_owned(scene, &shadow, skip, &tail) {
                        continue;
                    }
                    l.own_weight(&tail)
                }
                (Some(l), Some(c)) => l.weight(c, &tail()),
                _ => 1.0,
            };
            if w == 0.0 {
                continue;
            }
            let c = walk.beta * f * li * w;
            result += c;
            if let Some(cl) = &walk.class {
                cl.add(&[token(), light], c, out);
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
