//! Light tracing (particle tracing, Mitsuba's `ptracer`): paths start at the lights, scatter
//! with the adjoint BSDFs, and every vertex is connected to the camera and splatted where it
//! projects. It is the estimator that builds paths in the light's direction, so edits defined
//! on light sub-paths can be rendered with it. `max_depth` counts segments including the one to
//! the camera, as in the path tracer, so both estimate the same image.

use super::PathSettings;
use crate::bsdf::Mode;
use crate::camera::PerspectiveCamera;
use crate::integrator::vertex::{Next, next_vertex};
use crate::layers::{EYE, LayerValues, Layers, MAX_LAYERS, light_token, scatter_token};
use crate::proxy::ProxyPath;
use crate::retarget::Retargets;
use crate::scene::RenderScene;
use pathspace_edit::FrameEdits;
use pathspace_math::ray::{spawn_ray, spawn_ray_to};
use pathspace_math::{Pcg32, Ray, Rgb, Vec2, Vec3};
use pathspace_paths::Direction;

/// The light tracer.
#[derive(Clone, Copy, Debug)]
pub struct LightTracer {
    /// Depth limits.
    pub settings: PathSettings,
}

/// The edits a light tracer applies: light-side retargets (optionally splatting only the
/// paths they move) and proxies.
#[derive(Clone, Copy)]
pub struct LightEdits<'a> {
    /// The frame's edits.
    pub frame: &'a FrameEdits,
    /// Its light-side retargets.
    pub retargets: Option<Retargets<'a>>,
    /// Splat only paths that some edit moved (the path tracer renders the rest, §5.1.1).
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
        let start = |l: &Layers| l.set.start(Direction::FromLight);
        let mut state = layers.map(|l| {
            l.set.step(
                Direction::FromLight,
                start(l),
                light_token(lights.objects[li]),
            )
        });
        // Layer values of a contribution whose last scattering vertex is `vertex` (or none).
        let classify = |state: Option<pathspace_paths::MatchState>,
                        vertex: Option<pathspace_paths::Token>,
                        value: Rgb| {
            let mut out = [Rgb::ZERO; MAX_LAYERS];
            if let (Some(l), Some(mut s)) = (layers, state) {
                if let Some(t) = vertex {
                    s = l.set.step(Direction::FromLight, s, t);
                }
                l.add(
                    Direction::FromLight,
                    l.set.step(Direction::FromLight, s, EYE),
                    value,
                    &mut out,
                );
            }
            out
        };
        let retargets = edits.and_then(|e| e.retargets.as_ref());
        let only_moved = edits.is_some_and(|e| e.only_moved);
        let first = light_token(lights.objects[li]);
        let mut edit_state = retargets.map(|r| r.start(first));
        // Proxy choices; the camera connections see originals only.
        let frame = edits.map(|e| e.frame);
        let mut linked = ProxyPath::start(scene, frame, Direction::FromLight, first);
        // Emission seen directly: the light's own point connected to the camera.
        if !e.infinite
            && !only_moved
            && let Some(c) = camera.connect(e.p)
        {
            let le = e.positional * (light.le_towards(e.n, c.wi) / pmf);
            if le != Rgb::ZERO && !scene.occluded(&connection_ray(e.p, e.n, c.position)) {
                let v = le * c.importance;
                splat(c.raster, v, &classify(state, None, v));
            }
        }
        let power = e.weight / pmf;
        let mut throughput = Rgb::ONE;
        let mut eta = 1.0f32;
        let mut ray = if e.n == Vec3::ZERO {
            Ray::new(e.p, e.d)
        } else {
            spawn_ray(e.p, e.n, e.d)
        };
        let mut depth = 1u32; // segments so far
        let (mut prev_p, mut prev_n) = (e.p, e.n);
        let mut moved = false;
        loop {
            let retarget = retargets.zip(edit_state);
            let (si, bsdf) = match next_vertex(
                scene,
                &ray,
                linked.as_mut(),
                retarget,
                (prev_p, prev_n),
                rng,
            ) {
                Next::Hit(si, bsdf, m) => {
                    moved |= m;
                    (si, bsdf)
                }
                Next::Miss | Next::Lost => break,
            };
            // Connect to the camera: one more segment.
            if self.settings.max_depth.is_none_or(|m| depth < m)
                && (moved || !only_moved)
                && let Some(c) = camera.connect(si.p)
            {
                let (wo, wi) = (si.to_local(si.wo), si.to_local(c.wi));
                let lobes = bsdf.eval_lobes(wo, wi, Mode::Importance);
                let scale = power
                    * throughput
                    * (shading_correction(si.wo, c.wi, si.frame.n, si.ng) * c.importance);
                if lobes.total() != Rgb::ZERO
                    && !scene.occluded(&spawn_ray_to(si.p, si.ng, c.position))
                {
                    let mut out = [Rgb::ZERO; MAX_LAYERS];
                    let mut total = Rgb::ZERO;
                    for (lobe, f) in lobes.values.iter().filter_map(|(l, f)| l.map(|l| (l, *f))) {
                        let token = scatter_token(lobe, si.wo, c.wi, si.ng, si.object);
                        let w = linked.map_or(1.0, |l| {
                            l.weight(&l.choices, &[(token, Some(si.p)), (EYE, None)])
                        });
                        if w == 0.0 {
                            continue;
                        }
                        let part = classify(state, Some(token), scale * f * w);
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
            let wo = si.to_local(si.wo);
            let (u1, u2) = (rng.next_f32(), rng.next_2d());
            let Some(bs) = bsdf.sample(wo, u1, u2, Mode::Importance) else {
                break;
            };
            let wi = si.to_world(bs.wi);
            let token = scatter_token(bs.lobe, si.wo, wi, si.ng, si.object);
            if let (Some(l), Some(s)) = (layers, &mut state) {
                *s = l.set.step(Direction::FromLight, *s, token);
            }
            if let (Some(r), Some(s)) = (retargets, &mut edit_state) {
                *s = r.step(*s, token, si.p);
            }
            if let Some(l) = &mut linked {
                l.step(token, si.p);
                if l.doomed() {
                    break;
                }
            }
            (prev_p, prev_n) = (si.p, si.ng);
            throughput *= bs.weight * shading_correction(si.wo, wi, si.frame.n, si.ng);
            eta *= bs.eta;
            ray = spawn_ray(si.p, si.ng, wi);
            depth += 1;
            let t_max = throughput.max_element();
            if depth > self.settings.rr_depth {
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
    }
}

/// Shadow ray from a light's point to the camera (offset only when the light has a surface).
fn connection_ray(p: Vec3, n: Vec3, target: Vec3) -> Ray {
    if n == Vec3::ZERO {
        let d = target - p;
        let dist = d.length();
        Ray::with_t_max(p, d / dist, dist * (1.0 - 1e-4))
    } else {
        spawn_ray_to(p, n, target)
    }
}

/// Adjoint correction for shading normals (Veach thesis eq. 5.19): importance scattered from
/// `wo` to `wi` at a point with shading normal `ns` and geometric normal `ng`.
#[inline]
fn shading_correction(wo: Vec3, wi: Vec3, ns: Vec3, ng: Vec3) -> f32 {
    let denom = wo.dot(ng).abs() * wi.dot(ns).abs();
    if denom == 0.0 {
        0.0
    } else {
        (wo.dot(ns).abs() * wi.dot(ng).abs() / denom).min(10.0)
    }
}
