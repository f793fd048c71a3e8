//! A static copy of an animated glTF file at one time: what exporting frame t as a still gives.

use crate::rig::{NodeTransform, Rig};

/// The glTF JSON `json` (of the file `rig` was loaded from) with every TRS node set to its
/// transform at time `t` and the animations removed.
pub fn bake(json: &[u8], rig: &Rig, t: f32) -> Result<Vec<u8>, String> {
    let mut doc: serde_json::Value = serde_json::from_slice(json).map_err(|e| e.to_string())?;
    let nodes = doc
        .get_mut("nodes")
        .and_then(|n| n.as_array_mut())
        .ok_or("the file has no nodes")?;
    for (i, node) in nodes.iter_mut().enumerate().take(rig.nodes.len()) {
        if let NodeTransform::Trs(trs) = rig.local_at(i, t) {
            node["translation"] = serde_json::json!(trs.translation.to_array());
            node["rotation"] = serde_json::json!(trs.rotation.to_array());
            node["scale"] = serde_json::json!(trs.scale.to_array());
        }
    }
    if let Some(root) = doc.as_object_mut() {
        root.remove("animations");
    }
    serde_json::to_vec_pretty(&doc).map_err(|e| e.to_string())
}
