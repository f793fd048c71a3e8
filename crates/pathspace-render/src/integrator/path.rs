//! Unidirectional path tracing with next-event estimation and MIS, with Mitsuba 3's `path`
//! semantics: `max_depth` counts segments (1 = emitters seen directly, 2 = direct light), the
//! last extension ray still collects emission, Russian roulette from `rr_depth` with
//! q = min(max(throughput) · η², 0.95). With layers, the eye-side path class is stepped through
//! the layers' automaton vertex by vertex, and every contribution is filed under its class.

use super::direct::{emission_weight, sample_direct};
use super::{PathSettings, PixelIntegrator};
use crate::bsdf::Mode;
use crate::camera::PerspectiveCamera;
use crate::layers::{EYE, LayerValues, Layers, light_token, scatter_token};
use crate::scene::RenderScene;
use pathspace_math::ray::spawn_ray;
use pathspace_math::{Pcg32, Ray, Rgb, Vec2, Vec3};
use pathspace_paths::{Direction, MatchState};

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

/// The layers and this path's state in their eye-side automaton.
struct Classifier<'a> {
    layers: &'a Layers,
    state: MatchState,
}

impl Classifier<'_> {
    /// File `value`, carried by the path so far closed with `last`, under its layers.
    #[inline]
    fn add(&self, last: pathspace_paths::Token, value: Rgb, out: &mut LayerValues) {
        let s = self.layers.set.step(Direction::FromEye, self.state, last);
        self.layers.add(Direction::FromEye, s, value, out);
    }
}

impl PathTracer {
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
                    let c = throughput * le * w;
                    result += c;
                    if let Some(cl) = &class {
                        cl.add(light_token(scene.lights.objects[li as usize]), c, out);
                    }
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
                let c = throughput * le * w;
                result += c;
                if let Some(cl) = &class {
                    cl.add(light_token(si.object), c, out);
                }
            }
            if self.settings.max_depth.is_some_and(|m| depth + 1 >= m) {
                break;
            }
            let bsdf = scene.bsdf(&si);
            let wo = si.to_local(si.wo);
            if bsdf.has_smooth()
                && !scene.lights.is_empty()
                && let Some(d) = sample_direct(scene, &si, &bsdf, wo, rng)
            {
                result += throughput * d.total();
                if let Some(cl) = &class {
                    let light = light_token(scene.lights.objects[d.light]);
                    for (lobe, f) in d.f.values.iter().filter_map(|(l, f)| l.map(|l| (l, *f))) {
                        let s = cl.layers.set.step(
                            Direction::FromEye,
                            cl.state,
                            scatter_token(lobe, si.wo, d.wi, si.ng, si.object),
                        );
                        Classifier {
                            layers: cl.layers,
                            state: s,
                        }
                        .add(light, throughput * f * d.li, out);
                    }
                }
            }
            let u1 = rng.next_f32();
            let u2 = rng.next_2d();
            let Some(bs) = bsdf.sample(wo, u1, u2, Mode::Radiance) else {
                break;
            };
            let wi = si.to_world(bs.wi);
            if let Some(cl) = &mut class {
                cl.state = cl.layers.set.step(
                    Direction::FromEye,
                    cl.state,
                    scatter_token(bs.lobe, si.wo, wi, si.ng, si.object),
                );
            }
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

impl PixelIntegrator for PathTracer {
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
