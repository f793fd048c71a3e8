//! Arguments shared by the commands that render a scene: the scene file and its parameters,
//! the image size, the seed and the worker threads.

use anyhow::{Context, Result};
use pathspace_scene::Scene;
use std::path::PathBuf;

/// Scene, view, seed and threads.
#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    /// Scene file (Mitsuba 3 XML).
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
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: Option<u32>,
    /// Set a scene parameter, like Mitsuba's -D (repeatable): NAME=VALUE.
    #[arg(short = 'D', value_parser = crate::render::parse_param)]
    pub define: Vec<(String, String)>,
}

impl ViewArgs {
    /// Load the scene with the `-D` parameters.
    pub fn load(&self) -> Result<Scene> {
        Ok(pathspace_scene::io::load_mitsuba(
            &self.scene,
            &self.define,
        )?)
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
