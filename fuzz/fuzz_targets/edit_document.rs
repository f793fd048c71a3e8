//! The edit document reader on arbitrary text, against a small scene's names: no panic; a
//! document it accepts compiles at any finite time or fails with an error, and writing it
//! reads back to the same document.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pathspace_edit::{EditDocument, FrameEdits};
use pathspace_math::Vec3;
use pathspace_paths::Names;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // The objects of the bundled scenes and of the bad-input suite's scene, so that their
    // documents (the seeds) read.
    let objects = [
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
        "red_wall",
        "green_wall",
        "short_box",
        "tall_box",
        "light",
        "ball",
        "lamp",
    ];
    let names = Names::new(objects.iter().map(|s| s.to_string()).collect(), vec![])
        .with_any_regions()
        .with_light_classes(vec![9, 14, 16], vec![]);
    let lights = [8, 9, 14, 16];
    let Ok(doc) = EditDocument::parse(text, &names, &lights) else {
        return;
    };
    let origin = |name: &str| {
        let i = objects
            .iter()
            .position(|o| *o == name)
            .or_else(|| name.parse().ok())?;
        (i < objects.len()).then(|| Vec3::new(i as f32 * 0.1, 0.5, -0.2))
    };
    for t in [0.0, 0.5, 1e9] {
        let _ = FrameEdits::compile(&doc, t, &origin);
    }
    let written = doc.to_json().to_string();
    let again = EditDocument::parse(&written, &names, &lights)
        .unwrap_or_else(|e| panic!("the written document does not read back: {e}\n{written}"));
    assert_eq!(again, doc, "{written}");
});
