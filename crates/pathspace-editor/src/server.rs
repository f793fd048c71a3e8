//! The editor's server (docs/editor-protocol.md): axum on 127.0.0.1, the embedded page, and
//! one WebSocket per client. Messages from every client go through one lock on the editor's
//! state (the command queue); the render loop runs on its own thread.

use crate::assets;
use crate::ops::DocState;
use crate::render_loop::{Command, MAX_ITERATIONS, Preview, RenderLoop, Selection, Target};
use crate::tone::Tonemap;
use axum::Router;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path as UrlPath, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use pathspace_edit::{EditDocument, FrameEdits};
use pathspace_math::Vec3;
use pathspace_math::region::Region;
use pathspace_render::{Estimator, PerspectiveCamera, RenderScene};
use pathspace_select::{BundleOptions, Ranking, Side};
use serde_json::{Value, json};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use tokio::sync::{mpsc, oneshot};

/// Largest message a client may send.
pub const MAX_MESSAGE: usize = 1 << 20;

/// The scene at a time in seconds, for an animated scene (an error is a message for the user).
pub type Poser = Arc<dyn Fn(f32) -> Result<Arc<RenderScene>, String> + Send + Sync>;

/// What an editor is started with.
pub struct EditorConfig {
    /// The scene, loaded and prepared (at time 0).
    pub scene: Arc<RenderScene>,
    /// For an animated scene, the scene at any time: the timeline then moves the scene as well
    /// as the edits' keyframes.
    pub poser: Option<Poser>,
    /// Full preview resolution.
    pub size: (u32, u32),
    /// The edit document's file (created when missing).
    pub edits: PathBuf,
    /// Address to listen on (port 0: any free port).
    pub addr: SocketAddr,
    /// Initial preview settings.
    pub preview: Preview,
}

/// Errors starting an editor.
#[derive(Debug, thiserror::Error)]
pub enum EditorError {
    /// The document could not be read.
    #[error("{0}")]
    Document(#[from] pathspace_edit::EditError),
    /// A file or socket operation failed.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// The cause.
        source: std::io::Error,
    },
}

/// The editor's state, behind one lock.
struct Inner {
    /// Counts changes; frames report the revision they show.
    revision: u64,
    doc: DocState,
    time: f32,
    /// The scene at `time`.
    scene: Arc<RenderScene>,
    /// Counts the times the scene was posed anew (the 3D view then asks for meshes again).
    pose: u64,
    preview: Preview,
}

/// Everything the connections share.
struct Shared {
    poser: Option<Poser>,
    size: (u32, u32),
    edits_path: PathBuf,
    inner: Mutex<Inner>,
    render: RenderLoop,
    /// Every client's outgoing queue: a state goes into each, in the order changes are made,
    /// with the replies to that client.
    clients: Mutex<Vec<mpsc::UnboundedSender<Message>>>,
}

/// A running editor.
pub struct Editor {
    /// The address it listens on.
    pub addr: SocketAddr,
    shared: Arc<Shared>,
    stop: Option<oneshot::Sender<()>>,
    task: Option<tokio::task::JoinHandle<()>>,
}

impl Editor {
    /// Load (or create) the document, start rendering and listen.
    pub async fn start(config: EditorConfig) -> Result<Editor, EditorError> {
        let scene = config.scene;
        let names = pathspace_scene::scene_names(&scene.scene, &[]);
        let lights = pathspace_scene::light_objects(&scene.scene);
        let doc = if config.edits.exists() {
            EditDocument::load(&config.edits, &names, &lights)?
        } else {
            let doc = EditDocument::new();
            doc.save(&config.edits).map_err(|source| EditorError::Io {
                what: format!(
                    "{}: cannot create the edit document",
                    config.edits.display()
                ),
                source,
            })?;
            doc
        };
        let state = DocState::new(doc, names, lights);
        let edits = compile(&scene, &state.doc, 0.0).ok();
        let key = state_key(&state.json, 0.0);
        let render = RenderLoop::start(scene.clone(), config.size, config.preview, edits, key);
        let shared = Arc::new(Shared {
            poser: config.poser,
            size: config.size,
            edits_path: config.edits,
            inner: Mutex::new(Inner {
                revision: 0,
                doc: state,
                time: 0.0,
                scene,
                pose: 0,
                preview: config.preview,
            }),
            render,
            clients: Mutex::new(vec![]),
        });
        let app = Router::new()
            .route("/", get(index))
            .route("/assets/{*name}", get(asset))
            .route("/ws", get(ws))
            .fallback(|| async { (StatusCode::NOT_FOUND, "not found") })
            .with_state(shared.clone());
        let listener = tokio::net::TcpListener::bind(config.addr)
            .await
            .map_err(|source| EditorError::Io {
                what: format!("cannot listen on {}", config.addr),
                source,
            })?;
        let addr = listener.local_addr().map_err(|source| EditorError::Io {
            what: "no local address".into(),
            source,
        })?;
        let (stop, stopped) = oneshot::channel::<()>();
        let task = tokio::spawn(async move {
            let _ = axum::serve(listener, app)
                .with_graceful_shutdown(async {
                    let _ = stopped.await;
                })
                .await;
        });
        Ok(Editor {
            addr,
            shared,
            stop: Some(stop),
            task: Some(task),
        })
    }

