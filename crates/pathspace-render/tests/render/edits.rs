//! Light-side retargeting in SPPM (paper §5.1, DESIGN.md): an identity retarget changes
//! nothing; moving the spot light's direct light out of a floor region moves exactly those
//! photons by d and keeps their power; an occluder between the light and the target catches
//! the moved light.

use pathspace_edit::{EditDocument, FrameEdits};
use pathspace_math::{Vec3, luminance};
use pathspace_render::{PathSettings, PerspectiveCamera, RenderScene, Sppm, SppmSettings};
use std::path::Path;
use std::sync::Arc;

fn scene() -> Arc<RenderScene> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/caustic-box.xml");
    Arc::new(RenderScene::new(
        pathspace_scene::io::load_mitsuba(&path, &[]).unwrap(),
    ))
}

/// The source region: a patch of directly lit floor.
const Q: Vec3 = Vec3::new(0.0, 0.0, 0.7);
const R: f32 = 0.15;

/// A document moving `filter`'s landings in Q by `d`.
fn retarget(scene: &RenderScene, filter: &str, d: Vec3) -> Arc<FrameEdits> {
    let text = format!(
        r#"{{"version": 1,
            "regions": {{"Q": {{"type": "sphere", "center": [{}, {}, {}], "radius": {R}}}}},
            "edits": [{{"type": "retarget", "name": "move", "region": "Q", "filter": "{filter}",
                        "transform": {{"translate": [{}, {}, {}]}}}}]}}"#,
        Q.x, Q.y, Q.z, d.x, d.y, d.z
    );
    let objects: Vec<String> = scene.scene.objects.iter().map(|o| o.name.clone()).collect();
    let doc = EditDocument::parse(&text, &objects).unwrap();
    Arc::new(FrameEdits::compile(&doc, 0.0, &|_| None).unwrap())
}

fn run(scene: &Arc<RenderScene>, edits: Option<Arc<FrameEdits>>) -> Sppm {
    let camera = PerspectiveCamera::new(&scene.scene.camera, 64, 48, 0.0);
    let settings = SppmSettings {
        records: 1 << 28,
        ..SppmSettings::new(PathSettings::from_mitsuba(12, 5), 100_000)
    };
    let mut s = Sppm::new(scene.clone(), camera, settings, 21, None).with_edits(edits);
    for _ in 0..3 {
        s.iterate();
    }
    s
}

/// Flux, flux-weighted centroid and standard error of the photons that came straight from the
/// spot light to the floor, landing within `within` of `at`.
fn direct(s: &Sppm, scene: &RenderScene, at: Vec3, within: f32) -> (f64, Vec3, f64) {
    let spot = scene.scene.find_object("key_spot").unwrap().0;
    let floor = scene.scene.find_object("floor").unwrap().0;
    let r = s.records().unwrap();
    let n = r.emitted() as f64;
    let (mut sum, mut sq, mut c) = (0.0f64, 0.0f64, Vec3::ZERO);
    for rec in r.iter() {
        let straight = rec.prefix.len() == 1 && rec.prefix[0].object() == spot;
        if straight && rec.object.0 == floor && (rec.position - at).length() <= within {
            let l = luminance(rec.power) as f64;
            sum += l;
            sq += l * l;
            c += rec.position * l as f32;
        }
    }
    (
        sum / n,
        c / sum.max(1e-30) as f32,
        ((sq - sum * sum / n).max(0.0)).sqrt() / n,
    )
}

const FILTER: &str = "L_key_spot X_floor@Q";

#[test]
fn an_identity_retarget_changes_nothing() {
    let scene = scene();
    let plain = run(&scene, None);
    let identity = run(&scene, Some(retarget(&scene, FILTER, Vec3::ZERO)));
    assert!(
        plain.image() == identity.image(),
        "identity retarget changed the image"
    );
}

