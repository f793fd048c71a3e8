//! The deposit phase of a photon pass. The landings of a batch of photons are put in space
//! order (Morton order of their positions) and then offered to the visible points around them
//! in that order, so that neighbouring landings read the same grid entries and visible points
//! while these are in cache; in photon order, each landing jumps elsewhere in the grid. The
//! order depends only on the landings, so the image depends neither on the thread count nor,
//! pixel by pixel, on other pixels' visible points.

use super::counting::{KeyRanges, SortScratch, split_mut};
use super::grid::HashGrid;
use super::photon::PhotonHit;
use super::{MatchMemo, SppmSettings, VisiblePoint};
use crate::bsdf::{LobeValues, Mode};
use crate::edit_state::EditState;
use crate::layers::{Layers, scatter_token};
use crate::proxy::{Choices, Needs, ProxyTable};
use pathspace_math::{Rgb, Vec3, prefetch};
use pathspace_paths::{Direction, RegionBits, Token};
use rayon::prelude::*;

/// A photon at a diffuse or glossy vertex, kept until the deposit phase. One cache line:
/// the sort writes each landing to a slot of its own, and at 72 bytes most slots straddled
/// two lines.
#[derive(Clone, Copy)]
#[repr(align(64))]
pub struct Landing {
    /// Where and how it landed.
    pub hit: PhotonHit,
    /// Its hash-grid bucket.
    pub bucket: u32,
    /// The light sub-path's edit state: its index in its chunk's list, and (set by the sort)
    /// the chunk in the top [`CHUNK_BITS`] bits; `u32::MAX`: none.
    pub linked: u32,
}

/// Bits of [`Landing::linked`] that hold the chunk (the photon pass's chunks per round).
const CHUNK_BITS: u32 = 4;
/// The index part of [`Landing::linked`].
const INDEX_MASK: u32 = u32::MAX >> CHUNK_BITS;

const _: () = assert!(std::mem::size_of::<Landing>() == 64);
const _: () = assert!(super::photon::CHUNKS <= 1 << CHUNK_BITS);

impl Landing {
    /// The light sub-path's edit state among each chunk's `linked` states.
    #[inline]
    fn linked<'l, 'a>(&self, linked: &'l [Vec<EditState<'a>>]) -> Option<&'l EditState<'a>> {
        let chunk = (self.linked >> (32 - CHUNK_BITS)) as usize;
        // `u32::MAX` names an index past every list (each holds fewer than 2^28 states).
        linked.get(chunk)?.get((self.linked & INDEX_MASK) as usize)
    }
}

/// The landings of one chunk of photons, in photon order.
#[derive(Default)]
pub struct Landings {
    /// The landings in buckets that hold visible points.
    pub landings: Vec<Landing>,
    /// Their places in space order ([`SpaceKey`]), parallel to `landings`.
    pub keys: Vec<u32>,
}

impl Landing {
    /// A placeholder, overwritten before it is read.
    const EMPTY: Landing = Landing {
        hit: PhotonHit {
            p: Vec3::ZERO,
            wi: Vec3::ZERO,
            inv_cos: 0.0,
            power: Rgb::ZERO,
            on_proxy: PhotonHit::ORIGINAL,
            segments: 0,
            state: None,
        },
        bucket: 0,
        linked: u32::MAX,
    };
}

impl Landings {
    /// Empty, keeping the storage.
    pub fn clear(&mut self) {
        self.landings.clear();
        self.keys.clear();
    }

    /// Keep a photon that landed in grid bucket `bucket` with space key `key`, and its
    /// sub-path's edit state (with proxies) in `states`.
    #[inline]
    pub fn push<'a>(
        &mut self,
        hit: PhotonHit,
        bucket: u32,
        key: u32,
        linked: Option<&EditState<'a>>,
        states: &mut Vec<EditState<'a>>,
    ) {
        let linked = match linked {
            Some(e) => {
                states.push(*e);
                debug_assert!(states.len() < INDEX_MASK as usize);
                states.len() as u32 - 1
            }
            None => u32::MAX,
        };
        self.keys.push(key);
        self.landings.push(Landing {
            hit,
            bucket,
            linked,
        });
    }
}

