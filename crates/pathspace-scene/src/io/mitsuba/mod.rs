//! Mitsuba 3 XML scenes (the subset pathspace renders).
//!
//! | element      | types                                                                          |
//! |--------------|--------------------------------------------------------------------------------|
//! | `shape`      | `obj`, `ply`, `sphere`, `rectangle`, `cube`, `disk`                            |
//! | `bsdf`       | `diffuse`, `conductor`, `roughconductor`, `dielectric`, `thindielectric`,      |
//! |              | `roughdielectric`, `plastic`, `roughplastic`, `twosided`                       |
//! | `emitter`    | `area` (inside a shape), `point`, `spot`, `directional`, `constant`            |
//! | `texture`    | `bitmap` (PNG/JPEG)                                                            |
//! | `sensor`     | `perspective` with `hdrfilm` (`box`/`gaussian` rfilter) and any sampler         |
//! | `integrator` | `path` (`max_depth`, `rr_depth`)                                               |
//!
//! `<default>` values and `$name` substitution, `<ref>`, `id` as object and material names
//! and `to_world` transforms are supported. Anything else is an error naming the file, line and
//! column; parameters pathspace does not use are skipped with a logged warning. Numbers must
//! be finite and within the ranges of [`crate::limits`].
//!
//! Mesh and texture file names are resolved relative to the scene file's folder, and may
//! leave it (`../meshes/bunny.ply`, absolute paths), as in Mitsuba; [`LoadOptions::confine`]
//! refuses any file outside that folder (symbolic links are followed before the check).

mod bsdf;
mod elements;
mod props;
pub mod tables;

use crate::Scene;
use crate::error::{SceneError, SourceLocation};
use crate::limits::MAX_NESTING;
use roxmltree::{Document, Node};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Shared state for resolving locations, attributes and `$name` parameters.
pub struct Ctx<'a, 'input> {
    file: PathBuf,
    base_dir: PathBuf,
    doc: &'a Document<'input>,
    params: HashMap<String, String>,
    confine: bool,
    /// Every file name resolved so far.
    files: std::cell::RefCell<Vec<PathBuf>>,
}

/// How a scene file is read.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// Refuse mesh and texture files outside the scene file's folder.
    pub confine: bool,
    /// The camera to use, by name (glTF files with several cameras).
    pub camera: Option<String>,
}

impl<'a, 'input> Ctx<'a, 'input> {
    /// Location of a node in the file.
    pub fn loc(&self, node: Node) -> SourceLocation {
        let p = self.doc.text_pos_at(node.range().start);
        SourceLocation {
            file: self.file.clone(),
            pos: Some((p.row, p.col)),
        }
    }

    /// An error at a node.
    pub fn invalid(&self, node: Node, message: impl Into<String>) -> SceneError {
        SceneError::Invalid {
            at: self.loc(node),
            message: message.into(),
        }
    }

    /// An attribute with `$name` parameters substituted.
    pub fn attr(&self, node: Node, name: &str) -> Result<Option<String>, SceneError> {
        let Some(raw) = node.attribute(name) else {
            return Ok(None);
        };
        self.substitute(node, raw).map(Some)
    }

    /// A mandatory attribute.
    pub fn required_attr(&self, node: Node, name: &str) -> Result<String, SceneError> {
        self.attr(node, name)?.ok_or_else(|| {
            self.invalid(
                node,
                format!("<{}> needs a '{name}' attribute", node.tag_name().name()),
            )
        })
    }

    fn substitute(&self, node: Node, raw: &str) -> Result<String, SceneError> {
        if !raw.contains('$') {
            return Ok(raw.to_string());
        }
        let mut out = String::new();
        let mut rest = raw;
        while let Some(i) = rest.find('$') {
            out.push_str(&rest[..i]);
            let after = &rest[i + 1..];
            let len = after
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(after.len());
            let key = &after[..len];
            let value = self.params.get(key).ok_or_else(|| {
                self.invalid(
                    node,
                    format!(
                        "parameter '${key}' has no <default> and was not given on the command line"
                    ),
                )
            })?;
            out.push_str(value);
            rest = &after[len..];
        }
        out.push_str(rest);
        Ok(out)
    }

