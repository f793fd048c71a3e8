//! `pathspace.load` and `Scene`: a Mitsuba or glTF scene with its acceleration structure, shared by
//! every session and inspection made from it.

use pathspace_render::RenderScene;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::Arc;

/// A loaded scene (immutable; sessions and inspections share it).
#[pyclass(frozen, module = "pathspace")]
pub struct Scene {
    pub(crate) scene: Arc<RenderScene>,
    pub(crate) path: PathBuf,
}

/// Load a scene: Mitsuba 3 XML, or glTF 2.0 (`.gltf`, `.glb`) by extension. Keyword arguments
/// set an XML scene's `$name` parameters like `pathspace render -D name=value` (values are
/// converted with `str`); `camera` picks a glTF camera by name, `time` poses an animated glTF
/// scene (seconds), and `confine` refuses mesh and texture files outside the scene's folder.
#[pyfunction]
#[pyo3(signature = (path, *, confine=false, camera=None, time=0.0, **defaults))]
pub fn load(
    py: Python<'_>,
    path: PathBuf,
    confine: bool,
    camera: Option<String>,
    time: f32,
    defaults: Option<&Bound<'_, PyDict>>,
) -> PyResult<Scene> {
    let params = (defaults.iter().flat_map(|d| d.iter()))
        .map(|(k, v)| Ok((k.extract::<String>()?, v.str()?.to_string())))
        .collect::<PyResult<Vec<_>>>()?;
    let options = pathspace_scene::io::LoadOptions { confine, camera };
    let scene = py.detach(|| {
        pathspace_scene::io::load_scene(&path, &params, &options)
            .and_then(|loaded| loaded.scene_at(time))
            .map(|s| Arc::new(RenderScene::new(s)))
    });
    Ok(Scene {
        scene: scene.map_err(crate::error)?,
        path,
    })
}

#[pymethods]
impl Scene {
    /// The scene file.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    /// The film's `(width, height)`.
    #[getter]
    fn size(&self) -> (u32, u32) {
        let f = &self.scene.scene.settings.film;
        (f.width, f.height)
    }

    /// The sampler's samples per pixel.
    #[getter]
    fn spp(&self) -> u32 {
        self.scene.scene.settings.spp
    }

    /// Object names, by id.
    #[getter]
    fn objects(&self) -> Vec<String> {
        (self.scene.scene.objects.iter())
            .map(|o| o.name.clone())
            .collect()
    }

    /// The files read: the scene, then its meshes and textures.
    #[getter]
    fn files(&self) -> Vec<PathBuf> {
        self.scene.scene.files.clone()
    }

    fn __repr__(&self) -> String {
        let (w, h) = self.size();
        format!(
            "<pathspace.Scene '{}' {w}x{h}, {} objects>",
            self.path.display(),
            self.scene.scene.objects.len()
        )
    }
}
