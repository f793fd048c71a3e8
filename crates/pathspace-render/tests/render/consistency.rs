//! Consistency of edits across estimators (paper §5.1.1): `--integrator pt` (the path tracer,
//! with the paths a light-side retarget moves left to a light tracer beside it) and SPPM (the
//! retarget applied in the photon pass) render the same edited caustic box.
//!
//! What is compared is the edit's effect: edited minus unedited image, each estimator with
//! one seed for both renders, so that the paths the edit leaves alone cancel. (The unedited
//! images differ on their own: a path tracer cannot find the spot light's caustics, `L S+ D E`
//! through a point light, which SPPM renders; that is the estimators' coverage, not the edit.)
//! The edit moves the spot's direct light from a floor patch Q by d, to a patch the camera
//! sees directly, away from the mirror and the glass (paths that see moved light through a
//! specular vertex, `… X_floor S E`, are out of reach of a light tracer, so the path tracer
//! cannot show them; SPPM can).
//!
//! Compared per window — around Q (the light that left), around Q + d (where it arrived), the
//! whole image (every secondary change included) — with the noise of each estimator measured
//! from two seeds, plus a stated allowance for SPPM's kernel bias at the patch edges.

use pathspace_edit::{EditDocument, FrameEdits};
use pathspace_math::{Vec3, luminance};
use pathspace_render::{
    Estimator, PathSettings, PerspectiveCamera, RenderScene, RgbImage, Session, SessionSettings,
};
use std::path::Path;
use std::sync::Arc;

const W: u32 = 96;
const H: u32 = 72;
const Q: Vec3 = Vec3::new(0.0, 0.0, 0.7);
const R: f32 = 0.25;
const D: Vec3 = Vec3::new(0.6, 0.0, 0.5);

fn scene() -> Arc<RenderScene> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/caustic-box.xml");
    Arc::new(RenderScene::new(
        pathspace_scene::io::load_mitsuba(&path, &[]).unwrap(),
    ))
}

fn edits(scene: &RenderScene) -> Arc<FrameEdits> {
    let text = format!(
        r#"{{"version": 1,
            "regions": {{"Q": {{"type": "sphere", "center": [{}, {}, {}], "radius": {R}}}}},
            "edits": [{{"type": "retarget", "name": "move", "region": "Q",
                        "filter": "L_key_spot X_floor@Q",
                        "transform": {{"translate": [{}, {}, {}]}}}}]}}"#,
        Q.x, Q.y, Q.z, D.x, D.y, D.z
    );
    let (names, lights) = (
        pathspace_scene::scene_names(&scene.scene, &[]),
        pathspace_scene::light_objects(&scene.scene),
    );
    let doc = EditDocument::parse(&text, &names, &lights).unwrap();
    Arc::new(FrameEdits::compile(&doc, 0.0, &|_| None).unwrap())
}

/// Edited minus unedited luminance, per pixel.
fn effect(
    scene: &Arc<RenderScene>,
    edits: &Arc<FrameEdits>,
    estimator: Estimator,
    seed: u64,
    iterations: u32,
) -> Vec<f64> {
    let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
    let settings = SessionSettings {
        path: PathSettings::from_mitsuba(12, 5),
        seed,
        photons: 40_000,
        records: 0,
        ..SessionSettings::new(estimator)
    };
    let render = |e: Option<Arc<FrameEdits>>| -> RgbImage {
        let mut s = Session::new(scene.clone(), camera.clone(), None, settings);
        s.set_edits(e).unwrap();
        for _ in 0..iterations {
            assert!(s.iterate());
        }
        s.image()
    };
    let (a, b) = (render(Some(edits.clone())), render(None));
    (a.pixels.iter().zip(&b.pixels))
        .map(|(x, y)| luminance(*x) as f64 - luminance(*y) as f64)
        .collect()
}

/// Sum of `img` over pixels within `r` pixels of where `p` projects (or everywhere).
fn window(img: &[f64], camera: &PerspectiveCamera, p: Option<Vec3>, r: f32) -> f64 {
    let c = p.map(|p| camera.connect(p).unwrap().raster);
    let mut sum = 0.0;
    for (i, v) in img.iter().enumerate() {
        let px =
            pathspace_math::Vec2::new((i as u32 % W) as f32 + 0.5, (i as u32 / W) as f32 + 0.5);
        if c.is_none_or(|c| (px - c).length() <= r) {
            sum += v;
        }
    }
    sum
}

#[test]
fn path_tracing_and_sppm_agree_on_a_retargeted_image() {
    let scene = scene();
    let edits = edits(&scene);
    let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
    let runs = |estimator, iterations| {
        [1u64, 2].map(|seed| effect(&scene, &edits, estimator, seed, iterations))
    };
    let pt = runs(Estimator::Path, 48);
    let sppm = runs(Estimator::Sppm, 48);
    // Windows: source and target patches (their projected radius plus SPPM's blur) and the
    // whole image.
    let radius = |p: Vec3| {
        let c = camera.connect(p).unwrap().raster;
        let e = camera.connect(p + Vec3::new(R, 0.0, 0.0)).unwrap().raster;
        (e - c).length() + 3.0
    };
    let windows = [
        ("source", Some(Q), radius(Q)),
        ("target", Some(Q + D), radius(Q + D)),
        ("image", None, 0.0),
    ];
    for (name, p, r) in windows {
        let [a0, a1] = pt.each_ref().map(|i| window(i, &camera, p, r));
        let [b0, b1] = sppm.each_ref().map(|i| window(i, &camera, p, r));
        let (a, b) = ((a0 + a1) / 2.0, (b0 + b1) / 2.0);
        // Standard error of a mean of two: |x0 − x1| / 2.
        let sigma = ((a0 - a1).powi(2) / 4.0 + (b0 - b1).powi(2) / 4.0).sqrt();
        let bias = 0.05 * a.abs().max(b.abs());
        eprintln!(
            "{name}: pt {a:.3} ({a0:.3}, {a1:.3}), sppm {b:.3} ({b0:.3}, {b1:.3}), σ {sigma:.3}, allowance {bias:.3}"
        );
        assert!(
            (a - b).abs() <= 4.0 * sigma + bias,
            "{name}: the estimators disagree about the edit: pt {a:.3}, sppm {b:.3}"
        );
    }
    // The edit did something: light left the source and arrived at the target.
    let [s, t] = [Q, Q + D].map(|p| window(&pt[0], &camera, Some(p), radius(p)));
    assert!(s < 0.0 && t > 0.0, "source {s}, target {t}");
}