    /// The page's URL.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// Whether the document has unsaved changes.
    pub fn dirty(&self) -> bool {
        self.shared.inner.lock().unwrap().doc.dirty()
    }

    /// The document as it is now (JSON).
    pub fn document(&self) -> Value {
        self.shared.inner.lock().unwrap().doc.json.clone()
    }

    /// The edit document's file.
    pub fn edits_path(&self) -> &std::path::Path {
        &self.shared.edits_path
    }

    /// Stop listening (open connections are closed) and wait for the server task.
    pub async fn stop(mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(t) = self.task.take() {
            let _ = t.await;
        }
    }
}

/// The document's edits compiled at `time`.
fn compile(scene: &RenderScene, doc: &EditDocument, time: f32) -> Result<Arc<FrameEdits>, String> {
    pathspace_render::compile_edits(&scene.scene, doc, time)
        .map(Arc::new)
        .map_err(|e| e.to_string())
}

async fn index() -> Response {
    asset(UrlPath("index.html".into())).await
}

async fn asset(UrlPath(name): UrlPath<String>) -> Response {
    match assets::get(&name) {
        Some((bytes, mime)) => ([(header::CONTENT_TYPE, mime)], bytes).into_response(),
        None => (StatusCode::NOT_FOUND, "not found").into_response(),
    }
}

async fn ws(upgrade: WebSocketUpgrade, State(shared): State<Arc<Shared>>) -> Response {
    upgrade
        .max_message_size(MAX_MESSAGE)
        .max_frame_size(MAX_MESSAGE)
        .on_upgrade(move |socket| client(socket, shared))
}

/// One client: a task that sends frames, statistics, states and replies, and this loop that
/// handles its messages.
async fn client(socket: WebSocket, shared: Arc<Shared>) {
    use futures_sink_split::split;
    let (mut sink, mut stream) = split(socket);
    let (reply, mut replies) = mpsc::unbounded_channel::<Message>();
    let mut frames = shared.render.frames.clone();
    let mut stats = shared.render.stats.clone();
    shared.clients.lock().unwrap().push(reply.clone());
    let sender = tokio::spawn(async move {
        let mut ticker = tokio::time::interval(std::time::Duration::from_millis(250));
        loop {
            let msg = tokio::select! {
                r = replies.recv() => match r { Some(m) => m, None => break },
                r = frames.changed() => {
                    if r.is_err() { break }
                    let f = frames.borrow_and_update().clone();
                    if f.width == 0 { continue }
                    Message::Binary(f.encode().into())
                }
                _ = ticker.tick() => {
                    if !stats.has_changed().unwrap_or(false) { continue }
                    Message::Text(stats.borrow_and_update().to_string().into())
                }
            };
            if sink.send(msg).await.is_err() {
                break;
            }
        }
    });
    while let Some(Ok(msg)) = stream.next().await {
        let text = match msg {
            Message::Text(t) => t.to_string(),
            Message::Binary(_) => {
                let _ = reply.send(error("binary messages are not accepted", None));
                continue;
            }
            Message::Close(_) => break,
            _ => continue,
        };
        let answer = match serde_json::from_str::<Value>(&text) {
            Ok(v) if v.is_object() => handle(&shared, &v).await,
            Ok(_) => Err("a message is a JSON object with a 'type'".into()),
            Err(e) => Err(format!("not valid JSON: {e}")),
        };
        let kind = serde_json::from_str::<Value>(&text)
            .ok()
            .and_then(|v| v.get("type").and_then(Value::as_str).map(str::to_string));
        match answer {
            Ok(Some(Answer::Json(v))) => {
                let _ = reply.send(Message::Text(v.to_string().into()));
            }
            Ok(Some(Answer::Binary(b))) => {
                let _ = reply.send(Message::Binary(b.into()));
            }
            Ok(None) => {}
            Err(e) => {
                tracing::info!("client message refused: {e}");
                let _ = reply.send(error(&e, kind.as_deref()));
            }
        }
    }
    shared
        .clients
        .lock()
        .unwrap()
        .retain(|c| !c.same_channel(&reply));
    drop(reply);
    let _ = sender.await;
}

