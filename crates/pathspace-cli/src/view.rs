//! Arguments shared by the commands that render a scene: the scene file and its parameters,
//! the image size, the seed and the worker threads.

use anyhow::{Context, Result};
use pathspace_scene::Scene;
use std::path::PathBuf;

/// Most worker threads: more only add per-thread memory and scheduling on any machine.
pub const MAX_THREADS: u32 = 256;

/// Scene, view, seed and threads.
#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    /// Scene file (Mitsuba 3 XML, or glTF 2.0 .gltf/.glb).
    pub scene: PathBuf,
    /// Image width (default: the scene's film).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=65536))]
    pub width: Option<u32>,
    /// Image height (default: the scene's film).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=65536))]
    pub height: Option<u32>,
    /// Seed of the random streams; the result is a pure function of scene, settings and seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (default: all cores; at most 256).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_THREADS as i64))]
    pub threads: Option<u32>,
    /// Refuse mesh and texture files outside the scene file's folder ('../', absolute paths).
    #[arg(long)]
    pub confine: bool,
    /// Set a scene parameter, like Mitsuba's -D (repeatable): NAME=VALUE.
    #[arg(short = 'D', value_parser = crate::render::parse_param)]
    pub define: Vec<(String, String)>,
    /// Light the scene with a lat-long environment map (.exr or .hdr, Mitsuba's `envmap`
    /// orientation, scale 1): it replaces the scene's environment light or adds one.
    #[arg(long, value_name = "FILE")]
    pub envmap: Option<PathBuf>,
    /// glTF: render from this camera, by node or camera name (default: the first camera).
    #[arg(long)]
    pub camera: Option<String>,
}

impl ViewArgs {
    /// Load the scene (at time 0) with the `-D` parameters.
    pub fn load(&self) -> Result<Scene> {
        Ok(self.load_animated()?.scene)
    }

    /// Load the scene, and for an animated glTF file its rig, which gives any frame time.
    pub fn load_animated(&self) -> Result<pathspace_scene::io::Loaded> {
        let options = pathspace_scene::io::LoadOptions {
            confine: self.confine,
            camera: self.camera.clone(),
        };
        let mut loaded = pathspace_scene::io::load_scene(&self.scene, &self.define, &options)?;
        if let Some(path) = &self.envmap {
            let map = pathspace_scene::envmap::load(path)
                .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
                .context("cannot use --envmap")?;
            let kind = pathspace_scene::LightKind::EnvMap {
                map: std::sync::Arc::new(map),
                scale: 1.0,
                to_world: pathspace_math::Transform::IDENTITY,
            };
            loaded.set_environment(kind, path);
        }
        Ok(loaded)
    }

    /// Image size: the arguments, else the scene's film.
    pub fn size(&self, scene: &Scene) -> (u32, u32) {
        let film = scene.settings.film;
        (
            self.width.unwrap_or(film.width),
            self.height.unwrap_or(film.height),
        )
    }

    /// The worker pool.
    pub fn pool(&self) -> Result<rayon::ThreadPool> {
        rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads.unwrap_or(0) as usize)
            .build()
            .context("cannot start worker threads")
    }
}

/// Refuse an image of `width` × `height` with `layers` extra layers whose estimated memory
/// exceeds [`pathspace_render::MAX_RENDER_BYTES`], before any work.
pub fn check_memory(
    estimator: pathspace_render::Estimator,
    (width, height): (u32, u32),
    layers: usize,
) -> Result<()> {
    let bytes = pathspace_render::render_bytes(estimator, width, height, layers);
    let limit = pathspace_render::MAX_RENDER_BYTES;
    if bytes > limit {
        anyhow::bail!(
            "--width {width} --height {height} with {layers} layers needs about {:.1} GiB (limit {} GiB): render smaller or with fewer --layer",
            bytes as f64 / (1u64 << 30) as f64,
            limit >> 30
        );
    }
    Ok(())
}
