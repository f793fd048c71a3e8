//! The edit document: the example loads and round-trips, bad documents are reported with the
//! JSON path of the offending value, keyframes interpolate, and saving is atomic.

use pathspace_edit::{
    Anchor, ColorOp, EditDocument, EditKind, FrameEdit, FrameEdits, Location, Track,
};
use pathspace_math::{Rgb, Vec3, luminance};
use std::path::{Path, PathBuf};

/// The caustic box's object names, in id order.
fn objects() -> Vec<String> {
    [
        "floor",
        "ceiling",
        "back_wall",
        "left_wall",
        "right_wall",
        "mirror",
        "glass_sphere",
        "glass_bunny",
        "key_spot",
        "fill_light",
    ]
    .map(String::from)
    .to_vec()
}

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/examples/caustic-box.edits.json")
}

fn origin(name: &str) -> Option<Vec3> {
    objects()
        .iter()
        .position(|o| o == name)
        .map(|i| Vec3::new(i as f32, 0.0, 0.0))
}

#[test]
fn the_example_loads_round_trips_and_compiles() {
    let doc = EditDocument::load(&example(), &objects()).unwrap();
    assert_eq!(doc.regions.len(), 2);
    assert_eq!(doc.edits.len(), 3);
    assert!(!doc.edits[2].enabled);
    assert!(matches!(
        doc.edits[2].kind,
        EditKind::Retarget {
            anchor: Anchor::Object(_),
            ..
        }
    ));
    let again = EditDocument::parse(&doc.to_json().to_string(), &objects()).unwrap();
    assert_eq!(again, doc);
    let frame = FrameEdits::compile(&doc, 0.0, &origin).unwrap();
    // The disabled edit is left out; the others keep their order.
    assert_eq!(frame.edits.len(), 2);
    assert_eq!(frame.filters.len(), 2);
    assert_eq!(frame.edits[0].0, "move the bunny's caustic");
    // At t = 0 the retarget is the identity.
    let FrameEdit::Retarget {
        transform, anchor, ..
    } = &frame.edits[0].1
    else {
        panic!("a retarget")
    };
    assert_eq!(*anchor, Vec3::new(-0.75, 0.0, 0.04));
    let p = Vec3::new(-0.7, 0.0, 0.1);
    assert!((transform.transform_point3(p) - p).length() < 1e-6);
}

#[test]
fn keyframed_parameters_match_their_interpolation() {
    let doc = EditDocument::load(&example(), &objects()).unwrap();
    let EditKind::Retarget { transform, .. } = &doc.edits[0].kind else {
        unreachable!()
    };
    let p = Vec3::new(-0.75, 0.0, 0.04);
    for t in [0.0, 0.5, 1.0, 1.7, 2.0, 3.0] {
        let frame = FrameEdits::compile(&doc, t, &origin).unwrap();
        let FrameEdit::Retarget { transform: m, .. } = &frame.edits[0].1 else {
            unreachable!()
        };
        let moved = m.transform_point3(p) - p;
        assert!(
            (moved - transform.translate.at(t)).length() < 1e-5,
            "t = {t}"
        );
    }
    // Smooth between two keys eases in and out (smoothstep): half way at the middle, behind
    // the straight line early, ahead of it late.
    let half = transform.translate.at(1.0);
    assert!((half - Vec3::new(0.3, 0.0, 0.15)).length() < 1e-5, "{half}");
    let smoothstep = |u: f32| u * u * (3.0 - 2.0 * u);
    for t in [0.4f32, 1.6] {
        let x = transform.translate.at(t).x;
        assert!((x - 0.6 * smoothstep(t / 2.0)).abs() < 1e-5, "t = {t}: {x}");
    }
    let frame = FrameEdits::compile(&doc, 0.5, &origin).unwrap();
    let FrameEdit::Color(c) = &frame.edits[1].1 else {
        unreachable!()
    };
    assert!((c.hue - 10.0).abs() < 1e-5);
}

fn error_of(text: &str) -> (Location, String) {
    let e = EditDocument::parse(text, &objects()).unwrap_err();
    (e.location, e.message)
}

fn path(p: &str) -> Location {
    Location::Path(p.to_string())
}

