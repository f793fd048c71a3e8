//! The progressive render session: one object owning the scene, the view, the settings and the
//! estimator's accumulated state, advanced one iteration at a time. The CLI, the tests and the
//! editor all drive renders through it. Any change of what is rendered restarts accumulation
//! and bumps a generation counter, so a consumer can tell which state an image belongs to.
//!
//! An iteration is one sample per pixel (path tracing, BDPT), one batch of light paths (light
//! tracing), or one eye pass plus one photon pass (SPPM). Cancelling — from any thread, through
//! [`Session::cancel_flag`] — stops inside an iteration: the path tracer and the light tracer keep
//! the samples they finished (every pixel's mean stays an unbiased estimate), SPPM drops the
//! unfinished iteration.

use crate::alpha::{MAX_ALPHA_SPP, coverage};
use crate::camera::PerspectiveCamera;
use crate::film::{Film, PixelBounds, PixelFilter};
use crate::image_io::RgbImage;
use crate::integrator::PathSettings;
use crate::integrator::bdpt::Bdpt;
use crate::integrator::light::{LightEdits, LightTracer};
use crate::integrator::path::{PathEdits, PathTracer};
use crate::integrator::sppm::{EyeCache, PathRecords, Sppm, SppmSettings};
use crate::layers::{Layers, MAX_LAYERS};
use crate::render::{LightJob, RenderJob, light_images, render_film, splat_light_paths};
use crate::retarget::Retargets;
use crate::scene::RenderScene;
use pathspace_edit::{ColorOp, FrameEdit, FrameEdits, Side};
use pathspace_math::Rgb;
use pathspace_paths::PatternError;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Which estimator a session runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Estimator {
    /// Path tracing with next-event estimation and MIS.
    Path,
    /// Light tracing: paths from the lights, splatted to the camera.
    Light,
    /// Stochastic progressive photon mapping.
    Sppm,
    /// Bidirectional path tracing (the final-quality estimator for caustics).
    Bdpt,
}

/// What a session renders with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SessionSettings {
    /// The estimator.
    pub estimator: Estimator,
    /// Depth limits.
    pub path: PathSettings,
    /// Seed of all random streams.
    pub seed: u64,
    /// Pixel filter of the path tracer.
    pub filter: PixelFilter,
    /// Path tracing: samples per pixel per iteration.
    pub samples_per_iteration: u32,
    /// Light tracing: light paths per iteration; SPPM: photons per iteration (0 = one per
    /// pixel).
    pub photons: u64,
    /// SPPM radius reduction α.
    pub alpha: f32,
    /// SPPM initial radius (`None`: two pixel footprints).
    pub radius: Option<f32>,
    /// SPPM next-event estimation of direct light.
    pub direct_nee: bool,
    /// SPPM path-record budget in bytes (0 = no records).
    pub records: usize,
    /// Path tracing with proxies: shadow rays pick a representation at random like other
    /// rays, instead of tracing the one their path owns (for comparison; higher variance).
    pub random_proxy_shadows: bool,
}

impl SessionSettings {
    /// Defaults for `estimator`: one sample or one photon per pixel per iteration, Mitsuba's
    /// `path` depth defaults, box filter, seed 0, α = 2/3, 256 MiB of records.
    pub fn new(estimator: Estimator) -> Self {
        Self {
            estimator,
            path: PathSettings::from_mitsuba(-1, 5),
            seed: 0,
            filter: PixelFilter::Box,
            samples_per_iteration: 1,
            photons: 0,
            alpha: 2.0 / 3.0,
            radius: None,
            direct_nee: false,
            records: 256 << 20,
            random_proxy_shadows: false,
        }
    }

    /// Defaults for `estimator` with a scene's depth limits and pixel filter: what
    /// `pathspace render` and the editor start from.
    pub fn for_scene(scene: &pathspace_scene::RenderSettings, estimator: Estimator) -> Self {
        let i = &scene.integrator;
        Self {
            path: PathSettings::from_mitsuba(i.max_depth, i.rr_depth),
            filter: scene.film.filter.into(),
            ..Self::new(estimator)
        }
    }
}