    /// Resolve a file name (given at `node`) relative to the scene file's folder; in confined
    /// mode, a name outside that folder is an error.
    pub fn resolve(&self, node: Node, name: &str) -> Result<PathBuf, SceneError> {
        let p = Path::new(name);
        let path = if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.base_dir.join(p)
        };
        if self.confine && !self.is_inside(&path) {
            return Err(self.invalid(
                node,
                format!(
                    "'{name}' is outside the scene's folder (refused by --confine: use a relative path without '..')"
                ),
            ));
        }
        self.files.borrow_mut().push(path.clone());
        Ok(path)
    }

    fn is_inside(&self, path: &Path) -> bool {
        crate::io::is_inside(&self.base_dir, path)
    }
}

/// Load a Mitsuba 3 XML scene; `params` override `<default>` values (like `mitsuba -D`).
pub fn load_mitsuba(path: &Path, params: &[(String, String)]) -> Result<Scene, SceneError> {
    load_mitsuba_with(path, params, &LoadOptions::default())
}

/// [`load_mitsuba`] with options.
pub fn load_mitsuba_with(
    path: &Path,
    params: &[(String, String)],
    options: &LoadOptions,
) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    load_mitsuba_str_with(&text, path, params, options)
}

/// Load a scene from XML text; `path` names the file for messages and resolves relative paths.
pub fn load_mitsuba_str(
    text: &str,
    path: &Path,
    params: &[(String, String)],
) -> Result<Scene, SceneError> {
    load_mitsuba_str_with(text, path, params, &LoadOptions::default())
}

/// [`load_mitsuba_str`] with options.
pub fn load_mitsuba_str_with(
    text: &str,
    path: &Path,
    params: &[(String, String)],
    options: &LoadOptions,
) -> Result<Scene, SceneError> {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let doc = Document::parse_with_options(text, opts).map_err(|e| {
        let p = e.pos();
        SceneError::Xml {
            at: SourceLocation {
                file: path.to_path_buf(),
                pos: Some((p.row, p.col)),
            },
            message: e.to_string(),
        }
    })?;
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut ctx = Ctx {
        file: path.to_path_buf(),
        base_dir,
        doc: &doc,
        params: HashMap::new(),
        confine: options.confine,
        files: std::cell::RefCell::new(vec![path.to_path_buf()]),
    };
    check_nesting(&ctx)?;
    let root = doc.root_element();
    if root.tag_name().name() != "scene" {
        return Err(ctx.invalid(
            root,
            format!(
                "expected <scene> as the root element, found <{}>",
                root.tag_name().name()
            ),
        ));
    }
    // Defaults first (they may appear anywhere at the top level), then command-line overrides.
    for d in root
        .children()
        .filter(|c| c.is_element() && c.tag_name().name() == "default")
    {
        let name = ctx.required_attr(d, "name")?;
        let value = ctx.required_attr(d, "value")?;
        ctx.params.insert(name, value);
    }
    for (k, v) in params {
        ctx.params.insert(k.clone(), v.clone());
    }
    let mut scene = elements::SceneBuilder::new(&ctx).build(root)?;
    scene.files = ctx.files.take();
    Ok(scene)
}

/// Refuse documents nested deeper than [`MAX_NESTING`] elements (the loader recurses through
/// nested BSDFs); depths are counted in one pass over the nodes, parents before children.
fn check_nesting(ctx: &Ctx) -> Result<(), SceneError> {
    let mut depth = vec![0usize; ctx.doc.descendants().count()];
    for node in ctx.doc.descendants() {
        let d = node.parent().map_or(0, |p| depth[p.id().get_usize()] + 1);
        depth[node.id().get_usize()] = d;
        if d > MAX_NESTING {
            return Err(ctx.invalid(
                node,
                format!("elements are nested more than {MAX_NESTING} deep"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
