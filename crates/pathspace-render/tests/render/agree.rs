//! One place for the statistics of "estimator A and estimator B agree": independent renders
//! (one per seed) of each, reduced to per-pixel or per-window values, compared with Welch's
//! t-test, the threshold Šidák-corrected for the number of comparisons made at a family-wise
//! error rate of [`ALPHA`]. Tolerances come from the renders' own spread across seeds, never
//! from a fixed percentage; where an estimator is biased by construction (SPPM's kernel), the
//! test says how its windows are chosen so that the bias vanishes.

use pathspace_edit::FrameEdits;
use pathspace_math::{Vec2, luminance};
use pathspace_render::{
    Estimator, Layers, PathSettings, PerspectiveCamera, RenderScene, RgbImage, Session,
    SessionSettings,
};
use statrs::distribution::{ContinuousCDF, StudentsT};
use std::sync::Arc;

/// Family-wise probability that a correct estimator pair fails a test.
pub const ALPHA: f64 = 1e-4;

/// What one render of a comparison is made with.
#[derive(Clone, Copy)]
pub struct Setup {
    /// The estimator.
    pub estimator: Estimator,
    /// Iterations per seed.
    pub iterations: u32,
    /// Photons (or light paths) per iteration (0 = one per pixel).
    pub photons: u64,
    /// Image size.
    pub size: (u32, u32),
    /// Mitsuba max_depth.
    pub max_depth: i32,
    /// SPPM's initial radius (`None`: two pixel footprints).
    pub radius: Option<f32>,
    /// Path tracing with proxies: shadow rays pick a representation at random.
    pub random_proxy_shadows: bool,
    /// SPPM: next-event estimation of direct light in the eye pass.
    pub nee: bool,
}

impl Setup {
    /// `estimator` for `iterations` iterations of a `w` × `h` image, depth 12, 20k photons.
    pub fn new(estimator: Estimator, iterations: u32, (w, h): (u32, u32)) -> Self {
        Self {
            estimator,
            iterations,
            photons: 20_000,
            size: (w, h),
            max_depth: 12,
            radius: None,
            random_proxy_shadows: false,
            nee: false,
        }
    }
}

/// Luminance images of `seeds` independent renders: the beauty, and with `layer` (a path
/// expression) that layer.
pub fn renders_with_layer(
    scene: &Arc<RenderScene>,
    edits: Option<Arc<FrameEdits>>,
    setup: Setup,
    seeds: std::ops::Range<u64>,
    layer: &str,
) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let (beauty, mut layers) = renders_with_layers(scene, edits, setup, seeds, &[layer]);
    (beauty, layers.remove(0))
}

/// Luminance images of `seeds` independent renders: the beauty, and per expression of
/// `layers` that layer's runs (`[layer][seed][pixel]`).
pub fn renders_with_layers(
    scene: &Arc<RenderScene>,
    edits: Option<Arc<FrameEdits>>,
    setup: Setup,
    seeds: std::ops::Range<u64>,
    layers: &[&str],
) -> (Vec<Vec<f64>>, Vec<Vec<Vec<f64>>>) {
    let names = pathspace_scene::scene_names(&scene.scene, &[]);
    let patterns = layers
        .iter()
        .map(|l| pathspace_paths::parse(l, &names).unwrap())
        .collect();
    let labels = (0..layers.len()).map(|i| format!("layer{i}")).collect();
    let layer_set = Arc::new(Layers::new(labels, patterns).unwrap());
    let lum =
        |img: &RgbImage| -> Vec<f64> { img.pixels.iter().map(|p| luminance(*p) as f64).collect() };
    let mut per_layer = vec![Vec::new(); layers.len()];
    let beauty = seeds
        .map(|seed| {
            let s = session(scene, edits.clone(), setup, seed, Some(layer_set.clone()));
            let (beauty, images) = s.images();
            for (runs, (_, img)) in per_layer.iter_mut().zip(&images) {
                runs.push(lum(img));
            }
            lum(&beauty)
        })
        .collect();
    (beauty, per_layer)
}

/// Luminance images of `seeds` independent renders.
pub fn renders(
    scene: &Arc<RenderScene>,
    edits: Option<Arc<FrameEdits>>,
    setup: Setup,
    seeds: std::ops::Range<u64>,
) -> Vec<Vec<f64>> {
    seeds
        .map(|seed| {
            let img = render(scene, edits.clone(), setup, seed);
            img.pixels.iter().map(|p| luminance(*p) as f64).collect()
        })
        .collect()
}

