use super::*;
use crate::light::LightKind;
use crate::material::Material;
use crate::shape::Shape;

fn load(xml: &str) -> Result<Scene, SceneError> {
    load_mitsuba_str(xml, Path::new("/nonexistent/test.xml"), &[])
}

#[test]
fn parses_defaults_refs_transforms_and_names() {
    let s = load(
        r#"<scene version="3.0.0">
            <default name="spp" value="16"/>
            <integrator type="path"><integer name="max_depth" value="6"/></integrator>
            <sensor type="perspective">
                <float name="fov" value="40"/>
                <transform name="to_world"><lookat origin="0,0,-5" target="0,0,0" up="0,1,0"/></transform>
                <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
                <film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="32"/><rfilter type="box"/></film>
            </sensor>
            <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.8, 0.7, 0.6"/></bsdf>
            <shape type="sphere" id="ball"><point name="center" x="1" y="2" z="3"/><float name="radius" value="0.5"/><ref id="white"/></shape>
            <shape type="rectangle" id="lamp">
                <transform name="to_world"><scale value="2"/><translate y="3"/></transform>
                <emitter type="area"><rgb name="radiance" value="5"/></emitter>
            </shape>
            <emitter type="spot" id="key"><rgb name="intensity" value="10"/></emitter>
        </scene>"#,
    )
    .unwrap();
    assert_eq!(s.settings.spp, 16);
    assert_eq!(s.settings.integrator.max_depth, 6);
    assert_eq!((s.settings.film.width, s.settings.film.height), (64, 32));
    assert_eq!(
        s.objects
            .iter()
            .map(|o| o.name.as_str())
            .collect::<Vec<_>>(),
        ["ball", "lamp", "key"]
    );
    assert_eq!(s.find_object("lamp"), Some(crate::ObjectId(1)));
    assert_eq!(s.find_object("2"), Some(crate::ObjectId(2)));
    match &s.shapes[0].shape {
        Shape::Sphere { center, radius, .. } => {
            assert_eq!(*center, Vec3::new(1.0, 2.0, 3.0));
            assert_eq!(*radius, 0.5);
        }
        other => panic!("expected a sphere, got {other:?}"),
    }
    assert!(matches!(
        s.materials[s.shapes[0].material.0 as usize],
        Material::Diffuse { .. }
    ));
    // Scale first, then translate: the rectangle spans [-2,2] at y = 3.
    let b = s.shapes[1].shape.bounds();
    assert!(
        (b.min - Vec3::new(-2.0, 1.0, 0.0)).length() < 1e-5
            && (b.max - Vec3::new(2.0, 5.0, 0.0)).length() < 1e-5
    );
    assert_eq!(s.lights.len(), 2);
    assert!(matches!(s.lights[0].kind, LightKind::Area { shape: 1, .. }));
    match s.lights[1].kind {
        LightKind::Spot {
            cutoff_angle,
            beam_width,
            ..
        } => assert_eq!((cutoff_angle, beam_width), (20.0, 15.0)),
        _ => panic!("expected a spot light"),
    }
}

use pathspace_math::Vec3;

fn error_of(xml: &str) -> String {
    load(xml).unwrap_err().to_string()
}

#[test]
fn malformed_xml_names_line_and_column() {
    let e = error_of("<scene>\n  <shape type=\"obj\">\n</scene>");
    assert!(e.starts_with("/nonexistent/test.xml:3:"), "{e}");
    assert!(e.contains("malformed XML"), "{e}");
}

#[test]
fn unknown_plugin_is_an_error_with_position() {
    let e = error_of("<scene>\n  <bsdf type=\"hair\"/>\n</scene>");
    assert!(
        e.starts_with("/nonexistent/test.xml:2:3: unsupported bsdf type 'hair'"),
        "{e}"
    );
    assert!(e.contains("roughplastic"), "{e}");
}

#[test]
fn missing_mesh_is_an_error_naming_the_file() {
    let e = error_of(
        "<scene>\n<shape type=\"obj\">\n  <string name=\"filename\" value=\"nope.obj\"/>\n</shape></scene>",
    );
    assert!(
        e.starts_with("/nonexistent/test.xml:3:3: cannot load '/nonexistent/nope.obj'"),
        "{e}"
    );
}