/// Progress of a session since its last restart.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SessionStats {
    /// Restarts so far; images and stats belong to this generation.
    pub generation: u64,
    /// Completed iterations.
    pub iterations: u32,
    /// Pixel samples (path tracing), light paths (light tracing) or photons (SPPM) done.
    pub samples: u64,
    /// Samples dropped as NaN or infinite.
    pub invalid: u64,
    /// Wall time of the last completed iteration.
    pub last_iteration: Duration,
    /// Wall time spent iterating.
    pub total: Duration,
}

impl SessionStats {
    /// Mean wall time per completed iteration.
    pub fn mean_iteration(&self) -> Duration {
        if self.iterations == 0 {
            Duration::ZERO
        } else {
            self.total / self.iterations
        }
    }
}

/// Most memory a render may plan to hold (its accumulators and output images), in bytes:
/// larger image × layer counts are refused before any work (README, "Input limits").
pub const MAX_RENDER_BYTES: u64 = 16 << 30;

/// Bytes that a render of `width` × `height` pixels with `layers` extra layers (user layers
/// and colour-edit layers) holds at least: the estimator's accumulators and the output images
/// with the EXR writer's copy.
pub fn render_bytes(estimator: Estimator, width: u32, height: u32, layers: usize) -> u64 {
    let npix = width as u64 * height as u64;
    let channels = 1 + layers.min(MAX_LAYERS) as u64;
    let rgb = size_of::<Rgb>() as u64;
    let output = 2 * npix * channels * rgb;
    let state = match estimator {
        Estimator::Path => npix * channels * rgb,
        // The film and its splat sums.
        Estimator::Bdpt => 2 * npix * channels * rgb,
        // The splat buffers of one batch are all alive before they are summed.
        Estimator::Light => npix * channels * rgb * (1 + crate::render::SPLAT_CHUNKS),
        Estimator::Sppm => {
            npix * (crate::integrator::sppm::PIXEL_BYTES as u64 + 3 * (channels - 1).max(1) * rgb)
        }
    };
    output + state
}

/// The SPPM initial radii a scene accepts: from 1e-6 to 1 times its bounding box diagonal
/// (smaller radii underflow π r², larger ones gather from the whole scene).
pub fn sppm_radius_range(scene: &RenderScene) -> (f32, f32) {
    let b = scene.scene.bounds();
    let diag = (b.max - b.min).length();
    let diag = if diag.is_finite() && diag > 0.0 {
        diag
    } else {
        1.0
    };
    ((diag * 1e-6).max(1e-15), diag)
}

/// Light-tracing splat sums (beauty, then layers, per pixel), paths traced, and batches
/// started (a cancelled batch is not redone).
struct Splats {
    sums: Vec<Rgb>,
    traced: u64,
    batches: u64,
    /// Non-finite camera connections dropped in the last batch.
    invalid: u64,
}

impl Splats {
    fn new(pixels: usize, channels: usize) -> Self {
        Self {
            sums: vec![Rgb::ZERO; pixels * channels],
            traced: 0,
            batches: 0,
            invalid: 0,
        }
    }

    /// Trace the next batch of `job.photons` paths; whether it completed, and paths traced.
    fn batch(
        &mut self,
        job: &LightJob,
        cancel: &AtomicBool,
        progress: &(dyn Fn(u64) + Sync),
    ) -> (bool, u64) {
        let stats = splat_light_paths(
            job,
            self.batches * job.photons,
            &mut self.sums,
            cancel,
            progress,
        );
        let n = stats.traced;
        self.invalid = stats.invalid;
        self.batches += 1;
        self.traced += n;
        (n == job.photons, n)
    }

    fn images(&self, channels: usize, w: u32, h: u32) -> Vec<RgbImage> {
        light_images(&self.sums, channels, w, h, self.traced)
    }
}

/// Accumulated state of each estimator.
enum State {
    /// The path tracer's film, and with light-side retargets the light tracer's splats of the
    /// paths they move.
    Path(Film, Option<Splats>),
    Light(Splats),
    Sppm(Box<Sppm>),
    /// BDPT's film with the splats of its light-tracing strategies; it applies every edit
    /// itself.
    Bdpt(Film),
}

/// Distinguishes the coverage pass of estimators without pixel samples from other streams.
const ALPHA_STREAM: u64 = 0xa1fa_0000_c0be_0001;

/// Distinguishes the light paths that complete a path-traced render from the pixel streams.
const MOVED_STREAM: u64 = 0x11d7_a7ed_0000_0001;

