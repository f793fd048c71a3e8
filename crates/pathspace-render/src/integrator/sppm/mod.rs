//! Stochastic progressive photon mapping (Hachisuka & Jensen 2009; structure after pbrt-v4's
//! `SPPMIntegrator`). Each iteration: an eye pass follows one camera path per pixel through
//! specular vertices to its first diffuse or glossy vertex (the visible point), collecting
//! emission on the way; a photon pass traces light paths and deposits their power at the
//! visible points within each pixel's radius; then radius and flux shrink by α (default 2/3).
//! Photons deposit from their first hit, so direct light is photon-mapped too, unless
//! next-event estimation in the eye pass is asked for, which then takes the direct part.
//!
//! Path bookkeeping: each photon carries its token prefix and the layers' automaton state from
//! the light as it scatters; each visible point keeps its eye-side token suffix (E ← S ← … ← X).
//! At a deposit the full class — photon prefix, the visible point's lobe, the eye suffix — is
//! known, and the flux is filed under the layers it matches. With a record budget, the photons'
//! sub-paths are kept as [`PathRecords`] for selection.

mod counting;
mod deposit;
mod eye;
mod eye_cache;
mod grid;
mod photon;
pub mod records;

use super::PathSettings;
use crate::bsdf::Bsdf;
use crate::camera::PerspectiveCamera;
use crate::edit_state::EditState;
use crate::image_io::RgbImage;
use crate::layers::{Layers, MAX_LAYERS};
use crate::proxy::{Choices, Needs};
use crate::scene::RenderScene;
pub use eye_cache::EyeCache;
use pathspace_edit::FrameEdits;
use pathspace_math::{Frame, PI, Rgb, Vec3};
use pathspace_paths::{Direction, MatchState, RegionBits, Token};
use pathspace_scene::ObjectId;
use rayon::prelude::*;
pub use records::{PathRecords, Record, RecordBlock};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// SPPM parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SppmSettings {
    /// Depth limits (segments, as in the path tracer).
    pub path: PathSettings,
    /// Photons traced per iteration.
    pub photons: u64,
    /// Radius reduction parameter α.
    pub alpha: f32,
    /// Initial radius in world units; `None` = two pixel footprints at the first visible point.
    pub radius: Option<f32>,
    /// Next-event estimation of direct light in the eye pass.
    pub direct_nee: bool,
    /// Bytes of path records to keep (0 = none).
    pub records: usize,
}

impl SppmSettings {
    /// The defaults for `photons` per iteration: α = 2/3, radius from the pixel footprint, no
    /// next-event estimation, no records.
    pub fn new(path: PathSettings, photons: u64) -> Self {
        Self {
            path,
            photons,
            alpha: 2.0 / 3.0,
            radius: None,
            direct_nee: false,
            records: 0,
        }
    }
}

/// Longest specular chain in front of a visible point that is recorded.
const MAX_SUFFIX: usize = 16;

/// Per-pixel progressive statistics.
#[derive(Clone, Copy)]
struct Pixel {
    /// Sum over iterations of the eye pass's direct emission.
    ld: Rgb,
    radius: f32,
    n: f32,
    tau: Rgb,
}

/// Bytes per pixel of the per-pixel state besides the layer arrays (for memory estimates).
pub(crate) const PIXEL_BYTES: usize = size_of::<Pixel>()
    + size_of::<Option<VisiblePoint>>()
    + size_of::<Choices>()
    + size_of::<Rgb>();

#[derive(Clone, Copy)]
struct VisiblePoint {
    p: Vec3,
    ng: Vec3,
    object: ObjectId,
    /// Outgoing direction, local and world.
    wo: Vec3,
    wo_world: Vec3,
    frame: Frame,
    bsdf: Bsdf,
    beta: Rgb,
    /// Segments from the camera to the point.
    eye_segments: u32,
    /// Eye-side tokens in eye order: E, then the specular vertices before the point.
    eye_tokens: [Token; MAX_SUFFIX],
    eye_len: u8,
}

