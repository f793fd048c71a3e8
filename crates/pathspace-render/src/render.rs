//! The tile scheduler shared by pixel integrators: renders passes of a few samples per pixel
//! over rayon tiles, reports progress, and stops cleanly when asked. Each pixel sample has its
//! own random stream (seed, pixel, sample index), so the image does not depend on the number of
//! threads or on how the samples were split into passes.

use crate::camera::PerspectiveCamera;
use crate::film::{Film, PixelFilter, Tile};
use crate::integrator::PixelIntegrator;
use crate::scene::RenderScene;
use pathspace_math::{Pcg32, Vec2};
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
}

/// Render one tile's samples `[tile.spp, tile.spp + n)`; returns the count of invalid samples.
fn render_tile(job: &RenderJob, tile: &mut Tile, n: u32, width: u32) -> u64 {
    let mut invalid = 0;
    for y in 0..tile.h {
        for x in 0..tile.w {
            let (px, py) = (tile.x0 + x, tile.y0 + y);
            let key = py as u64 * width as u64 + px as u64;
            let mut sum = tile.sum[(y * tile.w + x) as usize];
            for s in tile.spp..tile.spp + n {
                let mut rng = Pcg32::for_sample(job.seed, key, s as u64);
                let p = Vec2::new(px as f32, py as f32) + job.filter.offset(rng.next_2d());
                let v = job.integrator.sample(job.scene, job.camera, p, &mut rng);
                if v.is_finite() {
                    sum += v;
                } else {
                    invalid += 1;
                }
            }
            tile.sum[(y * tile.w + x) as usize] = sum;
        }
    }
    tile.spp += n;
    invalid
}

/// Add samples to `film` until every pixel has `job.spp`, or `cancel` is set. `progress`
/// receives the number of pixel samples finished so far (callable from any thread).
pub fn render_film(
    job: &RenderJob,
    film: &mut Film,
    cancel: &AtomicBool,
    progress: &(dyn Fn(u64) + Sync),
) -> RenderStats {
    let done = AtomicU64::new(0);
    let invalid = AtomicU64::new(0);
    let (width, spp) = (film.width, job.spp);
    while film.min_spp() < spp && !cancel.load(Ordering::Relaxed) {
        film.tiles.par_iter_mut().for_each(|tile| {
            if tile.spp >= spp || cancel.load(Ordering::Relaxed) {
                return;
            }
            let n = PASS_SPP.min(spp - tile.spp);
            invalid.fetch_add(render_tile(job, tile, n, width), Ordering::Relaxed);
            let k = (tile.w * tile.h * n) as u64;
            progress(done.fetch_add(k, Ordering::Relaxed) + k);
        });
    }
    RenderStats {
        samples: done.into_inner(),
        invalid: invalid.into_inner(),
        cancelled: film.min_spp() < spp,
    }
}