/// A progressive render: call [`Session::iterate`] until satisfied, read [`Session::image`].
pub struct Session {
    /// The scene as loaded.
    base: Arc<RenderScene>,
    /// What is rendered: the base scene, or a copy with the edits' proxies.
    scene: Arc<RenderScene>,
    camera: PerspectiveCamera,
    layers: Option<Arc<Layers>>,
    edits: Option<Arc<FrameEdits>>,
    /// The user's layers plus one per colour edit (what the estimator classifies into).
    classes: Option<Arc<Layers>>,
    /// Colour edits, applied to the extra layers after the user's.
    colors: Vec<ColorOp>,
    settings: SessionSettings,
    state: State,
    stats: SessionStats,
    cancel: Arc<AtomicBool>,
    /// Pixels the path tracer samples (`None`: all); other estimators render every pixel.
    bounds: Option<PixelBounds>,
    /// SPPM eye passes kept across restarts (held by the SPPM state while it renders).
    eye_cache: EyeCache,
}

impl Session {
    /// A session at iteration 0; `layers` adds per-class images.
    pub fn new(
        scene: Arc<RenderScene>,
        camera: PerspectiveCamera,
        layers: Option<Arc<Layers>>,
        settings: SessionSettings,
    ) -> Self {
        let state = Self::fresh_state(&scene, &camera, &layers, &None, &settings);
        Self {
            base: scene.clone(),
            scene,
            camera,
            classes: layers.clone(),
            colors: vec![],
            layers,
            edits: None,
            settings,
            state,
            stats: SessionStats::default(),
            cancel: Arc::new(AtomicBool::new(false)),
            bounds: None,
            eye_cache: EyeCache::default(),
        }
    }

    /// Keep up to `bytes` of SPPM eye passes across restarts (0, the default: none). A
    /// restart whose camera paths are the same — only light-side retargets or colour edits
    /// changed — then replays them instead of tracing them again, with the same result bit
    /// for bit; the editor sets this, a one-off render has no use for it.
    pub fn set_eye_cache_budget(&mut self, bytes: usize) {
        let cache = EyeCache::with_budget(bytes);
        match &mut self.state {
            State::Sppm(s) => s.set_eye_cache(cache),
            _ => self.eye_cache = cache,
        }
    }

    fn n_layers(layers: &Option<Arc<Layers>>) -> usize {
        layers.as_ref().map_or(0, |l| l.len().min(MAX_LAYERS))
    }

    fn photons(&self) -> u64 {
        match self.settings.photons {
            0 => self.camera.pixel_count() as u64,
            n => n,
        }
    }

    fn fresh_state(
        scene: &Arc<RenderScene>,
        camera: &PerspectiveCamera,
        layers: &Option<Arc<Layers>>,
        edits: &Option<Arc<FrameEdits>>,
        s: &SessionSettings,
    ) -> State {
        let (w, h) = (camera.width(), camera.height());
        let nl = Self::n_layers(layers);
        let npix = (w * h) as usize;
        let light_edits = edits
            .as_deref()
            .is_some_and(|e| Retargets::new(e, Side::Light).is_some());
        match s.estimator {
            Estimator::Path => State::Path(
                Film::with_layers(w, h, nl),
                light_edits.then(|| Splats::new(npix, 1 + nl)),
            ),
            Estimator::Light => State::Light(Splats::new(npix, 1 + nl)),
            Estimator::Bdpt => State::Bdpt(Film::with_layers(w, h, nl).with_splats()),
            Estimator::Sppm => {
                let photons = match s.photons {
                    0 => camera.pixel_count() as u64,
                    n => n,
                };
                let settings = SppmSettings {
                    path: s.path,
                    photons,
                    alpha: s.alpha,
                    radius: s.radius,
                    direct_nee: s.direct_nee,
                    records: s.records,
                };
                State::Sppm(Box::new(
                    Sppm::new(
                        scene.clone(),
                        camera.clone(),
                        settings,
                        s.seed,
                        layers.clone(),
                    )
                    .with_edits(edits.clone()),
                ))
            }
        }
    }

