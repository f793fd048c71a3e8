//! The eye pass: one camera path per pixel through specular vertices to its first diffuse or
//! glossy vertex (the visible point), collecting emission on the way (light no photon can
//! bring: `L S* E`) and, optionally, next-event direct light at the visible point.

use super::{MAX_SUFFIX, Sppm, VisiblePoint};
use crate::bsdf::Mode;
use crate::integrator::direct::sample_light;
use crate::integrator::vertex::{Next, next_vertex};
use crate::layers::{EYE, Layers, MAX_LAYERS, light_token, scatter_token};
use crate::proxy::ProxyPath;
use crate::retarget::Retargets;
use pathspace_edit::Side;
use pathspace_math::ray::spawn_ray;
use pathspace_math::{Pcg32, Ray, Rgb, Vec2, Vec3};
use pathspace_paths::{Direction, MatchState, Token};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// File `value` under the layers matched by `first` (light side), then `mid`, then the eye
/// suffix `tokens` (eye first).
fn add_to_layers(l: &Layers, first: &[Token], tokens: &[Token], value: Rgb, out: &mut [Rgb]) {
    let mut s: MatchState = l.set.start(Direction::FromLight);
    for &t in first {
        s = l.set.step(Direction::FromLight, s, t);
    }
    for &t in tokens.iter().rev() {
        s = l.set.step(Direction::FromLight, s, t);
    }
    let mut vals = [Rgb::ZERO; MAX_LAYERS];
    l.add(Direction::FromLight, s, value, &mut vals);
    out.iter_mut().zip(vals).for_each(|(o, v)| *o += v);
}

impl Sppm {
    /// Trace this iteration's camera paths; false when cancelled (nothing is committed then).
    pub(super) fn eye_pass(&mut self, cancel: &AtomicBool) -> bool {
        let (scene, camera, settings) = (&*self.scene, &self.camera, self.settings);
        let layers = self.layers.as_deref();
        let frame = self.edits.as_deref();
        let retargets = frame.and_then(|f| Retargets::new(f, Side::Eye));
        let (w, it, seed, nl) = (camera.width(), self.iterations, self.seed, self.n_layers());
        let footprint = 2.0 * camera.pixel_angle();
        let stride = self.stride();
        let mut layer_ld = std::mem::take(&mut self.layer_ld_iter);
        self.pixels
            .par_iter_mut()
            .zip(self.vps.par_iter_mut())
            .zip(self.ld_iter.par_iter_mut())
            .zip(layer_ld.par_chunks_mut(stride))
            .zip(self.vp_choices.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((((px, vp_out), ld), ld_layer), choices_out))| {
                *vp_out = None;
                *ld = Rgb::ZERO;
                ld_layer.iter_mut().for_each(|v| *v = Rgb::ZERO);
                let ld_layer = &mut ld_layer[..nl];
                if cancel.load(Ordering::Relaxed) {
                    return;
                }
                let mut rng = Pcg32::for_sample(seed, i as u64, 2 * it as u64);
                let raster =
                    Vec2::new((i as u32 % w) as f32, (i as u32 / w) as f32) + rng.next_2d();
                let mut ray = camera.generate_ray(raster);
                let mut beta = Rgb::ONE;
                let mut tokens = [EYE; MAX_SUFFIX];
                let mut len = 1usize;
                let mut depth = 0u32;
                let mut edit_state = retargets.map(|r| r.start(EYE));
                let (mut from_p, mut from_n) = (ray.o, Vec3::ZERO);
                // Proxy choices; the primary ray sees originals only.
                let mut linked = ProxyPath::start(scene, frame, Direction::FromEye, EYE);
                loop {
                    let proxies = linked.as_mut().filter(|_| depth > 0);
                    let retarget = retargets.as_ref().zip(edit_state);
                    let from = (from_p, from_n);
                    let (si, bsdf) =
                        match next_vertex(scene, &ray, proxies, retarget, from, &mut rng) {
                            Next::Hit(si, bsdf, _) => (si, bsdf),
                            Next::Miss | Next::Lost => break,
                        };
                    if let Some((_, le)) = scene.emitted(&si) {
                        let first = [light_token(si.object)];
                        let w = linked.map_or(1.0, |l| l.weight(&l.choices, &[(first[0], None)]));
                        *ld += beta * le * w;
                        if let Some(l) = layers {
                            add_to_layers(l, &first, &tokens[..len], beta * le * w, ld_layer);
                        }
                    }
                    if settings.path.max_depth.is_some_and(|m| depth + 1 >= m) {
                        break;
                    }
                    let wo = si.to_local(si.wo);
                    if bsdf.has_smooth() {
                        // The shadow ray is a segment of the path: it picks like the path.
                        let mut nee = linked.map(|l| l.choices);
                        let direct = if settings.direct_nee {
                            let mut visible = |r: &Ray, rng: &mut Pcg32| match (&linked, &mut nee) {
                                (Some(l), Some(c)) => !l.occluded(scene, r, c, rng),
                                _ => !scene.occluded(r),
                            };
                            sample_light(scene, &si, &bsdf, wo, &mut rng, false, &mut visible)
                        } else {
                            None
                        };
                        if let Some(d) = direct {
                            let light = light_token(scene.lights.objects[d.light]);
                            for (lobe, f) in
                                d.f.values
                                    .iter()
                                    .filter_map(|(lb, f)| lb.map(|lb| (lb, *f)))
                            {
                                let at = scatter_token(lobe, d.wi, si.wo, si.ng, si.object);
                                let w = match (&linked, &nee) {
                                    (Some(l), Some(c)) => {
                                        l.weight(c, &[(at, Some(si.p)), (light, None)])
                                    }
                                    _ => 1.0,
                                };
                                let value = beta * f * d.li * w;
                                *ld += value;
                                if let Some(l) = layers {
                                    add_to_layers(l, &[light, at], &tokens[..len], value, ld_layer);
                                }
                            }
                        }
                        if px.radius == 0.0 {
                            px.radius = footprint * (si.p - camera.position()).length();
                        }
                        *vp_out = Some(VisiblePoint {
                            p: si.p,
                            ng: si.ng,
                            object: si.object,
                            wo,
                            wo_world: si.wo,
                            frame: si.frame,
                            bsdf,
                            beta,
                            eye_segments: depth + 1,
                            eye_tokens: tokens,
                            eye_len: len as u8,
                        });
                        if let Some(l) = &linked {
                            *choices_out = l.choices;
                        }
                        break;
                    }
                    let Some(bs) = bsdf.sample(wo, rng.next_f32(), rng.next_2d(), Mode::Radiance)
                    else {
                        break;
                    };
                    let wi = si.to_world(bs.wi);
                    if len == MAX_SUFFIX {
                        break;
                    }
                    tokens[len] = scatter_token(bs.lobe, wi, si.wo, si.ng, si.object);
                    if let (Some(r), Some(st)) = (retargets, &mut edit_state) {
                        *st = r.step(*st, tokens[len], si.p);
                    }
                    if let Some(l) = &mut linked {
                        l.step(tokens[len], si.p);
                        if l.doomed() {
                            break;
                        }
                    }
                    (from_p, from_n) = (si.p, si.ng);
                    len += 1;
                    beta *= bs.weight;
                    ray = spawn_ray(si.p, si.ng, wi);
                    depth += 1;
                }
            });
        self.layer_ld_iter = layer_ld;
        !cancel.load(Ordering::Relaxed)
    }
}
