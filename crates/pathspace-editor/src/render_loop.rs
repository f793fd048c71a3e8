//! The render loop: one thread owns the progressive [`Session`] and runs iterations between
//! commands. A command is queued, then the running iteration is cancelled, so a change shows
//! its first frame after at most the remainder of one iteration. Frames and statistics go out
//! through latest-value channels: a slow client skips frames, it never stalls rendering.
//!
//! Converged previews are cached by what they show (document, time, estimator, scale, seed):
//! coming back to a time already rendered (a key time, while scrubbing) shows its image at
//! once, and the restarted session's frames take over when they have more iterations.
//!
//! While a parameter is being dragged (edits marked interactive: a drag's ops), iterations run
//! at half the preview's resolution in each dimension, about four times as many frames a second;
//! [`SETTLE`] after the last interactive change the preview restarts at its own resolution.

use crate::tone::{Tonemap, tone_map};
use pathspace_edit::FrameEdits;
use pathspace_render::{
    Estimator, PerspectiveCamera, RecordBlock, RenderScene, RgbImage, Session, SessionSettings,
};
use pathspace_select::{
    BundleOptions, Class, Histogram, RankOptions, Ranking, Region, Selector, Side, bundle,
    heat_map, object_color, ramp, rank, selected_paths,
};
use serde_json::{Value, json};
use std::collections::{HashMap, VecDeque};
use std::hash::{Hash, Hasher};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};
use std::time::{Duration, Instant};
use tokio::sync::{oneshot, watch};

/// How long after the last interactive change the preview returns to full resolution.
pub const SETTLE: Duration = Duration::from_millis(250);

/// What the preview renders and how it is shown.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Preview {
    /// The estimator.
    pub estimator: Estimator,
    /// Exposure in stops.
    pub exposure: f32,
    /// Display transform.
    pub tonemap: Tonemap,
    /// Resolution divisor (1, 2 or 4).
    pub scale: u32,
    /// Seed of the session's random streams.
    pub seed: u64,
    /// Iterations after which the preview stops (0: it refines until [`MAX_ITERATIONS`]).
    pub iterations: u32,
}

impl Preview {
    /// The settings as the protocol spells them.
    pub fn to_json(&self) -> Value {
        json!({
            "integrator": match self.estimator {
                Estimator::Path => "pt",
                Estimator::Light => "lt",
                Estimator::Sppm => "sppm",
                Estimator::Bdpt => "bdpt",
            },
            "exposure": self.exposure,
            "tonemap": self.tonemap.keyword(),
            "scale": self.scale,
            "seed": self.seed,
            "iterations": self.iterations,
        })
    }

    /// Iterations at which the preview rests.
    fn limit(&self) -> u32 {
        match self.iterations {
            0 => MAX_ITERATIONS,
            n => n.min(MAX_ITERATIONS),
        }
    }
}

/// What a selection ranks: the paths through a region, or those visiting objects in order.
pub enum Target {
    /// A region of the scene.
    Region(Region),
    /// Object ids in the order the paths meet them.
    Objects(Vec<u32>),
}

/// A selection request: target, side, ranking, entries wanted.
pub struct Selection {
    /// What is selected.
    pub target: Target,
    /// Photons or importons.
    pub side: Side,
    /// Contribution or discrimination.
    pub ranking: Ranking,
    /// Entries to return.
    pub top: usize,
}

/// A reply to one client.
pub type Reply<T> = oneshot::Sender<Result<T, String>>;

/// What the render thread is asked to do.
pub enum Command {
    /// New compiled edits (or none), the editor's revision they belong to, a key of what they
    /// are (document and time) for the preview cache, and whether they come from a drag still
    /// going on (rendered at reduced resolution until it settles).
    Edits(Option<Arc<FrameEdits>>, u64, u64, bool),
    /// The scene posed at another time (an animated scene); the edits compiled against it
    /// follow as an `Edits` command.
    Scene(Arc<RenderScene>),
    /// New preview settings, and the editor's revision.
    Preview(Preview, u64),
    /// Rank the path classes of a selection; the answer is a `ranking` message.
    Select(Selection, Reply<Value>),
    /// The highlight of entry N of the last ranking, as an overlay frame.
    Highlight(usize, Reply<Frame>),
    /// The bundled paths of the last ranking's classes; the answer is a `bundles` message.
    Bundles(BundleOptions, Reply<Value>),
    /// Stop the thread.
    Shutdown,
}

/// Pixel formats of binary frames (docs/editor-protocol.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Format {
    /// The preview: opaque sRGB RGBA8.
    #[default]
    Preview = 1,
    /// A highlight overlay: sRGB RGBA8 with straight alpha.
    Overlay = 2,
}

