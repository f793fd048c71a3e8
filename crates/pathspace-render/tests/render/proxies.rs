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
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name);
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
    let (names, lights) = (
        pathspace_scene::scene_names(&scene.scene, &[]),
        pathspace_scene::light_objects(&scene.scene),
    );
    let doc = EditDocument::parse(&text, &names, &lights).unwrap();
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
    renders_with(scene, edits, estimator, iterations, false)
}

/// [`renders`], choosing how shadow rays meet proxies.
fn renders_with(
    scene: &Arc<RenderScene>,
    edits: Option<Arc<FrameEdits>>,
    estimator: Estimator,
    iterations: u32,
    random_proxy_shadows: bool,
) -> Vec<Vec<f64>> {
    let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
    (0..K)
        .map(|seed| {
            let settings = SessionSettings {
                path: PathSettings::from_mitsuba(12, 5),
                seed: 100 + seed,
                photons: 20_000,
                records: 0,
                random_proxy_shadows,
                ..SessionSettings::new(estimator)
            };
            let mut s = Session::new(scene.clone(), camera.clone(), None, settings);
            s.set_edits(edits.clone()).unwrap();
            for _ in 0..iterations {
                assert!(s.iterate());
            }
            s.image()
                .pixels
                .iter()
                .map(|p| luminance(*p) as f64)
                .collect()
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
    (
        beyond as f64 / counted.max(1) as f64,
        diff / var.sqrt().max(1e-30),
    )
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
    ] {
        let plain = stats(&renders(&scene, None, estimator, iterations));
        for filter in filters {
            let edits = proxy(&scene, "glass_bunny", filter, Vec3::ZERO);
            let edited = stats(&renders(&scene, Some(edits), estimator, iterations));
            let (beyond, z) = z_test(&edited, &plain);
            eprintln!(
                "{estimator:?} '{filter}': {:.2}% of pixels beyond 4σ, image z {z:.2}",
                beyond * 100.0
            );
            assert!(
                beyond < 0.01,
                "{estimator:?} '{filter}': {beyond} of pixels beyond 4σ"
            );
            assert!(z.abs() < 4.0, "{estimator:?} '{filter}': image z = {z}");
        }
    }
}

/// Mean of `img` over pixels within `r` pixels of where `p` projects.
fn patch(img: &[(f64, f64)], camera: &PerspectiveCamera, p: Vec3, r: f32) -> (f64, f64) {
    let c = camera.connect(p).unwrap().raster;
    let (mut m, mut v, mut n) = (0.0, 0.0, 0.0);
    for (i, (mi, vi)) in img.iter().enumerate() {
        let px =
            pathspace_math::Vec2::new((i as u32 % W) as f32 + 0.5, (i as u32 / W) as f32 + 0.5);
        if (px - c).length() <= r {
            m += mi;
            v += vi;
            n += 1.0;
        }
    }
    (m / n, v / (n * n))
}

/// A shadow-only proxy (`L D_floor E`: the floor's direct light sees the proxy, nothing else
/// does) of the Cornell box's short box, moved sideways: the old shadow is lit like the floor
/// with no shadow at all, a new shadow falls where the proxy stands, the box itself and all
/// light but the floor's direct light are unchanged.
#[test]
fn a_shadow_only_proxy_moves_the_shadow_and_nothing_else() {
    let scene = scene("cornell-box.xml");
    let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
    let filter = "L D_floor E";
    let run = |d: Option<Vec3>| {
        let edits = d.map(|d| proxy(&scene, "short_box", filter, d));
        stats(&renders(&scene, edits, Estimator::Path, 16))
    };
    let plain = run(None);
    let moved = run(Some(Vec3::new(-0.4, 0.0, 0.0)));
    // The proxy far below the floor: the floor's direct light is never shadowed by the box.
    let unshadowed = run(Some(Vec3::new(0.0, -10.0, 0.0)));
    let z = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0) / (a.1 + b.1).sqrt();
    // Beside the box, away from the light: in its shadow before, lit after.
    let old_shadow = Vec3::new(0.8, -1.0, 0.55);
    let r = 2.5;
    let (before, after, open) = (
        patch(&plain, &camera, old_shadow, r),
        patch(&moved, &camera, old_shadow, r),
        patch(&unshadowed, &camera, old_shadow, r),
    );
    eprintln!(
        "old shadow: {:.4} → {:.4}, unshadowed {:.4}",
        before.0, after.0, open.0
    );
    assert!(
        after.0 > 1.1 * before.0,
        "the old shadow stayed: {} → {}",
        before.0,
        after.0
    );
    assert!(
        z(after, open).abs() < 4.0,
        "lit {} vs unshadowed {}",
        after.0,
        open.0
    );
    // Where the proxy stands: the floor there loses its direct light.
    let new_shadow = Vec3::new(-0.1, -1.0, 0.55);
    let (b, a) = (
        patch(&plain, &camera, new_shadow, r),
        patch(&moved, &camera, new_shadow, r),
    );
    eprintln!("new shadow: {:.4} → {:.4}", b.0, a.0);
    assert!(a.0 < 0.7 * b.0, "no new shadow: {} → {}", b.0, a.0);
    // Everything but the floor (the box itself included) is unchanged: a per-pixel z-test.
    let floor = scene.scene.find_object("floor").unwrap();
    let off_floor: Vec<usize> = (0..(W * H) as usize)
        .filter(|&i| {
            let raster =
                pathspace_math::Vec2::new((i as u32 % W) as f32 + 0.5, (i as u32 / W) as f32 + 0.5);
            scene
                .intersect(&camera.generate_ray(raster))
                .is_some_and(|si| si.object != floor)
        })
        .collect();
    let pick = |s: &[(f64, f64)]| off_floor.iter().map(|&i| s[i]).collect::<Vec<_>>();
    let (beyond, z_all) = z_test(&pick(&moved), &pick(&plain));
    eprintln!(
        "off the floor: {:.2}% beyond 4σ, z {z_all:.2}",
        beyond * 100.0
    );
    assert!(beyond < 0.01 && z_all.abs() < 4.0, "{beyond}, {z_all}");
    let short = scene.scene.find_object("short_box").unwrap();
    let on_box: Vec<usize> = off_floor
        .iter()
        .copied()
        .filter(|&i| {
            let raster =
                pathspace_math::Vec2::new((i as u32 % W) as f32 + 0.5, (i as u32 / W) as f32 + 0.5);
            scene
                .intersect(&camera.generate_ray(raster))
                .is_some_and(|si| si.object == short)
        })
        .collect();
    assert!(on_box.len() > 20, "{} box pixels", on_box.len());
    let mean = |s: &[(f64, f64)]| {
        let n = on_box.len() as f64;
        on_box.iter().fold((0.0, 0.0), |(m, v), &i| {
            (m + s[i].0 / n, v + s[i].1 / (n * n))
        })
    };
    let zb = z(mean(&moved), mean(&plain));
    eprintln!(
        "the box: {:.4} vs {:.4}, z {zb:.2}",
        mean(&moved).0,
        mean(&plain).0
    );
    assert!(zb.abs() < 4.0);
}

