//! The render loop: one thread owns the progressive [`Session`] and runs iterations between
//! commands. A command is queued, then the running iteration is cancelled, so a change shows
//! its first frame after at most the remainder of one iteration. Frames and statistics go out
//! through latest-value channels: a slow client skips frames, it never stalls rendering.

use crate::tone::{Tonemap, tone_map};
use pathspace_edit::FrameEdits;
use pathspace_render::{
    Estimator, PathSettings, PerspectiveCamera, RenderScene, Session, SessionSettings,
};
use pathspace_select::{Histogram, RankOptions, Ranking, Region, Selector, Side, rank};
use serde_json::{Value, json};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};
use tokio::sync::{oneshot, watch};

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
        })
    }
}

/// A selection request: region, side, ranking, entries wanted.
pub struct Selection {
    /// The region.
    pub region: Region,
    /// Photons or importons.
    pub side: Side,
    /// Contribution or discrimination.
    pub ranking: Ranking,
    /// Entries to return.
    pub top: usize,
}

/// What the render thread is asked to do.
pub enum Command {
    /// New compiled edits (or none), and the editor's revision they belong to.
    Edits(Option<Arc<FrameEdits>>, u64),
    /// New preview settings, and the editor's revision.
    Preview(Preview, u64),
    /// Rank the path classes of a region; the answer is a `ranking` message.
    Select(Selection, oneshot::Sender<Result<Value, String>>),
    /// Stop the thread.
    Shutdown,
}

/// One tone-mapped preview image.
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
        out.extend_from_slice(&1u32.to_le_bytes());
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
const MAX_ITERATIONS: u32 = 4096;

impl RenderLoop {
    /// Start rendering `scene` from its camera at `size` (full resolution).
    pub fn start(
        scene: Arc<RenderScene>,
        size: (u32, u32),
        preview: Preview,
        edits: Option<Arc<FrameEdits>>,
    ) -> Self {
        let (commands, rx) = mpsc::channel();
        let (frame_tx, frames) = watch::channel(Arc::new(Frame::default()));
        let (stats_tx, stats) = watch::channel(json!({"type": "stats"}));
        let (sensor, integrator) = (
            scene.scene.camera.clone(),
            scene.scene.settings.integrator.clone(),
        );
        let camera = move |p: &Preview| {
            let (w, h) = ((size.0 / p.scale).max(1), (size.1 / p.scale).max(1));
            PerspectiveCamera::new(&sensor, w, h, 0.0)
        };
        let settings = move |p: &Preview| {
            let i = &integrator;
            SessionSettings {
                path: PathSettings::from_mitsuba(i.max_depth, i.rr_depth),
                seed: p.seed,
                records: 64 << 20,
                ..SessionSettings::new(p.estimator)
            }
        };
        let mut session = Session::new(scene.clone(), camera(&preview), None, settings(&preview));
        let cancel = session.cancel_flag();
        let start_edits = edits;
        let thread = std::thread::Builder::new()
            .name("pathspace-render".into())
            .spawn(move || {
                let mut preview = preview;
                let mut revision = 0u64;
                let _ = session.set_edits(start_edits);
                let publish = |s: &Session, p: &Preview, revision: u64| {
                    let img = s.image();
                    let st = s.stats();
                    let frame = Frame {
                        generation: st.generation,
                        revision,
                        iterations: st.iterations,
                        width: img.width as u32,
                        height: img.height as u32,
                        rgba: tone_map(&img, p.exposure, p.tonemap),
                    };
                    frame_tx.send_replace(Arc::new(frame));
                    stats_tx.send_replace(json!({
                        "type": "stats",
                        "generation": st.generation,
                        "revision": revision,
                        "iterations": st.iterations,
                        "samples": st.samples,
                        "ms_per_iteration": st.mean_iteration().as_secs_f64() * 1e3,
                    }));
                };
                let mut pending: Vec<Command> = vec![];
                let mut deferred: Vec<(Selection, oneshot::Sender<Result<Value, String>>)> = vec![];
                loop {
                    let resting = session.stats().iterations >= MAX_ITERATIONS;
                    if pending.is_empty() {
                        if resting {
                            match rx.recv() {
                                Ok(c) => pending.push(c),
                                Err(_) => return,
                            }
                        }
                        pending.extend(rx.try_iter());
                    }
                    let mut retone = false;
                    for cmd in pending.drain(..) {
                        match cmd {
                            Command::Shutdown => return,
                            Command::Edits(e, r) => {
                                if let Err(msg) = session.set_edits(e) {
                                    tracing::warn!("edits not applied: {msg}");
                                }
                                revision = r;
                            }
                            Command::Preview(p, r) => {
                                revision = r;
                                if p.scale != preview.scale {
                                    session.set_camera(camera(&p));
                                }
                                session.set_settings(settings(&p));
                                retone = true;
                                preview = p;
                            }
                            // Right after a restart there are no records yet: answer once the
                            // next iteration has made them.
                            Command::Select(sel, reply) if needs_records(&session, &sel) => {
                                deferred.push((sel, reply));
                            }
                            Command::Select(sel, reply) => {
                                let _ = reply.send(select(&session, &sel));
                            }
                        }
                    }
                    session.resume();
                    if retone && session.stats().iterations > 0 {
                        publish(&session, &preview, revision);
                    }
                    if session.stats().iterations >= MAX_ITERATIONS {
                        continue;
                    }
                    if session.iterate() {
                        publish(&session, &preview, revision);
                        for (sel, reply) in deferred.drain(..) {
                            let _ = reply.send(select(&session, &sel));
                        }
                    }
                    pending.extend(rx.try_iter());
                }
            })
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

/// Whether a light-side selection must wait for the SPPM session's first records.
fn needs_records(session: &Session, sel: &Selection) -> bool {
    sel.side == Side::Light
        && session.settings().estimator == Estimator::Sppm
        && session.records().is_none_or(|r| r.is_empty())
}

/// Rank the classes of a selection from the session's path records (light side) or from
/// importons traced from its camera (eye side).
fn select(session: &Session, sel: &Selection) -> Result<Value, String> {
    let scene = session.scene();
    let names = pathspace_scene::scene_names(&scene.scene, &["P"]);
    let mut histogram = Histogram::new(sel.side, Selector::region(sel.region.clone(), 1.5));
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
            }
        }
    }
    if histogram.photons() == 0 {
        return Err(
            "nothing lands in the selection: move it onto lit geometry or enlarge it".into(),
        );
    }
    let options = RankOptions {
        ranking: sel.ranking,
        ..RankOptions::default()
    };
    let entries = rank(&histogram, &options, &names, Some(0));
    let entries: Vec<Value> = entries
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
    Ok(json!({"type": "ranking", "entries": entries, "photons": histogram.photons()}))
}
