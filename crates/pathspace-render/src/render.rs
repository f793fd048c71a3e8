//! The tile scheduler shared by pixel integrators: renders passes of a few samples per pixel
//! over rayon tiles, reports progress, and stops cleanly when asked. Each pixel sample has its
//! own random stream (seed, pixel, sample index), so the image does not depend on the number of
//! threads or on how the samples were split into passes.

use crate::camera::PerspectiveCamera;
use crate::film::{Film, PixelBounds, PixelFilter, Tile};
use crate::image_io::RgbImage;
use crate::integrator::PixelIntegrator;
use crate::layers::LayerValues;
use crate::layers::MAX_LAYERS;
use crate::scene::RenderScene;
use pathspace_math::{Pcg32, Rgb, Vec2};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Samples per pixel per pass: small enough for responsive progress and interruption.
pub const PASS_SPP: u32 = 4;

/// Counts of a render.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Pixel samples taken.
    pub samples: u64,
    /// Samples that were NaN or infinite and were dropped (counted as zero).
    pub invalid: u64,
    /// True when the render stopped before reaching its target.
    pub cancelled: bool,
}

/// What to render: the scene, the view, the estimator, and the sample budget and seed.
#[derive(Clone, Copy)]
pub struct RenderJob<'a> {
    /// The scene.
    pub scene: &'a RenderScene,
    /// The camera.
    pub camera: &'a PerspectiveCamera,
    /// The estimator.
    pub integrator: &'a dyn PixelIntegrator,
    /// Target samples per pixel.
    pub spp: u32,
    /// Seed of all random streams.
    pub seed: u64,
    /// Pixel reconstruction filter.
    pub filter: PixelFilter,
    /// Per-class layers (the film must have as many).
    pub layers: Option<&'a crate::layers::Layers>,
}

/// Splats of one tile's pass: film positions and their values (beauty, then each layer),
/// applied to the film in tile order once the pass is done, so the image does not depend on
/// the thread count.
#[derive(Default)]
struct TileSplats {
    pixels: Vec<u32>,
    values: Vec<Rgb>,
}

/// Render one tile's samples `[tile.spp, tile.spp + n)`; returns the count of invalid samples
/// and, for splatting estimators, the tile's splats.
fn render_tile(
    job: &RenderJob,
    tile: &mut Tile,
    n: u32,
    (width, height): (u32, u32),
    channels: usize,
    bounds: Option<PixelBounds>,
) -> (u64, TileSplats) {
    let mut invalid = 0;
    let nl = channels - 1;
    let splatting = job.integrator.splats();
    let mut splats = TileSplats::default();
    // One sample's splats, kept only if the whole sample is finite.
    let mut pending = TileSplats::default();
    // Only integrators with layers write to `out`: without them it stays zero.
    let mut out = [Rgb::ZERO; MAX_LAYERS];
    for y in 0..tile.h {
        for x in 0..tile.w {
            let (px, py) = (tile.x0 + x, tile.y0 + y);
            if bounds.is_some_and(|b| !b.contains(px, py)) {
                continue;
            }
            let key = py as u64 * width as u64 + px as u64;
            let base = (y * tile.w + x) as usize * channels;
            for s in tile.spp..tile.spp + n {
                let mut rng = Pcg32::for_sample(job.seed, key, s as u64);
                let p = Vec2::new(px as f32, py as f32) + job.filter.offset(rng.next_2d());
                if job.layers.is_some() {
                    out = [Rgb::ZERO; MAX_LAYERS];
                }
                pending.pixels.clear();
                pending.values.clear();
                let mut finite = true;
                let v = if splatting {
                    let mut splat = |r: Vec2, v: Rgb, l: &LayerValues| {
                        finite &= v.is_finite() && l[..nl].iter().all(|l| l.is_finite());
                        let (sx, sy) = ((r.x as u32).min(width - 1), (r.y as u32).min(height - 1));
                        pending.pixels.push(sy * width + sx);
                        pending.values.push(v);
                        pending.values.extend_from_slice(&l[..nl]);
                    };
                    job.integrator.sample_splatting(
                        job.scene, job.camera, p, &mut rng, job.layers, &mut out, &mut splat,
                    )
                } else {
                    job.integrator
                        .sample(job.scene, job.camera, p, &mut rng, job.layers, &mut out)
                };
                if finite && v.is_finite() && out[..nl].iter().all(|l| l.is_finite()) {
                    tile.sum[base] += v;
                    for (k, l) in out[..nl].iter().enumerate() {
                        tile.sum[base + 1 + k] += *l;
                    }
                    splats.pixels.extend_from_slice(&pending.pixels);
                    splats.values.extend_from_slice(&pending.values);
                } else {
                    invalid += 1;
                }
            }
        }
    }
    tile.spp += n;
    (invalid, splats)
}