/// Deposit the landings of `batch` (chunks in photon order, with the edit states `linked`
/// of each chunk) into `out` (one chunk per part, cleared first), sorting them in `sorted`
/// with the sort's `scratch` (both kept between passes). The landings are put in space order
/// ([`SpaceKey`], then photon order), split into `out.len()` equal parts, and each part
/// deposits in parallel. A pixel's deposits thus come in an order fixed by the landings
/// alone, whatever the other visible points (an eye-side edit leaves the sums of the pixels
/// it does not touch bit-identical).
pub(super) fn deposit_sorted(
    grid: &HashGrid,
    cx: &DepositContext,
    batch: &[Landings],
    linked: &[Vec<EditState>],
    (scratch, sorted): (&mut SortScratch, &mut Vec<Landing>),
    out: &mut [DepositChunk],
) {
    sort_spatially(batch, scratch, sorted);
    let (total, parts) = (sorted.len(), out.len().max(1));
    out.par_iter_mut().enumerate().for_each(|(k, dst)| {
        dst.clear();
        let landings = &sorted[(total * k / parts)..(total * (k + 1) / parts)];
        // Software pipelining: a landing's visible points are found, and their memory
        // prefetched, one landing before its deposits are made, and its grid entries one
        // landing before that (the loads of grid entries, visible points and edit states
        // missed the cache and stalled the deposits). The order is unchanged.
        let mut found: [Vec<u32>; 2] = Default::default();
        for i in 0..=landings.len() {
            if let Some(ph) = landings.get(i + 2) {
                grid.prefetch_start(ph.bucket);
            }
            if let Some(ph) = landings.get(i + 1) {
                grid.prefetch_entries(ph.bucket);
            }
            if let Some(ph) = landings.get(i) {
                if let Some(l) = ph.linked(linked) {
                    prefetch(l);
                }
                let next = &mut found[i % 2];
                next.clear();
                grid.for_each_within(ph.bucket, ph.hit.p, |index| {
                    prefetch(&cx.vps[index as usize]);
                    if ph.linked != u32::MAX {
                        prefetch(&cx.vp_proxies[index as usize]);
                    }
                    next.push(index);
                });
            }
            let Some(ph) = i.checked_sub(1).map(|j| &landings[j]) else {
                continue;
            };
            let linked = ph
                .linked(linked)
                .map(|l| (l, l.choices.needs(cx.table), l.alive()));
            let mut memo: Option<ClassMemo> = None;
            let mut matches = [None, None];
            for &index in &found[(i + 1) % 2] {
                deposit_at(
                    cx,
                    &ph.hit,
                    linked.as_ref(),
                    index,
                    &mut memo,
                    &mut matches,
                    dst,
                );
            }
        }
    });
}

/// The landings of `batch` copied into `sorted` in space order, stable in photon order (so
/// that the deposits read them in sequence and neighbours share grid entries and visible
/// points in cache), each edit state's index marked with its chunk.
fn sort_spatially(batch: &[Landings], scratch: &mut SortScratch, sorted: &mut Vec<Landing>) {
    let sort = KeyRanges::new(SpaceKey::KEYS as usize);
    let plan = sort.plan(scratch, batch.iter().map(|c| &c.keys[..]).collect());
    sorted.clear();
    sorted.resize(plan.total, Landing::EMPTY);
    let parts = split_mut(sorted, &plan.slots);
    let mut starts = vec![];
    sort.place(&plan, &mut starts, parts, |part, slot, (c, i)| {
        let l = &batch[c].landings[i];
        part[slot] = Landing {
            linked: match l.linked {
                u32::MAX => u32::MAX,
                index => index | (c as u32) << (32 - CHUNK_BITS),
            },
            ..*l
        };
    });
}

/// Morton order over the scene's bounding cube, 2⁵ cells per axis: the key that puts
/// landings near each other in space near each other in the deposit order.
#[derive(Clone, Copy)]
pub struct SpaceKey {
    origin: Vec3,
    scale: f32,
}

impl SpaceKey {
    /// Number of keys.
    pub const KEYS: u32 = 1 << 15;

