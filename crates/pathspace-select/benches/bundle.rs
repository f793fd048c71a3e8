//! Bundling the segments of real selected paths (the caustic box's floor under the spot,
//! records accumulated until about 100k segments are selected): the target is 50 ms
//! for 100k segments, 2,000 of them drawn.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pathspace_math::Vec3;
use pathspace_render::{
    Estimator, PathSettings, PerspectiveCamera, RenderScene, Session, SessionSettings,
};
use pathspace_select::{
    BundleOptions, Grouping, Histogram, Region, Selector, Side, bundle, selected_paths,
};
use std::path::Path;
use std::sync::Arc;

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/caustic-box.xml");
    let scene = Arc::new(RenderScene::new(
        pathspace_scene::io::load_mitsuba(&path, &[]).expect("the caustic box loads"),
    ));
    let camera = PerspectiveCamera::new(&scene.scene.camera, 256, 256, 0.0);
    let settings = SessionSettings {
        path: PathSettings::from_mitsuba(12, 5),
        photons: 50_000,
        records: 1 << 30,
        ..SessionSettings::new(Estimator::Sppm)
    };
    let mut s = Session::new(scene.clone(), camera, None, settings);
    let region = Region::Sphere {
        center: Vec3::new(0.0, 0.0, 0.3),
        radius: 0.6,
    };
    let h = Histogram::new(Side::Light, Selector::region(region, 1.5));
    let mut paths = vec![];
    while paths
        .iter()
        .map(|p: &pathspace_select::SelectedPath| p.vertices.len() - 1)
        .sum::<usize>()
        < 100_000
    {
        s.iterate();
        paths = selected_paths(&h, s.records().unwrap().iter(), &[], Grouping::Exact);
    }
    let segments: usize = paths.iter().map(|p| p.vertices.len() - 1).sum();
    eprintln!("{} selected paths, {segments} segments", paths.len());
    let mut g = c.benchmark_group("bundle/caustic-box");
    g.sample_size(20);
    g.throughput(Throughput::Elements(segments as u64));
    let options = BundleOptions::default();
    g.bench_function("bundle 2000 drawn", |b| b.iter(|| bundle(&paths, &options)));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