/// The three estimators render the same proxy-edited Cornell box (the short box's shadow moved
/// by a shadow-only proxy, and a proxy of the tall box seen only by light that has bounced off
/// the red wall): block by block, within the noise measured from two seeds each, plus an
/// allowance for SPPM's kernel bias.
#[test]
fn path_tracing_light_tracing_and_sppm_agree_on_a_proxy_edited_scene() {
    let scene = scene("cornell-box.xml");
    let text = r#"{"version": 1, "edits": [
        {"type": "proxy", "name": "shadow", "object": "short_box", "filter": "L D_floor E",
         "transform": {"translate": [-0.4, 0, 0]}},
        {"type": "proxy", "name": "red bounce", "object": "tall_box", "filter": "L D_red_wall X+ E",
         "transform": {"translate": [0.3, 0, 0.2], "rotate": [0, 30, 0]}}]}"#;
    let (names, lights) = (
        pathspace_scene::scene_names(&scene.scene, &[]),
        pathspace_scene::light_objects(&scene.scene),
    );
    let doc = EditDocument::parse(text, &names, &lights).unwrap();
    let origin = |n: &str| scene.scene.object_center(scene.scene.find_object(n)?);
    let edits = Arc::new(FrameEdits::compile(&doc, 0.0, &origin).unwrap());
    const B: u32 = 12;
    let blocks = |img: &[f64]| -> Vec<f64> {
        let mut out = vec![0.0; ((W / B) * (H / B)) as usize];
        for (i, v) in img.iter().enumerate() {
            let (x, y) = (i as u32 % W / B, i as u32 / W / B);
            out[(y * (W / B) + x) as usize] += v / (B * B) as f64;
        }
        out
    };
    let run = |estimator, iterations| -> Vec<Vec<f64>> {
        let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
        [1u64, 2]
            .iter()
            .map(|&seed| {
                let settings = SessionSettings {
                    path: PathSettings::from_mitsuba(8, 5),
                    seed,
                    photons: 20_000,
                    records: 0,
                    ..SessionSettings::new(estimator)
                };
                let mut s = Session::new(scene.clone(), camera.clone(), None, settings);
                s.set_edits(Some(edits.clone())).unwrap();
                for _ in 0..iterations {
                    assert!(s.iterate());
                }
                let img: Vec<f64> = s
                    .image()
                    .pixels
                    .iter()
                    .map(|p| luminance(*p) as f64)
                    .collect();
                blocks(&img)
            })
            .collect()
    };
    let pt = run(Estimator::Path, 64);
    let lt = run(Estimator::Light, 64);
    let sppm = run(Estimator::Sppm, 48);
    let mean = |r: &[Vec<f64>], k: usize| (r[0][k] + r[1][k]) / 2.0;
    let var = |r: &[Vec<f64>], k: usize| (r[0][k] - r[1][k]).powi(2) / 4.0;
    // Block noise pooled in relative terms (one pair per block is a poor variance estimate).
    let rel = |r: &[Vec<f64>]| {
        let n = r[0].len();
        ((0..n).map(|k| var(r, k) / mean(r, k).powi(2)).sum::<f64>() / n as f64).sqrt()
    };
    let (npt, nlt, nsp) = (rel(&pt), rel(&lt), rel(&sppm));
    eprintln!("relative block noise: pt {npt:.4}, lt {nlt:.4}, sppm {nsp:.4}");
    for k in 0..pt[0].len() {
        let (a, b, c) = (mean(&pt, k), mean(&lt, k), mean(&sppm, k));
        let tol_lt = 4.0 * (npt.powi(2) + nlt.powi(2)).sqrt() * a.max(b);
        let tol_sp = 4.0 * (npt.powi(2) + nsp.powi(2)).sqrt() * a.max(c) + 0.05 * a;
        eprintln!("block {k}: pt {a:.4}, lt {b:.4}, sppm {c:.4}");
        assert!((a - b).abs() <= tol_lt, "block {k}: pt {a} vs lt {b}");
        assert!((a - c).abs() <= tol_sp, "block {k}: pt {a} vs sppm {c}");
    }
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

