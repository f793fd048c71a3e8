//! `pathspace edit`: the interactive editor, served on 127.0.0.1 (see docs/editor-protocol.md).

use anyhow::{Context, Result};
use clap::Args;
use pathspace_editor::{Editor, EditorConfig, Poser, Preview, Tonemap};
use pathspace_render::{Estimator, RenderScene};
use std::path::PathBuf;
use std::sync::Arc;

/// Arguments of `pathspace edit`.
#[derive(Args, Debug)]
pub struct EditArgs {
    /// Scene, size, seed, threads, parameters.
    #[command(flatten)]
    pub view: crate::view::ViewArgs,
    /// The edit document (created when missing; default: SCENE's name with `.edits.json`).
    #[arg(long)]
    pub edits: Option<PathBuf>,
    /// Port on 127.0.0.1 (0: any free port).
    #[arg(long, default_value_t = 7425)]
    pub port: u16,
    /// Open the page in the default browser.
    #[arg(long)]
    pub open: bool,
}

/// Serve the editor until Ctrl-C.
pub fn run(a: EditArgs) -> Result<()> {
    let loaded = a.view.load_animated()?;
    let scene = loaded.scene.clone();
    let size = a.view.size(&scene);
    crate::view::check_memory(pathspace_render::Estimator::Sppm, size, 0)?;
    let edits = a
        .edits
        .clone()
        .unwrap_or_else(|| a.view.scene.with_extension("edits.json"));
    let pool = Arc::new(a.view.pool()?);
    let scene = Arc::new(pool.install(|| RenderScene::new(scene)));
    // An animated glTF scene moves with the editor's timeline.
    let poser: Option<Poser> = loaded.rig.is_some().then(|| {
        let pool = pool.clone();
        let pose = move |t: f32| -> Result<Arc<RenderScene>, String> {
            let scene = loaded.scene_at(t).map_err(|e| e.to_string())?;
            Ok(Arc::new(pool.install(|| RenderScene::new(scene))))
        };
        Arc::new(pose) as Poser
    });
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the server's runtime")?;
    runtime.block_on(async move {
        let editor = Editor::start(EditorConfig {
            scene,
            poser,
            size,
            edits,
            addr: std::net::SocketAddr::from(([127, 0, 0, 1], a.port)),
            preview: Preview {
                estimator: Estimator::Sppm,
                exposure: 0.0,
                tonemap: Tonemap::Srgb,
                scale: 1,
                seed: a.view.seed,
                iterations: 0,
            },
        })
        .await?;
        let url = editor.url();
        println!("pathspace edit: {url} (Ctrl-C to stop)");
        if a.open {
            let _ = std::process::Command::new("xdg-open").arg(&url).spawn();
        }
        tokio::signal::ctrl_c()
            .await
            .context("cannot wait for Ctrl-C")?;
        if editor.dirty() {
            eprintln!(
                "unsaved changes to {} were not saved",
                editor.edits_path().display()
            );
        }
        editor.stop().await;
        Ok(())
    })
}