    /// Over the cube around the sphere at `center` of `radius`.
    pub fn new(center: Vec3, radius: f32) -> Self {
        let r = radius.max(1e-6);
        Self {
            origin: center - Vec3::splat(r),
            scale: 32.0 / (2.0 * r),
        }
    }

    /// The key of `p` (points outside the cube clamp to its faces).
    #[inline]
    pub fn of(&self, p: Vec3) -> u32 {
        let c = ((p - self.origin) * self.scale).clamp(Vec3::ZERO, Vec3::splat(31.0));
        spread(c.x as u32) | spread(c.y as u32) << 1 | spread(c.z as u32) << 2
    }
}

/// The low 5 bits of `x`, two zero bits between each (for interleaving three coordinates).
#[inline]
fn spread(x: u32) -> u32 {
    let mut x = x & 0x1f;
    x = (x | x << 8) & 0x0300_f00f;
    x = (x | x << 4) & 0x030c_30c3;
    (x | x << 2) & 0x0924_9249
}

/// Deposits of one range of photon landings, in deposit order: pixel and flux, and with layers, per
/// lobe of the visible point's BSDF, the flux and the mask of layers the full path matches.
#[derive(Default)]
pub struct DepositChunk {
    pixel: Vec<u32>,
    phi: Vec<Rgb>,
    lobes: Vec<[(u16, Rgb); 2]>,
}

impl DepositChunk {
    pub(super) fn clear(&mut self) {
        self.pixel.clear();
        self.phi.clear();
        self.lobes.clear();
    }
}

/// One photon pass's deposits, in a fixed chunk order, with the pass's working storage (kept
/// from pass to pass).
#[derive(Default)]
pub struct Deposits {
    /// The chunks, in deposit order.
    pub chunks: Vec<DepositChunk>,
    /// Each tracing chunk's landings.
    pub landings: Vec<Landings>,
    /// The landings in space order.
    pub sorted: Vec<Landing>,
    /// The space-order sort's storage.
    pub sort: SortScratch,
    /// The visible points' hash grid.
    pub grid: HashGrid,
    /// How many light sub-path edit states (with proxies) each tracing chunk held.
    pub linked_capacity: Vec<usize>,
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

/// A visible point's side of a deposit with proxies, found once per iteration (not per
/// deposit): what its camera path's choices need of the full path's filter matches, and the
/// light side's filter regions at the point.
#[derive(Clone, Copy, Default)]
pub(super) struct EyeProxies {
    /// What the camera path's choices need.
    pub needs: Needs,
    /// The light side's filter regions that contain the point.
    pub regions: RegionBits,
}

/// What a deposit needs besides the photon: the iteration's visible points and settings.
pub(super) struct DepositContext<'s> {
    pub vps: &'s [Option<VisiblePoint>],
    /// The camera paths' proxy choices (with proxies).
    pub vp_choices: &'s [Choices],
    /// The visible points' sides of deposits (with proxies; empty without).
    pub vp_proxies: &'s [EyeProxies],
    /// The scene's proxies.
    pub table: &'s ProxyTable,
    pub settings: &'s SppmSettings,
    pub layers: Option<&'s Layers>,
}

