//! Integrators. Each estimates the radiance through a pixel sample; the tile scheduler in
//! [`crate::render`] is shared by all of them.

pub mod bdpt;
pub mod direct;
pub mod light;
pub mod path;
pub mod sppm;
pub mod walk;

use crate::camera::PerspectiveCamera;
use crate::layers::{LayerValues, Layers};
use crate::scene::RenderScene;
use pathspace_math::{Pcg32, Rgb, Vec2};

/// Limits shared by the path-building integrators (Mitsuba `path` semantics).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PathSettings {
    /// Longest path in segments (1 = emitters seen directly); `None` = unlimited.
    pub max_depth: Option<u32>,
    /// Depth from which Russian roulette starts.
    pub rr_depth: u32,
}

impl PathSettings {
    /// From Mitsuba's integer convention (-1 = unlimited).
    pub fn from_mitsuba(max_depth: i32, rr_depth: u32) -> Self {
        Self {
            max_depth: (max_depth >= 0).then_some(max_depth as u32),
            rr_depth,
        }
    }
}

/// An estimator of the radiance arriving at a film position.
pub trait PixelIntegrator: Sync {
    /// One radiance sample for raster position `p` using `rng`; with `layers`, its split by
    /// path class is added to `out`.
    fn sample(
        &self,
        scene: &RenderScene,
        camera: &PerspectiveCamera,
        p: Vec2,
        rng: &mut Pcg32,
        layers: Option<&Layers>,
        out: &mut LayerValues,
    ) -> Rgb;

    /// Whether samples also land on other pixels (through [`Self::sample_splatting`]).
    fn splats(&self) -> bool {
        false
    }

    /// [`Self::sample`] for estimators that also splat: `splat(raster, value, layer values)`
    /// receives each contribution to another film position (BDPT's light-tracing strategies).
    #[allow(clippy::too_many_arguments)]
    fn sample_splatting(
        &self,
        scene: &RenderScene,
        camera: &PerspectiveCamera,
        p: Vec2,
        rng: &mut Pcg32,
        layers: Option<&Layers>,
        out: &mut LayerValues,
        _splat: &mut dyn FnMut(Vec2, Rgb, &LayerValues),
    ) -> Rgb {
        self.sample(scene, camera, p, rng, layers, out)
    }
}
