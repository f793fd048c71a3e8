//! The edit document (`*.edits.json`, format version 1): named regions and an ordered stack of
//! edits, each with a name, an enabled flag, a path filter (either syntax) and its parameters;
//! every transform, region and colour parameter is a value or a keyframe track. Loading checks
//! everything against the scene's object names and reports the JSON path of the offending
//! value; saving is atomic. `docs/edits.md` is the reference.

use crate::track::{Interp, Track};
use pathspace_math::Vec3;
use pathspace_paths::{Names, Pattern};
use serde_json::{Map, Value, json};
use std::fmt;
use std::path::{Path, PathBuf};

/// The format version this build reads and writes.
pub const VERSION: u64 = 1;

/// A whole edit document.
#[derive(Clone, Debug, PartialEq)]
pub struct EditDocument {
    /// Named regions, in file order (region id = index).
    pub regions: Vec<NamedRegion>,
    /// The edit stack, applied in order.
    pub edits: Vec<Edit>,
}

/// A region with a name that filters (`@name`) and edits refer to.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedRegion {
    /// Its name.
    pub name: String,
    /// Its shape.
    pub shape: RegionShape,
}

/// Shapes of document regions.
#[derive(Clone, Debug, PartialEq)]
pub enum RegionShape {
    /// A ball.
    Sphere {
        /// Centre.
        center: Track<Vec3>,
        /// Radius.
        radius: Track<f32>,
    },
    /// An oriented box.
    Box {
        /// Centre.
        center: Track<Vec3>,
        /// Half extents.
        half: Track<Vec3>,
        /// Euler rotation in degrees (x, then y, then z).
        rotate: Track<Vec3>,
    },
}

/// Syntax of a filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Syntax {
    /// Extended Heckbert, light → eye.
    Heckbert,
    /// OSL light path expressions, eye → light.
    Lpe,
}

/// A path filter as written, and parsed.
#[derive(Clone, Debug, PartialEq)]
pub struct Filter {
    /// The text.
    pub text: String,
    /// Its syntax.
    pub syntax: Syntax,
    /// The parsed pattern.
    pub pattern: Pattern,
}

/// One edit of the stack.
#[derive(Clone, Debug, PartialEq)]
pub struct Edit {
    /// Name shown to the user.
    pub name: String,
    /// Disabled edits are kept but not applied.
    pub enabled: bool,
    /// Which paths it applies to.
    pub filter: Filter,
    /// What it does.
    pub kind: EditKind,
}

/// Which sub-path an edit changes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Light sub-paths (photons).
    Light,
    /// Eye sub-paths (reflections seen by the camera).
    Eye,
}

/// Which matching vertices a retarget moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RetargetMode {
    /// Only those inside the source region.
    Region,
    /// Every vertex matching the filter.
    All,
}

/// The point a retarget transform is relative to.
#[derive(Clone, Debug, PartialEq)]
pub enum Anchor {
    /// The source region's centre.
    Region,
    /// An object's origin.
    Object(String),
    /// A point.
    Point(Track<Vec3>),
}

/// An affine transform as tracks: scale, then rotation (Euler degrees x, y, z), then
/// translation, about an anchor.
#[derive(Clone, Debug, PartialEq)]
pub struct TransformTracks {
    /// Translation.
    pub translate: Track<Vec3>,
    /// Rotation in degrees.
    pub rotate: Track<Vec3>,
    /// Scale per axis.
    pub scale: Track<Vec3>,
}

/// A bent retarget segment: a quadratic curve through a control point, traced as pieces.
#[derive(Clone, Debug, PartialEq)]
pub struct Bend {
    /// Control point.
    pub control: Track<Vec3>,
    /// Straight pieces the curve is traced as.
    pub segments: u32,
}

/// What an edit does.
#[derive(Clone, Debug, PartialEq)]
pub enum EditKind {
    /// Move where matching paths land.
    Retarget {
        /// Light or eye sub-paths.
        side: Side,
        /// Which vertices move.
        mode: RetargetMode,
        /// Source region (required for mode `region`).
        region: Option<String>,
        /// What the transform is relative to.
        anchor: Anchor,
        /// The transform.
        transform: TransformTracks,
        /// Optional bend.
        bend: Option<Bend>,
    },
    /// Change the colour of matching paths' contributions.
    Color {
        /// RGB scale.
        scale: Track<Vec3>,
        /// RGB offset.
        offset: Track<Vec3>,
        /// Hue rotation in degrees.
        hue: Track<f32>,
        /// Saturation factor (1 = unchanged).
        saturation: Track<f32>,
    },
    /// A proxy of an object that only matching paths see.
    Proxy {
        /// The object.
        object: String,
        /// Its transform relative to the object.
        transform: TransformTracks,
    },
}