impl VisiblePoint {
    /// The weight of a photon's light sub-path `light` joined here through vertex token `t`,
    /// where the joined picks need `needs` and this point lies in the light side's regions
    /// `regions`: 0 where the joined path is invalid. `memo` keeps the last joined path's
    /// filter matches for the same photon.
    #[inline]
    fn proxy_weight<'s>(
        &'s self,
        needs: &Needs,
        light: &EditState,
        t: Token,
        regions: RegionBits,
        memo: &mut Option<MatchMemo<'s>>,
    ) -> f32 {
        let suffix = self.suffix();
        let matched = match &*memo {
            Some(m) if m.token == t && m.regions == regions && m.suffix == suffix => m.matched,
            _ => {
                let matched = light.matched_after(t, regions, suffix.iter().rev().copied());
                *memo = Some(MatchMemo {
                    token: t,
                    regions,
                    suffix,
                    matched,
                });
                matched
            }
        };
        if needs.valid(matched) {
            needs.weight
        } else {
            0.0
        }
    }

    /// The eye-side tokens, eye first.
    #[inline]
    fn suffix(&self) -> &[Token] {
        &self.eye_tokens[..self.eye_len as usize]
    }

    /// Finish a light-side state with this point's vertex `t` and its eye suffix.
    #[inline]
    fn close(&self, layers: &Layers, mut s: MatchState, t: Token) -> MatchState {
        s = layers.set.step(Direction::FromLight, s, t);
        for &e in self.suffix().iter().rev() {
            s = layers.set.step(Direction::FromLight, s, e);
        }
        s
    }
}

/// The filters a photon's joined path matched at its last visible point: neighbouring points
/// mostly share the landing token, its regions and the eye suffix, so the automaton runs once
/// per landing and lobe.
pub(crate) struct MatchMemo<'a> {
    token: Token,
    regions: RegionBits,
    suffix: &'a [Token],
    matched: u64,
}

/// Wall time of the phases of the last iteration, in seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SppmTimings {
    /// Camera paths and visible points.
    pub eye: f64,
    /// Hash grid build.
    pub grid: f64,
    /// Photon tracing and deposits.
    pub photons: f64,
    /// Of `photons`: putting the landings in space order and depositing them.
    pub deposit: f64,
    /// Merging deposits and updating radii and flux.
    pub update: f64,
}

/// The progressive photon mapper: call [`Sppm::iterate`] repeatedly, read [`Sppm::image`].
pub struct Sppm {
    scene: Arc<RenderScene>,
    camera: PerspectiveCamera,
    settings: SppmSettings,
    seed: u64,
    layers: Option<Arc<Layers>>,
    pixels: Vec<Pixel>,
    /// This iteration's visible points and direct emission.
    vps: Vec<Option<VisiblePoint>>,
    /// The camera paths' proxy choices, parallel to `vps` (written only with proxies).
    vp_choices: Vec<Choices>,
    ld_iter: Vec<Rgb>,
    /// Per pixel and layer: direct emission (sum and this iteration's) and accumulated flux.
    layer_ld: Vec<Rgb>,
    layer_ld_iter: Vec<Rgb>,
    layer_tau: Vec<Rgb>,
    records: Option<PathRecords>,
    /// Deposit storage kept between iterations.
    deposit_pool: deposit::Deposits,
    /// The edit stack at this frame (light-side retargets act in the photon pass).
    edits: Option<Arc<FrameEdits>>,
    iterations: u32,
    timings: SppmTimings,
    /// Pixel estimates of an iteration dropped as NaN or infinite.
    invalid: u64,
    /// Eye passes of earlier renders with the same camera paths, and this one's.
    eye_cache: EyeCache,
    /// Whether this render's slot in `eye_cache` is chosen (at the first eye pass).
    eye_keyed: bool,
    /// Eye passes replayed from `eye_cache`.
    eye_reused: u32,
}

