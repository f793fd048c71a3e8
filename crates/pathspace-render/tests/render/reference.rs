//! Agreement with Mitsuba 3 reference renders (`shared/refs`), and determinism.
//!
//! Each scene is rendered twice with independent seeds, A and B. For an unbiased renderer
//! E[relMSE(A, ref)] = σ² + ε_ref, where σ² is our own noise term and ε_ref the reference's,
//! while E[relMSE(A, B)] = 2σ². So the tolerance comes from the variance we measure: bias shows
//! as relMSE(A, ref) well above relMSE(A, B) / 2 + ε_ref. The mean luminance is z-tested with the
//! standard error estimated from the per-pixel differences of A and B.

use pathspace_math::luminance;
use pathspace_render::image_io::rel_mse;
use pathspace_render::{
    Bdpt, Film, LightJob, LightTracer, PathSettings, PathTracer, PerspectiveCamera, RenderJob,
    RenderScene, RgbImage, Strategies, read_exr, render_film, render_light_paths,
};
use pathspace_render::{Sppm, SppmSettings};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

fn refs() -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/refs");
    assert!(
        p.is_dir(),
        "the Mitsuba references are expected at {} (shared/ beside the checkout)",
        p.display()
    );
    p
}

/// A BDPT render of the scene's own settings with `strategies`.
pub fn render_bdpt(scene: &RenderScene, spp: u32, seed: u64, strategies: Strategies) -> RgbImage {
    let f = scene.scene.settings.film;
    let camera = PerspectiveCamera::new(&scene.scene.camera, f.width, f.height, 0.0);
    let i = &scene.scene.settings.integrator;
    let bdpt = Bdpt::new(PathSettings::from_mitsuba(i.max_depth, i.rr_depth), None)
        .with_strategies(strategies);
    let mut film = Film::new(f.width, f.height).with_splats();
    let job = RenderJob {
        scene,
        camera: &camera,
        integrator: &bdpt,
        spp,
        seed,
        filter: pathspace_render::PixelFilter::Box,
        layers: None,
    };
    render_film(&job, &mut film, &AtomicBool::new(false), &|_| {});
    film.image()
}

fn render(scene: &RenderScene, spp: u32, seed: u64) -> RgbImage {
    let f = scene.scene.settings.film;
    let camera = PerspectiveCamera::new(&scene.scene.camera, f.width, f.height, 0.0);
    let i = &scene.scene.settings.integrator;
    let pt = PathTracer::new(PathSettings::from_mitsuba(i.max_depth, i.rr_depth));
    let mut film = Film::new(f.width, f.height);
    let job = RenderJob {
        scene,
        camera: &camera,
        integrator: &pt,
        spp,
        seed,
        filter: f.filter.into(),
        layers: None,
    };
    render_film(&job, &mut film, &AtomicBool::new(false), &|_| {});
    film.image()
}

struct Agreement {
    rel_mse: f64,
    expected: f64,
    lum_ratio: f64,
    lum_z: f64,
}

/// Compare two independent renders A and B with the reference.
fn compare(
    label: &str,
    a: &RgbImage,
    b: &RgbImage,
    reference: &RgbImage,
    ref_noise: f64,
) -> Agreement {
    assert_eq!((a.width, a.height), (reference.width, reference.height));
    let n = a.pixels.len() as f64;
    let var_mean: f64 = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .map(|(x, y)| (luminance(*x) as f64 - luminance(*y) as f64).powi(2) / 2.0)
        .sum::<f64>()
        / (n * n);
    let (la, lr) = (
        luminance(a.mean()) as f64,
        luminance(reference.mean()) as f64,
    );
    let r = Agreement {
        rel_mse: rel_mse(a, reference),
        expected: rel_mse(a, b) / 2.0 + ref_noise,
        lum_ratio: la / lr,
        lum_z: (la - lr) / var_mean.sqrt(),
    };
    eprintln!(
        "{label}: relMSE {:.3e} (noise predicts {:.3e}), luminance {la:.5} vs {lr:.5}",
        r.rel_mse, r.expected
    );
    r
}

