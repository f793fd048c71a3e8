//! Coverage alpha: the fraction of a pixel's camera samples whose primary ray hits geometry.
//!
//! One pass for every estimator, after rendering: it regenerates each pixel sample's film
//! position from the sample's own random stream (seed, pixel, sample index) and traces only its
//! camera ray. For the path tracer and BDPT these are exactly the samples of the beauty pass,
//! so the alpha equals a coverage channel accumulated in the film; the light tracer and SPPM
//! have no per-pixel camera samples of that kind, so they get the same pass with as many
//! samples per pixel as their light paths per pixel or iterations (at least 1, at most
//! [`MAX_ALPHA_SPP`]) on a stream of its own. Coverage is of the scene as loaded: proxies
//! that edits add are seen only by the transport they select, not by primary rays.

use crate::camera::PerspectiveCamera;
use crate::film::{PixelBounds, PixelFilter};
use crate::scene::RenderScene;
use pathspace_math::{Pcg32, Vec2};
use rayon::prelude::*;

/// Most camera samples per pixel of the coverage pass of estimators without pixel samples.
pub const MAX_ALPHA_SPP: u32 = 64;

/// Per-pixel coverage (row-major, 0 outside `bounds`): pixel (x, y) takes `spp(x, y)` samples
/// `0..spp` of the streams of `seed`, placed by `filter` as the tile scheduler places them.
pub fn coverage(
    scene: &RenderScene,
    camera: &PerspectiveCamera,
    filter: PixelFilter,
    seed: u64,
    bounds: Option<PixelBounds>,
    spp: &(dyn Fn(u32, u32) -> u32 + Sync),
) -> Vec<f32> {
    let (w, h) = (camera.width(), camera.height());
    let mut alpha = vec![0.0f32; (w * h) as usize];
    alpha
        .par_chunks_mut(w as usize)
        .enumerate()
        .for_each(|(y, row)| {
            let y = y as u32;
            for (x, out) in (0u32..).zip(row.iter_mut()) {
                if bounds.is_some_and(|b| !b.contains(x, y)) {
                    continue;
                }
                let n = spp(x, y);
                let key = y as u64 * w as u64 + x as u64;
                let hits = (0..n)
                    .filter(|&s| {
                        let mut rng = Pcg32::for_sample(seed, key, s as u64);
                        let p = Vec2::new(x as f32, y as f32) + filter.offset(rng.next_2d());
                        scene.intersect(&camera.generate_ray(p)).is_some()
                    })
                    .count();
                *out = if n > 0 { hits as f32 / n as f32 } else { 0.0 };
            }
        });
    alpha
}
