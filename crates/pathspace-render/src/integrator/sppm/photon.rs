//! The photon pass: light paths traced from lights chosen by power, each carrying its token
//! prefix and the layers' automaton state; at every diffuse or glossy vertex the photon is
//! offered to the visible points around it.

use super::grid::HashGrid;
use super::records::RecordBlock;
use super::{MatchMemo, Sppm, SppmSettings, VisiblePoint};
use crate::bsdf::Mode;
use crate::edit_state::EditState;
use crate::integrator::walk::{Next, SubPath, Vertex};
use crate::layers::{Layers, light_token, scatter_token};
use crate::proxy::Choices;
use crate::scene::RenderScene;
use pathspace_edit::FrameEdits;
use pathspace_math::ray::spawn_ray;
use pathspace_math::{Pcg32, Ray, Rgb, Vec3};
use pathspace_paths::{Direction, Event, Kind, MAX_PATH, MatchState, PathPrefix, Token};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// A photon at a vertex, as offered to the visible points.
pub struct Photon<'a, 'b> {
    /// Where it is.
    pub p: Vec3,
    /// Unit direction back towards where it came from.
    pub wi: Vec3,
    /// Geometric normal where it landed.
    pub ng: Vec3,
    /// The object it landed on, when it landed on a proxy (`None`: on an original).
    pub on_proxy: Option<pathspace_scene::ObjectId>,
    /// Power arriving.
    pub power: Rgb,
    /// Segments from the light to here.
    pub segments: u32,
    /// The layers' state after the vertices before this one.
    pub state: Option<MatchState>,
    /// Proxy choices and edit-filter state of the light sub-path before this vertex (with
    /// proxies only).
    pub linked: Option<&'b EditState<'a>>,
}

/// The light sub-path so far, inline: tokens, positions and powers of its vertices, and which
/// of them received a deposit. Full paths stop being recorded (not traced) at [`MAX_PATH`].
pub struct PhotonPath {
    /// Tokens, light first; the last vertex's token names only its object until it scatters.
    pub prefix: PathPrefix,
    /// Vertex positions, parallel to `prefix`.
    pub vertices: [Vec3; MAX_PATH],
    /// Power arriving at each vertex (emitted power at the light).
    pub powers: [Rgb; MAX_PATH],
    /// Bit i: a deposit was made at vertex i.
    pub landed: u64,
}

impl PhotonPath {
    /// An empty path (reused from photon to photon: the arrays are large).
    pub fn new() -> Self {
        Self {
            prefix: PathPrefix::new(),
            vertices: [Vec3::ZERO; MAX_PATH],
            powers: [Rgb::ZERO; MAX_PATH],
            landed: 0,
        }
    }

    fn push(&mut self, t: Token, p: Vec3, power: Rgb) -> bool {
        let i = self.prefix.len();
        if self.prefix.push(t) {
            self.vertices[i] = p;
            self.powers[i] = power;
            true
        } else {
            false
        }
    }
}