fn agreement(scene_file: &str, reference: &str, spp: u32, ref_noise: f64) -> Agreement {
    let scene =
        RenderScene::new(pathspace_scene::io::load_mitsuba(&refs().join(scene_file), &[]).unwrap());
    let reference = read_exr(&refs().join(reference), None).unwrap();
    compare(
        &format!("{scene_file} at {spp} spp"),
        &render(&scene, spp, 1),
        &render(&scene, spp, 2),
        &reference,
        ref_noise,
    )
}

#[test]
fn cornell_box_matches_mitsuba_reference() {
    // The reference's own relMSE against truth is 2.8e-5 (refs/renders/cbox.json).
    let r = agreement("scenes/cbox/scene.xml", "renders/cbox.exr", 64, 2.8e-5);
    assert!(
        r.rel_mse < 1.25 * r.expected,
        "relMSE {:.3e}, noise predicts {:.3e}",
        r.rel_mse,
        r.expected
    );
    // The README's figure for an unbiased renderer at 64 spp is 0.115 / 64.
    assert!(r.rel_mse < 1.5 * 0.115 / 64.0, "relMSE {:.3e}", r.rel_mse);
    assert!(
        r.lum_z.abs() < 4.0 && (r.lum_ratio - 1.0).abs() < 0.005,
        "luminance ratio {:.4} (z = {:.2})",
        r.lum_ratio,
        r.lum_z
    );
}

#[test]
fn veach_mis_scene_matches_mitsuba_reference() {
    // Reference noise 2.9e-4; Mitsuba itself scores 1.87e-2 at 64 spp (refs/README.md).
    let r = agreement(
        "scenes/veach_mis/scene.xml",
        "renders/veach_mis.exr",
        64,
        2.9e-4,
    );
    assert!(
        r.rel_mse < 1.25 * r.expected,
        "relMSE {:.3e}, noise predicts {:.3e}",
        r.rel_mse,
        r.expected
    );
    assert!(r.rel_mse < 1.5 * 1.87e-2, "relMSE {:.3e}", r.rel_mse);
    assert!(
        r.lum_z.abs() < 4.0 && (r.lum_ratio - 1.0).abs() < 0.01,
        "luminance ratio {:.4} (z = {:.2})",
        r.lum_ratio,
        r.lum_z
    );
}

fn render_lt(scene: &RenderScene, paths_per_pixel: u64, seed: u64) -> RgbImage {
    let f = scene.scene.settings.film;
    let camera = PerspectiveCamera::new(&scene.scene.camera, f.width, f.height, 0.0);
    let i = &scene.scene.settings.integrator;
    let tracer = LightTracer {
        settings: PathSettings::from_mitsuba(i.max_depth, i.rr_depth),
    };
    let photons = paths_per_pixel * (f.width * f.height) as u64;
    let job = LightJob {
        scene,
        camera: &camera,
        tracer: &tracer,
        photons,
        seed,
        layers: None,
        edits: None,
    };
    render_light_paths(&job, &AtomicBool::new(false), &|_| {}).0
}

#[test]
fn light_tracer_matches_mitsuba_reference_on_cornell_box() {
    // The light tracer builds every path from the light; it must converge to the same image.
    let scene = RenderScene::new(
        pathspace_scene::io::load_mitsuba(&refs().join("scenes/cbox/scene.xml"), &[]).unwrap(),
    );
    let reference = read_exr(&refs().join("renders/cbox.exr"), None).unwrap();
    let r = compare(
        "light tracer at 48 paths/pixel",
        &render_lt(&scene, 48, 1),
        &render_lt(&scene, 48, 2),
        &reference,
        2.8e-5,
    );
    assert!(
        r.rel_mse < 1.25 * r.expected,
        "relMSE {:.3e}, noise predicts {:.3e}",
        r.rel_mse,
        r.expected
    );
    assert!(
        r.lum_z.abs() < 4.0 && (r.lum_ratio - 1.0).abs() < 0.005,
        "luminance ratio {:.4} (z = {:.2})",
        r.lum_ratio,
        r.lum_z
    );
    // Deterministic for any thread count.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| render_lt(&scene, 1, 9));
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| render_lt(&scene, 1, 9));
    assert!(one == two, "light tracing depends on the thread count");
}