impl Sppm {
    /// A fresh render; with `layers`, per-class images are kept too.
    pub fn new(
        scene: Arc<RenderScene>,
        camera: PerspectiveCamera,
        settings: SppmSettings,
        seed: u64,
        layers: Option<Arc<Layers>>,
    ) -> Self {
        let npix = camera.pixel_count();
        let stride = layers
            .as_ref()
            .map_or(0, |l| l.len().min(MAX_LAYERS))
            .max(1);
        let empty = Pixel {
            ld: Rgb::ZERO,
            radius: settings.radius.unwrap_or(0.0),
            n: 0.0,
            tau: Rgb::ZERO,
        };
        Self {
            scene,
            camera,
            settings,
            seed,
            layers,
            pixels: vec![empty; npix],
            vps: vec![None; npix],
            vp_choices: vec![Choices::new(); npix],
            ld_iter: vec![Rgb::ZERO; npix],
            layer_ld: vec![Rgb::ZERO; npix * stride],
            layer_ld_iter: vec![Rgb::ZERO; npix * stride],
            layer_tau: vec![Rgb::ZERO; npix * stride],
            records: (settings.records > 0).then(|| PathRecords::new(settings.records)),
            deposit_pool: deposit::Deposits::default(),
            edits: None,
            iterations: 0,
            timings: SppmTimings::default(),
            invalid: 0,
            eye_cache: EyeCache::default(),
            eye_keyed: false,
            eye_reused: 0,
        }
    }

    /// Replay the eye passes `cache` kept of an earlier render with the same camera paths,
    /// and keep this render's there (before the first iteration).
    pub fn set_eye_cache(&mut self, cache: EyeCache) {
        self.eye_cache = cache;
        self.eye_keyed = false;
    }

    /// The eye-pass cache, for the render that replaces this one.
    pub fn take_eye_cache(&mut self) -> EyeCache {
        self.eye_cache.deactivate();
        std::mem::take(&mut self.eye_cache)
    }

    /// Eye passes replayed from an earlier render rather than traced.
    pub fn eye_passes_reused(&self) -> u32 {
        self.eye_reused
    }

    /// Render with an edit stack (before the first iteration).
    pub fn with_edits(mut self, edits: Option<Arc<FrameEdits>>) -> Self {
        self.edits = edits;
        self
    }

    /// Iterations done.
    pub fn iterations(&self) -> u32 {
        self.iterations
    }

    /// The settings.
    pub fn settings(&self) -> &SppmSettings {
        &self.settings
    }

    /// Per-pixel iteration estimates dropped so far because they were NaN or infinite.
    pub fn invalid(&self) -> u64 {
        self.invalid
    }

    /// Phase times of the last completed iteration.
    pub fn timings(&self) -> SppmTimings {
        self.timings
    }

    /// The retained path records (when a record budget was set).
    pub fn records(&self) -> Option<&PathRecords> {
        self.records.as_ref()
    }

    fn n_layers(&self) -> usize {
        self.layers.as_ref().map_or(0, |l| l.len().min(MAX_LAYERS))
    }

    /// Entries per pixel in the layer arrays (at least one, so that they zip with pixels).
    fn stride(&self) -> usize {
        self.n_layers().max(1)
    }

    /// Run one iteration (eye pass, photon pass, statistics update).
    pub fn iterate(&mut self) {
        self.try_iterate(&AtomicBool::new(false));
    }

    /// Run one iteration unless `cancel` is set before it ends; a cancelled iteration leaves
    /// the estimate as it was. Returns true when the iteration completed.
    pub fn try_iterate(&mut self, cancel: &AtomicBool) -> bool {
        self.try_iterate_with(cancel, &|_| {})
    }

    /// [`Sppm::try_iterate`], reporting the photons traced within the iteration so far (from
    /// the photon pass's threads, every thousand or so photons per thread).
    pub fn try_iterate_with(
        &mut self,
        cancel: &AtomicBool,
        progress: &(dyn Fn(u64) + Sync),
    ) -> bool {
        let t0 = Instant::now();
        if !self.eye_pass(cancel) {
            return false;
        }
        let t1 = Instant::now();
        let chunks = photon::CHUNKS as usize;
        let spare = (self.records.as_mut()).map_or(vec![], |r| r.take_spare(chunks));
        let pool = std::mem::take(&mut self.deposit_pool);
        let Some((deposits, blocks, (grid_s, deposit_s))) =
            self.photon_pass(cancel, progress, spare, pool)
        else {
            return false;
        };
        let t2 = Instant::now();
        self.update(&deposits);
        self.deposit_pool = deposits;
        if let Some(r) = &mut self.records {
            r.push(blocks);
        }
        self.iterations += 1;
        let t3 = Instant::now();
        self.timings = SppmTimings {
            eye: (t1 - t0).as_secs_f64(),
            grid: grid_s,
            photons: (t2 - t1).as_secs_f64() - grid_s,
            deposit: deposit_s,
            update: (t3 - t2).as_secs_f64(),
        };
        true
    }

