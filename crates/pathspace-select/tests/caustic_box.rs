//! Selection on the bundled caustic box: the rankings name the transport an artist would name,
//! and every ranked expression re-selects exactly the records of its bin.

use pathspace_math::{Vec3, luminance};
use pathspace_paths::{Direction, Event, FilterSet, Kind, Names, Token};
use pathspace_render::{
    Estimator, PathSettings, PerspectiveCamera, RecordBlock, RenderScene, Session, SessionSettings,
};
use pathspace_scene::scene_names;
use pathspace_select::{
    Class, Entry, ExactClass, Grouping, Histogram, RankOptions, Ranking, Region, Selector, Side,
    rank, trace_importons,
};
use std::collections::HashMap;
use std::path::Path;
use std::sync::{Arc, OnceLock};

const W: u32 = 128;
const H: u32 = 96;

struct Fixture {
    scene: Arc<RenderScene>,
    photons: Vec<RecordBlock>,
    importons: Vec<RecordBlock>,
}

/// Four SPPM iterations of 100k photons and two importon passes, shared by the tests.
fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/caustic-box.xml");
        let scene = Arc::new(RenderScene::new(
            pathspace_scene::io::load_mitsuba(&path, &[]).unwrap(),
        ));
        let camera = PerspectiveCamera::new(&scene.scene.camera, W, H, 0.0);
        let settings = SessionSettings {
            path: PathSettings::from_mitsuba(12, 5),
            seed: 4,
            photons: 100_000,
            records: 1 << 30,
            ..SessionSettings::new(Estimator::Sppm)
        };
        let mut s = Session::new(scene.clone(), camera.clone(), None, settings);
        for _ in 0..4 {
            s.iterate();
        }
        let photons = s.records().unwrap().blocks().cloned().collect();
        let importons = (0..2)
            .map(|pass| trace_importons(&scene, &camera, 2, 8, 4, pass))
            .collect();
        Fixture {
            scene,
            photons,
            importons,
        }
    })
}

/// Names are not `Sync` (they can grow), so each test makes its own.
fn names() -> Names {
    scene_names(&fixture().scene.scene, &["P"])
}

fn histogram(side: Side, selector: Selector) -> Histogram {
    let f = fixture();
    let mut h = Histogram::new(side, selector);
    let blocks = match side {
        Side::Light => &f.photons,
        Side::Eye => &f.importons,
    };
    for b in blocks {
        h.add_block(b);
    }
    h
}

fn sphere(x: f32, y: f32, z: f32, r: f32) -> Selector {
    Selector::region(
        Region::Sphere {
            center: Vec3::new(x, y, z),
            radius: r,
        },
        1.5,
    )
}

fn ranked(h: &Histogram, ranking: Ranking) -> Vec<Entry> {
    let options = RankOptions {
        ranking,
        ..RankOptions::default()
    };
    rank(h, &options, &names(), Some(0))
}

fn object(name: &str) -> u32 {
    names().object(name).unwrap()
}

fn through(e: &Entry, name: &str) -> bool {
    e.class.steps.iter().any(|s| s.object == Some(object(name)))
}

/// A caustic: light, then only specular vertices, then the landing.
fn is_caustic(e: &Entry) -> bool {
    e.class.steps.len() > 1 && e.class.steps[1..].iter().all(|s| s.kind == Some(Kind::S))
}

#[test]
fn the_bunny_caustic_ranks_a_class_through_the_bunny_first() {
    let h = histogram(Side::Light, sphere(-0.75, 0.0, 0.04, 0.12));
    for ranking in [Ranking::Contribution, Ranking::Discrimination] {
        let e = ranked(&h, ranking);
        eprintln!(
            "{ranking:?}: {} ({:.1}%)",
            e[0].expression,
            100.0 * e[0].share
        );
        assert!(
            e[0].reliable && is_caustic(&e[0]) && through(&e[0], "glass_bunny"),
            "{:?}",
            e[0]
        );
        assert_eq!(e[0].class.landing, object("floor"));
    }
    let e = ranked(&h, Ranking::Contribution);
    assert_eq!(
        e[0].expression,
        "L_key_spot S^T_glass_bunny S^T_glass_bunny X_floor@P"
    );
    assert!(e[0].share > 0.5, "{}", e[0].share);
    assert_accounts_for_the_region(&h, &e);
}

