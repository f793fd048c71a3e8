//! Prints SPPM phase timings on the caustic box (profiling aid): the fastest of `N`
//! iterations (30) per phase, then each phase's mean and a whole iteration's. With `RESTART=1` every
//! iteration is the first of a restarted render (as after each change in the editor), with its
//! eye pass replayed from the eye-pass cache.
use pathspace_render::{
    EyeCache, PathSettings, PerspectiveCamera, RenderScene, Sppm, SppmSettings,
};
use std::sync::Arc;
fn main() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/caustic-box.xml");
    let scene = Arc::new(RenderScene::new(
        pathspace_scene::io::load_mitsuba(&path, &[]).unwrap(),
    ));
    let camera = PerspectiveCamera::new(&scene.scene.camera, 256, 256, 0.0);
    let rec: usize = std::env::args().nth(1).map_or(0, |a| a.parse().unwrap());
    let s = SppmSettings {
        records: rec << 20,
        ..SppmSettings::new(PathSettings::from_mitsuba(12, 5), 50_000)
    };
    let names = pathspace_paths::Names::new(
        scene.scene.objects.iter().map(|o| o.name.clone()).collect(),
        vec![],
    );
    let exprs = ["L S+ X E", "L D E", "L X X+ E", "L X* S^R_mirror E"];
    let pats: Vec<_> = exprs
        .iter()
        .map(|e| pathspace_paths::parse(e, &names).unwrap())
        .collect();
    let layers = std::env::args().nth(2).filter(|a| a == "l").map(|_| {
        Arc::new(
            pathspace_render::Layers::new(
                exprs.iter().map(|e| e.to_string()).collect(),
                pats.clone(),
            )
            .unwrap(),
        )
    });
    // N retargets, or with a trailing "p" (e.g. "4p") N proxies.
    let arg = std::env::args().nth(3).unwrap_or_default();
    let proxies = arg.ends_with('p');
    let n_edits: usize = arg.trim_end_matches('p').parse().unwrap_or(0);
    let filters = [
        "L_key_spot X_floor@Q",
        "L_fill_light X_floor@Q",
        "L_key_spot S^T_glass_sphere+ X_floor@Q",
        "L_key_spot S^T_glass_bunny+ X_floor@Q",
    ];
    let proxied = [
        ("glass_bunny", "L S^T_glass_bunny S^T_glass_bunny X_floor"),
        ("glass_sphere", "L_key_spot S+ X_floor"),
        ("mirror", "L X+ S^R_mirror E"),
        ("back_wall", "L D_back_wall D_floor E"),
    ];
    let edits: Vec<String> = (0..n_edits)
        .map(|i| if proxies {
            let (o, f) = proxied[i];
            format!(r#"{{"type": "proxy", "object": "{o}", "filter": "{f}", "transform": {{"translate": [0.1, 0, 0.05]}}}}"#)
        } else {
            let f = filters[i];
            format!(r#"{{"type": "retarget", "region": "Q", "filter": "{f}", "transform": {{"translate": [0.1, 0, 0]}}}}"#)
        })
        .collect();
    let doc = format!(
        r#"{{"version": 1, "regions": {{"Q": {{"type": "sphere", "center": [0, 0, 0], "radius": 1.5}}}}, "edits": [{}]}}"#,
        edits.join(",")
    );
    let (names, lights) = (
        pathspace_scene::scene_names(&scene.scene, &[]),
        pathspace_scene::light_objects(&scene.scene),
    );
    let doc = pathspace_edit::EditDocument::parse(&doc, &names, &lights).unwrap();
    let origin = |n: &str| scene.scene.object_center(scene.scene.find_object(n)?);
    let frame = pathspace_edit::FrameEdits::compile(&doc, 0.0, &origin).unwrap();
    let scene = Arc::new(scene.with_edits(&frame).unwrap());
    let frame = (n_edits > 0).then(|| Arc::new(frame));
    let fresh = || Sppm::new(scene.clone(), camera.clone(), s, 1, layers.clone());
    let mut sppm = fresh().with_edits(frame.clone());
    let restart = std::env::var("RESTART").is_ok_and(|v| v == "1");
    if restart {
        sppm.set_eye_cache(EyeCache::with_budget(256 << 20));
    }
    let mut sum = [0.0f64; 5];
    let (mut mean, mut wall) = ([0.0f64; 5], 0.0f64);
    let n: usize = std::env::var("N").map_or(30, |v| v.parse().unwrap());
    for i in 0..n + 2 {
        if restart && i > 0 {
            let cache = sppm.take_eye_cache();
            sppm = fresh().with_edits(frame.clone());
            sppm.set_eye_cache(cache);
        }
        let start = std::time::Instant::now();
        sppm.iterate();
        let t = sppm.timings();
        if i >= 2 {
            wall += start.elapsed().as_secs_f64() / n as f64;
            let v = [t.eye, t.grid, t.photons, t.update, t.deposit];
            for k in 0..5 {
                mean[k] += v[k] / n as f64;
            }
            for k in 0..5 {
                sum[k] = if i == 2 { v[k] } else { sum[k].min(v[k]) };
            }
        }
    }
    let tot: f64 = sum[..4].iter().sum();
    println!(
        "min: eye {:.1} ms grid {:.1} ms photons {:.1} ms (deposits {:.1}) update {:.1} ms  => {:.2} it/s",
        sum[0] * 1e3,
        sum[1] * 1e3,
        sum[2] * 1e3,
        sum[4] * 1e3,
        sum[3] * 1e3,
        1.0 / tot
    );
    println!(
        "mean: eye {:.1} ms grid {:.1} ms photons {:.1} ms (deposits {:.1}) update {:.1} ms, iteration {:.1} ms  => {:.2} it/s",
        mean[0] * 1e3,
        mean[1] * 1e3,
        mean[2] * 1e3,
        mean[4] * 1e3,
        mean[3] * 1e3,
        wall * 1e3,
        1.0 / wall
    );
    if restart {
        println!("eye passes replayed: {}", sppm.eye_passes_reused());
    }
    if let Some(r) = sppm.records() {
        println!(
            "records {} bytes/rec {:.1} MiB {:.1}",
            r.len(),
            r.bytes_per_record(),
            r.bytes() as f64 / 1048576.0
        );
    }
}
