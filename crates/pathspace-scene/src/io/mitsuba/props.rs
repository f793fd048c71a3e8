//! Typed property values of a Mitsuba 3 XML element (`<float>`, `<rgb>`, `<transform>`, ...),
//! with `$name` substitution from `<default>` values.

use super::Ctx;
use crate::error::SceneError;
use crate::limits::MAX_COORDINATE;
use pathspace_math::{Mat4, Rgb, Transform, Vec3};
use roxmltree::Node;
use std::cell::Cell;

/// One parsed property value.
#[derive(Clone, Debug)]
pub enum Value {
    Float(f32),
    Int(i64),
    Bool(bool),
    Str(String),
    Rgb(Rgb),
    Vec3(Vec3),
    Transform(Transform),
}

impl Value {
    fn type_name(&self) -> &'static str {
        match self {
            Value::Float(_) => "float",
            Value::Int(_) => "integer",
            Value::Bool(_) => "boolean",
            Value::Str(_) => "string",
            Value::Rgb(_) => "rgb",
            Value::Vec3(_) => "point/vector",
            Value::Transform(_) => "transform",
        }
    }
}

/// The named scalar properties of one element.
pub struct Props<'a, 'input> {
    entries: Vec<(String, Node<'a, 'input>, Value, Cell<bool>)>,
    owner: Node<'a, 'input>,
}

const VALUE_TAGS: &[&str] = &[
    "float",
    "integer",
    "boolean",
    "string",
    "rgb",
    "spectrum",
    "point",
    "vector",
    "transform",
];

/// A finite `f32` (`inf`, `nan` and numbers beyond ±3.4e38 are not).
pub fn parse_f32(s: &str) -> Option<f32> {
    s.trim().parse::<f32>().ok().filter(|x| x.is_finite())
}

/// Split a list of finite numbers separated by commas and/or whitespace.
pub fn parse_numbers(s: &str) -> Option<Vec<f32>> {
    s.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(parse_f32)
        .collect()
}

impl<'a, 'input> Props<'a, 'input> {
    /// Parse the value children of `node`.
    pub fn parse(ctx: &Ctx<'a, 'input>, node: Node<'a, 'input>) -> Result<Self, SceneError> {
        let mut entries = vec![];
        for child in node.children().filter(|c| c.is_element()) {
            let tag = child.tag_name().name();
            if !VALUE_TAGS.contains(&tag) {
                continue;
            }
            let name = ctx.required_attr(child, "name")?;
            let value = parse_value(ctx, child, tag)?;
            if entries.iter().any(|(n, ..): &(String, _, _, _)| *n == name) {
                return Err(ctx.invalid(child, format!("property '{name}' is given twice")));
            }
            entries.push((name, child, value, Cell::new(false)));
        }
        Ok(Self {
            entries,
            owner: node,
        })
    }

    fn get(&self, name: &str) -> Option<(&Node<'a, 'input>, &Value)> {
        self.entries.iter().find(|e| e.0 == name).map(|e| {
            e.3.set(true);
            (&e.1, &e.2)
        })
    }

    fn wrong_type(ctx: &Ctx, node: &Node, name: &str, v: &Value, expected: &str) -> SceneError {
        ctx.invalid(
            *node,
            format!(
                "property '{name}' is a {}, expected {expected}",
                v.type_name()
            ),
        )
    }

    /// Whether the property is present and holds a string.
    pub fn is_string(&self, name: &str) -> bool {
        self.entries
            .iter()
            .any(|e| e.0 == name && matches!(e.2, Value::Str(_)))
    }

    /// Whether the property is present.
    pub fn has(&self, name: &str) -> bool {
        self.entries.iter().any(|e| e.0 == name)
    }

    /// A float (integers are accepted).
    pub fn float(&self, ctx: &Ctx, name: &str, default: f32) -> Result<f32, SceneError> {
        match self.get(name) {
            None => Ok(default),
            Some((_, Value::Float(f))) => Ok(*f),
            Some((_, Value::Int(i))) => Ok(*i as f32),
            Some((n, v)) => Err(Self::wrong_type(ctx, n, name, v, "a float")),
        }
    }