/// One render.
pub fn render(
    scene: &Arc<RenderScene>,
    edits: Option<Arc<FrameEdits>>,
    setup: Setup,
    seed: u64,
) -> RgbImage {
    session(scene, edits, setup, seed, None).image()
}

/// A session of `setup` at `seed`, run for its iterations.
fn session(
    scene: &Arc<RenderScene>,
    edits: Option<Arc<FrameEdits>>,
    setup: Setup,
    seed: u64,
    layers: Option<Arc<Layers>>,
) -> Session {
    let camera = PerspectiveCamera::new(&scene.scene.camera, setup.size.0, setup.size.1, 0.0);
    let settings = SessionSettings {
        path: PathSettings::from_mitsuba(setup.max_depth, 5),
        seed,
        photons: setup.photons,
        radius: setup.radius,
        records: 0,
        random_proxy_shadows: setup.random_proxy_shadows,
        direct_nee: setup.nee,
        ..SessionSettings::new(setup.estimator)
    };
    let mut s = Session::new(scene.clone(), camera, layers, settings);
    s.set_edits(edits).unwrap();
    for _ in 0..setup.iterations {
        assert!(s.iterate());
    }
    s
}

/// A value estimated by independent runs: mean, variance of the mean, degrees of freedom.
#[derive(Clone, Copy, Debug)]
pub struct Estimate {
    /// Sample mean.
    pub mean: f64,
    /// Variance of the mean (sample variance / n).
    pub var: f64,
    /// Runs − 1.
    pub dof: f64,
}

impl Estimate {
    /// From the runs' values.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let v: Vec<f64> = values.into_iter().collect();
        let n = v.len() as f64;
        assert!(n >= 2.0, "a variance needs two runs");
        let mean = v.iter().sum::<f64>() / n;
        let s2 = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        Self {
            mean,
            var: s2 / n,
            dof: n - 1.0,
        }
    }

    /// The estimate of a window: the sum of each run's pixels where `mask` holds.
    pub fn window(runs: &[Vec<f64>], mask: &[bool]) -> Self {
        Self::of(runs.iter().map(|r| window_sum(r, mask)))
    }

    /// The difference of two runs' estimates paired by seed (edited minus unedited with the
    /// same seeds), so that what an edit leaves alone cancels.
    pub fn paired(a: &[Vec<f64>], b: &[Vec<f64>], mask: &[bool]) -> Self {
        Self::of(
            a.iter()
                .zip(b)
                .map(|(x, y)| window_sum(x, mask) - window_sum(y, mask)),
        )
    }
}

/// The sum of `image` where `mask` holds.
pub fn window_sum(image: &[f64], mask: &[bool]) -> f64 {
    image
        .iter()
        .zip(mask)
        .filter(|(_, m)| **m)
        .map(|(v, _)| v)
        .sum()
}

/// Welch's t statistic of `a − b` and its Welch–Satterthwaite degrees of freedom.
pub fn welch(a: Estimate, b: Estimate) -> (f64, f64) {
    let var = a.var + b.var;
    if var == 0.0 {
        let t = if a.mean == b.mean { 0.0 } else { f64::INFINITY };
        return (t, 1.0);
    }
    let dof = var * var / (a.var * a.var / a.dof.max(1.0) + b.var * b.var / b.dof.max(1.0));
    ((a.mean - b.mean) / var.sqrt(), dof.max(1.0))
}

/// Two-sided threshold on |t| for one of `m` comparisons at family-wise error [`ALPHA`]
/// (Šidák: each at 1 − (1 − α)^(1/m)).
pub fn threshold(dof: f64, m: usize) -> f64 {
    threshold_at(ALPHA, dof, m)
}

/// [`threshold`] at family-wise error `alpha`.
pub fn threshold_at(alpha: f64, dof: f64, m: usize) -> f64 {
    let per = 1.0 - (1.0 - alpha).powf(1.0 / m.max(1) as f64);
    StudentsT::new(0.0, 1.0, dof)
        .expect("valid degrees of freedom")
        .inverse_cdf(1.0 - per / 2.0)
}

/// Assert that each named pair of estimates agrees, the threshold corrected for all of them.
pub fn assert_agree(label: &str, pairs: &[(&str, Estimate, Estimate)]) {
    for (name, a, b) in pairs {
        let (t, dof) = welch(*a, *b);
        let limit = threshold(dof, pairs.len());
        eprintln!(
            "{label} {name}: {:.4} ± {:.4} vs {:.4} ± {:.4}: t = {t:.2} (limit {limit:.2}, ν {dof:.1})",
            a.mean,
            a.var.sqrt(),
            b.mean,
            b.var.sqrt(),
        );
        assert!(
            t.abs() <= limit,
            "{label} {name}: {} vs {} (t = {t:.2} > {limit:.2})",
            a.mean,
            b.mean
        );
    }
}

