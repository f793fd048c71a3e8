//! Protocol tests of the editor's server (docs/editor-protocol.md): every message type, bad
//! messages, the HTTP side, and many clients at once, over real sockets on 127.0.0.1.

use futures_util::{SinkExt, StreamExt};
use pathspace_editor::{Editor, EditorConfig, Preview, Tonemap};
use pathspace_render::{Estimator, RenderScene};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio_tungstenite::tungstenite::Message;

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

fn scene() -> Arc<RenderScene> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell-box.xml");
    Arc::new(RenderScene::new(
        pathspace_scene::io::load_mitsuba(&path, &[]).unwrap(),
    ))
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pathspace-editor-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d.join("scene.edits.json")
}

async fn editor(name: &str, estimator: Estimator) -> Editor {
    Editor::start(EditorConfig {
        scene: scene(),
        poser: None,
        size: (48, 36),
        edits: temp(name),
        addr: "127.0.0.1:0".parse().unwrap(),
        preview: Preview {
            estimator,
            exposure: 0.0,
            tonemap: Tonemap::Srgb,
            scale: 1,
            seed: 7,
            iterations: 0,
        },
    })
    .await
    .unwrap()
}

async fn connect(e: &Editor) -> Ws {
    let (ws, _) = tokio_tungstenite::connect_async(format!("ws://{}/ws", e.addr))
        .await
        .unwrap();
    ws
}

async fn send(ws: &mut Ws, v: Value) {
    ws.send(Message::Text(v.to_string().into())).await.unwrap();
}

/// The next JSON message of type `ty` (skipping frames and other messages), within 20 s.
async fn next_of(ws: &mut Ws, ty: &str) -> Value {
    tokio::time::timeout(Duration::from_secs(20), async {
        loop {
            match ws.next().await.expect("the connection stays open").unwrap() {
                Message::Text(t) => {
                    let v: Value = serde_json::from_str(&t).unwrap();
                    if v["type"] == ty {
                        return v;
                    }
                }
                _ => continue,
            }
        }
    })
    .await
    .unwrap_or_else(|_| panic!("no '{ty}' message"))
}

/// The next binary frame: (generation, iterations, width, height, pixels).
async fn next_frame(ws: &mut Ws) -> (u64, u32, u32, u32, Vec<u8>) {
    let (g, _, i, w, h, px) = next_frame_rev(ws).await;
    (g, i, w, h, px)
}

/// The next binary frame: (generation, revision, iterations, width, height, pixels).
async fn next_frame_rev(ws: &mut Ws) -> (u64, u64, u32, u32, u32, Vec<u8>) {
    tokio::time::timeout(Duration::from_secs(20), async {
        loop {
            if let Message::Binary(b) = ws.next().await.unwrap().unwrap() {
                let u32_at = |i: usize| u32::from_le_bytes(b[i..i + 4].try_into().unwrap());
                let generation = u64::from_le_bytes(b[0..8].try_into().unwrap());
                let revision = u64::from_le_bytes(b[8..16].try_into().unwrap());
                if u32_at(28) != 1 {
                    continue; // an overlay, answering a highlight
                }
                return (
                    generation,
                    revision,
                    u32_at(16),
                    u32_at(20),
                    u32_at(24),
                    b[32..].to_vec(),
                );
            }
        }
    })
    .await
    .expect("a frame")
}

/// The pixels of the first frame of `revision` or later with at least `iterations`.
async fn frame_at(ws: &mut Ws, revision: u64, iterations: u32) -> Vec<u8> {
    loop {
        let (_, r, it, _, _, px) = next_frame_rev(ws).await;
        if r >= revision && it >= iterations {
            return px;
        }
    }
}

async fn http(addr: std::net::SocketAddr, path: &str) -> (u16, Vec<u8>) {
    let mut s = tokio::net::TcpStream::connect(addr).await.unwrap();
    s.write_all(format!("GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n").as_bytes())
        .await
        .unwrap();
    let mut buf = vec![];
    s.read_to_end(&mut buf).await.unwrap();
    let text = String::from_utf8_lossy(&buf);
    let status = text.split(' ').nth(1).unwrap().parse().unwrap();
    let body = buf
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .map_or(vec![], |i| buf[i + 4..].to_vec());
    (status, body)
}