    /// Merge this iteration's deposits and shrink radii (Hachisuka & Jensen 2009, eq. 6–7).
    fn update(&mut self, deposits: &deposit::Deposits) {
        let (nl, stride) = (self.n_layers(), self.stride());
        let (phi, m, layer_phi) = deposits.per_pixel(self.pixels.len(), stride);
        let gamma = self.settings.alpha;
        let (vps, ld_iter, layer_ld_iter) = (&self.vps, &self.ld_iter, &self.layer_ld_iter);
        let invalid = AtomicU64::new(0);
        self.pixels
            .par_iter_mut()
            .zip(self.layer_tau.par_chunks_mut(stride))
            .zip(self.layer_ld.par_chunks_mut(stride))
            .enumerate()
            .for_each(|(i, ((px, tau_l), ld_l))| {
                let at = i * stride..i * stride + nl;
                // A pixel's iteration whose sums would become non-finite (from extreme input)
                // is dropped and counted, like the path tracer's samples, rather than
                // poisoning the pixel for good.
                let beta = vps[i].map_or(Rgb::ZERO, |v| v.beta);
                let lds = &layer_ld_iter[at.clone()];
                let (mi, n) = (m[i], px.n);
                let n_new = n + gamma * mi as f32;
                let r_new = px.radius * (n_new / (n + mi as f32)).sqrt();
                let shrink = (r_new * r_new) / (px.radius * px.radius);
                let tau = |t: Rgb, p: Rgb| (t + beta * p) * shrink;
                let ok = (px.ld + ld_iter[i]).is_finite()
                    && ld_l.iter().zip(lds).all(|(l, v)| (*l + *v).is_finite())
                    && (mi == 0
                        || tau(px.tau, phi[i]).is_finite()
                            && (tau_l.iter().zip(&layer_phi[at.clone()]))
                                .all(|(t, p)| tau(*t, *p).is_finite()));
                if !ok {
                    invalid.fetch_add(1, Ordering::Relaxed);
                    return;
                }
                px.ld += ld_iter[i];
                for (l, v) in ld_l.iter_mut().zip(lds) {
                    *l += *v;
                }
                if mi == 0 {
                    return;
                }
                px.tau = tau(px.tau, phi[i]);
                for (t, p) in tau_l.iter_mut().zip(&layer_phi[at]) {
                    *t = tau(*t, *p);
                }
                px.n = n_new;
                px.radius = r_new;
            });
        self.invalid += invalid.into_inner();
    }

    fn estimate(&self, ld: impl Fn(usize) -> Rgb, tau: impl Fn(usize) -> Rgb) -> RgbImage {
        let (w, h) = (self.camera.width() as usize, self.camera.height() as usize);
        let mut img = RgbImage::new(w, h);
        let it = self.iterations.max(1) as f32;
        let np = (self.settings.photons * self.iterations.max(1) as u64) as f32;
        for (i, (out, px)) in img.pixels.iter_mut().zip(&self.pixels).enumerate() {
            let indirect = if px.radius > 0.0 {
                tau(i) / (np * PI * px.radius * px.radius)
            } else {
                Rgb::ZERO
            };
            *out = ld(i) / it + indirect;
        }
        img
    }

    /// The current estimate.
    pub fn image(&self) -> RgbImage {
        self.estimate(|i| self.pixels[i].ld, |i| self.pixels[i].tau)
    }

    /// The current estimate of layer `k`.
    pub fn layer(&self, k: usize) -> RgbImage {
        let stride = self.stride();
        self.estimate(
            |i| self.layer_ld[i * stride + k],
            |i| self.layer_tau[i * stride + k],
        )
    }
}
