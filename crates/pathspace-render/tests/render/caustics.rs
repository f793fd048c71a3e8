//! On the caustic box, SPPM's caustic agrees with a long light-tracing render of the same
//! class: in total flux and block by block.
//!
//! The class is `L S+ D E`: light through or off specular surfaces onto a diffuse surface seen
//! directly. (`L S+ X E` would also hold `L S+ S E` — the fill light seen through the glass —
//! which a light tracer cannot render at all, as a path tracer cannot render the spot light's
//! caustic. Glossy caustics, `L S+ G E`, are sharp view-dependent highlights where SPPM's kernel
//! bias at this resolution is larger; they are left to the path tracer comparison.)
//!
//! Each estimator runs with 8 seeds; the total flux and every block are compared with Welch
//! t-tests (`agree.rs`). SPPM's kernel blurs the caustic by its radius, which is at most its
//! initial two pixel footprints, so it moves flux across a block's edges; the test allows each
//! block exactly that much, derived from the light-traced image (see [`kernel_bias`]). The
//! total is not biased by it: the blur moves flux, it does not make or lose it.

use crate::agree::{Estimate, threshold, welch};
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

/// Pixels of SPPM's initial radius (two footprints; it only shrinks).
const KERNEL: usize = 2;

/// The most flux SPPM's blur can move into or out of each block: a blur of radius r exchanges
/// across an edge at most half the difference between the flux in the strips of width r on
/// either side of it (1D: net flux ∫₀ʳ (f(−x) − f(x)) (r − x)/2r dx ≤ |F_out − F_in| / 2); summed
/// over the block's four edges, from the (unbiased) light-traced image.
fn kernel_bias(img: &[f64], w: usize, h: usize) -> Vec<f64> {
    let (bw, bh) = (w / B, h / B);
    let at = |x: usize, y: usize| img[y * w + x];
    let mut out = vec![0.0; bw * bh];
    for by in 0..bh {
        for bx in 0..bw {
            let (x0, y0) = (bx * B, by * B);
            let mut bound = 0.0;
            // Vertical edges (left, right), then horizontal ones.
            for (inside, outside) in [
                (x0, x0.checked_sub(KERNEL)),
                (x0 + B - KERNEL, (x0 + B + KERNEL <= w).then_some(x0 + B)),
            ] {
                let Some(outside) = outside else { continue };
                let strip = |x0: usize| -> f64 {
                    (y0..y0 + B)
                        .flat_map(|y| (x0..x0 + KERNEL).map(move |x| (x, y)))
                        .map(|(x, y)| at(x, y))
                        .sum()
                };
                bound += (strip(inside) - strip(outside)).abs() / 2.0;
            }
            for (inside, outside) in [
                (y0, y0.checked_sub(KERNEL)),
                (y0 + B - KERNEL, (y0 + B + KERNEL <= h).then_some(y0 + B)),
            ] {
                let Some(outside) = outside else { continue };
                let strip = |y0: usize| -> f64 {
                    (y0..y0 + KERNEL)
                        .flat_map(|y| (x0..x0 + B).map(move |x| (x, y)))
                        .map(|(x, y)| at(x, y))
                        .sum()
                };
                bound += (strip(inside) - strip(outside)).abs() / 2.0;
            }
            out[by * bw + bx] = bound;
        }
    }
    out
}

#[test]
fn sppm_caustic_agrees_with_long_light_tracing() {
    let npix = (W * H) as u64;
    let lum =
        |img: &RgbImage| -> Vec<f64> { img.pixels.iter().map(|p| luminance(*p) as f64).collect() };
    // Light tracing: 32 paths per pixel per seed. SPPM: 60 iterations of 8k photons (many
    // iterations shrink the radius, and the bias with it).
    let lt: Vec<Vec<f64>> = (0..8)
        .map(|seed| lum(&caustic_layer(Estimator::Light, seed, 32, npix)))
        .collect();
    let sp: Vec<Vec<f64>> = (0..8)
        .map(|seed| lum(&caustic_layer(Estimator::Sppm, seed, 60, 8_000)))
        .collect();
    let (w, h) = (W as usize, H as usize);
    let all = vec![true; w * h];
    let (t_lt, t_sp) = (Estimate::window(&lt, &all), Estimate::window(&sp, &all));
    assert!(t_lt.mean > 0.0, "no caustic in the light-traced layer");
    // Blocks holding the caustic.
    let block_mask = |b: usize| -> Vec<bool> {
        let (bx, by) = (b % (w / B), b / (w / B));
        (0..w * h)
            .map(|i| (i % w) / B == bx && (i / w) / B == by)
            .collect()
    };
    let n = (w / B) * (h / B);
    let masks: Vec<Vec<bool>> = (0..n).map(block_mask).collect();
    let est: Vec<(Estimate, Estimate)> = masks
        .iter()
        .map(|m| (Estimate::window(&lt, m), Estimate::window(&sp, m)))
        .collect();
    let peak = est.iter().map(|e| e.0.mean).fold(0.0, f64::max);
    let caustic: Vec<usize> = (0..n).filter(|&i| est[i].0.mean > 0.05 * peak).collect();
    let mean_lt: Vec<f64> = (0..w * h)
        .map(|i| lt.iter().map(|r| r[i]).sum::<f64>() / lt.len() as f64)
        .collect();
    let bias = kernel_bias(&mean_lt, w, h);
    // The total, then each caustic block with its kernel allowance: the t statistic of the
    // difference once the allowance is taken off, at the Šidák threshold for all of them.
    let m = 1 + caustic.len();
    let (t, dof) = welch(t_sp, t_lt);
    eprintln!(
        "caustic flux: LT {:.4} ± {:.4}, SPPM {:.4} ± {:.4}, t = {t:.2}",
        t_lt.mean,
        t_lt.var.sqrt(),
        t_sp.mean,
        t_sp.var.sqrt()
    );
    assert!(
        t.abs() <= threshold(dof, m),
        "total caustic flux differs: t = {t:.2}"
    );
    for &i in &caustic {
        let (a, b) = est[i];
        let (_, dof) = welch(b, a);
        let excess = ((b.mean - a.mean).abs() - bias[i]).max(0.0);
        let t = excess / (a.var + b.var).sqrt();
        eprintln!(
            "  block {i}: LT {:.4} SPPM {:.4} (kernel allowance {:.4}), t beyond it {t:.2}",
            a.mean, b.mean, bias[i]
        );
        assert!(
            t <= threshold(dof, m),
            "block {i}: SPPM {} vs LT {} beyond the kernel's {}",
            b.mean,
            a.mean,
            bias[i]
        );
    }
}
