//! Stochastic progressive photon mapping (Hachisuka & Jensen 2009; structure after pbrt-v4's
//! `SPPMIntegrator`). Each iteration: an eye pass follows one camera path per pixel through
//! specular vertices to its first diffuse or glossy vertex (the visible point), collecting
//! emission on the way; a photon pass traces light paths and deposits their power at the
//! visible points within each pixel's radius; then radius and flux shrink by α (default 2/3).
//! Photons deposit from their first hit, so direct light is photon-mapped too, unless
//! next-event estimation in the eye pass is asked for, which then takes the direct part.
//!
//! Path bookkeeping: each photon steps the layers' automaton from the light as it scatters;
//! each visible point keeps its eye-side token suffix (E ← S ← … ← X). At a deposit the full
//! class — photon prefix, the visible point's lobe, the eye suffix — is known, and the flux is
//! filed under the layers it matches.

mod grid;

use super::PathSettings;
use super::direct::sample_light;
use crate::bsdf::{Bsdf, Mode};
use crate::camera::PerspectiveCamera;
use crate::image_io::RgbImage;
use crate::layers::{EYE, Layers, MAX_LAYERS, light_token, scatter_token};
use crate::scene::RenderScene;
use grid::HashGrid;
use pathspace_math::ray::spawn_ray;
use pathspace_math::{Frame, PI, Pcg32, Ray, Rgb, Vec2, Vec3};
use pathspace_paths::{Direction, MatchState, Token};
use pathspace_scene::ObjectId;
use rayon::prelude::*;

/// SPPM parameters.
#[derive(Clone, Copy, Debug)]
pub struct SppmSettings {
    /// Depth limits (segments, as in the path tracer).
    pub path: PathSettings,
    /// Photons traced per iteration.
    pub photons: u64,
    /// Radius reduction parameter α.
    pub alpha: f32,
    /// Initial radius in world units; `None` = two pixel footprints at the first visible point.
    pub radius: Option<f32>,
    /// Next-event estimation of direct light in the eye pass.
    pub direct_nee: bool,
}

/// Longest specular chain in front of a visible point that is recorded.
const MAX_SUFFIX: usize = 16;

/// Per-pixel state: the current visible point and the progressive statistics.
#[derive(Clone, Copy)]
struct Pixel {
    ld: Rgb,
    vp: Option<VisiblePoint>,
    radius: f32,
    n: f32,
    tau: Rgb,
    phi: Rgb,
    m: u32,
}

#[derive(Clone, Copy)]
struct VisiblePoint {
    p: Vec3,
    ng: Vec3,
    object: ObjectId,
    /// Outgoing direction, local and world.
    wo: Vec3,
    wo_world: Vec3,
    frame: Frame,
    bsdf: Bsdf,
    beta: Rgb,
    /// Segments from the camera to the point.
    eye_segments: u32,
    /// Eye-side tokens in eye order: E, then the specular vertices before the point.
    eye_tokens: [Token; MAX_SUFFIX],
    eye_len: u8,
}

impl VisiblePoint {
    /// Finish a light-side state with this point's vertex `t` and its eye suffix.
    #[inline]
    fn close(&self, layers: &Layers, mut s: MatchState, t: Token) -> MatchState {
        s = layers.set.step(Direction::FromLight, s, t);
        for &e in self.eye_tokens[..self.eye_len as usize].iter().rev() {
            s = layers.set.step(Direction::FromLight, s, e);
        }
        s
    }
}

/// The progressive photon mapper: call [`Sppm::iterate`] repeatedly, read [`Sppm::image`].
pub struct Sppm<'a> {
    scene: &'a RenderScene,
    camera: &'a PerspectiveCamera,
    settings: SppmSettings,
    seed: u64,
    layers: Option<&'a Layers>,
    pixels: Vec<Pixel>,
    /// Per pixel and layer: direct emission, accumulated and current flux.
    layer_ld: Vec<Rgb>,
    layer_tau: Vec<Rgb>,
    layer_phi: Vec<Rgb>,
    iterations: u32,
}

/// Distinguishes photon streams from eye-pass streams of the same seed.
const PHOTON_STREAM: u64 = 0x5eed_0f07_f07e_0000;

/// Fixed number of photon chunks (deterministic merge order).
const CHUNKS: u64 = 16;

/// A photon's deposit at a visible point: pixel, flux, and per-layer flux.
type Deposit = (u32, Rgb, [Rgb; MAX_LAYERS]);

