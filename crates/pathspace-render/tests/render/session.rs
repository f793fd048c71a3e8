//! The progressive session: iterating gives the same images as the one-shot renders,
//! restarts bump the generation and start over deterministically, and cancellation stops
//! inside an iteration without corrupting the estimate.

use pathspace_render::film::TILE_SIZE;
use pathspace_render::{
    Estimator, Film, LightJob, LightTracer, PathSettings, PathTracer, PerspectiveCamera,
    PixelFilter, RenderJob, RenderScene, RgbImage, Session, SessionSettings, Sppm, SppmSettings,
    render_film, render_light_paths,
};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

fn scene(name: &str) -> Arc<RenderScene> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name);
    Arc::new(RenderScene::new(
        pathspace_scene::io::load_mitsuba(&path, &[]).unwrap(),
    ))
}

const W: u32 = 48;
const H: u32 = 36;

fn settings(estimator: Estimator) -> SessionSettings {
    SessionSettings {
        path: PathSettings::from_mitsuba(8, 5),
        seed: 9,
        photons: 4000,
        ..SessionSettings::new(estimator)
    }
}

fn session(scene: &Arc<RenderScene>, estimator: Estimator) -> Session {
    let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
    Session::new(scene.clone(), camera, None, settings(estimator))
}

fn max_rel_diff(a: &RgbImage, b: &RgbImage) -> f32 {
    a.pixels
        .iter()
        .zip(&b.pixels)
        .map(|(x, y)| {
            ((*x - *y).abs().max_element()) / (x.max_element().max(y.max_element())).max(1e-3)
        })
        .fold(0.0, f32::max)
}

#[test]
fn iterations_reproduce_the_one_shot_renders() {
    let scene = scene("cornell-box.xml");
    let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
    // Path tracing: 6 iterations of one sample are bit-identical to 6 spp in one go.
    let mut s = session(&scene, Estimator::Path);
    for _ in 0..6 {
        assert!(s.iterate());
    }
    let pt = PathTracer::new(PathSettings::from_mitsuba(8, 5));
    let mut film = Film::new(W, H);
    let job = RenderJob {
        scene: &scene,
        camera: &camera,
        integrator: &pt,
        spp: 6,
        seed: 9,
        filter: PixelFilter::Box,
        layers: None,
    };
    render_film(&job, &mut film, &AtomicBool::new(false), &|_| {});
    assert!(
        s.image() == film.image(),
        "PT session differs from render_film"
    );
    assert_eq!(s.stats().samples, 6 * (W * H) as u64);
    assert_eq!(s.per_pixel(), 6.0);
    // Light tracing: 3 batches trace the same paths as one render of 3× the paths (only the
    // order of the splat sums differs).
    let mut s = session(&scene, Estimator::Light);
    for _ in 0..3 {
        assert!(s.iterate());
    }
    let tracer = LightTracer {
        settings: PathSettings::from_mitsuba(8, 5),
    };
    let job = LightJob {
        scene: &scene,
        camera: &camera,
        tracer: &tracer,
        photons: 12_000,
        seed: 9,
        layers: None,
        edits: None,
    };
    let (lt, _, _) = render_light_paths(&job, &AtomicBool::new(false), &|_| {});
    let d = max_rel_diff(&s.image(), &lt);
    assert!(d < 1e-4, "LT session differs by {d}");
    assert!(s.stats().iterations == 3 && s.stats().mean_iteration().as_nanos() > 0);
}

#[test]
fn restarts_start_a_new_generation_deterministically() {
    let scene = scene("cornell-box.xml");
    for estimator in [Estimator::Path, Estimator::Light, Estimator::Sppm] {
        let mut s = session(&scene, estimator);
        s.iterate();
        s.iterate();
        let first = s.image();
        assert_eq!(s.generation(), 0);
        s.restart();
        assert_eq!((s.generation(), s.stats().iterations), (1, 0));
        s.iterate();
        s.iterate();
        assert!(
            s.image() == first,
            "{estimator:?}: a restart does not start over"
        );
        // A settings change restarts; an unchanged one does not.
        let same = *s.settings();
        s.set_settings(same);
        assert_eq!(s.generation(), 1);
        s.set_settings(SessionSettings { seed: 10, ..same });
        assert_eq!((s.generation(), s.stats().iterations), (2, 0));
        s.iterate();
        assert!(s.image() != first);
    }
}