/// Reflection editing (eye side, `X S^R_mirror E`): an identity edit changes nothing; a
/// translation changes only what the mirror shows, identically placed pixels elsewhere stay
/// bit-identical; and the path tracer and SPPM agree on the new reflection.
#[test]
fn eye_side_retargets_edit_the_reflection_alike_in_path_tracing_and_sppm() {
    let scene = scene();
    let (names, lights) = (
        pathspace_scene::scene_names(&scene.scene, &[]),
        pathspace_scene::light_objects(&scene.scene),
    );
    // The mirror shows part of the back wall; moved by s · (2.4, 2, 0.8) it shows the ceiling
    // around the fill light.
    let reflection = |s: f32| {
        let text = format!(
            r#"{{"version": 1, "edits": [{{"type": "retarget", "name": "mirror", "side": "eye",
                 "mode": "all", "filter": "X S^R_mirror E", "anchor": [0, 0, 0],
                 "transform": {{"translate": [{}, {}, {}]}}}}]}}"#,
            2.4 * s,
            2.0 * s,
            0.8 * s
        );
        let doc = EditDocument::parse(&text, &names, &lights).unwrap();
        Arc::new(FrameEdits::compile(&doc, 0.0, &|_| None).unwrap())
    };
    let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
    let mirror = scene.scene.find_object("mirror").unwrap();
    // Pixels whose centre sees the mirror, and pixels whose whole footprint misses it.
    let sees = |x: f32, y: f32| {
        let ray = camera.generate_ray(pathspace_math::Vec2::new(x, y));
        scene.intersect(&ray).is_some_and(|si| si.object == mirror)
    };
    let (mut inside, mut outside) = (vec![], vec![]);
    for i in 0..(W * H) as usize {
        let (x, y) = ((i as u32 % W) as f32, (i as u32 / W) as f32);
        let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)];
        match corners.map(|(u, v)| sees(x + u, y + v)) {
            [true, true, true, true] => inside.push(i),
            c if c.iter().all(|s| !s) => outside.push(i),
            _ => {}
        }
    }
    assert!(inside.len() > 100, "{} mirror pixels", inside.len());
    let mut effects = vec![];
    for estimator in [Estimator::Path, Estimator::Sppm] {
        let settings = |seed| SessionSettings {
            path: PathSettings::from_mitsuba(12, 5),
            seed,
            photons: 40_000,
            records: 0,
            ..SessionSettings::new(estimator)
        };
        let render = |e: Option<Arc<FrameEdits>>, seed| {
            let mut s = Session::new(scene.clone(), camera.clone(), None, settings(seed));
            s.set_edits(e).unwrap();
            for _ in 0..32 {
                assert!(s.iterate());
            }
            s.image()
        };
        let plain = render(None, 1);
        assert!(
            render(Some(reflection(0.0)), 1) == plain,
            "{estimator:?}: an identity reflection edit changed the image"
        );
        let moved = render(Some(reflection(1.0)), 1);
        for &i in &outside {
            assert_eq!(
                moved.pixels[i], plain.pixels[i],
                "{estimator:?}: pixel {i} changed"
            );
        }
        let changed = inside
            .iter()
            .filter(|&&i| moved.pixels[i] != plain.pixels[i])
            .count();
        assert!(
            changed > inside.len() * 9 / 10,
            "{changed} of {} changed",
            inside.len()
        );
        // The mirror's mean luminance change, for two seeds.
        let mean = |a: &RgbImage, b: &RgbImage| {
            inside
                .iter()
                .map(|&i| luminance(a.pixels[i]) as f64 - luminance(b.pixels[i]) as f64)
                .sum::<f64>()
                / inside.len() as f64
        };
        let second = mean(&render(Some(reflection(1.0)), 2), &render(None, 2));
        effects.push([mean(&moved, &plain), second]);
    }
    let [[a0, a1], [b0, b1]] = [effects[0], effects[1]];
    let (a, b) = ((a0 + a1) / 2.0, (b0 + b1) / 2.0);
    let sigma = ((a0 - a1).powi(2) / 4.0 + (b0 - b1).powi(2) / 4.0).sqrt();
    let bias = 0.05 * a.abs().max(b.abs());
    eprintln!("mirror: pt {a:.4} ({a0:.4}, {a1:.4}), sppm {b:.4} ({b0:.4}, {b1:.4}), σ {sigma:.4}");
    assert!(
        a.abs() > 4.0 * sigma,
        "the edit did not change the reflection"
    );
    assert!(
        (a - b).abs() <= 4.0 * sigma + bias,
        "the estimators disagree about the reflection: pt {a:.4}, sppm {b:.4}"
    );
}
