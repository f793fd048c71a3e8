//! The eye pass: one camera path per pixel through specular vertices to its first diffuse or
//! glossy vertex (the visible point), collecting emission on the way (light no photon can
//! bring: `L S* E`) and, optionally, next-event direct light at the visible point.

use super::eye_cache::{EyeKey, PassSource};
use super::{MAX_SUFFIX, Sppm, VisiblePoint};
use crate::bsdf::Bsdf;
use crate::integrator::direct::sample_light_ray;
use crate::integrator::walk::{Next, SubPath};
use crate::interaction::SurfaceInteraction;
use crate::layers::{EYE, Layers, MAX_LAYERS, light_token, scatter_token};
use crate::retarget::{Probe, Retargets};
use crate::scene::RenderScene;
use pathspace_edit::Side;
use pathspace_math::{Pcg32, Rgb, Vec2};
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
    /// Trace this iteration's camera paths, or replay them from the eye-pass cache; false when
    /// cancelled (nothing is committed then).
    pub(super) fn eye_pass(&mut self, cancel: &AtomicBool) -> bool {
        if self.replay_eye_pass() {
            return true;
        }
        if !self.trace_eye_pass(cancel) {
            return false;
        }
        let choices = (!self.scene.proxies.is_empty()).then_some(&self.vp_choices[..]);
        let src = PassSource {
            vps: &self.vps,
            ld: &self.ld_iter,
            layer_ld: &self.layer_ld_iter,
            choices,
        };
        self.eye_cache.offer(self.iterations, src);
        true
    }

    /// Take this iteration's eye pass from an earlier render with the same camera paths, if
    /// one kept it: the same values, bit for bit, as tracing it.
    fn replay_eye_pass(&mut self) -> bool {
        if !self.eye_keyed {
            self.eye_keyed = true;
            let s = &self.settings;
            self.eye_cache.activate(EyeKey::new(
                &self.scene,
                &self.camera,
                self.seed,
                (s.path, s.direct_nee),
                &self.layers,
                self.edits.as_deref(),
            ));
        }
        let Some(pass) = self.eye_cache.get(self.iterations) else {
            return false;
        };
        self.vps.copy_from_slice(&pass.vps);
        self.ld_iter.copy_from_slice(&pass.ld);
        self.layer_ld_iter.copy_from_slice(&pass.layer_ld);
        if !pass.choices.is_empty() {
            self.vp_choices.copy_from_slice(&pass.choices);
        }
        // A pixel's first visible point sets its initial radius, as in the traced pass.
        let (footprint, eye) = (2.0 * self.camera.pixel_angle(), self.camera.position());
        for (px, vp) in self.pixels.iter_mut().zip(&self.vps) {
            if let Some(v) = vp
                && px.radius == 0.0
            {
                px.radius = footprint * (v.p - eye).length();
            }
        }
        self.eye_reused += 1;
        true
    }

    fn trace_eye_pass(&mut self, cancel: &AtomicBool) -> bool {
        let (scene, camera, settings) = (&*self.scene, &self.camera, self.settings);
        let layers = self.layers.as_deref();
        let frame = self.edits.as_deref();
        // Direct light a light-side retarget moves is the photon pass's (deposited at the first
        // bounce where it moved), not next-event estimation's.
        let moved = frame.and_then(|f| Retargets::new(f, Side::Light));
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
                let mut tokens = [EYE; MAX_SUFFIX];
                let mut len = 1usize;
                let mut walk = SubPath::eye(scene, ray.o, None, frame);
                loop {
                    let (si, bsdf) = match walk.next(scene, &ray, &mut rng) {
                        Next::Hit(v) => (v.si, v.bsdf),
                        Next::Lost => break,
                        Next::Miss => {
                            // Environment light seen through the specular chain (`L S* E`).
                            for &li in &scene.lights.environment {
                                let object = scene.lights.objects[li as usize];
                                if !walk.lit_by(scene, object) {
                                    continue;
                                }
                                let first = [light_token(object)];
                                let le = scene.lights.lights[li as usize].le_environment(ray.d);
                                let value = walk.beta * le * walk.proxy_weight(&[(first[0], None)]);
                                *ld += value;
                                if let Some(l) = layers {
                                    add_to_layers(l, &first, &tokens[..len], value, ld_layer);
                                }
                            }
                            break;
                        }
                    };
                    if let Some((_, le)) = scene.emitted(&si)
                        && walk.lit_by(scene, si.object)
                    {
                        let first = [light_token(si.object)];
                        let value = walk.beta * le * walk.proxy_weight(&[(first[0], None)]);
                        *ld += value;
                        if let Some(l) = layers {
                            add_to_layers(l, &first, &tokens[..len], value, ld_layer);
                        }
                    }
                    let depth = walk.bounces;
                    if settings.path.max_depth.is_some_and(|m| depth + 1 >= m) {
                        break;
                    }
                    let wo = si.to_local(si.wo);
                    if bsdf.has_smooth() {
                        if settings.direct_nee {
                            direct_light(
                                scene,
                                &si,
                                &bsdf,
                                &walk,
                                moved.as_ref(),
                                &tokens[..len],
                                &mut rng,
                                layers,
                                ld,
                                ld_layer,
                            );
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
                            beta: walk.beta,
                            eye_segments: depth + 1,
                            eye_tokens: tokens,
                            eye_len: len as u8,
                        });
                        if let Some(l) = walk.proxies() {
                            *choices_out = l.choices;
                        }
                        break;
                    }
                    if len == MAX_SUFFIX {
                        break;
                    }
                    let Some(s) = walk.scatter(&si, &bsdf, &mut rng) else {
                        break;
                    };
                    tokens[len] = s.token;
                    len += 1;
                    ray = s.ray;
                }
            });
        self.layer_ld_iter = layer_ld;
        !cancel.load(Ordering::Relaxed)
    }
}