/// Add samples to `film` until every pixel has `job.spp`, or `cancel` is set. `progress`
/// receives the number of pixel samples finished so far (callable from any thread). A
/// splatting estimator needs a film [`Film::with_splats`].
pub fn render_film(
    job: &RenderJob,
    film: &mut Film,
    cancel: &AtomicBool,
    progress: &(dyn Fn(u64) + Sync),
) -> RenderStats {
    let done = AtomicU64::new(0);
    let invalid = AtomicU64::new(0);
    let (width, height, spp, channels) = (film.width, film.height, job.spp, film.channels);
    let bounds = film.bounds;
    assert!(
        bounds.is_none() || !job.integrator.splats(),
        "a splatting estimator renders every pixel (its samples land anywhere)"
    );
    assert!(
        !job.integrator.splats() || !film.splats.is_empty(),
        "a splatting estimator needs a film with splats"
    );
    while film.min_spp() < spp && !cancel.load(Ordering::Relaxed) {
        let passes: Vec<TileSplats> = film
            .tiles
            .par_iter_mut()
            .map(|tile| {
                if tile.spp >= spp || cancel.load(Ordering::Relaxed) {
                    return TileSplats::default();
                }
                let n = PASS_SPP.min(spp - tile.spp);
                let (bad, splats) = render_tile(job, tile, n, (width, height), channels, bounds);
                invalid.fetch_add(bad, Ordering::Relaxed);
                let k = (tile.w * tile.h * n) as u64;
                progress(done.fetch_add(k, Ordering::Relaxed) + k);
                splats
            })
            .collect();
        for t in passes {
            for (&p, v) in t.pixels.iter().zip(t.values.chunks_exact(channels)) {
                let base = p as usize * channels;
                for (s, v) in film.splats[base..base + channels].iter_mut().zip(v) {
                    *s += *v;
                }
            }
        }
    }
    RenderStats {
        samples: done.into_inner(),
        invalid: invalid.into_inner(),
        cancelled: film.min_spp() < spp,
    }
}

/// What a light-tracing render needs.
#[derive(Clone, Copy)]
pub struct LightJob<'a> {
    /// The scene.
    pub scene: &'a RenderScene,
    /// The camera.
    pub camera: &'a PerspectiveCamera,
    /// The estimator.
    pub tracer: &'a crate::integrator::light::LightTracer,
    /// Light paths to trace.
    pub photons: u64,
    /// Seed of all random streams.
    pub seed: u64,
    /// Per-class layers.
    pub layers: Option<&'a crate::layers::Layers>,
    /// Light-side retargets to apply.
    pub edits: Option<crate::integrator::light::LightEdits<'a>>,
}

/// Fixed number of splat buffers: photon ranges map to buffers independently of the thread
/// count, and buffers are summed in order, so the image is the same for any thread count.
pub(crate) const SPLAT_CHUNKS: u64 = 16;
/// Photons traced between cancellation checks.
const PHOTON_BATCH: u64 = 4096;