impl<'a> Sppm<'a> {
    /// A fresh render; with `layers`, per-class images are kept too.
    pub fn new(
        scene: &'a RenderScene,
        camera: &'a PerspectiveCamera,
        settings: SppmSettings,
        seed: u64,
        layers: Option<&'a Layers>,
    ) -> Self {
        let npix = camera.pixel_count();
        let nl = layers.map_or(0, |l| l.len().min(MAX_LAYERS));
        let empty = Pixel {
            ld: Rgb::ZERO,
            vp: None,
            radius: settings.radius.unwrap_or(0.0),
            n: 0.0,
            tau: Rgb::ZERO,
            phi: Rgb::ZERO,
            m: 0,
        };
        Self {
            scene,
            camera,
            settings,
            seed,
            layers,
            pixels: vec![empty; npix],
            layer_ld: vec![Rgb::ZERO; npix * nl],
            layer_tau: vec![Rgb::ZERO; npix * nl],
            layer_phi: vec![Rgb::ZERO; npix * nl],
            iterations: 0,
        }
    }

    /// Iterations done.
    pub fn iterations(&self) -> u32 {
        self.iterations
    }

    fn n_layers(&self) -> usize {
        self.layers.map_or(0, |l| l.len().min(MAX_LAYERS))
    }

    fn eye_pass(&mut self) {
        let (scene, camera, settings, layers) =
            (self.scene, self.camera, self.settings, self.layers);
        let (w, it, seed, nl) = (camera.width(), self.iterations, self.seed, self.n_layers());
        let footprint = 2.0 * camera.pixel_angle();
        let mut ld_layers = std::mem::take(&mut self.layer_ld);
        let chunks: Vec<&mut [Rgb]> = if nl > 0 {
            ld_layers.chunks_mut(nl).collect()
        } else {
            vec![]
        };
        let mut ld_iter: Vec<Option<&mut [Rgb]>> = chunks.into_iter().map(Some).collect();
        ld_iter.resize_with(self.pixels.len(), || None);
        self.pixels
            .par_iter_mut()
            .zip(ld_iter.par_iter_mut())
            .enumerate()
            .for_each(|(i, (px, ld_layer))| {
                let mut rng = Pcg32::for_sample(seed, i as u64, 2 * it as u64);
                let raster =
                    Vec2::new((i as u32 % w) as f32, (i as u32 / w) as f32) + rng.next_2d();
                let mut ray = camera.generate_ray(raster);
                let mut beta = Rgb::ONE;
                let mut tokens = [EYE; MAX_SUFFIX];
                let mut len = 1usize;
                px.vp = None;
                let mut depth = 0u32;
                while let Some(si) = scene.intersect(&ray) {
                    // Every vertex before the visible point is reached through specular vertices:
                    // emission here is light no photon can bring (L S* E).
                    if let Some((_, le)) = scene.emitted(&si) {
                        px.ld += beta * le;
                        if let (Some(l), Some(out)) = (layers, ld_layer.as_deref_mut()) {
                            let mut s = l.set.step(
                                Direction::FromLight,
                                l.set.start(Direction::FromLight),
                                light_token(si.object),
                            );
                            for &t in tokens[..len].iter().rev() {
                                s = l.set.step(Direction::FromLight, s, t);
                            }
                            let mut vals = [Rgb::ZERO; MAX_LAYERS];
                            l.add(Direction::FromLight, s, beta * le, &mut vals);
                            out.iter_mut().zip(vals).for_each(|(o, v)| *o += v);
                        }
                    }
                    if settings.path.max_depth.is_some_and(|m| depth + 1 >= m) {
                        break;
                    }
                    let bsdf = scene.bsdf(&si);
                    let wo = si.to_local(si.wo);
                    if bsdf.has_smooth() {
                        if settings.direct_nee
                            && let Some(d) = sample_light(scene, &si, &bsdf, wo, &mut rng, false)
                        {
                            px.ld += beta * d.total();
                            if let (Some(l), Some(out)) = (layers, ld_layer.as_deref_mut()) {
                                let light = light_token(scene.lights.objects[d.light]);
                                for (lobe, f) in
                                    d.f.values
                                        .iter()
                                        .filter_map(|(lb, f)| lb.map(|lb| (lb, *f)))
                                {
                                    let mut s = l.set.step(
                                        Direction::FromLight,
                                        l.set.start(Direction::FromLight),
                                        light,
                                    );
                                    s = l.set.step(
                                        Direction::FromLight,
                                        s,
                                        scatter_token(lobe, d.wi, si.wo, si.ng, si.object),
                                    );
                                    for &t in tokens[..len].iter().rev() {
                                        s = l.set.step(Direction::FromLight, s, t);
                                    }
                                    let mut vals = [Rgb::ZERO; MAX_LAYERS];
                                    l.add(Direction::FromLight, s, beta * f * d.li, &mut vals);
                                    out.iter_mut().zip(vals).for_each(|(o, v)| *o += v);
                                }
                            }
                        }
                        if px.radius == 0.0 {
                            px.radius = footprint * (si.p - camera.position()).length();
                        }
                        px.vp = Some(VisiblePoint {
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
                    len += 1;
                    beta *= bs.weight;
                    ray = spawn_ray(si.p, si.ng, wi);
                    depth += 1;
                }
            });
        self.layer_ld = ld_layers;
    }

    fn photon_pass(&mut self) {
        let (scene, settings, it, seed, layers) = (
            self.scene,
            self.settings,
            self.iterations,
            self.seed,
            self.layers,
        );
        let points: Vec<(Vec3, f32)> = self
            .pixels
            .iter()
            .map(|p| p.vp.map_or((Vec3::ZERO, 0.0), |v| (v.p, p.radius)))
            .collect();
        let grid = HashGrid::build(&points);
        let pixels = &self.pixels;
        let n = settings.photons;
        let chunks: Vec<Vec<Deposit>> = (0..CHUNKS)
            .into_par_iter()
            .map(|c| {
                let mut hits: Vec<Deposit> = vec![];
                for k in n * c / CHUNKS..n * (c + 1) / CHUNKS {
                    let mut rng = Pcg32::for_sample(seed ^ PHOTON_STREAM, k, 2 * it as u64 + 1);
                    trace_photon(
                        scene,
                        &settings,
                        layers,
                        &mut rng,
                        &mut |p, wi, power, segments, state| {
                            for &v in grid.candidates(p) {
                                let px = &pixels[v as usize];
                                let Some(vp) = &px.vp else { continue };
                                // The joined path: photon segments plus the eye's, as max_depth counts them.
                                let too_long = settings
                                    .path
                                    .max_depth
                                    .is_some_and(|m| segments + vp.eye_segments > m);
                                if too_long || (vp.p - p).length_squared() > px.radius * px.radius {
                                    continue;
                                }
                                let wl = vp.frame.to_local(wi);
                                // BSDF values themselves: eval includes |cos θi|.
                                let inv_cos = 1.0 / wl.z.abs().max(1e-8);
                                let lobes = vp.bsdf.eval_lobes(vp.wo, wl, Mode::Radiance);
                                let f = lobes.total() * inv_cos;
                                if f == Rgb::ZERO {
                                    continue;
                                }
                                let mut per_layer = [Rgb::ZERO; MAX_LAYERS];
                                if let (Some(l), Some(s)) = (layers, state) {
                                    for (lobe, fl) in lobes
                                        .values
                                        .iter()
                                        .filter_map(|(lb, f)| lb.map(|lb| (lb, *f)))
                                    {
                                        let end = vp.close(
                                            l,
                                            s,
                                            scatter_token(lobe, wi, vp.wo_world, vp.ng, vp.object),
                                        );
                                        l.add(
                                            Direction::FromLight,
                                            end,
                                            power * fl * inv_cos,
                                            &mut per_layer,
                                        );
                                    }
                                }
                                hits.push((v, power * f, per_layer));
                            }
                        },
                    );
                }
                hits
            })
            .collect();
        let nl = self.n_layers();
        for chunk in chunks {
            for (v, phi, per_layer) in chunk {
                let px = &mut self.pixels[v as usize];
                px.phi += phi;
                px.m += 1;
                for (k, l) in per_layer[..nl].iter().enumerate() {
                    self.layer_phi[v as usize * nl + k] += *l;
                }
            }
        }
    }

    /// Run one iteration (eye pass, photon pass, statistics update).
    pub fn iterate(&mut self) {
        self.eye_pass();
        self.photon_pass();
        let gamma = self.settings.alpha;
        let nl = self.n_layers();
        for (i, px) in self.pixels.iter_mut().enumerate() {
            if px.m > 0 {
                let n_new = px.n + gamma * px.m as f32;
                let r_new = px.radius * (n_new / (px.n + px.m as f32)).sqrt();
                let beta = px.vp.map_or(Rgb::ZERO, |v| v.beta);
                let shrink = (r_new * r_new) / (px.radius * px.radius);
                px.tau = (px.tau + beta * px.phi) * shrink;
                for k in i * nl..(i + 1) * nl {
                    self.layer_tau[k] = (self.layer_tau[k] + beta * self.layer_phi[k]) * shrink;
                }
                px.n = n_new;
                px.radius = r_new;
            }
            px.m = 0;
            px.phi = Rgb::ZERO;
            self.layer_phi[i * nl..(i + 1) * nl]
                .iter_mut()
                .for_each(|p| *p = Rgb::ZERO);
        }
        self.iterations += 1;
    }

    fn estimate(&self, ld: impl Fn(usize) -> Rgb, tau: impl Fn(usize) -> Rgb) -> RgbImage {
        let (w, h) = (self.camera.width() as usize, self.camera.height() as usize);
        let mut img = RgbImage::new(w, h);
        let it = self.iterations.max(1) as f32;
        let np = (self.settings.photons * self.iterations.max(1) as u64) as f32;
        for (i, (out, px)) in img.pixels.iter_mut().zip(&self.pixels).enumerate() {
            let indirect = if px.radius > 0.0 {
                tau(i) / (np * PI * px.radius * px.radius)
            } else {
                Rgb::ZERO
            };
            *out = ld(i) / it + indirect;
        }
        img
    }

    /// The current estimate.
    pub fn image(&self) -> RgbImage {
        self.estimate(|i| self.pixels[i].ld, |i| self.pixels[i].tau)
    }

    /// The current estimate of layer `k`.
    pub fn layer(&self, k: usize) -> RgbImage {
        let nl = self.n_layers();
        self.estimate(
            |i| self.layer_ld[i * nl + k],
            |i| self.layer_tau[i * nl + k],
        )
    }
}

/// Trace one photon; `deposit(position, direction towards where it came from, power, segments
/// from the light, light-side state before this vertex)` is called at every diffuse or glossy
/// vertex it reaches.
fn trace_photon(
    scene: &RenderScene,
    s: &SppmSettings,
    layers: Option<&Layers>,
    rng: &mut Pcg32,
    deposit: &mut impl FnMut(Vec3, Vec3, Rgb, u32, Option<MatchState>),
) {
    let lights = &scene.lights;
    if lights.is_empty() {
        return;
    }
    let (li, pmf, _) = lights.select(rng.next_f32());
    let (u1, u2) = (rng.next_2d(), rng.next_2d());
    let Some(e) = lights.lights[li].sample_le(u1, u2, scene.center, scene.radius) else {
        return;
    };
    let mut state = layers.map(|l| {
        l.set.step(
            Direction::FromLight,
            l.set.start(Direction::FromLight),
            light_token(lights.objects[li]),
        )
    });
    let mut power = e.weight / pmf;
    let mut ray = if e.n == Vec3::ZERO {
        Ray::new(e.p, e.d)
    } else {
        spawn_ray(e.p, e.n, e.d)
    };
    // Segments from the light to the current vertex.
    let mut depth = 1u32;
    let mut eta = 1.0f32;
    let mut throughput = Rgb::ONE;
    while let Some(si) = scene.intersect(&ray) {
        let bsdf = scene.bsdf(&si);
        if bsdf.has_smooth() && (!s.direct_nee || depth > 1) {
            deposit(si.p, si.wo, power, depth, state);
        }
        // A deposit needs at least one eye segment after it.
        if s.path.max_depth.is_some_and(|m| depth + 1 >= m) {
            break;
        }
        let wo = si.to_local(si.wo);
        let Some(bs) = bsdf.sample(wo, rng.next_f32(), rng.next_2d(), Mode::Importance) else {
            break;
        };
        let wi = si.to_world(bs.wi);
        if let (Some(l), Some(st)) = (layers, &mut state) {
            *st = l.set.step(
                Direction::FromLight,
                *st,
                scatter_token(bs.lobe, si.wo, wi, si.ng, si.object),
            );
        }
        power *= bs.weight;
        throughput *= bs.weight;
        eta *= bs.eta;
        ray = spawn_ray(si.p, si.ng, wi);
        depth += 1;
        if depth > s.path.rr_depth {
            let q = (throughput.max_element() * eta * eta).min(0.95);
            if rng.next_f32() >= q {
                break;
            }
            power /= q;
            throughput /= q;
        }
        if power.max_element() == 0.0 {
            break;
        }
    }
}