/// Assert that two sets of renders agree pixel by pixel (each pixel a comparison, at half the
/// family-wise error) and on the whole image (the other half).
pub fn assert_pixels_agree(label: &str, a: &[Vec<f64>], b: &[Vec<f64>]) {
    let n = a[0].len();
    let mut worst = (0.0f64, 0usize, 0.0f64);
    for i in 0..n {
        let (ea, eb) = (
            Estimate::of(a.iter().map(|r| r[i])),
            Estimate::of(b.iter().map(|r| r[i])),
        );
        let (t, dof) = welch(ea, eb);
        let limit = threshold_at(ALPHA / 2.0, dof, n);
        if t.abs() / limit > worst.0 {
            worst = (t.abs() / limit, i, t);
        }
    }
    let all = vec![true; n];
    let (wa, wb) = (Estimate::window(a, &all), Estimate::window(b, &all));
    let (t, dof) = welch(wa, wb);
    let limit = threshold_at(ALPHA / 2.0, dof, 1);
    eprintln!(
        "{label}: worst pixel {} at t = {:.2} ({:.2} of its limit); image {:.3} vs {:.3}, t = {t:.2} (limit {limit:.2})",
        worst.1, worst.2, worst.0, wa.mean, wb.mean
    );
    assert!(
        worst.0 <= 1.0,
        "{label}: pixel {} differs (t = {:.2})",
        worst.1,
        worst.2
    );
    assert!(
        t.abs() <= limit,
        "{label}: image {} vs {} (t = {t:.2})",
        wa.mean,
        wb.mean
    );
}

/// Pixels all of whose nine points (centre, edge midpoints, corners) see `object` directly at
/// a point where `within` holds (`None`: see nothing), so that a mask holds no edge pixel.
pub fn object_mask(
    scene: &RenderScene,
    size: (u32, u32),
    object: Option<&str>,
    within: &dyn Fn(pathspace_math::Vec3) -> bool,
) -> Vec<bool> {
    let id = object.map(|o| scene.scene.find_object(o).expect("object exists"));
    mask(scene, size, &|hit| match (hit, id) {
        (Some((o, p)), Some(id)) => o == id && within(p),
        (None, None) => true,
        _ => false,
    })
}

/// Pixels all of whose nine points see what `sees` accepts: the object and point hit, or
/// `None` where the ray leaves the scene.
pub fn mask(
    scene: &RenderScene,
    (w, h): (u32, u32),
    sees: &dyn Fn(Option<(pathspace_scene::ObjectId, pathspace_math::Vec3)>) -> bool,
) -> Vec<bool> {
    let camera = PerspectiveCamera::new(&scene.scene.camera, w, h, 0.0);
    (0..w * h)
        .map(|i| {
            let c = Vec2::new((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
            (0..9).all(|k| {
                let d = Vec2::new((k % 3) as f32 - 1.0, (k / 3) as f32 - 1.0) * 0.5;
                let hit = scene.intersect(&camera.generate_ray(c + d));
                sees(hit.map(|si| (si.object, si.p)))
            })
        })
        .collect()
}

/// Compile an edit document (JSON text) for `scene` at `time`.
pub fn edits(scene: &RenderScene, text: &str, time: f32) -> Arc<FrameEdits> {
    let (names, lights) = (
        pathspace_scene::scene_names(&scene.scene, &[]),
        pathspace_scene::light_objects(&scene.scene),
    );
    let doc = pathspace_edit::EditDocument::parse(text, &names, &lights).unwrap();
    let origin = |n: &str| scene.scene.object_center(scene.scene.find_object(n)?);
    Arc::new(FrameEdits::compile(&doc, time, &origin).unwrap())
}

/// A scene from a file beside the tests or in the repository's `scenes/`.
pub fn scene(path: &str) -> Arc<RenderScene> {
    scene_at(path, 0.0)
}

/// A scene as [`scene`] gives it, posed at `time` seconds (an animated glTF file moves).
pub fn scene_at(path: &str, time: f32) -> Arc<RenderScene> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = [
        root.join("tests/render").join(path),
        root.join("../../scenes").join(path),
    ]
    .into_iter()
    .find(|p| p.exists())
    .unwrap_or_else(|| panic!("no scene {path}"));
    let loaded = pathspace_scene::io::load_scene(&file, &[], &Default::default()).unwrap();
    Arc::new(RenderScene::new(loaded.scene_at(time).unwrap()))
}