/// One tone-mapped image.
#[derive(Clone, Debug, Default)]
pub struct Frame {
    /// The session generation it belongs to.
    pub generation: u64,
    /// The editor revision (document and settings changes) it shows.
    pub revision: u64,
    /// Iterations accumulated.
    pub iterations: u32,
    /// Size.
    pub width: u32,
    /// Size.
    pub height: u32,
    /// What the pixels are.
    pub format: Format,
    /// RGBA8, sRGB-encoded, row-major from the top.
    pub rgba: Vec<u8>,
}

impl Frame {
    /// The binary WebSocket message: 32-byte header, then the pixels.
    pub fn encode(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(32 + self.rgba.len());
        out.extend_from_slice(&self.generation.to_le_bytes());
        out.extend_from_slice(&self.revision.to_le_bytes());
        out.extend_from_slice(&self.iterations.to_le_bytes());
        out.extend_from_slice(&self.width.to_le_bytes());
        out.extend_from_slice(&self.height.to_le_bytes());
        out.extend_from_slice(&(self.format as u32).to_le_bytes());
        out.extend_from_slice(&self.rgba);
        out
    }
}

/// The render thread's handles.
pub struct RenderLoop {
    commands: mpsc::Sender<Command>,
    cancel: Arc<AtomicBool>,
    /// The latest frame.
    pub frames: watch::Receiver<Arc<Frame>>,
    /// The latest statistics (a `stats` message).
    pub stats: watch::Receiver<Value>,
    thread: Option<std::thread::JoinHandle<()>>,
}

/// Iterations after which a converged preview rests until the next command.
pub const MAX_ITERATIONS: u32 = 4096;

impl RenderLoop {
    /// Start rendering `scene` from its camera at `size` (full resolution) with `edits`
    /// (`key`: what they are, as in [`Command::Edits`]).
    pub fn start(
        scene: Arc<RenderScene>,
        size: (u32, u32),
        preview: Preview,
        edits: Option<Arc<FrameEdits>>,
        key: u64,
    ) -> Self {
        let (commands, rx) = mpsc::channel();
        let (frame_tx, frames) = watch::channel(Arc::new(Frame::default()));
        let (stats_tx, stats) = watch::channel(json!({"type": "stats"}));
        let view = View {
            size,
            sensor: scene.scene.camera.clone(),
            defaults: scene.scene.settings.clone(),
        };
        let mut session = Session::new(
            scene.clone(),
            view.camera(preview.scale),
            None,
            view.settings(&preview),
        );
        let cancel = session.cancel_flag();
        session.set_eye_cache_budget(EYE_CACHE_BYTES);
        let _ = session.set_edits(edits);
        let mut worker = Worker {
            session,
            view,
            preview,
            revision: 0,
            edit_key: key,
            cache: FrameCache::default(),
            shown: 0,
            settle: None,
            ranked: None,
            frame_tx,
            stats_tx,
        };
        let thread = std::thread::Builder::new()
            .name("pathspace-render".into())
            .spawn(move || worker.run(rx))
            .expect("the render thread starts");
        Self {
            commands,
            cancel,
            frames,
            stats,
            thread: Some(thread),
        }
    }

    /// Queue a command and cut the running iteration short.
    pub fn send(&self, cmd: Command) {
        if self.commands.send(cmd).is_ok() {
            self.cancel.store(true, Ordering::SeqCst);
        }
    }
}