    /// Drop everything accumulated and start a new generation.
    pub fn restart(&mut self) {
        if let State::Sppm(s) = &mut self.state {
            self.eye_cache = s.take_eye_cache();
        }
        self.state = Self::fresh_state(
            &self.scene,
            &self.camera,
            &self.classes,
            &self.edits,
            &self.settings,
        );
        if let State::Sppm(s) = &mut self.state {
            s.set_eye_cache(std::mem::take(&mut self.eye_cache));
        }
        if let State::Path(film, _) = &mut self.state {
            film.bounds = self.bounds;
        }
        self.stats = SessionStats {
            generation: self.stats.generation + 1,
            ..SessionStats::default()
        };
    }

    /// Change the settings (restarts when they differ).
    pub fn set_settings(&mut self, settings: SessionSettings) {
        if settings != self.settings {
            self.settings = settings;
            self.restart();
        }
    }

    /// Render only the pixels in `bounds` where that saves work (restarts). The path tracer
    /// then samples only those pixels; light tracing, SPPM and BDPT send light to any pixel
    /// from anywhere, so they still render the whole frame. Either way the pixels inside are
    /// bit for bit those of a render without bounds (each pixel sample and each light path
    /// has its own random stream).
    pub fn set_pixel_bounds(&mut self, bounds: Option<PixelBounds>) {
        self.bounds = bounds;
        self.restart();
    }

    /// Coverage alpha of the current estimate (see [`crate::alpha`]), row-major.
    pub fn alpha(&self) -> Vec<f32> {
        let (scene, camera) = (&*self.base, &self.camera);
        let s = &self.settings;
        match &self.state {
            State::Path(film, _) => {
                coverage(scene, camera, s.filter, s.seed, self.bounds, &|x, y| {
                    film.spp_at(x, y)
                })
            }
            State::Bdpt(film) => {
                coverage(scene, camera, PixelFilter::Box, s.seed, None, &|x, y| {
                    film.spp_at(x, y)
                })
            }
            State::Light(_) | State::Sppm(_) => {
                let n = (self.per_pixel().round() as u32).clamp(1, MAX_ALPHA_SPP);
                coverage(
                    scene,
                    camera,
                    s.filter,
                    s.seed ^ ALPHA_STREAM,
                    None,
                    &|_, _| n,
                )
            }
        }
    }

    /// Change the view (restarts).
    pub fn set_camera(&mut self, camera: PerspectiveCamera) {
        self.camera = camera;
        self.restart();
    }

    /// Change the scene (restarts), keeping the edits: the next frame of an animated scene,
    /// whose objects keep their ids, so that the edits' object references still hold.
    pub fn set_scene(&mut self, scene: Arc<RenderScene>) -> Result<(), String> {
        self.base = scene;
        self.set_edits(self.edits.clone())
    }

    /// Change the per-class layers (restarts).
    pub fn set_layers(&mut self, layers: Option<Arc<Layers>>) -> Result<(), PatternError> {
        self.layers = layers;
        self.rebuild_classes()?;
        self.restart();
        Ok(())
    }

    /// Change the edit stack (restarts). Colour edits apply in every estimator: their paths
    /// are classified like layers and recoloured in the image. Light-side retargets: SPPM
    /// applies them in its photon pass, the light tracer as it traces, and the path tracer
    /// leaves the paths they move to a light tracer run beside it (paper §5.1.1). Eye-side
    /// retargets: SPPM's eye pass and the path tracer (the light tracer builds no eye paths).
    /// Proxy edits place proxies of their objects in a copy of the scene that shares its
    /// geometry (only the top level of the BVH changes); light and shadow links are rules on
    /// the segment next to a light, in every estimator ([`crate::link`]).
    pub fn set_edits(&mut self, edits: Option<Arc<FrameEdits>>) -> Result<(), String> {
        let proxied = edits.as_deref().is_some_and(|e| {
            e.edits.iter().any(|(_, e)| {
                matches!(
                    e,
                    FrameEdit::Proxy { .. }
                        | FrameEdit::LightLink { .. }
                        | FrameEdit::ShadowLink { .. }
                )
            })
        });
        self.scene = match &edits {
            Some(e) if proxied => Arc::new(self.base.with_edits(e)?),
            _ => self.base.clone(),
        };
        self.edits = edits;
        self.rebuild_classes().map_err(|e| e.to_string())?;
        self.restart();
        Ok(())
    }

