//! Light tracing (particle tracing, Mitsuba's `ptracer`): paths start at the lights, scatter
//! with the adjoint BSDFs, and every vertex is connected to the camera and splatted where it
//! projects. It is the estimator that builds paths in the light's direction, so edits defined
//! on light sub-paths can be rendered with it. `max_depth` counts segments including the one to
//! the camera, as in the path tracer, so both estimate the same image.

use super::PathSettings;
use crate::bsdf::Mode;
use crate::camera::PerspectiveCamera;
use crate::scene::RenderScene;
use pathspace_math::ray::{spawn_ray, spawn_ray_to};
use pathspace_math::{Pcg32, Ray, Rgb, Vec2, Vec3};

/// The light tracer.
#[derive(Clone, Copy, Debug)]
pub struct LightTracer {
    /// Depth limits.
    pub settings: PathSettings,
}

impl LightTracer {
    /// Trace one light path; `splat(raster, value)` receives each camera connection. A splat
    /// of value v, times pixel count / photon count, estimates a box-filtered pixel.
    pub fn trace(
        &self,
        scene: &RenderScene,
        camera: &PerspectiveCamera,
        rng: &mut Pcg32,
        splat: &mut impl FnMut(Vec2, Rgb),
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
        // Emission seen directly: the light's own point connected to the camera.
        if !e.infinite
            && let Some(c) = camera.connect(e.p)
        {
            let le = e.positional * (light.le_towards(e.n, c.wi) / pmf);
            if le != Rgb::ZERO && !scene.occluded(&connection_ray(e.p, e.n, c.position)) {
                splat(c.raster, le * c.importance);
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
        while let Some(si) = scene.intersect(&ray) {
            // Connect to the camera: one more segment.
            if self.settings.max_depth.is_none_or(|m| depth < m)
                && let Some(c) = camera.connect(si.p)
            {
                let bsdf = scene.bsdf(&si);
                let (wo, wi) = (si.to_local(si.wo), si.to_local(c.wi));
                let f = bsdf.eval(wo, wi, Mode::Importance)
                    * shading_correction(si.wo, c.wi, si.frame.n, si.ng);
                if f != Rgb::ZERO && !scene.occluded(&spawn_ray_to(si.p, si.ng, c.position)) {
                    splat(c.raster, power * throughput * f * c.importance);
                }
            }
            if self.settings.max_depth.is_some_and(|m| depth + 2 > m) {
                break;
            }
            let bsdf = scene.bsdf(&si);
            let wo = si.to_local(si.wo);
            let (u1, u2) = (rng.next_f32(), rng.next_2d());
            let Some(bs) = bsdf.sample(wo, u1, u2, Mode::Importance) else {
                break;
            };
            let wi = si.to_world(bs.wi);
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