/// The low-variance option (appendix A): a shadow ray knows its whole path, so it can trace
/// the representation the path owns instead of picking one at random (and losing half the
/// paths that pick wrong). Both converge to the same image; the owned shadows have less
/// variance on the floor, whose direct light the shadow proxy edits.
#[test]
fn owned_proxy_shadows_agree_with_random_ones_with_less_variance() {
    let scene = scene("cornell-box.xml");
    let edits = proxy(
        &scene,
        "short_box",
        "L D_floor E",
        Vec3::new(-0.4, 0.0, 0.0),
    );
    let timed = |random| {
        let t = std::time::Instant::now();
        let s = stats(&renders_with(
            &scene,
            Some(edits.clone()),
            Estimator::Path,
            16,
            random,
        ));
        (s, t.elapsed().as_secs_f64())
    };
    let ((owned, t_owned), (random, t_random)) = (timed(false), timed(true));
    let (beyond, z) = z_test(&owned, &random);
    let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
    let floor = scene.scene.find_object("floor").unwrap();
    let on_floor: Vec<usize> = (0..(W * H) as usize)
        .filter(|&i| {
            let raster =
                pathspace_math::Vec2::new((i as u32 % W) as f32 + 0.5, (i as u32 / W) as f32 + 0.5);
            scene
                .intersect(&camera.generate_ray(raster))
                .is_some_and(|si| si.object == floor)
        })
        .collect();
    let var = |s: &[(f64, f64)]| on_floor.iter().map(|&i| s[i].1).sum::<f64>();
    let ratio = var(&random) / var(&owned);
    eprintln!(
        "owned vs random shadows: {:.2}% beyond 4σ, z {z:.5}; floor variance random/owned {ratio:.2}; time {t_owned:.2} s vs {t_random:.2} s",
        beyond * 100.0
    );
    assert!(beyond < 0.01 && z.abs() < 4.0, "{beyond}, {z}");
    assert!(ratio > 1.3, "variance ratio {ratio}");
}
