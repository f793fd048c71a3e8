//! Bidirectional path tracing: its strategies, its caustics, and the edits it applies in the
//! direction they are defined (`docs/bdpt.md`). The Mitsuba reference tests are in
//! `reference.rs`, the agreement of edited images with the other estimators in
//! `consistency.rs` and `proxies.rs`.

use crate::agree::{
    Estimate, Setup, assert_agree, assert_pixels_agree, edits, renders, renders_with_layer, scene,
};
use pathspace_math::luminance;
use pathspace_render::{
    Bdpt, Estimator, Film, PathSettings, PerspectiveCamera, PixelFilter, RenderJob, RenderScene,
    RgbImage, Strategies, render_film,
};
use std::sync::atomic::AtomicBool;

const SEEDS: std::ops::Range<u64> = 0..8;

fn bdpt_image(
    scene: &RenderScene,
    size: (u32, u32),
    max_depth: i32,
    spp: u32,
    seed: u64,
    strategies: Strategies,
) -> RgbImage {
    let camera = PerspectiveCamera::new(&scene.scene.camera, size.0, size.1, 0.0);
    let bdpt =
        Bdpt::new(PathSettings::from_mitsuba(max_depth, 5), None).with_strategies(strategies);
    let mut film = Film::new(size.0, size.1).with_splats();
    let job = RenderJob {
        scene,
        camera: &camera,
        integrator: &bdpt,
        spp,
        seed,
        filter: PixelFilter::Box,
        layers: None,
    };
    render_film(&job, &mut film, &AtomicBool::new(false), &|_| {});
    film.image()
}

/// The strategies (s, t) of paths with `n` vertices.
fn strategies_of(n: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..n).map(move |s| (s, n - s))
}

/// Each strategy's MIS-weighted image, rendered alone from the same random numbers, adds up
/// to the full image: the estimator is the sum of its strategies, nothing counted twice or
/// left out.
#[test]
fn bdpt_strategy_images_sum_to_the_image() {
    let scene = scene("caustic-box.xml");
    let (size, depth) = ((24, 18), 4);
    let full = bdpt_image(&scene, size, depth, 4, 3, Strategies::All);
    let mut sum = vec![pathspace_math::Rgb::ZERO; full.pixels.len()];
    let mut nonzero = 0;
    for n in 2..=depth as usize + 1 {
        for (s, t) in strategies_of(n) {
            let img = bdpt_image(&scene, size, depth, 4, 3, Strategies::Weighted { s, t });
            if img.pixels.iter().any(|p| luminance(*p) > 0.0) {
                nonzero += 1;
            }
            for (a, b) in sum.iter_mut().zip(&img.pixels) {
                *a += *b;
            }
        }
    }
    // Every kind of strategy contributes here (emitter hits, light samples, connections, light
    // tracing).
    assert!(nonzero >= 10, "only {nonzero} strategies contribute");
    let mut worst = 0.0f32;
    for (a, b) in sum.iter().zip(&full.pixels) {
        let d = (luminance(*a) - luminance(*b)).abs() / (1e-3 + luminance(*b));
        worst = worst.max(d);
    }
    eprintln!("strategy images vs image: worst relative difference {worst:.2e}");
    assert!(
        worst < 1e-3,
        "the strategies do not add up to the image: {worst}"
    );
}

/// Each strategy of the paths of one length, unweighted (weight 1), is an unbiased estimate of
/// all light on those paths that it can sample; where every strategy can sample every path
/// (diffuse Cornell box), they all agree with the MIS-weighted sum: in total, and per pixel for
/// light samples (s = 1; the other strategies find the small light too rarely for 8 seeds to
/// estimate a pixel's variance).
#[test]
fn unweighted_bdpt_strategies_agree_with_the_weighted_sum() {
    let scene = scene("cornell-box.xml");
    let (size, depth) = ((24, 18), 3);
    let lum =
        |img: &RgbImage| -> Vec<f64> { img.pixels.iter().map(|p| luminance(*p) as f64).collect() };
    for n in [3usize, 4] {
        // The weighted sum over the strategies of paths of n vertices.
        let weighted: Vec<Vec<f64>> = SEEDS
            .map(|seed| {
                let mut acc = vec![0.0; (size.0 * size.1) as usize];
                for (s, t) in strategies_of(n) {
                    let img = lum(&bdpt_image(
                        &scene,
                        size,
                        depth,
                        8,
                        seed,
                        Strategies::Weighted { s, t },
                    ));
                    acc.iter_mut().zip(img).for_each(|(a, b)| *a += b);
                }
                acc
            })
            .collect();
        let all = vec![true; weighted[0].len()];
        let reference = Estimate::window(&weighted, &all);
        assert!(reference.mean > 0.0);
        let mut pairs = vec![];
        for (s, t) in strategies_of(n) {
            let runs: Vec<Vec<f64>> = (100..108)
                .map(|seed| {
                    lum(&bdpt_image(
                        &scene,
                        size,
                        depth,
                        8,
                        seed,
                        Strategies::Unweighted { s, t },
                    ))
                })
                .collect();
            if s == 1 {
                assert_pixels_agree(&format!("unweighted ({s}, {t})"), &runs, &weighted);
            }
            pairs.push((
                format!("({s}, {t}) of {n} vertices"),
                Estimate::window(&runs, &all),
                reference,
            ));
        }
        let pairs: Vec<_> = pairs.iter().map(|(n, a, b)| (n.as_str(), *a, *b)).collect();
        assert_agree("unweighted strategies, image total", &pairs);
    }
}