#[test]
fn undefined_parameter_and_bad_numbers_are_errors() {
    assert!(error_of(r#"<scene><integrator type="path"><integer name="max_depth" value="$md"/></integrator></scene>"#).contains("'$md'"));
    assert!(
        error_of(
            r#"<scene><bsdf type="diffuse"><rgb name="reflectance" value="0.1, x"/></bsdf></scene>"#
        )
        .contains("expected one or three finite numbers")
    );
    assert!(error_of(r#"<scene><bsdf type="dielectric"><string name="int_ior" value="unobtainium"/></bsdf></scene>"#).contains("unknown IOR"));
    assert!(
        error_of(r#"<scene><shape type="sphere"><ref id="nothing"/></shape></scene>"#)
            .contains("no bsdf with id 'nothing'")
    );
}

#[test]
fn command_line_parameters_override_defaults() {
    let xml = r#"<scene><default name="spp" value="4"/><sensor type="perspective"><sampler type="independent"><integer name="sample_count" value="$spp"/></sampler></sensor></scene>"#;
    let s = load_mitsuba_str(xml, Path::new("x.xml"), &[("spp".into(), "9".into())]).unwrap();
    assert_eq!(s.settings.spp, 9);
}

#[test]
fn bitmap_textures_load_relative_to_the_scene_and_decode_srgb() {
    let dir = std::env::temp_dir().join(format!("pathspace-bitmap-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("tex")).unwrap();
    // 2x1: sRGB 188 (≈ linear 0.5) on the left, black on the right.
    image::save_buffer(
        dir.join("tex/a.png"),
        &[188, 188, 188, 0, 0, 0],
        2,
        1,
        image::ColorType::Rgb8,
    )
    .unwrap();
    let xml = r#"<scene version="3.0.0"><bsdf type="diffuse" id="d">
        <texture type="bitmap" name="reflectance"><string name="filename" value="tex/a.png"/></texture></bsdf>
        <bsdf type="diffuse" id="raw"><texture type="bitmap" name="reflectance"><string name="filename" value="tex/a.png"/>
        <boolean name="raw" value="true"/></texture></bsdf></scene>"#;
    let s = load_mitsuba_str(xml, &dir.join("scene.xml"), &[]).unwrap();
    let eval = |m: usize, u: f32| match &s.materials[m] {
        Material::Diffuse { reflectance } => reflectance.eval(pathspace_math::Vec2::new(u, 0.5)),
        other => panic!("{other:?}"),
    };
    assert!(
        (eval(0, 0.25).x - 0.5029).abs() < 1e-3,
        "{:?}",
        eval(0, 0.25)
    );
    assert_eq!(eval(0, 0.75).x, 0.0);
    assert!((eval(1, 0.25).x - 188.0 / 255.0).abs() < 1e-6);
    let missing = load_mitsuba_str(
        &xml.replace("tex/a.png", "tex/none.png"),
        &dir.join("scene.xml"),
        &[],
    )
    .unwrap_err();
    assert!(missing.to_string().contains("none.png"), "{missing}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn nested_twosided_is_one_twosided() {
    let s = load(
        r#"<scene><bsdf type="twosided" id="a"><bsdf type="diffuse"/></bsdf>
        <bsdf type="twosided" id="b"><ref id="a"/></bsdf>
        <bsdf type="twosided" id="c"><bsdf type="twosided"><bsdf type="twosided"><bsdf type="diffuse"/></bsdf></bsdf></bsdf></scene>"#,
    )
    .unwrap();
    for m in &s.materials {
        match m {
            Material::TwoSided(inner) => assert!(matches!(**inner, Material::Diffuse { .. })),
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let n = 30_000;
    let xml = format!(
        "<scene>{}<bsdf type=\"diffuse\"/>{}</scene>",
        "<bsdf type=\"twosided\">".repeat(n),
        "</bsdf>".repeat(n)
    );
    let e = error_of(&xml);
    assert!(e.contains("nested more than 64 deep"), "{e}");
    assert!(e.starts_with("/nonexistent/test.xml:1:"), "{e}");
}

#[test]
fn non_finite_and_out_of_range_numbers_are_errors_with_their_position() {
    let cases = [
        (
            r#"<float name="fov" value="nan"/>"#,
            "expected a finite number",
        ),
        (
            r#"<float name="fov" value="1e39"/>"#,
            "expected a finite number",
        ),
        (
            r#"<transform name="to_world"><translate x="inf"/></transform>"#,
            "expected a finite number for 'x'",
        ),
        (
            r#"<transform name="to_world"><translate x="1e20"/></transform>"#,
            "the transform is out of range",
        ),
        (
            r#"<transform name="to_world"><matrix value="1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 nan"/></transform>"#,
            "16 (or 9) numbers",
        ),
        (
            r#"<float name="near_clip" value="0"/>"#,
            "'near_clip' must be a positive distance",
        ),
        (
            r#"<float name="near_clip" value="2"/><float name="far_clip" value="1"/>"#,
            "'far_clip' must be a distance beyond near_clip",
        ),
        (
            r#"<sampler type="independent"><integer name="sample_count" value="4294967297"/></sampler>"#,
            "'sample_count' must be from 1 to 4294967295, found 4294967297",
        ),
        (
            r#"<film type="hdrfilm"><rfilter type="gaussian"><float name="stddev" value="0"/></rfilter></film>"#,
            "'stddev' must be positive",
        ),
    ];
    for (inner, expect) in cases {
        let xml = format!("<scene>\n<sensor type=\"perspective\">\n{inner}</sensor></scene>");
        let e = error_of(&xml);
        assert!(e.contains(expect), "{inner}: {e}");
        assert!(e.starts_with("/nonexistent/test.xml:3:"), "{inner}: {e}");
    }
    let scene_cases = [
        (
            r#"<shape type="sphere"><float name="radius" value="inf"/></shape>"#,
            "expected a finite number",
        ),
        (
            r#"<shape type="sphere"><point name="center" x="1e10" y="0" z="0"/></shape>"#,
            "'center' must be within ±1e9",
        ),
        (
            r#"<bsdf type="diffuse"><rgb name="reflectance" value="-0.5"/></bsdf>"#,
            "'reflectance' must be in [0, 1]",
        ),
        (
            r#"<bsdf type="dielectric"><rgb name="specular_transmittance" value="1e30"/></bsdf>"#,
            "'specular_transmittance' must be in [0, 1]",
        ),
        (
            r#"<bsdf type="plastic"><float name="int_ior" value="70"/></bsdf>"#,
            "'int_ior' must be from 1 to 10",
        ),
        (
            r#"<bsdf type="roughconductor"><rgb name="eta" value="-1"/></bsdf>"#,
            "'eta' must be from 0 to 100",
        ),
        (
            r#"<bsdf type="roughconductor"><float name="alpha" value="1e-30"/></bsdf>"#,
            "'alpha' must be a roughness",
        ),
        (
            r#"<emitter type="point"><rgb name="intensity" value="1e38"/></emitter>"#,
            "'intensity' must be between 0 and 1e9",
        ),
        (
            r#"<emitter type="constant"><rgb name="radiance" value="-1"/></emitter>"#,
            "'radiance' must be between 0 and 1e9",
        ),
        (
            r#"<integrator type="path"><integer name="max_depth" value="4294967297"/></integrator>"#,
            "'max_depth' must be from -1 to 2147483647",
        ),
    ];
    for (inner, expect) in scene_cases {
        let e = error_of(&format!("<scene>\n{inner}</scene>"));
        assert!(e.contains(expect), "{inner}: {e}");
        assert!(e.starts_with("/nonexistent/test.xml:2:"), "{inner}: {e}");
    }
}

#[test]
fn confined_loading_refuses_files_outside_the_scene_folder() {
    let dir = std::env::temp_dir().join(format!("pathspace-confine-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("scene")).unwrap();
    std::fs::write(
        dir.join("outside.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::copy(dir.join("outside.obj"), dir.join("scene/inside.obj")).unwrap();
    let xml = |file: &str| {
        format!(
            r#"<scene><shape type="obj"><string name="filename" value="{file}"/></shape></scene>"#
        )
    };
    let path = dir.join("scene/s.xml");
    let confined = LoadOptions {
        confine: true,
        ..Default::default()
    };
    let outside = dir.join("outside.obj");
    for file in ["../outside.obj", outside.to_str().unwrap()] {
        assert!(load_mitsuba_str(&xml(file), &path, &[]).is_ok(), "{file}");
        let e = load_mitsuba_str_with(&xml(file), &path, &[], &confined).unwrap_err();
        assert!(e.to_string().contains("outside the scene's folder"), "{e}");
    }
    assert!(load_mitsuba_str_with(&xml("inside.obj"), &path, &[], &confined).is_ok());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn principled_parameters_map_as_mitsuba_reads_them() {
    let s = load(
        r#"<scene><bsdf type="principled" id="a">
            <rgb name="base_color" value="0.8, 0.5, 0.3"/>
            <float name="metallic" value="0.25"/><float name="roughness" value="0.3"/>
            <float name="specular" value="0.5"/><float name="spec_tint" value="0.1"/>
            <float name="clearcoat" value="0.6"/><float name="clearcoat_gloss" value="1"/>
            <float name="spec_trans" value="0.4"/><float name="sheen" value="0"/>
        </bsdf><bsdf type="principled" id="b"><float name="eta" value="1.33"/></bsdf></scene>"#,
    )
    .unwrap();
    let Material::Principled(p) = &s.materials[0] else {
        panic!("{:?}", s.materials[0]);
    };
    assert_eq!((p.metallic, p.roughness, p.transmission), (0.25, 0.3, 0.4));
    assert!((p.eta - 1.5).abs() < 1e-5 && (p.clearcoat_alpha - 0.001).abs() < 1e-6);
    assert!(matches!(p.base_color, crate::Texture::Constant(c) if c.x == 0.8));
    let Material::Principled(b) = &s.materials[1] else {
        panic!()
    };
    assert_eq!((b.eta, b.roughness), (1.33, 0.5));
}

#[test]
fn principled_rejects_what_it_cannot_render() {
    for (xml, says) in [
        (
            r#"<float name="sheen" value="0.3"/>"#,
            "'sheen' is not supported",
        ),
        (
            r#"<float name="flatness" value="1"/>"#,
            "'flatness' is not supported",
        ),
        (
            r#"<float name="eta" value="1.3"/><float name="specular" value="0.4"/>"#,
            "either 'eta' or 'specular'",
        ),
        (r#"<float name="metallic" value="1.5"/>"#, "from 0 to 1"),
        (
            r#"<texture type="bitmap" name="roughness"><string name="filename" value="r.png"/></texture>"#,
            "only 'base_color' may be a texture",
        ),
    ] {
        let e = error_of(&format!(
            r#"<scene><bsdf type="principled">{xml}</bsdf></scene>"#
        ));
        assert!(e.contains(says), "{e}");
        assert!(e.starts_with("/nonexistent/test.xml:1:"), "{e}");
    }
}
