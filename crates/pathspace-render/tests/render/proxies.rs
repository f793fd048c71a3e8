//! Path-proxy linking (paper §5.2, DESIGN.md "Proxy link"): an identity proxy — the object's
//! own placement — must leave every estimator's image unchanged in expectation, whatever its
//! filter: each path picks the original or the proxy uniformly, is weighted by 2, and counts
//! only with the representation its class owns. Checked per pixel and on the whole image with
//! the shared statistics (`agree.rs`: Welch t-tests over 8 seeds, Šidák-corrected). The
//! estimators' agreement on moved proxies is part of the consistency suite.

use crate::agree::{
    Estimate, Setup, assert_agree, assert_pixels_agree, edits, object_mask, renders, scene,
};
use pathspace_math::{Vec2, Vec3};
use pathspace_render::{Estimator, PerspectiveCamera, RenderScene};
use std::sync::Arc;

const SIZE: (u32, u32) = (48, 36);
const SEEDS: std::ops::Range<u64> = 100..108;

/// A document with one proxy of `object` for `filter`, moved by `d`.
pub fn proxy(
    scene: &RenderScene,
    object: &str,
    filter: &str,
    d: Vec3,
) -> Arc<pathspace_edit::FrameEdits> {
    let text = format!(
        r#"{{"version": 1,
            "regions": {{"P": {{"type": "sphere", "center": [-0.75, 0, 0.04], "radius": 0.35}}}},
            "edits": [{{"type": "proxy", "name": "proxy", "object": "{object}", "filter": "{filter}",
                        "transform": {{"translate": [{}, {}, {}]}}}}]}}"#,
        d.x, d.y, d.z
    );
    edits(scene, &text, 0.0)
}

#[test]
fn an_identity_proxy_changes_no_image_in_expectation() {
    let scene = scene("caustic-box.xml");
    let filters = [
        "L X_floor@P E",
        "L S^T_glass_bunny S^T_glass_bunny X@P",
        "L X",
    ];
    for (estimator, iterations) in [
        (Estimator::Path, 16),
        (Estimator::Light, 16),
        (Estimator::Sppm, 8),
        (Estimator::Bdpt, 8),
    ] {
        let setup = Setup::new(estimator, iterations, SIZE);
        let plain = renders(&scene, None, setup, SEEDS);
        for filter in filters {
            let edited = proxy(&scene, "glass_bunny", filter, Vec3::ZERO);
            let edited = renders(&scene, Some(edited), setup, SEEDS);
            assert_pixels_agree(&format!("{estimator:?} '{filter}'"), &edited, &plain);
        }
    }
}

/// Pixels within `r` pixels of where `p` projects.
fn patch(camera: &PerspectiveCamera, p: Vec3, r: f32) -> Vec<bool> {
    let c = camera.connect(p).unwrap().raster;
    (0..SIZE.0 * SIZE.1)
        .map(|i| {
            (Vec2::new((i % SIZE.0) as f32 + 0.5, (i / SIZE.0) as f32 + 0.5) - c).length() <= r
        })
        .collect()
}