#[test]
fn cancelling_stops_inside_an_iteration_and_keeps_a_valid_estimate() {
    let scene = scene("caustic-box.xml");
    // Two worker threads on any machine: when the first tile reports, at most one other is
    // being rendered, and the rest see the flag before they start.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    // Path tracing: cancelled from the progress callback when the first tile is done.
    let mut s = session(&scene, Estimator::Path);
    assert!(pool.install(|| s.iterate()));
    let flag = s.cancel_flag();
    let completed = pool.install(|| s.iterate_with(&|_| flag.store(true, Ordering::SeqCst)));
    assert!(!completed);
    assert_eq!(s.stats().iterations, 1);
    let pixels = (W * H) as u64;
    let tile = (TILE_SIZE * TILE_SIZE) as u64;
    let extra = s.stats().samples - pixels;
    assert!(
        extra > 0 && extra <= 2 * tile && 2 * tile < pixels,
        "{extra} samples of the cancelled iteration (a tile holds at most {tile})"
    );
    assert!(s.image().pixels.iter().all(|p| p.is_finite()));
    // Stays cancelled until resumed.
    assert!(!s.iterate());
    s.resume();
    assert!(pool.install(|| s.iterate()));

    // SPPM: cancelled from the photon pass's own threads once it has traced its first photons,
    // so after the eye pass has replaced the iteration's visible points; the estimate is left
    // as it was.
    let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
    let settings = SppmSettings::new(PathSettings::from_mitsuba(8, 5), 40_000);
    let mut sppm = Sppm::new(scene.clone(), camera, settings, 3, None);
    let flag = AtomicBool::new(false);
    assert!(pool.install(|| sppm.try_iterate(&flag)));
    let before = sppm.image();
    let traced = AtomicU64::new(0);
    let completed = pool.install(|| {
        sppm.try_iterate_with(&flag, &|n| {
            traced.fetch_max(n, Ordering::SeqCst);
            flag.store(true, Ordering::SeqCst);
        })
    });
    assert!(!completed);
    let traced = traced.into_inner();
    assert!(
        traced > 0 && traced < settings.photons,
        "cancelled after {traced} photons"
    );
    assert_eq!(sppm.iterations(), 1);
    assert!(
        sppm.image() == before,
        "a cancelled iteration changed the estimate"
    );
    // The next iteration is the one that was cancelled, as if it had never started.
    flag.store(false, Ordering::SeqCst);
    assert!(pool.install(|| sppm.try_iterate(&flag)));
    let mut fresh = Sppm::new(
        scene.clone(),
        PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0),
        settings,
        3,
        None,
    );
    fresh.iterate();
    fresh.iterate();
    assert!(sppm.image() == fresh.image());
}

/// A restart after which only light-side retargets or colour edits differ replays the SPPM
/// eye passes an earlier render kept (the editor's drags), and its image is bit for bit a
/// fresh render's; a moved eye-side retarget changes the camera paths, so they are traced
/// again. With next-event estimation too (it asks only whether a light-side retarget applies).
#[test]
fn sppm_restarts_replay_eye_passes_only_where_the_camera_paths_are_the_same() {
    let scene = scene("cornell-box.xml");
    let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
    let doc = |light: f32, gain: f32, eye: f32| {
        let text = format!(
            r#"{{"version": 1,
                "regions": {{"Q": {{"type": "sphere", "center": [0.1, -1, 0.4], "radius": 0.35}}}},
                "edits": [
                  {{"type": "retarget", "name": "move", "region": "Q", "filter": "L D_floor@Q",
                    "transform": {{"translate": [{light}, 0, 0.2]}}}},
                  {{"type": "color", "name": "tint", "filter": "L D_floor E",
                    "scale": [{gain}, 1, 1]}},
                  {{"type": "retarget", "name": "look", "side": "eye", "mode": "all",
                    "filter": "D_back_wall E", "anchor": [0, 0, -1],
                    "transform": {{"translate": [{eye}, 0.2, 0]}}}}]}}"#
        );
        Some(crate::agree::edits(&scene, &text, 0.0))
    };
    const N: usize = 3;
    for nee in [false, true] {
        let settings = SessionSettings {
            direct_nee: nee,
            ..settings(Estimator::Sppm)
        };
        let fresh = |e| {
            let mut s = Session::new(scene.clone(), camera.clone(), None, settings);
            s.set_edits(e).unwrap();
            (0..N).for_each(|_| assert!(s.iterate()));
            s.image()
        };
        let mut s = Session::new(scene.clone(), camera.clone(), None, settings);
        s.set_eye_cache_budget(64 << 20);
        let mut run = |e| {
            s.set_edits(e).unwrap();
            (0..N).for_each(|_| assert!(s.iterate()));
            (s.image(), s.sppm().unwrap().eye_passes_reused() as usize)
        };
        let (first, reused) = run(doc(-0.3, 1.0, 0.25));
        assert_eq!(reused, 0, "nothing to replay at first (nee {nee})");
        let (moved, reused) = run(doc(0.3, 2.0, 0.25));
        assert_eq!(reused, N, "light side and colour changed only (nee {nee})");
        assert!(
            moved == fresh(doc(0.3, 2.0, 0.25)),
            "replayed ≠ traced (nee {nee})"
        );
        assert!(moved != first, "the edits changed nothing (nee {nee})");
        let (looked, reused) = run(doc(0.3, 2.0, -0.25));
        assert_eq!(reused, 0, "the eye side changed (nee {nee})");
        assert!(
            looked == fresh(doc(0.3, 2.0, -0.25)),
            "traced ≠ fresh (nee {nee})"
        );
        // The first render's passes are still kept (two renders are).
        let (back, reused) = run(doc(-0.3, 1.0, 0.25));
        assert_eq!(reused, N, "the first render's passes (nee {nee})");
        assert!(back == first, "replayed ≠ the first render (nee {nee})");
    }
}
