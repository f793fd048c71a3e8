//! Analytic checks of the path tracer: furnaces (convex objects in a uniform environment) and
//! lights over a diffuse plane, where the exact radiance is known in closed form. Tolerances
//! are 5 standard errors of the estimate, measured from the samples themselves.

use pathspace_math::{Pcg32, Vec2, luminance};
use pathspace_render::{PathSettings, PathTracer, PerspectiveCamera, PixelIntegrator, RenderScene};
use std::path::Path;

fn scene(xml: &str) -> RenderScene {
    RenderScene::new(
        pathspace_scene::io::load_mitsuba_str(xml, Path::new("analytic.xml"), &[]).unwrap(),
    )
}

/// Mean and standard error of the luminance of `n` samples at raster position `p`.
fn estimate(s: &RenderScene, max_depth: i32, p: Vec2, n: u32) -> (f64, f64) {
    let f = s.scene.settings.film;
    let camera = PerspectiveCamera::new(&s.scene.camera, f.width, f.height, 0.0);
    let pt = PathTracer::new(PathSettings::from_mitsuba(max_depth, 5));
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    for i in 0..n {
        let mut rng = Pcg32::for_sample(7, 0, i as u64);
        let mut layers = [pathspace_math::Rgb::ZERO; pathspace_render::MAX_LAYERS];
        let v = luminance(pt.sample(s, &camera, p, &mut rng, None, &mut layers)) as f64;
        sum += v;
        sum2 += v * v;
    }
    let mean = sum / n as f64;
    let var = (sum2 / n as f64 - mean * mean).max(0.0);
    (mean, (var / n as f64).sqrt())
}

fn assert_close(what: &str, (mean, se): (f64, f64), expected: f64) {
    let tol = 5.0 * se + 1e-4 * expected.abs();
    assert!(
        (mean - expected).abs() <= tol,
        "{what}: {mean:.5} ± {se:.5}, expected {expected:.5}"
    );
}

fn camera_xml(origin: &str, target: &str, up: &str, fov: f32) -> String {
    format!(
        r#"<sensor type="perspective"><float name="fov" value="{fov}"/>
            <transform name="to_world"><lookat origin="{origin}" target="{target}" up="{up}"/></transform>
            <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/></film></sensor>"#
    )
}

#[test]
fn diffuse_sphere_in_a_furnace_reflects_its_albedo() {
    // A convex object: every reflected ray escapes, so L = ρ L_env exactly.
    let s = scene(&format!(
        r#"<scene version="3.0.0">{}<emitter type="constant"><rgb name="radiance" value="1"/></emitter>
           <shape type="sphere"><float name="radius" value="1"/><bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape></scene>"#,
        camera_xml("0,0,-5", "0,0,0", "0,1,0", 30.0)
    ));
    assert_close(
        "sphere centre",
        estimate(&s, -1, Vec2::new(16.0, 16.0), 20_000),
        0.5,
    );
    assert_close(
        "sphere rim",
        estimate(&s, -1, Vec2::new(16.0, 8.0), 20_000),
        0.5,
    );
    assert_close(
        "background",
        estimate(&s, -1, Vec2::new(0.5, 0.5), 2_000),
        1.0,
    );
}

#[test]
fn smooth_and_thin_dielectric_spheres_vanish_in_a_white_furnace() {
    // Lossless interfaces conserve energy: with L_env = 1 every path carries 1 (Radiance-mode
    // η² scaling in and out of the glass cancels).
    for bsdf in [
        r#"<bsdf type="dielectric"><float name="int_ior" value="1.5"/></bsdf>"#,
        r#"<bsdf type="thindielectric"/>"#,
    ] {
        let s = scene(&format!(
            r#"<scene version="3.0.0">{}<emitter type="constant"><rgb name="radiance" value="1"/></emitter>
               <shape type="sphere"><float name="radius" value="1"/>{bsdf}</shape></scene>"#,
            camera_xml("0,0,-5", "0,0,0", "0,1,0", 30.0)
        ));
        for p in [
            Vec2::new(16.0, 16.0),
            Vec2::new(16.0, 9.5),
            Vec2::new(20.0, 20.0),
        ] {
            let (mean, se) = estimate(&s, -1, p, 20_000);
            assert!(
                (mean - 1.0).abs() <= 5.0 * se + 2e-3,
                "{bsdf} at {p:?}: {mean} ± {se}"
            );
        }
    }
}

/// A large diffuse floor (albedo 0.5) at z = 0 seen from above at the origin.
fn floor_scene(light: &str) -> RenderScene {
    scene(&format!(
        r#"<scene version="3.0.0">{}
           <shape type="rectangle"><transform name="to_world"><scale value="1000"/></transform>
               <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
           {light}</scene>"#,
        // From (0, -3, 6) the centre pixel's ray grazed the edge of the disk light at
        // z = 2, and whether it hit was decided by the rounding of cos 180°.
        camera_xml("0,-4,6", "0,0,0", "0,0,1", 0.5)
    ))
}

const CENTRE: Vec2 = Vec2::new(16.0, 16.0);

