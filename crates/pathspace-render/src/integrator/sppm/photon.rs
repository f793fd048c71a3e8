//! The photon pass: light paths traced from lights chosen by power, each carrying its token
//! prefix and the layers' automaton state; every diffuse or glossy vertex is kept as a landing,
//! and a round's landings are then offered to the visible points around them (`deposit`).

use super::deposit::{
    DepositChunk, DepositContext, Deposits, EyeProxies, Landings, SpaceKey, deposit_sorted,
};
use super::records::RecordBlock;
use super::{Sppm, SppmSettings};
use crate::edit_state::EditState;
use crate::integrator::walk::{Next, SubPath, Vertex};
use crate::layers::{Layers, light_token};
use crate::scene::RenderScene;
use pathspace_edit::FrameEdits;
use pathspace_math::ray::spawn_ray;
use pathspace_math::{Pcg32, Ray, Rgb, Vec3};
use pathspace_paths::{Direction, Event, Kind, MAX_PATH, MatchState, PathPrefix, Token};
use pathspace_scene::ObjectId;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// A photon at a diffuse or glossy vertex, as the visible points around it take it.
#[derive(Clone, Copy)]
pub struct PhotonHit {
    /// Where it is.
    pub p: Vec3,
    /// Unit direction back towards where it came from.
    pub wi: Vec3,
    /// 1 / |cos θ| between `wi` and the geometric normal where it landed (photons land per
    /// unit of geometric area; kept instead of the normal: the deposit needs nothing else
    /// of it, and the landings are copied when sorted).
    pub inv_cos: f32,
    /// The object it landed on, when it landed on a proxy ([`PhotonHit::ORIGINAL`]: on an
    /// original). Not an `Option`, which would take eight bytes: a landing is then one
    /// cache line.
    pub on_proxy: ObjectId,
    /// Power arriving.
    pub power: Rgb,
    /// Segments from the light to here.
    pub segments: u32,
    /// The layers' state after the vertices before this one.
    pub state: Option<MatchState>,
}

impl PhotonHit {
    /// [`PhotonHit::on_proxy`] of a photon that landed on an original (no object has this id).
    pub const ORIGINAL: ObjectId = ObjectId(u32::MAX);
}

