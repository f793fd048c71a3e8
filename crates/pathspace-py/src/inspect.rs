//! `pathspace.inspect`: the path classes that bring the light in a region (or that visit
//! objects in order), ranked as `pathspace inspect` ranks them, as Python objects.

use crate::scene::Scene;
use pathspace_render::{PathSettings, PerspectiveCamera};
use pathspace_select::{
    Grouping, InspectOptions, RankOptions, Ranking, Selector, Side, inspect as run, parse_region,
    rank,
};
use pyo3::prelude::*;

/// One ranked path class (the fields of `pathspace inspect --json`'s entries).
#[pyclass(frozen, get_all, module = "pathspace")]
pub struct Entry {
    /// Rank, from 1.
    rank: usize,
    /// Its filter expression (Heckbert notation; `@P` is the region).
    expression: String,
    /// In words.
    description: String,
    /// Flux in the region (luminance).
    flux: f64,
    /// Flux in the region (RGB).
    flux_rgb: (f32, f32, f32),
    /// Standard error of `flux`.
    std_error: f64,
    /// Share of the region's flux.
    share: f64,
    /// Photons (or importons) in the region.
    photons: u64,
    /// Enough photons to be trusted.
    reliable: bool,
    /// Flux in the region over flux in the enlarged region (region selections only).
    discrimination: Option<f64>,
    /// The discrimination ratio shrunk by its uncertainty (what discrimination ranking sorts
    /// by).
    discrimination_score: f64,
    /// Flux-weighted mean position of its records in the region.
    centroid: (f32, f32, f32),
}

#[pymethods]
impl Entry {
    fn __repr__(&self) -> String {
        format!(
            "<pathspace.Entry {} '{}' flux {:.4e} ({:.1}%), {} photons{}>",
            self.rank,
            self.expression,
            self.flux,
            100.0 * self.share,
            self.photons,
            if self.reliable { "" } else { ", unreliable" }
        )
    }
}

/// Which names of `value` is, from `choices`.
fn choose<T: Copy>(what: &str, value: &str, choices: &[(&str, T)]) -> PyResult<T> {
    (choices.iter().find(|(n, _)| *n == value))
        .map(|&(_, v)| v)
        .ok_or_else(|| {
            let names: Vec<_> = choices.iter().map(|(n, _)| format!("'{n}'")).collect();
            crate::error(format!("{what} '{value}': expected {}", names.join(", ")))
        })
}

/// Rank the path classes bringing light into `region` (`sphere:X,Y,Z,R`, `box:…` or
/// `stroke:…;RADIUS`, as `pathspace inspect --region`), or visiting `objects` (names or ids)
/// in the order light meets them. Keywords mean what `pathspace inspect`'s options do; `top`
/// limits the entries returned (all by default).
#[pyfunction]
#[pyo3(signature = (
    scene, region=None, *, objects=None, side="light", rank="contribution", group="exact",
    top=None, iterations=16, photons=None, width=None, height=None, seed=0, enlarge=1.5,
    min_photons=16, threads=None,
))]
#[allow(clippy::too_many_arguments)]
pub fn inspect(
    py: Python<'_>,
    scene: &Scene,
    region: Option<&str>,
    objects: Option<Vec<String>>,
    side: &str,
    rank: &str,
    group: &str,
    top: Option<usize>,
    iterations: u32,
    photons: Option<u64>,
    width: Option<u32>,
    height: Option<u32>,
    seed: u64,
    enlarge: f32,
    min_photons: u64,
    threads: Option<usize>,
) -> PyResult<Vec<Entry>> {
    let rscene = &scene.scene;
    let s = &rscene.scene;
    let side = choose("side", side, &[("light", Side::Light), ("eye", Side::Eye)])?;
    let options = RankOptions {
        ranking: choose(
            "rank",
            rank,
            &[
                ("contribution", Ranking::Contribution),
                ("discrimination", Ranking::Discrimination),
            ],
        )?,
        grouping: choose(
            "group",
            group,
            &[
                ("exact", Grouping::Exact),
                ("runs", Grouping::Runs),
                ("objects", Grouping::Objects),
                ("kinds", Grouping::Kinds),
            ],
        )?,
        min_photons,
    };
    if iterations == 0 || photons == Some(0) {
        return Err(crate::error("iterations and photons must be at least 1"));
    }
    if !(enlarge > 1.0 && enlarge.is_finite()) {
        return Err(crate::error("enlarge must be a number above 1"));
    }
    let (width, height) = (
        width.unwrap_or(s.settings.film.width),
        height.unwrap_or(s.settings.film.height),
    );
    if !(1..=65536).contains(&width) || !(1..=65536).contains(&height) {
        return Err(crate::error(format!(
            "width and height must be 1 to 65536 pixels, found {width}x{height}"
        )));
    }
    let camera = PerspectiveCamera::new(&s.camera, width, height, 0.0);
    let selector = match (region, &objects) {
        (Some(_), Some(_)) => return Err(crate::error("give a region or objects, not both")),
        (Some(spec), None) => Selector::region(
            parse_region(spec, rscene, &camera).map_err(|e| crate::error(format!("region {e}")))?,
            enlarge,
        ),
        (None, Some(list)) => Selector::Objects(
            list.iter()
                .map(|n| {
                    s.find_object(n.trim()).map(|id| id.0).ok_or_else(|| {
                        crate::error(format!(
                            "objects: unknown object '{n}' (the scene has: {})",
                            (s.objects.iter().map(|o| o.name.as_str()))
                                .collect::<Vec<_>>()
                                .join(", ")
                        ))
                    })
                })
                .collect::<PyResult<_>>()?,
        ),
        (None, None) => return Err(crate::error("give a region or objects")),
    };
    let traced = InspectOptions {
        side,
        iterations,
        photons: photons.unwrap_or(0),
        seed,
        path: PathSettings::from_mitsuba(
            s.settings.integrator.max_depth,
            s.settings.integrator.rr_depth,
        ),
        render: false,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(crate::error)?;
    let entries = py.detach(|| {
        let names = pathspace_scene::scene_names(s, &["P"]);
        let inspection = pool.install(|| run(rscene, &camera, selector, &traced, &|_| {}));
        inspection.check_selected(objects.as_deref())?;
        Ok::<_, String>(self::rank(&inspection.histogram, &options, &names, Some(0)))
    });
    let entries = entries.map_err(crate::error)?;
    let n = top.unwrap_or(entries.len()).min(entries.len());
    Ok((entries.into_iter().take(n).enumerate())
        .map(|(i, e)| Entry {
            rank: i + 1,
            expression: e.expression,
            description: e.description,
            flux: e.flux,
            flux_rgb: e.flux_rgb.into(),
            std_error: e.std_error,
            share: e.share,
            photons: e.photons,
            reliable: e.reliable,
            discrimination: e.discrimination,
            discrimination_score: e.discrimination_score,
            centroid: e.centroid.into(),
        })
        .collect())
}
