//! Tests of the glTF loader on the fixtures in scenes/gltf (made by tools/gltf/make_fixtures.py)
//! and on broken variants of them.

use super::*;
use crate::{LightKind, Material, ObjectKind, Shape};
use pathspace_math::Vec3;
use serde_json::Value;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes/gltf")
        .join(name)
}

fn rig(name: &str) -> Rig {
    load_gltf_rig(&fixture(name), &LoadOptions::default()).unwrap()
}

/// A fresh folder holding the given files.
fn scratch(label: &str, files: &[(&str, &[u8])]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pathspace-gltf-{}-{label}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    dir
}

fn cornell_json() -> Value {
    serde_json::from_slice(&std::fs::read(fixture("cornell-box.gltf")).unwrap()).unwrap()
}

/// The error of loading `json` (beside the Cornell box's buffer, or `bin` instead).
fn error_of(label: &str, json: &Value, bin: Option<&[u8]>) -> String {
    let cornell_bin = std::fs::read(fixture("cornell-box.bin")).unwrap();
    let text = serde_json::to_vec(json).unwrap();
    let dir = scratch(
        label,
        &[
            ("cornell-box.bin", bin.unwrap_or(&cornell_bin)),
            ("s.gltf", &text),
        ],
    );
    let e = load_gltf_rig(&dir.join("s.gltf"), &LoadOptions::default())
        .err()
        .unwrap_or_else(|| panic!("{label}: loaded"))
        .to_string();
    assert!(e.contains("s.gltf"), "{label}: the file is not named: {e}");
    assert!(!e.contains('\n'), "{label}: not one line: {e}");
    e
}

fn mesh(s: &Scene, name: &str) -> std::sync::Arc<crate::TriangleMesh> {
    let id = s.find_object(name).unwrap();
    let ObjectKind::Shape(i) = s.objects[id.0 as usize].kind else {
        panic!("{name} is not a shape")
    };
    match &s.shapes[i].shape {
        Shape::Mesh(m) => m.clone(),
        _ => panic!("{name} is not a mesh"),
    }
}

#[test]
fn cornell_box_matches_the_xml_scene() {
    let xml = crate::io::load_mitsuba(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell-box.xml"),
        &[],
    )
    .unwrap();
    let r = rig("cornell-box.gltf");
    assert!(!r.is_animated());
    let g = r.scene_at(0.0).unwrap();
    assert_eq!(g.objects.len(), xml.objects.len());
    for o in &xml.objects {
        let (a, b) = (mesh(&xml, &o.name), mesh(&g, &o.name));
        assert_eq!(a.triangle_count(), b.triangle_count(), "{}", o.name);
        let (ba, bb) = (a.bounds(), b.bounds());
        assert!(
            (ba.min - bb.min).abs().max_element() < 1e-5
                && (ba.max - bb.max).abs().max_element() < 1e-5,
            "{}: {ba:?} vs {bb:?}",
            o.name
        );
        // Same facing: the first triangle's geometric normals agree.
        let n = |m: &crate::TriangleMesh| {
            let [p, q, s] = m.triangle(0);
            (q - p).cross(s - p).normalize()
        };
        assert!(n(&a).dot(n(&b)) > 0.999, "{} faces the other way", o.name);
    }
    let light = g
        .lights
        .iter()
        .find(|l| g.object_name(l.object) == "light")
        .unwrap();
    match light.kind {
        LightKind::Area { radiance, .. } => {
            assert!((radiance - Vec3::new(17.0, 12.0, 4.0)).abs().max_element() < 1e-4)
        }
        ref k => panic!("{k:?}"),
    }
    for s in &g.shapes {
        assert!(
            matches!(g.materials[s.material.0 as usize], Material::Diffuse { .. }),
            "{} is not Lambertian",
            g.object_name(s.object)
        );
    }
    assert!((g.camera.fov - 39.3).abs() < 1e-4);
    let eye = g.camera.to_world.at(0.0);
    assert!((eye.point(Vec3::ZERO) - Vec3::new(0.0, 0.0, 3.85)).length() < 1e-6);
    assert!(
        (eye.vector(Vec3::Z) - Vec3::NEG_Z).length() < 1e-6,
        "looks along −z"
    );
    assert!(
        (eye.vector(Vec3::X) - Vec3::NEG_X).length() < 1e-6,
        "+x is image-left"
    );
}