/// On the caustic box, BDPT renders the caustics `L S+ D E` — the spot light's among them,
/// which a path tracer cannot find — and agrees with the light tracer and SPPM on them.
#[test]
fn bdpt_caustics_agree_with_light_tracing_and_sppm() {
    let scene = scene("caustic-box.xml");
    let size = (64, 48);
    let all = vec![true; (size.0 * size.1) as usize];
    let layer = |estimator, iterations, photons, pattern: &str| {
        let setup = Setup {
            photons,
            ..Setup::new(estimator, iterations, size)
        };
        renders_with_layer(&scene, None, setup, SEEDS, pattern).1
    };
    let caustic = "L S+ D E";
    let bdpt = layer(Estimator::Bdpt, 8, 0, caustic);
    let lt = layer(Estimator::Light, 8, 0, caustic);
    let sppm = layer(Estimator::Sppm, 16, 20_000, caustic);
    // BDPT and the light tracer are both unbiased: pixel by pixel. SPPM's kernel moves light
    // within the image, not out of it: the total.
    assert_pixels_agree("bdpt vs lt caustics", &bdpt, &lt);
    let [b, l, s] = [&bdpt, &lt, &sppm].map(|r| Estimate::window(r, &all));
    assert!(b.mean > 10.0 * b.var.sqrt(), "no caustics: {b:?}");
    assert_agree(
        "caustic flux",
        &[("bdpt vs lt", b, l), ("bdpt vs sppm", b, s)],
    );
    // The spot light's caustics: BDPT has them, the path tracer none.
    let spot = "L_key_spot S+ D E";
    let b = Estimate::window(&layer(Estimator::Bdpt, 8, 0, spot), &all);
    let p = Estimate::window(&layer(Estimator::Path, 8, 0, spot), &all);
    eprintln!("spot caustics: bdpt {b:?}, pt {p:?}");
    assert!(
        b.mean > 10.0 * b.var.sqrt(),
        "bdpt has no spot caustic: {b:?}"
    );
    assert_eq!(p.mean, 0.0, "the path tracer found a delta light's caustic");
}

/// Identity retargets restrict which strategies build the paths they touch and renormalise
/// the weights over the rest: the image is unchanged in expectation, pixel by pixel. On the
/// caustic box, a light-side one on the spot's direct light on a floor patch the camera sees
/// directly; on the Cornell box, a light-side one on the light that reaches a floor patch after
/// one bounce (only light tracing may build those paths then) and an eye-side one on the back
/// wall.
/// (Patches seen only through a mirror or glass are left out: there a touched path can be built
/// by no allowed strategy, the transport the rules give up, `docs/bdpt.md`.)
#[test]
fn identity_retargets_leave_the_bdpt_image_unchanged_in_expectation() {
    let size = (24, 18);
    let setup = Setup::new(Estimator::Bdpt, 16, size);
    for (file, name, edit) in [
        (
            "caustic-box.xml",
            "light side",
            r#"{"type": "retarget", "region": "Q", "filter": "L_key_spot X_floor@Q",
                "transform": {"translate": [0, 0, 0]}}"#,
        ),
        (
            "cornell-box.xml",
            "light side, Cornell box floor",
            r#"{"type": "retarget", "region": "C", "filter": "L X D_floor@C",
                "transform": {"translate": [0, 0, 0]}}"#,
        ),
        (
            "cornell-box.xml",
            "eye side",
            r#"{"type": "retarget", "side": "eye", "mode": "all", "filter": "D_back_wall E",
                "anchor": [0, 0, -1], "transform": {"translate": [0, 0, 0]}}"#,
        ),
    ] {
        let scene = scene(file);
        let plain = renders(&scene, None, setup, SEEDS);
        let doc = format!(
            r#"{{"version": 1,
                "regions": {{"Q": {{"type": "sphere", "center": [0, 0, 0.7], "radius": 0.35}},
                            "C": {{"type": "sphere", "center": [0.1, -1, 0.4], "radius": 0.5}}}},
                "edits": [{edit}]}}"#
        );
        let edited = renders(&scene, Some(edits(&scene, &doc, 0.0)), setup, SEEDS);
        // The edit is applied: the renders are not the unedited ones.
        assert!(
            edited != plain,
            "{name}: the identity retarget touched nothing"
        );
        assert_pixels_agree(&format!("identity retarget, {name}"), &edited, &plain);
    }
}

/// The same seed gives the same image for any number of threads (the splats are added in
/// tile order).
#[test]
fn bdpt_is_bit_identical_for_any_thread_count() {
    let scene = scene("caustic-box.xml");
    let render = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| bdpt_image(&scene, (40, 30), 8, 2, 5, Strategies::All))
    };
    let (one, three) = (render(1), render(3));
    assert!(
        one.pixels
            .iter()
            .zip(&three.pixels)
            .all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits)),
        "BDPT depends on the thread count"
    );
}
