//! Importons: eye sub-paths for selection on the eye side (reflections and refractions seen by
//! the camera, `X@P S^R_mirror E`). Camera rays continue through specular and glossy vertices
//! and stop at the first diffuse scattering; every diffuse or glossy vertex they reach is
//! recorded with the throughput that reaches it, in the same record format as photons.

use pathspace_math::ray::spawn_ray;
use pathspace_math::{Pcg32, Rgb, Vec2, Vec3};
use pathspace_paths::{Event, Kind, Token};
use pathspace_render::bsdf::Mode;
use pathspace_render::layers::{EYE, scatter_token};
use pathspace_render::{PerspectiveCamera, RecordBlock, RenderScene};
use pathspace_scene::LobeKind;
use rayon::prelude::*;

/// Distinguishes importon streams from rendering streams of the same seed.
const IMPORTON_STREAM: u64 = 0x1e70_0000_0000_0000;
/// Fixed number of chunks (deterministic order).
const CHUNKS: u32 = 16;

/// Trace `per_pixel` camera paths through every pixel, following specular and glossy chains
/// of up to `max_chain` vertices; `pass` numbers independent passes of the same seed.
pub fn trace_importons(
    scene: &RenderScene,
    camera: &PerspectiveCamera,
    per_pixel: u32,
    max_chain: usize,
    seed: u64,
    pass: u32,
) -> RecordBlock {
    let npix = camera.pixel_count() as u64;
    let n = npix * per_pixel as u64;
    let w = camera.width() as u64;
    let max_chain = max_chain.clamp(1, pathspace_paths::MAX_PATH - 1);
    let blocks: Vec<RecordBlock> = (0..CHUNKS as u64)
        .into_par_iter()
        .map(|c| {
            let mut block = RecordBlock::new(pass);
            let (begin, end) = (n * c / CHUNKS as u64, n * (c + 1) / CHUNKS as u64);
            block.emitted = end - begin;
            let (mut pos, mut pow, mut tok) = (vec![], vec![], vec![]);
            for k in begin..end {
                let pixel = k % npix;
                let mut rng = Pcg32::for_sample(seed ^ IMPORTON_STREAM, k, pass as u64);
                let raster = Vec2::new((pixel % w) as f32, (pixel / w) as f32) + rng.next_2d();
                let mut ray = camera.generate_ray(raster);
                pos.clear();
                pow.clear();
                tok.clear();
                pos.push(camera.position());
                pow.push(Rgb::ONE);
                tok.push(EYE);
                let mut beta = Rgb::ONE;
                let mut landed = 0u64;
                while pos.len() <= max_chain {
                    let Some(si) = scene.intersect(&ray) else {
                        break;
                    };
                    let bsdf = scene.bsdf(&si);
                    pos.push(si.p);
                    pow.push(beta);
                    tok.push(Token::new(Kind::D, Event::None, si.object.0));
                    if bsdf.has_smooth() {
                        landed |= 1 << (pos.len() - 1);
                    }
                    let wo = si.to_local(si.wo);
                    let Some(bs) = bsdf.sample(wo, rng.next_f32(), rng.next_2d(), Mode::Radiance)
                    else {
                        break;
                    };
                    if bs.lobe.kind == LobeKind::Diffuse {
                        break;
                    }
                    let wi = si.to_world(bs.wi);
                    *tok.last_mut().expect("pushed") =
                        scatter_token(bs.lobe, wi, si.wo, si.ng, si.object);
                    beta *= bs.weight;
                    ray = spawn_ray(si.p, si.ng, wi);
                }
                block.push_path(&pos, &pow, &tok, landed);
            }
            block
        })
        .collect();
    let mut out = RecordBlock::new(pass);
    for b in &blocks {
        out.append(b);
    }
    out
}

/// Where a record shows in the image: for importons, the first vertex the camera sees; for
/// photons, where they landed.
pub fn shown_at(side: crate::Side, position: Vec3, vertices: &[Vec3]) -> Vec3 {
    match side {
        crate::Side::Eye => vertices.get(1).copied().unwrap_or(position),
        crate::Side::Light => position,
    }
}