/// Next-event direct light at a visible point (not MIS-weighted: photons of the first bounce
/// are not deposited then), per lobe, weighted by the path's proxy choices, left out where a
/// light-side retarget (`moved`) applies at the point; light links and shadow links apply as
/// in the path tracer.
#[allow(clippy::too_many_arguments)]
fn direct_light(
    scene: &RenderScene,
    si: &SurfaceInteraction,
    bsdf: &Bsdf,
    walk: &SubPath,
    moved: Option<&Retargets>,
    suffix: &[Token],
    rng: &mut Pcg32,
    layers: Option<&Layers>,
    ld: &mut Rgb,
    ld_layer: &mut [Rgb],
) {
    let wo = si.to_local(si.wo);
    let Some((d, shadow)) = sample_light_ray(scene, si, bsdf, wo, rng, false) else {
        return;
    };
    let object = scene.lights.objects[d.light];
    if !scene.links.lights(object, Some(si.object)) {
        return;
    }
    let skip = scene.links.shadowless(object);
    let linked = walk.proxies();
    // The shadow ray is a segment of the path: it picks like the path.
    let mut nee = linked.map(|l| l.choices);
    let blocked = match (&linked, &mut nee) {
        (Some(l), Some(c)) => l.occluded(scene, &shadow, skip, c, rng),
        _ => scene.occluded_skipping(&shadow, skip),
    };
    if blocked {
        return;
    }
    let light = light_token(object);
    for (lobe, f) in
        d.f.pairs()
            .into_iter()
            .filter_map(|(lb, f)| lb.map(|lb| (lb, f)))
    {
        let at = scatter_token(lobe, d.wi, si.wo, si.ng, si.object);
        let here = (Probe::new(si.object, bsdf), at, si.p);
        if moved.is_some_and(|r| r.touches_path(light, std::iter::once(here))) {
            continue;
        }
        let w = match (&linked, &nee) {
            (Some(l), Some(c)) => l.weight(c, &[(at, Some(si.p)), (light, None)]),
            _ => 1.0,
        };
        let value = walk.beta * f * d.li * w;
        *ld += value;
        if let Some(l) = layers {
            add_to_layers(l, &[light, at], suffix, value, ld_layer);
        }
    }
}