#[test]
fn same_seed_gives_bit_identical_images_for_any_thread_count() {
    let scene = RenderScene::new(
        pathspace_scene::io::load_mitsuba(&refs().join("scenes/cbox/scene.xml"), &[]).unwrap(),
    );
    let images: Vec<RgbImage> = [1, 2, 3]
        .iter()
        .map(|&t| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap()
                .install(|| render(&scene, 6, 42))
        })
        .collect();
    assert!(
        images[0]
            .pixels
            .iter()
            .zip(&images[1].pixels)
            .all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits))
    );
    assert!(
        images[0]
            .pixels
            .iter()
            .zip(&images[2].pixels)
            .all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits))
    );
    // A different seed gives a different image.
    let other = render(&scene, 6, 43);
    assert!(images[0].pixels != other.pixels);
}

#[test]
fn sppm_converges_to_mitsuba_reference_on_cornell_box() {
    // SPPM is consistent, not unbiased: its error must fall as iterations grow, and reach the
    // issue's bar (relMSE < 0.01, mean luminance within 2%) in well under a minute.
    let scene = RenderScene::new(
        pathspace_scene::io::load_mitsuba(&refs().join("scenes/cbox/scene.xml"), &[]).unwrap(),
    );
    let reference = read_exr(&refs().join("renders/cbox.exr"), None).unwrap();
    let f = scene.scene.settings.film;
    let camera = PerspectiveCamera::new(&scene.scene.camera, f.width, f.height, 0.0);
    let i = &scene.scene.settings.integrator;
    let settings = SppmSettings::new(PathSettings::from_mitsuba(i.max_depth, i.rr_depth), 50_000);
    let scene = Arc::new(scene);
    let mut sppm = Sppm::new(scene.clone(), camera.clone(), settings, 1, None);
    let mut errors = vec![];
    for target in [4, 16, 48] {
        while sppm.iterations() < target {
            sppm.iterate();
        }
        let img = sppm.image();
        errors.push((
            rel_mse(&img, &reference),
            luminance(img.mean()) as f64 / luminance(reference.mean()) as f64,
        ));
    }
    eprintln!("SPPM relMSE / luminance ratio at 4, 16, 48 iterations: {errors:?}");
    assert!(
        errors[0].0 > errors[1].0 && errors[1].0 > errors[2].0,
        "error does not fall: {errors:?}"
    );
    // The mean luminance, from 6 independent runs of 32 iterations, agrees with the
    // reference's (whose own noise, relMSE 2.8e-5, is negligible) within the runs' spread.
    // SPPM's kernel bias is not allowed for: by 32 iterations it is below the noise of six
    // runs (the single run above is within 0.03% of the reference from 16 iterations on).
    let reference_mean = luminance(reference.mean()) as f64;
    let runs = crate::agree::Estimate::of((10..16).map(|seed| {
        let mut run = Sppm::new(scene.clone(), camera.clone(), settings, seed, None);
        for _ in 0..32 {
            run.iterate();
        }
        luminance(run.image().mean()) as f64
    }));
    let t = (runs.mean - reference_mean) / runs.var.sqrt();
    let limit = crate::agree::threshold(runs.dof, 1);
    eprintln!(
        "SPPM mean luminance {:.5} ± {:.5}, reference {reference_mean:.5}: t = {t:.2} (limit {limit:.2})",
        runs.mean,
        runs.var.sqrt()
    );
    assert!(
        t.abs() <= limit,
        "SPPM mean luminance {} vs reference {reference_mean}",
        runs.mean
    );
    // With next-event estimation for direct light the same holds.
    let mut nee = Sppm::new(
        scene,
        camera,
        SppmSettings {
            direct_nee: true,
            ..settings
        },
        2,
        None,
    );
    for _ in 0..16 {
        nee.iterate();
    }
    let img = nee.image();
    let (rel, ratio) = (
        rel_mse(&img, &reference),
        luminance(img.mean()) as f64 / luminance(reference.mean()) as f64,
    );
    eprintln!("SPPM with NEE at 16 iterations: relMSE {rel:.3e}, luminance ratio {ratio:.4}");
    // Next-event estimation takes the direct light, which the kernel would blur: NEE's error
    // at 16 iterations is below the photon-mapped one at 16.
    assert!(
        rel < errors[1].0,
        "NEE: relMSE {rel:.3e} vs {:.3e}",
        errors[1].0
    );
}