    /// User layers plus one layer per combination of colour edits a path can match.
    fn rebuild_classes(&mut self) -> Result<(), PatternError> {
        self.colors.clear();
        let (names, patterns) = self
            .layers
            .as_ref()
            .map_or((vec![], vec![]), |l| (l.names.clone(), l.patterns.clone()));
        let mut colour = vec![];
        if let Some(e) = &self.edits {
            for ((name, edit), pattern) in e.edits.iter().zip(&e.patterns) {
                if let FrameEdit::Color(op) = edit {
                    colour.push((format!("colour edit '{name}'"), pattern.clone()));
                    self.colors.push(*op);
                }
            }
        }
        self.classes = if self.colors.is_empty() {
            self.layers.clone()
        } else {
            Some(Arc::new(Layers::partitioned(names, patterns, colour)?))
        };
        Ok(())
    }

    /// The settings.
    pub fn settings(&self) -> &SessionSettings {
        &self.settings
    }

    /// The scene.
    pub fn scene(&self) -> &Arc<RenderScene> {
        &self.scene
    }

    /// The view.
    pub fn camera(&self) -> &PerspectiveCamera {
        &self.camera
    }

    /// The per-class layers.
    pub fn layers(&self) -> Option<&Arc<Layers>> {
        self.layers.as_ref()
    }

    /// Restarts so far.
    pub fn generation(&self) -> u64 {
        self.stats.generation
    }

    /// Progress since the last restart.
    pub fn stats(&self) -> SessionStats {
        self.stats
    }

    /// Set from any thread to stop the running iteration (and every later one until
    /// [`Session::resume`]).
    pub fn cancel_flag(&self) -> Arc<AtomicBool> {
        self.cancel.clone()
    }

    /// Clear a cancellation so that iterations run again.
    pub fn resume(&self) {
        self.cancel.store(false, Ordering::SeqCst);
    }

    /// True when cancellation was asked for.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// Run one iteration; false when it was cancelled before it completed.
    pub fn iterate(&mut self) -> bool {
        self.iterate_with(&|_| {})
    }

    /// [`Session::iterate`], reporting the samples finished within the iteration so far
    /// (called from the rendering threads; for SPPM, photons traced in the photon pass).
    pub fn iterate_with(&mut self, progress: &(dyn Fn(u64) + Sync)) -> bool {
        if self.is_cancelled() {
            return false;
        }
        let t0 = Instant::now();
        let photons = self.photons();
        let (scene, camera) = (&*self.scene, &self.camera);
        let layers = self.classes.as_deref();
        let cancel = &*self.cancel;
        let path_edits = PathEdits {
            owned_shadows: !self.settings.random_proxy_shadows,
            ..self.edits.as_deref().map(PathEdits::of).unwrap_or_default()
        };
        let tracer = LightTracer {
            settings: self.settings.path,
        };
        let light_job = |seed, only_moved| LightJob {
            scene,
            camera,
            tracer: &tracer,
            photons,
            seed,
            layers,
            edits: self
                .edits
                .as_deref()
                .map(|frame| LightEdits { frame, only_moved }),
        };
        let (done, samples, invalid) = match &mut self.state {
            State::Path(film, moved) => {
                let integrator = PathTracer {
                    settings: self.settings.path,
                    edits: path_edits,
                };
                let before = film.min_spp();
                let job = RenderJob {
                    scene,
                    camera,
                    integrator: &integrator,
                    spp: before + self.settings.samples_per_iteration,
                    seed: self.settings.seed,
                    filter: self.settings.filter,
                    layers,
                };
                let stats = render_film(&job, film, cancel, progress);
                let mut done = !stats.cancelled;
                if let Some(m) = moved
                    && done
                {
                    let job = light_job(self.settings.seed ^ MOVED_STREAM, true);
                    done = m.batch(&job, cancel, &|_| {}).0;
                }
                let moved = moved.as_ref().map_or(0, |m| m.invalid);
                (done, stats.samples, stats.invalid + moved)
            }
            State::Light(splats) => {
                let (done, n) =
                    splats.batch(&light_job(self.settings.seed, false), cancel, progress);
                (done, n, splats.invalid)
            }
            State::Sppm(sppm) => {
                let before = sppm.invalid();
                let done = sppm.try_iterate_with(cancel, progress);
                (
                    done,
                    if done { photons } else { 0 },
                    sppm.invalid() - before,
                )
            }
            State::Bdpt(film) => {
                let integrator = Bdpt::new(self.settings.path, self.edits.as_deref());
                let job = RenderJob {
                    scene,
                    camera,
                    integrator: &integrator,
                    spp: film.min_spp() + self.settings.samples_per_iteration,
                    seed: self.settings.seed,
                    // The splats are box-filtered; so are the pixel samples.
                    filter: PixelFilter::Box,
                    layers,
                };
                let stats = render_film(&job, film, cancel, progress);
                (!stats.cancelled, stats.samples, stats.invalid)
            }
        };
        let dt = t0.elapsed();
        self.stats.samples += samples;
        self.stats.invalid += invalid;
        self.stats.total += dt;
        if done {
            self.stats.iterations += 1;
            self.stats.last_iteration = dt;
        }
        done
    }

