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
    let (names, lights) = (
        pathspace_scene::scene_names(&scene.scene, &[]),
        pathspace_scene::light_objects(&scene.scene),
    );
    let doc = EditDocument::parse(&text, &names, &lights).unwrap();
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
    let (names, lights) = (
        pathspace_scene::scene_names(&scene.scene, &[]),
        pathspace_scene::light_objects(&scene.scene),
    );
    let doc = EditDocument::parse(
        r#"{"version": 1, "edits": [{"type": "color", "filter": "L S+ X E", "scale": 0}]}"#,
        &names,
        &lights,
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

/// A document from its text, compiled at `t`.
fn compile(scene: &RenderScene, text: &str, t: f32) -> Arc<FrameEdits> {
    let (names, lights) = (
        pathspace_scene::scene_names(&scene.scene, &[]),
        pathspace_scene::light_objects(&scene.scene),
    );
    let doc = EditDocument::parse(text, &names, &lights).unwrap();
    Arc::new(FrameEdits::compile(&doc, t, &|_| None).unwrap())
}

/// Retargets apply one after another in stack order (paper §5.3: they do not commute): A
/// moves Q's light into region Q2 and B moves Q2's light on by d2. In the order A, B the light
/// from Q ends at Q + d1 + d2; in the order B, A, B has already been tested when A moves it,
/// so it stays at Q + d1.
#[test]
fn retargets_apply_in_stack_order() {
    let scene = scene();
    let (d1, d2) = (Vec3::new(0.4, 0.0, -0.1), Vec3::new(0.0, 0.0, 0.5));
    let q2 = Q + d1;
    let a = format!(
        r#"{{"type": "retarget", "name": "A", "region": "Q", "filter": "L_key_spot X_floor@Q",
             "transform": {{"translate": [{}, {}, {}]}}}}"#,
        d1.x, d1.y, d1.z
    );
    let b = format!(
        r#"{{"type": "retarget", "name": "B", "region": "Q2", "filter": "L_key_spot X_floor@Q2",
             "transform": {{"translate": [{}, {}, {}]}}}}"#,
        d2.x, d2.y, d2.z
    );
    let doc = |first: &str, second: &str| {
        let text = format!(
            r#"{{"version": 1,
                "regions": {{"Q": {{"type": "sphere", "center": [{}, {}, {}], "radius": {R}}},
                            "Q2": {{"type": "sphere", "center": [{}, {}, {}], "radius": 0.2}}}},
                "edits": [{first}, {second}]}}"#,
            Q.x, Q.y, Q.z, q2.x, q2.y, q2.z
        );
        compile(&scene, &text, 0.0)
    };
    let before = run(&scene, None);
    let ab = run(&scene, Some(doc(&a, &b)));
    let ba = run(&scene, Some(doc(&b, &a)));
    let (f_q, _, _) = direct(&before, &scene, Q, R);
    let near = |s: &Sppm, p: Vec3| direct(s, &scene, p, R * 1.05).0;
    eprintln!(
        "Q held {f_q:.4}; at Q+d1: A,B {:.4}, B,A {:.4}; at Q+d1+d2: A,B {:.4}, B,A {:.4}",
        near(&ab, q2),
        near(&ba, q2),
        near(&ab, q2 + d2),
        near(&ba, q2 + d2)
    );
    // B, A: Q's light rests at Q + d1 (Q2's own light has gone on to Q2 + d2).
    assert!(
        near(&ba, q2) > 0.9 * f_q,
        "B, A left {} at Q + d1",
        near(&ba, q2)
    );
    // A, B: nothing rests at Q + d1, and Q's light has arrived at Q + d1 + d2 as well.
    assert!(
        near(&ab, q2) < 0.02 * f_q,
        "A, B left {} at Q + d1",
        near(&ab, q2)
    );
    assert!(
        near(&ab, q2 + d2) - near(&ba, q2 + d2) > 0.9 * f_q,
        "A, B brought {} to Q + d1 + d2, B, A {}",
        near(&ab, q2 + d2),
        near(&ba, q2 + d2)
    );
    assert!(ab.image() != ba.image());
}

