//! Reading a document: every value is checked where it is read, against the scene's names and
//! lights, and a problem is reported with its JSON path and what was expected.

use super::error::{EditError, Location, Result, err};
use super::keyword::{ANCHOR_REGION, EditType, Keyword, RegionType};
use super::model::{
    Anchor, Bend, Edit, EditDocument, EditKind, Filter, NamedRegion, ObjectRef, RegionShape,
    RetargetMode, Side, Syntax, TransformTracks, VERSION,
};
use super::{moved, preset};
use crate::track::{Interp, Track};
use pathspace_math::Vec3;
use pathspace_paths::Names;
use pathspace_paths::names::edit_distance;
use serde_json::{Map, Value};
use std::path::Path;

/// A value and its JSON path.
#[derive(Clone, Copy)]
pub(super) struct At<'a> {
    pub v: &'a Value,
    pub path: &'a str,
}

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

pub(super) fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// An object whose keys must be among `allowed` (unknown ones are errors, with a suggestion).
fn object<'a>(at: At<'a>, allowed: &[&str]) -> Result<&'a Map<String, Value>> {
    let Value::Object(m) = at.v else {
        return err(
            at.path,
            format!("expected an object, found {}", kind_of(at.v)),
        );
    };
    for k in m.keys() {
        if !allowed.contains(&k.as_str()) {
            let near = allowed
                .iter()
                .min_by_key(|a| edit_distance(a, k))
                .filter(|a| edit_distance(a, k) <= 2);
            return err(
                &join(at.path, k),
                match near {
                    Some(n) => format!("unknown field '{k}' (did you mean '{n}'?)"),
                    None => format!(
                        "unknown field '{k}' (expected one of: {})",
                        allowed.join(", ")
                    ),
                },
            );
        }
    }
    Ok(m)
}

/// Field `key` of `m` (at `path`), read by `f`; an error saying `missing` when absent.
pub(super) fn field<T>(
    m: &Map<String, Value>,
    path: &str,
    key: &str,
    missing: &str,
    f: impl FnOnce(At) -> Result<T>,
) -> Result<T> {
    let p = join(path, key);
    match m.get(key) {
        Some(v) => f(At { v, path: &p }),
        None => err(&p, format!("missing: {missing}")),
    }
}

/// Field `key` of `m` (at `path`) read by `f`, or `None` when absent.
fn optional<T>(
    m: &Map<String, Value>,
    path: &str,
    key: &str,
    f: impl FnOnce(At) -> Result<T>,
) -> Result<Option<T>> {
    let p = join(path, key);
    m.get(key).map(|v| f(At { v, path: &p })).transpose()
}

pub(super) fn string(at: At) -> Result<String> {
    match at.v.as_str() {
        Some(s) => Ok(s.to_string()),
        None => err(
            at.path,
            format!("expected a string, found {}", kind_of(at.v)),
        ),
    }
}

/// A keyword of `K`.
fn keyword<K: Keyword>(at: At) -> Result<K> {
    match at.v.as_str() {
        Some(s) => K::from_keyword(s).map_or_else(
            || {
                err(
                    at.path,
                    format!("unknown {} '{s}' (expected {})", K::WHAT, K::expected()),
                )
            },
            Ok,
        ),
        None => err(
            at.path,
            format!("expected {}, found {}", K::expected(), kind_of(at.v)),
        ),
    }
}

/// Largest magnitude of a number in a document (the scene loader's coordinate limit,
/// `pathspace_scene::limits::MAX_COORDINATE`), so that positions, products of scales and
/// colours stay far from `f32::MAX`.
const MAX_NUMBER: f32 = 1e9;

/// A finite number within ±[`MAX_NUMBER`].
fn number(at: At) -> Result<f32> {
    let Some(x) = at.v.as_f64() else {
        return err(
            at.path,
            format!("expected a number, found {}", kind_of(at.v)),
        );
    };
    if !(x.is_finite() && x.abs() <= MAX_NUMBER as f64) {
        return err(
            at.path,
            format!("{x} is out of range: must be a finite number within ±1e9"),
        );
    }
    Ok(x as f32)
}