    /// A float that passes `ok` (`expected` says what passes, for the message).
    pub fn float_where(
        &self,
        ctx: &Ctx,
        name: &str,
        default: f32,
        ok: impl Fn(f32) -> bool,
        expected: &str,
    ) -> Result<f32, SceneError> {
        let v = self.float(ctx, name, default)?;
        if ok(v) {
            return Ok(v);
        }
        Err(self.out_of_range(ctx, name, &v.to_string(), expected))
    }

    /// An RGB colour whose every channel passes `ok`.
    pub fn rgb_where(
        &self,
        ctx: &Ctx,
        name: &str,
        ok: impl Fn(f32) -> bool,
        expected: &str,
    ) -> Result<Option<Rgb>, SceneError> {
        let v = self.rgb(ctx, name)?;
        match v {
            Some(c) if !c.to_array().into_iter().all(ok) => {
                let found = format!("{}, {}, {}", c.x, c.y, c.z);
                Err(self.out_of_range(ctx, name, &found, expected))
            }
            _ => Ok(v),
        }
    }

    /// A point or vector whose every coordinate is within ±[`MAX_COORDINATE`].
    pub fn vec3_in_range(&self, ctx: &Ctx, name: &str) -> Result<Option<Vec3>, SceneError> {
        let v = self.vec3(ctx, name)?;
        match v {
            Some(p) if !p.to_array().iter().all(|x| x.abs() <= MAX_COORDINATE) => {
                let found = format!("{}, {}, {}", p.x, p.y, p.z);
                let expected = format!("within ±{MAX_COORDINATE:e}");
                Err(self.out_of_range(ctx, name, &found, &expected))
            }
            _ => Ok(v),
        }
    }

    /// An integer in `range`.
    pub fn int_in(
        &self,
        ctx: &Ctx,
        name: &str,
        default: i64,
        range: std::ops::RangeInclusive<i64>,
    ) -> Result<i64, SceneError> {
        let v = self.int(ctx, name, default)?;
        if range.contains(&v) {
            return Ok(v);
        }
        let expected = format!("from {} to {}", range.start(), range.end());
        Err(self.out_of_range(ctx, name, &v.to_string(), &expected))
    }

    /// "'name' must be ..., found ..." at the property's node (else at the element).
    fn out_of_range(&self, ctx: &Ctx, name: &str, found: &str, expected: &str) -> SceneError {
        let node = (self.entries.iter().find(|e| e.0 == name)).map_or(self.owner, |e| e.1);
        ctx.invalid(node, format!("'{name}' must be {expected}, found {found}"))
    }

    /// An integer.
    pub fn int(&self, ctx: &Ctx, name: &str, default: i64) -> Result<i64, SceneError> {
        match self.get(name) {
            None => Ok(default),
            Some((_, Value::Int(i))) => Ok(*i),
            Some((n, v)) => Err(Self::wrong_type(ctx, n, name, v, "an integer")),
        }
    }

    /// A boolean.
    pub fn bool(&self, ctx: &Ctx, name: &str, default: bool) -> Result<bool, SceneError> {
        match self.get(name) {
            None => Ok(default),
            Some((_, Value::Bool(b))) => Ok(*b),
            Some((n, v)) => Err(Self::wrong_type(ctx, n, name, v, "a boolean")),
        }
    }

    /// A string, with the node it came from.
    pub fn string(
        &self,
        ctx: &Ctx,
        name: &str,
    ) -> Result<Option<(String, Node<'a, 'input>)>, SceneError> {
        match self.get(name) {
            None => Ok(None),
            Some((n, Value::Str(s))) => Ok(Some((s.clone(), *n))),
            Some((n, v)) => Err(Self::wrong_type(ctx, n, name, v, "a string")),
        }
    }

    /// An RGB colour (a float is a grey).
    pub fn rgb(&self, ctx: &Ctx, name: &str) -> Result<Option<Rgb>, SceneError> {
        match self.get(name) {
            None => Ok(None),
            Some((_, Value::Rgb(c))) => Ok(Some(*c)),
            Some((_, Value::Float(f))) => Ok(Some(Rgb::splat(*f))),
            Some((_, Value::Int(i))) => Ok(Some(Rgb::splat(*i as f32))),
            Some((n, v)) => Err(Self::wrong_type(ctx, n, name, v, "an rgb or spectrum")),
        }
    }