fn error(message: &str, request: Option<&str>) -> Message {
    Message::Text(
        json!({"type": "error", "message": message, "request": request})
            .to_string()
            .into(),
    )
}

/// The `state` message.
fn state_message(shared: &Shared, inner: &Inner) -> Value {
    let objects: Vec<Value> = inner
        .scene
        .scene
        .objects
        .iter()
        .map(|o| json!({"id": o.id.0, "name": o.name, "kind": format!("{:?}", o.kind).split('(').next().unwrap_or("").to_lowercase()}))
        .collect();
    let (w, h) = shared.size;
    let camera = crate::meshes::camera_json(&inner.scene.scene.camera, w, h, inner.time);
    json!({
        "type": "state",
        "revision": inner.revision,
        "document": inner.doc.json,
        "can_undo": inner.doc.can_undo(),
        "can_redo": inner.doc.can_redo(),
        "dirty": inner.doc.dirty(),
        "settings": inner.preview.to_json(),
        "time": inner.time,
        "handles": handles(shared, inner),
        "scene": {
            "objects": objects,
            "width": shared.size.0,
            "height": shared.size.1,
            "camera": camera,
            "pose": inner.pose,
        },
    })
}

/// The points the image view draws and drags: for each enabled retarget and proxy (by its
/// index in the document), its anchor, where the transform takes the anchor (the target), and
/// a bend's control point, in world space and projected to the image ([0, 1]², null when
/// behind the camera); with the edit's `kind`, its world-space map as a column-major 4 × 4
/// `matrix`, and a proxy's `object` id (the 3D view's gizmos and ghosts).
fn handles(shared: &Shared, inner: &Inner) -> Vec<Value> {
    let Ok(frame) = compile(&inner.scene, &inner.doc.doc, inner.time) else {
        return vec![];
    };
    let (w, h) = shared.size;
    let camera = PerspectiveCamera::new(&inner.scene.scene.camera, w, h, 0.0);
    let point = |p: Vec3| {
        let image = camera
            .connect(p)
            .map(|c| json!([c.raster.x / w as f32, c.raster.y / h as f32]));
        json!({"world": p.to_array(), "image": image})
    };
    let enabled = inner
        .doc
        .doc
        .edits
        .iter()
        .enumerate()
        .filter(|(_, e)| e.enabled)
        .map(|(i, _)| i);
    enabled
        .zip(&frame.edits)
        .filter_map(|(i, (_, e))| match e {
            pathspace_edit::FrameEdit::Retarget {
                anchor,
                transform,
                bend,
                ..
            } => Some(json!({
                "edit": i,
                "kind": "retarget",
                "matrix": transform.to_cols_array(),
                "anchor": point(*anchor),
                "target": point(transform.transform_point3(*anchor)),
                "control": bend.map(|(c, _)| point(c)),
            })),
            pathspace_edit::FrameEdit::Proxy { object, transform } => {
                let id = inner.scene.scene.find_object(object)?;
                let origin = inner.scene.scene.object_center(id)?;
                Some(json!({
                    "edit": i,
                    "kind": "proxy",
                    "object": id.0,
                    "matrix": transform.to_cols_array(),
                    "anchor": point(origin),
                    "target": point(transform.transform_point3(origin)),
                    "control": null,
                }))
            }
            _ => None,
        })
        .collect()
}

/// After a document change: new edits to the render loop, the new state to every client.
/// `interactive`: the change is one step of a drag (rendered at reduced resolution).
fn changed(
    shared: &Shared,
    inner: &mut Inner,
    interactive: bool,
) -> Result<Option<Answer>, String> {
    let edits = compile(&inner.scene, &inner.doc.doc, inner.time)?;
    inner.revision += 1;
    shared.render.send(Command::Edits(
        Some(edits),
        inner.revision,
        state_key(&inner.doc.json, inner.time),
        interactive,
    ));
    broadcast(shared, inner);
    Ok(None)
}