/// The file with every node at its transform at time `t` and no animations.
fn baked(name: &str, r: &Rig, t: f32) -> Vec<u8> {
    bake(&std::fs::read(fixture(name)).unwrap(), r, t).unwrap()
}

#[test]
fn an_animated_frame_equals_the_static_scene_at_its_time() {
    let r = rig("pieces.gltf");
    assert!(r.is_animated());
    assert_eq!(r.duration(), 1.0);
    let bin = std::fs::read(fixture("pieces.bin")).unwrap();
    for t in [0.0, 0.3, 0.5, 0.77, 1.5] {
        let dir = scratch(
            &format!("baked{t}"),
            &[
                ("pieces.bin", &bin),
                ("s.gltf", &baked("pieces.gltf", &r, t)),
            ],
        );
        let stat = load_gltf_rig(&dir.join("s.gltf"), &LoadOptions::default()).unwrap();
        assert!(!stat.is_animated());
        let (a, b) = (r.scene_at(t).unwrap(), stat.scene_at(0.0).unwrap());
        for o in &a.objects {
            assert_eq!(b.find_object(&o.name), Some(o.id), "ids are stable");
            if let ObjectKind::Shape(_) = o.kind {
                assert_eq!(
                    mesh(&a, &o.name).positions,
                    mesh(&b, &o.name).positions,
                    "{} at {t}",
                    o.name
                );
            }
        }
        let light_pos = |s: &Scene| match s.lights[0].kind {
            LightKind::Point { position, .. } => position,
            ref k => panic!("{k:?}"),
        };
        assert_eq!(light_pos(&a), light_pos(&b));
        assert_eq!(a.camera.to_world.at(0.0), b.camera.to_world.at(0.0));
    }
}

#[test]
fn pieces_move_apart_with_each_interpolation() {
    let r = rig("pieces.gltf");
    let center = |t: f32, name: &str| {
        let s = r.scene_at(t).unwrap();
        s.object_center(s.find_object(name).unwrap()).unwrap()
    };
    let spread = |t: f32| (center(t, "mug_piece_a") - center(t, "mug_piece_b")).length();
    assert!(
        spread(1.0) > 2.0 * spread(0.0),
        "{} vs {}",
        spread(1.0),
        spread(0.0)
    );
    // STEP scale: piece c keeps its size until the next key.
    let size = |t: f32| {
        let s = r.scene_at(t).unwrap();
        let m = mesh(&s, "mug_piece_c");
        // Surface area: unchanged by the parent's rotation.
        (0..m.triangle_count())
            .map(|i| m.triangle_area(i))
            .sum::<f32>()
    };
    assert!((size(0.1) - size(0.49)).abs() < 1e-5 * size(0.1));
    assert!(size(0.5) < size(0.49));
    // The camera and the light move.
    let (s0, s1) = (r.scene_at(0.0).unwrap(), r.scene_at(1.0).unwrap());
    assert_ne!(s0.camera.to_world.at(0.0), s1.camera.to_world.at(0.0));
    assert_eq!(s0.objects.len(), s1.objects.len());
}

