//! The scene's names for path expressions, built in one place for every consumer (`--layer`,
//! `pathspace expr`, selections, edit documents): object names in id order, and the light
//! classes OSL expressions need (`O`: emissive surfaces, `B`: environment lights).

use crate::{ObjectKind, Scene};
use pathspace_paths::Names;

/// The scene's object names, with the light classes OSL expressions need and the region names
/// `regions` (more are accepted and numbered as they appear; an edit document replaces them
/// with its own through [`Names::with_regions`]).
pub fn scene_names(scene: &Scene, regions: &[&str]) -> Names {
    let emissive = scene
        .shapes
        .iter()
        .filter(|sh| sh.emission.is_some())
        .map(|sh| sh.object.0)
        .collect();
    let background = scene
        .objects
        .iter()
        .filter(|o| {
            matches!(o.kind, ObjectKind::Light(l)
                if scene.lights[l].kind.is_environment())
        })
        .map(|o| o.id.0)
        .collect();
    Names::new(
        scene.objects.iter().map(|o| o.name.clone()).collect(),
        regions.iter().map(|r| r.to_string()).collect(),
    )
    .with_any_regions()
    .with_light_classes(emissive, background)
}

/// The object ids of every light, sorted: point, spot, directional and environment lights, and
/// the shapes of area lights (which share their shape's id).
pub fn light_objects(scene: &Scene) -> Vec<u32> {
    let mut ids: Vec<u32> = scene.lights.iter().map(|l| l.object.0).collect();
    ids.sort_unstable();
    ids.dedup();
    ids
}
