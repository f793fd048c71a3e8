//! Light and shadow linking mean what Blender 4.5's Cycles makes them mean, in every
//! estimator: on a diffuse ball over a plane lit by a key and a fill point light
//! (`linking.xml`, built in Blender by `tools/blender/linking.py`), light linking the key away
//! from the ball and shadow linking the ball from the key change the ball and the floor in the
//! key's shadow by the ratios Cycles measured. The estimators are compared with each other by
//! per-seed ratios (edited / plain, same seeds), with tolerances from their spread; against
//! Blender within [`BLENDER_TOLERANCE`].

use crate::agree::{Estimate, Setup, assert_agree, edits, object_mask, renders, scene, window_sum};
use pathspace_math::Vec3;
use pathspace_math::ray::spawn_ray_to;
use pathspace_render::{Estimator, RenderScene};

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
