//! Non-finite samples: the film drops them, counts them in `invalid`, and keeps every pixel
//! finite with the samples it has (a pixel's mean is over its valid samples' share of the
//! pixel's samples, so dropping is a documented bias towards zero, not a NaN image).

use crate::agree::scene;
use pathspace_math::{Pcg32, Rgb, Vec2};
use pathspace_render::layers::{LayerValues, Layers};
use pathspace_render::{
    Film, PerspectiveCamera, PixelFilter, PixelIntegrator, RenderJob, RenderScene, render_film,
};
use std::sync::atomic::AtomicBool;

/// An estimator that returns NaN, +∞ or 1 by the sample's first random number.
struct Faulty;

impl PixelIntegrator for Faulty {
    fn sample(
        &self,
        _: &RenderScene,
        _: &PerspectiveCamera,
        _: Vec2,
        rng: &mut Pcg32,
        _: Option<&Layers>,
        _: &mut LayerValues,
    ) -> Rgb {
        match rng.next_f32() {
            u if u < 0.1 => Rgb::splat(f32::NAN),
            u if u < 0.2 => Rgb::splat(f32::INFINITY),
            _ => Rgb::ONE,
        }
    }
}

#[test]
fn non_finite_samples_are_dropped_counted_and_never_reach_the_image() {
    let scene = scene("cornell-box.xml");
    let camera = PerspectiveCamera::new(&scene.scene.camera, 16, 16, 0.0);
    let mut film = Film::new(16, 16);
    let job = RenderJob {
        scene: &scene,
        camera: &camera,
        integrator: &Faulty,
        spp: 64,
        seed: 3,
        filter: PixelFilter::Box,
        layers: None,
    };
    let stats = render_film(&job, &mut film, &AtomicBool::new(false), &|_| {});
    let n = 16 * 16 * 64;
    // About a fifth of the samples are invalid: binomial with p = 0.2, 6σ either way.
    let sigma = (n as f64 * 0.2 * 0.8).sqrt();
    assert!(
        (stats.invalid as f64 - 0.2 * n as f64).abs() < 6.0 * sigma,
        "{} invalid of {n}",
        stats.invalid
    );
    let img = film.image();
    assert!(
        img.pixels.iter().all(|p| p.is_finite()),
        "a non-finite pixel"
    );
    // Every pixel is its valid samples' sum over all its samples: 0.8 on average.
    let mean = img.mean().x as f64;
    assert!(
        (mean - 0.8).abs() < 6.0 * (0.16 / n as f64).sqrt(),
        "mean {mean}"
    );
}

#[test]
fn light_tracing_and_sppm_drop_and_count_non_finite_contributions() {
    use pathspace_render::{Estimator, Session, SessionSettings};
    use pathspace_scene::LightKind;
    // A light far beyond the loader's limit (built here, past the loader): every photon's
    // power overflows. The estimators must drop what overflows, count it, and keep the image
    // finite.
    let file =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell-box.xml");
    let mut s = pathspace_scene::io::load_mitsuba(&file, &[]).unwrap();
    for light in &mut s.lights {
        if let LightKind::Area { radiance, .. } = &mut light.kind {
            *radiance = Rgb::splat(3e38);
        }
    }
    for shape in &mut s.shapes {
        if shape.emission.is_some() {
            shape.emission = Some(Rgb::splat(3e38));
        }
    }
    let scene = std::sync::Arc::new(RenderScene::new(s));
    for estimator in [Estimator::Light, Estimator::Sppm] {
        let camera = PerspectiveCamera::new(&scene.scene.camera, 16, 16, 0.0);
        let settings = SessionSettings {
            photons: 2048,
            ..SessionSettings::new(estimator)
        };
        let mut session = Session::new(scene.clone(), camera, None, settings);
        for _ in 0..2 {
            session.iterate();
        }
        let img = session.image();
        assert!(
            img.pixels.iter().all(|p| p.is_finite()),
            "{estimator:?}: a non-finite pixel"
        );
        assert!(
            session.stats().invalid > 0,
            "{estimator:?}: nothing counted"
        );
    }
}
