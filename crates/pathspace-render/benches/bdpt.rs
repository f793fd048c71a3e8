//! BDPT throughput (pixel samples/s, each with its camera and light sub-path and every
//! strategy) on the Cornell box at 256x256, max depth 8 (as the path tracer's benchmark), and
//! on the caustic box at 128x96, max depth 12. Equal-time error against the path tracer is the
//! `bdpt_equal_time` example.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pathspace_render::{
    Bdpt, Film, PathSettings, PerspectiveCamera, PixelFilter, RenderJob, RenderScene, render_film,
};
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn load(paths: &[&str]) -> RenderScene {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let path = paths
        .iter()
        .map(|p| root.join(p))
        .find(|p| p.exists())
        .expect("a scene to benchmark");
    RenderScene::new(pathspace_scene::io::load_mitsuba(&path, &[]).expect("the scene loads"))
}

fn bdpt(c: &mut Criterion) {
    let cases = [
        (
            "bdpt/cbox-256",
            load(&[
                "../shared/refs/scenes/cbox/scene.xml",
                "scenes/cornell-box.xml",
            ]),
            (256u32, 256u32),
            8,
            2u32,
        ),
        (
            "bdpt/caustic-box-128",
            load(&["scenes/caustic-box.xml"]),
            (128, 96),
            12,
            4,
        ),
    ];
    for (name, scene, (w, h), depth, spp) in &cases {
        let camera = PerspectiveCamera::new(&scene.scene.camera, *w, *h, 0.0);
        let integrator = Bdpt::new(PathSettings::from_mitsuba(*depth, 5), None);
        let mut g = c.benchmark_group(*name);
        g.sample_size(10);
        g.throughput(Throughput::Elements((w * h * spp) as u64));
        let mut seed = 0;
        g.bench_function("samples", |b| {
            b.iter(|| {
                seed += 1;
                let mut film = Film::new(*w, *h).with_splats();
                let job = RenderJob {
                    scene,
                    camera: &camera,
                    integrator: &integrator,
                    spp: *spp,
                    seed,
                    filter: PixelFilter::Box,
                    layers: None,
                };
                render_film(&job, &mut film, &AtomicBool::new(false), &|_| {})
            })
        });
        g.finish();
    }
}

criterion_group!(benches, bdpt);
criterion_main!(benches);