/// What a document at a time renders, as a cache key.
fn state_key(doc: &Value, time: f32) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    (doc.to_string(), time.to_bits()).hash(&mut h);
    h.finish()
}

/// Send the state to every client.
fn broadcast(shared: &Shared, inner: &Inner) {
    let text = state_message(shared, inner).to_string();
    shared
        .clients
        .lock()
        .unwrap()
        .retain(|c| c.send(Message::Text(text.clone().into())).is_ok());
}

/// A reply to one client.
enum Answer {
    /// A JSON message.
    Json(Value),
    /// A binary frame.
    Binary(Vec<u8>),
}

/// Handle one message; `Ok(Some(a))` is a reply to this client only.
async fn handle(shared: &Shared, msg: &Value) -> Result<Option<Answer>, String> {
    let ty = msg
        .get("type")
        .and_then(Value::as_str)
        .ok_or("a message needs a 'type'")?;
    match ty {
        "hello" => {
            let inner = shared.inner.lock().unwrap();
            Ok(Some(Answer::Json(state_message(shared, &inner))))
        }
        "op" => {
            let op = msg.get("op").ok_or("op: missing 'op'")?;
            let merge = match msg.get("merge") {
                None | Some(Value::Null) => None,
                Some(Value::String(s)) if !s.is_empty() => Some(s.as_str()),
                _ => return Err("op: 'merge' is a non-empty string".into()),
            };
            let mut inner = shared.inner.lock().unwrap();
            inner.doc.apply(op, merge)?;
            changed(shared, &mut inner, merge.is_some())
        }
        "undo" | "redo" => {
            let mut inner = shared.inner.lock().unwrap();
            let done = if ty == "undo" {
                inner.doc.undo()
            } else {
                inner.doc.redo()
            };
            if !done {
                return Err(format!("nothing to {ty}"));
            }
            changed(shared, &mut inner, false)
        }
        "save" => {
            let mut inner = shared.inner.lock().unwrap();
            inner
                .doc
                .doc
                .save(&shared.edits_path)
                .map_err(|e| format!("{}: cannot save: {e}", shared.edits_path.display()))?;
            inner.doc.mark_saved();
            broadcast(shared, &inner);
            Ok(Some(Answer::Json(
                json!({"type": "saved", "path": shared.edits_path.display().to_string()}),
            )))
        }
        "revert" => {
            let scene = shared.inner.lock().unwrap().scene.clone();
            let names = pathspace_scene::scene_names(&scene.scene, &[]);
            let lights = pathspace_scene::light_objects(&scene.scene);
            let doc = EditDocument::load(&shared.edits_path, &names, &lights)
                .map_err(|e| e.to_string())?;
            let mut inner = shared.inner.lock().unwrap();
            inner.doc.revert_to(doc);
            changed(shared, &mut inner, false)
        }
        "time" => {
            let t = msg
                .get("t")
                .and_then(Value::as_f64)
                .filter(|t| t.is_finite())
                .ok_or("time: 't' must be a finite number")?;
            let interactive = match msg.get("interactive") {
                None | Some(Value::Null) => false,
                Some(Value::Bool(b)) => *b,
                _ => return Err("time: 'interactive' is a boolean".into()),
            };
            // The scene moves with the timeline: pose it (off the server's threads and the
            // state lock: a big scene's acceleration structure takes a while), then the render
            // loop restarts on it and the edits compiled against it follow as for any change.
            let posed = match shared.poser.clone() {
                Some(pose) => Some(
                    tokio::task::spawn_blocking(move || pose(t as f32))
                        .await
                        .map_err(|e| format!("time: {e}"))?
                        .map_err(|e| format!("time: {e}"))?,
                ),
                None => None,
            };
            let mut inner = shared.inner.lock().unwrap();
            if let Some(scene) = posed {
                inner.scene = scene.clone();
                inner.pose += 1;
                shared.render.send(Command::Scene(scene));
            }
            inner.time = t as f32;
            changed(shared, &mut inner, interactive)
        }
        "settings" => {
            let mut inner = shared.inner.lock().unwrap();
            let mut p = inner.preview;
            if let Some(i) = msg.get("integrator") {
                p.estimator = match i.as_str() {
                    Some("sppm") => Estimator::Sppm,
                    Some("pt") => Estimator::Path,
                    Some("lt") => Estimator::Light,
                    Some("bdpt") => Estimator::Bdpt,
                    _ => {
                        return Err(
                            "settings: 'integrator' is \"sppm\", \"pt\", \"lt\" or \"bdpt\"".into(),
                        );
                    }
                };
            }
            if let Some(e) = msg.get("exposure") {
                p.exposure = e
                    .as_f64()
                    .filter(|e| e.is_finite() && e.abs() <= 32.0)
                    .ok_or("settings: 'exposure' is a number of stops within ±32")?
                    as f32;
            }
            if let Some(t) = msg.get("tonemap") {
                p.tonemap = t
                    .as_str()
                    .and_then(Tonemap::from_keyword)
                    .ok_or("settings: 'tonemap' is \"srgb\" or \"filmic\"")?;
            }
            if let Some(s) = msg.get("scale") {
                p.scale = s
                    .as_u64()
                    .filter(|s| [1, 2, 4].contains(s))
                    .ok_or("settings: 'scale' is 1, 2 or 4")? as u32;
            }
            if let Some(n) = msg.get("iterations") {
                p.iterations = n
                    .as_u64()
                    .filter(|n| *n <= MAX_ITERATIONS as u64)
                    .ok_or(format!(
                        "settings: 'iterations' is 0 (no limit) to {MAX_ITERATIONS}"
                    ))? as u32;
            }
            inner.preview = p;
            inner.revision += 1;
            shared.render.send(Command::Preview(p, inner.revision));
            broadcast(shared, &inner);
            Ok(None)
        }
        "pick" => {
            let num = |k: &str| msg.get(k).and_then(Value::as_f64).filter(|v| v.is_finite());
            let (x, y, w, h) = match (num("x"), num("y"), num("w"), num("h")) {
                (Some(x), Some(y), Some(w), Some(h)) if w >= 1.0 && h >= 1.0 => (x, y, w, h),
                _ => return Err("pick: 'x', 'y', 'w', 'h' must be numbers (w, h ≥ 1)".into()),
            };
            let scene = shared.inner.lock().unwrap().scene.clone();
            let camera = PerspectiveCamera::new(&scene.scene.camera, w as u32, h as u32, 0.0);
            let ray = camera.generate_ray(pathspace_math::Vec2::new(x as f32, y as f32));
            Ok(Some(Answer::Json(match scene.intersect(&ray) {
                Some(si) => json!({
                    "type": "picked",
                    "point": si.p.to_array(),
                    "normal": si.frame.n.to_array(),
                    "object": scene.scene.objects[si.object.0 as usize].name,
                }),
                None => json!({"type": "picked", "point": null, "normal": null, "object": null}),
            })))
        }
        "select" => {
            let target = match (msg.get("region"), msg.get("objects")) {
                (Some(r), None) => Target::Region(region(r)?),
                (None, Some(o)) => {
                    let scene = shared.inner.lock().unwrap().scene.clone();
                    Target::Objects(objects(&scene, o)?)
                }
                _ => return Err("select: give a 'region' or 'objects' (not both)".into()),
            };
            let side = match msg.get("side").and_then(Value::as_str).unwrap_or("light") {
                "light" => Side::Light,
                "eye" => Side::Eye,
                _ => return Err("select: 'side' is \"light\" or \"eye\"".into()),
            };
            let ranking = match msg
                .get("rank")
                .and_then(Value::as_str)
                .unwrap_or("contribution")
            {
                "contribution" => Ranking::Contribution,
                "discrimination" => Ranking::Discrimination,
                _ => return Err("select: 'rank' is \"contribution\" or \"discrimination\"".into()),
            };
            let top = msg
                .get("top")
                .and_then(Value::as_u64)
                .unwrap_or(10)
                .min(100) as usize;
            let (tx, rx) = oneshot::channel();
            shared.render.send(Command::Select(
                Selection {
                    target,
                    side,
                    ranking,
                    top,
                },
                tx,
            ));
            rx.await
                .map_err(|_| "the render loop stopped".to_string())?
                .map(|v| Some(Answer::Json(v)))
        }
        "meshes" => {
            let (revision, scene) = {
                let inner = shared.inner.lock().unwrap();
                (inner.revision, inner.scene.clone())
            };
            Ok(Some(Answer::Binary(crate::meshes::encode(
                &scene.scene,
                revision,
            ))))
        }
        "highlight" => {
            let index = msg
                .get("index")
                .and_then(Value::as_u64)
                .ok_or("highlight: 'index' is an entry of the last ranking")?;
            let (tx, rx) = oneshot::channel();
            shared.render.send(Command::Highlight(index as usize, tx));
            let frame = rx
                .await
                .map_err(|_| "the render loop stopped".to_string())??;
            Ok(Some(Answer::Binary(frame.encode())))
        }
        "bundles" => {
            let num = |k: &str| msg.get(k).and_then(Value::as_f64);
            let count = match num("count") {
                None => 2000,
                Some(n) if (1.0..=20_000.0).contains(&n) => n as usize,
                _ => return Err("bundles: 'count' is 1 to 20000 segments".into()),
            };
            let contraction = match num("contraction") {
                None => 0.6,
                Some(c) if (0.0..=1.0).contains(&c) => c as f32,
                _ => return Err("bundles: 'contraction' is 0 to 1".into()),
            };
            let across_types = msg
                .get("across_types")
                .and_then(Value::as_bool)
                .unwrap_or(false);
            let options = BundleOptions {
                count,
                contraction,
                across_types,
                seed: shared.inner.lock().unwrap().preview.seed,
                ..BundleOptions::default()
            };
            let (tx, rx) = oneshot::channel();
            shared.render.send(Command::Bundles(options, tx));
            rx.await
                .map_err(|_| "the render loop stopped".to_string())?
                .map(|v| Some(Answer::Json(v)))
        }
        other => Err(format!("unknown message type '{other}'")),
    }
}