#[test]
fn retargeting_moves_the_selected_landings_by_d_and_keeps_their_power() {
    let scene = scene();
    let d = Vec3::new(0.4, 0.0, -0.1);
    let before = run(&scene, None);
    let after = run(&scene, Some(retarget(&scene, FILTER, d)));
    let everywhere = f32::INFINITY;
    let (f_q, c_q, e_q) = direct(&before, &scene, Q, R);
    let (f0, c0, e0) = direct(&before, &scene, Q, everywhere);
    let (f1, c1, e1) = direct(&after, &scene, Q, everywhere);
    let (f_left, _, _) = direct(&after, &scene, Q, R * 0.8);
    eprintln!(
        "region flux {f_q:.4} ± {e_q:.4} at {c_q}; floor flux {f0:.4} ± {e0:.4} → {f1:.4} ± {e1:.4}; left in the region {f_left:.5}"
    );
    // The region is emptied (its centre is more than R · 0.8 from any target point).
    assert!(f_left < 0.01 * f_q, "{f_left} of {f_q} stayed");
    // Power is kept: the floor's direct flux is the same (the same photons, moved).
    let z = (f1 - f0) / (e0 * e0 + e1 * e1).sqrt();
    assert!(z.abs() < 4.0, "floor flux changed: z = {z:.2}");
    // The centroid moves by d times the moved share of the flux.
    let expected = c0 + d * (f_q / f0) as f32;
    assert!(
        (c1 - expected).length() < 0.1 * (d * (f_q / f0) as f32).length() + 1e-3,
        "centroid {c0} → {c1}, expected {expected}"
    );
    // Where they land now: around Q + d, with the region's own power.
    let (f_target, c_target, _) = direct(&after, &scene, Q + d, R * 1.05);
    let (f_was, _, _) = direct(&before, &scene, Q + d, R * 1.05);
    let moved = f_target - f_was;
    assert!((moved / f_q - 1.0).abs() < 0.1, "{moved} arrived of {f_q}");
    assert!(
        (c_target - (c_q + d)).length() < 0.05,
        "{c_target} vs {}",
        c_q + d
    );
}

#[test]
fn an_occluder_between_the_light_and_the_target_catches_the_moved_light() {
    let scene = scene();
    // Under the glass sphere: the re-aimed segments from the spot run into the sphere first.
    let d = Vec3::new(0.75, 0.0, -0.2) - Q;
    let before = run(&scene, None);
    let after = run(&scene, Some(retarget(&scene, FILTER, d)));
    let (f_q, _, _) = direct(&before, &scene, Q, R);
    let (f0, _, _) = direct(&before, &scene, Q, f32::INFINITY);
    let (f1, _, _) = direct(&after, &scene, Q, f32::INFINITY);
    eprintln!("floor flux {f0:.4} → {f1:.4}; the region held {f_q:.4}");
    // The moved light no longer reaches the floor directly...
    assert!(f0 - f1 > 0.8 * f_q, "{f0} → {f1}, region {f_q}");
    // ...it goes through the sphere: paths spot → sphere appear where there were fewer.
    let sphere = scene.scene.find_object("glass_sphere").unwrap().0;
    let count = |s: &Sppm| {
        s.records()
            .unwrap()
            .iter()
            .filter(|r| r.prefix.len() > 1 && r.prefix[1].object() == sphere)
            .count()
    };
    assert!(
        count(&after) > count(&before) + 1000,
        "{} vs {}",
        count(&after),
        count(&before)
    );
}

/// A colour edit replaces its paths' light by the recoloured light, in every estimator: with
/// scale 0 on the caustic class the edited image is the beauty image minus the caustic layer.
#[test]
fn colour_edits_recolour_their_class_in_every_estimator() {
    use pathspace_render::{Estimator, Layers, Session, SessionSettings};
    let scene = scene();
    let objects: Vec<String> = scene.scene.objects.iter().map(|o| o.name.clone()).collect();
    let doc = EditDocument::parse(
        r#"{"version": 1, "edits": [{"type": "color", "filter": "L S+ X E", "scale": 0}]}"#,
        &objects,
    )
    .unwrap();
    let edits = Arc::new(FrameEdits::compile(&doc, 0.0, &|_| None).unwrap());
    let camera = PerspectiveCamera::new(&scene.scene.camera, 48, 36, 0.0);
    let layer = Layers::new(vec!["caustic".into()], vec![edits.patterns[0].clone()]).unwrap();
    for estimator in [Estimator::Path, Estimator::Light, Estimator::Sppm] {
        let settings = SessionSettings {
            path: PathSettings::from_mitsuba(12, 5),
            photons: 20_000,
            records: 0,
            ..SessionSettings::new(estimator)
        };
        let mut edited = Session::new(scene.clone(), camera.clone(), None, settings);
        edited.set_edits(Some(edits.clone())).unwrap();
        let mut plain = Session::new(
            scene.clone(),
            camera.clone(),
            Some(Arc::new(layer.clone())),
            settings,
        );
        for _ in 0..3 {
            edited.iterate();
            plain.iterate();
        }
        let (beauty, layers) = plain.images();
        let e = edited.image();
        let mut removed = 0.0;
        for ((b, l), x) in beauty.pixels.iter().zip(&layers[0].1.pixels).zip(&e.pixels) {
            assert!((*b - *l - *x).abs().max_element() <= 1e-5 * b.max_element().max(1e-3));
            removed += luminance(*l);
        }
        assert!(
            estimator == Estimator::Path || removed > 0.0,
            "{estimator:?}: no caustic to remove"
        );
    }
}