/// Trace one photon, building its sub-path in `path`. `deposit` is called at every diffuse or
/// glossy vertex.
pub fn trace_photon<'a>(
    scene: &'a RenderScene,
    s: &SppmSettings,
    layers: Option<&'a Layers>,
    frame: Option<&'a FrameEdits>,
    rng: &mut Pcg32,
    path: &mut PhotonPath,
    deposit: &mut impl FnMut(&Photon<'a, '_>),
) {
    path.prefix.clear();
    path.landed = 0;
    let lights = &scene.lights;
    if lights.is_empty() {
        return;
    }
    let (li, pmf, _) = lights.select(rng.next_f32());
    let (u1, u2) = (rng.next_2d(), rng.next_2d());
    let Some(e) = lights.lights[li].sample_le(u1, u2, scene.center, scene.radius) else {
        return;
    };
    let object = lights.objects[li];
    let power = e.weight / pmf;
    path.push(light_token(object), e.p, power);
    let mut walk = SubPath::from_light(scene, object, (e.p, e.n), layers, frame);
    let mut ray = if e.n == Vec3::ZERO {
        Ray::new(e.p, e.d)
    } else {
        spawn_ray(e.p, e.n, e.d)
    };
    while let Next::Hit(Vertex {
        si, bsdf, touched, ..
    }) = walk.next(scene, &ray, rng)
    {
        // Segments from the light to this vertex.
        let depth = walk.bounces + 1;
        let vertex = path.prefix.len();
        let arriving = power * walk.beta;
        let recorded = path.push(
            Token::new(Kind::D, Event::None, si.object.0),
            si.p,
            arriving,
        );
        // With next-event estimation in the eye pass, first-bounce photons are its direct
        // light — except where a retarget applied: that light is the photons' alone.
        if bsdf.has_smooth() && (!s.direct_nee || depth > 1 || touched) {
            deposit(&Photon {
                p: si.p,
                wi: si.wo,
                ng: si.ng,
                on_proxy: (si.rep != 0).then_some(si.object),
                power: arriving,
                segments: depth,
                state: walk.class.map(|c| c.state),
                linked: walk.proxies(),
            });
            if recorded {
                path.landed |= 1 << vertex;
            }
        }
        // A deposit needs at least one eye segment after it.
        if s.path.max_depth.is_some_and(|m| depth + 1 >= m) {
            break;
        }
        let Some(sc) = walk.scatter(&si, &bsdf, rng) else {
            break;
        };
        if recorded {
            path.prefix.set_last(sc.token);
        }
        ray = sc.ray;
        if !walk.roulette(rng, s.path.rr_depth) {
            break;
        }
    }
}

/// Deposits of one range of photons, in photon order: pixel and flux, and with layers, per
/// lobe of the visible point's BSDF, the flux and the mask of layers the full path matches.
#[derive(Default)]
pub struct DepositChunk {
    pixel: Vec<u32>,
    phi: Vec<Rgb>,
    lobes: Vec<[(u16, Rgb); 2]>,
}

impl DepositChunk {
    fn clear(&mut self) {
        self.pixel.clear();
        self.phi.clear();
        self.lobes.clear();
    }
}

/// One photon pass's deposits, in a fixed chunk order.
pub struct Deposits {
    /// The chunks, in photon order.
    pub chunks: Vec<DepositChunk>,
}

impl Deposits {
    /// Per-pixel sums (flux, photon count, layer flux with `stride` entries per pixel), added
    /// in photon order so that they do not depend on the thread count.
    pub fn per_pixel(&self, npix: usize, stride: usize) -> (Vec<Rgb>, Vec<u32>, Vec<Rgb>) {
        let mut phi = vec![Rgb::ZERO; npix];
        let mut m = vec![0u32; npix];
        let mut layers = vec![Rgb::ZERO; npix * stride];
        for c in &self.chunks {
            for (&v, &f) in c.pixel.iter().zip(&c.phi) {
                phi[v as usize] += f;
                m[v as usize] += 1;
            }
            for (&v, lobes) in c.pixel.iter().zip(&c.lobes) {
                let dst = &mut layers[v as usize * stride..(v as usize + 1) * stride];
                for &(mut mask, value) in lobes {
                    while mask != 0 {
                        dst[mask.trailing_zeros() as usize] += value;
                        mask &= mask - 1;
                    }
                }
            }
        }
        (phi, m, layers)
    }
}

/// The last full-path class computed at one photon landing: neighbouring visible points
/// mostly share the landing token and the eye suffix, so the automaton runs once per landing.
struct ClassMemo<'a> {
    token: Token,
    suffix: &'a [Token],
    mask: u16,
}

/// What a deposit needs besides the photon: the iteration's visible points and settings.
struct DepositContext<'s> {
    vps: &'s [Option<VisiblePoint>],
    vp_choices: &'s [Choices],
    settings: &'s SppmSettings,
    layers: Option<&'s Layers>,
}