/// A number above zero (`what` says what it measures).
fn positive(at: At, what: &str) -> Result<f32> {
    let x = number(at)?;
    if x > 0.0 {
        Ok(x)
    } else {
        err(
            at.path,
            format!("expected a positive number ({what}), found {x}"),
        )
    }
}

fn vec3(at: At, scalar_ok: bool) -> Result<Vec3> {
    if scalar_ok && at.v.is_number() {
        return number(at).map(Vec3::splat);
    }
    match at.v.as_array() {
        Some(a) if a.len() == 3 => {
            let mut out = [0.0; 3];
            for (i, x) in a.iter().enumerate() {
                let p = format!("{}[{i}]", at.path);
                out[i] = number(At { v: x, path: &p })?;
            }
            Ok(Vec3::from_array(out))
        }
        _ => err(
            at.path,
            format!(
                "expected [x, y, z]{}, found {}",
                if scalar_ok { " or a number" } else { "" },
                kind_of(at.v)
            ),
        ),
    }
}

/// Half extents: `[hx, hy, hz]` or one number, each above zero.
fn half_extents(at: At) -> Result<Vec3> {
    let h = vec3(at, true)?;
    match h.to_array().iter().position(|&x| x <= 0.0) {
        None => Ok(h),
        Some(i) => err(
            &if at.v.is_array() {
                format!("{}[{i}]", at.path)
            } else {
                at.path.to_string()
            },
            format!(
                "expected a positive number (a box's half size), found {}",
                h[i]
            ),
        ),
    }
}

/// A value or `{"keys": [{"t": …, "v": …}, …], "interp": "linear" | "smooth"}`.
fn track<T>(at: At, value: &dyn Fn(At) -> Result<T>) -> Result<Track<T>> {
    if !at.v.is_object() {
        return value(at).map(Track::Constant);
    }
    let m = object(at, &["keys", "interp"])?;
    let interp = optional(m, at.path, "interp", keyword::<Interp>)?.unwrap_or(Interp::Linear);
    let kp = join(at.path, "keys");
    let Some(Value::Array(list)) = m.get("keys") else {
        return err(
            &kp,
            "expected an array of keys {\"t\": seconds, \"v\": value}",
        );
    };
    if list.is_empty() {
        return err(&kp, "a track needs at least one key");
    }
    let mut keys = vec![];
    for (i, k) in list.iter().enumerate() {
        let p = format!("{kp}[{i}]");
        let km = object(At { v: k, path: &p }, &["t", "v"])?;
        let t = field(km, &p, "t", "the key's time in seconds", number)?;
        if keys.last().is_some_and(|(last, _)| t <= *last) {
            return err(&join(&p, "t"), "key times must increase");
        }
        let v = field(km, &p, "v", "the key's value", value)?;
        keys.push((t, v));
    }
    Ok(Track::Keys { keys, interp })
}

fn track_vec3(at: At, scalar_ok: bool) -> Result<Track<Vec3>> {
    track(at, &|a| vec3(a, scalar_ok))
}

fn track_f32(at: At) -> Result<Track<f32>> {
    track(at, &number)
}

fn transform(at: At) -> Result<TransformTracks> {
    let m = object(at, &["translate", "rotate", "scale"])?;
    let v3 = |key: &str, default: Vec3, scalar_ok: bool| {
        optional(m, at.path, key, |a| track_vec3(a, scalar_ok))
            .map(|t| t.unwrap_or(Track::Constant(default)))
    };
    Ok(TransformTracks {
        translate: v3("translate", Vec3::ZERO, false)?,
        rotate: v3("rotate", Vec3::ZERO, false)?,
        scale: v3("scale", Vec3::ONE, true)?,
    })
}

/// The `transform` field of an edit, which must be present.
pub(super) fn required_transform(
    m: &Map<String, Value>,
    path: &str,
    what: &str,
) -> Result<TransformTracks> {
    field(m, path, "transform", what, transform)
}

