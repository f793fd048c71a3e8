//! Path-proxy linking (paper §5.2, DESIGN.md "Proxy link"): an identity proxy — the object's
//! own placement — must leave every estimator's image unchanged in expectation, whatever its
//! filter: each path picks the original or the proxy uniformly, is weighted by 2, and counts
//! only with the representation its class owns.
//!
//! Checked per pixel: K renders with independent seeds, edited and unedited, give per-pixel
//! means and variances; the z-scores of the differences must look like noise (few beyond
//! 4σ, and the whole image's summed difference within 4σ of zero).

use pathspace_edit::{EditDocument, FrameEdits};
use pathspace_math::{Vec3, luminance};
use pathspace_render::{
    Estimator, PathSettings, PerspectiveCamera, RenderScene, Session, SessionSettings,
};
use std::path::Path;
use std::sync::Arc;

const W: u32 = 48;
const H: u32 = 36;
const K: u64 = 6;

fn scene(name: &str) -> Arc<RenderScene> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes").join(name);
    Arc::new(RenderScene::new(
        pathspace_scene::io::load_mitsuba(&path, &[]).unwrap(),
    ))
}

/// A document with one proxy of `object` for `filter`, moved by `d`.
pub fn proxy(scene: &RenderScene, object: &str, filter: &str, d: Vec3) -> Arc<FrameEdits> {
    let text = format!(
        r#"{{"version": 1,
            "regions": {{"P": {{"type": "sphere", "center": [-0.75, 0, 0.04], "radius": 0.35}}}},
            "edits": [{{"type": "proxy", "name": "proxy", "object": "{object}", "filter": "{filter}",
                        "transform": {{"translate": [{}, {}, {}]}}}}]}}"#,
        d.x, d.y, d.z
    );
    let objects: Vec<String> = scene.scene.objects.iter().map(|o| o.name.clone()).collect();
    let doc = EditDocument::parse(&text, &objects).unwrap();
    let origin = |n: &str| {
        let id = scene.scene.find_object(n)?;
        scene.scene.object_center(id)
    };
    Arc::new(FrameEdits::compile(&doc, 0.0, &origin).unwrap())
}

/// Per-pixel luminance of `iterations` iterations at each of K seeds.
fn renders(
    scene: &Arc<RenderScene>,
    edits: Option<Arc<FrameEdits>>,
    estimator: Estimator,
    iterations: u32,
) -> Vec<Vec<f64>> {
    let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
    (0..K)
        .map(|seed| {
            let settings = SessionSettings {
                path: PathSettings::from_mitsuba(12, 5),
                seed: 100 + seed,
                photons: 20_000,
                records: 0,
                ..SessionSettings::new(estimator)
            };
            let mut s = Session::new(scene.clone(), camera.clone(), None, settings);
            s.set_edits(edits.clone()).unwrap();
            for _ in 0..iterations {
                assert!(s.iterate());
            }
            s.image().pixels.iter().map(|p| luminance(*p) as f64).collect()
        })
        .collect()
}

/// Mean and variance of the mean, per pixel.
fn stats(runs: &[Vec<f64>]) -> Vec<(f64, f64)> {
    let k = runs.len() as f64;
    (0..runs[0].len())
        .map(|i| {
            let m = runs.iter().map(|r| r[i]).sum::<f64>() / k;
            let v = runs.iter().map(|r| (r[i] - m).powi(2)).sum::<f64>() / (k - 1.0);
            (m, v / k)
        })
        .collect()
}

/// Per-pixel z-test of `a` against `b`: the share of pixels beyond 4σ and the whole image's z.
fn z_test(a: &[(f64, f64)], b: &[(f64, f64)]) -> (f64, f64) {
    let (mut beyond, mut counted, mut diff, mut var) = (0usize, 0usize, 0.0, 0.0);
    for ((ma, va), (mb, vb)) in a.iter().zip(b) {
        diff += ma - mb;
        var += va + vb;
        if va + vb > 0.0 {
            counted += 1;
            if (ma - mb).abs() > 4.0 * (va + vb).sqrt() {
                beyond += 1;
            }
        } else if ma != mb {
            beyond += 1;
        }
    }
    (beyond as f64 / counted.max(1) as f64, diff / var.sqrt().max(1e-30))
}

#[test]
fn an_identity_proxy_changes_no_image_in_expectation() {
    let scene = scene("caustic-box.xml");
    let filters = [
        "L X_floor@P E",
        "L S^T_glass_bunny S^T_glass_bunny X@P",
        "L X",
    ];
    for (estimator, iterations) in [(Estimator::Path, 16), (Estimator::Light, 16), (Estimator::Sppm, 8)] {
        let plain = stats(&renders(&scene, None, estimator, iterations));
        for filter in filters {
            let edits = proxy(&scene, "glass_bunny", filter, Vec3::ZERO);
            let edited = stats(&renders(&scene, Some(edits), estimator, iterations));
            let (beyond, z) = z_test(&edited, &plain);
            eprintln!("{estimator:?} '{filter}': {:.2}% of pixels beyond 4σ, image z {z:.2}", beyond * 100.0);
            assert!(beyond < 0.01, "{estimator:?} '{filter}': {beyond} of pixels beyond 4σ");
            assert!(z.abs() < 4.0, "{estimator:?} '{filter}': image z = {z}");
        }
    }
}