/// Trace light paths `first..first + job.photons` (path k uses stream k, so a range split
/// into parts gives the same paths), adding their splats to `sums` (per pixel: beauty, then
/// each layer); stops early if `cancel` is set. Returns the paths traced and the non-finite
/// camera connections dropped.
pub fn splat_light_paths(
    job: &LightJob,
    first: u64,
    sums: &mut [Rgb],
    cancel: &AtomicBool,
    progress: &(dyn Fn(u64) + Sync),
) -> SplatStats {
    let (w, h) = (job.camera.width(), job.camera.height());
    let npix = (w * h) as usize;
    let nl = job.layers.map_or(0, |l| l.len().min(MAX_LAYERS));
    let channels = 1 + nl;
    assert_eq!(sums.len(), npix * channels, "splat buffer size");
    let done = AtomicU64::new(0);
    let chunks: Vec<(Vec<Rgb>, u64, u64)> = (0..SPLAT_CHUNKS)
        .into_par_iter()
        .map(|c| {
            let (begin, end) = (
                first + job.photons * c / SPLAT_CHUNKS,
                first + job.photons * (c + 1) / SPLAT_CHUNKS,
            );
            let mut buf = vec![Rgb::ZERO; npix * channels];
            let (mut traced, mut invalid) = (0, 0);
            let mut i = begin;
            while i < end && !cancel.load(Ordering::Relaxed) {
                let batch_end = (i + PHOTON_BATCH).min(end);
                for k in i..batch_end {
                    let mut rng = Pcg32::for_sample(job.seed, k, 0);
                    job.tracer.trace(
                        job.scene,
                        job.camera,
                        &mut rng,
                        job.layers,
                        job.edits.as_ref(),
                        &mut |p, v, layers| {
                            let (x, y) = ((p.x as u32).min(w - 1), (p.y as u32).min(h - 1));
                            let base = (y * w + x) as usize * channels;
                            // Drop a splat that is, or would make its pixel's sums, non-finite.
                            let sums = &buf[base..base + 1 + nl];
                            if (sums[0] + v).is_finite()
                                && (sums[1..].iter().zip(&layers[..nl]))
                                    .all(|(s, l)| (*s + *l).is_finite())
                            {
                                buf[base] += v;
                                for (j, l) in layers[..nl].iter().enumerate() {
                                    buf[base + 1 + j] += *l;
                                }
                            } else {
                                invalid += 1;
                            }
                        },
                    );
                }
                traced += batch_end - i;
                progress(done.fetch_add(batch_end - i, Ordering::Relaxed) + batch_end - i);
                i = batch_end;
            }
            (buf, traced, invalid)
        })
        .collect();
    let mut overflowed = 0;
    for (buf, ..) in &chunks {
        for (s, v) in sums.iter_mut().zip(buf) {
            if (*s + *v).is_finite() {
                *s += *v;
            } else {
                overflowed += 1;
            }
        }
    }
    SplatStats {
        traced: chunks.iter().map(|c| c.1).sum(),
        invalid: chunks.iter().map(|c| c.2).sum::<u64>() + overflowed,
    }
}

/// What [`splat_light_paths`] did.
#[derive(Clone, Copy, Debug, Default)]
pub struct SplatStats {
    /// Light paths traced.
    pub traced: u64,
    /// Camera connections (or merged pixel sums) dropped as NaN or infinite.
    pub invalid: u64,
}

/// Light-tracing splat sums as images: each of `channels` images gets every `channels`-th
/// value, scaled by pixels per traced path.
pub fn light_images(sums: &[Rgb], channels: usize, w: u32, h: u32, traced: u64) -> Vec<RgbImage> {
    let npix = (w * h) as usize;
    let scale = if traced > 0 {
        npix as f32 / traced as f32
    } else {
        0.0
    };
    (0..channels)
        .map(|c| {
            let mut img = RgbImage::new(w as usize, h as usize);
            for (p, out) in img.pixels.iter_mut().enumerate() {
                *out = sums[p * channels + c] * scale;
            }
            img
        })
        .collect()
}

/// Trace `job.photons` light paths (stopping early if `cancel` is set); returns the beauty
/// image, one image per layer, and the number of photons traced. `progress` receives photons
/// finished so far.
pub fn render_light_paths(
    job: &LightJob,
    cancel: &AtomicBool,
    progress: &(dyn Fn(u64) + Sync),
) -> (RgbImage, Vec<RgbImage>, u64) {
    let (w, h) = (job.camera.width(), job.camera.height());
    let channels = 1 + job.layers.map_or(0, |l| l.len().min(MAX_LAYERS));
    let mut sums = vec![Rgb::ZERO; (w * h) as usize * channels];
    let traced = splat_light_paths(job, 0, &mut sums, cancel, progress).traced;
    let mut images = light_images(&sums, channels, w, h, traced);
    let beauty = images.remove(0);
    (beauty, images, traced)
}
