//! `Session`: a progressive render of a scene, as `pathspace render` runs it — the same
//! settings from the same arguments, hence the same image at the same seed.

use crate::edits::EditDocument;
use crate::image::to_numpy;
use crate::scene::Scene;
use numpy::PyArray3;
use pathspace_edit::FrameEdits;
use pathspace_render::{Estimator, PathSettings, PerspectiveCamera, RenderScene, SessionSettings};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::Arc;

/// Integrator names, as `pathspace render --integrator` spells them.
const INTEGRATORS: [(&str, Estimator); 4] = [
    ("pt", Estimator::Path),
    ("lt", Estimator::Light),
    ("sppm", Estimator::Sppm),
    ("bdpt", Estimator::Bdpt),
];

/// A progressive render: `iterate()` until satisfied, then read `image()` and `layers()`.
#[pyclass(module = "pathspace")]
pub struct Session {
    session: pathspace_render::Session,
    pool: rayon::ThreadPool,
    /// The edit document and the file it came from, compiled at `time`.
    doc: Option<(pathspace_edit::EditDocument, Option<PathBuf>)>,
    time: f32,
    n_layers: usize,
}

impl Session {
    /// The document `edits` names: a file name or an `EditDocument`.
    fn document(
        scene: &RenderScene,
        edits: &Bound<'_, PyAny>,
    ) -> PyResult<(pathspace_edit::EditDocument, Option<PathBuf>)> {
        if let Ok(d) = edits.cast::<EditDocument>() {
            return Ok((d.borrow().doc.clone(), None));
        }
        let file: PathBuf = edits.extract()?;
        let doc = pathspace_render::load_edits(&scene.scene, &file).map_err(crate::error)?;
        Ok((doc, Some(file)))
    }

    /// Compile the document at `time` and give it to the session (restarts it).
    fn apply_edits(&mut self, py: Python<'_>) -> PyResult<()> {
        let Some((doc, file)) = &self.doc else {
            return Ok(());
        };
        let scene = self.session.scene().clone();
        let frame =
            pathspace_render::compile_edits(&scene.scene, doc, self.time).map_err(|mut e| {
                e.file = file.clone();
                crate::error(e)
            })?;
        let estimator = self.session.settings().estimator;
        pathspace_render::check_edits(&frame, estimator, self.n_layers).map_err(crate::error)?;
        let warn = py.import("warnings")?;
        for w in pathspace_render::coverage::unreachable_edits(&scene, &frame, estimator) {
            warn.call_method1("warn", (w,))?;
        }
        let frame: Arc<FrameEdits> = Arc::new(frame);
        self.session.set_edits(Some(frame)).map_err(crate::error)
    }
}

fn bad(message: String) -> PyErr {
    crate::error(message)
}