/// The ranked classes hold exactly the region's records, and each class's flux and share are
/// what its records carry, summed here directly from the records in f64 (not from the bins).
fn assert_accounts_for_the_region(h: &Histogram, e: &[Entry]) {
    let Selector::Region { region, .. } = h.selector() else {
        unreachable!()
    };
    let mut emitted = 0u64;
    // Per class: luminance of its records' power, and their count.
    let mut classes: HashMap<Class, (f64, u64)> = HashMap::new();
    for b in &fixture().photons {
        emitted += b.emitted;
        for r in b.iter().filter(|r| region.contains(r.position)) {
            let class = Class::group(&ExactClass::new(r.prefix, r.object.0), Grouping::Exact);
            let c = classes.entry(class).or_default();
            c.0 += luminance(r.power) as f64;
            c.1 += 1;
        }
    }
    let n = emitted as f64;
    let records: u64 = classes.values().map(|c| c.1).sum();
    let total = classes.values().map(|c| c.0).sum::<f64>() / n;
    assert_eq!(
        e.iter().map(|x| x.photons).sum::<u64>(),
        records,
        "records ranked vs records in the region"
    );
    assert_eq!(
        e.len(),
        classes.len(),
        "classes ranked vs classes in the region"
    );
    // A bin sums its k records' f32 powers: recursive summation errs by at most (k − 1) u Σ|x|
    // (Higham, Accuracy and Stability of Numerical Algorithms, §4.2); luminance and the division
    // by the emitted count add a few u more.
    let u = f32::EPSILON as f64 / 2.0;
    let bound = |(power, k): (f64, u64)| (k + 4) as f64 * u * power / n;
    let rounding: f64 = classes.values().copied().map(bound).sum();
    let ranked: f64 = e.iter().map(|x| x.flux).sum();
    assert!(
        (ranked - total).abs() <= rounding,
        "ranked classes hold {ranked}, the region's records {total} (limit ±{rounding:.1e})"
    );
    for x in e {
        let own = classes[&x.class];
        let flux = own.0 / n;
        // The share divides by the histogram's total, itself summed from every bin.
        let share_rounding = (bound(own) + rounding) / total + 2.0 * u;
        assert!(
            (x.flux - flux).abs() <= bound(own) && (x.share - flux / total).abs() <= share_rounding,
            "{}: flux {} and share {} but its records carry {flux} of {total}",
            x.expression,
            x.flux,
            x.share
        );
    }
}

#[test]
fn directly_lit_floor_ranks_direct_light_first() {
    let h = histogram(Side::Light, sphere(0.0, 0.0, 0.7, 0.15));
    let e = ranked(&h, Ranking::Contribution);
    assert_eq!(e[0].expression, "L_key_spot X_floor@P");
    assert!(e[0].share > 0.8);
    assert_accounts_for_the_region(&h, &e);
    // Its standard error is small compared with its flux at this photon count.
    assert!(
        e[0].std_error < 0.05 * e[0].flux,
        "{} ± {}",
        e[0].flux,
        e[0].std_error
    );
}

#[test]
fn discrimination_finds_the_caustic_where_direct_light_dominates() {
    let h = histogram(Side::Light, sphere(-0.75, 0.0, 0.04, 0.7));
    let by_flux = ranked(&h, Ranking::Contribution);
    assert_eq!(by_flux[0].expression, "L_key_spot X_floor@P");
    assert_accounts_for_the_region(&h, &by_flux);
    let caustic = by_flux.iter().find(|e| is_caustic(e)).unwrap();
    assert!(caustic.flux < by_flux[0].flux);
    let special = ranked(&h, Ranking::Discrimination);
    eprintln!("discrimination: {}", special[0].expression);
    assert!(
        is_caustic(&special[0]) && through(&special[0], "glass_bunny"),
        "{:?}",
        special[0]
    );
    // Direct light spreads evenly, so the enlarged region holds much more of it.
    assert!(by_flux[0].discrimination.unwrap() < 0.6);
}

#[test]
fn the_eye_side_finds_the_mirror_reflection() {
    let h = histogram(Side::Eye, sphere(-1.0, 0.7, -2.0, 0.5));
    let e = ranked(&h, Ranking::Contribution);
    let mirror = e
        .iter()
        .position(|x| x.expression == "X_back_wall@P S^R_mirror E")
        .expect("the mirror's reflection class is found");
    assert!(mirror < 2 && e[mirror].share > 0.3, "{e:?}");
    assert!(e[mirror].description.contains("reflection in Mirror"));
}

