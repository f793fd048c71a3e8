//! Unidirectional path tracing with next-event estimation and MIS, with Mitsuba 3's `path`
//! semantics: `max_depth` counts segments (1 = emitters seen directly, 2 = direct light), the
//! last extension ray still collects emission, Russian roulette from `rr_depth` with
//! q = min(max(throughput) · η², 0.95).

use super::direct::{emission_weight, sample_direct};
use super::{PathSettings, PixelIntegrator};
use crate::bsdf::Mode;
use crate::camera::PerspectiveCamera;
use crate::scene::RenderScene;
use pathspace_math::ray::spawn_ray;
use pathspace_math::{Pcg32, Ray, Rgb, Vec2, Vec3};

/// The path tracer.
#[derive(Clone, Copy, Debug)]
pub struct PathTracer {
    /// Depth limits.
    pub settings: PathSettings,
}

/// Where the previous bounce was, for MIS on emission found by BSDF sampling.
#[derive(Clone, Copy)]
struct PrevVertex {
    p: Vec3,
    bsdf_pdf: f32,
    delta: bool,
}

impl PathTracer {
    /// Radiance along `ray` (pbrt's `Li`).
    pub fn li(&self, scene: &RenderScene, mut ray: Ray, rng: &mut Pcg32) -> Rgb {
        let mut result = Rgb::ZERO;
        let mut throughput = Rgb::ONE;
        let mut eta = 1.0f32;
        let mut prev: Option<PrevVertex> = None;
        let mut depth = 0u32;
        loop {
            let Some(si) = scene.intersect(&ray) else {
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
                    result += throughput * le * w;
                }
                break;
            };
            if let Some((light, le)) = scene.emitted(&si) {
                let w = match prev {
                    Some(pv) if !pv.delta => {
                        emission_weight(scene, light, pv.p, pv.bsdf_pdf, si.p, si.frame.n)
                    }
                    _ => 1.0,
                };
                result += throughput * le * w;
            }
            if self.settings.max_depth.is_some_and(|m| depth + 1 >= m) {
                break;
            }
            let bsdf = scene.bsdf(&si);
            let wo = si.to_local(si.wo);
            if bsdf.has_smooth() && !scene.lights.is_empty() {
                result += throughput * sample_direct(scene, &si, &bsdf, wo, rng);
            }
            let u1 = rng.next_f32();
            let u2 = rng.next_2d();
            let Some(bs) = bsdf.sample(wo, u1, u2, Mode::Radiance) else {
                break;
            };
            throughput *= bs.weight;
            eta *= bs.eta;
            prev = Some(PrevVertex {
                p: si.p,
                bsdf_pdf: bs.pdf,
                delta: bs.is_delta(),
            });
            ray = spawn_ray(si.p, si.ng, si.to_world(bs.wi));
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

impl PixelIntegrator for PathTracer {
    fn sample(
        &self,
        scene: &RenderScene,
        camera: &PerspectiveCamera,
        p: Vec2,
        rng: &mut Pcg32,
    ) -> Rgb {
        self.li(scene, camera.generate_ray(p), rng)
    }
}
