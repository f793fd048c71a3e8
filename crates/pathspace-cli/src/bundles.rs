//! `pathspace inspect --bundles`: the bundled light paths of a selection, drawn over the
//! rendered image or exported as curves for other tools.

use anyhow::{Context, Result, bail};
use pathspace_render::{PerspectiveCamera, RenderScene, RgbImage, write_image};
use pathspace_select::{Bundles, Entry, SelectedPath, draw_bundles, object_color};
use serde_json::json;
use std::path::Path;

/// Check the output's kind before any work.
pub fn check_output(path: &Path) -> Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("png" | "exr" | "json")) {
        bail!(
            "{}: --bundles writes a picture (.png, .exr) or curves (.json)",
            path.display()
        );
    }
    Ok(())
}

/// Write the bundles: a picture over `beauty`, or JSON curves (with each curve's class among
/// the ranked `entries`, its path's objects and flux).
pub fn write(
    path: &Path,
    scene: &RenderScene,
    camera: &PerspectiveCamera,
    beauty: &RgbImage,
    bundles: &Bundles,
    paths: &[SelectedPath],
    entries: &[Entry],
) -> Result<()> {
    if !path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
    {
        let img = draw_bundles(scene, camera, beauty, bundles);
        return write_image(path, &img, &[]).context("cannot write the bundle picture");
    }
    let curves: Vec<_> = bundles
        .curves
        .iter()
        .map(|c| {
            let s = &bundles.segments[c.segment as usize];
            let p = &paths[s.path as usize];
            json!({
                "path": s.path,
                "segment": s.index,
                "bundle": s.bundle,
                "class": c.class,
                "expression": c.class.and_then(|i| entries.get(i)).map(|e| e.expression.clone()),
                "objects": p.tokens.iter().map(|t| t.object()).collect::<Vec<_>>(),
                "object": c.object,
                "color": object_color(c.object),
                "flux": c.flux,
                "points": c.points.iter().map(|q| q.to_array()).collect::<Vec<_>>(),
            })
        })
        .collect();
    let bundle_list: Vec<_> = bundles
        .bundles
        .iter()
        .map(|b| {
            json!({
                "from_landing": b.key.from_landing,
                "segments": b.segments.len(),
                "axis": [b.axis.0.to_array(), b.axis.1.to_array()],
            })
        })
        .collect();
    let doc = json!({
        "objects": scene.scene.objects.iter().map(|o| &o.name).collect::<Vec<_>>(),
        "paths": paths.len(),
        "segments": bundles.segments.len(),
        "bundles": bundle_list,
        "curves": curves,
    });
    let tmp = path.with_file_name(format!(
        ".{}.{}.tmp",
        path.file_name().unwrap_or_default().to_string_lossy(),
        std::process::id()
    ));
    let written = std::fs::write(&tmp, serde_json::to_string(&doc)? + "\n")
        .and_then(|_| std::fs::rename(&tmp, path));
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("{}: cannot write the curves", path.display()));
    }
    Ok(())
}