fn region(at: At, name: &str) -> Result<NamedRegion> {
    let m = object(at, &["type", "center", "radius", "half", "rotate"])?;
    let ty = field(
        m,
        at.path,
        "type",
        &RegionType::expected(),
        keyword::<RegionType>,
    )?;
    let shape = match ty {
        RegionType::Sphere => {
            if m.contains_key("half") || m.contains_key("rotate") {
                return err(at.path, "a sphere has 'center' and 'radius' only");
            }
            RegionShape::Sphere {
                center: field(m, at.path, "center", "a sphere needs 'center'", |a| {
                    track_vec3(a, false)
                })?,
                radius: field(m, at.path, "radius", "a sphere needs 'radius'", |a| {
                    track(a, &|a| positive(a, "a radius"))
                })?,
            }
        }
        RegionType::Box => {
            if m.contains_key("radius") {
                return err(
                    &join(at.path, "radius"),
                    "a box has 'center', 'half' and 'rotate'",
                );
            }
            RegionShape::Box {
                center: field(m, at.path, "center", "a box needs 'center'", |a| {
                    track_vec3(a, false)
                })?,
                half: field(m, at.path, "half", "a box needs 'half'", |a| {
                    track(a, &half_extents)
                })?,
                rotate: optional(m, at.path, "rotate", |a| track_vec3(a, false))?
                    .unwrap_or(Track::Constant(Vec3::ZERO)),
            }
        }
    };
    Ok(NamedRegion {
        name: name.to_string(),
        shape,
    })
}

/// What edits are checked against: the scene's names with the document's regions, the
/// scene's lights and the document's regions.
pub(super) struct Reader<'a> {
    names: Names,
    lights: &'a [u32],
    regions: &'a [NamedRegion],
}

