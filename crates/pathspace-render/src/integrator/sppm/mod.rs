//! Stochastic progressive photon mapping (Hachisuka & Jensen 2009; structure after pbrt-v4's
//! `SPPMIntegrator`). Each iteration: an eye pass follows one camera path per pixel through
//! specular vertices to its first diffuse or glossy vertex (the visible point), collecting
//! emission on the way; a photon pass traces light paths and deposits their power at the
//! visible points within each pixel's radius; then radius and flux shrink by α (default 2/3).
//! Photons deposit from their first hit, so direct light is photon-mapped too, unless
//! next-event estimation in the eye pass is asked for, which then takes the direct part.

mod grid;

use super::PathSettings;
use super::direct::sample_light;
use crate::bsdf::{Bsdf, Mode};
use crate::camera::PerspectiveCamera;
use crate::image_io::RgbImage;
use crate::scene::RenderScene;
use grid::HashGrid;
use pathspace_math::ray::spawn_ray;
use pathspace_math::{Frame, PI, Pcg32, Ray, Rgb, Vec2, Vec3};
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
    wo: Vec3,
    frame: Frame,
    bsdf: Bsdf,
    beta: Rgb,
    /// Segments from the camera to the point.
    eye_segments: u32,
}

/// The progressive photon mapper: call [`Sppm::iterate`] repeatedly, read [`Sppm::image`].
pub struct Sppm<'a> {
    scene: &'a RenderScene,
    camera: &'a PerspectiveCamera,
    settings: SppmSettings,
    seed: u64,
    pixels: Vec<Pixel>,
    iterations: u32,
}

/// Distinguishes photon streams from eye-pass streams of the same seed.
const PHOTON_STREAM: u64 = 0x5eed_0f07_f07e_0000;

/// Fixed number of photon chunks (deterministic merge order).
const CHUNKS: u64 = 16;

impl<'a> Sppm<'a> {
    /// A fresh render.
    pub fn new(
        scene: &'a RenderScene,
        camera: &'a PerspectiveCamera,
        settings: SppmSettings,
        seed: u64,
    ) -> Self {
        let npix = camera.pixel_count();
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
            pixels: vec![empty; npix],
            iterations: 0,
        }
    }

    /// Iterations done.
    pub fn iterations(&self) -> u32 {
        self.iterations
    }

    fn eye_pass(&mut self) {
        let (scene, camera, settings) = (self.scene, self.camera, self.settings);
        let (w, it, seed) = (camera.width(), self.iterations, self.seed);
        let footprint = 2.0 * camera.pixel_angle();
        self.pixels.par_iter_mut().enumerate().for_each(|(i, px)| {
            let mut rng = Pcg32::for_sample(seed, i as u64, 2 * it as u64);
            let raster = Vec2::new((i as u32 % w) as f32, (i as u32 / w) as f32) + rng.next_2d();
            let mut ray = camera.generate_ray(raster);
            let mut beta = Rgb::ONE;
            px.vp = None;
            let mut depth = 0u32;
            while let Some(si) = scene.intersect(&ray) {
                // Every vertex before the visible point is reached through specular vertices:
                // emission here is light no photon can bring (L S* E).
                if let Some((_, le)) = scene.emitted(&si) {
                    px.ld += beta * le;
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
                    }
                    if px.radius == 0.0 {
                        px.radius = footprint * (si.p - camera.position()).length();
                    }
                    px.vp = Some(VisiblePoint {
                        p: si.p,
                        wo,
                        frame: si.frame,
                        bsdf,
                        beta,
                        eye_segments: depth + 1,
                    });
                    break;
                }
                let Some(bs) = bsdf.sample(wo, rng.next_f32(), rng.next_2d(), Mode::Radiance)
                else {
                    break;
                };
                beta *= bs.weight;
                ray = spawn_ray(si.p, si.ng, si.to_world(bs.wi));
                depth += 1;
            }
        });
    }

    fn photon_pass(&mut self) {
        let (scene, settings, it, seed) = (self.scene, self.settings, self.iterations, self.seed);
        let points: Vec<(Vec3, f32)> = self
            .pixels
            .iter()
            .map(|p| p.vp.map_or((Vec3::ZERO, 0.0), |v| (v.p, p.radius)))
            .collect();
        let grid = HashGrid::build(&points);
        let pixels = &self.pixels;
        let n = settings.photons;
        let chunks: Vec<Vec<(u32, Rgb)>> = (0..CHUNKS)
            .into_par_iter()
            .map(|c| {
                let mut hits: Vec<(u32, Rgb)> = vec![];
                for k in n * c / CHUNKS..n * (c + 1) / CHUNKS {
                    let mut rng = Pcg32::for_sample(seed ^ PHOTON_STREAM, k, 2 * it as u64 + 1);
                    trace_photon(scene, &settings, &mut rng, &mut |p, wi, power, segments| {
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
                            // The BSDF value itself: eval includes |cos θi|.
                            let f = vp.bsdf.eval(vp.wo, wl, Mode::Radiance) / wl.z.abs().max(1e-8);
                            if f != Rgb::ZERO {
                                hits.push((v, power * f));
                            }
                        }
                    });
                }
                hits
            })
            .collect();
        for chunk in chunks {
            for (v, phi) in chunk {
                let px = &mut self.pixels[v as usize];
                px.phi += phi;
                px.m += 1;
            }
        }
    }

    /// Run one iteration (eye pass, photon pass, statistics update).
    pub fn iterate(&mut self) {
        self.eye_pass();
        self.photon_pass();
        let gamma = self.settings.alpha;
        for px in &mut self.pixels {
            if px.m > 0 {
                let n_new = px.n + gamma * px.m as f32;
                let r_new = px.radius * (n_new / (px.n + px.m as f32)).sqrt();
                let beta = px.vp.map_or(Rgb::ZERO, |v| v.beta);
                px.tau = (px.tau + beta * px.phi) * (r_new * r_new) / (px.radius * px.radius);
                px.n = n_new;
                px.radius = r_new;
            }
            px.m = 0;
            px.phi = Rgb::ZERO;
        }
        self.iterations += 1;
    }

    /// The current estimate.
    pub fn image(&self) -> RgbImage {
        let (w, h) = (self.camera.width() as usize, self.camera.height() as usize);
        let mut img = RgbImage::new(w, h);
        let it = self.iterations.max(1) as f32;
        let np = (self.settings.photons * self.iterations.max(1) as u64) as f32;
        for (out, px) in img.pixels.iter_mut().zip(&self.pixels) {
            let indirect = if px.radius > 0.0 {
                px.tau / (np * PI * px.radius * px.radius)
            } else {
                Rgb::ZERO
            };
            *out = px.ld / it + indirect;
        }
        img
    }
}

/// Trace one photon; `deposit(position, direction towards where it came from, power, segments
/// from the light)` is called at every diffuse or glossy vertex it reaches.
fn trace_photon(
    scene: &RenderScene,
    s: &SppmSettings,
    rng: &mut Pcg32,
    deposit: &mut impl FnMut(Vec3, Vec3, Rgb, u32),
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
            deposit(si.p, si.wo, power, depth);
        }
        // A deposit needs at least one eye segment after it.
        if s.path.max_depth.is_some_and(|m| depth + 1 >= m) {
            break;
        }
        let wo = si.to_local(si.wo);
        let Some(bs) = bsdf.sample(wo, rng.next_f32(), rng.next_2d(), Mode::Importance) else {
            break;
        };
        power *= bs.weight;
        throughput *= bs.weight;
        eta *= bs.eta;
        ray = spawn_ray(si.p, si.ng, si.to_world(bs.wi));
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