const RETARGET: &str = r#"{"type": "retarget", "name": "move", "region": "Q", "filter": "L D_floor@Q",
    "transform": {"translate": [-0.3, 0, 0.2]}}"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hello_state_frames_and_document_operations() {
    let e = editor("ops", Estimator::Path).await;
    let mut ws = connect(&e).await;
    send(&mut ws, json!({"type": "hello"})).await;
    let state = next_of(&mut ws, "state").await;
    assert_eq!(state["document"]["version"], 1);
    assert_eq!(state["scene"]["width"], 48);
    assert!(
        state["scene"]["objects"]
            .as_array()
            .unwrap()
            .iter()
            .any(|o| o["name"] == "floor")
    );
    // Frames arrive and accumulate.
    let (g0, i0, w, h, px) = next_frame(&mut ws).await;
    assert_eq!((w, h), (48, 36));
    assert_eq!(px.len(), 48 * 36 * 4);
    let (_, i1, ..) = next_frame(&mut ws).await;
    assert!(i1 > i0, "iterations accumulate: {i0} → {i1}");
    // A region, then a retarget: every change is answered by a state.
    let region = json!({"type": "sphere", "center": [0.1, -1, 0.4], "radius": 0.35});
    send(
        &mut ws,
        json!({"type": "op", "op": {"kind": "set_region", "name": "Q", "region": region}}),
    )
    .await;
    assert!(next_of(&mut ws, "state").await["document"]["regions"]["Q"].is_object());
    let edit: Value = serde_json::from_str(RETARGET).unwrap();
    send(
        &mut ws,
        json!({"type": "op", "op": {"kind": "insert_edit", "index": 0, "edit": edit}}),
    )
    .await;
    let s = next_of(&mut ws, "state").await;
    assert_eq!(s["document"]["edits"][0]["name"], "move");
    assert_eq!(s["dirty"], true);
    assert_eq!(s["can_undo"], true);
    // The preview restarts: a frame of the state's revision comes, with a newer generation.
    let revision = s["revision"].as_u64().unwrap();
    let g = loop {
        let (g, r, ..) = next_frame_rev(&mut ws).await;
        if r >= revision {
            break g;
        }
    };
    assert!(g > g0);
    // A parameter change by JSON path, a bad filter refused with the loader's message.
    send(&mut ws, json!({"type": "op", "op": {"kind": "set", "path": "edits[0].transform.translate", "value": [0.2, 0, 0]}})).await;
    let s = next_of(&mut ws, "state").await;
    assert_eq!(
        s["document"]["edits"][0]["transform"]["translate"],
        json!([0.2, 0, 0])
    );
    send(&mut ws, json!({"type": "op", "op": {"kind": "set", "path": "edits[0].filter", "value": "L D_flor@Q"}})).await;
    let err = next_of(&mut ws, "error").await;
    assert!(err["message"].as_str().unwrap().contains("flor"), "{err}");
    assert_eq!(err["request"], "op");
    assert_eq!(e.document()["edits"][0]["filter"], "L D_floor@Q");
    // Keyframes, undo and redo.
    send(&mut ws, json!({"type": "op", "op": {"kind": "set_key", "path": "edits[0].transform.translate", "t": 2, "value": [0.5, 0, 0]}})).await;
    let s = next_of(&mut ws, "state").await;
    assert_eq!(
        s["document"]["edits"][0]["transform"]["translate"]["keys"]
            .as_array()
            .unwrap()
            .len(),
        2
    );
    send(&mut ws, json!({"type": "undo"})).await;
    let s = next_of(&mut ws, "state").await;
    assert_eq!(
        s["document"]["edits"][0]["transform"]["translate"],
        json!([0.2, 0, 0])
    );
    send(&mut ws, json!({"type": "redo"})).await;
    let s = next_of(&mut ws, "state").await;
    assert!(s["document"]["edits"][0]["transform"]["translate"]["keys"].is_array());
    // Move and remove.
    let colour =
        json!({"type": "color", "name": "warm", "filter": "L D_floor E", "scale": [1.2, 1, 0.8]});
    send(
        &mut ws,
        json!({"type": "op", "op": {"kind": "insert_edit", "edit": colour}}),
    )
    .await;
    next_of(&mut ws, "state").await;
    send(
        &mut ws,
        json!({"type": "op", "op": {"kind": "move_edit", "from": 1, "to": 0}}),
    )
    .await;
    assert_eq!(
        next_of(&mut ws, "state").await["document"]["edits"][0]["name"],
        "warm"
    );
    send(
        &mut ws,
        json!({"type": "op", "op": {"kind": "remove_edit", "index": 0}}),
    )
    .await;
    assert_eq!(
        next_of(&mut ws, "state").await["document"]["edits"]
            .as_array()
            .unwrap()
            .len(),
        1
    );
    // Time, settings.
    send(&mut ws, json!({"type": "time", "t": 1.0})).await;
    assert_eq!(next_of(&mut ws, "state").await["time"], 1.0);
    send(
        &mut ws,
        json!({"type": "settings", "exposure": 1.0, "tonemap": "filmic", "scale": 2}),
    )
    .await;
    let s = next_of(&mut ws, "state").await;
    assert_eq!(s["settings"]["scale"], 2);
    let (_, _, w, _, _) = loop {
        let f = next_frame(&mut ws).await;
        if f.2 == 24 {
            break f;
        }
    };
    assert_eq!(w, 24);
    // Save writes exactly the document; revert reloads it.
    send(&mut ws, json!({"type": "save"})).await;
    let saved = next_of(&mut ws, "saved").await;
    let on_disk: Value =
        serde_json::from_str(&std::fs::read_to_string(saved["path"].as_str().unwrap()).unwrap())
            .unwrap();
    assert_eq!(on_disk, e.document());
    assert!(!e.dirty());
    send(
        &mut ws,
        json!({"type": "op", "op": {"kind": "remove_edit", "index": 0}}),
    )
    .await;
    next_of(&mut ws, "state").await;
    assert!(e.dirty());
    send(&mut ws, json!({"type": "revert"})).await;
    let s = next_of(&mut ws, "state").await;
    assert_eq!(s["document"], on_disk);
    e.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pick_and_select_answer_from_the_scene_and_the_records() {
    let e = editor("select", Estimator::Sppm).await;
    let mut ws = connect(&e).await;
    // The pixel below the image centre sees the floor.
    send(
        &mut ws,
        json!({"type": "pick", "x": 24, "y": 34, "w": 48, "h": 36}),
    )
    .await;
    let p = next_of(&mut ws, "picked").await;
    assert_eq!(p["object"], "floor", "{p}");
    let point = p["point"].clone();
    assert!((point[1].as_f64().unwrap() + 1.0).abs() < 1e-3, "{point}");
    // After an SPPM iteration the records answer a selection around that point.
    next_frame(&mut ws).await;
    send(&mut ws, json!({"type": "select", "region": {"type": "sphere", "center": point, "radius": 0.3}, "side": "light", "top": 5})).await;
    let r = next_of(&mut ws, "ranking").await;
    let entries = r["entries"].as_array().unwrap();
    assert!(!entries.is_empty(), "{r}");
    assert!(
        entries[0]["expression"].as_str().unwrap().contains("floor"),
        "{r}"
    );
    send(&mut ws, json!({"type": "select", "region": {"type": "sphere", "center": point, "radius": 0.3}, "side": "eye"})).await;
    assert!(
        !next_of(&mut ws, "ranking").await["entries"]
            .as_array()
            .unwrap()
            .is_empty()
    );
    send(
        &mut ws,
        json!({"type": "pick", "x": 24, "y": 1000, "w": 48, "h": 36}),
    )
    .await;
    // Off the image: the camera ray still exists; far below the box it leaves the scene or
    // hits nothing useful — either way a well-formed answer.
    assert!(next_of(&mut ws, "picked").await.get("point").is_some());
    e.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_messages_get_errors_and_change_nothing() {
    let e = editor("bad", Estimator::Path).await;
    let mut ws = connect(&e).await;
    let before = e.document();
    for (msg, expect) in [
        ("{not json", "not valid JSON"),
        ("[1, 2]", "JSON object"),
        (r#"{"no": "type"}"#, "'type'"),
        (r#"{"type": "teleport"}"#, "unknown message type"),
        (r#"{"type": "op"}"#, "missing 'op'"),
        (
            r#"{"type": "op", "op": {"kind": "explode"}}"#,
            "unknown operation",
        ),
        (
            r#"{"type": "op", "op": {"kind": "remove_edit", "index": 9}}"#,
            "no edit 9",
        ),
        (
            r#"{"type": "op", "op": {"kind": "set", "path": "edits[0]..x", "value": 1}}"#,
            "edits",
        ),
        (r#"{"type": "settings", "scale": 3}"#, "'scale'"),
        (r#"{"type": "time", "t": "soon"}"#, "finite number"),
        (r#"{"type": "pick", "x": 1}"#, "pick"),
        (
            r#"{"type": "select", "region": {"type": "cone"}}"#,
            "region",
        ),
        (r#"{"type": "undo"}"#, "nothing to undo"),
    ] {
        ws.send(Message::Text(msg.into())).await.unwrap();
        let err = next_of(&mut ws, "error").await;
        assert!(
            err["message"].as_str().unwrap().contains(expect),
            "{msg}: {err}"
        );
    }
    ws.send(Message::Binary(vec![1, 2, 3].into()))
        .await
        .unwrap();
    next_of(&mut ws, "error").await;
    assert_eq!(e.document(), before);
    // An oversized message closes that connection only; the server goes on.
    let huge = format!(r#"{{"type": "hello", "pad": "{}"}}"#, "x".repeat(2 << 20));
    let _ = ws.send(Message::Text(huge.into())).await;
    let closed = tokio::time::timeout(Duration::from_secs(10), async {
        loop {
            match ws.next().await {
                None | Some(Err(_)) | Some(Ok(Message::Close(_))) => return true,
                _ => continue,
            }
        }
    })
    .await
    .unwrap_or(false);
    assert!(closed, "the oversized message's connection was not closed");
    let mut again = connect(&e).await;
    send(&mut again, json!({"type": "hello"})).await;
    next_of(&mut again, "state").await;
    e.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_embedded_assets_are_served() {
    let e = editor("http", Estimator::Path).await;
    let (status, body) = http(e.addr, "/").await;
    assert_eq!(status, 200);
    assert_eq!(body, pathspace_editor::assets::get("index.html").unwrap().0);
    for name in pathspace_editor::assets::names() {
        assert_eq!(
            http(e.addr, &format!("/assets/{name}")).await.0,
            200,
            "{name}"
        );
    }
    for path in [
        "/assets/../Cargo.toml",
        "/assets/..%2f..%2fCargo.toml",
        "/assets/%2e%2e/src/lib.rs",
        "/../../etc/passwd",
        "/Cargo.toml",
        "/assets/",
        "/assets/app.js/../../Cargo.toml",
    ] {
        let (status, body) = http(e.addr, path).await;
        assert_ne!(status, 200, "{path} served");
        assert!(
            !String::from_utf8_lossy(&body).contains("[package]"),
            "{path}"
        );
    }
    e.stop().await;
}

/// 100 clients connect and disconnect in a loop while one client applies edits; nothing is
/// lost: the final document holds every edit, in order.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn many_clients_come_and_go_while_edits_are_applied() {
    let e = editor("clients", Estimator::Path).await;
    let addr = e.addr;
    let churn = tokio::spawn(async move {
        for k in 0..100 {
            let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws"))
                .await
                .unwrap();
            ws.send(Message::Text(json!({"type": "hello"}).to_string().into()))
                .await
                .unwrap();
            if k % 3 == 0 {
                next_of(&mut ws, "state").await;
            }
            let _ = ws.close(None).await;
        }
    });
    let mut ws = connect(&e).await;
    for k in 0..20 {
        let edit = json!({"type": "color", "name": format!("c{k}"), "filter": "L D_floor E", "scale": 1.0 + k as f64 / 100.0});
        send(
            &mut ws,
            json!({"type": "op", "op": {"kind": "insert_edit", "edit": edit}}),
        )
        .await;
        next_of(&mut ws, "state").await;
    }
    churn.await.unwrap();
    let names: Vec<String> = e.document()["edits"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["name"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(names, (0..20).map(|k| format!("c{k}")).collect::<Vec<_>>());
    e.stop().await;
}

/// An edit changes the preview: a retarget moving the spot's pool of light on the caustic box
/// darkens the pool's centre in the frames of the new revision.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_retarget_changes_the_preview() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/caustic-box.xml");
    let scene = Arc::new(RenderScene::new(
        pathspace_scene::io::load_mitsuba(&path, &[]).unwrap(),
    ));
    let e = Editor::start(EditorConfig {
        scene,
        poser: None,
        size: (128, 96),
        edits: temp("pool"),
        addr: "127.0.0.1:0".parse().unwrap(),
        preview: Preview {
            estimator: Estimator::Sppm,
            exposure: 0.0,
            tonemap: Tonemap::Srgb,
            scale: 1,
            seed: 7,
            iterations: 0,
        },
    })
    .await
    .unwrap();
    let mut ws = connect(&e).await;
    // The pool's centre, (0, 0, 0.7), as the preview sees it.
    send(
        &mut ws,
        json!({"type": "pick", "x": 64, "y": 66, "w": 128, "h": 96}),
    )
    .await;
    let p = next_of(&mut ws, "picked").await;
    assert_eq!(p["object"], "floor");
    let mean = |px: &[u8]| -> f64 {
        let mut s = 0.0;
        for y in 62..70 {
            for x in 58..70 {
                s += px[(y * 128 + x) * 4 + 1] as f64;
            }
        }
        s / 96.0
    };
    let before = mean(&frame_at(&mut ws, 0, 6).await);
    send(&mut ws, json!({"type": "op", "op": {"kind": "set_region", "name": "P", "region": {"type": "sphere", "center": p["point"], "radius": 0.25}}})).await;
    next_of(&mut ws, "state").await;
    let edit = json!({"type": "retarget", "filter": "L_key_spot X_floor@P", "region": "P", "transform": {"translate": [0.6, 0, 0]}});
    send(
        &mut ws,
        json!({"type": "op", "op": {"kind": "insert_edit", "edit": edit}}),
    )
    .await;
    let s = next_of(&mut ws, "state").await;
    let after = mean(&frame_at(&mut ws, s["revision"].as_u64().unwrap(), 6).await);
    assert!(
        after < 0.8 * before,
        "the pool did not move: {before} → {after}"
    );
    e.stop().await;
}

/// The next highlight overlay (binary format 2): (width, height, RGBA8).
async fn next_overlay(ws: &mut Ws) -> (u32, u32, Vec<u8>) {
    tokio::time::timeout(Duration::from_secs(20), async {
        loop {
            if let Message::Binary(b) = ws.next().await.unwrap().unwrap() {
                let u32_at = |i: usize| u32::from_le_bytes(b[i..i + 4].try_into().unwrap());
                if u32_at(28) == 2 {
                    return (u32_at(20), u32_at(24), b[32..].to_vec());
                }
            }
        }
    })
    .await
    .expect("an overlay")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn limits_drags_objects_highlights_handles_and_cached_times() {
    let e = editor("extras", Estimator::Sppm).await;
    let mut ws = connect(&e).await;
    send(&mut ws, json!({"type": "hello"})).await;
    next_of(&mut ws, "state").await;

    // An iteration limit: the preview stops there.
    send(&mut ws, json!({"type": "settings", "iterations": 10})).await;
    let rev = next_of(&mut ws, "state").await["revision"]
        .as_u64()
        .unwrap();
    frame_at(&mut ws, rev, 10).await;
    // A while later, a re-tone (no restart) shows the same iteration count.
    tokio::time::sleep(Duration::from_millis(300)).await;
    // (Frames may come before the state message: wait for frames alone.)
    send(&mut ws, json!({"type": "settings", "exposure": 1.0})).await;
    let (_, r, it, ..) = next_frame_rev(&mut ws).await;
    assert_eq!((r, it), (rev + 1, 10), "resting at the limit");
    send(&mut ws, json!({"type": "settings", "iterations": 5000})).await;
    assert!(
        next_of(&mut ws, "error").await["message"]
            .as_str()
            .unwrap()
            .contains("iterations")
    );

    // Coming back to a time already rendered shows its image at once: the first frame of
    // the new revision has the iterations the state had when it was left.
    send(&mut ws, json!({"type": "time", "t": 1.0})).await;
    let rev = next_of(&mut ws, "state").await["revision"]
        .as_u64()
        .unwrap();
    frame_at(&mut ws, rev, 1).await;
    // (The cached frame may come before the state message: wait for frames alone.)
    send(&mut ws, json!({"type": "time", "t": 0.0})).await;
    let rev = rev + 1;
    let first = loop {
        let (_, r, it, ..) = next_frame_rev(&mut ws).await;
        if r >= rev {
            break it;
        }
    };
    assert_eq!(first, 10, "the cached image of t = 0 comes first");

    // Ops with one merge key make one undo step.
    let color = json!({"name": "c", "type": "color", "filter": "L D E", "scale": [2, 1, 1]});
    send(
        &mut ws,
        json!({"type": "op", "op": {"kind": "insert_edit", "edit": color}}),
    )
    .await;
    next_of(&mut ws, "state").await;
    for v in [3, 4, 5] {
        send(&mut ws, json!({"type": "op", "merge": "drag 1", "op": {"kind": "set", "path": "edits[0].scale", "value": [v, 1, 1]}})).await;
        next_of(&mut ws, "state").await;
    }
    send(&mut ws, json!({"type": "undo"})).await;
    // (The time change's state may still be queued: skip states until the undo's.)
    let st = loop {
        let st = next_of(&mut ws, "state").await;
        if st["revision"].as_u64() >= Some(rev + 5) {
            break st;
        }
    };
    assert_eq!(
        st["document"]["edits"][0]["scale"],
        json!([2, 1, 1]),
        "{st}"
    );
    send(
        &mut ws,
        json!({"type": "op", "merge": 3, "op": {"kind": "remove_edit", "index": 0}}),
    )
    .await;
    assert!(
        next_of(&mut ws, "error").await["message"]
            .as_str()
            .unwrap()
            .contains("merge")
    );

    // A retarget's handles: its anchor (the region's centre) and target (moved by translate).
    send(&mut ws, json!({"type": "op", "op": {"kind": "set_region", "name": "P", "region": {"type": "sphere", "center": [0, -1, 0], "radius": 0.4}}})).await;
    next_of(&mut ws, "state").await;
    let retarget = json!({"type": "retarget", "filter": "L D@P", "region": "P", "transform": {"translate": [0.25, 0, 0]}});
    send(
        &mut ws,
        json!({"type": "op", "op": {"kind": "insert_edit", "index": 1, "edit": retarget}}),
    )
    .await;
    let st = next_of(&mut ws, "state").await;
    let h = &st["handles"][0];
    assert_eq!(h["edit"], 1, "{st}");
    assert_eq!(h["anchor"]["world"], json!([0.0, -1.0, 0.0]));
    assert_eq!(h["target"]["world"], json!([0.25, -1.0, 0.0]));
    let (u, v) = (
        h["target"]["image"][0].as_f64().unwrap(),
        h["target"]["image"][1].as_f64().unwrap(),
    );
    assert!(
        (0.5..1.0).contains(&u) && (0.5..1.0).contains(&v),
        "right of centre, below: {h}"
    );

    // Objects in order rank without a region; a highlight answers with an overlay.
    send(
        &mut ws,
        json!({"type": "select", "objects": ["light", "floor"], "side": "light", "top": 3}),
    )
    .await;
    let r = next_of(&mut ws, "ranking").await;
    let first = r["entries"][0]["expression"].as_str().unwrap().to_string();
    assert!(first.contains("light") && first.contains("floor"), "{r}");
    send(&mut ws, json!({"type": "highlight", "index": 0})).await;
    let (w, hgt, rgba) = next_overlay(&mut ws).await;
    assert_eq!((w, hgt), (48, 36));
    let lit = rgba.chunks(4).filter(|p| p[3] > 0).count();
    assert!(lit > 20, "the floor lit by the light shows: {lit} pixels");
    // The ranking's bundled paths: curves from the light to the floor.
    send(
        &mut ws,
        json!({"type": "bundles", "count": 50, "contraction": 0.5}),
    )
    .await;
    let b = next_of(&mut ws, "bundles").await;
    let curves = b["curves"].as_array().unwrap();
    assert!(!curves.is_empty() && curves.len() <= 50, "{b}");
    for c in curves {
        assert!(c["points"].as_array().unwrap().len() >= 2, "{c}");
        assert!(c["class"].as_u64().unwrap() < 3, "{c}");
    }
    send(&mut ws, json!({"type": "bundles", "count": 0})).await;
    assert!(
        next_of(&mut ws, "error").await["message"]
            .as_str()
            .unwrap()
            .contains("count")
    );
    send(&mut ws, json!({"type": "highlight", "index": 99})).await;
    assert!(
        next_of(&mut ws, "error").await["message"]
            .as_str()
            .unwrap()
            .contains("no entry")
    );
    send(
        &mut ws,
        json!({"type": "select", "objects": ["no_such"], "side": "light"}),
    )
    .await;
    assert!(
        next_of(&mut ws, "error").await["message"]
            .as_str()
            .unwrap()
            .contains("no object")
    );
    e.stop().await;
}

/// The next scene-mesh frame (binary format 3): (revision, body after the header), and how
/// long it took to arrive.
async fn next_meshes(ws: &mut Ws) -> (u64, Vec<u8>, Duration) {
    let start = std::time::Instant::now();
    tokio::time::timeout(Duration::from_secs(60), async {
        loop {
            if let Message::Binary(b) = ws.next().await.unwrap().unwrap() {
                let u32_at = |i: usize| u32::from_le_bytes(b[i..i + 4].try_into().unwrap());
                if u32_at(28) != 3 {
                    continue;
                }
                assert_eq!((u32_at(16), u32_at(20), u32_at(24)), (0, 0, 0));
                let revision = u64::from_le_bytes(b[8..16].try_into().unwrap());
                return (revision, b[32..].to_vec(), start.elapsed());
            }
        }
    })
    .await
    .expect("a mesh frame")
}

/// One decoded shape of a mesh frame.
struct MeshShape {
    object: u32,
    kind: u32,
    flags: u32,
    positions: Vec<f32>,
    normals: Option<Vec<f32>>,
    indices: Vec<u32>,
}

/// Decode a mesh frame's body (docs/editor-protocol.md "Scene meshes"), checking that it is
/// consumed exactly and that every index names a vertex.
fn decode_meshes(body: &[u8]) -> Vec<MeshShape> {
    let mut at = 0;
    let mut u32s = |n: usize| -> Vec<u32> {
        let v = body[at..at + 4 * n]
            .chunks(4)
            .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        at += 4 * n;
        v
    };
    let count = u32s(1)[0];
    let mut shapes = vec![];
    for _ in 0..count {
        let h = u32s(5);
        let (v, t) = (h[3] as usize, h[4] as usize);
        let f32s = |w: Vec<u32>| w.into_iter().map(f32::from_bits).collect::<Vec<_>>();
        let positions = f32s(u32s(3 * v));
        let normals = (h[2] & 1 != 0).then(|| f32s(u32s(3 * v)));
        let indices = u32s(3 * t);
        assert!(
            indices.iter().all(|&i| (i as usize) < v),
            "indices in range"
        );
        shapes.push(MeshShape {
            object: h[0],
            kind: h[1],
            flags: h[2],
            positions,
            normals,
            indices,
        });
    }
    assert_eq!(at, body.len(), "the body is consumed exactly");
    shapes
}

/// `meshes` answers with the scene's shapes as triangles: on the caustic box, one entry per
/// shape, meshes with exactly their triangles, the glass sphere tessellated on its surface;
/// the state carries the render camera and a proxy's handle its matrix and object.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn meshes_and_the_camera_for_the_3d_view() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/caustic-box.xml");
    let scene = Arc::new(RenderScene::new(
        pathspace_scene::io::load_mitsuba(&path, &[]).unwrap(),
    ));
    let e = Editor::start(EditorConfig {
        scene: scene.clone(),
        poser: None,
        size: (64, 48),
        edits: temp("meshes"),
        addr: "127.0.0.1:0".parse().unwrap(),
        preview: Preview {
            estimator: Estimator::Path,
            exposure: 0.0,
            tonemap: Tonemap::Srgb,
            scale: 1,
            seed: 7,
            iterations: 1,
        },
    })
    .await
    .unwrap();
    let mut ws = connect(&e).await;
    send(&mut ws, json!({"type": "meshes"})).await;
    let (_, body, _) = next_meshes(&mut ws).await;
    let shapes = decode_meshes(&body);
    assert_eq!(shapes.len(), scene.scene.shapes.len());
    for (s, inst) in shapes.iter().zip(&scene.scene.shapes) {
        assert_eq!(s.object, inst.object.0);
        assert_eq!(s.flags & 2 != 0, inst.emission.is_some());
        match &inst.shape {
            pathspace_scene::Shape::Mesh(m) => {
                assert_eq!(s.kind, 0);
                assert_eq!(s.indices.len(), 3 * m.triangle_count());
                assert_eq!(s.positions.len(), 3 * m.positions.len());
                assert_eq!(s.normals.is_some(), m.normals.is_some());
            }
            pathspace_scene::Shape::Sphere { center, radius, .. } => {
                assert_eq!(s.kind, 1);
                assert!(s.indices.len() >= 3 * 500, "a smooth sphere");
                assert!(s.normals.is_some());
                for p in s.positions.chunks(3) {
                    let d = pathspace_math::Vec3::from_slice(p).distance(*center);
                    assert!((d - radius).abs() < 1e-4, "on the sphere: {d}");
                }
            }
            pathspace_scene::Shape::Disk { .. } => assert_eq!(s.kind, 2),
        }
    }
    let bunny = scene.scene.find_object("glass_bunny").unwrap().0;
    assert!(shapes.iter().any(|s| s.object == bunny && s.kind == 0));
    assert!(shapes.iter().any(|s| s.kind == 1));

    // The render camera: the file's lookat, fov 50 along x at 4:3.
    send(&mut ws, json!({"type": "hello"})).await;
    let state = next_of(&mut ws, "state").await;
    let cam = &state["scene"]["camera"];
    let v = |k: &str| -> Vec<f64> {
        cam[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-4);
    assert!(close(&v("position"), &[0.6, 1.7, 5.6]), "{cam}");
    let f = v("forward");
    let want = [-0.7, -1.0, -5.6f64];
    let n = want.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(close(&f, &want.map(|x| x / n)), "{cam}");
    assert!(v("up")[1] > 0.9, "{cam}");
    let fov_y = cam["fov_y"].as_f64().unwrap();
    let expect = 2.0 * ((25f64).to_radians().tan() * 0.75).atan().to_degrees();
    assert!((fov_y - expect).abs() < 1e-3, "{fov_y} vs {expect}");
    assert!((cam["aspect"].as_f64().unwrap() - 64.0 / 48.0).abs() < 1e-6);

    // A proxy's handle: its kind, object and matrix (here a translation by (0.5, 0, 0)).
    let proxy = json!({"type": "proxy", "filter": "L X_glass_bunny E", "object": "glass_bunny", "transform": {"translate": [0.5, 0, 0]}});
    send(
        &mut ws,
        json!({"type": "op", "op": {"kind": "insert_edit", "edit": proxy}}),
    )
    .await;
    let state = next_of(&mut ws, "state").await;
    let h = &state["handles"][0];
    assert_eq!(h["kind"], "proxy", "{h}");
    assert_eq!(h["object"], bunny);
    let m: Vec<f64> = h["matrix"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(close(&m[12..16], &[0.5, 0.0, 0.0, 1.0]), "{h}");
    e.stop().await;
}

/// The Buddha (100k triangles): its mesh frame's size and time to arrive, for the closing
/// note (`cargo test --release -p pathspace-editor buddha -- --nocapture`). Skipped when the
/// shared mesh (/work/shared/assets/meshes/happy-buddha-100k.obj, or PATHSPACE_BUDDHA) is not
/// there.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn buddha_mesh_upload_size_and_time() {
    let obj = std::env::var("PATHSPACE_BUDDHA")
        .unwrap_or_else(|_| "/work/shared/assets/meshes/happy-buddha-100k.obj".into());
    if !Path::new(&obj).exists() {
        eprintln!("skipped: no {obj}");
        return;
    }
    let xml = temp("buddha").with_file_name("buddha.xml");
    std::fs::write(
        &xml,
        format!(
            r#"<scene version="3.0.0">
    <sensor type="perspective"><float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 0.2, 1" target="0, 0.1, 0" up="0, 1, 0"/></transform>
    </sensor>
    <bsdf type="diffuse" id="white"/>
    <shape type="obj" id="buddha"><string name="filename" value="{obj}"/><ref id="white"/></shape>
    <emitter type="point"><point name="position" x="0" y="1" z="1"/><rgb name="intensity" value="1"/></emitter>
</scene>"#
        ),
    )
    .unwrap();
    let scene = Arc::new(RenderScene::new(
        pathspace_scene::io::load_mitsuba(&xml, &[]).unwrap(),
    ));
    let triangles: usize = scene
        .scene
        .shapes
        .iter()
        .map(|s| match &s.shape {
            pathspace_scene::Shape::Mesh(m) => m.triangle_count(),
            _ => 0,
        })
        .sum();
    let e = Editor::start(EditorConfig {
        scene,
        poser: None,
        size: (64, 48),
        edits: xml.with_file_name("buddha.edits.json"),
        addr: "127.0.0.1:0".parse().unwrap(),
        preview: Preview {
            estimator: Estimator::Path,
            exposure: 0.0,
            tonemap: Tonemap::Srgb,
            scale: 1,
            seed: 7,
            iterations: 1,
        },
    })
    .await
    .unwrap();
    let mut ws = connect(&e).await;
    // Let the single preview iteration finish first, so the timing is the upload's.
    next_frame(&mut ws).await;
    send(&mut ws, json!({"type": "meshes"})).await;
    let (_, body, took) = next_meshes(&mut ws).await;
    let shapes = decode_meshes(&body);
    let sent: usize = shapes.iter().map(|s| s.indices.len() / 3).sum();
    assert_eq!(sent, triangles);
    eprintln!(
        "buddha: {triangles} triangles, {} vertices, normals {}: {} bytes ({:.2} MiB) in {:.1} ms (request to decoded frame, 127.0.0.1)",
        shapes.iter().map(|s| s.positions.len() / 3).sum::<usize>(),
        shapes.iter().all(|s| s.normals.is_some()),
        body.len() + 32,
        (body.len() + 32) as f64 / (1 << 20) as f64,
        took.as_secs_f64() * 1e3
    );
    e.stop().await;
}

/// The revision and size of the first frame of `revision` or later.
async fn size_of(ws: &mut Ws, revision: u64) -> (u64, u32, u32) {
    loop {
        let (_, r, _, w, h, _) = next_frame_rev(ws).await;
        if r >= revision {
            return (r, w, h);
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_drag_renders_at_half_resolution_until_it_settles() {
    let e = editor("drag-scale", Estimator::Sppm).await;
    let mut ws = connect(&e).await;
    send(&mut ws, json!({"type": "hello"})).await;
    next_of(&mut ws, "state").await;
    let color = json!({"name": "c", "type": "color", "filter": "L D E", "scale": [2, 1, 1]});
    send(
        &mut ws,
        json!({"type": "op", "op": {"kind": "insert_edit", "edit": color}}),
    )
    .await;
    let rev = next_of(&mut ws, "state").await["revision"]
        .as_u64()
        .unwrap();
    assert_eq!(size_of(&mut ws, rev).await, (rev, 48, 36), "not a drag");

    // One step of a drag: its frames are half the size in each dimension...
    send(&mut ws, json!({"type": "op", "merge": "drag", "op": {"kind": "set", "path": "edits[0].scale", "value": [3, 1, 1]}})).await;
    let (r, w, h) = size_of(&mut ws, rev + 1).await;
    assert_eq!((r, w, h), (rev + 1, 24, 18), "a drag step");
    // ...the statistics say so...
    let interactive = loop {
        let st = next_of(&mut ws, "stats").await;
        if st["revision"].as_u64() == Some(rev + 1) {
            break st["interactive"].clone();
        }
    };
    assert_eq!(interactive, json!(true));
    // ...and once the drag has settled, the same revision comes back at full size.
    let settled = loop {
        let (_, r, _, w, h, _) = next_frame_rev(&mut ws).await;
        assert_eq!(r, rev + 1, "no other change was made");
        if (w, h) != (24, 18) {
            break (w, h);
        }
    };
    assert_eq!(settled, (48, 36));

    // Scrubbing the timeline is interactive too; a plain time change is not.
    send(
        &mut ws,
        json!({"type": "time", "t": 0.5, "interactive": true}),
    )
    .await;
    assert_eq!(size_of(&mut ws, rev + 2).await, (rev + 2, 24, 18));
    send(&mut ws, json!({"type": "time", "t": 0.6})).await;
    assert_eq!(size_of(&mut ws, rev + 3).await, (rev + 3, 48, 36));
    send(&mut ws, json!({"type": "time", "t": 0.7, "interactive": 1})).await;
    assert!(
        next_of(&mut ws, "error").await["message"]
            .as_str()
            .unwrap()
            .contains("interactive")
    );
}

/// An editor for the gallery's animated mug (fig. 9) with its edit document, from the scene
/// posed at `start` seconds; with `animated`, the timeline poses the scene.
async fn mug_editor(name: &str, start: f32, animated: bool) -> Editor {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/gallery/mug.gltf");
    let loaded = Arc::new(
        pathspace_scene::io::load_scene(&path, &[], &Default::default()).expect("the mug loads"),
    );
    let edits = temp(name);
    std::fs::copy(path.with_file_name("mug.edits.json"), &edits).unwrap();
    let poser: pathspace_editor::Poser = Arc::new(move |t| {
        let scene = loaded.scene_at(t).map_err(|e| e.to_string())?;
        Ok(Arc::new(RenderScene::new(scene)))
    });
    Editor::start(EditorConfig {
        scene: poser(start).unwrap(),
        poser: animated.then_some(poser),
        size: (64, 48),
        edits,
        addr: "127.0.0.1:0".parse().unwrap(),
        preview: Preview {
            estimator: Estimator::Sppm,
            exposure: 0.0,
            tonemap: Tonemap::Srgb,
            scale: 1,
            seed: 3,
            iterations: 2,
        },
    })
    .await
    .unwrap()
}

/// The frame of 2 iterations after a move of the timeline to `t`, and the state it sent.
async fn frame_after_time(ws: &mut Ws, t: f32) -> (Value, Vec<u8>) {
    send(ws, json!({"type": "time", "t": t})).await;
    let state = loop {
        let s = next_of(ws, "state").await;
        if s["time"] == json!(t) {
            break s;
        }
    };
    let revision = state["revision"].as_u64().unwrap();
    (state.clone(), frame_at(ws, revision, 2).await)
}

/// With an animated glTF scene the timeline moves the scene, not only the edits' keys: at
/// 1.8 s (the mug shattered) the preview is, bit for bit, the preview of an editor started
/// with the scene posed at 1.8 s, and the 3D view's meshes of the mug's flying pieces moved,
/// nothing else; back at 0 it is the first preview again.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_timeline_poses_an_animated_scene() {
    let e = mug_editor("anim", 0.0, true).await;
    let mut ws = connect(&e).await;
    send(&mut ws, json!({"type": "hello"})).await;
    assert_eq!(next_of(&mut ws, "state").await["scene"]["pose"], 0);
    let (_, first) = frame_after_time(&mut ws, 0.0).await;
    send(&mut ws, json!({"type": "meshes"})).await;
    let before = decode_meshes(&next_meshes(&mut ws).await.1);
    let (state, shattered) = frame_after_time(&mut ws, 1.8).await;
    assert_eq!(
        state["scene"]["pose"], 2,
        "each time message poses the scene"
    );
    send(&mut ws, json!({"type": "meshes"})).await;
    let after = decode_meshes(&next_meshes(&mut ws).await.1);
    let objects = &state["scene"]["objects"];
    let name = |id: u32| objects[id as usize]["name"].as_str().unwrap().to_string();
    assert_eq!(before.len(), after.len());
    let moved: Vec<String> = before
        .iter()
        .zip(&after)
        .filter(|(b, a)| b.positions != a.positions)
        .map(|(b, _)| name(b.object))
        .collect();
    assert!(
        moved.len() == 5 && moved.iter().all(|n| n.starts_with("mug_")),
        "the mug's four shards and handle fly (its bottom stays), nothing else: {moved:?}"
    );
    let fixed = mug_editor("anim-fixed", 1.8, false).await;
    let mut ws2 = connect(&fixed).await;
    let (_, posed) = frame_after_time(&mut ws2, 1.8).await;
    assert!(shattered == posed, "scrubbed to 1.8 s ≠ posed at 1.8 s");
    assert!(shattered != first, "the shatter changed nothing");
    let (_, back) = frame_after_time(&mut ws, 0.0).await;
    assert!(back == first, "back at 0 s ≠ the first preview");
    fixed.stop().await;
    e.stop().await;
}