impl Reader<'_> {
    fn region_ref(&self, at: At) -> Result<String> {
        let name = string(at)?;
        if self.regions.iter().any(|r| r.name == name) {
            return Ok(name);
        }
        let known: Vec<&str> = self.regions.iter().map(|r| r.name.as_str()).collect();
        err(
            at.path,
            format!(
                "unknown region '{name}' ({})",
                if known.is_empty() {
                    "the document defines none".to_string()
                } else {
                    format!("regions: {}", known.join(", "))
                }
            ),
        )
    }

    /// An object of the scene, by name or decimal id.
    pub(super) fn object_ref(&self, at: At) -> Result<ObjectRef> {
        let name = string(at)?;
        let id = self.names.object(&name);
        if let Some(id) = id.filter(|&id| self.names.object_name(id).is_some()) {
            return Ok(ObjectRef { name, id });
        }
        err(
            at.path,
            match self.names.suggest(&name).first() {
                Some(o) => format!("unknown object '{name}' (did you mean '{o}'?)"),
                None => format!("unknown object '{name}'"),
            },
        )
    }

    /// A light of the scene (an emitter object), by name or decimal id.
    pub(super) fn light_ref(&self, at: At) -> Result<ObjectRef> {
        let light = self.object_ref(at)?;
        if self.lights.contains(&light.id) {
            return Ok(light);
        }
        let lights: Vec<String> = (self.lights.iter())
            .filter_map(|&id| self.names.object_name(id))
            .collect();
        err(
            at.path,
            format!(
                "'{}' is not a light (expected an emitter: {})",
                light.name,
                if lights.is_empty() {
                    "the scene has none".to_string()
                } else {
                    lights.join(", ")
                }
            ),
        )
    }

    /// A filter in a syntax, at `path`.
    fn pattern(&self, text: String, syntax: Syntax, path: &str) -> Result<Filter> {
        let parsed = match syntax {
            Syntax::Heckbert => pathspace_paths::parse(&text, &self.names),
            Syntax::Lpe => pathspace_paths::parse_lpe(&text, &self.names),
        };
        let pattern = parsed.map_or_else(|e| err(path, e.to_string()), Ok)?;
        Ok(Filter {
            text,
            syntax,
            pattern,
        })
    }

    fn edit(&self, at: At) -> Result<Edit> {
        if !at.v.is_object() {
            return err(
                at.path,
                format!("expected an edit (an object), found {}", kind_of(at.v)),
            );
        }
        let ty = match at.v.get("type") {
            Some(v) => keyword::<EditType>(At {
                v,
                path: &join(at.path, "type"),
            })?,
            None => {
                return err(
                    &join(at.path, "type"),
                    format!("missing: {}", EditType::expected()),
                );
            }
        };
        let common: &[&str] = if ty.is_preset() {
            &["type", "name", "enabled"]
        } else {
            &["type", "name", "enabled", "filter", "syntax"]
        };
        let allowed: Vec<&str> = common.iter().chain(ty.fields()).copied().collect();
        let m = object(at, &allowed)?;
        let name = optional(m, at.path, "name", string)?;
        let enabled = match m.get("enabled") {
            None => true,
            Some(Value::Bool(x)) => *x,
            Some(v) => {
                return err(
                    &join(at.path, "enabled"),
                    format!("expected true or false, found {}", kind_of(v)),
                );
            }
        };
        let (filter, kind) = if ty.is_preset() {
            let kind = preset::read(self, ty, m, at.path)?;
            let text = kind.preset_filter().expect("a preset has a filter");
            // The names were found in the scene, so this fails only for names that a filter
            // cannot spell.
            let filter = self.pattern(text, Syntax::Heckbert, &join(at.path, "object"))?;
            (filter, kind)
        } else {
            let syntax = optional(m, at.path, "syntax", keyword::<Syntax>)?;
            let fp = join(at.path, "filter");
            let text = field(
                m,
                at.path,
                "filter",
                "a path expression, e.g. \"L S+ X@P\"",
                string,
            )?;
            let filter = self.pattern(text, syntax.unwrap_or(Syntax::Heckbert), &fp)?;
            let kind = match ty {
                EditType::Retarget => self.retarget(m, at.path)?,
                EditType::Color => color(m, at.path)?,
                _ => EditKind::Proxy {
                    object: field(
                        m,
                        at.path,
                        "object",
                        "the name of the object the proxy copies",
                        |a| self.object_ref(a),
                    )?
                    .name,
                    transform: required_transform(
                        m,
                        at.path,
                        "{\"translate\": [x, y, z], \"rotate\": [..], \"scale\": ..}",
                    )?,
                },
            };
            if let EditKind::Retarget { side, .. } = kind {
                moved::check(&filter.pattern.root, side).or_else(|why| err(&fp, why))?;
            }
            (filter, kind)
        };
        let name = name.unwrap_or_else(|| match &kind {
            EditKind::LightLink { object, .. } | EditKind::ShadowLink { object, .. } => {
                format!("{} {}", ty.keyword(), object.name)
            }
            EditKind::ShadowProxy { object, .. } => format!("{} {object}", ty.keyword()),
            _ => format!("edit {}", at.path),
        });
        Ok(Edit {
            name,
            enabled,
            filter,
            kind,
        })
    }

    fn retarget(&self, m: &Map<String, Value>, path: &str) -> Result<EditKind> {
        let side = optional(m, path, "side", keyword::<Side>)?.unwrap_or(Side::Light);
        let mode =
            optional(m, path, "mode", keyword::<RetargetMode>)?.unwrap_or(RetargetMode::Region);
        let region = optional(m, path, "region", |a| self.region_ref(a))?;
        if mode == RetargetMode::Region && region.is_none() {
            return err(
                &join(path, "region"),
                format!(
                    "mode \"{}\" needs the source region's name",
                    RetargetMode::Region.keyword()
                ),
            );
        }
        let ap = join(path, "anchor");
        let anchor = match m.get("anchor") {
            None => Anchor::Region,
            Some(Value::String(s)) if s == ANCHOR_REGION => Anchor::Region,
            Some(v @ Value::Object(o)) if o.contains_key("object") => {
                let o = object(At { v, path: &ap }, &["object"])?;
                Anchor::Object(
                    field(o, &ap, "object", "an object name", |a| self.object_ref(a))?.name,
                )
            }
            Some(v) => Anchor::Point(track_vec3(At { v, path: &ap }, false).map_err(|mut e| {
                e.message = format!(
                    "expected \"{ANCHOR_REGION}\", {{\"object\": name}} or a point: {}",
                    e.message
                );
                e
            })?),
        };
        if anchor == Anchor::Region && region.is_none() {
            return err(
                &ap,
                format!("the anchor \"{ANCHOR_REGION}\" needs a source region"),
            );
        }
        let transform = required_transform(
            m,
            path,
            "{\"translate\": [x, y, z], \"rotate\": [..], \"scale\": ..}",
        )?;
        let bend = optional(m, path, "bend", |at| {
            let bm = object(at, &["control", "segments"])?;
            let control = field(bm, at.path, "control", "the curve's control point", |a| {
                track_vec3(a, false)
            })?;
            let segments = optional(bm, at.path, "segments", |a| match a.v.as_u64() {
                Some(n @ 1..=256) => Ok(n as u32),
                _ => err(a.path, "expected an integer from 1 to 256"),
            })?
            .unwrap_or(8);
            Ok(Bend { control, segments })
        })?;
        Ok(EditKind::Retarget {
            side,
            mode,
            region,
            anchor,
            transform,
            bend,
        })
    }
}

