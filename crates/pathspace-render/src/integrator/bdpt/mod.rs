//! Bidirectional path tracing (Veach thesis ch. 10; pbrt-v4 `BDPTIntegrator`), the final-quality
//! estimator for scenes with caustics (paper appendix A). Each pixel sample builds a camera
//! sub-path and a light sub-path with the shared walk ([`super::walk::SubPath`]) and combines
//! every pair of prefixes (s light vertices, t camera vertices): the camera path hitting an
//! emitter (s = 0), a light sample at a camera vertex (s = 1), connections (s, t ≥ 2), and light
//! tracing to the camera (t = 1), splatted where it lands. The strategies are weighted by the
//! power heuristic with the recursive densities of [`mis`]. `max_depth` and Russian roulette
//! are the path tracer's (Mitsuba `path` semantics: a path of n vertices has n − 1 segments).
//!
//! Edits (paper §5.1.1, appendix A; `docs/bdpt.md`): both sub-paths apply their side's retargets
//! and pick proxies as they are built; each strategy's full path is then classified (layers,
//! colour edits), checked for proxy validity with the two sub-paths' picks joined, and weighted
//! over only the strategies that build its retargeted segments in the edit's direction
//! ([`strategy`]).
//!
//! Lights at infinity (directional, environment) start no light sub-paths: they are reached by
//! the camera path (s = 0) and light samples (s = 1), weighted against each other as in the
//! path tracer. Pixel samples are box-filtered (the splats are).

pub mod mis;
mod strategy;
pub mod vertex;

use super::{PathSettings, PixelIntegrator};
use crate::camera::PerspectiveCamera;
use crate::layers::{LayerValues, Layers};
use crate::retarget::Retargets;
use crate::scene::RenderScene;
use pathspace_edit::{FrameEdits, Side};
use pathspace_math::{Pcg32, Rgb, Vec2};
use vertex::{Vertices, camera_subpath, light_subpath};

/// Stream of a pixel sample's light sub-path.
const LIGHT_STREAM: u64 = 0x0001_19b7_0001;

/// Which strategies a render adds up (all of them, or one for inspection and tests).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Strategies {
    /// Every strategy, MIS-weighted: the image.
    #[default]
    All,
    /// Strategy (s, t) alone with its MIS weight; the images of all strategies sum to the
    /// image.
    Weighted {
        /// Light vertices.
        s: usize,
        /// Camera vertices.
        t: usize,
    },
    /// Strategy (s, t) alone with weight 1: an estimate of all light on paths of s + t
    /// vertices that it can sample.
    Unweighted {
        /// Light vertices.
        s: usize,
        /// Camera vertices.
        t: usize,
    },
}

impl Strategies {
    /// Whether strategy (s, t) is added.
    #[inline]
    fn includes(&self, s: usize, t: usize) -> bool {
        match *self {
            Strategies::All => true,
            Strategies::Weighted { s: a, t: b } | Strategies::Unweighted { s: a, t: b } => {
                (a, b) == (s, t)
            }
        }
    }
}

/// The bidirectional path tracer.
#[derive(Clone, Copy)]
pub struct Bdpt<'a> {
    /// Depth limits.
    pub settings: PathSettings,
    /// The frame's edits.
    pub edits: Option<&'a FrameEdits>,
    /// Which strategies are added.
    pub strategies: Strategies,
    light_retargets: Option<Retargets<'a>>,
    eye_retargets: Option<Retargets<'a>>,
}

impl<'a> Bdpt<'a> {
    /// BDPT with `edits` applied.
    pub fn new(settings: PathSettings, edits: Option<&'a FrameEdits>) -> Self {
        Self {
            settings,
            edits,
            strategies: Strategies::All,
            light_retargets: edits.and_then(|e| Retargets::new(e, Side::Light)),
            eye_retargets: edits.and_then(|e| Retargets::new(e, Side::Eye)),
        }
    }

    /// Only `strategies`.
    pub fn with_strategies(self, strategies: Strategies) -> Self {
        Self { strategies, ..self }
    }
}

impl PixelIntegrator for Bdpt<'_> {
    fn sample(
        &self,
        scene: &RenderScene,
        camera: &PerspectiveCamera,
        p: Vec2,
        rng: &mut Pcg32,
        layers: Option<&Layers>,
        out: &mut LayerValues,
    ) -> Rgb {
        self.sample_splatting(scene, camera, p, rng, layers, out, &mut |_, _, _| {})
    }

    fn splats(&self) -> bool {
        true
    }

    fn sample_splatting(
        &self,
        scene: &RenderScene,
        camera: &PerspectiveCamera,
        p: Vec2,
        rng: &mut Pcg32,
        layers: Option<&Layers>,
        out: &mut LayerValues,
        splat: &mut dyn FnMut(Vec2, Rgb, &LayerValues),
    ) -> Rgb {
        // The light sub-path has its own stream, so that a change to the camera path (an
        // eye-side edit) leaves every other pixel's light-tracing splats as they were.
        let mut light_rng = Pcg32::new(
            (rng.next_u32() as u64) << 32 | rng.next_u32() as u64,
            LIGHT_STREAM,
        );
        let mut cam = Vertices::new();
        let escaped = camera_subpath(
            scene,
            camera,
            p,
            self.settings,
            rng,
            layers,
            self.edits,
            &mut cam,
        );
        let mut light = Vertices::new();
        let origin = light_subpath(
            scene,
            self.settings,
            &mut light_rng,
            layers,
            self.edits,
            &mut light,
        );
        let ctx = strategy::Sample {
            bdpt: self,
            scene,
            camera,
            cam: &cam,
            light: &light,
            origin,
            reads_paths: layers.is_some() || self.edits.is_some(),
        };
        ctx.add_all(escaped.as_ref(), rng, out, splat)
    }
}