/// Offer photon landing `ph` (with its light sub-path's edit state `linked` and what its
/// choices need, with proxies) to the visible point of `pixel`, whose search sphere holds it.
#[inline]
fn deposit_at<'s>(
    cx: &DepositContext<'s>,
    ph: &PhotonHit,
    linked: Option<&(&EditState, Needs, u64)>,
    pixel: u32,
    memo: &mut Option<ClassMemo<'s>>,
    matches: &mut [Option<MatchMemo<'s>>; 2],
    out: &mut DepositChunk,
) {
    let (settings, layers) = (cx.settings, cx.layers);
    let Some(vp) = &cx.vps[pixel as usize] else {
        return;
    };
    // The camera sees originals only: a photon on a proxy lights a
    // visible point only where the proxy lies on its original (an
    // identity proxy), never the other surfaces near a moved copy.
    if ph.on_proxy != PhotonHit::ORIGINAL && ph.on_proxy != vp.object {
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
    let inv_cos = ph.inv_cos;
    let lobes = vp.bsdf.eval_lobes(vp.wo, wl, Mode::Radiance);
    let mut f = lobes.total() * inv_cos;
    // Proxies: each lobe's joined path is valid or not.
    let mut wlobe = [1.0f32; 2];
    if let Some(linked) = linked {
        // Most deposits (seven in ten on the caustic box with four proxies) are decided by
        // the joined picks and the light side's live filters alone: inline, without the
        // call.
        let (_, light_needs, alive) = linked;
        let eye = &cx.vp_proxies[pixel as usize];
        wlobe = match light_needs
            .join(&eye.needs)
            .map(|n| (n.decided(*alive), n.weight))
        {
            Some((Some(true), w)) => [w; 2],
            Some((Some(false), _)) => return,
            _ => match proxy_weights(cx, ph, linked, pixel, vp, &lobes, matches) {
                Some(w) => w,
                None => return,
            },
        };
        f = Rgb::ZERO;
        // An unused lobe's value is zero and adds nothing.
        for ((lobe, &fk), &w) in lobes.lobes.iter().zip(&lobes.f).zip(&wlobe) {
            if lobe.is_some() {
                f += fk * inv_cos * w;
            }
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
    for ((slot, (lobe, fl)), w) in per_lobe.iter_mut().zip(lobes.pairs()).zip(wlobe) {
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

/// Each lobe's weight of the path joined at a deposit with proxies (`None`: neither is
/// valid). Out of line: the deposits without proxies keep their registers.
#[inline(never)]
fn proxy_weights<'s>(
    cx: &DepositContext<'s>,
    ph: &PhotonHit,
    &(l, ref light_needs, alive): &(&EditState, Needs, u64),
    pixel: u32,
    vp: &'s VisiblePoint,
    lobes: &LobeValues,
    matches: &mut [Option<MatchMemo<'s>>; 2],
) -> Option<[f32; 2]> {
    // The two sub-paths' joined picks and the point's regions serve both lobes.
    let eye = &cx.vp_proxies[pixel as usize];
    let needs = match light_needs.join(&eye.needs) {
        Some(n) => n,
        None => l
            .choices
            .join(&cx.vp_choices[pixel as usize])?
            .needs(cx.table),
    };
    // Where the filters the light sub-path can still match settle validity, neither
    // lobe's full path needs matching.
    match needs.decided(alive) {
        Some(false) => return None,
        Some(true) => return Some([needs.weight; 2]),
        None => {}
    }
    let mut w = [1.0; 2];
    for k in 0..2 {
        let Some(lobe) = lobes.lobes[k] else { continue };
        let t = scatter_token(lobe, ph.wi, vp.wo_world, vp.ng, vp.object);
        w[k] = vp.proxy_weight(&needs, l, t, eye.regions, &mut matches[k]);
    }
    Some(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn space_keys_interleave_the_axes_and_clamp_outside_the_cube() {
        assert_eq!(spread(0b11111), 0b1_001_001_001_001);
        assert_eq!(spread(0b10100), 0b1_000_001_000_000);
        let k = SpaceKey::new(Vec3::ZERO, 1.0);
        // The cube [-1, 1]³ in 32 cells per axis.
        assert_eq!(k.of(Vec3::splat(-1.0)), 0);
        assert_eq!(k.of(Vec3::splat(0.99)), SpaceKey::KEYS - 1);
        assert_eq!(k.of(Vec3::new(-1.0 + 1.5 / 16.0, -1.0, -1.0)), 1);
        assert_eq!(k.of(Vec3::new(-1.0, -1.0 + 1.5 / 16.0, -1.0)), 2);
        assert_eq!(k.of(Vec3::new(-1.0, -1.0, -1.0 + 1.5 / 16.0)), 4);
        assert_eq!(k.of(Vec3::splat(-7.0)), 0);
        assert_eq!(k.of(Vec3::new(5.0, 9.0, 1e30)), SpaceKey::KEYS - 1);
        // Not finite: somewhere in the cube, not a panic.
        assert!(k.of(Vec3::splat(f32::NAN)) < SpaceKey::KEYS);
    }
}