/// A bent segment is traced along its curve: with the control point on the straight segment
/// the photons land where the straight retarget puts them; with the control point inside the
/// glass sphere the curve runs into it and the sphere catches the light.
#[test]
fn bent_retargets_follow_their_curve() {
    let scene = scene();
    let d = Vec3::new(0.4, 0.0, -0.1);
    let spot = Vec3::new(0.1, 2.9, 0.9);
    let doc = |bend: &str| {
        let text = format!(
            r#"{{"version": 1,
                "regions": {{"Q": {{"type": "sphere", "center": [{}, {}, {}], "radius": {R}}}}},
                "edits": [{{"type": "retarget", "name": "move", "region": "Q",
                            "filter": "{FILTER}", "transform": {{"translate": [{}, {}, {}]}}{bend}}}]}}"#,
            Q.x, Q.y, Q.z, d.x, d.y, d.z
        );
        compile(&scene, &text, 0.0)
    };
    let on_line = (spot + Q + d) * 0.5;
    let straight = run(&scene, Some(doc("")));
    let along = run(
        &scene,
        Some(doc(&format!(
            r#", "bend": {{"control": [{}, {}, {}], "segments": 8}}"#,
            on_line.x, on_line.y, on_line.z
        ))),
    );
    let through = run(
        &scene,
        Some(doc(
            r#", "bend": {"control": [0.75, 0.5, -0.2], "segments": 8}"#,
        )),
    );
    let (f_s, c_s, e_s) = direct(&straight, &scene, Q + d, R * 1.2);
    let (f_a, c_a, e_a) = direct(&along, &scene, Q + d, R * 1.2);
    let (f_t, _, _) = direct(&through, &scene, Q + d, R * 1.2);
    eprintln!(
        "at the target: straight {f_s:.4} at {c_s}, bent along {f_a:.4} at {c_a}, bent through the sphere {f_t:.4}"
    );
    // The control point lies on the segment only for the region's centre, so the curve
    // bends slightly for the rest: same flux, nearly the same place.
    assert!((f_a - f_s).abs() < 4.0 * (e_s * e_s + e_a * e_a).sqrt() + 0.02 * f_s);
    assert!((c_a - c_s).length() < 0.02, "{c_a} vs {c_s}");
    let (f_q, _, _) = direct(&run(&scene, None), &scene, Q, R);
    assert!(
        f_s - f_t > 0.8 * f_q,
        "the sphere caught {} of {f_q}",
        f_s - f_t
    );
}

