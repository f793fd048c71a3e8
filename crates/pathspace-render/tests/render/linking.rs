//! Light and shadow linking mean what Blender 4.5's Cycles makes them mean, in every
//! estimator: on a diffuse ball over a plane lit by a key and a fill point light
//! (`linking.xml`, built in Blender by `tools/blender/linking.py`), light linking the key away
//! from the ball and shadow linking the ball from the key change the ball and the floor in the
//! key's shadow by the ratios Cycles measured. The estimators are compared with each other by
//! per-seed ratios (edited / plain, same seeds), with tolerances from their spread; against
//! Blender within [`BLENDER_TOLERANCE`].

use crate::agree::{Estimate, Setup, assert_agree, edits, object_mask, renders, scene, window_sum};
use pathspace_edit::{EditDocument, FrameEdits};
use pathspace_math::Vec3;
use pathspace_math::luminance;
use pathspace_math::ray::spawn_ray_to;
use pathspace_render::{
    Estimator, PathSettings, PerspectiveCamera, RenderScene, Session, SessionSettings,
};
use std::path::Path;
use std::sync::Arc;

/// The key light's position (linking.xml).
const KEY: Vec3 = Vec3::new(0.0, 3.0, 0.0);

/// Relative allowance against Blender's figures: its ball is a 128 × 64 UV-sphere mesh with
/// smooth shading and its diffuse the Principled BSDF's (ours: an analytic sphere and a
/// Lambertian), which moved whole-image means by about 0.5% in the single-light comparison,
/// and its figures carry their own noise at 512 samples per pixel.
const BLENDER_TOLERANCE: f64 = 0.03;

/// Cycles' ratios (edited / plain) measured by `tools/blender/linking.py` (Blender 4.5.17,
/// 512 spp, seed 0; seed 1 agrees within 0.05%), over the same masks.
mod blender {
    /// Light link (key does not light the ball): the ball.
    pub const LIGHT_LINK_BALL: f64 = 0.3999;
    /// Light link: the floor in the key's shadow (it cannot see the ball's key-lit side).
    pub const LIGHT_LINK_SHADOW: f64 = 1.0000;
    /// Shadow link (the ball casts no key shadow): the ball, a little brighter for the
    /// brighter floor under it.
    pub const SHADOW_LINK_BALL: f64 = 1.0112;
    /// Shadow link: the floor in the key's shadow of the ball.
    pub const SHADOW_LINK_SHADOW: f64 = 4.2573;
}

const SIZE: (u32, u32) = (128, 96);
const SEEDS: std::ops::Range<u64> = 0..6;

/// Floor pixels in the key light's shadow of the ball.
fn key_shadow(scene: &RenderScene) -> Vec<bool> {
    object_mask(scene, SIZE, Some("floor"), &|p| {
        scene.occluded(&spawn_ray_to(p, Vec3::Y, KEY))
    })
}

/// Per-estimator estimates of the ratio edited / plain over `mask`, per seed.
fn ratios(doc: &str, mask: &[bool]) -> Vec<(Estimator, Estimate)> {
    let scene = scene("linking.xml");
    let linked = edits(&scene, doc, 0.0);
    [
        (Estimator::Path, 16),
        (Estimator::Light, 16),
        (Estimator::Sppm, 16),
    ]
    .into_iter()
    .map(|(estimator, iterations)| {
        let setup = Setup::new(estimator, iterations, SIZE);
        let plain = renders(&scene, None, setup, SEEDS);
        let edited = renders(&scene, Some(linked.clone()), setup, SEEDS);
        let est = Estimate::of(
            (plain.iter().zip(&edited)).map(|(p, e)| window_sum(e, mask) / window_sum(p, mask)),
        );
        (estimator, est)
    })
    .collect()
}

/// The estimators agree with each other (within their noise) and with Blender.
fn check(label: &str, r: &[(Estimator, Estimate)], blender: f64) {
    let pairs: Vec<(String, Estimate, Estimate)> = r[1..]
        .iter()
        .map(|(e, est)| (format!("pt vs {e:?}"), r[0].1, *est))
        .collect();
    let pairs: Vec<(&str, Estimate, Estimate)> =
        pairs.iter().map(|(n, a, b)| (n.as_str(), *a, *b)).collect();
    assert_agree(label, &pairs);
    for (e, est) in r {
        eprintln!("{label}: {e:?} {:.4}, Blender {blender:.4}", est.mean);
        assert!(
            (est.mean / blender - 1.0).abs() < BLENDER_TOLERANCE,
            "{label}: {e:?} gives {:.4}, Blender {blender:.4}",
            est.mean
        );
    }
}

#[test]
fn light_linking_removes_the_lights_direct_light_on_the_object_in_every_estimator() {
    let scene = scene("linking.xml");
    let ball = object_mask(&scene, SIZE, Some("ball"), &|_| true);
    let shadow = key_shadow(&scene);
    let doc =
        r#"{"version": 1, "edits": [{"type": "light_link", "light": "key", "object": "ball"}]}"#;
    check(
        "light link, ball",
        &ratios(doc, &ball),
        blender::LIGHT_LINK_BALL,
    );
    check(
        "light link, key shadow",
        &ratios(doc, &shadow),
        blender::LIGHT_LINK_SHADOW,
    );
}