    /// A point or vector.
    pub fn vec3(&self, ctx: &Ctx, name: &str) -> Result<Option<Vec3>, SceneError> {
        match self.get(name) {
            None => Ok(None),
            Some((_, Value::Vec3(p))) => Ok(Some(*p)),
            Some((n, v)) => Err(Self::wrong_type(ctx, n, name, v, "a point or vector")),
        }
    }

    /// A transform (identity when absent).
    pub fn transform(&self, ctx: &Ctx, name: &str) -> Result<Transform, SceneError> {
        match self.get(name) {
            None => Ok(Transform::IDENTITY),
            Some((_, Value::Transform(t))) => Ok(*t),
            Some((n, v)) => Err(Self::wrong_type(ctx, n, name, v, "a transform")),
        }
    }

    /// Log the properties nobody asked for; Mitsuba would reject them, pathspace skips them.
    pub fn warn_unused(&self, ctx: &Ctx) {
        for (name, node, _, used) in &self.entries {
            if !used.get() {
                tracing::warn!(
                    "{}: ignoring parameter '{name}' of <{} type=\"{}\"> (not used by pathspace)",
                    ctx.loc(*node),
                    self.owner.tag_name().name(),
                    self.owner.attribute("type").unwrap_or("")
                );
            }
        }
    }
}

fn parse_value(ctx: &Ctx, node: Node, tag: &str) -> Result<Value, SceneError> {
    let value = || ctx.required_attr(node, "value");
    let nums = |s: &str, what: &str| {
        parse_numbers(s).ok_or_else(|| ctx.invalid(node, format!("expected {what}, found '{s}'")))
    };
    Ok(match tag {
        "float" => {
            let s = value()?;
            Value::Float(parse_f32(&s).ok_or_else(|| {
                ctx.invalid(
                    node,
                    format!("expected a finite number (within ±3.4e38), found '{s}'"),
                )
            })?)
        }
        "integer" => {
            let s = value()?;
            Value::Int(
                s.trim()
                    .parse()
                    .map_err(|_| ctx.invalid(node, format!("expected an integer, found '{s}'")))?,
            )
        }
        "boolean" => match value()?.trim() {
            "true" => Value::Bool(true),
            "false" => Value::Bool(false),
            s => return Err(ctx.invalid(node, format!("expected 'true' or 'false', found '{s}'"))),
        },
        "string" => Value::Str(value()?),
        "rgb" => {
            let s = value()?;
            match nums(&s, "one or three finite numbers")?.as_slice() {
                [g] => Value::Rgb(Rgb::splat(*g)),
                [r, g, b] => Value::Rgb(Rgb::new(*r, *g, *b)),
                _ => {
                    return Err(ctx.invalid(
                        node,
                        format!("expected one or three finite numbers, found '{s}'"),
                    ));
                }
            }
        }
        "spectrum" => {
            let s = value()?;
            match parse_numbers(&s).as_deref() {
                Some([g]) => Value::Rgb(Rgb::splat(*g)),
                _ => {
                    return Err(ctx.invalid(
                        node,
                        format!("expected a single finite uniform value, found '{s}' (spectral curves are not supported; use <rgb>)"),
                    ));
                }
            }
        }
        "point" | "vector" => Value::Vec3(vec3_attrs(ctx, node, 0.0)?),
        "transform" => Value::Transform(parse_transform(ctx, node)?),
        _ => unreachable!("VALUE_TAGS lists the handled tags"),
    })
}

/// A vector from `value="x, y, z"` or from `x`, `y`, `z` attributes (missing ones = `default`).
fn vec3_attrs(ctx: &Ctx, node: Node, default: f32) -> Result<Vec3, SceneError> {
    if let Some(s) = ctx.attr(node, "value")? {
        return match parse_numbers(&s).as_deref() {
            Some([x, y, z]) => Ok(Vec3::new(*x, *y, *z)),
            Some([s]) => Ok(Vec3::splat(*s)),
            _ => Err(ctx.invalid(
                node,
                format!("expected three finite numbers 'x, y, z', found '{s}'"),
            )),
        };
    }
    let mut v = Vec3::splat(default);
    for (i, axis) in ["x", "y", "z"].iter().enumerate() {
        if let Some(s) = ctx.attr(node, axis)? {
            v[i] = parse_f32(&s).ok_or_else(|| {
                ctx.invalid(
                    node,
                    format!("expected a finite number for '{axis}', found '{s}'"),
                )
            })?;
        }
    }
    Ok(v)
}