/// Offer photon `ph` to the visible point of `pixel`, whose search sphere holds it.
#[inline]
fn deposit_at<'s>(
    cx: &DepositContext<'s>,
    ph: &Photon,
    pixel: u32,
    memo: &mut Option<ClassMemo<'s>>,
    matches: &mut [Option<MatchMemo<'s>>; 2],
    out: &mut DepositChunk,
) {
    let (settings, layers, vp_choices) = (cx.settings, cx.layers, cx.vp_choices);
    let Some(vp) = &cx.vps[pixel as usize] else {
        return;
    };
    // The camera sees originals only: a photon on a proxy lights a
    // visible point only where the proxy lies on its original (an
    // identity proxy), never the other surfaces near a moved copy.
    if ph.on_proxy.is_some_and(|o| o != vp.object) {
        return;
    }
    // The joined path: photon segments plus the eye's, as max_depth counts them.
    if settings
        .path
        .max_depth
        .is_some_and(|m| ph.segments + vp.eye_segments > m)
    {
        return;
    }
    let wl = vp.frame.to_local(ph.wi);
    // Photons land per unit of geometric area (|cos_g θi| at their own
    // landing point), so radiance is Σ Φ f |cos_s θi| / |cos_g θi| /
    // (π r²): eval's |cos θi| is the shading one, divided by the
    // photon's geometric one. (Dividing by the shading cosine, as
    // pbrt-v4 does, drops |cos_s|/|cos_g|, which the light tracer's
    // adjoint correction keeps.)
    let inv_cos = 1.0 / ph.wi.dot(ph.ng).abs().max(1e-8);
    let lobes = vp.bsdf.eval_lobes(vp.wo, wl, Mode::Radiance);
    let mut f = lobes.total() * inv_cos;
    // Proxies: each lobe's joined path is valid or not.
    let mut wlobe = [1.0f32; 2];
    if let Some(l) = ph.linked {
        f = Rgb::ZERO;
        for ((w, (lobe, fl)), memo) in wlobe.iter_mut().zip(lobes.values).zip(&mut *matches) {
            *w = lobe.map_or(0.0, |lobe| {
                let t = scatter_token(lobe, ph.wi, vp.wo_world, vp.ng, vp.object);
                vp.proxy_weight(&vp_choices[pixel as usize], l, t, memo)
            });
            f += fl * inv_cos * *w;
        }
    }
    if f == Rgb::ZERO {
        return;
    }
    out.pixel.push(pixel);
    out.phi.push(ph.power * f);
    let (Some(l), Some(s)) = (layers, ph.state) else {
        return;
    };
    let mut per_lobe = [(0u16, Rgb::ZERO); 2];
    for ((slot, (lobe, fl)), w) in per_lobe.iter_mut().zip(lobes.values).zip(wlobe) {
        let Some(lobe) = lobe else { continue };
        let t = scatter_token(lobe, ph.wi, vp.wo_world, vp.ng, vp.object);
        let suffix = vp.suffix();
        let mask = match &*memo {
            Some(m) if m.token == t && m.suffix == suffix => m.mask,
            _ => {
                let end = vp.close(l, s, t);
                let mask = l.slots(l.set.matched(Direction::FromLight, end)) as u16;
                *memo = Some(ClassMemo {
                    token: t,
                    suffix,
                    mask,
                });
                mask
            }
        };
        *slot = (mask, ph.power * fl * (inv_cos * w));
    }
    out.lobes.push(per_lobe);
}

/// Fixed number of photon chunks (deterministic merge order).
const CHUNKS: u64 = 16;
/// Photons between cancellation checks.
const CANCEL_CHECK: u64 = 1024;
/// Distinguishes photon streams from eye-pass streams of the same seed.
const PHOTON_STREAM: u64 = 0x5eed_0f07_f07e_0000;

