//! What a render is asked for, compiled against its scene: named layer expressions and an edit
//! document at a frame time, checked against the estimator. `pathspace render`, the editor and
//! the Python bindings all go through these.

use crate::layers::{Layers, MAX_LAYERS};
use crate::session::Estimator;
use pathspace_edit::{EditDocument, EditError, FrameEdit, FrameEdits, Side};
use std::path::Path;

/// Compile layers given as `(NAME, EXPR)` pairs against `scene`'s names: EXPR in Heckbert
/// notation, or OSL syntax as `lpe:EXPR`. `None` when there are none.
pub fn compile_layers(
    specs: &[(String, String)],
    scene: &pathspace_scene::Scene,
) -> Result<Option<Layers>, String> {
    if specs.is_empty() {
        return Ok(None);
    }
    if specs.len() > MAX_LAYERS {
        return Err(format!("at most {MAX_LAYERS} layers, got {}", specs.len()));
    }
    let names = pathspace_scene::scene_names(scene, &[]);
    let mut patterns = vec![];
    let mut layer_names: Vec<String> = vec![];
    for (name, expr) in specs {
        if let Some(e) = crate::exr_file::layer_name_error(name) {
            return Err(e);
        }
        if layer_names.contains(name) || name == "R" || name == "G" || name == "B" {
            return Err(format!("{name}: the name is already taken"));
        }
        let parsed = match expr.strip_prefix("lpe:") {
            Some(lpe) => pathspace_paths::parse_lpe(lpe, &names),
            None => pathspace_paths::parse(expr, &names),
        };
        patterns.push(parsed.map_err(|e| format!("{name}={expr}: {e}"))?);
        layer_names.push(name.clone());
    }
    Layers::new(layer_names, patterns)
        .map(Some)
        .map_err(|e| e.to_string())
}

/// Load an edit document for `scene` (its object names and lights).
pub fn load_edits(scene: &pathspace_scene::Scene, file: &Path) -> Result<EditDocument, EditError> {
    let names = pathspace_scene::scene_names(scene, &[]);
    let lights = pathspace_scene::light_objects(scene);
    EditDocument::load(file, &names, &lights)
}

/// `doc`'s edits at `time`, objects anchored at their centres in `scene` (posed at that time).
pub fn compile_edits(
    scene: &pathspace_scene::Scene,
    doc: &EditDocument,
    time: f32,
) -> Result<FrameEdits, EditError> {
    let origin = |n: &str| scene.object_center(scene.find_object(n)?);
    FrameEdits::compile(doc, time, &origin)
}

/// Refuse edits that `estimator` cannot render, or that need more layers than a render has
/// besides its `n_layers` user layers.
pub fn check_edits(
    frame: &FrameEdits,
    estimator: Estimator,
    n_layers: usize,
) -> Result<(), String> {
    for (name, e) in &frame.edits {
        if let FrameEdit::Retarget {
            side: Side::Eye, ..
        } = e
            && estimator == Estimator::Light
        {
            return Err(format!(
                "'{name}': eye-side retargets are rendered by the pt or sppm integrators (a light tracer builds no eye paths)"
            ));
        }
    }
    let colors = (frame.edits.iter())
        .filter(|(_, e)| matches!(e, FrameEdit::Color(_)))
        .count();
    let needed = n_layers + (1usize << colors.min(16)) - 1;
    if needed > MAX_LAYERS {
        return Err(format!(
            "{n_layers} layers and {colors} overlapping colour edits need {needed} layers (at most {MAX_LAYERS})"
        ));
    }
    Ok(())
}