impl Drop for RenderLoop {
    fn drop(&mut self) {
        self.send(Command::Shutdown);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The camera and session settings of a preview.
struct View {
    size: (u32, u32),
    sensor: pathspace_scene::Camera,
    defaults: pathspace_scene::RenderSettings,
}

impl View {
    /// The camera at resolution divisor `scale`.
    fn camera(&self, scale: u32) -> PerspectiveCamera {
        let (w, h) = ((self.size.0 / scale).max(1), (self.size.1 / scale).max(1));
        PerspectiveCamera::new(&self.sensor, w, h, 0.0)
    }

    /// What `pathspace render` uses at the same seed: one sample or photon per pixel per
    /// iteration, the scene's depths and filter (so a preview at full scale is its image).
    fn settings(&self, p: &Preview) -> SessionSettings {
        SessionSettings {
            seed: p.seed,
            records: 64 << 20,
            ..SessionSettings::for_scene(&self.defaults, p.estimator)
        }
    }
}

/// Linear images of states left behind, by what they show; the oldest go first.
#[derive(Default)]
struct FrameCache {
    images: HashMap<u64, (Arc<RgbImage>, u32)>,
    order: VecDeque<u64>,
}

/// States kept; a 512×384 image is 2.4 MB.
const CACHED_STATES: usize = 48;
/// Memory for the SPPM eye passes that restarts after light-side and colour edits replay.
const EYE_CACHE_BYTES: usize = 512 << 20;

/// Iterations a state needs before it is worth keeping.
const CACHE_FROM: u32 = 8;

impl FrameCache {
    fn get(&self, key: u64) -> Option<(Arc<RgbImage>, u32)> {
        self.images.get(&key).cloned()
    }

    fn put(&mut self, key: u64, image: Arc<RgbImage>, iterations: u32) {
        if self.images.get(&key).is_some_and(|(_, n)| *n >= iterations) {
            return;
        }
        if self.images.insert(key, (image, iterations)).is_none() {
            self.order.push_back(key);
        }
        while self.order.len() > CACHED_STATES {
            if let Some(old) = self.order.pop_front() {
                self.images.remove(&old);
            }
        }
    }
}

/// The last ranking, kept for highlights.
struct Ranked {
    histogram: Histogram,
    classes: Vec<Class>,
    importons: Vec<RecordBlock>,
}

/// The render thread's state.
struct Worker {
    session: Session,
    view: View,
    preview: Preview,
    revision: u64,
    edit_key: u64,
    cache: FrameCache,
    /// Iterations of a cached image being shown: the session's frames wait until they pass it.
    shown: u32,
    /// While a drag goes on: when it counts as settled.
    settle: Option<Instant>,
    ranked: Option<Ranked>,
    frame_tx: watch::Sender<Arc<Frame>>,
    stats_tx: watch::Sender<Value>,
}

impl Worker {
    fn run(&mut self, rx: mpsc::Receiver<Command>) {
        let mut pending: Vec<Command> = vec![];
        let mut deferred: Vec<(Selection, Reply<Value>)> = vec![];
        loop {
            if pending.is_empty() {
                if self.resting() {
                    let next = match self.settle {
                        Some(at) => rx
                            .recv_timeout(at.saturating_duration_since(Instant::now()))
                            .map_err(|e| e == mpsc::RecvTimeoutError::Disconnected),
                        None => rx.recv().map_err(|_| true),
                    };
                    match next {
                        Ok(c) => pending.push(c),
                        Err(true) => return,
                        Err(false) => {}
                    }
                }
                pending.extend(rx.try_iter());
            }
            let mut retone = false;
            let mut restarted = false;
            for cmd in pending.drain(..) {
                match cmd {
                    Command::Shutdown => return,
                    Command::Edits(e, revision, key, interactive) => {
                        self.leave();
                        let was = self.scale();
                        self.settle = interactive.then(|| Instant::now() + SETTLE);
                        if self.scale() != was {
                            self.session.set_camera(self.view.camera(self.scale()));
                        }
                        if let Err(msg) = self.session.set_edits(e) {
                            tracing::warn!("edits not applied: {msg}");
                        }
                        self.revision = revision;
                        self.edit_key = key;
                        restarted = true;
                    }
                    Command::Scene(scene) => {
                        self.leave();
                        self.view.sensor = scene.scene.camera.clone();
                        self.session.set_camera(self.view.camera(self.scale()));
                        if let Err(msg) = self.session.set_scene(scene) {
                            tracing::warn!("scene not posed: {msg}");
                        }
                        restarted = true;
                    }
                    Command::Preview(p, revision) => {
                        let old = self.preview;
                        self.revision = revision;
                        self.preview = p;
                        // A limit below what is done restarts: the preview then stops at
                        // exactly that many iterations (what `pathspace render` would do).
                        let past = self.session.stats().iterations.max(self.shown) > p.limit();
                        if (p.estimator, p.scale, p.seed) != (old.estimator, old.scale, old.seed)
                            || past
                        {
                            self.leave();
                            if p.scale != old.scale {
                                self.session.set_camera(self.view.camera(self.scale()));
                            }
                            let settings = self.view.settings(&p);
                            if settings == *self.session.settings() {
                                self.session.restart();
                            } else {
                                self.session.set_settings(settings);
                            }
                            restarted = true;
                        }
                        retone = true;
                    }
                    // Right after a restart there are no records yet: answer once the next
                    // iteration has made them.
                    Command::Select(sel, reply) if self.needs_records(&sel) => {
                        deferred.push((sel, reply));
                    }
                    Command::Select(sel, reply) => {
                        let _ = reply.send(self.select(sel));
                    }
                    Command::Highlight(i, reply) => {
                        let _ = reply.send(self.highlight(i));
                    }
                    Command::Bundles(options, reply) => {
                        let _ = reply.send(self.bundles(&options));
                    }
                }
            }
            // The drag has settled: back to the preview's own resolution.
            if self.settle.is_some_and(|at| Instant::now() >= at) {
                self.leave();
                self.settle = None;
                self.session.set_camera(self.view.camera(self.scale()));
                restarted = true;
            }
            self.session.resume();
            if restarted {
                self.enter();
            } else if retone {
                self.publish();
            }
            if self.resting() {
                continue;
            }
            if self.session.iterate() {
                if self.session.stats().iterations > self.shown {
                    self.shown = 0;
                    self.publish();
                }
                for (sel, reply) in deferred.drain(..) {
                    let _ = reply.send(self.select(sel));
                }
            }
            pending.extend(rx.try_iter());
        }
    }

    /// The resolution divisor rendered now: the preview's, doubled while a drag goes on.
    fn scale(&self) -> u32 {
        match self.settle {
            Some(_) => (self.preview.scale * 2).min(8),
            None => self.preview.scale,
        }
    }

    /// Whether the preview has reached its iteration limit (or shows a cached image that has).
    fn resting(&self) -> bool {
        self.session.stats().iterations.max(self.shown) >= self.preview.limit()
    }

    /// The cache key of what the session renders now.
    fn key(&self) -> u64 {
        let mut h = std::collections::hash_map::DefaultHasher::new();
        let p = &self.preview;
        (self.edit_key, p.estimator as u8, self.scale(), p.seed).hash(&mut h);
        h.finish()
    }

    /// Keep the state being left, if it has converged somewhat.
    fn leave(&mut self) {
        let n = self.session.stats().iterations;
        if n >= CACHE_FROM && self.shown == 0 {
            let key = self.key();
            self.cache.put(key, Arc::new(self.session.image()), n);
        }
    }

    /// Show the new state: its cached image when there is one (and the iteration limit allows
    /// it), else the first iteration's frame when it comes.
    fn enter(&mut self) {
        self.shown = 0;
        if let Some((image, n)) = self.cache.get(self.key())
            && n <= self.preview.limit()
        {
            self.shown = n;
            self.send_image(&image, n);
        }
    }

    /// Tone-map and send the frame to show now.
    fn publish(&self) {
        let n = self.session.stats().iterations;
        if self.shown > 0 {
            if let Some((image, n)) = self.cache.get(self.key()) {
                self.send_image(&image, n);
            }
        } else if n > 0 {
            self.send_image(&self.session.image(), n);
        }
    }

    fn send_image(&self, img: &RgbImage, iterations: u32) {
        let st = self.session.stats();
        let p = &self.preview;
        self.frame_tx.send_replace(Arc::new(Frame {
            generation: st.generation,
            revision: self.revision,
            iterations,
            width: img.width as u32,
            height: img.height as u32,
            format: Format::Preview,
            rgba: tone_map(img, p.exposure, p.tonemap),
        }));
        self.stats_tx.send_replace(json!({
            "type": "stats",
            "generation": st.generation,
            "revision": self.revision,
            "iterations": iterations,
            "samples": st.samples,
            "ms_per_iteration": st.mean_iteration().as_secs_f64() * 1e3,
            "cached": self.shown > 0,
            "interactive": self.settle.is_some(),
        }));
    }

    /// Whether a light-side selection must wait for the SPPM session's first records.
    fn needs_records(&self, sel: &Selection) -> bool {
        sel.side == Side::Light
            && self.session.settings().estimator == Estimator::Sppm
            && self.session.records().is_none_or(|r| r.is_empty())
    }

    /// Rank the classes of a selection from the session's path records (light side) or from
    /// importons traced from its camera (eye side).
    fn select(&mut self, sel: Selection) -> Result<Value, String> {
        let session = &self.session;
        let scene = session.scene();
        let region_name = matches!(sel.target, Target::Region(_)).then_some("P");
        let names = pathspace_scene::scene_names(&scene.scene, region_name.as_slice());
        let selector = match sel.target {
            Target::Region(r) => Selector::region(r, 1.5),
            Target::Objects(ids) => Selector::Objects(ids),
        };
        let mut histogram = Histogram::new(sel.side, selector);
        let mut importons = vec![];
        match sel.side {
            Side::Light => {
                let records = session
                    .records()
                    .filter(|r| !r.is_empty())
                    .ok_or("light-side selection needs path records: use the sppm integrator and let it run an iteration")?;
                histogram.add_blocks(records.blocks());
            }
            Side::Eye => {
                for pass in 0..4 {
                    let block = pathspace_select::trace_importons(
                        scene,
                        session.camera(),
                        1,
                        8,
                        session.settings().seed,
                        pass,
                    );
                    histogram.add_block(&block);
                    importons.push(block);
                }
            }
        }
        if histogram.photons() == 0 {
            return Err(match histogram.selector() {
                Selector::Objects(_) => "no path visits those objects in that order: list them in the order light (or the eye) meets them".into(),
                _ => "nothing lands in the selection: move it onto lit geometry or enlarge it".into(),
            });
        }
        let options = RankOptions {
            ranking: sel.ranking,
            ..RankOptions::default()
        };
        let entries = rank(&histogram, &options, &names, region_name.map(|_| 0));
        let shown: Vec<Value> = entries
            .iter()
            .take(sel.top)
            .map(|e| {
                json!({
                    "expression": e.expression,
                    "description": e.description,
                    "flux": e.flux,
                    "share": e.share,
                    "photons": e.photons,
                    "reliable": e.reliable,
                    "discrimination": e.discrimination,
                    "discrimination_score": e.discrimination_score,
                })
            })
            .collect();
        let photons = histogram.photons();
        self.ranked = Some(Ranked {
            classes: entries.into_iter().take(sel.top).map(|e| e.class).collect(),
            histogram,
            importons,
        });
        Ok(json!({"type": "ranking", "entries": shown, "photons": photons}))
    }

    /// Where entry `i` of the last ranking lands, as a false-colour overlay.
    fn highlight(&self, i: usize) -> Result<Frame, String> {
        let ranked = self
            .ranked
            .as_ref()
            .ok_or("highlight: nothing is ranked yet")?;
        let class = ranked
            .classes
            .get(i)
            .ok_or(format!("highlight: the ranking has no entry {i}"))?;
        let (scene, camera) = (self.session.scene(), self.session.camera());
        let grouping = RankOptions::default().grouping;
        let h = &ranked.histogram;
        let heat = match h.side() {
            Side::Light => {
                let records = self.session.records().ok_or("highlight: no path records")?;
                heat_map(scene, camera, h, records.iter(), class, grouping)
            }
            Side::Eye => {
                let records = ranked.importons.iter().flat_map(|b| b.iter());
                heat_map(scene, camera, h, records, class, grouping)
            }
        };
        Ok(Frame {
            generation: self.session.stats().generation,
            revision: self.revision,
            iterations: 0,
            width: camera.width(),
            height: camera.height(),
            format: Format::Overlay,
            rgba: overlay(&heat),
        })
    }
}

impl Worker {
    /// The bundles of the last ranking's classes (paper §4.3), from the records so far.
    fn bundles(&self, options: &BundleOptions) -> Result<Value, String> {
        let ranked = self
            .ranked
            .as_ref()
            .ok_or("bundles: nothing is ranked yet")?;
        let (h, classes) = (&ranked.histogram, &ranked.classes);
        let grouping = RankOptions::default().grouping;
        let paths = match h.side() {
            Side::Light => {
                let records = self.session.records().ok_or("bundles: no path records")?;
                selected_paths(h, records.iter(), classes, grouping)
            }
            Side::Eye => selected_paths(
                h,
                ranked.importons.iter().flat_map(|b| b.iter()),
                classes,
                grouping,
            ),
        };
        let paths: Vec<_> = paths.into_iter().filter(|p| p.class.is_some()).collect();
        let b = bundle(&paths, options);
        let curves: Vec<Value> = b
            .curves
            .iter()
            .map(|c| {
                let p = &paths[b.segments[c.segment as usize].path as usize];
                json!({
                    "class": c.class,
                    "objects": p.tokens.iter().map(|t| t.object()).collect::<Vec<_>>(),
                    "object": c.object,
                    "flux": c.flux,
                    "color": object_color(c.object),
                    "points": c.points.iter().map(|q| q.to_array()).collect::<Vec<_>>(),
                })
            })
            .collect();
        Ok(json!({
            "type": "bundles",
            "curves": curves,
            "segments": b.segments.len(),
            "bundles": b.bundles.len(),
        }))
    }
}

/// RGBA8 of a heat map: the highlight ramp where there is heat, transparent elsewhere.
fn overlay(heat: &[f32]) -> Vec<u8> {
    let mut out = Vec::with_capacity(heat.len() * 4);
    for &v in heat {
        if v > 0.0 {
            let c = ramp(0.25 + 0.75 * v.sqrt());
            for x in c.to_array() {
                out.push((pathspace_math::color::linear_to_srgb(x) * 255.0 + 0.5) as u8);
            }
            out.push(230);
        } else {
            out.extend_from_slice(&[0, 0, 0, 0]);
        }
    }
    out
}