impl Sppm {
    /// Trace this iteration's photons against its visible points, writing records into the
    /// `spare` blocks and deposits into the `pool` chunks (storage reused from earlier
    /// iterations); `None` when cancelled. `progress` hears the photons traced so far, from
    /// the tracing threads, at every cancellation check. Returns the deposits, the
    /// record blocks (with a record budget) and the grid build time.
    pub(super) fn photon_pass(
        &self,
        cancel: &AtomicBool,
        progress: &(dyn Fn(u64) + Sync),
        spare: Vec<RecordBlock>,
        pool: Vec<DepositChunk>,
    ) -> Option<(Deposits, Vec<RecordBlock>, f64)> {
        let t0 = Instant::now();
        let (scene, settings, it, seed) =
            (&*self.scene, &self.settings, self.iterations, self.seed);
        let layers = self.layers.as_deref();
        let edits = self.edits.as_deref();
        let points: Vec<(Vec3, f32)> = self
            .vps
            .par_iter()
            .zip(&self.pixels)
            .map(|(vp, px)| vp.map_or((Vec3::ZERO, 0.0), |v| (v.p, px.radius)))
            .collect();
        let grid = HashGrid::build(&points);
        let grid_s = t0.elapsed().as_secs_f64();
        let cx = DepositContext {
            vps: &self.vps,
            vp_choices: &self.vp_choices,
            settings,
            layers,
        };
        let record = self.records.is_some();
        let n = settings.photons;
        let (mut spare, mut pool) = (spare, pool);
        let traced = AtomicU64::new(0);
        let report = |k: u64| progress(traced.fetch_add(k, Ordering::Relaxed) + k);
        spare.resize_with(CHUNKS as usize, RecordBlock::default);
        pool.resize_with(CHUNKS as usize, DepositChunk::default);
        let chunks: Vec<Option<(DepositChunk, RecordBlock)>> = pool
            .into_par_iter()
            .zip(spare)
            .enumerate()
            .map(|(c, (mut out, mut block))| {
                let c = c as u64;
                out.clear();
                let mut path = PhotonPath::new();
                let (begin, end) = (n * c / CHUNKS, n * (c + 1) / CHUNKS);
                block.reset(it, end - begin);
                for k in begin..end {
                    if (k - begin) % CANCEL_CHECK == 0 {
                        if k > begin {
                            report(CANCEL_CHECK);
                        }
                        if cancel.load(Ordering::Relaxed) {
                            return None;
                        }
                    }
                    let mut rng = Pcg32::for_sample(seed ^ PHOTON_STREAM, k, 2 * it as u64 + 1);
                    let mut deposit = |ph: &Photon| {
                        let mut memo: Option<ClassMemo> = None;
                        let mut matches = [None, None];
                        for gp in grid.candidates(ph.p) {
                            if (gp.p - ph.p).length_squared() <= gp.r2 {
                                deposit_at(&cx, ph, gp.index, &mut memo, &mut matches, &mut out);
                            }
                        }
                    };
                    trace_photon(
                        scene,
                        settings,
                        layers,
                        edits,
                        &mut rng,
                        &mut path,
                        &mut deposit,
                    );
                    if record {
                        let n = path.prefix.len();
                        block.push_path(
                            &path.vertices[..n],
                            &path.powers[..n],
                            path.prefix.as_slice(),
                            path.landed,
                        );
                    }
                }
                let last = (end - begin) % CANCEL_CHECK;
                report(if last == 0 && end > begin {
                    CANCEL_CHECK
                } else {
                    last
                });
                Some((out, block))
            })
            .collect();
        let mut deposits = Deposits {
            chunks: Vec::with_capacity(CHUNKS as usize),
        };
        let mut blocks = vec![];
        for c in chunks {
            let (d, b) = c?;
            deposits.chunks.push(d);
            if record {
                blocks.push(b);
            }
        }
        Some((deposits, blocks, grid_s))
    }
}