/// Keyframed parameters: a document rendered at time t is the document with every track
/// replaced by its value at t (bit-identical images), and the values at the keys are the keys.
#[test]
fn keyframed_edits_render_their_interpolated_parameters() {
    let scene = scene();
    let d = Vec3::new(0.4, 0.0, -0.1);
    let keyed = format!(
        r#"{{"version": 1,
            "regions": {{"Q": {{"type": "sphere", "center": [{}, {}, {}], "radius": {R}}}}},
            "edits": [{{"type": "retarget", "name": "move", "region": "Q", "filter": "{FILTER}",
                        "transform": {{"translate": {{"keys": [{{"t": 0, "v": [0, 0, 0]}},
                                                              {{"t": 2, "v": [{}, {}, {}]}}],
                                                     "interp": "smooth"}}}}}},
                      {{"type": "color", "name": "tint", "filter": "L S+ X E",
                        "scale": {{"keys": [{{"t": 0, "v": 1}}, {{"t": 2, "v": 3}}]}}}}]}}"#,
        Q.x, Q.y, Q.z, d.x, d.y, d.z
    );
    let fixed = |v: Vec3, scale: f32| {
        format!(
            r#"{{"version": 1,
                "regions": {{"Q": {{"type": "sphere", "center": [{}, {}, {}], "radius": {R}}}}},
                "edits": [{{"type": "retarget", "name": "move", "region": "Q", "filter": "{FILTER}",
                            "transform": {{"translate": [{}, {}, {}]}}}},
                          {{"type": "color", "name": "tint", "filter": "L S+ X E", "scale": {scale}}}]}}"#,
            Q.x, Q.y, Q.z, v.x, v.y, v.z
        )
    };
    use pathspace_render::{Estimator, Session, SessionSettings};
    let camera = PerspectiveCamera::new(&scene.scene.camera, 48, 36, 0.0);
    let render = |e: Arc<FrameEdits>| {
        let settings = SessionSettings {
            path: PathSettings::from_mitsuba(12, 5),
            photons: 20_000,
            records: 0,
            ..SessionSettings::new(Estimator::Sppm)
        };
        let mut s = Session::new(scene.clone(), camera.clone(), None, settings);
        s.set_edits(Some(e)).unwrap();
        for _ in 0..2 {
            s.iterate();
        }
        s.image()
    };
    for t in [0.0f32, 0.7, 1.0, 2.0, 2.5] {
        // Smoothstep for the translation, linear for the scale.
        let u = (t / 2.0).clamp(0.0, 1.0);
        let (v, scale) = (d * (u * u * (3.0 - 2.0 * u)), 1.0 + 2.0 * u);
        let at_t = compile(&scene, &keyed, t);
        let constant = compile(&scene, &fixed(v, scale), t);
        use pathspace_edit::FrameEdit::{Color, Retarget};
        let (Retarget { transform: a, .. }, Retarget { transform: b, .. }) =
            (&at_t.edits[0].1, &constant.edits[0].1)
        else {
            unreachable!()
        };
        assert!(a.abs_diff_eq(*b, 1e-6), "t = {t}: {a} vs {b}");
        assert!(
            matches!((&at_t.edits[1].1, &constant.edits[1].1), (Color(x), Color(y)) if x == y),
            "t = {t}: colour"
        );
        // Between keys the curve's value may differ from the printed one in the last bit.
        if t != 0.7 {
            assert!(render(at_t) == render(constant), "t = {t}: images differ");
        }
    }
}

