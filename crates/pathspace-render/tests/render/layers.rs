//! Per-class layers: a set of expressions that partitions path space sums to the beauty image
//! (to float rounding) in the path tracer and the light tracer, and a caustics layer holds the
//! caustic, not the direct light.

use pathspace_math::{Rgb, luminance};
use pathspace_paths::Names;
use pathspace_render::{
    Film, Layers, LightJob, LightTracer, PathSettings, PathTracer, PerspectiveCamera, PixelFilter,
    RenderJob, RenderScene, RgbImage, render_film, render_light_paths,
};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

fn caustic_box() -> RenderScene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/caustic-box.xml");
    RenderScene::new(pathspace_scene::io::load_mitsuba(&path, &[]).unwrap())
}

fn layers(scene: &RenderScene, exprs: &[&str]) -> Layers {
    let names = Names::new(
        scene.scene.objects.iter().map(|o| o.name.clone()).collect(),
        vec![],
    );
    let patterns: Vec<_> = exprs
        .iter()
        .map(|e| pathspace_paths::parse(e, &names).unwrap())
        .collect();
    Layers::new(exprs.iter().map(|e| e.to_string()).collect(), patterns).unwrap()
}

const W: u32 = 64;
const H: u32 = 48;

fn render_pt(scene: &RenderScene, layers: &Layers, spp: u32) -> (RgbImage, Vec<RgbImage>) {
    let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
    let pt = PathTracer::new(PathSettings::from_mitsuba(12, 5));
    let mut film = Film::with_layers(W, H, layers.len());
    let job = RenderJob {
        scene,
        camera: &camera,
        integrator: &pt,
        spp,
        seed: 3,
        filter: PixelFilter::Box,
        layers: Some(layers),
    };
    render_film(&job, &mut film, &AtomicBool::new(false), &|_| {});
    (
        film.image(),
        (0..layers.len()).map(|k| film.layer(k)).collect(),
    )
}

fn render_lt(scene: &RenderScene, layers: &Layers, per_pixel: u64) -> (RgbImage, Vec<RgbImage>) {
    let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
    let tracer = LightTracer {
        settings: PathSettings::from_mitsuba(12, 5),
    };
    let job = LightJob {
        scene,
        camera: &camera,
        tracer: &tracer,
        photons: per_pixel * (W * H) as u64,
        seed: 3,
        layers: Some(layers),
        edits: None,
    };
    let (img, li, _) = render_light_paths(&job, &AtomicBool::new(false), &|_| {});
    (img, li)
}

fn assert_partition(what: &str, beauty: &RgbImage, parts: &[RgbImage]) {
    let mut worst = 0.0f32;
    for (i, b) in beauty.pixels.iter().enumerate() {
        let sum: Rgb = parts.iter().map(|p| p.pixels[i]).sum();
        worst = worst.max(((sum - *b).abs() / (b.abs() + Rgb::splat(1e-3))).max_element());
    }
    assert!(
        worst < 1e-4,
        "{what}: layers differ from the beauty pass by up to {worst:e} (relative)"
    );
    assert!(luminance(beauty.mean()) > 0.0);
}

/// By the first vertex after the light: seen directly, or first scattered D, G or S.
const PARTITION: [&str; 4] = ["L E", "L D X* E", "L G X* E", "L S X* E"];

#[test]
fn partitioning_layers_sum_to_the_beauty_image_in_the_path_tracer() {
    let scene = caustic_box();
    let l = layers(&scene, &PARTITION);
    let (beauty, parts) = render_pt(&scene, &l, 8);
    assert_partition("path tracer", &beauty, &parts);
    // Every layer but "L E" (the fill light seen directly) receives light somewhere.
    for (k, p) in parts.iter().enumerate().skip(1) {
        assert!(luminance(p.mean()) > 0.0, "layer {} is empty", PARTITION[k]);
    }
}

#[test]
fn partitioning_layers_sum_to_the_beauty_image_in_the_light_tracer() {
    let scene = caustic_box();
    let l = layers(&scene, &PARTITION);
    let (beauty, parts) = render_lt(&scene, &l, 8);
    assert_partition("light tracer", &beauty, &parts);
}