fn load_ref(scene_file: &str) -> RenderScene {
    RenderScene::new(pathspace_scene::io::load_mitsuba(&refs().join(scene_file), &[]).unwrap())
}

/// BDPT against a Mitsuba reference with the path tracer's thresholds: relMSE within noise,
/// below `1.5 × figure / spp` (the reference's own figure of merit), mean luminance within
/// `lum_tolerance`.
fn assert_bdpt_matches(
    scene: &str,
    render: &str,
    spp: u32,
    bias: f64,
    figure: f64,
    lum_tolerance: f64,
) {
    let scene_ = load_ref(scene);
    let reference = read_exr(&refs().join(render), None).unwrap();
    let r = compare(
        &format!("bdpt on {scene} at {spp} spp"),
        &render_bdpt(&scene_, spp, 1, Strategies::All),
        &render_bdpt(&scene_, spp, 2, Strategies::All),
        &reference,
        bias,
    );
    assert!(
        r.rel_mse < 1.25 * r.expected,
        "relMSE {:.3e}, noise predicts {:.3e}",
        r.rel_mse,
        r.expected
    );
    assert!(
        r.rel_mse < 1.5 * figure / spp as f64,
        "relMSE {:.3e}",
        r.rel_mse
    );
    assert!(
        r.lum_z.abs() < 4.0 && (r.lum_ratio - 1.0).abs() < lum_tolerance,
        "luminance ratio {:.4} (z = {:.2})",
        r.lum_ratio,
        r.lum_z
    );
}

#[test]
fn bdpt_matches_mitsuba_reference_on_cornell_box() {
    // The README's figure for the path tracer on cbox: relMSE ≈ 0.115 / N.
    assert_bdpt_matches(
        "scenes/cbox/scene.xml",
        "renders/cbox.exr",
        16,
        2.8e-5,
        0.115,
        0.005,
    );
}

#[test]
fn bdpt_matches_mitsuba_reference_on_veach_mis() {
    // Mitsuba's path tracer scores ≈ 1.2 / N (refs/README.md).
    assert_bdpt_matches(
        "scenes/veach_mis/scene.xml",
        "renders/veach_mis.exr",
        16,
        2.9e-4,
        1.2,
        0.01,
    );
}

/// A scene of `tests/render/issue16/` against its two Mitsuba renders (refs.json there has
/// their settings): the reference's own noise is half their relMSE.
fn issue16_agreement(name: &str, spp: u32) -> Agreement {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/render/issue16");
    let scene = RenderScene::new(
        pathspace_scene::io::load_mitsuba(&dir.join(format!("{name}.xml")), &[]).unwrap(),
    );
    let reference = read_exr(&dir.join(format!("{name}.ref.exr")), None).unwrap();
    let second = read_exr(&dir.join(format!("{name}.ref2.exr")), None).unwrap();
    let ref_noise = rel_mse(&second, &reference) / 2.0;
    compare(
        &format!("{name} at {spp} spp (reference noise {ref_noise:.2e})"),
        &render(&scene, spp, 1),
        &render(&scene, spp, 2),
        &reference,
        ref_noise,
    )
}

fn assert_within_noise(r: &Agreement) {
    // Twice the noise the two renders and the reference's own predict (issue 16).
    assert!(
        r.rel_mse < 2.0 * r.expected,
        "relMSE {:.3e}, noise predicts {:.3e}",
        r.rel_mse,
        r.expected
    );
    assert!(
        r.lum_z.abs() < 4.0,
        "luminance ratio {:.4} (z = {:.2})",
        r.lum_ratio,
        r.lum_z
    );
}

#[test]
fn sun_like_envmap_matches_mitsuba_reference() {
    assert_within_noise(&issue16_agreement("envmap-sun", 64));
}

#[test]
fn principled_spheres_match_mitsuba_reference() {
    assert_within_noise(&issue16_agreement("principled", 128));
}