fn color(m: &Map<String, Value>, path: &str) -> Result<EditKind> {
    let v3 = |key: &str, default: Vec3| {
        optional(m, path, key, |a| track_vec3(a, true))
            .map(|t| t.unwrap_or(Track::Constant(default)))
    };
    let f = |key: &str, default: f32| {
        optional(m, path, key, track_f32).map(|t| t.unwrap_or(Track::Constant(default)))
    };
    Ok(EditKind::Color {
        scale: v3("scale", Vec3::ONE)?,
        offset: v3("offset", Vec3::ZERO)?,
        hue: f("hue", 0.0)?,
        saturation: f("saturation", 1.0)?,
    })
}

impl EditDocument {
    /// Parse and check a document against the scene: `names` are its objects and light
    /// classes (`pathspace_scene::scene_names`; the document's regions replace any regions
    /// they hold), `lights` the object ids of its lights (`pathspace_scene::light_objects`).
    pub fn parse(text: &str, names: &Names, lights: &[u32]) -> Result<Self> {
        let root: Value = serde_json::from_str(text).map_err(|e| EditError {
            file: None,
            location: Location::LineCol(e.line(), e.column()),
            message: format!("not valid JSON: {e}"),
        })?;
        let top = At { v: &root, path: "" };
        let m = object(top, &["version", "scene", "regions", "edits"])?;
        match m.get("version").and_then(Value::as_u64) {
            Some(VERSION) => {}
            Some(v) => {
                return err(
                    "version",
                    format!("version {v} is not supported (this build reads {VERSION})"),
                );
            }
            None => {
                return err(
                    "version",
                    format!("missing or not an integer (expected {VERSION})"),
                );
            }
        }
        optional(m, "", "scene", string)?;
        let mut doc = EditDocument::new();
        if let Some(r) = m.get("regions") {
            let Value::Object(rm) = r else {
                return err(
                    "regions",
                    format!("expected an object of named regions, found {}", kind_of(r)),
                );
            };
            for (name, v) in rm {
                let p = format!("regions.{name}");
                if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') || name.is_empty() {
                    return err(&p, "region names use letters, digits and '_'");
                }
                doc.regions.push(region(At { v, path: &p }, name)?);
            }
        }
        let list = match m.get("edits") {
            None => &vec![],
            Some(Value::Array(a)) => a,
            Some(v) => {
                return err(
                    "edits",
                    format!("expected an array of edits, found {}", kind_of(v)),
                );
            }
        };
        let reader = Reader {
            names: doc.names(names),
            lights,
            regions: &doc.regions,
        };
        let mut edits = Vec::with_capacity(list.len());
        for (i, e) in list.iter().enumerate() {
            let p = format!("edits[{i}]");
            edits.push(reader.edit(At { v: e, path: &p })?);
        }
        doc.edits = edits;
        Ok(doc)
    }

    /// Read and check a file (see [`EditDocument::parse`]).
    pub fn load(path: &Path, names: &Names, lights: &[u32]) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| EditError {
            file: Some(path.to_path_buf()),
            location: Location::Path("(file)".into()),
            message: format!("cannot read: {e}"),
        })?;
        Self::parse(&text, names, lights).map_err(|mut e| {
            e.file = Some(path.to_path_buf());
            e
        })
    }
}
