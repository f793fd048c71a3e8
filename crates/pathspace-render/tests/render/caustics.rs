//! On the caustic box, SPPM's caustic agrees with a long light-tracing render of the same
//! class: in total flux and block by block.
//!
//! The class is `L S+ D E`: light through or off specular surfaces onto a diffuse surface seen
//! directly. (`L S+ X E` would also hold `L S+ S E` — the fill light seen through the glass —
//! which a light tracer cannot render at all, as a path tracer cannot render the spot light's
//! caustic. Glossy caustics, `L S+ G E`, are sharp view-dependent highlights where SPPM's kernel
//! bias at this resolution is larger; they are left to the path tracer comparison.)
//!
//! Each estimator runs with two seeds. Block sums of the per-seed images give the noise of
//! each estimate (the variance of a mean of two from their difference, pooled over the blocks
//! in relative terms), so the tolerance is a number of standard errors of the combined noise,
//! plus a stated allowance for SPPM's kernel bias, which moves flux between neighbouring
//! blocks.

use pathspace_math::luminance;
use pathspace_paths::Names;
use pathspace_render::{
    Estimator, Layers, PathSettings, PerspectiveCamera, RenderScene, RgbImage, Session,
    SessionSettings,
};
use std::path::Path;
use std::sync::Arc;

const W: u32 = 128;
const H: u32 = 96;
/// Block edge in pixels.
const B: usize = 32;

fn caustic_layer(estimator: Estimator, seed: u64, iterations: u32, photons: u64) -> RgbImage {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/caustic-box.xml");
    let scene = Arc::new(RenderScene::new(
        pathspace_scene::io::load_mitsuba(&path, &[]).unwrap(),
    ));
    let names = Names::new(
        scene.scene.objects.iter().map(|o| o.name.clone()).collect(),
        vec![],
    );
    let pattern = pathspace_paths::parse("L S+ D E", &names).unwrap();
    let layers = Layers::new(vec!["caustics".into()], vec![pattern]).unwrap();
    let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
    let settings = SessionSettings {
        path: PathSettings::from_mitsuba(12, 5),
        seed,
        photons,
        records: 0,
        ..SessionSettings::new(estimator)
    };
    let mut s = Session::new(scene, camera, Some(Arc::new(layers)), settings);
    for _ in 0..iterations {
        assert!(s.iterate());
    }
    s.images().1.remove(0).1
}

/// Luminance sums over B×B blocks, row-major.
fn blocks(img: &RgbImage) -> Vec<f64> {
    let (bw, bh) = (img.width / B, img.height / B);
    let mut out = vec![0.0; bw * bh];
    for y in 0..bh * B {
        for x in 0..bw * B {
            out[(y / B) * bw + x / B] += luminance(img.pixels[y * img.width + x]) as f64;
        }
    }
    out
}

#[test]
fn sppm_caustic_agrees_with_long_light_tracing() {
    let npix = (W * H) as u64;
    // Light tracing: 2 × 64 paths per pixel. SPPM: 2 × 100 iterations of 8k photons (many
    // iterations shrink the radius, and the bias with it).
    let lt = [1, 2].map(|seed| blocks(&caustic_layer(Estimator::Light, seed, 64, npix)));
    let sp = [1, 2].map(|seed| blocks(&caustic_layer(Estimator::Sppm, seed, 100, 8_000)));
    let mean = |a: &[Vec<f64>; 2], i: usize| (a[0][i] + a[1][i]) / 2.0;
    // Variance of the two-seed mean: (a - b)² / 4 per block.
    let var = |a: &[Vec<f64>; 2], i: usize| (a[0][i] - a[1][i]).powi(2) / 4.0;
    let n = lt[0].len();
    let total = |a: &[Vec<f64>; 2]| (0..n).map(|i| mean(a, i)).sum::<f64>();
    let peak = (0..n).map(|i| mean(&lt, i)).fold(0.0, f64::max);
    assert!(peak > 0.0, "no caustic in the light-traced layer");
    // Relative noise pooled over the blocks that hold the caustic (one seed pair per block is
    // too few to judge a block alone).
    let caustic: Vec<usize> = (0..n).filter(|&i| mean(&lt, i) > 0.05 * peak).collect();
    let pooled = |a: &[Vec<f64>; 2]| {
        caustic
            .iter()
            .map(|&i| var(a, i) / mean(a, i).powi(2))
            .sum::<f64>()
            / caustic.len() as f64
    };
    let (rel_lt, rel_sp) = (pooled(&lt).sqrt(), pooled(&sp).sqrt());
    let sigma = (rel_lt * rel_lt + rel_sp * rel_sp).sqrt();
    let (t_lt, t_sp) = (total(&lt), total(&sp));
    eprintln!(
        "caustic flux: light tracing {t_lt:.4}, SPPM {t_sp:.4} (ratio {:.4}); block noise: LT {rel_lt:.4}, SPPM {rel_sp:.4}; {} caustic blocks",
        t_sp / t_lt,
        caustic.len()
    );
    for &i in &caustic {
        eprintln!(
            "  block {i}: LT {:.4} SPPM {:.4} ratio {:.4}",
            mean(&lt, i),
            mean(&sp, i),
            mean(&sp, i) / mean(&lt, i)
        );
    }
    // Total flux: SPPM's kernel moves light between pixels but keeps it.
    assert!(
        (t_sp / t_lt - 1.0).abs() < 4.0 * sigma / (caustic.len() as f64).sqrt() + 0.02,
        "total caustic flux differs: {t_sp} vs {t_lt}"
    );
    // Kernel bias allowance per block: SPPM blurs the caustic by its radius (about a pixel
    // here after 100 iterations), which moves flux across block edges.
    for &i in &caustic {
        let r = mean(&sp, i) / mean(&lt, i);
        assert!(
            (r - 1.0).abs() < 4.0 * sigma + 0.08,
            "block {i}: SPPM / LT = {r:.4} (noise {sigma:.4})"
        );
    }
}
