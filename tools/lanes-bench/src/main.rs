//! The lanes path tracer (`lanes.rs`) against pathspace's path tracer on one scene, 256x256,
//! max depth 8, alternating runs in one process; writes both images for `pathspace compare`.
//! Usage: lanes-bench SCENE.xml SPP ROUNDS OUT_PREFIX (`ONLY=pt` or `ONLY=lanes` runs one).
mod lanes;
use lanes::{LaneScene, render_pixels};
use pathspace_math::Rgb;
use pathspace_render::{
    Film, PathSettings, PathTracer, PerspectiveCamera, PixelFilter, RenderJob, RenderScene,
    RgbImage, render_film, write_image,
};
use rayon::prelude::*;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let scene = RenderScene::new(
        pathspace_scene::io::load_mitsuba(std::path::Path::new(&a[1]), &[]).unwrap(),
    );
    let spp: u32 = a[2].parse().unwrap();
    let rounds: u32 = a[3].parse().unwrap();
    let (w, h) = (256u32, 256u32);
    let camera = PerspectiveCamera::new(&scene.scene.camera, w, h, 0.0);
    let ls = LaneScene::new(&scene).expect("scene in the lanes renderer's scope");
    let n = (w * h * spp) as f64;
    let only = std::env::var("ONLY").unwrap_or_default();
    for r in 0..rounds {
        let t = Instant::now();
        let pt = PathTracer::new(PathSettings::from_mitsuba(8, 5));
        let mut film = Film::new(w, h);
        let job = RenderJob {
            scene: &scene,
            camera: &camera,
            integrator: &pt,
            spp,
            seed: 7 + r as u64,
            filter: PixelFilter::Box,
            layers: None,
        };
        if only != "lanes" {
            render_film(&job, &mut film, &AtomicBool::new(false), &|_| {});
        }
        let pt_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut sums = vec![Rgb::ZERO; (w * h) as usize];
        const TILE: u32 = 256;
        if only != "pt" {
            sums.par_chunks_mut(TILE as usize)
                .enumerate()
                .for_each(|(k, out)| {
                    let start = k as u32 * TILE;
                    render_pixels(
                        &ls,
                        &camera,
                        w,
                        start..start + out.len() as u32,
                        spp,
                        7 + r as u64,
                        8,
                        5,
                        out,
                    );
                });
        }
        let lanes_s = t.elapsed().as_secs_f64();
        println!(
            "round {r}: pt {:.3} M samples/s, lanes {:.3} M samples/s, ratio {:.3}",
            n / pt_s / 1e6,
            n / lanes_s / 1e6,
            pt_s / lanes_s
        );
        if r + 1 == rounds {
            let img = RgbImage {
                width: w as usize,
                height: h as usize,
                pixels: sums.iter().map(|s| *s / spp as f32).collect(),
            };
            write_image(
                std::path::Path::new(&format!("{}_lanes.exr", a[4])),
                &img,
                &[],
            )
            .unwrap();
            write_image(
                std::path::Path::new(&format!("{}_pt.exr", a[4])),
                &film.image(),
                &[],
            )
            .unwrap();
        }
    }
}
