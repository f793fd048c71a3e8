//! The Mitsuba XML loader on arbitrary text: no panic, no stack overflow, and a scene it
//! accepts has finite geometry and light values (the loader's limits hold).
#![no_main]

use libfuzzer_sys::fuzz_target;
use pathspace_scene::{LightKind, io::load_mitsuba_str, limits::MAX_EMISSION};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let params = [("spp".to_string(), "4".to_string())];
    let Ok(scene) = load_mitsuba_str(text, Path::new("/nonexistent/fuzz.xml"), &params) else {
        return;
    };
    for shape in &scene.shapes {
        let b = shape.shape.bounds();
        assert!(b.min.is_finite() && b.max.is_finite(), "{:?}", shape.shape);
    }
    let ok = |c: pathspace_math::Rgb| {
        c.is_finite() && c.min_element() >= 0.0 && c.max_element() <= MAX_EMISSION
    };
    for light in &scene.lights {
        let value = match light.kind {
            LightKind::Area { radiance, .. } | LightKind::Constant { radiance } => radiance,
            LightKind::Point { intensity, .. } | LightKind::Spot { intensity, .. } => intensity,
            LightKind::Directional { irradiance, .. } => irradiance,
        };
        assert!(ok(value), "{:?}", light.kind);
    }
    let m = scene.camera.to_world.at(0.0).m;
    assert!(m.is_finite());
});
