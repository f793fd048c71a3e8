//! `EditDocument`: an edit stack (the `*.edits.json` format of docs/edits.md) bound to the
//! scene whose names it uses. Changes go through the document's JSON form, so that every change
//! is checked exactly as a loaded file is.

use crate::scene::Scene;
use pathspace_render::RenderScene;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// An edit document for one scene.
#[pyclass(module = "pathspace")]
pub struct EditDocument {
    pub(crate) doc: pathspace_edit::EditDocument,
    /// The scene whose names and lights the document uses.
    scene: Arc<RenderScene>,
}

impl EditDocument {
    /// Parse `json` (a JSON string, or a dict in that format) for `scene`.
    fn parse(
        py: Python<'_>,
        scene: &RenderScene,
        json: &Bound<'_, PyAny>,
    ) -> PyResult<pathspace_edit::EditDocument> {
        let text: String = match json.extract::<String>() {
            Ok(t) => t,
            Err(_) => (py.import("json")?.call_method1("dumps", (json,))?).extract()?,
        };
        let names = pathspace_scene::scene_names(&scene.scene, &[]);
        let lights = pathspace_scene::light_objects(&scene.scene);
        pathspace_edit::EditDocument::parse(&text, &names, &lights).map_err(crate::error)
    }

    /// The edit a name or an index (negative from the end) refers to.
    fn index(&self, edit: &Bound<'_, PyAny>) -> PyResult<usize> {
        let n = self.doc.edits.len();
        if let Ok(i) = edit.extract::<isize>() {
            let j = if i < 0 { i + n as isize } else { i };
            return usize::try_from(j).ok().filter(|&j| j < n).ok_or_else(|| {
                pyo3::exceptions::PyIndexError::new_err(format!(
                    "edit index {i} is out of range ({n} edits)"
                ))
            });
        }
        let name: String = edit.extract()?;
        (self.doc.edits.iter())
            .position(|e| e.name == name)
            .ok_or_else(|| pyo3::exceptions::PyKeyError::new_err(format!("no edit named '{name}'")))
    }
}

#[pymethods]
impl EditDocument {
    /// An empty document for `scene`, or one parsed from `json` (a JSON string or a dict in
    /// the `*.edits.json` format).
    #[new]
    #[pyo3(signature = (scene, json=None))]
    fn new(py: Python<'_>, scene: &Scene, json: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let doc = match json {
            None => pathspace_edit::EditDocument::new(),
            Some(j) => Self::parse(py, &scene.scene, j)?,
        };
        Ok(Self {
            doc,
            scene: scene.scene.clone(),
        })
    }

    /// Load a `*.edits.json` file for `scene`.
    #[staticmethod]
    fn load(scene: &Scene, path: PathBuf) -> PyResult<Self> {
        let doc = pathspace_render::load_edits(&scene.scene.scene, &path).map_err(crate::error)?;
        Ok(Self {
            doc,
            scene: scene.scene.clone(),
        })
    }

    /// Write the document (atomically).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.doc
            .save(&path)
            .map_err(|e| crate::error(format!("{}: cannot write: {e}", path.display())))
    }

    /// The document as a JSON string (what `save` writes).
    fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.doc.to_json()).expect("JSON values serialise")
    }

    /// The document as a dict; change it and pass it to `update`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?.call_method1("loads", (self.to_json(),))
    }

    /// Replace the document with `json` (a dict or a JSON string), checked like a file; on an
    /// error the document is left as it was.
    fn update(&mut self, py: Python<'_>, json: &Bound<'_, PyAny>) -> PyResult<()> {
        self.doc = Self::parse(py, &self.scene, json)?;
        Ok(())
    }

    /// The edits' names, in stack order.
    #[getter]
    fn edits(&self) -> Vec<String> {
        self.doc.edits.iter().map(|e| e.name.clone()).collect()
    }

    /// The regions' names.
    #[getter]
    fn regions(&self) -> Vec<String> {
        self.doc.regions.iter().map(|r| r.name.clone()).collect()
    }

    /// Whether an edit (by name or index) is applied.
    fn is_enabled(&self, edit: &Bound<'_, PyAny>) -> PyResult<bool> {
        Ok(self.doc.edits[self.index(edit)?].enabled)
    }

    /// Enable or disable an edit (by name or index); disabled edits are kept but not applied.
    fn set_enabled(&mut self, edit: &Bound<'_, PyAny>, enabled: bool) -> PyResult<()> {
        let i = self.index(edit)?;
        self.doc.edits[i].enabled = enabled;
        Ok(())
    }

    /// Remove an edit (by name or index).
    fn remove(&mut self, edit: &Bound<'_, PyAny>) -> PyResult<()> {
        let i = self.index(edit)?;
        self.doc.edits.remove(i);
        Ok(())
    }

    fn __len__(&self) -> usize {
        self.doc.edits.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "<pathspace.EditDocument {} edits, {} regions>",
            self.doc.edits.len(),
            self.doc.regions.len()
        )
    }
}