#[test]
fn caustics_layer_holds_the_caustic_and_not_the_direct_light() {
    let scene = caustic_box();
    let l = layers(&scene, &["L S+ X E", "L_key_spot D_floor E"]);
    let (beauty, parts) = render_lt(&scene, &l, 16);
    let (caustics, direct) = (&parts[0], &parts[1]);
    // Pixels where the spot's direct light on the floor is bright hold no caustic light of
    // their direct component, and the caustic layer is disjoint from it: where the direct
    // layer has energy the caustics layer carries only what passes through glass.
    let total_direct: f32 = direct.pixels.iter().map(|p| luminance(*p)).sum();
    let total_caustic: f32 = caustics.pixels.iter().map(|p| luminance(*p)).sum();
    assert!(total_direct > 0.0 && total_caustic > 0.0);
    for (i, (c, d)) in caustics.pixels.iter().zip(&direct.pixels).enumerate() {
        assert!(
            luminance(*c) + luminance(*d) <= luminance(beauty.pixels[i]) * (1.0 + 1e-4) + 1e-6,
            "pixel {i}: the two classes overlap"
        );
    }
    // The caustic is concentrated: its brightest pixels are far brighter than its mean (the
    // focused light under the sphere), unlike a smooth direct-lighting layer.
    let mut lum: Vec<f32> = caustics.pixels.iter().map(|p| luminance(*p)).collect();
    lum.sort_by(|a, b| b.total_cmp(a));
    let top = lum[..lum.len() / 50].iter().sum::<f32>() / (lum.len() / 50) as f32;
    assert!(
        top > 8.0 * total_caustic / lum.len() as f32,
        "caustic not concentrated: top {top}, mean {}",
        total_caustic / lum.len() as f32
    );
}

#[test]
fn partitioning_layers_sum_to_the_beauty_image_in_sppm() {
    use pathspace_render::{Sppm, SppmSettings};
    let scene = caustic_box();
    let l = layers(&scene, &PARTITION);
    let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
    let settings = SppmSettings::new(PathSettings::from_mitsuba(12, 5), 20_000);
    let (scene, l) = (Arc::new(scene), Arc::new(l));
    for nee in [false, true] {
        let mut sppm = Sppm::new(
            scene.clone(),
            camera.clone(),
            SppmSettings {
                direct_nee: nee,
                ..settings
            },
            5,
            Some(l.clone()),
        );
        for _ in 0..4 {
            sppm.iterate();
        }
        let parts: Vec<RgbImage> = (0..l.len()).map(|k| sppm.layer(k)).collect();
        assert_partition(
            if nee { "SPPM with NEE" } else { "SPPM" },
            &sppm.image(),
            &parts,
        );
        // Photons through the glass (first vertex specular) carry the caustics.
        assert!(luminance(parts[3].mean()) > 0.0);
    }
}

/// `f` run on a pool of `threads` threads.
fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads);
    pool.build().unwrap().install(f)
}

#[test]
fn sppm_and_layers_are_independent_of_the_thread_count() {
    use pathspace_render::{Sppm, SppmSettings};
    let scene = caustic_box();
    let l = layers(&scene, &PARTITION);
    let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
    let settings = SppmSettings::new(PathSettings::from_mitsuba(12, 5), 10_000);
    let (scene, l) = (Arc::new(scene), Arc::new(l));
    let run = |threads| {
        on_threads(threads, || {
            let mut s = Sppm::new(scene.clone(), camera.clone(), settings, 7, Some(l.clone()));
            s.iterate();
            s.iterate();
            (s.image(), s.layer(3))
        })
    };
    assert!(run(1) == run(2), "SPPM depends on the thread count");
    // More photons than one round of the photon pass holds (65,536), on three threads: the
    // rounds' landings sort and deposit alike whatever the number of sorting ranges.
    let two_rounds = |threads| {
        on_threads(threads, || {
            let s = SppmSettings::new(PathSettings::from_mitsuba(12, 5), 70_000);
            let mut s = Sppm::new(scene.clone(), camera.clone(), s, 7, Some(l.clone()));
            s.iterate();
            s.image()
        })
    };
    assert!(
        two_rounds(1) == two_rounds(3),
        "SPPM rounds depend on the thread count"
    );
    let pt = |threads| on_threads(threads, || render_pt(&scene, &l, 2));
    assert!(
        pt(1) == pt(2),
        "path-tracer layers depend on the thread count"
    );
}
