//! Writing a document: the JSON a reader reads back to the same document (presets as
//! presets), and atomic saving.

use super::keyword::{ANCHOR_REGION, EditType, Keyword, RegionType};
use super::model::{Anchor, Edit, EditDocument, EditKind, RegionShape, TransformTracks, VERSION};
use crate::track::Track;
use pathspace_math::Vec3;
use serde_json::{Map, Value, json};
use std::path::Path;

fn v3(v: Vec3) -> Value {
    json!([f(v.x), f(v.y), f(v.z)])
}

/// An f32 as the shortest decimal that reads back to it (0.2, not 0.20000000298023224), and
/// integral values as integers.
fn f(x: f32) -> Value {
    if x.fract() == 0.0 && x.abs() < 1e15 {
        return json!(x as i64);
    }
    x.to_string()
        .parse::<f64>()
        .map_or_else(|_| json!(x), |d| json!(d))
}

fn track_json<T: Copy>(t: &Track<T>, value: impl Fn(T) -> Value) -> Value {
    match t {
        Track::Constant(v) => value(*v),
        Track::Keys { keys, interp } => json!({
            "keys": keys.iter().map(|(t, v)| json!({"t": f(*t), "v": value(*v)})).collect::<Vec<_>>(),
            "interp": interp.keyword(),
        }),
    }
}

fn transform_json(t: &TransformTracks) -> Value {
    json!({
        "translate": track_json(&t.translate, v3),
        "rotate": track_json(&t.rotate, v3),
        "scale": track_json(&t.scale, v3),
    })
}

fn region_json(shape: &RegionShape) -> Value {
    let ty = RegionType::of(shape).keyword();
    match shape {
        RegionShape::Sphere { center, radius } => json!({
            "type": ty, "center": track_json(center, v3), "radius": track_json(radius, f),
        }),
        RegionShape::Box {
            center,
            half,
            rotate,
        } => json!({
            "type": ty, "center": track_json(center, v3), "half": track_json(half, v3),
            "rotate": track_json(rotate, v3),
        }),
    }
}

fn edit_json(e: &Edit) -> Value {
    let ty = EditType::of(&e.kind);
    let mut m = Map::new();
    let mut put = |k: &str, v: Value| {
        m.insert(k.to_string(), v);
    };
    put("type", json!(ty.keyword()));
    put("name", json!(e.name));
    put("enabled", json!(e.enabled));
    if !ty.is_preset() {
        put("filter", json!(e.filter.text));
        put("syntax", json!(e.filter.syntax.keyword()));
    }
    match &e.kind {
        EditKind::Retarget {
            side,
            mode,
            region,
            anchor,
            transform,
            bend,
        } => {
            put("side", json!(side.keyword()));
            put("mode", json!(mode.keyword()));
            if let Some(r) = region {
                put("region", json!(r));
            }
            put(
                "anchor",
                match anchor {
                    Anchor::Region => json!(ANCHOR_REGION),
                    Anchor::Object(o) => json!({ "object": o }),
                    Anchor::Point(p) => track_json(p, v3),
                },
            );
            put("transform", transform_json(transform));
            if let Some(b) = bend {
                put(
                    "bend",
                    json!({"control": track_json(&b.control, v3), "segments": b.segments}),
                );
            }
        }
        EditKind::Color {
            scale,
            offset,
            hue,
            saturation,
        } => {
            put("scale", track_json(scale, v3));
            put("offset", track_json(offset, v3));
            put("hue", track_json(hue, f));
            put("saturation", track_json(saturation, f));
        }
        EditKind::Proxy { object, transform } | EditKind::ShadowProxy { object, transform } => {
            put("object", json!(object));
            put("transform", transform_json(transform));
        }
        EditKind::LightLink { light, object } | EditKind::ShadowLink { light, object } => {
            put("light", json!(light.name));
            put("object", json!(object.name));
        }
    }
    Value::Object(m)
}

impl EditDocument {
    /// The document as JSON (what [`EditDocument::save`] writes).
    pub fn to_json(&self) -> Value {
        let regions: Map<String, Value> = (self.regions.iter())
            .map(|r| (r.name.clone(), region_json(&r.shape)))
            .collect();
        let edits: Vec<Value> = self.edits.iter().map(edit_json).collect();
        json!({"version": VERSION, "regions": regions, "edits": edits})
    }

    /// Write the document atomically (a temporary file, then rename).
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(&self.to_json()).expect("JSON values serialise");
        let tmp = path.with_extension("edits.json.tmp");
        std::fs::write(&tmp, text + "\n")?;
        std::fs::rename(&tmp, path).inspect_err(|_| {
            let _ = std::fs::remove_file(&tmp);
        })
    }
}