#[test]
fn shadow_linking_lets_the_light_through_the_object_in_every_estimator() {
    let scene = scene("linking.xml");
    let ball = object_mask(&scene, SIZE, Some("ball"), &|_| true);
    let shadow = key_shadow(&scene);
    assert!(shadow.iter().filter(|m| **m).count() > 50);
    let doc =
        r#"{"version": 1, "edits": [{"type": "shadow_link", "light": "key", "object": "ball"}]}"#;
    check(
        "shadow link, ball",
        &ratios(doc, &ball),
        blender::SHADOW_LINK_BALL,
    );
    check(
        "shadow link, key shadow",
        &ratios(doc, &shadow),
        blender::SHADOW_LINK_SHADOW,
    );
}

/// Blender 4.5 (Cycles, 512 spp, `tools/blender/shadowlink.py`, linear EXR, "Standard" view)
/// on the same sphere-over-plane scene: mean luminance of the floor within 1 m of the point
/// under the sphere, without and with shadow linking (the sphere excluded as a blocker of the
/// light). Run the script and set PATHSPACE_BLENDER_DIR to its output folder to recompute.
const BLENDER_FLOOR: (f64, f64) = (BLENDER_PLAIN, BLENDER_LINKED);
const BLENDER_PLAIN: f64 = 0.518751;
const BLENDER_LINKED: f64 = 1.332414;

/// The shadow-linking preset ("the ball casts no shadow from the key light") against Blender's
/// shadow linking: the ratio of the floor's mean brightness under the sphere with and without
/// it agrees within a few percent. (Measured: ours 0.400, Blender's 0.389. Blender's sphere
/// is a 128 × 64 UV-sphere mesh and its diffuse the Principled BSDF's; the whole images' mean
/// luminance agrees within 0.5%.)
#[test]
fn the_shadow_linking_preset_matches_blender() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/render/shadow-link.xml");
    let scene = Arc::new(RenderScene::new(
        pathspace_scene::io::load_mitsuba(&path, &[]).unwrap(),
    ));
    let (w, h) = (128u32, 96u32);
    let camera = PerspectiveCamera::new(&scene.scene.camera, w, h, 0.0);
    let floor = scene.scene.find_object("floor").unwrap();
    // Pixels whose centre sees the floor within 1 m of the point under the sphere.
    let mask: Vec<usize> = (0..(w * h) as usize)
        .filter(|&i| {
            let raster =
                pathspace_math::Vec2::new((i as u32 % w) as f32 + 0.5, (i as u32 / w) as f32 + 0.5);
            scene
                .intersect(&camera.generate_ray(raster))
                .is_some_and(|si| {
                    si.object == floor && Vec3::new(si.p.x, 0.0, si.p.z).length() < 1.0
                })
        })
        .collect();
    assert!(mask.len() > 300, "{} floor pixels", mask.len());
    let mean = |img: &pathspace_render::RgbImage| {
        mask.iter()
            .map(|&i| luminance(img.pixels[i]) as f64)
            .sum::<f64>()
            / mask.len() as f64
    };
    let (names, lights) = (
        pathspace_scene::scene_names(&scene.scene, &[]),
        pathspace_scene::light_objects(&scene.scene),
    );
    let doc = EditDocument::parse(
        r#"{"version": 1, "edits": [{"type": "shadow_link", "light": "key", "object": "ball"}]}"#,
        &names,
        &lights,
    )
    .unwrap();
    let origin = |n: &str| scene.scene.object_center(scene.scene.find_object(n)?);
    let edits = Arc::new(FrameEdits::compile(&doc, 0.0, &origin).unwrap());
    let render = |e: Option<Arc<FrameEdits>>| {
        let settings = SessionSettings {
            path: PathSettings::from_mitsuba(9, 5),
            ..SessionSettings::new(Estimator::Path)
        };
        let mut s = Session::new(scene.clone(), camera.clone(), None, settings);
        s.set_edits(e).unwrap();
        for _ in 0..128 {
            assert!(s.iterate());
        }
        s.image()
    };
    let ours = (mean(&render(None)), mean(&render(Some(edits))));
    let blender = match std::env::var_os("PATHSPACE_BLENDER_DIR") {
        Some(dir) => {
            let read =
                |n: &str| pathspace_render::read_exr(&Path::new(&dir).join(n), None).unwrap();
            let b = (
                mean(&read("blender-plain.exr")),
                mean(&read("blender-linked.exr")),
            );
            eprintln!("Blender: plain {:.6}, linked {:.6}", b.0, b.1);
            b
        }
        None => BLENDER_FLOOR,
    };
    let (r_ours, r_blender) = (ours.0 / ours.1, blender.0 / blender.1);
    eprintln!(
        "floor under the sphere: ours {:.4} / {:.4} = {r_ours:.4}; Blender {:.4} / {:.4} = {r_blender:.4}",
        ours.0, ours.1, blender.0, blender.1
    );
    assert!(ours.1 > 1.5 * ours.0, "the preset did not light the shadow");
    assert!(
        (r_ours / r_blender - 1.0).abs() < 0.04,
        "ratio {r_ours:.4} vs Blender's {r_blender:.4}"
    );
}
