//! glTF 2.0 scenes (`.gltf` with `.bin` buffers and images, or binary `.glb`): meshes, the
//! node hierarchy, perspective cameras, `KHR_lights_punctual` lights, metallic-roughness
//! materials with their extensions, and node animations. The loader keeps the hierarchy and
//! the animations as a [`Rig`], which gives the scene at any time.
//!
//! docs/gltf.md lists what is supported, the units and the conventions. Bad input (malformed
//! JSON or GLB, missing buffers, unsupported required extensions, out-of-range indices,
//! non-finite values) is an error naming the file and the accessor, node, mesh or extension.

mod bake;
mod data;
mod material;
mod mesh;
mod nodes;
mod punctual;
#[cfg(test)]
mod tests;

pub use bake::bake;

use crate::Scene;
use crate::error::{SceneError, SourceLocation};
use crate::io::LoadOptions;
use crate::rig::Rig;
use std::path::{Path, PathBuf};

/// Extensions this loader implements; a file that requires any other is refused.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_transmission",
    "KHR_materials_ior",
    "KHR_materials_volume",
    "KHR_materials_specular",
    "KHR_materials_emissive_strength",
    "KHR_materials_clearcoat",
];

/// The loader's state: the file, its document and buffers, and the scene being built.
pub(crate) struct Loader<'a> {
    pub file: &'a Path,
    pub base_dir: PathBuf,
    pub options: &'a LoadOptions,
    pub doc: gltf::Document,
    pub buffers: Vec<Vec<u8>>,
    pub files: Vec<PathBuf>,
}

impl Loader<'_> {
    /// An error about the file's content.
    pub fn invalid(&self, message: impl Into<String>) -> SceneError {
        invalid(self.file, message)
    }
}

/// An error about `file`'s content.
pub(crate) fn invalid(file: &Path, message: impl Into<String>) -> SceneError {
    SceneError::Invalid {
        at: SourceLocation {
            file: file.to_path_buf(),
            pos: None,
        },
        message: message.into(),
    }
}

/// Load a glTF file as a rig (the scene graph with its animations).
pub fn load_gltf_rig(path: &Path, options: &LoadOptions) -> Result<Rig, SceneError> {
    let bytes = std::fs::read(path).map_err(|source| SceneError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    load_gltf_rig_slice(&bytes, path, options)
}

/// [`load_gltf_rig`] from the file's bytes; `path` names it and resolves relative URIs.
pub fn load_gltf_rig_slice(
    bytes: &[u8],
    path: &Path,
    options: &LoadOptions,
) -> Result<Rig, SceneError> {
    let malformed =
        |e: gltf::Error| invalid(path, format!("malformed glTF: {}", describe_error(&e)));
    let gltf = gltf::Gltf::from_slice_without_validation(bytes).map_err(malformed)?;
    check_extensions(path, &gltf.document)?;
    // The gltf crate validates indices and required values but refuses required extensions it
    // has no types for (some of which this loader reads from the raw JSON): validate without them.
    let mut root = gltf.document.into_json();
    root.extensions_required
        .retain(|e| gltf::json::extensions::ENABLED_EXTENSIONS.contains(&e.as_str()));
    let doc = gltf::Document::from_json(root).map_err(malformed)?;
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut loader = Loader {
        file: path,
        base_dir,
        options,
        doc,
        buffers: vec![],
        files: vec![path.to_path_buf()],
    };
    loader.buffers = data::load_buffers(&mut loader, gltf.blob)?;
    let mut rig = nodes::build(&mut loader)?;
    rig.template.files = loader.files;
    Ok(rig)
}

/// Load a glTF file as a scene at time `time` (seconds; 0 for a static file).
pub fn load_gltf(path: &Path, options: &LoadOptions, time: f32) -> Result<Scene, SceneError> {
    let rig = load_gltf_rig(path, options)?;
    rig.scene_at(time).map_err(|m| invalid(path, m))
}

/// The gltf crate's message, with the JSON path of validation errors.
fn describe_error(e: &gltf::Error) -> String {
    match e {
        gltf::Error::Validation(list) => list
            .iter()
            .take(3)
            .map(|(path, err)| format!("{path}: {err}"))
            .collect::<Vec<_>>()
            .join("; "),
        other => other.to_string(),
    }
}

/// Refuse required extensions the loader does not implement; warn about used ones.
fn check_extensions(path: &Path, doc: &gltf::Document) -> Result<(), SceneError> {
    for ext in doc.extensions_required() {
        if !SUPPORTED_EXTENSIONS.contains(&ext) {
            return Err(invalid(
                path,
                format!(
                    "extensionsRequired: '{ext}' is not supported (supported: {})",
                    SUPPORTED_EXTENSIONS.join(", ")
                ),
            ));
        }
    }
    for ext in doc.extensions_used() {
        if !SUPPORTED_EXTENSIONS.contains(&ext) {
            tracing::warn!(
                "{}: extension '{ext}' is not supported and is ignored",
                path.display()
            );
        }
    }
    Ok(())
}
