//! The edit document: the example loads and round-trips, bad documents are reported with the
//! JSON path of the offending value, keyframes interpolate, and saving is atomic.

use pathspace_edit::{
    Anchor, ColorOp, EditDocument, EditError, EditKind, FrameEdit, FrameEdits, Location, ObjectRef,
    Track,
};
use pathspace_math::{Rgb, Vec3, luminance};
use pathspace_paths::Names;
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

/// The caustic box's names (no light classes: it has no environment light).
fn names() -> Names {
    Names::new(objects(), vec![])
}

/// Its lights: the spot and the area light.
const LIGHTS: [u32; 2] = [8, 9];

fn parse(text: &str) -> Result<EditDocument, EditError> {
    EditDocument::parse(text, &names(), &LIGHTS)
}

fn load(path: &Path) -> Result<EditDocument, EditError> {
    EditDocument::load(path, &names(), &LIGHTS)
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
    let doc = load(&example()).unwrap();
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
    let again = parse(&doc.to_json().to_string()).unwrap();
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
    let doc = load(&example()).unwrap();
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
    let e = parse(text).unwrap_err();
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
    let text = load(&f).unwrap_err().to_string();
    assert!(
        text.starts_with(&format!("{}: edits[1].filter: ", f.display())),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn saving_is_atomic_and_reloads_the_same_document() {
    let doc = load(&example()).unwrap();
    let dir = std::env::temp_dir().join(format!("pathspace-edit-save-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("scene.edits.json");
    doc.save(&f).unwrap();
    assert_eq!(load(&f).unwrap(), doc);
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
    assert!((luminance(op(0.0, 1.2).apply(c)) - luminance(c)).abs() < 1e-6);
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

#[test]
fn colour_operations_never_make_negative_light() {
    // Saturation above 1 pushes a weak channel below 0 (blue: 0.39 - 1.5 × 0.29), and a hue
    // rotation of a saturated colour leaves the RGB cube; both are clamped to 0.
    let c = Rgb::new(0.8, 0.3, 0.1);
    for (hue, saturation, offset) in [(0.0, 1.5, 0.0), (20.0, 1.0, 0.0), (-20.0, 3.0, -0.2)] {
        let op = ColorOp {
            scale: Vec3::ONE,
            offset: Vec3::splat(offset),
            hue,
            saturation,
        };
        for x in [c, Rgb::X, Rgb::Y, Rgb::Z, Rgb::new(1e-3, 0.0, 5.0)] {
            let out = op.apply(x);
            assert!(out.min_element() >= 0.0, "{op:?} {x} -> {out}");
        }
    }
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
        parse(&doc(base)).unwrap();
        for field in props(variant) {
            let mut edit: serde_json::Value = serde_json::from_str(base).unwrap();
            if edit.get(&field).is_none() {
                edit[&field] = serde_json::json!(0);
            }
            let text = doc(&edit.to_string());
            if let Err(e) = parse(&text) {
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
        let e = parse(&doc(&edit.to_string())).unwrap_err();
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

fn pretty(doc: &EditDocument) -> String {
    serde_json::to_string_pretty(&doc.to_json()).unwrap()
}

/// Light- and shadow-linking presets stay presets: they load as their own kinds with their
/// documented filters, compile to their own frame edits (the shadow proxy to a proxy), and
/// round-trip through saving exactly.
#[test]
fn linking_presets_stay_presets_and_round_trip() {
    let text = r#"{"version": 1, "edits": [
        {"type": "light_link", "light": "key_spot", "object": "glass_bunny"},
        {"type": "shadow_link", "light": "9", "object": "glass_sphere", "name": "no shadow"},
        {"type": "shadow_proxy", "object": "glass_bunny", "enabled": false,
         "transform": {"translate": {"keys": [{"t": 0, "v": [0, 0, 0]}, {"t": 2, "v": [0.3, 0, 0.1]}],
                                     "interp": "smooth"}, "rotate": [0, 25, 0]}}]}"#;
    let doc = parse(text).unwrap();
    let filters: Vec<&str> = doc.edits.iter().map(|e| e.filter.text.as_str()).collect();
    assert_eq!(
        filters,
        [
            "L_{key_spot} X_{glass_bunny}",
            "L_{9}",
            "L X_!{glass_bunny} E"
        ]
    );
    let r = |name: &str, id: u32| ObjectRef {
        name: name.into(),
        id,
    };
    assert_eq!(
        doc.edits[0].kind,
        EditKind::LightLink {
            light: r("key_spot", 8),
            object: r("glass_bunny", 7)
        }
    );
    assert_eq!(
        doc.edits[1].kind,
        EditKind::ShadowLink {
            light: r("9", 9),
            object: r("glass_sphere", 6)
        }
    );
    assert!(matches!(doc.edits[2].kind, EditKind::ShadowProxy { .. }));
    assert_eq!(
        [&doc.edits[0].name, &doc.edits[1].name, &doc.edits[2].name],
        [
            "light_link glass_bunny",
            "no shadow",
            "shadow_proxy glass_bunny"
        ]
    );
    // Written as the user wrote them: no filter, no proxy, no vanishing scale.
    let json = doc.to_json();
    assert_eq!(
        json["edits"][0],
        serde_json::json!({"type": "light_link", "name": "light_link glass_bunny",
                           "enabled": true, "light": "key_spot", "object": "glass_bunny"})
    );
    assert_eq!(json["edits"][1]["light"], "9");
    assert_eq!(json["edits"][2]["type"], "shadow_proxy");
    // parse ∘ to_json is the identity, and the JSON is bit-for-bit stable from the first save.
    let again = parse(&pretty(&doc)).unwrap();
    assert_eq!(again, doc);
    assert_eq!(pretty(&again), pretty(&doc));
    let third = parse(&pretty(&again)).unwrap();
    assert_eq!(pretty(&third), pretty(&again));

    let mut on = doc.clone();
    on.edits[2].enabled = true;
    let frame = FrameEdits::compile(&on, 1.0, &origin).unwrap();
    let kinds: Vec<&FrameEdit> = frame.edits.iter().map(|(_, e)| e).collect();
    assert_eq!(
        *kinds[0],
        FrameEdit::LightLink {
            light: 8,
            object: 7
        }
    );
    assert_eq!(
        *kinds[1],
        FrameEdit::ShadowLink {
            light: 9,
            object: 6
        }
    );
    let FrameEdit::Proxy { object, transform } = kinds[2] else {
        panic!("a shadow proxy compiles to a proxy: {:?}", kinds[2])
    };
    assert_eq!(object, "glass_bunny");
    let o = origin("glass_bunny").unwrap();
    assert!((transform.transform_point3(o) - (o + Vec3::new(0.15, 0.0, 0.05))).length() < 1e-5);
    let expected = |f: &str| pathspace_paths::parse(f, &names()).unwrap();
    assert_eq!(frame.patterns[0], expected("L_key_spot X_glass_bunny"));
    assert_eq!(frame.patterns[1], expected("L_fill_light"));
    assert_eq!(frame.patterns[2], expected("L X_!glass_bunny E"));
    assert_eq!(frame.filters.len(), 3);
}

/// Every edit type and region shape survives save and load, bit for bit after a second round.
#[test]
fn every_edit_type_round_trips_through_save() {
    let text = r#"{"version": 1,
        "regions": {"P": {"type": "sphere", "center": [0.1, 0.2, 0.3], "radius": {"keys": [{"t": 0, "v": 0.3}, {"t": 1.5, "v": 0.7}]}},
                    "B": {"type": "box", "center": [0, 1, 0], "half": 0.25, "rotate": [0, 45, 0]}},
        "edits": [
        {"type": "retarget", "filter": "L S+ X@P", "region": "P", "side": "light", "mode": "region",
         "anchor": {"object": "mirror"}, "transform": {"translate": [0.1, 0, 0], "scale": 2},
         "bend": {"control": [0, 1, 0], "segments": 12}},
        {"type": "retarget", "filter": "C <R S 'mirror'> D", "syntax": "lpe", "side": "eye",
         "mode": "all", "anchor": [1, 2, 3], "transform": {"rotate": [0, 10, 0]}},
        {"type": "color", "filter": "L X@B E", "scale": [1, 0.5, 0.25], "offset": 0.1,
         "hue": {"keys": [{"t": 0, "v": 0}, {"t": 1, "v": 30}], "interp": "smooth"}, "saturation": 1.2},
        {"type": "proxy", "filter": "L X_!{glass_sphere} E", "object": "6", "transform": {}},
        {"type": "light_link", "light": "key_spot", "object": "floor", "enabled": false},
        {"type": "shadow_link", "light": "fill_light", "object": "glass_bunny"},
        {"type": "shadow_proxy", "object": "glass_sphere", "transform": {"translate": [0, 0, -0.2]}}]}"#;
    let doc = parse(text).unwrap();
    let dir = std::env::temp_dir().join(format!("pathspace-edit-trip-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("a.edits.json");
    doc.save(&f).unwrap();
    let first = std::fs::read(&f).unwrap();
    let back = load(&f).unwrap();
    assert_eq!(back, doc);
    back.save(&f).unwrap();
    assert_eq!(std::fs::read(&f).unwrap(), first);
    std::fs::remove_dir_all(&dir).unwrap();
}

fn assert_error(text: &str, at: &str, msg: &str) {
    let e = parse(text).unwrap_err();
    assert_eq!(e.location, path(at), "{}", e.message);
    assert!(
        e.message.contains(msg),
        "{at}: '{}' lacks '{msg}'",
        e.message
    );
}

fn one_edit(edit: &str) -> String {
    format!(
        r#"{{"version": 1, "regions": {{"P": {{"type": "sphere", "center": [0,0,0], "radius": 1}}}},
            "edits": [{edit}]}}"#
    )
}

#[test]
fn linking_presets_need_a_light() {
    for ty in ["light_link", "shadow_link"] {
        assert_error(
            &one_edit(&format!(
                r#"{{"type": "{ty}", "light": "floor", "object": "mirror"}}"#
            )),
            "edits[0].light",
            "'floor' is not a light (expected an emitter: key_spot, fill_light)",
        );
        assert_error(
            &one_edit(&format!(
                r#"{{"type": "{ty}", "light": "sun", "object": "floor"}}"#
            )),
            "edits[0].light",
            "unknown object 'sun'",
        );
        assert_error(
            &one_edit(&format!(r#"{{"type": "{ty}", "object": "floor"}}"#)),
            "edits[0].light",
            "missing: the name of a light",
        );
        // A preset's filter is fixed.
        assert_error(
            &one_edit(&format!(
                r#"{{"type": "{ty}", "light": "key_spot", "object": "floor", "filter": "L X E"}}"#
            )),
            "edits[0].filter",
            "unknown field 'filter'",
        );
    }
    // The light may be named by id; the emitter lists of the scene decide.
    parse(&one_edit(
        r#"{"type": "light_link", "light": "8", "object": "floor"}"#,
    ))
    .unwrap();
    let e = EditDocument::parse(
        &one_edit(r#"{"type": "light_link", "light": "key_spot", "object": "floor"}"#),
        &names(),
        &[],
    )
    .unwrap_err();
    assert!(e.message.contains("the scene has none"), "{}", e.message);
}

#[test]
fn region_sizes_must_be_positive() {
    let region = |r: &str| format!(r#"{{"version": 1, "regions": {{"R": {r}}}}}"#);
    for (r, at) in [
        (
            r#"{"type": "sphere", "center": [0,0,0], "radius": -1}"#,
            "regions.R.radius",
        ),
        (
            r#"{"type": "sphere", "center": [0,0,0], "radius": 0}"#,
            "regions.R.radius",
        ),
        (
            r#"{"type": "sphere", "center": [0,0,0], "radius": {"keys": [{"t": 0, "v": 1}, {"t": 1, "v": -0.5}]}}"#,
            "regions.R.radius.keys[1].v",
        ),
        (
            r#"{"type": "box", "center": [0,0,0], "half": [1, 0, 1]}"#,
            "regions.R.half[1]",
        ),
        (
            r#"{"type": "box", "center": [0,0,0], "half": -2}"#,
            "regions.R.half",
        ),
        (
            r#"{"type": "box", "center": [0,0,0], "half": {"keys": [{"t": 0, "v": [1, 1, -1]}]}}"#,
            "regions.R.half.keys[0].v[2]",
        ),
    ] {
        assert_error(&region(r), at, "expected a positive number");
    }
    assert_error(
        &region(r#"{"type": "sphere", "center": [0,0,0], "radius": 1e39}"#),
        "regions.R.radius",
        "must be a finite number within ±1e9",
    );
}

#[test]
fn numbers_must_be_finite_and_within_the_limit() {
    let msg = "must be a finite number within ±1e9";
    for (edit, at) in [
        (
            r#"{"type": "proxy", "filter": "L X E", "object": "floor", "transform": {"translate": [1e300, 0, 0]}}"#,
            "edits[0].transform.translate[0]",
        ),
        (
            r#"{"type": "shadow_proxy", "object": "floor", "transform": {"scale": -1e39}}"#,
            "edits[0].transform.scale",
        ),
        (
            r#"{"type": "color", "filter": "L X E", "scale": {"keys": [{"t": 1e300, "v": 1}]}}"#,
            "edits[0].scale.keys[0].t",
        ),
        (
            r#"{"type": "color", "filter": "L X E", "scale": 1e300}"#,
            "edits[0].scale",
        ),
        (
            r#"{"type": "color", "filter": "L X E", "offset": [0, -1e300, 0]}"#,
            "edits[0].offset[1]",
        ),
        (
            r#"{"type": "color", "filter": "L X E", "hue": 3.5e38}"#,
            "edits[0].hue",
        ),
        (
            r#"{"type": "color", "filter": "L X E", "scale": 1.1e9}"#,
            "edits[0].scale",
        ),
        (
            r#"{"type": "proxy", "filter": "L X E", "object": "floor", "transform": {"translate": [3e38, 0, 0]}}"#,
            "edits[0].transform.translate[0]",
        ),
    ] {
        assert_error(&one_edit(edit), at, msg);
    }
    // The limit itself is fine.
    parse(&one_edit(
        r#"{"type": "color", "filter": "L X E", "hue": 1e9}"#,
    ))
    .unwrap();
}

#[test]
fn non_finite_times_are_errors_not_panics() {
    let doc = load(&example()).unwrap();
    for t in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let e = FrameEdits::compile(&doc, t, &origin).unwrap_err();
        assert_eq!(e.location, path("(time)"));
        assert!(e.message.contains("finite"), "{}", e.message);
    }
    // The tracks themselves hold a value at any time.
    let EditKind::Retarget { transform, .. } = &doc.edits[0].kind else {
        unreachable!()
    };
    assert!(transform.translate.is_animated());
    assert_eq!(
        transform.translate.at(f32::NAN),
        transform.translate.at(0.0)
    );
}

/// A light-side retarget moves its filter's last vertex, an eye-side one its first: filters
/// where that vertex is the light or the eye are rejected, events and kinds on it are not.
#[test]
fn retargets_must_move_a_vertex_that_can_move() {
    let retarget = |side: &str, filter: &str, syntax: &str| {
        one_edit(&format!(
            r#"{{"type": "retarget", "side": "{side}", "mode": "all", "anchor": [0, 0, 0],
                "filter": "{filter}", "syntax": "{syntax}", "transform": {{}}}}"#
        ))
    };
    for (side, filter, syntax, msg) in [
        ("light", "L S E", "heckbert", "can end with the eye (E)"),
        (
            "light",
            "L_key_spot",
            "heckbert",
            "can end with a light (L)",
        ),
        ("light", "L S*", "heckbert", "can end with a light (L)"),
        ("light", "C S L", "lpe", "can end with the eye (E)"),
        (
            "eye",
            "L S^R_mirror E",
            "heckbert",
            "can start with a light (L)",
        ),
        ("eye", "S* E", "heckbert", "can start with the eye (E)"),
    ] {
        assert_error(&retarget(side, filter, syntax), "edits[0].filter", msg);
    }
    for (side, filter, syntax) in [
        ("light", "L S+ X@P", "heckbert"),
        ("light", "L S^T_glass_sphere D^R", "heckbert"),
        ("light", "S+ X", "heckbert"),
        ("eye", "X@P S^R_mirror E", "heckbert"),
        ("eye", "S^R_mirror E", "heckbert"),
        ("eye", "C <R S 'mirror'> D", "lpe"),
    ] {
        parse(&retarget(side, filter, syntax)).unwrap_or_else(|e| panic!("{filter}: {e}"));
    }
}

/// Filters in edit documents know the scene's light classes (`O`: emissive surfaces, `B`:
/// environment lights) as `--layer` does: both come from `pathspace_scene::scene_names`, which
/// also says which objects are lights.
#[test]
fn lpe_light_classes_and_lights_come_from_the_scene() {
    let scene = pathspace_scene::io::load_mitsuba_str(
        r#"<scene version="3.0.0">
            <shape type="rectangle" id="floor"/>
            <shape type="rectangle" id="lamp">
                <emitter type="area"><rgb name="radiance" value="5"/></emitter>
            </shape>
            <emitter type="point" id="bulb"><rgb name="intensity" value="10"/></emitter>
            <emitter type="spot" id="key"><rgb name="intensity" value="10"/></emitter>
            <emitter type="constant" id="sky"><rgb name="radiance" value="0.5"/></emitter>
        </scene>"#,
        Path::new("/nonexistent/scene.xml"),
        &[],
    )
    .unwrap();
    let names = pathspace_scene::scene_names(&scene, &[]);
    let lights = pathspace_scene::light_objects(&scene);
    assert_eq!(lights, [1, 2, 3, 4]);
    let text = r#"{"version": 1,
        "regions": {"P": {"type": "sphere", "center": [0, 0, 0], "radius": 1}},
        "edits": [
        {"type": "color", "filter": "C D O", "syntax": "lpe", "scale": 2},
        {"type": "color", "filter": "C D B", "syntax": "lpe", "scale": 0.5},
        {"type": "light_link", "light": "sky", "object": "floor"},
        {"type": "shadow_link", "light": "bulb", "object": "lamp"},
        {"type": "light_link", "light": "lamp", "object": "floor"}]}"#;
    let doc = EditDocument::parse(text, &names, &lights).unwrap();
    let layer = |lpe: &str| pathspace_paths::parse_lpe(lpe, &names).unwrap();
    assert_eq!(doc.edits[0].filter.pattern, layer("C D O"));
    let heckbert = |h: &str| pathspace_paths::parse(h, &names).unwrap();
    assert_eq!(doc.edits[0].filter.pattern, heckbert("L_lamp D E"));
    assert_eq!(doc.edits[1].filter.pattern, layer("C D B"));
    assert_eq!(doc.edits[1].filter.pattern, heckbert("L_sky D E"));
    // Regions are the document's own: the scene's names accept any, the document does not.
    let e = EditDocument::parse(
        &one_edit(r#"{"type": "color", "filter": "L X@Q E"}"#),
        &names,
        &lights,
    )
    .unwrap_err();
    assert_eq!(e.location, path("edits[0].filter"), "{}", e.message);
    assert!(e.message.contains("Q"), "{}", e.message);
}

/// The documented shadow-linking example loads against its scene, presets intact.
#[test]
fn the_cornell_box_example_loads_against_its_scene() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let scene =
        pathspace_scene::io::load_mitsuba(&root.join("scenes/cornell-box.xml"), &[]).unwrap();
    let doc = EditDocument::load(
        &root.join("docs/examples/cornell-box.edits.json"),
        &pathspace_scene::scene_names(&scene, &[]),
        &pathspace_scene::light_objects(&scene),
    )
    .unwrap();
    assert!(matches!(doc.edits[0].kind, EditKind::ShadowProxy { .. }));
    assert!(matches!(doc.edits[1].kind, EditKind::ShadowLink { .. }));
    assert_eq!(doc.edits[1].filter.text, "L_{light}");
}
