//! Light tracing (particle tracing, Mitsuba's `ptracer`): paths start at the lights, scatter
//! with the adjoint BSDFs, and every vertex is connected to the camera and splatted where it
//! projects. It is the estimator that builds paths in the light's direction, so edits defined
//! on light sub-paths can be rendered with it. `max_depth` counts segments including the one to
//! the camera, as in the path tracer, so both estimate the same image.

use super::PathSettings;
use super::walk::{Next, SubPath, Vertex, shading_correction};
use crate::bsdf::Mode;
use crate::camera::PerspectiveCamera;
use crate::interaction::SurfaceInteraction;
use crate::layers::{EYE, LayerValues, Layers, MAX_LAYERS, scatter_token};
use crate::scene::RenderScene;
use pathspace_edit::FrameEdits;
use pathspace_math::ray::{spawn_ray, spawn_ray_to};
use pathspace_math::{Pcg32, Ray, Rgb, Vec2, Vec3};
use pathspace_paths::Token;

/// The light tracer.
#[derive(Clone, Copy, Debug)]
pub struct LightTracer {
    /// Depth limits.
    pub settings: PathSettings,
}

/// The edits a light tracer applies (light-side retargets and proxies, through the walk's edit
/// state), optionally splatting only the paths a retarget applied to.
#[derive(Clone, Copy)]
pub struct LightEdits<'a> {
    /// The frame's edits.
    pub frame: &'a FrameEdits,
    /// Splat only paths at which some retarget applied, identity maps included (the path
    /// tracer renders the rest, §5.1.1; both test the same set).
    pub only_moved: bool,
}

impl LightTracer {
    /// Trace one light path; `splat(raster, value, layer values)` receives each camera
    /// connection. A splat of value v, times pixel count / photon count, estimates a
    /// box-filtered pixel. With `layers`, the light-side class is stepped vertex by vertex;
    /// with `edits`, light-side retargets move vertices as in SPPM's photon pass.
    pub fn trace(
        &self,
        scene: &RenderScene,
        camera: &PerspectiveCamera,
        rng: &mut Pcg32,
        layers: Option<&Layers>,
        edits: Option<&LightEdits>,
        splat: &mut impl FnMut(Vec2, Rgb, &LayerValues),
    ) {
        let lights = &scene.lights;
        if lights.is_empty() {
            return;
        }
        let (li, pmf, _) = lights.select(rng.next_f32());
        let light = &lights.lights[li];
        let (u1, u2) = (rng.next_2d(), rng.next_2d());
        let Some(e) = light.sample_le(u1, u2, scene.center, scene.radius) else {
            return;
        };
        let object = lights.objects[li];
        let only_moved = edits.is_some_and(|e| e.only_moved);
        let frame = edits.map(|e| e.frame);
        let mut walk = SubPath::from_light(scene, object, (e.p, e.n), layers, frame);
        // Layer values of a contribution whose path so far is closed by `tail`.
        let classify = |walk: &SubPath, tail: &[Token], value: Rgb| {
            let mut out = [Rgb::ZERO; MAX_LAYERS];
            if let Some(c) = &walk.class {
                c.add(tail, value, &mut out);
            }
            out
        };
        // Emission seen directly: the light's own point connected to the camera.
        if !e.infinite
            && !only_moved
            && let Some(c) = camera.connect(e.p)
        {
            let le = e.positional * (light.le_towards(e.n, c.wi) / pmf);
            if le != Rgb::ZERO && !scene.occluded(&connection_ray(e.p, e.n, c.position)) {
                let v = le * c.importance;
                splat(c.raster, v, &classify(&walk, &[EYE], v));
            }
        }
        let power = e.weight / pmf;
        let mut ray = if e.n == Vec3::ZERO {
            Ray::new(e.p, e.d)
        } else {
            spawn_ray(e.p, e.n, e.d)
        };
        while let Next::Hit(Vertex { si, bsdf, .. }) = walk.next(scene, &ray, rng) {
            // Segments so far: the light's, then one per bounce.
            let depth = walk.bounces + 1;
            // Connect to the camera: one more segment.
            if self.settings.max_depth.is_none_or(|m| depth < m)
                && (walk.touched || !only_moved)
                && let Some(c) = camera.connect(si.p)
                && (si.rep == 0 || seen_as_original(scene, &si, c.position))
            {
                let (wo, wi) = (si.to_local(si.wo), si.to_local(c.wi));
                let lobes = bsdf.eval_lobes(wo, wi, Mode::Importance);
                let scale = power
                    * walk.beta
                    * (shading_correction(si.wo, c.wi, si.frame.n, si.ng) * c.importance);
                if lobes.total() != Rgb::ZERO
                    && !scene.occluded(&spawn_ray_to(si.p, si.ng, c.position))
                {
                    let mut out = [Rgb::ZERO; MAX_LAYERS];
                    let mut total = Rgb::ZERO;
                    for (lobe, f) in lobes
                        .pairs()
                        .into_iter()
                        .filter_map(|(l, f)| l.map(|l| (l, f)))
                    {
                        let token = scatter_token(lobe, si.wo, c.wi, si.ng, si.object);
                        let w = walk.proxy_weight(&[(token, Some(si.p)), (EYE, None)]);
                        if w == 0.0 {
                            continue;
                        }
                        let part = classify(&walk, &[token, EYE], scale * f * w);
                        out.iter_mut().zip(part).for_each(|(o, p)| *o += p);
                        total += scale * f * w;
                    }
                    if total != Rgb::ZERO {
                        splat(c.raster, total, &out);
                    }
                }
            }
            if self.settings.max_depth.is_some_and(|m| depth + 2 > m) {
                break;
            }
            let Some(s) = walk.scatter(&si, &bsdf, rng) else {
                break;
            };
            ray = s.ray;
            if !walk.roulette(rng, self.settings.rr_depth) {
                break;
            }
        }
    }
}

/// Whether a vertex on a proxy is where the camera would see its original: the camera sees
/// originals only, so a proxy contributes to the image only where it lies on its original (an
/// identity proxy), never as a moved copy.
pub(crate) fn seen_as_original(scene: &RenderScene, si: &SurfaceInteraction, eye: Vec3) -> bool {
    let d = si.p - eye;
    let dist = d.length();
    scene
        .intersect(&Ray::new(eye, d / dist))
        .is_some_and(|h| h.object == si.object && (h.p - si.p).length() <= 1e-3 * dist.max(1.0))
}

/// Shadow ray from a light's point to the camera (offset only when the light has a surface).
pub(crate) fn connection_ray(p: Vec3, n: Vec3, target: Vec3) -> Ray {
    if n == Vec3::ZERO {
        let d = target - p;
        let dist = d.length();
        Ray::with_t_max(p, d / dist, dist * (1.0 - 1e-4))
    } else {
        spawn_ray_to(p, n, target)
    }
}