/// A shadow-only proxy (`L D_floor E`: the floor's direct light sees the proxy, nothing else
/// does) of the Cornell box's short box, moved sideways: the old shadow is lit like the floor
/// with no shadow at all, a new shadow falls where the proxy stands, the box itself and all
/// light but the floor's direct light are unchanged.
#[test]
fn a_shadow_only_proxy_moves_the_shadow_and_nothing_else() {
    let scene = scene("cornell-box.xml");
    let camera = PerspectiveCamera::new(&scene.scene.camera, SIZE.0, SIZE.1, 0.0);
    let setup = Setup::new(Estimator::Path, 16, SIZE);
    let run = |d: Option<Vec3>| {
        let e = d.map(|d| proxy(&scene, "short_box", "L D_floor E", d));
        renders(&scene, e, setup, SEEDS)
    };
    let plain = run(None);
    let moved = run(Some(Vec3::new(-0.4, 0.0, 0.0)));
    // The proxy far below the floor: the floor's direct light is never shadowed by the box.
    let unshadowed = run(Some(Vec3::new(0.0, -10.0, 0.0)));
    // Beside the box, away from the light: in its shadow before, lit after, as if unshadowed.
    let old_shadow = patch(&camera, Vec3::new(0.8, -1.0, 0.55), 2.5);
    let [before, after, open] =
        [&plain, &moved, &unshadowed].map(|r| Estimate::window(r, &old_shadow));
    assert!(
        after.mean > before.mean + 8.0 * (after.var + before.var).sqrt(),
        "the old shadow stayed: {before:?} → {after:?}"
    );
    assert_agree("old shadow, lit", &[("moved vs unshadowed", after, open)]);
    // Where the proxy stands: the floor there loses its direct light.
    let new_shadow = patch(&camera, Vec3::new(-0.1, -1.0, 0.55), 2.5);
    let [b, a] = [&plain, &moved].map(|r| Estimate::window(r, &new_shadow));
    assert!(
        a.mean + 8.0 * (a.var + b.var).sqrt() < b.mean,
        "no new shadow: {b:?} → {a:?}"
    );
    // Everything but the floor (the box itself included) is unchanged, pixel by pixel.
    let floor = scene.scene.find_object("floor").unwrap();
    let off_floor = crate::agree::mask(&scene, SIZE, &|hit| hit.is_some_and(|(o, _)| o != floor));
    let pick = |runs: &[Vec<f64>]| -> Vec<Vec<f64>> {
        runs.iter()
            .map(|r| {
                r.iter()
                    .zip(&off_floor)
                    .filter(|(_, m)| **m)
                    .map(|(v, _)| *v)
                    .collect()
            })
            .collect()
    };
    assert_pixels_agree("off the floor", &pick(&moved), &pick(&plain));
    let on_box = object_mask(&scene, SIZE, Some("short_box"), &|_| true);
    assert!(on_box.iter().filter(|m| **m).count() > 20);
    assert_agree(
        "the box",
        &[(
            "moved vs plain",
            Estimate::window(&moved, &on_box),
            Estimate::window(&plain, &on_box),
        )],
    );
}

/// The low-variance option (appendix A): a shadow ray knows its whole path, so it can trace
/// the representation the path owns instead of picking one at random (and losing half the
/// paths that pick wrong). Both converge to the same image; the owned shadows have less
/// variance on the floor, whose direct light the shadow proxy edits.
#[test]
fn owned_proxy_shadows_agree_with_random_ones_with_less_variance() {
    let scene = scene("cornell-box.xml");
    let edited = proxy(
        &scene,
        "short_box",
        "L D_floor E",
        Vec3::new(-0.4, 0.0, 0.0),
    );
    let setup = Setup::new(Estimator::Path, 16, SIZE);
    let owned = renders(&scene, Some(edited.clone()), setup, SEEDS);
    let random = renders(
        &scene,
        Some(edited),
        Setup {
            random_proxy_shadows: true,
            ..setup
        },
        SEEDS,
    );
    assert_pixels_agree("owned vs random shadows", &owned, &random);
    let floor = object_mask(&scene, SIZE, Some("floor"), &|_| true);
    // Summed per-pixel variances of the floor (each pixel's variance from the 8 seeds).
    let var = |runs: &[Vec<f64>]| -> f64 {
        (0..floor.len())
            .filter(|&i| floor[i])
            .map(|i| Estimate::of(runs.iter().map(|r| r[i])).var)
            .sum()
    };
    let ratio = var(&random) / var(&owned);
    eprintln!("floor variance random / owned: {ratio:.2}");
    // Summed over ~500 pixels the variance estimates are good to a few percent; measured 1.8.
    assert!(ratio > 1.3, "variance ratio {ratio}");
}