#[pymethods]
impl Session {
    /// A session at iteration 0. Keywords mean what `pathspace render`'s options of the same
    /// names do; `edits` is an `EditDocument` or a `*.edits.json` file, evaluated at `time`;
    /// `layers` maps layer names to path expressions (`lpe:` prefix for OSL syntax).
    #[new]
    #[pyo3(signature = (
        scene, *, integrator="pt", edits=None, time=0.0, layers=None, width=None, height=None,
        seed=0, max_depth=None, photons=None, radius=None, nee=false, records_mib=256,
        proxy_shadows="owned", threads=None,
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scene: &Scene,
        integrator: &str,
        edits: Option<&Bound<'_, PyAny>>,
        time: f32,
        layers: Option<&Bound<'_, PyDict>>,
        width: Option<u32>,
        height: Option<u32>,
        seed: u64,
        max_depth: Option<i32>,
        photons: Option<u64>,
        radius: Option<f32>,
        nee: bool,
        records_mib: u32,
        proxy_shadows: &str,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        let rscene = scene.scene.clone();
        let s = &rscene.scene;
        let estimator = (INTEGRATORS.iter().find(|(n, _)| *n == integrator))
            .map(|&(_, e)| e)
            .ok_or_else(|| {
                bad(format!(
                    "integrator '{integrator}': expected 'pt', 'lt', 'sppm' or 'bdpt'"
                ))
            })?;
        let random_proxy_shadows = match proxy_shadows {
            "owned" => false,
            "random" => true,
            _ => {
                return Err(bad(format!(
                    "proxy_shadows '{proxy_shadows}': expected 'owned' or 'random'"
                )));
            }
        };
        let (width, height) = (
            width.unwrap_or(s.settings.film.width),
            height.unwrap_or(s.settings.film.height),
        );
        if !(1..=65536).contains(&width) || !(1..=65536).contains(&height) {
            return Err(bad(format!(
                "width and height must be 1 to 65536 pixels, found {width}x{height}"
            )));
        }
        if let Some(d) = max_depth
            && d != -1
            && d <= 0
        {
            return Err(bad(format!(
                "max_depth: expected -1 (unlimited) or a positive number of segments, found {d}"
            )));
        }
        if photons == Some(0) {
            return Err(bad("photons must be at least 1".into()));
        }
        if let Some(r) = radius {
            let (lo, hi) = pathspace_render::sppm_radius_range(&rscene);
            if !(lo..=hi).contains(&r) {
                return Err(bad(format!(
                    "radius {r:e} is outside {lo:e} to {hi:e} for this scene (1e-6 to 1 times its bounding box diagonal)"
                )));
            }
        }
        let specs = (layers.iter().flat_map(|d| d.iter()))
            .map(|(k, v)| Ok((k.extract::<String>()?, v.extract::<String>()?)))
            .collect::<PyResult<Vec<_>>>()?;
        let layers = pathspace_render::compile_layers(&specs, s)
            .map_err(|e| bad(format!("layers: {e}")))?
            .map(Arc::new);
        let n_layers = layers.as_ref().map_or(0, |l| l.len());
        let bytes = pathspace_render::render_bytes(estimator, width, height, n_layers);
        if bytes > pathspace_render::MAX_RENDER_BYTES {
            return Err(bad(format!(
                "{width}x{height} with {n_layers} layers needs about {:.1} GiB (limit {} GiB)",
                bytes as f64 / (1u64 << 30) as f64,
                pathspace_render::MAX_RENDER_BYTES >> 30
            )));
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.unwrap_or(0))
            .build()
            .map_err(crate::error)?;
        let i = &s.settings.integrator;
        let settings = SessionSettings {
            path: PathSettings::from_mitsuba(max_depth.unwrap_or(i.max_depth), i.rr_depth),
            seed,
            photons: photons.unwrap_or(width as u64 * height as u64),
            radius,
            direct_nee: nee,
            records: (records_mib as usize) << 20,
            random_proxy_shadows,
            ..SessionSettings::for_scene(&s.settings, estimator)
        };
        let camera = PerspectiveCamera::new(&s.camera, width, height, 0.0);
        let doc = edits.map(|e| Self::document(&rscene, e)).transpose()?;
        let mut session = Self {
            session: pathspace_render::Session::new(rscene, camera, layers, settings),
            pool,
            doc,
            time,
            n_layers,
        };
        session.apply_edits(py)?;
        Ok(session)
    }

    /// Run `n` iterations (without the GIL); Ctrl-C stops between iterations. Returns the
    /// iterations completed so far.
    #[pyo3(signature = (n=1))]
    fn iterate(&mut self, py: Python<'_>, n: u32) -> PyResult<u32> {
        for _ in 0..n {
            let (session, pool) = (&mut self.session, &self.pool);
            py.detach(|| pool.install(|| session.iterate()));
            py.check_signals()?;
        }
        Ok(self.session.stats().iterations)
    }

    /// The current estimate with the colour edits applied: `(height, width, 3)` float32,
    /// linear RGB.
    fn image<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let img = py.detach(|| self.session.image());
        to_numpy(py, &img)
    }

    /// Each layer's estimate by name, as `image()` (the EXR's `NAME.R/G/B` channels).
    fn layers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (_, named) = py.detach(|| self.session.images());
        let d = PyDict::new(py);
        for (name, img) in named {
            d.set_item(name, to_numpy(py, &img)?)?;
        }
        Ok(d)
    }

    /// Evaluate the edits at another time (restarts).
    fn set_time(&mut self, py: Python<'_>, time: f32) -> PyResult<()> {
        let before = self.time;
        self.time = time;
        self.apply_edits(py).inspect_err(|_| self.time = before)
    }

    /// Render with another edit document or file, or none (restarts).
    #[pyo3(signature = (edits))]
    fn set_edits(&mut self, py: Python<'_>, edits: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let scene = self.session.scene().clone();
        let before = self.doc.take();
        self.doc = edits.map(|e| Self::document(&scene, e)).transpose()?;
        if self.doc.is_none() {
            return self.session.set_edits(None).map_err(crate::error);
        }
        self.apply_edits(py).inspect_err(|_| self.doc = before)
    }

    /// Iterations completed since the last restart.
    #[getter]
    fn iterations(&self) -> u32 {
        self.session.stats().iterations
    }

    /// Samples per pixel so far: the least of any pixel (pt, bdpt), light paths per pixel
    /// (lt), iterations (sppm).
    #[getter]
    fn per_pixel(&self) -> f64 {
        self.session.per_pixel()
    }

    /// Pixel samples, light paths or photons traced since the last restart.
    #[getter]
    fn samples(&self) -> u64 {
        self.session.stats().samples
    }

    /// Seconds spent iterating since the last restart.
    #[getter]
    fn seconds(&self) -> f64 {
        self.session.stats().total.as_secs_f64()
    }

    /// The image's `(width, height)`.
    #[getter]
    fn size(&self) -> (u32, u32) {
        let c = self.session.camera();
        (c.width(), c.height())
    }

    /// The edit time in seconds.
    #[getter]
    fn time(&self) -> f32 {
        self.time
    }

    fn __repr__(&self) -> String {
        let (w, h) = self.size();
        let e = self.session.settings().estimator;
        let name = INTEGRATORS
            .iter()
            .find(|(_, x)| *x == e)
            .map_or("?", |p| p.0);
        format!(
            "<pathspace.Session {name} {w}x{h}, {} iterations>",
            self.session.stats().iterations
        )
    }
}