#[test]
fn lights_cameras_and_materials_of_a_glb() {
    let r = rig("lights.glb");
    let s = r.scene_at(0.0).unwrap();
    let light = |name: &str| {
        let id = s.find_object(name).unwrap();
        s.lights
            .iter()
            .find(|l| l.object == id)
            .unwrap()
            .kind
            .clone()
    };
    match light("point_light") {
        LightKind::Point {
            position,
            intensity,
        } => {
            // 683 cd = 1 W/sr.
            assert!((intensity - Vec3::ONE).abs().max_element() < 1e-6);
            assert!((position - Vec3::new(0.0, 1.5, 0.5)).length() < 1e-6);
        }
        k => panic!("{k:?}"),
    }
    match light("spot_light") {
        LightKind::Spot {
            to_world,
            intensity,
            cutoff_angle,
            beam_width,
        } => {
            assert!((intensity - Vec3::splat(2.0)).abs().max_element() < 1e-6);
            assert!((cutoff_angle - 0.5f32.to_degrees()).abs() < 1e-4);
            assert!((beam_width - 0.2f32.to_degrees()).abs() < 1e-4);
            assert!(
                (to_world.vector(Vec3::Z) - Vec3::NEG_Y).length() < 1e-5,
                "points down"
            );
        }
        k => panic!("{k:?}"),
    }
    match light("sun_light") {
        LightKind::Directional {
            direction,
            irradiance,
        } => {
            assert!(
                (irradiance - Vec3::new(0.1, 0.05, 0.025))
                    .abs()
                    .max_element()
                    < 1e-6
            );
            let h = std::f32::consts::FRAC_1_SQRT_2;
            assert!(
                (direction - Vec3::new(0.0, -h, -h)).length() < 1e-5,
                "{direction:?}"
            );
        }
        k => panic!("{k:?}"),
    }
    assert!(
        (s.camera.fov - 0.7f32.to_degrees()).abs() < 1e-4,
        "the first camera"
    );
    let top = LoadOptions {
        camera: Some("top".into()),
        ..Default::default()
    };
    let t = load_gltf(&fixture("lights.glb"), &top, 0.0).unwrap();
    assert!((t.camera.fov - 0.9f32.to_degrees()).abs() < 1e-4);
    assert_eq!(
        t.settings.film.width, 864,
        "aspect ratio 1.5 at the default height 576"
    );
    let missing = LoadOptions {
        camera: Some("side".into()),
        ..Default::default()
    };
    let e = load_gltf(&fixture("lights.glb"), &missing, 0.0)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("--camera side") && e.contains("front_camera, top_camera"),
        "{e}"
    );

    let material = |name: &str| {
        let id = s.find_object(name).unwrap();
        let ObjectKind::Shape(i) = s.objects[id.0 as usize].kind else {
            panic!()
        };
        match &s.materials[s.shapes[i].material.0 as usize] {
            Material::Principled(p) => p.clone(),
            m => panic!("{name}: {}", m.type_name()),
        }
    };
    let checker = material("textured_quad");
    assert!(matches!(checker.base_color, crate::Texture::Bitmap(_)));
    assert!(checker.metallic_roughness.is_some() && checker.normal_map.is_some());
    let glass = material("glass_box");
    assert_eq!(
        (glass.transmission, glass.eta, glass.thin),
        (1.0, 1.45, false)
    );
    assert_eq!(glass.attenuation.map(|a| a.distance), Some(2.0));
    let paint = material("coated_box");
    assert_eq!(paint.clearcoat, 1.0);
    assert!((paint.clearcoat_alpha - 0.01).abs() < 1e-6);
    assert!(
        s.materials.iter().all(|m| m.lobes().0 != 0),
        "every material has typed lobes"
    );
}

