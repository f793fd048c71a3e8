//! Editor latency: time from a parameter change message to the first frame of the new revision,
//! and sustained frames per second, on the caustic box at 256×192 (issue 13's benchmark; prints,
//! asserts nothing). `cargo run --release -p pathspace-editor --example latency`.

use futures_util::{SinkExt, StreamExt};
use pathspace_editor::{Editor, EditorConfig, Preview, Tonemap};
use pathspace_render::{Estimator, RenderScene};
use serde_json::json;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::Message;

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/caustic-box.xml");
    let scene = Arc::new(RenderScene::new(
        pathspace_scene::io::load_mitsuba(&path, &[]).unwrap(),
    ));
    let edits = std::env::temp_dir().join(format!(
        "pathspace-latency-{}.edits.json",
        std::process::id()
    ));
    let _ = std::fs::remove_file(&edits);
    let e = Editor::start(EditorConfig {
        scene,
        poser: None,
        size: (256, 192),
        edits: edits.clone(),
        addr: "127.0.0.1:0".parse().unwrap(),
        preview: Preview {
            estimator: Estimator::Sppm,
            exposure: 0.0,
            tonemap: Tonemap::Srgb,
            scale: 1,
            seed: 1,
            iterations: 0,
        },
    })
    .await
    .unwrap();
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{}/ws", e.addr))
        .await
        .unwrap();
    let send = |v: serde_json::Value| Message::Text(v.to_string().into());
    let region = json!({"type": "sphere", "center": [0, 0, 0.7], "radius": 0.25});
    ws.send(send(
        json!({"type": "op", "op": {"kind": "set_region", "name": "P", "region": region}}),
    ))
    .await
    .unwrap();
    let edit = json!({"type": "retarget", "filter": "L_key_spot X_floor@P", "region": "P", "transform": {"translate": [0, 0, 0]}});
    ws.send(send(
        json!({"type": "op", "op": {"kind": "insert_edit", "edit": edit}}),
    ))
    .await
    .unwrap();
    // Sustained frames per second over 3 s.
    let t0 = Instant::now();
    let mut frames = 0;
    while t0.elapsed() < Duration::from_secs(3) {
        if let Some(Ok(Message::Binary(_))) = ws.next().await {
            frames += 1;
        }
    }
    println!(
        "sustained: {:.1} frames/s",
        frames as f64 / t0.elapsed().as_secs_f64()
    );
    // Latency of 20 parameter changes.
    let mut revision = 0u64;
    let mut times = vec![];
    for k in 1..=20 {
        let t = Instant::now();
        ws.send(send(json!({"type": "op", "op": {"kind": "set", "path": "edits[0].transform.translate", "value": [0.02 * k as f64, 0, 0]}}))).await.unwrap();
        loop {
            match ws.next().await.unwrap().unwrap() {
                Message::Text(txt) => {
                    let v: serde_json::Value = serde_json::from_str(&txt).unwrap();
                    if v["type"] == "state" {
                        revision = v["revision"].as_u64().unwrap();
                    }
                }
                Message::Binary(b) => {
                    let r = u64::from_le_bytes(b[8..16].try_into().unwrap());
                    if revision > 0 && r >= revision {
                        times.push(t.elapsed().as_secs_f64() * 1e3);
                        revision = 0;
                        break;
                    }
                }
                _ => {}
            }
        }
        tokio::time::sleep(Duration::from_millis(300)).await;
    }
    times.sort_by(f64::total_cmp);
    println!(
        "change → first frame of the new revision: median {:.0} ms, min {:.0} ms, max {:.0} ms (20 changes)",
        times[times.len() / 2],
        times[0],
        times[times.len() - 1]
    );
    e.stop().await;
    let _ = std::fs::remove_file(&edits);
}
