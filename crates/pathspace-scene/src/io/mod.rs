//! Scene file loaders: Mitsuba 3 XML and glTF 2.0 scenes, OBJ / PLY meshes, and
//! [`load_scene`], which picks the loader by file extension.

pub mod gltf;
pub mod mitsuba;
pub mod obj;
pub mod ply;

pub use self::gltf::{bake as bake_gltf, load_gltf, load_gltf_rig, load_gltf_rig_slice};
pub use mitsuba::{
    LoadOptions, load_mitsuba, load_mitsuba_str, load_mitsuba_str_with, load_mitsuba_with,
};

use crate::error::{SceneError, SourceLocation};
use crate::{Rig, Scene};
use std::path::Path;

/// A loaded scene file: the scene at time 0, and for animated glTF files the rig that gives
/// it at any other time.
pub struct Loaded {
    /// The scene at time 0.
    pub scene: Scene,
    /// The node hierarchy and animation, when the file animates anything.
    pub rig: Option<Rig>,
    /// An environment light replacing the file's in every frame (`--envmap`), with its file.
    pub environment: Option<(crate::LightKind, std::path::PathBuf)>,
}

impl Loaded {
    /// The scene at time `t` (seconds): the rig's, else the static scene.
    pub fn scene_at(&self, t: f32) -> Result<Scene, SceneError> {
        let mut scene = match &self.rig {
            Some(rig) => rig.scene_at(t).map_err(|message| SceneError::Invalid {
                at: SourceLocation {
                    file: self.scene.files.first().cloned().unwrap_or_default(),
                    pos: None,
                },
                message,
            }),
            None => Ok(self.scene.clone()),
        }?;
        if let Some((kind, file)) = &self.environment {
            scene.set_environment(kind.clone());
            scene.files.push(file.clone());
        }
        Ok(scene)
    }

    /// Light every frame with `kind` (read from `file`) in place of the file's environment.
    pub fn set_environment(&mut self, kind: crate::LightKind, file: &Path) {
        self.scene.set_environment(kind.clone());
        self.scene.files.push(file.to_path_buf());
        self.environment = Some((kind, file.to_path_buf()));
    }
}

/// Load a scene by its extension: `.gltf` and `.glb` as glTF 2.0, anything else as Mitsuba 3
/// XML (whose `params` override `<default>` values; glTF files take none).
pub fn load_scene(
    path: &Path,
    params: &[(String, String)],
    options: &LoadOptions,
) -> Result<Loaded, SceneError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let at = || SourceLocation {
        file: path.to_path_buf(),
        pos: None,
    };
    if matches!(ext.as_deref(), Some("gltf" | "glb")) {
        if let Some((k, _)) = params.first() {
            return Err(SceneError::Invalid {
                at: at(),
                message: format!("-D {k}=...: glTF scenes have no parameters"),
            });
        }
        let rig = load_gltf_rig(path, options)?;
        let scene = rig
            .scene_at(0.0)
            .map_err(|message| SceneError::Invalid { at: at(), message })?;
        let rig = rig.is_animated().then_some(rig);
        return Ok(Loaded {
            scene,
            rig,
            environment: None,
        });
    }
    if let Some(name) = &options.camera {
        return Err(SceneError::Invalid {
            at: at(),
            message: format!(
                "--camera {name}: only glTF scenes choose among cameras (a Mitsuba scene has one sensor)"
            ),
        });
    }
    let scene = load_mitsuba_with(path, params, options)?;
    Ok(Loaded {
        scene,
        rig: None,
        environment: None,
    })
}

/// Whether `path` is within the folder `base`: after following links when both exist, else
/// lexically (relative, no `..`).
pub(crate) fn is_inside(base_dir: &Path, path: &Path) -> bool {
    let base = if base_dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        base_dir
    };
    match (base.canonicalize(), path.canonicalize()) {
        (Ok(b), Ok(p)) => p.starts_with(b),
        _ => path.strip_prefix(base_dir).is_ok_and(|rest| {
            rest.components()
                .all(|c| matches!(c, std::path::Component::Normal(_)))
        }),
    }
}