/// Object ids from names or ids, in order.
fn objects(scene: &RenderScene, v: &Value) -> Result<Vec<u32>, String> {
    let list = v
        .as_array()
        .filter(|a| !a.is_empty() && a.len() <= 16)
        .ok_or("select: 'objects' is a list of 1 to 16 object names or ids")?;
    list.iter()
        .map(|o| {
            let found = match o {
                Value::String(name) => scene.scene.find_object(name),
                Value::Number(n) => n
                    .as_u64()
                    .filter(|&i| (i as usize) < scene.scene.objects.len())
                    .map(|i| pathspace_scene::ObjectId(i as u32)),
                _ => None,
            };
            found
                .map(|id| id.0)
                .ok_or(format!("select: no object {o} in the scene"))
        })
        .collect()
}

/// A region in the document's syntax.
fn region(v: &Value) -> Result<Region, String> {
    let vec3 = |k: &str| -> Result<Vec3, String> {
        let a = v
            .get(k)
            .and_then(Value::as_array)
            .filter(|a| a.len() == 3)
            .ok_or(format!("region: '{k}' must be [x, y, z]"))?;
        let f: Vec<f32> = a
            .iter()
            .filter_map(Value::as_f64)
            .map(|x| x as f32)
            .filter(|x| x.is_finite())
            .collect();
        if f.len() != 3 {
            return Err(format!("region: '{k}' must hold three finite numbers"));
        }
        Ok(Vec3::new(f[0], f[1], f[2]))
    };
    match v.get("type").and_then(Value::as_str) {
        Some("sphere") => {
            let radius =
                v.get("radius")
                    .and_then(Value::as_f64)
                    .filter(|r| r.is_finite() && *r > 0.0)
                    .ok_or("region: 'radius' must be a positive number")? as f32;
            Ok(Region::Sphere {
                center: vec3("center")?,
                radius,
            })
        }
        Some("box") => {
            let half = match v.get("half") {
                Some(Value::Number(n)) => Vec3::splat(n.as_f64().unwrap_or(0.0) as f32),
                _ => vec3("half")?,
            };
            if half.min_element().partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                return Err("region: 'half' must be positive".into());
            }
            let rotate = if v.get("rotate").is_some() {
                vec3("rotate")?
            } else {
                Vec3::ZERO
            };
            Ok(Region::oriented_box(vec3("center")?, half, rotate))
        }
        _ => Err("region: 'type' is \"sphere\" or \"box\"".into()),
    }
}

/// Splitting a WebSocket into its sending and receiving halves.
mod futures_sink_split {
    pub use futures_util::{SinkExt, StreamExt};

    /// The two halves.
    pub fn split(
        socket: axum::extract::ws::WebSocket,
    ) -> (
        futures_util::stream::SplitSink<axum::extract::ws::WebSocket, axum::extract::ws::Message>,
        futures_util::stream::SplitStream<axum::extract::ws::WebSocket>,
    ) {
        futures_util::StreamExt::split(socket)
    }
}
use futures_sink_split::{SinkExt, StreamExt};
