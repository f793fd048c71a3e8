//! Equal-time error of BDPT against the path tracer: both render for the same wall time, in
//! passes of one sample per pixel, and their relMSE against a reference is printed with the
//! samples per second. veach_mis is held against the Mitsuba reference (`shared/refs`); the
//! caustic box, for which Mitsuba has none, against a long BDPT render (which the path tracer
//! cannot converge to: it misses the spot light's caustics).
//!
//! `cargo run --release -p pathspace-render --example bdpt_equal_time [SECONDS] [REF_SPP]`
//! (defaults 10 s and 512 samples per pixel for the caustic box's reference).

use pathspace_render::image_io::rel_mse;
use pathspace_render::{
    Bdpt, Film, PathSettings, PathTracer, PerspectiveCamera, PixelFilter, PixelIntegrator,
    RenderJob, RenderScene, RgbImage, read_exr, render_film,
};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// Render `integrator` in passes of one sample per pixel until `seconds` have passed (or
/// `spp` samples, if given); the image and the samples per pixel done.
fn render_for(
    scene: &RenderScene,
    camera: &PerspectiveCamera,
    integrator: &dyn PixelIntegrator,
    seconds: f64,
    spp: Option<u32>,
) -> (RgbImage, u32) {
    let mut film = Film::new(camera.width(), camera.height());
    if integrator.splats() {
        film = film.with_splats();
    }
    let t0 = Instant::now();
    let mut n = 0;
    while spp.map_or(t0.elapsed().as_secs_f64() < seconds, |s| n < s) {
        n += 1;
        let job = RenderJob {
            scene,
            camera,
            integrator,
            spp: n,
            seed: 7,
            filter: PixelFilter::Box,
            layers: None,
        };
        render_film(&job, &mut film, &AtomicBool::new(false), &|_| {});
    }
    (film.image(), n)
}

/// A scene to compare on: name, scene, image size, max depth, reference (if any).
type Case = (&'static str, RenderScene, (u32, u32), i32, Option<RgbImage>);

fn main() {
    let seconds: f64 = std::env::args().nth(1).map_or(10.0, |a| a.parse().unwrap());
    let ref_spp: u32 = std::env::args().nth(2).map_or(512, |a| a.parse().unwrap());
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let load = |p: &Path| RenderScene::new(pathspace_scene::io::load_mitsuba(p, &[]).unwrap());
    let refs = root.join("../shared/refs");
    let cases: Vec<Case> = vec![
        (
            "veach_mis",
            load(&refs.join("scenes/veach_mis/scene.xml")),
            (384, 256),
            8,
            read_exr(&refs.join("renders/veach_mis.exr"), None).ok(),
        ),
        (
            "caustic box",
            load(&root.join("scenes/caustic-box.xml")),
            (128, 96),
            12,
            None,
        ),
    ];
    for (name, scene, (w, h), depth, reference) in cases {
        let camera = PerspectiveCamera::new(&scene.scene.camera, w, h, 0.0);
        let settings = PathSettings::from_mitsuba(depth, 5);
        let (pt, bdpt) = (PathTracer::new(settings), Bdpt::new(settings, None));
        let reference = reference.unwrap_or_else(|| {
            eprintln!("{name}: rendering a {ref_spp} spp BDPT reference");
            render_for(&scene, &camera, &bdpt, 0.0, Some(ref_spp)).0
        });
        let npix = (w * h) as f64;
        for (label, integrator) in [
            ("pt", &pt as &dyn PixelIntegrator),
            ("bdpt", &bdpt as &dyn PixelIntegrator),
        ] {
            let t0 = Instant::now();
            let (img, spp) = render_for(&scene, &camera, integrator, seconds, None);
            let dt = t0.elapsed().as_secs_f64();
            println!(
                "{name}: {label:4} {spp:4} spp in {dt:.1} s ({:.3} M samples/s), relMSE {:.3e}",
                spp as f64 * npix / dt / 1e6,
                rel_mse(&img, &reference)
            );
        }
    }
}
