//! Path tracer throughput (samples/s) on the Cornell box at 256x256, max depth 8 — the setting
//! compared against Mitsuba 3 in the README (`bench/mitsuba_speed.py`).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pathspace_render::{
    Film, PathSettings, PathTracer, PerspectiveCamera, PixelFilter, RenderJob, RenderScene,
    render_film,
};
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn cornell_box() -> RenderScene {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let reference = root.join("../shared/refs/scenes/cbox/scene.xml");
    let path = if reference.exists() {
        reference
    } else {
        root.join("scenes/cornell-box.xml")
    };
    RenderScene::new(pathspace_scene::io::load_mitsuba(&path, &[]).expect("the Cornell box loads"))
}

fn pathtracer(c: &mut Criterion) {
    let scene = cornell_box();
    let (w, h, spp) = (256u32, 256u32, 4u32);
    let camera = PerspectiveCamera::new(&scene.scene.camera, w, h, 0.0);
    let pt = PathTracer::new(PathSettings::from_mitsuba(8, 5));
    let mut g = c.benchmark_group("pathtracer/cbox-256");
    g.sample_size(10);
    g.throughput(Throughput::Elements((w * h * spp) as u64));
    let mut seed = 0;
    g.bench_function("samples", |b| {
        b.iter(|| {
            seed += 1;
            let mut film = Film::new(w, h);
            {
                let job = RenderJob {
                    scene: &scene,
                    camera: &camera,
                    integrator: &pt,
                    spp,
                    seed,
                    filter: PixelFilter::Box,
                    layers: None,
                };
                render_film(&job, &mut film, &AtomicBool::new(false), &|_| {})
            }
        })
    });
    g.finish();
}

criterion_group!(benches, pathtracer);
criterion_main!(benches);
