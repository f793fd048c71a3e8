//! SPPM iterations/s at 256x256 with 50k photons per iteration on the caustic box, with path
//! bookkeeping (4 layers) on and off; the first iteration after a light-side edit restarts the
//! render, with its eye pass traced and replayed (the editor's drags); light-tracer photons/s.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pathspace_paths::Names;
use pathspace_render::{
    Estimator, Layers, LightJob, LightTracer, PathSettings, PerspectiveCamera, RenderScene,
    Session, SessionSettings, Sppm, SppmSettings, render_light_paths,
};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

fn caustic_box() -> RenderScene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/caustic-box.xml");
    RenderScene::new(pathspace_scene::io::load_mitsuba(&path, &[]).expect("the caustic box loads"))
}

fn sppm(c: &mut Criterion) {
    let scene = caustic_box();
    let camera = PerspectiveCamera::new(&scene.scene.camera, 256, 256, 0.0);
    let names = Names::new(
        scene.scene.objects.iter().map(|o| o.name.clone()).collect(),
        vec![],
    );
    let exprs = ["L S+ X E", "L D E", "L X X+ E", "L X* S^R_mirror E"];
    let patterns: Vec<_> = exprs
        .iter()
        .map(|e| pathspace_paths::parse(e, &names).unwrap())
        .collect();
    let layers = Layers::new(exprs.iter().map(|e| e.to_string()).collect(), patterns).unwrap();
    let settings = SppmSettings::new(PathSettings::from_mitsuba(12, 5), 50_000);
    let (scene, layers) = (Arc::new(scene), Arc::new(layers));
    let mut g = c.benchmark_group("sppm/caustic-box-256");
    g.sample_size(10);
    g.throughput(Throughput::Elements(1));
    let records = SppmSettings {
        records: 256 << 20,
        ..settings
    };
    for (name, l, s) in [
        ("iteration", None, settings),
        ("iteration_with_4_layers", Some(layers.clone()), settings),
        ("iteration_with_records", None, records),
        (
            "iteration_with_4_layers_and_records",
            Some(layers.clone()),
            records,
        ),
    ] {
        let mut s = Sppm::new(scene.clone(), camera.clone(), s, 1, l);
        s.iterate();
        g.bench_function(name, |b| b.iter(|| s.iterate()));
    }
    // Active light-side retarget edits (issue 6's target: 4 edits cost under 15%), and
    // proxies (issue 7's target: 4 proxies cost under 20%).
    let retargets = [
        "L_key_spot X_floor@Q",
        "L_fill_light X_floor@Q",
        "L_key_spot S^T_glass_sphere+ X_floor@Q",
        "L_key_spot S^T_glass_bunny+ X_floor@Q",
    ]
    .map(|f| {
        format!(
            r#"{{"type": "retarget", "region": "Q", "filter": "{f}", "transform": {{"translate": [0.1, 0, 0]}}}}"#
        )
    });
    let proxies = [
        ("glass_bunny", "L S^T_glass_bunny S^T_glass_bunny X_floor"),
        ("glass_sphere", "L_key_spot S+ X_floor"),
        ("mirror", "L X+ S^R_mirror E"),
        ("back_wall", "L D_back_wall D_floor E"),
    ]
    .map(|(o, f)| {
        format!(
            r#"{{"type": "proxy", "object": "{o}", "filter": "{f}", "transform": {{"translate": [0.1, 0, 0.05]}}}}"#
        )
    });
    let (names, lights) = (
        pathspace_scene::scene_names(&scene.scene, &[]),
        pathspace_scene::light_objects(&scene.scene),
    );
    let origin = |n: &str| scene.scene.object_center(scene.scene.find_object(n)?);
    for (kind, list, n) in [
        ("retargets", &retargets, 1),
        ("retargets", &retargets, 4),
        ("proxies", &proxies, 1),
        ("proxies", &proxies, 4),
    ] {
        let doc = format!(
            r#"{{"version": 1, "regions": {{"Q": {{"type": "sphere", "center": [0, 0, 0], "radius": 1.5}}}}, "edits": [{}]}}"#,
            list[..n].join(",")
        );
        let doc = pathspace_edit::EditDocument::parse(&doc, &names, &lights)
            .expect("the document parses");
        let frame = pathspace_edit::FrameEdits::compile(&doc, 0.0, &origin).expect("it compiles");
        let edited = Arc::new(scene.with_edits(&frame).expect("the proxies are placed"));
        let mut s =
            Sppm::new(edited, camera.clone(), settings, 1, None).with_edits(Some(Arc::new(frame)));
        s.iterate();
        g.bench_function(format!("iteration_with_{n}_{kind}"), |b| {
            b.iter(|| s.iterate())
        });
    }
    g.finish();
    let mut g = c.benchmark_group("sppm/caustic-box-256/restart-after-light-edit");
    g.sample_size(10);
    g.throughput(Throughput::Elements(1));
    let moved = |x: f32| {
        let doc = format!(
            r#"{{"version": 1, "regions": {{"Q": {{"type": "sphere", "center": [0, 0, 0], "radius": 1.5}}}},
                 "edits": [{{"type": "retarget", "region": "Q", "filter": "L_key_spot X_floor@Q",
                             "transform": {{"translate": [{x}, 0, 0]}}}}]}}"#
        );
        let doc = pathspace_edit::EditDocument::parse(&doc, &names, &lights)
            .expect("the document parses");
        Arc::new(pathspace_edit::FrameEdits::compile(&doc, 0.0, &origin).expect("it compiles"))
    };
    for (name, budget) in [("eye_pass_traced", 0), ("eye_pass_replayed", 256 << 20)] {
        let settings = SessionSettings {
            path: settings.path,
            photons: 50_000,
            ..SessionSettings::new(Estimator::Sppm)
        };
        let mut s = Session::new(scene.clone(), camera.clone(), None, settings);
        s.set_eye_cache_budget(budget);
        s.set_edits(Some(moved(0.0))).expect("the edits apply");
        s.iterate();
        let mut k = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                k += 1;
                s.set_edits(Some(moved(0.01 * (k % 8) as f32)))
                    .expect("the edits apply");
                s.iterate()
            })
        });
    }
    g.finish();
    let mut g = c.benchmark_group("lighttracer/caustic-box-256");
    g.sample_size(10);
    let photons = 200_000;
    g.throughput(Throughput::Elements(photons));
    let tracer = LightTracer {
        settings: PathSettings::from_mitsuba(12, 5),
    };
    g.bench_function("photons", |b| {
        b.iter(|| {
            let job = LightJob {
                scene: &scene,
                camera: &camera,
                tracer: &tracer,
                photons,
                seed: 1,
                layers: None,
                edits: None,
            };
            render_light_paths(&job, &AtomicBool::new(false), &|_| {})
        })
    });
    g.finish();
}

criterion_group!(benches, sppm);
criterion_main!(benches);