fn vec3_attr(ctx: &Ctx, node: Node, name: &str) -> Result<Option<Vec3>, SceneError> {
    let Some(s) = ctx.attr(node, name)? else {
        return Ok(None);
    };
    match parse_numbers(&s).as_deref() {
        Some([x, y, z]) => Ok(Some(Vec3::new(*x, *y, *z))),
        _ => Err(ctx.invalid(
            node,
            format!("expected three finite numbers for '{name}', found '{s}'"),
        )),
    }
}

/// Parse `<transform>`: each child operation is left-multiplied onto what came before.
pub fn parse_transform(ctx: &Ctx, node: Node) -> Result<Transform, SceneError> {
    let mut t = Transform::IDENTITY;
    for op in node.children().filter(|c| c.is_element()) {
        let singular = || {
            ctx.invalid(
                op,
                "this transform is singular (zero scale, zero axis or degenerate look-at)",
            )
        };
        let next = match op.tag_name().name() {
            "translate" => Transform::translate(vec3_attrs(ctx, op, 0.0)?),
            "scale" => Transform::scale(vec3_attrs(ctx, op, 1.0)?).ok_or_else(singular)?,
            "rotate" => {
                let axis = vec3_attrs(ctx, op, 0.0)?;
                let angle = ctx.required_attr(op, "angle")?;
                let angle = parse_f32(&angle).ok_or_else(|| {
                    ctx.invalid(
                        op,
                        format!("expected a finite number for 'angle', found '{angle}'"),
                    )
                })?;
                Transform::rotate(axis, angle).ok_or_else(singular)?
            }
            "matrix" => {
                let s = ctx.required_attr(op, "value")?;
                let m = match parse_numbers(&s) {
                    Some(v) if v.len() == 16 => {
                        Mat4::from_cols_array(&v.try_into().unwrap()).transpose()
                    }
                    Some(v) if v.len() == 9 => {
                        let mut a = [0.0; 16];
                        for r in 0..3 {
                            for c in 0..3 {
                                a[r * 4 + c] = v[r * 3 + c];
                            }
                        }
                        a[15] = 1.0;
                        Mat4::from_cols_array(&a).transpose()
                    }
                    _ => {
                        return Err(ctx.invalid(
                            op,
                            format!("expected 16 (or 9) numbers in row-major order, found '{s}'"),
                        ));
                    }
                };
                Transform::from_matrix(m).ok_or_else(singular)?
            }
            "lookat" => {
                let origin = vec3_attr(ctx, op, "origin")?
                    .ok_or_else(|| ctx.invalid(op, "<lookat> needs 'origin'"))?;
                let target = vec3_attr(ctx, op, "target")?
                    .ok_or_else(|| ctx.invalid(op, "<lookat> needs 'target'"))?;
                let up = match vec3_attr(ctx, op, "up")? {
                    Some(u) => u,
                    None => {
                        let d = (target - origin).normalize_or_zero();
                        if d.y.abs() < 0.99 { Vec3::Y } else { Vec3::Z }
                    }
                };
                Transform::look_at(origin, target, up).ok_or_else(singular)?
            }
            other => {
                return Err(ctx.invalid(op, format!("unknown transform operation <{other}> (expected translate, rotate, scale, matrix or lookat)")));
            }
        };
        t = next.compose(&t);
        if !transform_in_range(&t) {
            return Err(ctx.invalid(
                op,
                format!(
                    "the transform is out of range: its matrix and inverse must be finite with entries within ±{MAX_COORDINATE:e}"
                ),
            ));
        }
    }
    Ok(t)
}

/// Whether a transform and its inverse are finite with entries within ±[`MAX_COORDINATE`].
fn transform_in_range(t: &Transform) -> bool {
    let ok = |m: &Mat4| {
        m.to_cols_array()
            .iter()
            .all(|x| x.is_finite() && x.abs() <= MAX_COORDINATE)
    };
    ok(&t.m) && ok(&t.inv)
}