/// Colour edits compose in stack order where their filters overlap: scale 0.5 on every path
/// then offset 0.1 on what the mirror shows gives 0.5 c + 0.1 on the overlap, the other order
/// 0.5 (c + 0.1); paths only the first matches are the same either way.
#[test]
fn overlapping_colour_edits_compose_in_stack_order() {
    use pathspace_render::{Estimator, Layers, Session, SessionSettings};
    let scene = scene();
    let half = r#"{"type": "color", "name": "half", "filter": "L X* E", "scale": 0.5}"#;
    let lift = r#"{"type": "color", "name": "lift", "filter": "L X* S^R_mirror E", "offset": 0.1}"#;
    let doc = |a: &str, b: &str| {
        compile(
            &scene,
            &format!(r#"{{"version": 1, "edits": [{a}, {b}]}}"#),
            0.0,
        )
    };
    let camera = PerspectiveCamera::new(&scene.scene.camera, 48, 36, 0.0);
    let settings = SessionSettings {
        path: PathSettings::from_mitsuba(12, 5),
        ..SessionSettings::new(Estimator::Path)
    };
    let render = |edits: Option<Arc<FrameEdits>>, layers: Option<Arc<Layers>>| {
        let mut s = Session::new(scene.clone(), camera.clone(), layers, settings);
        s.set_edits(edits).unwrap();
        for _ in 0..4 {
            s.iterate();
        }
        s.images()
    };
    let lifted = doc(half, lift);
    let layer = Layers::new(vec!["lift".into()], vec![lifted.patterns[1].clone()]).unwrap();
    let (plain, layers) = render(None, Some(Arc::new(layer)));
    let (ab, _) = render(Some(lifted), None);
    let (ba, _) = render(Some(doc(lift, half)), None);
    let mut overlap = 0;
    for i in 0..plain.pixels.len() {
        let (c, l) = (plain.pixels[i], layers[0].1.pixels[i]);
        let expected = if l == pathspace_math::Rgb::ZERO {
            // Outside the mirror's light only `half` applies, in either order: 0.5 c.
            for (order, v) in [("half, lift", ab.pixels[i]), ("lift, half", ba.pixels[i])] {
                assert!(
                    (v - c * 0.5).abs().max_element() < 1e-5,
                    "{order}: pixel {i} is {v}, expected {}",
                    c * 0.5
                );
            }
            pathspace_math::Rgb::ZERO
        } else {
            overlap += 1;
            // Half, then lift: 0.5 c + 0.1; lift, then half: 0.5 (c + 0.1) on the overlap.
            let (x, y) = (
                (c - l) * 0.5 + l * 0.5 + 0.1,
                (c - l) * 0.5 + (l + 0.1) * 0.5,
            );
            assert!(
                (ab.pixels[i] - x).abs().max_element() < 1e-5,
                "{i}: {} vs {x}",
                ab.pixels[i]
            );
            assert!(
                (ba.pixels[i] - y).abs().max_element() < 1e-5,
                "{i}: {} vs {y}",
                ba.pixels[i]
            );
            pathspace_math::Rgb::splat(0.05)
        };
        assert!(
            (ab.pixels[i] - ba.pixels[i] - expected).abs().max_element() < 1e-5,
            "pixel {i}"
        );
    }
    assert!(overlap > 50, "{overlap} pixels with light of both edits");
}

/// The vertex a retarget moves is tested once per lobe of its BSDF, so a filter may give it an
/// event or a lobe kind: on the glossy floor (`D^R + G^R`), `X_floor@Q`, `D^R_floor@Q` and
/// `G_floor@Q` move the same photons (bit-identical images), and a kind the floor does not
/// have (`S_floor@Q`) moves none.
#[test]
fn the_moved_vertex_may_name_an_event_or_a_lobe_kind() {
    let scene = scene();
    let d = Vec3::new(0.5, 0.0, 0.2);
    let image = |filter: &str| run(&scene, Some(retarget(&scene, filter, d))).image();
    let reference = image("L_key_spot X_floor@Q");
    assert!(
        reference != run(&scene, None).image(),
        "the retarget moved nothing"
    );
    for filter in ["L_key_spot D^R_floor@Q", "L_key_spot G_floor@Q"] {
        assert!(image(filter) == reference, "'{filter}' moved other photons");
    }
    assert!(image("L_key_spot S_floor@Q") == run(&scene, None).image());
}

/// The bundled example's eye-side edit (an LPE, `C <R S 'mirror'> <R D 'back_wall'>`, whose
/// moved vertex has an event) changes what the mirror shows, and nothing the mirror does not.
#[test]
fn the_bundled_eye_side_example_changes_the_reflection() {
    let scene = scene();
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/examples/caustic-box.edits.json");
    let text = std::fs::read_to_string(path).unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let edits = doc["edits"].as_array_mut().unwrap();
    let eye = edits.iter().position(|e| e["side"] == "eye").unwrap();
    let mut only = edits[eye].clone();
    only["enabled"] = serde_json::Value::Bool(true);
    *edits = vec![only];
    let frame = {
        let (names, lights) = (
            pathspace_scene::scene_names(&scene.scene, &[]),
            pathspace_scene::light_objects(&scene.scene),
        );
        let doc = EditDocument::parse(&doc.to_string(), &names, &lights).unwrap();
        let origin = |n: &str| scene.scene.object_center(scene.scene.find_object(n)?);
        Arc::new(FrameEdits::compile(&doc, 0.0, &origin).unwrap())
    };
    let (plain, edited) = (run(&scene, None).image(), run(&scene, Some(frame)).image());
    let mirror = crate::agree::object_mask(&scene, (64, 48), Some("mirror"), &|_| true);
    let changed = (plain.pixels.iter().zip(&edited.pixels).zip(&mirror))
        .filter(|((a, b), m)| **m && a != b)
        .count();
    let inside = mirror.iter().filter(|m| **m).count();
    assert!(
        changed * 2 > inside,
        "{changed} of {inside} mirror pixels changed"
    );
}