/// A photon at a vertex, as offered to the visible points.
pub struct Photon<'a, 'b> {
    /// Where and how it landed.
    pub hit: PhotonHit,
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
                hit: PhotonHit {
                    p: si.p,
                    wi: si.wo,
                    inv_cos: 1.0 / si.wo.dot(si.ng).abs().max(1e-8),
                    on_proxy: if si.rep != 0 {
                        si.object
                    } else {
                        PhotonHit::ORIGINAL
                    },
                    power: arriving,
                    segments: depth,
                    state: walk.class.map(|c| c.state),
                },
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

/// Fixed number of photon chunks per round (deterministic merge order).
pub(super) const CHUNKS: u64 = 16;
/// Most photons traced before their landings deposit (bounds the memory they take).
const ROUND: u64 = 1 << 16;
/// Photons between cancellation checks.
const CANCEL_CHECK: u64 = 1024;
/// Distinguishes photon streams from eye-pass streams of the same seed.
const PHOTON_STREAM: u64 = 0x5eed_0f07_f07e_0000;

impl Sppm {
    /// Trace this iteration's photons against its visible points, writing records into the
    /// `spare` blocks and deposits into `pool` (storage reused from earlier iterations);
    /// `None` when cancelled. `progress` hears the photons traced so far, from the tracing
    /// threads, at every cancellation check. Returns the deposits, the
    /// record blocks (with a record budget), and the times of the grid build and of the
    /// deposits (seconds).
    pub(super) fn photon_pass(
        &self,
        cancel: &AtomicBool,
        progress: &(dyn Fn(u64) + Sync),
        mut spare: Vec<RecordBlock>,
        mut pool: Deposits,
    ) -> Option<(Deposits, Vec<RecordBlock>, (f64, f64))> {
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
        let mut grid = std::mem::take(&mut pool.grid);
        grid.rebuild(&points);
        let grid_s = t0.elapsed().as_secs_f64();
        let table = &scene.proxies;
        let vp_proxies: Vec<_> = match edits.filter(|_| !table.is_empty()) {
            None => vec![],
            // The points' positions, not the visible points (16 MB), are read here.
            Some(frame) => (points.par_iter().zip(&self.vp_choices))
                .map(|(&(p, _), c)| EyeProxies {
                    needs: c.needs(table),
                    regions: frame.regions_at(Direction::FromLight, p),
                })
                .collect(),
        };
        let cx = DepositContext {
            vps: &self.vps,
            vp_choices: &self.vp_choices,
            vp_proxies: &vp_proxies,
            table,
            settings,
            layers,
        };
        let record = self.records.is_some();
        let n = settings.photons;
        let traced = AtomicU64::new(0);
        let report = |k: u64| progress(traced.fetch_add(k, Ordering::Relaxed) + k);
        // Photons go in rounds of at most ROUND, which bounds the landings kept; each round's
        // CHUNKS trace in parallel, then its landings deposit in space order.
        let rounds = n.div_ceil(ROUND).max(1);
        spare.resize_with(CHUNKS as usize, RecordBlock::default);
        for block in &mut spare {
            block.reset(it, 0);
        }
        let Deposits {
            chunks: mut pool,
            landings: mut batch,
            mut sorted,
            mut sort,
            linked_capacity,
            ..
        } = pool;
        pool.resize_with((CHUNKS * rounds) as usize, DepositChunk::default);
        batch.resize_with(CHUNKS as usize, Landings::default);
        // The edit states borrow this pass's scene, so their storage cannot be kept; it is
        // reserved at the size the last pass reached instead (growing it from nothing each
        // pass copied every state about log2(n) times).
        let mut linked: Vec<Vec<EditState>> = (0..CHUNKS as usize)
            .map(|c| Vec::with_capacity(linked_capacity.get(c).copied().unwrap_or(0)))
            .collect();
        let space = SpaceKey::new(scene.center, scene.radius);
        let mut deposit_s = 0.0;
        for r in 0..rounds {
            let (round, m) = (n * r / rounds, n * (r + 1) / rounds - n * r / rounds);
            let traced_all = batch
                .par_iter_mut()
                .zip(linked.par_iter_mut())
                .zip(spare.par_iter_mut())
                .enumerate()
                .map(|(c, ((landings, states), block))| {
                    let c = c as u64;
                    landings.clear();
                    states.clear();
                    let mut path = PhotonPath::new();
                    let (begin, end) = (round + m * c / CHUNKS, round + m * (c + 1) / CHUNKS);
                    block.emitted += end - begin;
                    for k in begin..end {
                        if (k - begin) % CANCEL_CHECK == 0 {
                            if k > begin {
                                report(CANCEL_CHECK);
                            }
                            if cancel.load(Ordering::Relaxed) {
                                return false;
                            }
                        }
                        let mut rng = Pcg32::for_sample(seed ^ PHOTON_STREAM, k, 2 * it as u64 + 1);
                        trace_photon(
                            scene,
                            settings,
                            layers,
                            edits,
                            &mut rng,
                            &mut path,
                            &mut |ph| {
                                let Some(bucket) = grid.bucket(ph.hit.p) else {
                                    return;
                                };
                                let key = space.of(ph.hit.p);
                                landings.push(ph.hit, bucket, key, ph.linked, states);
                            },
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
                    true
                })
                .all(|done| done);
            if !traced_all {
                return None;
            }
            let parts = &mut pool[(r * CHUNKS) as usize..((r + 1) * CHUNKS) as usize];
            let t = Instant::now();
            deposit_sorted(&grid, &cx, &batch, &linked, (&mut sort, &mut sorted), parts);
            deposit_s += t.elapsed().as_secs_f64();
        }
        let deposits = Deposits {
            chunks: pool,
            landings: batch,
            sorted,
            sort,
            grid,
            linked_capacity: linked.iter().map(Vec::capacity).collect(),
        };
        let blocks = if record { spare } else { vec![] };
        Some((deposits, blocks, (grid_s, deposit_s)))
    }
}