/// Where a problem is: a JSON path, or a line and column for syntax errors.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Location {
    /// A JSON path like `edits[1].transform.translate`.
    Path(String),
    /// Line and column (1-based).
    LineCol(usize, usize),
}

/// A problem with an edit document.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct EditError {
    /// The file, when read from one.
    pub file: Option<PathBuf>,
    /// Where in it.
    pub location: Location,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for EditError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{}", file.display())?;
            match &self.location {
                Location::LineCol(l, c) => write!(f, ":{l}:{c}: ")?,
                Location::Path(p) => write!(f, ": {p}: ")?,
            }
        } else {
            match &self.location {
                Location::LineCol(l, c) => write!(f, "line {l}, column {c}: ")?,
                Location::Path(p) => write!(f, "{p}: ")?,
            }
        }
        write!(f, "{}", self.message)
    }
}

type Result<T> = std::result::Result<T, EditError>;

/// A value and its JSON path.
#[derive(Clone, Copy)]
struct At<'a> {
    v: &'a Value,
    path: &'a str,
}

fn err<T>(path: &str, message: impl Into<String>) -> Result<T> {
    Err(EditError {
        file: None,
        location: Location::Path(if path.is_empty() {
            "(document)".into()
        } else {
            path.into()
        }),
        message: message.into(),
    })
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
                .min_by_key(|a| pathspace_paths::names::edit_distance(a, k))
                .filter(|a| pathspace_paths::names::edit_distance(a, k) <= 2);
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

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

fn string(at: At) -> Result<String> {
    at.v.as_str().map(str::to_string).map_or_else(
        || {
            err(
                at.path,
                format!("expected a string, found {}", kind_of(at.v)),
            )
        },
        Ok,
    )
}

fn number(at: At) -> Result<f32> {
    match at.v.as_f64() {
        Some(x) if x.is_finite() => Ok(x as f32),
        _ => err(
            at.path,
            format!("expected a number, found {}", kind_of(at.v)),
        ),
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

/// A value or `{"keys": [{"t": …, "v": …}, …], "interp": "linear" | "smooth"}`.
fn track<T>(at: At, value: &dyn Fn(At) -> Result<T>) -> Result<Track<T>> {
    if !at.v.is_object() {
        return value(at).map(Track::Constant);
    }
    let m = object(at, &["keys", "interp"])?;
    let interp = match m.get("interp") {
        None => Interp::Linear,
        Some(v) => match v.as_str() {
            Some("linear") => Interp::Linear,
            Some("smooth") => Interp::Smooth,
            _ => {
                return err(
                    &join(at.path, "interp"),
                    "expected \"linear\" or \"smooth\"",
                );
            }
        },
    };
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
        let (tp, vp) = (join(&p, "t"), join(&p, "v"));
        let t = number(At {
            v: km.get("t").unwrap_or(&Value::Null),
            path: &tp,
        })?;
        if keys.last().is_some_and(|(last, _)| t <= *last) {
            return err(&tp, "key times must increase");
        }
        let v = value(At {
            v: km.get("v").unwrap_or(&Value::Null),
            path: &vp,
        })?;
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

/// `m[key]` as an `At`, or `default` when absent.
fn opt<'a>(
    m: &'a Map<String, Value>,
    path: &'a str,
    key: &str,
    buf: &'a mut String,
) -> Option<At<'a>> {
    *buf = join(path, key);
    m.get(key).map(|v| At {
        v,
        path: buf.as_str(),
    })
}

fn transform(at: At) -> Result<TransformTracks> {
    let m = object(at, &["translate", "rotate", "scale"])?;
    let mut b = String::new();
    Ok(TransformTracks {
        translate: opt(m, at.path, "translate", &mut b)
            .map_or(Ok(Track::Constant(Vec3::ZERO)), |a| track_vec3(a, false))?,
        rotate: opt(m, at.path, "rotate", &mut b)
            .map_or(Ok(Track::Constant(Vec3::ZERO)), |a| track_vec3(a, false))?,
        scale: opt(m, at.path, "scale", &mut b)
            .map_or(Ok(Track::Constant(Vec3::ONE)), |a| track_vec3(a, true))?,
    })
}

/// The `transform` field of an edit, which must be present.
fn required_transform(m: &Map<String, Value>, path: &str) -> Result<TransformTracks> {
    let tp = join(path, "transform");
    match m.get("transform") {
        Some(v) => transform(At { v, path: &tp }),
        None => err(
            &tp,
            "missing: {\"translate\": [x, y, z], \"rotate\": [..], \"scale\": ..}",
        ),
    }
}

fn region(at: At, name: &str) -> Result<NamedRegion> {
    let m = object(at, &["type", "center", "radius", "half", "rotate"])?;
    let mut b = String::new();
    let ty = match opt(m, at.path, "type", &mut b) {
        Some(a) => string(a)?,
        None => return err(&join(at.path, "type"), "missing: \"sphere\" or \"box\""),
    };
    let required = |key: &str| -> Result<(&Value, String)> {
        let p = join(at.path, key);
        match m.get(key) {
            Some(v) => Ok((v, p)),
            None => err(&p, format!("missing (a {ty} region needs '{key}')")),
        }
    };
    let shape = match ty.as_str() {
        "sphere" => {
            if m.contains_key("half") || m.contains_key("rotate") {
                return err(at.path, "a sphere has 'center' and 'radius' only");
            }
            let (c, cp) = required("center")?;
            let (r, rp) = required("radius")?;
            RegionShape::Sphere {
                center: track_vec3(At { v: c, path: &cp }, false)?,
                radius: track_f32(At { v: r, path: &rp })?,
            }
        }
        "box" => {
            if m.contains_key("radius") {
                return err(
                    &join(at.path, "radius"),
                    "a box has 'center', 'half' and 'rotate'",
                );
            }
            let (c, cp) = required("center")?;
            let (h, hp) = required("half")?;
            RegionShape::Box {
                center: track_vec3(At { v: c, path: &cp }, false)?,
                half: track_vec3(At { v: h, path: &hp }, true)?,
                rotate: match m.get("rotate") {
                    Some(v) => track_vec3(
                        At {
                            v,
                            path: &join(at.path, "rotate"),
                        },
                        false,
                    )?,
                    None => Track::Constant(Vec3::ZERO),
                },
            }
        }
        other => {
            return err(
                &join(at.path, "type"),
                format!("unknown region type '{other}' (expected \"sphere\" or \"box\")"),
            );
        }
    };
    Ok(NamedRegion {
        name: name.to_string(),
        shape,
    })
}

impl EditDocument {
    /// An empty document.
    pub fn new() -> Self {
        Self {
            regions: vec![],
            edits: vec![],
        }
    }

    /// Names of the scene's objects (id order) and this document's regions, for filters.
    pub fn names(&self, objects: &[String]) -> Names {
        Names::new(
            objects.to_vec(),
            self.regions.iter().map(|r| r.name.clone()).collect(),
        )
    }

    /// Parse and check a document against the scene's object names (id order).
    pub fn parse(text: &str, objects: &[String]) -> Result<Self> {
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
        let names = doc.names(objects);
        let edits = match m.get("edits") {
            None => &vec![],
            Some(Value::Array(a)) => a,
            Some(v) => {
                return err(
                    "edits",
                    format!("expected an array of edits, found {}", kind_of(v)),
                );
            }
        };
        for (i, e) in edits.iter().enumerate() {
            let p = format!("edits[{i}]");
            doc.edits
                .push(doc.edit(At { v: e, path: &p }, &names, objects)?);
        }
        Ok(doc)
    }

    fn region_ref(&self, at: At) -> Result<String> {
        let name = string(at)?;
        if self.regions.iter().any(|r| r.name == name) {
            Ok(name)
        } else {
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
    }

    /// A light- or shadow-linking preset written out as the proxy edit it stands for.
    fn preset(at: At, objects: &[String]) -> Result<Option<Value>> {
        let ty = at.v.get("type").and_then(Value::as_str).unwrap_or("");
        let own: &[&str] = match ty {
            "light_link" | "shadow_link" => &["light", "object"],
            "shadow_proxy" => &["object", "transform"],
            _ => return Ok(None),
        };
        let allowed: Vec<&str> = ["type", "name", "enabled"]
            .iter()
            .chain(own)
            .copied()
            .collect();
        let m = object(at, &allowed)?;
        let name_of = |key: &str| -> Result<String> {
            let p = join(at.path, key);
            let n = match m.get(key) {
                Some(v) => string(At { v, path: &p })?,
                None => return err(&p, format!("missing: an object name ({ty} needs '{key}')")),
            };
            if objects.contains(&n) {
                Ok(n)
            } else {
                err(&p, format!("unknown object '{n}'"))
            }
        };
        let object_name = name_of("object")?;
        let (filter, transform) = match ty {
            // Paths whose first surface from the light is the object: the object is not lit
            // by it (and still blocks it).
            "light_link" => (
                format!("L_{{{}}} X_{{{object_name}}}", name_of("light")?),
                json!({"scale": 1e-4}),
            ),
            // Paths whose first surface from the light is anything else: for them the object
            // is not there (it casts no shadow), while it is still lit.
            "shadow_link" => (
                format!("L_{{{}}} X_!{{{object_name}}}", name_of("light")?),
                json!({"scale": 1e-4}),
            ),
            // Direct light on everything else, seen directly: the proxy casts the shadow.
            _ => (
                format!("L X_!{{{object_name}}} E"),
                match m.get("transform") {
                    Some(t) => t.clone(),
                    None => {
                        return err(
                            &join(at.path, "transform"),
                            "missing: where the shadow's proxy goes",
                        );
                    }
                },
            ),
        };
        let mut out = json!({"type": "proxy", "object": object_name, "filter": filter,
                             "transform": transform});
        for key in ["name", "enabled"] {
            if let Some(v) = m.get(key) {
                out[key] = v.clone();
            }
        }
        if m.get("name").is_none() {
            out["name"] = json!(format!("{ty} {object_name}"));
        }
        Ok(Some(out))
    }

    fn edit(&self, at: At, names: &Names, objects: &[String]) -> Result<Edit> {
        if let Some(expanded) = Self::preset(at, objects)? {
            return self.edit(
                At {
                    v: &expanded,
                    path: at.path,
                },
                names,
                objects,
            );
        }
        const COMMON: [&str; 5] = ["type", "name", "enabled", "filter", "syntax"];
        let ty = match at.v.get("type") {
            Some(v) => string(At {
                v,
                path: &join(at.path, "type"),
            })?,
            None => {
                return err(
                    &join(at.path, "type"),
                    "missing: \"retarget\", \"color\" or \"proxy\"",
                );
            }
        };
        let own: &[&str] = match ty.as_str() {
            "retarget" => &["side", "mode", "region", "anchor", "transform", "bend"],
            "color" => &["scale", "offset", "hue", "saturation"],
            "proxy" => &["object", "transform"],
            other => {
                return err(
                    &join(at.path, "type"),
                    format!(
                        "unknown edit type '{other}' (expected \"retarget\", \"color\", \"proxy\", \"light_link\", \"shadow_link\" or \"shadow_proxy\")"
                    ),
                );
            }
        };
        let allowed: Vec<&str> = COMMON.iter().chain(own).copied().collect();
        let m = object(at, &allowed)?;
        let mut b = String::new();
        let name =
            opt(m, at.path, "name", &mut b).map_or(Ok(format!("edit {}", at.path)), string)?;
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
        let syntax = match m.get("syntax").and_then(Value::as_str) {
            None if !m.contains_key("syntax") => Syntax::Heckbert,
            Some("heckbert") => Syntax::Heckbert,
            Some("lpe") => Syntax::Lpe,
            _ => return err(&join(at.path, "syntax"), "expected \"heckbert\" or \"lpe\""),
        };
        let fp = join(at.path, "filter");
        let text = match m.get("filter") {
            Some(v) => string(At { v, path: &fp })?,
            None => return err(&fp, "missing: a path expression, e.g. \"L S+ X@P\""),
        };
        let parsed = match syntax {
            Syntax::Heckbert => pathspace_paths::parse(&text, names),
            Syntax::Lpe => pathspace_paths::parse_lpe(&text, names),
        };
        let pattern = parsed.map_or_else(|e| err(&fp, e.to_string()), Ok)?;
        let filter = Filter {
            text,
            syntax,
            pattern,
        };
        let object_ref = |at: At| -> Result<String> {
            let n = string(at)?;
            if objects.contains(&n) || n.parse::<usize>().is_ok_and(|i| i < objects.len()) {
                Ok(n)
            } else {
                let near: Vec<&String> = objects
                    .iter()
                    .filter(|o| pathspace_paths::names::edit_distance(o, &n) <= 2)
                    .collect();
                err(
                    at.path,
                    match near.first() {
                        Some(o) => format!("unknown object '{n}' (did you mean '{o}'?)"),
                        None => format!("unknown object '{n}'"),
                    },
                )
            }
        };
        let kind = match ty.as_str() {
            "retarget" => {
                let side = match m.get("side").and_then(Value::as_str) {
                    None if !m.contains_key("side") => Side::Light,
                    Some("light") => Side::Light,
                    Some("eye") => Side::Eye,
                    _ => return err(&join(at.path, "side"), "expected \"light\" or \"eye\""),
                };
                let mode = match m.get("mode").and_then(Value::as_str) {
                    None if !m.contains_key("mode") => RetargetMode::Region,
                    Some("region") => RetargetMode::Region,
                    Some("all") => RetargetMode::All,
                    _ => return err(&join(at.path, "mode"), "expected \"region\" or \"all\""),
                };
                let region = opt(m, at.path, "region", &mut b)
                    .map(|a| self.region_ref(a))
                    .transpose()?;
                if mode == RetargetMode::Region && region.is_none() {
                    return err(
                        &join(at.path, "region"),
                        "mode \"region\" needs the source region's name",
                    );
                }
                let ap = join(at.path, "anchor");
                let anchor = match m.get("anchor") {
                    None => Anchor::Region,
                    Some(Value::String(s)) if s == "region" => Anchor::Region,
                    Some(Value::Object(o)) if o.contains_key("object") => {
                        object(
                            At {
                                v: m.get("anchor").expect("present"),
                                path: &ap,
                            },
                            &["object"],
                        )?;
                        Anchor::Object(object_ref(At {
                            v: &o["object"],
                            path: &join(&ap, "object"),
                        })?)
                    }
                    Some(v) => {
                        Anchor::Point(track_vec3(At { v, path: &ap }, false).map_err(|mut e| {
                            e.message = format!(
                                "expected \"region\", {{\"object\": name}} or a point: {}",
                                e.message
                            );
                            e
                        })?)
                    }
                };
                if anchor == Anchor::Region && region.is_none() {
                    return err(&ap, "the anchor \"region\" needs a source region");
                }
                let transform = required_transform(m, at.path)?;
                let bend = match m.get("bend") {
                    None => None,
                    Some(v) => {
                        let bp = join(at.path, "bend");
                        let bm = object(At { v, path: &bp }, &["control", "segments"])?;
                        let cp = join(&bp, "control");
                        let control = match bm.get("control") {
                            Some(v) => track_vec3(At { v, path: &cp }, false)?,
                            None => return err(&cp, "missing: the curve's control point"),
                        };
                        let segments = match bm.get("segments") {
                            None => 8,
                            Some(v) => match v.as_u64() {
                                Some(n @ 1..=256) => n as u32,
                                _ => {
                                    return err(
                                        &join(&bp, "segments"),
                                        "expected an integer from 1 to 256",
                                    );
                                }
                            },
                        };
                        Some(Bend { control, segments })
                    }
                };
                EditKind::Retarget {
                    side,
                    mode,
                    region,
                    anchor,
                    transform,
                    bend,
                }
            }
            "color" => {
                let get3 = |key: &str, default: Vec3, b: &mut String| -> Result<Track<Vec3>> {
                    opt(m, at.path, key, b)
                        .map_or(Ok(Track::Constant(default)), |a| track_vec3(a, true))
                };
                let scale = get3("scale", Vec3::ONE, &mut b)?;
                let offset = get3("offset", Vec3::ZERO, &mut b)?;
                let hue =
                    opt(m, at.path, "hue", &mut b).map_or(Ok(Track::Constant(0.0)), track_f32)?;
                let saturation = opt(m, at.path, "saturation", &mut b)
                    .map_or(Ok(Track::Constant(1.0)), track_f32)?;
                EditKind::Color {
                    scale,
                    offset,
                    hue,
                    saturation,
                }
            }
            _ => {
                let op = join(at.path, "object");
                let object = match m.get("object") {
                    Some(v) => object_ref(At { v, path: &op })?,
                    None => return err(&op, "missing: the name of the object the proxy copies"),
                };
                let transform = required_transform(m, at.path)?;
                EditKind::Proxy { object, transform }
            }
        };
        Ok(Edit {
            name,
            enabled,
            filter,
            kind,
        })
    }

    /// Read and check a file.
    pub fn load(path: &Path, objects: &[String]) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| EditError {
            file: Some(path.to_path_buf()),
            location: Location::Path("(file)".into()),
            message: format!("cannot read: {e}"),
        })?;
        Self::parse(&text, objects).map_err(|mut e| {
            e.file = Some(path.to_path_buf());
            e
        })
    }

    /// The document as JSON (what [`EditDocument::save`] writes).
    pub fn to_json(&self) -> Value {
        let regions: Map<String, Value> = self
            .regions
            .iter()
            .map(|r| {
                let v = match &r.shape {
                    RegionShape::Sphere { center, radius } => json!({
                        "type": "sphere", "center": track_json(center, v3), "radius": track_json(radius, |x| json!(x)),
                    }),
                    RegionShape::Box { center, half, rotate } => json!({
                        "type": "box", "center": track_json(center, v3), "half": track_json(half, v3),
                        "rotate": track_json(rotate, v3),
                    }),
                };
                (r.name.clone(), v)
            })
            .collect();
        let edits: Vec<Value> = self
            .edits
            .iter()
            .map(|e| {
                let mut o = json!({
                    "name": e.name,
                    "enabled": e.enabled,
                    "filter": e.filter.text,
                    "syntax": match e.filter.syntax { Syntax::Heckbert => "heckbert", Syntax::Lpe => "lpe" },
                });
                let m = o.as_object_mut().expect("object");
                match &e.kind {
                    EditKind::Retarget { side, mode, region, anchor, transform, bend } => {
                        m.insert("type".into(), json!("retarget"));
                        m.insert("side".into(), json!(if *side == Side::Light { "light" } else { "eye" }));
                        m.insert("mode".into(), json!(if *mode == RetargetMode::Region { "region" } else { "all" }));
                        if let Some(r) = region {
                            m.insert("region".into(), json!(r));
                        }
                        m.insert("anchor".into(), match anchor {
                            Anchor::Region => json!("region"),
                            Anchor::Object(o) => json!({"object": o}),
                            Anchor::Point(p) => track_json(p, v3),
                        });
                        m.insert("transform".into(), transform_json(transform));
                        if let Some(b) = bend {
                            m.insert("bend".into(), json!({"control": track_json(&b.control, v3), "segments": b.segments}));
                        }
                    }
                    EditKind::Color { scale, offset, hue, saturation } => {
                        m.insert("type".into(), json!("color"));
                        m.insert("scale".into(), track_json(scale, v3));
                        m.insert("offset".into(), track_json(offset, v3));
                        m.insert("hue".into(), track_json(hue, |x| json!(x)));
                        m.insert("saturation".into(), track_json(saturation, |x| json!(x)));
                    }
                    EditKind::Proxy { object, transform } => {
                        m.insert("type".into(), json!("proxy"));
                        m.insert("object".into(), json!(object));
                        m.insert("transform".into(), transform_json(transform));
                    }
                }
                o
            })
            .collect();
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

impl Default for EditDocument {
    fn default() -> Self {
        Self::new()
    }
}

fn v3(v: Vec3) -> Value {
    json!([v.x, v.y, v.z])
}

fn track_json<T: Copy>(t: &Track<T>, value: impl Fn(T) -> Value) -> Value {
    match t {
        Track::Constant(v) => value(*v),
        Track::Keys { keys, interp } => json!({
            "keys": keys.iter().map(|(t, v)| json!({"t": t, "v": value(*v)})).collect::<Vec<_>>(),
            "interp": if *interp == Interp::Linear { "linear" } else { "smooth" },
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