#[test]
fn bad_input_is_one_line_naming_what_is_wrong() {
    // Broken JSON.
    let dir = scratch(
        "broken",
        &[("s.gltf", b"{\"asset\": {\"version\": \"2.0\"")],
    );
    let e = load_gltf_rig(&dir.join("s.gltf"), &LoadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("s.gltf") && e.contains("malformed glTF"), "{e}");

    // Missing buffer file.
    let mut j = cornell_json();
    j["buffers"][0]["uri"] = "gone.bin".into();
    let e = error_of("missing", &j, None);
    assert!(e.contains("gone.bin") && e.contains("buffer 0"), "{e}");

    // A buffer shorter than declared.
    let e = error_of("short", &cornell_json(), Some(&[0u8; 16]));
    assert!(e.contains("buffer 0 has 16 bytes"), "{e}");

    // Unsupported required extension.
    let mut j = cornell_json();
    j["extensionsRequired"] = serde_json::json!(["KHR_draco_mesh_compression"]);
    j["extensionsUsed"] = serde_json::json!(["KHR_draco_mesh_compression"]);
    let e = error_of("required", &j, None);
    assert!(
        e.contains("'KHR_draco_mesh_compression' is not supported"),
        "{e}"
    );

    // NaN in the positions of mesh 0.
    let mut bin = std::fs::read(fixture("cornell-box.bin")).unwrap();
    let j = cornell_json();
    let acc = j["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .unwrap() as usize;
    let view = j["accessors"][acc]["bufferView"].as_u64().unwrap() as usize;
    let off = j["bufferViews"][view]["byteOffset"].as_u64().unwrap() as usize + 4;
    bin[off..off + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let e = error_of("nan", &j, Some(&bin));
    assert!(e.contains(&format!("accessor {acc} (POSITION of mesh 'rectangle_white' primitive 0): element 0 is not finite")), "{e}");

    // An index past the vertices.
    let mut bin = std::fs::read(fixture("cornell-box.bin")).unwrap();
    let iacc = j["meshes"][0]["primitives"][0]["indices"].as_u64().unwrap() as usize;
    let view = j["accessors"][iacc]["bufferView"].as_u64().unwrap() as usize;
    let off = j["bufferViews"][view]["byteOffset"].as_u64().unwrap() as usize;
    bin[off..off + 4].copy_from_slice(&99u32.to_le_bytes());
    let e = error_of("index", &j, Some(&bin));
    assert!(e.contains("index 99 at element 0 is out of range"), "{e}");

    // An accessor reaching past its buffer view.
    let mut j = cornell_json();
    j["accessors"][acc]["byteOffset"] = 8.into();
    let e = error_of("overrun", &j, None);
    assert!(
        e.contains(&format!("accessor {acc}")) && e.contains("exceed bufferView"),
        "{e}"
    );

    // A reference to a node that does not exist (the gltf crate's validation).
    let mut j = cornell_json();
    j["scenes"][0]["nodes"][0] = 99.into();
    let e = error_of("node-index", &j, None);
    assert!(e.contains("scenes[0].nodes[0]"), "{e}");

    // A cycle.
    let mut j = cornell_json();
    j["nodes"][1]["children"] = serde_json::json!([0]);
    j["nodes"][0]["children"] = serde_json::json!([1]);
    let e = error_of("cycle", &j, None);
    assert!(e.contains("reached twice"), "{e}");
}

#[test]
fn points_and_lines_are_skipped() {
    let mut j = cornell_json();
    j["meshes"][1]["primitives"][0]["mode"] = 1.into();
    let bin = std::fs::read(fixture("cornell-box.bin")).unwrap();
    let dir = scratch(
        "lines",
        &[
            ("cornell-box.bin", &bin),
            ("s.gltf", &serde_json::to_vec(&j).unwrap()),
        ],
    );
    let s = load_gltf(&dir.join("s.gltf"), &LoadOptions::default(), 0.0).unwrap();
    assert!(s.find_object("red_wall").is_none());
    assert_eq!(s.objects.len(), 7);
}

/// A primitive without normals is flat-shaded, as glTF 2.0 requires ("client implementations
/// MUST calculate flat normals"), not given smoothed vertex normals; one with them keeps them.
#[test]
fn a_primitive_without_normals_is_flat() {
    let gallery = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/gallery");
    let s = load_gltf(&gallery.join("mug.gltf"), &LoadOptions::default(), 0.0).unwrap();
    assert!(mesh(&s, "glass_ball").normals.is_some());
    let mut j: Value =
        serde_json::from_slice(&std::fs::read(gallery.join("mug.gltf")).unwrap()).unwrap();
    let ball = j["meshes"]
        .as_array()
        .unwrap()
        .iter()
        .position(|m| m["name"] == "glass_ball")
        .unwrap();
    j["meshes"][ball]["primitives"][0]["attributes"]
        .as_object_mut()
        .unwrap()
        .remove("NORMAL");
    let bin = std::fs::read(gallery.join("mug.bin")).unwrap();
    let dir = scratch(
        "no-normals",
        &[
            ("mug.bin", &bin),
            ("s.gltf", &serde_json::to_vec(&j).unwrap()),
        ],
    );
    let s = load_gltf(&dir.join("s.gltf"), &LoadOptions::default(), 0.0).unwrap();
    assert!(mesh(&s, "glass_ball").normals.is_none());
}

/// Smooth, fully transmissive glass is a delta interface (its vertices are S, as `L S+ D E`
/// expects); the mug's glaze (roughness 0.25) stays principled and glossy.
#[test]
fn smooth_glass_is_a_dielectric_interface() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/gallery/mug.gltf");
    let s = load_gltf(&path, &LoadOptions::default(), 0.0).unwrap();
    let material = |name: &str| {
        let id = s.find_object(name).unwrap();
        let ObjectKind::Shape(i) = s.objects[id.0 as usize].kind else {
            panic!()
        };
        &s.materials[s.shapes[i].material.0 as usize]
    };
    match material("glass_ball") {
        Material::Dielectric { eta, .. } => assert_eq!(*eta, 1.5),
        m => panic!("glass_ball: {}", m.type_name()),
    }
    assert!(matches!(material("mug_shard_0"), Material::Principled(_)));
}