#[test]
fn disk_light_over_a_plane_matches_the_form_factor() {
    // Irradiance below the centre of a disk of radius R at height h: E = π L R² / (R² + h²);
    // the Lambertian floor reflects L_o = ρ E / π.
    let s = floor_scene(
        r#"<shape type="disk"><transform name="to_world"><rotate x="1" angle="180"/><translate z="2"/></transform>
              <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
              <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>"#,
    );
    assert_close(
        "disk light",
        estimate(&s, 2, CENTRE, 40_000),
        0.5 * 1.0 / (1.0 + 4.0),
    );
    // With indirect light on, the black disk adds nothing: same answer from deeper paths.
    assert_close(
        "disk light, depth 8",
        estimate(&s, 8, CENTRE, 40_000),
        0.2 * 0.5,
    );
}

#[test]
fn sphere_light_over_a_plane_matches_the_form_factor() {
    // A sphere of radius r at centre distance d subtends sin²α = r²/d²: E = π L r²/d².
    let s = floor_scene(
        r#"<shape type="sphere"><point name="center" x="0" y="0" z="3"/><float name="radius" value="0.5"/>
              <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
              <emitter type="area"><rgb name="radiance" value="4"/></emitter></shape>"#,
    );
    assert_close(
        "sphere light",
        estimate(&s, 2, CENTRE, 40_000),
        0.5 * 4.0 * 0.25 / 9.0,
    );
}

#[test]
fn point_spot_and_directional_lights_match_inverse_square_and_cosine_laws() {
    // Point: E = I / h². Spot inside its beam: the same. Directional: E = E⊥ cos θ.
    let rho_over_pi = 0.5 / std::f64::consts::PI;
    let s = floor_scene(
        r#"<emitter type="point"><point name="position" x="0" y="0" z="2"/><rgb name="intensity" value="8"/></emitter>"#,
    );
    assert_close(
        "point light",
        estimate(&s, 2, CENTRE, 2_000),
        rho_over_pi * 8.0 / 4.0,
    );
    let s = floor_scene(
        r#"<emitter type="spot"><transform name="to_world"><lookat origin="0,0,2" target="0,0,0" up="0,1,0"/></transform>
              <rgb name="intensity" value="8"/></emitter>"#,
    );
    assert_close(
        "spot light",
        estimate(&s, 2, CENTRE, 2_000),
        rho_over_pi * 8.0 / 4.0,
    );
    let s = floor_scene(
        r#"<emitter type="directional"><vector name="direction" x="0" y="1" z="-1"/><rgb name="irradiance" value="2"/></emitter>"#,
    );
    assert_close(
        "directional light",
        estimate(&s, 2, CENTRE, 2_000),
        rho_over_pi * 2.0 * std::f64::consts::FRAC_1_SQRT_2,
    );
}

#[test]
fn spot_falloff_is_linear_in_angle_between_beam_and_cutoff() {
    use pathspace_render::light::RenderLight;
    let (cutoff, beam) = (20f32.to_radians(), 10f32.to_radians());
    let f = |deg: f32| {
        RenderLight::spot_falloff(
            deg.to_radians().cos(),
            cutoff.cos(),
            beam.cos(),
            cutoff,
            1.0 / (cutoff - beam),
        )
    };
    assert_eq!(f(5.0), 1.0);
    assert!((f(15.0) - 0.5).abs() < 1e-4);
    assert_eq!(f(25.0), 0.0);
}

/// A hit on a sphere carries its uv (u from the azimuth, v from the polar angle) where the
/// material is textured, and zero where nothing reads it (untextured spheres skip the inverse
/// trigonometry).
#[test]
fn sphere_hits_carry_uv_where_the_material_is_textured() {
    use pathspace_math::{Ray, Vec3};
    use pathspace_scene::{Bitmap, Material, Texture};
    use std::sync::Arc;
    let xml = format!(
        r#"<scene version="3.0.0">{}
           <shape type="sphere"><point name="center" x="-2" y="0" z="0"/><float name="radius" value="1"/>
               <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
           <shape type="sphere"><point name="center" x="2" y="0" z="0"/><float name="radius" value="1"/>
               <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape></scene>"#,
        camera_xml("0,0,-8", "0,0,0", "0,1,0", 40.0)
    );
    let mut loaded = pathspace_scene::io::load_mitsuba_str(&xml, Path::new("uv.xml"), &[]).unwrap();
    // The second sphere's material becomes a texture (a 2×1 image: red, then green).
    let img = image::RgbImage::from_fn(2, 1, |x, _| {
        image::Rgb([255 * (1 - x as u8), 255 * x as u8, 0])
    });
    let textured = loaded.shapes[1].material.0 as usize;
    assert_ne!(textured, loaded.shapes[0].material.0 as usize);
    loaded.materials[textured] = Material::Diffuse {
        reflectance: Texture::Bitmap(Arc::new(Bitmap::from_image(img.into(), false))),
    };
    let s = RenderScene::new(loaded);
    // Straight down onto each sphere's top: the direction +y from its centre, so
    // u = atan2(1, 0) / 2π = 1/4 and v = acos(0) / π = 1/2.
    let top = |x: f32| {
        s.intersect(&Ray::new(Vec3::new(x, 5.0, 0.0), Vec3::NEG_Y))
            .expect("the ray meets the sphere")
    };
    let (plain, textured) = (top(-2.0), top(2.0));
    assert!((plain.p - Vec3::new(-2.0, 1.0, 0.0)).length() < 1e-4);
    assert!((textured.p - Vec3::new(2.0, 1.0, 0.0)).length() < 1e-4);
    assert_eq!(plain.uv, Vec2::ZERO);
    assert!(
        (textured.uv - Vec2::new(0.25, 0.5)).length() < 1e-5,
        "{}",
        textured.uv
    );
}
