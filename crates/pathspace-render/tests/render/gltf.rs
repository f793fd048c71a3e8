//! glTF scenes render like their Mitsuba counterparts.

use crate::agree::{Setup, assert_pixels_agree, renders, scene};
use pathspace_render::Estimator;

/// The Cornell box exported as glTF (tools/gltf/make_fixtures.py: the same geometry, its
/// diffuse materials as specular-free non-metals, which glTF defines as Lambertian) gives the
/// XML scene's image within noise, pixel by pixel (independent seeds).
#[test]
fn cornell_box_gltf_renders_like_the_xml() {
    let setup = Setup::new(Estimator::Path, 4, (16, 16));
    let xml = renders(&scene("cornell-box.xml"), None, setup, 0..12);
    let gltf = renders(&scene("gltf/cornell-box.gltf"), None, setup, 100..112);
    assert_pixels_agree("cornell glTF vs XML", &gltf, &xml);
}