#[test]
fn bad_documents_name_the_offending_value() {
    let edit = |body: &str| {
        format!(
            r#"{{"version": 1, "regions": {{"P": {{"type": "sphere", "center": [0,0,0], "radius": 1}}}},
                "edits": [{{"type": "color", "filter": "L X E"}}, {body}]}}"#
        )
    };
    let cases: Vec<(String, Location, &str)> = vec![
        (
            edit(
                r#"{"type": "retarget", "filter": "L X@P", "region": "P", "transform": {"tranlate": [1,0,0]}}"#,
            ),
            path("edits[1].transform.tranlate"),
            "did you mean 'translate'",
        ),
        (
            edit(r#"{"type": "color", "filter": "L S_glas X E"}"#),
            path("edits[1].filter"),
            "unknown object 'glas'",
        ),
        (
            edit(r#"{"type": "retarget", "filter": "L X@P", "region": "Q", "transform": {}}"#),
            path("edits[1].region"),
            "unknown region 'Q' (regions: P)",
        ),
        (
            edit(r#"{"type": "proxy", "object": "buny", "filter": "L X E", "transform": {}}"#),
            path("edits[1].object"),
            "unknown object 'buny'",
        ),
        (
            edit(
                r#"{"type": "color", "filter": "L X E", "scale": {"keys": [{"t": 1, "v": 1}, {"t": 0, "v": 2}]}}"#,
            ),
            path("edits[1].scale.keys[1].t"),
            "key times must increase",
        ),
        (
            edit(r#"{"type": "color", "filter": "L X E", "hue": "warm"}"#),
            path("edits[1].hue"),
            "expected a number, found a string",
        ),
        (
            edit(r#"{"type": "shear", "filter": "L X E"}"#),
            path("edits[1].type"),
            "unknown edit type 'shear'",
        ),
        (
            edit(r#"{"type": "retarget", "filter": "L X@P", "mode": "region", "transform": {}}"#),
            path("edits[1].region"),
            "needs the source region",
        ),
        (
            r#"{"version": 2, "edits": []}"#.to_string(),
            path("version"),
            "version 2 is not supported",
        ),
        (
            r#"{"version": 1, "regions": {"P": {"type": "sphere", "center": [0,0], "radius": 1}}}"#
                .to_string(),
            path("regions.P.center"),
            "expected [x, y, z]",
        ),
    ];
    for (text, at, msg) in cases {
        let (loc, m) = error_of(&text);
        assert_eq!(loc, at, "{m}");
        assert!(m.contains(msg), "{at:?}: '{m}' lacks '{msg}'");
    }
    // Syntax errors give line and column.
    let (loc, m) = error_of("{\n  \"version\": 1,\n  \"edits\": [,]\n}");
    assert_eq!(loc, Location::LineCol(3, 13), "{m}");
    // With a file, the message starts with it.
    let dir = std::env::temp_dir().join(format!("pathspace-edit-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("bad.edits.json");
    std::fs::write(&f, edit(r#"{"type": "color", "filter": "L S_glas X E"}"#)).unwrap();
    let text = EditDocument::load(&f, &objects()).unwrap_err().to_string();
    assert!(
        text.starts_with(&format!("{}: edits[1].filter: ", f.display())),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn saving_is_atomic_and_reloads_the_same_document() {
    let doc = EditDocument::load(&example(), &objects()).unwrap();
    let dir = std::env::temp_dir().join(format!("pathspace-edit-save-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("scene.edits.json");
    doc.save(&f).unwrap();
    assert_eq!(EditDocument::load(&f, &objects()).unwrap(), doc);
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn colour_operations_keep_grey_grey_and_luminance_under_saturation() {
    let op = |hue: f32, saturation: f32| ColorOp {
        scale: Vec3::ONE,
        offset: Vec3::ZERO,
        hue,
        saturation,
    };
    let grey = Rgb::splat(0.4);
    assert!((op(120.0, 1.0).apply(grey) - grey).length() < 1e-6);
    let c = Rgb::new(0.8, 0.3, 0.1);
    // Saturation changes colour, not luminance; 0 gives grey.
    let s0 = op(0.0, 0.0).apply(c);
    assert!((s0 - Rgb::splat(luminance(c))).length() < 1e-6);
    assert!((luminance(op(0.0, 1.7).apply(c)) - luminance(c)).abs() < 1e-6);
    // Three hue turns of 120° come back; one moves red towards green.
    let turned = op(120.0, 1.0).apply(op(120.0, 1.0).apply(op(120.0, 1.0).apply(c)));
    assert!((turned - c).length() < 1e-5);
    let red = op(120.0, 1.0).apply(Rgb::X);
    assert!(red.y > red.x && red.y > red.z, "{red}");
    let scaled = ColorOp {
        scale: Vec3::new(2.0, 1.0, 0.5),
        offset: Vec3::splat(0.1),
        ..op(0.0, 1.0)
    };
    assert!((scaled.apply(Rgb::ONE) - Rgb::new(2.1, 1.1, 0.6)).length() < 1e-6);
    let _ = Track::Constant(0.0f32);
}

/// The published JSON Schema (`docs/edits.schema.json`) and the loader accept the same fields:
/// every property the schema lists for an edit type, a region or a transform is known to the
/// loader, and every field the loader knows is in the schema.
#[test]
fn the_json_schema_lists_the_fields_the_loader_accepts() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/edits.schema.json");
    let schema: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let defs = &schema["$defs"];
    let props = |v: &serde_json::Value| -> Vec<String> {
        v["properties"]
            .as_object()
            .unwrap()
            .keys()
            .cloned()
            .collect()
    };
    // A valid document of each edit type, to which one more field is added.
    let bases = [
        (
            "retarget",
            r#"{"type": "retarget", "filter": "L X@P", "region": "P", "transform": {}}"#,
        ),
        ("color", r#"{"type": "color", "filter": "L X E"}"#),
        (
            "proxy",
            r#"{"type": "proxy", "filter": "L X E", "object": "floor", "transform": {}}"#,
        ),
        (
            "light_link",
            r#"{"type": "light_link", "light": "key_spot", "object": "floor"}"#,
        ),
        (
            "shadow_link",
            r#"{"type": "shadow_link", "light": "key_spot", "object": "floor"}"#,
        ),
        (
            "shadow_proxy",
            r#"{"type": "shadow_proxy", "object": "floor", "transform": {}}"#,
        ),
    ];
    let edits = defs["edit"]["oneOf"].as_array().unwrap();
    assert_eq!(edits.len(), bases.len());
    for (variant, (ty, base)) in edits.iter().zip(bases) {
        assert_eq!(variant["properties"]["type"]["const"], ty);
        let doc = |edit: &str| {
            format!(
                r#"{{"version": 1, "regions": {{"P": {{"type": "sphere", "center": [0, 0, 0], "radius": 1}}}},
                    "edits": [{edit}]}}"#
            )
        };
        EditDocument::parse(&doc(base), &objects()).unwrap();
        for field in props(variant) {
            let mut edit: serde_json::Value = serde_json::from_str(base).unwrap();
            if edit.get(&field).is_none() {
                edit[&field] = serde_json::json!(0);
            }
            let text = doc(&edit.to_string());
            if let Err(e) = EditDocument::parse(&text, &objects()) {
                assert!(
                    !e.message.contains("unknown field"),
                    "{ty}.{field} is in the schema but not known to the loader: {}",
                    e.message
                );
            }
        }
        // And a field the schema does not list is unknown to the loader.
        let mut edit: serde_json::Value = serde_json::from_str(base).unwrap();
        edit["colour"] = serde_json::json!(1);
        let e = EditDocument::parse(&doc(&edit.to_string()), &objects()).unwrap_err();
        assert!(e.message.contains("unknown field"), "{}", e.message);
    }
    let transform = props(&defs["transform"]);
    assert_eq!(
        transform,
        ["rotate", "scale", "translate"].map(String::from).to_vec()
    );
    let top = props(&schema);
    assert_eq!(
        top,
        ["edits", "regions", "scene", "version"]
            .map(String::from)
            .to_vec()
    );
    // The example uses only what the schema lists.
    let example: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(example()).unwrap()).unwrap();
    for e in example["edits"].as_array().unwrap() {
        let ty = e["type"].as_str().unwrap();
        let variant = edits
            .iter()
            .find(|v| v["properties"]["type"]["const"] == ty)
            .unwrap();
        for k in e.as_object().unwrap().keys() {
            assert!(
                props(variant).contains(k),
                "example field {ty}.{k} not in the schema"
            );
        }
    }
}

/// Light- and shadow-linking presets are proxy edits with the documented filters.
#[test]
fn linking_presets_expand_to_proxies_with_their_filters() {
    let text = r#"{"version": 1, "edits": [
        {"type": "light_link", "light": "key_spot", "object": "glass_bunny"},
        {"type": "shadow_link", "light": "fill_light", "object": "glass_sphere", "name": "no shadow"},
        {"type": "shadow_proxy", "object": "glass_bunny", "transform": {"translate": [0.3, 0, 0]}}]}"#;
    let doc = EditDocument::parse(text, &objects()).unwrap();
    let filters: Vec<&str> = doc.edits.iter().map(|e| e.filter.text.as_str()).collect();
    assert_eq!(
        filters,
        [
            "L_{key_spot} X_{glass_bunny}",
            "L_{fill_light} X_!{glass_sphere}",
            "L X_!{glass_bunny} E"
        ]
    );
    assert!(
        doc.edits
            .iter()
            .all(|e| matches!(e.kind, EditKind::Proxy { .. }))
    );
    assert_eq!(doc.edits[1].name, "no shadow");
    let (loc, msg) = error_of(
        r#"{"version": 1, "edits": [{"type": "shadow_link", "light": "sun", "object": "floor"}]}"#,
    );
    assert_eq!(
        (loc, msg.as_str()),
        (path("edits[0].light"), "unknown object 'sun'")
    );
}