#[test]
fn objects_in_order_rank_the_classes_that_visit_them() {
    let ids = vec![object("key_spot"), object("glass_bunny"), object("floor")];
    let h = histogram(Side::Light, Selector::Objects(ids.clone()));
    let e = ranked(&h, Ranking::Contribution);
    assert_eq!(
        e[0].expression,
        "L_key_spot S^T_glass_bunny S^T_glass_bunny X_floor"
    );
    // Grouped by runs, the bunny's caustic is one class.
    let options = RankOptions {
        grouping: Grouping::Runs,
        ..RankOptions::default()
    };
    let runs = rank(&h, &options, &names(), None);
    assert_eq!(runs[0].expression, "L_key_spot S^T_glass_bunny+ X_floor");
    assert!(e.iter().all(|x| x.discrimination.is_none()));
    for b in &fixture().photons {
        for r in b.iter() {
            let c = ExactClass::new(r.prefix, r.object.0);
            assert_eq!(h.selects(&r), Class::visits_in_order(&c, &ids));
        }
    }
}

#[test]
fn empty_regions_select_nothing() {
    let h = histogram(Side::Light, sphere(0.0, 50.0, 0.0, 0.5));
    assert_eq!(h.photons(), 0);
    assert!(ranked(&h, Ranking::Contribution).is_empty());
}

/// Every ranked expression, parsed and compiled, matches exactly the records of its bin.
fn assert_reselects(side: Side, selector: Selector, grouping: Grouping) {
    let f = fixture();
    let h = histogram(side, selector.clone());
    let options = RankOptions {
        grouping,
        ..RankOptions::default()
    };
    let names = names();
    let entries: Vec<Entry> = rank(&h, &options, &names, Some(0))
        .into_iter()
        .take(25)
        .collect();
    let patterns: Vec<_> = entries
        .iter()
        .map(|e| pathspace_paths::parse(&e.expression, &names).unwrap())
        .collect();
    let set = FilterSet::compile(&patterns).unwrap();
    let Selector::Region { region, .. } = &selector else {
        unreachable!()
    };
    let test = |_: u32, p: [f32; 3]| region.contains(Vec3::from_array(p));
    let (dir, blocks) = match side {
        Side::Light => (Direction::FromLight, &f.photons),
        Side::Eye => (Direction::FromEye, &f.importons),
    };
    let mut counts = vec![0u64; entries.len()];
    for b in blocks {
        for r in b.iter() {
            let mut s = set.start(dir);
            for (t, p) in r.prefix.iter().zip(r.vertices) {
                s = set.step_at(dir, s, *t, p.to_array(), &test);
            }
            let landing = Token::new(Kind::D, Event::None, r.object.0);
            s = set.step_at(dir, s, landing, r.position.to_array(), &test);
            let done = set.completed(dir, s);
            let class = Class::group(&ExactClass::new(r.prefix, r.object.0), grouping);
            for (i, e) in entries.iter().enumerate() {
                let in_bin = h.selects(&r) && class == e.class;
                assert_eq!(
                    done >> i & 1 == 1,
                    in_bin,
                    "{} and record {:?} at {:?}",
                    e.expression,
                    r.prefix,
                    r.position
                );
                counts[i] += in_bin as u64;
            }
        }
    }
    for (e, c) in entries.iter().zip(counts) {
        assert_eq!(e.photons, c, "{}", e.expression);
    }
}

#[test]
fn ranked_expressions_reselect_exactly_their_bins() {
    for grouping in [
        Grouping::Exact,
        Grouping::Runs,
        Grouping::Objects,
        Grouping::Kinds,
    ] {
        assert_reselects(Side::Light, sphere(-0.75, 0.0, 0.04, 0.7), grouping);
    }
    assert_reselects(Side::Eye, sphere(-1.0, 0.7, -2.0, 0.5), Grouping::Runs);
}

#[test]
fn parallel_and_sequential_histograms_agree() {
    let selector = sphere(-0.75, 0.0, 0.04, 0.7);
    // (f32 sums in another order: equal to about 1e-3.)
    let sequential = histogram(Side::Light, selector.clone());
    let mut parallel = Histogram::new(Side::Light, selector);
    parallel.add_blocks(&fixture().photons);
    assert_eq!(parallel.emitted(), sequential.emitted());
    assert_eq!(parallel.bins().len(), sequential.bins().len());
    for (k, b) in sequential.bins() {
        let p = parallel.bins()[k];
        assert_eq!((p.photons, p.outer_photons), (b.photons, b.outer_photons));
        assert!((p.power - b.power).abs().max_element() <= 1e-3 * b.power.max_element().max(1e-6));
    }
}
