//! The `envmap` light: a constant-valued map renders as `constant`, and every estimator agrees
//! under a sun-like map (the Mitsuba references are in `reference.rs`).

use crate::agree::{
    Estimate, Setup, assert_agree, assert_pixels_agree, object_mask, renders, scene,
};
use pathspace_math::{Rgb, Transform};
use pathspace_render::{Estimator, RenderScene};
use pathspace_scene::{Bitmap, LightKind};
use std::sync::Arc;

/// `environment.xml` with its constant sky replaced by an 8 × 5 map of the same radiance,
/// rotated (a constant map looks the same whichever way it faces).
fn constant_envmap_scene() -> Arc<RenderScene> {
    let mut s = (*scene("environment.xml").scene).clone();
    s.set_environment(LightKind::EnvMap {
        map: Arc::new(Bitmap {
            width: 8,
            height: 5,
            texels: vec![Rgb::splat(0.4); 40],
        }),
        scale: 2.0,
        to_world: Transform::rotate(pathspace_math::Vec3::new(1.0, 2.0, 0.5), 33.0).unwrap(),
    });
    Arc::new(RenderScene::new(s))
}

#[test]
fn a_constant_valued_envmap_renders_as_the_constant_environment() {
    let constant = scene("environment.xml");
    let envmap = constant_envmap_scene();
    assert_eq!(envmap.scene.lights.len(), constant.scene.lights.len());
    let size = (48, 36);
    let background = object_mask(&constant, size, None, &|_| true);
    for estimator in [Estimator::Path, Estimator::Sppm] {
        let setup = Setup::new(estimator, 4, size);
        let a = renders(&constant, None, setup, 0..8);
        let b = renders(&envmap, None, setup, 100..108);
        // Escaped camera rays see the radiance exactly.
        for (v, _) in b[0].iter().zip(&background).filter(|(_, m)| **m) {
            assert!(
                (v - 0.8).abs() < 1e-5,
                "{estimator:?}: background {v}, expected 0.8"
            );
        }
        let label = format!("{estimator:?}, constant envmap");
        if estimator == Estimator::Path {
            assert_pixels_agree(&label, &b, &a);
        } else {
            // SPPM's kernel blurs within surfaces: compare whole objects (see walk.rs).
            let (ball, ground) = (
                object_mask(&constant, size, Some("ball"), &|_| true),
                object_mask(&constant, size, Some("ground"), &|_| true),
            );
            assert_agree(
                &label,
                &[
                    (
                        "ball",
                        Estimate::window(&b, &ball),
                        Estimate::window(&a, &ball),
                    ),
                    (
                        "ground",
                        Estimate::window(&b, &ground),
                        Estimate::window(&a, &ground),
                    ),
                ],
            );
        }
    }
}

/// Path tracing, light tracing, SPPM and BDPT agree on the ball and the ground under a small
/// bright sun (the light tracer cannot see the sky itself, so only lit surfaces are compared).
#[test]
fn estimators_agree_under_a_sun_like_envmap() {
    let scene = scene("issue16/envmap-sun.xml");
    let size = (32, 24);
    let ball = object_mask(&scene, size, Some("ball"), &|_| true);
    let ground = object_mask(&scene, size, Some("ground"), &|_| true);
    let setup = |e, n| Setup {
        max_depth: 6,
        ..Setup::new(e, n, size)
    };
    let pt = renders(&scene, None, setup(Estimator::Path, 16), 0..8);
    let mut pairs = vec![];
    for (name, estimator, n) in [
        ("lt", Estimator::Light, 32),
        ("sppm", Estimator::Sppm, 16),
        ("bdpt", Estimator::Bdpt, 8),
    ] {
        let other = renders(&scene, None, setup(estimator, n), 0..8);
        for (region, mask) in [("ball", &ball), ("ground", &ground)] {
            pairs.push((
                format!("{name} {region}"),
                Estimate::window(&pt, mask),
                Estimate::window(&other, mask),
            ));
        }
    }
    let pairs: Vec<_> = pairs.iter().map(|(n, a, b)| (n.as_str(), *a, *b)).collect();
    assert_agree("sun envmap, pt vs", &pairs);
}
