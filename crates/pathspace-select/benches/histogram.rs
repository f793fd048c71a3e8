//! Histogram + ranking over about a million retained photons of the caustic box (the issue's
//! target: under 100 ms), for a region and for object-order selection.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pathspace_math::Vec3;
use pathspace_render::{
    Estimator, PathSettings, PerspectiveCamera, RenderScene, Session, SessionSettings,
};
use pathspace_scene::scene_names;
use pathspace_select::{Histogram, RankOptions, Ranking, Region, Selector, Side, rank};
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
    while s.records().map_or(0, |r| r.len()) < 1_000_000 {
        s.iterate();
    }
    let records = s.records().unwrap();
    let names = scene_names(&scene.scene, &["P"]);
    let n = records.len() as u64;
    eprintln!(
        "{n} records in {:.1} MiB ({:.1} bytes each)",
        records.bytes() as f64 / (1 << 20) as f64,
        records.bytes_per_record()
    );
    let mut g = c.benchmark_group("select/caustic-box");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n));
    let region = Region::Sphere {
        center: Vec3::new(-0.75, 0.0, 0.04),
        radius: 0.7,
    };
    let bunny = names.object("glass_bunny").unwrap();
    let floor = names.object("floor").unwrap();
    for (label, selector) in [
        (
            "region_histogram_and_ranking",
            Selector::region(region, 1.5),
        ),
        (
            "object_order_histogram_and_ranking",
            Selector::Objects(vec![bunny, floor]),
        ),
    ] {
        g.bench_function(label, |b| {
            b.iter(|| {
                let mut h = Histogram::new(Side::Light, selector.clone());
                h.add_blocks(records.blocks());
                let options = RankOptions {
                    ranking: Ranking::Discrimination,
                    ..RankOptions::default()
                };
                rank(&h, &options, &names, Some(0))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