    /// Beauty, then every class layer (user layers, then colour edits), unedited.
    fn all_images(&self) -> Vec<RgbImage> {
        let (w, h) = (self.camera.width(), self.camera.height());
        let nl = Self::n_layers(&self.classes);
        match &self.state {
            State::Path(film, moved) => {
                let mut images: Vec<RgbImage> = std::iter::once(film.image())
                    .chain((0..nl).map(|k| film.layer(k)))
                    .collect();
                if let Some(m) = moved {
                    for (img, add) in images.iter_mut().zip(m.images(1 + nl, w, h)) {
                        img.pixels
                            .iter_mut()
                            .zip(&add.pixels)
                            .for_each(|(a, b)| *a += *b);
                    }
                }
                images
            }
            State::Light(splats) => splats.images(1 + nl, w, h),
            State::Bdpt(film) => std::iter::once(film.image())
                .chain((0..nl).map(|k| film.layer(k)))
                .collect(),
            State::Sppm(s) => std::iter::once(s.image())
                .chain((0..nl).map(|k| s.layer(k)))
                .collect(),
        }
    }

    /// The current estimate, with the colour edits applied.
    pub fn image(&self) -> RgbImage {
        match &self.state {
            _ if !self.colors.is_empty() => self.images().0,
            State::Path(film, None) | State::Bdpt(film) => film.image(),
            State::Sppm(s) => s.image(),
            State::Path(..) | State::Light(..) => self.all_images().swap_remove(0),
        }
    }

    /// The current estimate and each named layer's.
    pub fn images(&self) -> (RgbImage, Vec<(String, RgbImage)>) {
        let mut all = self.all_images();
        let mut beauty = all.remove(0);
        let n_user = Self::n_layers(&self.layers);
        // The light of the paths matching exactly the colour edits in c is replaced by that
        // light recoloured by each of them, in stack order.
        for (c, layer) in (1usize..).zip(all.get(n_user..).unwrap_or_default()) {
            let ops: Vec<&ColorOp> = (self.colors.iter().enumerate())
                .filter(|(i, _)| c >> i & 1 == 1)
                .map(|(_, op)| op)
                .collect();
            for (b, l) in beauty.pixels.iter_mut().zip(&layer.pixels) {
                // The layer is part of the beauty pass, so this is ≥ 0 up to rounding.
                *b = (*b + ops.iter().fold(*l, |v, op| op.apply(v)) - *l).max(Rgb::ZERO);
            }
        }
        all.truncate(n_user);
        let names = self.layers.iter().flat_map(|l| l.names.iter().cloned());
        (beauty, names.zip(all).collect())
    }

    /// Samples per pixel so far: the least of any pixel for path tracing, light paths per
    /// pixel for light tracing, iterations for SPPM.
    pub fn per_pixel(&self) -> f64 {
        match &self.state {
            State::Path(film, _) | State::Bdpt(film) => film.min_spp() as f64,
            State::Light(s) => s.traced as f64 / self.camera.pixel_count() as f64,
            State::Sppm(s) => s.iterations() as f64,
        }
    }

    /// SPPM's retained path records.
    pub fn records(&self) -> Option<&PathRecords> {
        match &self.state {
            State::Sppm(s) => s.records(),
            _ => None,
        }
    }

    /// The SPPM state, when that is the estimator.
    pub fn sppm(&self) -> Option<&Sppm> {
        match &self.state {
            State::Sppm(s) => Some(s),
            _ => None,
        }
    }
}
