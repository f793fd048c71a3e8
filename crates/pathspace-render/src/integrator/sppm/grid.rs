//! A uniform hash grid over visible points (pbrt-v4 §Stochastic Progressive Photon Mapping):
//! each point is entered in every cell its search sphere overlaps; entries are sorted by cell,
//! so the grid is a deterministic function of the points whatever the thread count. Entries
//! carry the point's position and squared radius, so that the range test of a photon touches
//! only the cell's own contiguous memory; a photon tests four of them with one set of SIMD
//! operations.

use super::counting::{KeyRanges, SortScratch, split_mut};
use arrayvec::ArrayVec;
use pathspace_math::glam::{Mat4, Vec4};
use pathspace_math::{Bounds3, Vec3, prefetch};
use rayon::prelude::*;

/// Cells → visible points, in compressed rows. Its storage is kept from build to build.
#[derive(Default)]
pub struct HashGrid {
    origin: Vec3,
    inv_cell: f32,
    size: usize,
    starts: Vec<u32>,
    /// Bit b: bucket b has entries. A photon's landing test reads this (16 KB for 65k
    /// points, which stays in the first-level cache) rather than the row starts (512 KB).
    occupied: Vec<u64>,
    /// Entry positions and squared radii (x, y, z, r²), in bucket order, followed by `PAD`
    /// entries, so that the four entries from any one are in bounds (lanes past a bucket's
    /// end are masked out; the padding also lies beyond every search radius). (By
    /// axis, in four arrays, the test needs no transpose, but the build's scattered writes
    /// touch four times the cache lines; it cost more than the test saved.)
    points: Vec<Vec4>,
    /// The entries' pixel indices.
    index: Vec<u32>,
    /// Per part of the points, in point order: the buckets each point's search sphere
    /// overlaps, and parallel to them the point.
    pairs: Vec<(Vec<u32>, Vec<u32>)>,
    /// The sort's storage.
    scratch: SortScratch,
    /// Whether the CPU has AVX2: a photon then tests eight entries at once (read only on
    /// x86-64).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    avx2: bool,
}

/// Entries past the last one: an 8-wide load from the last entry reads seven more.
const PAD: usize = 7;

/// Parts the points are split into to find their buckets in parallel (a fixed number: the
/// entries' order must not depend on the thread count).
const PARTS: usize = 16;

/// ⌊x⌋ as an integer, saturating like `x.floor() as i32`, without a call to libm's `floorf`
/// (which x86-64 without SSE 4.1 cannot inline).
#[inline]
fn floor(x: f32) -> i32 {
    let t = x as i32;
    t.saturating_sub((x < t as f32) as i32)
}

/// The bucket of cell `c` among `size` (a power of two: a mask, not a division, which cost
/// more than the rest of a point's entry). Which buckets collide changes only what a photon
/// tests, never what it finds: a point is entered in every bucket of the cells its sphere
/// overlaps.
fn hash(c: [i32; 3], size: usize) -> usize {
    let h = (c[0] as u32).wrapping_mul(73_856_093)
        ^ (c[1] as u32).wrapping_mul(19_349_663)
        ^ (c[2] as u32).wrapping_mul(83_492_791);
    h as usize & (size - 1)
}

impl HashGrid {
    /// Rebuild over points `p` with radii `r` (points with radius 0 are left out), reusing
    /// the storage. Every step runs in parallel and yields what a serial build in point
    /// order would: the grid is a function of the points alone, whatever the thread count.
    pub fn rebuild(&mut self, points: &[(Vec3, f32)]) {
        // Bounds and the largest radius, per part and then over the parts in order (min and
        // max are exact, so this is what one pass in point order gives).
        let n = points.len();
        let part = |k: usize| n * k / PARTS..n * (k + 1) / PARTS;
        let live = |i: usize| Some(points[i]).filter(|(_, r)| *r > 0.0);
        let (bounds, max_r, live_n) = (0..PARTS)
            .into_par_iter()
            .map(|k| {
                part(k).filter_map(live).fold(
                    (Bounds3::EMPTY, 0.0f32, 0usize),
                    |(b, m, c), (p, r)| {
                        let ball = Bounds3::new(p - Vec3::splat(r), p + Vec3::splat(r));
                        (b.union(ball), m.max(r), c + 1)
                    },
                )
            })
            .collect::<Vec<_>>()
            .into_iter()
            .fold((Bounds3::EMPTY, 0.0f32, 0usize), |a, b| {
                (a.0.union(b.0), a.1.max(b.1), a.2 + b.2)
            });
        self.avx2 = avx2();
        let size = (2 * live_n).max(1).next_power_of_two();
        let cell = (2.0 * max_r).max(1e-6);
        self.origin = if bounds.is_empty() {
            Vec3::ZERO
        } else {
            bounds.min
        };
        self.inv_cell = 1.0 / cell;
        self.size = size;
        // (bucket, point) pairs, part by part in point order. A point's cells that hash alike
        // are entered once (else a photon there would count twice for it).
        let mut pairs = std::mem::take(&mut self.pairs);
        pairs.resize_with(PARTS, Default::default);
        pairs
            .par_iter_mut()
            .enumerate()
            .for_each(|(k, (buckets, owners))| {
                buckets.clear();
                owners.clear();
                for (i, (p, r)) in part(k).filter_map(|i| Some(i).zip(live(i))) {
                    let (lo, hi) = (
                        self.cell_of(p - Vec3::splat(r)),
                        self.cell_of(p + Vec3::splat(r)),
                    );
                    // A ball no wider than a cell overlaps at most 3 cells per axis.
                    let mut cells: ArrayVec<u32, 27> = ArrayVec::new();
                    'all: for z in lo[2]..=hi[2] {
                        for y in lo[1]..=hi[1] {
                            for x in lo[0]..=hi[0] {
                                let h = hash([x, y, z], size) as u32;
                                if !cells.contains(&h) && cells.try_push(h).is_err() {
                                    break 'all;
                                }
                            }
                        }
                    }
                    buckets.extend_from_slice(&cells);
                    owners.resize(owners.len() + cells.len(), i as u32);
                }
            });
        // A counting sort of the pairs by bucket, in point order.
        let sort = KeyRanges::new(size);
        let plan = sort.plan(&mut self.scratch, pairs.iter().map(|p| &p.0[..]).collect());
        let n = plan.total;
        // Padding, read only by masked lanes: far away, with a negative squared radius.
        self.points.clear();
        self.points
            .resize(n + PAD, Vec4::new(f32::MAX, f32::MAX, f32::MAX, -1.0));
        self.index.clear();
        self.index.resize(n + PAD, 0);
        let parts = split_mut(&mut self.points[..n], &plan.slots)
            .into_iter()
            .zip(split_mut(&mut self.index[..n], &plan.slots))
            .collect();
        sort.place(&plan, &mut self.starts, parts, |(pts, idx), e, (s, i)| {
            let point = pairs[s].1[i];
            let (p, r) = points[point as usize];
            (pts[e], idx[e]) = (p.extend(r * r), point);
        });
        let starts = &self.starts;
        self.occupied.clear();
        self.occupied.resize(size.div_ceil(64), 0);
        self.occupied
            .par_iter_mut()
            .enumerate()
            .for_each(|(w, bits)| {
                for b in 64 * w..(64 * w + 64).min(size) {
                    *bits |= u64::from(starts[b] < starts[b + 1]) << (b % 64);
                }
            });
        self.pairs = pairs;
    }

    /// The cell of `p`.
    fn cell_of(&self, p: Vec3) -> [i32; 3] {
        let c = (p - self.origin) * self.inv_cell;
        [floor(c.x), floor(c.y), floor(c.z)]
    }

    /// The bucket of the cell of `p`, or `None` when no visible point is entered there.
    #[inline]
    pub fn bucket(&self, p: Vec3) -> Option<u32> {
        let h = hash(self.cell_of(p), self.size);
        (self.occupied[h / 64] >> (h % 64) & 1 != 0).then_some(h as u32)
    }

    /// Prefetch bucket `b`'s range in the row starts (for a lookup two steps ahead).
    #[inline(always)]
    pub fn prefetch_start(&self, b: u32) {
        prefetch(&self.starts[b as usize]);
    }

    /// Prefetch the first entries of bucket `b` (for a lookup one step ahead; reads its row
    /// start, which [`HashGrid::prefetch_start`] brought into the cache).
    #[inline(always)]
    pub fn prefetch_entries(&self, b: u32) {
        let start = self.starts[b as usize] as usize;
        prefetch(&self.points[start]);
        prefetch(&self.index[start]);
    }

    /// Call `f` with the pixel index of every visible point entered in bucket `b` whose
    /// search sphere holds `p` (|point − p|² ≤ r²), in entry order.
    #[inline]
    pub fn for_each_within(&self, b: u32, p: Vec3, mut f: impl FnMut(u32)) {
        let (start, end) = (
            self.starts[b as usize] as usize,
            self.starts[b as usize + 1] as usize,
        );
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is true only where `rebuild` found the CPU to have AVX2, the
            // feature `within_avx2` is compiled for.
            unsafe { self.within_avx2(start, end, p, &mut f) };
            return;
        }
        self.within_sse(start, end, p, &mut f);
    }

    /// [`HashGrid::for_each_within`] over entries `start..end`, four at a time.
    #[inline(always)]
    fn within_sse(&self, start: usize, end: usize, p: Vec3, f: &mut impl FnMut(u32)) {
        let (px, py, pz) = (Vec4::splat(p.x), Vec4::splat(p.y), Vec4::splat(p.z));
        let n = end - start;
        // In bounds as in `within_avx2`.
        let (points, index) = (&self.points[start..end + PAD], &self.index[start..end]);
        let mut j = 0;
        while j < n {
            // Four entries as columns; transposed, the rows are x, y, z and r² by lane.
            let &[e0, e1, e2, e3] = <&[Vec4; 4]>::try_from(&points[j..j + 4]).expect("four");
            let m = Mat4::from_cols(e0, e1, e2, e3).transpose();
            let (dx, dy, dz) = (m.x_axis - px, m.y_axis - py, m.z_axis - pz);
            // The same sum, in the same order, as `Vec3::length_squared`.
            let d2 = dx * dx + dy * dy + dz * dz;
            each_hit(d2.cmple(m.w_axis).bitmask(), 4, &index[j..], f);
            j += 4;
        }
    }

    /// [`HashGrid::for_each_within`] over entries `start..end`, eight at a time: the same
    /// sums in the same order, so the same points in the same order.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn within_avx2(&self, start: usize, end: usize, p: Vec3, f: &mut impl FnMut(u32)) {
        use std::arch::x86_64::*;
        let (px, py, pz) = (
            _mm256_set1_ps(p.x),
            _mm256_set1_ps(p.y),
            _mm256_set1_ps(p.z),
        );
        let n = end - start;
        // `PAD` entries follow the last one, so that every 8 entries from one in the range
        // are in bounds: one bounds check per register, not eight.
        let (points, index) = (&self.points[start..end + PAD], &self.index[start..end]);
        let mut j = 0;
        while j < n {
            let e: &[Vec4; 8] = points[j..j + 8].try_into().expect("eight entries");
            let e = e.map(__m128::from);
            // Entries k and k + 4 share a register; a 4×4 transpose within each 128-bit half
            // (as `_MM_TRANSPOSE4_PS`) gives x, y, z and r² of entries 0–7 by lane.
            let row = |k: usize| _mm256_set_m128(e[k + 4], e[k]);
            let (r0, r1, r2, r3) = (row(0), row(1), row(2), row(3));
            let (t0, t1) = (_mm256_unpacklo_ps(r0, r1), _mm256_unpacklo_ps(r2, r3));
            let (t2, t3) = (_mm256_unpackhi_ps(r0, r1), _mm256_unpackhi_ps(r2, r3));
            let x = _mm256_shuffle_ps::<0x44>(t0, t1);
            let y = _mm256_shuffle_ps::<0xee>(t0, t1);
            let z = _mm256_shuffle_ps::<0x44>(t2, t3);
            let rr = _mm256_shuffle_ps::<0xee>(t2, t3);
            let (dx, dy, dz) = (
                _mm256_sub_ps(x, px),
                _mm256_sub_ps(y, py),
                _mm256_sub_ps(z, pz),
            );
            let d2 = _mm256_add_ps(
                _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)),
                _mm256_mul_ps(dz, dz),
            );
            let hit = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(d2, rr)) as u32;
            each_hit(hit, 8, &index[j..], f);
            j += 8;
        }
    }
}

/// Call `f` with the pixel index of each entry of `index` (the bucket's entries from the
/// register's first on) whose lane is set in `hit`, of a register of `lanes` entries: lanes
/// past the bucket's end, which read the next bucket's entries or the padding, are left out.
#[inline(always)]
fn each_hit(mut hit: u32, lanes: usize, index: &[u32], f: &mut impl FnMut(u32)) {
    if index.len() < lanes {
        hit &= (1 << index.len()) - 1;
    }
    while hit != 0 {
        let lane = hit.trailing_zeros() as usize;
        hit &= hit - 1;
        f(index[lane]);
    }
}

/// Whether this CPU can run the 8-wide entry test (std caches the answer).
fn avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    return is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

#[cfg(test)]
mod tests {
    use super::{HashGrid, floor, hash};
    use pathspace_math::{Pcg32, Vec3};

    /// Points of all sizes (none, tiny, one larger than the rest), some sharing positions.
    fn points(n: usize) -> Vec<(Vec3, f32)> {
        let mut rng = Pcg32::new(11, 3);
        (0..n)
            .map(|i| {
                let p = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 4.0 - 2.0;
                let r = match i % 7 {
                    0 => 0.0,
                    1 => 1e-4,
                    _ if i == 500 => 0.9,
                    _ => 0.02 + 0.1 * rng.next_f32(),
                };
                (if i % 11 == 5 { Vec3::splat(0.5) } else { p }, r)
            })
            .collect()
    }

    /// Every point whose sphere holds a position is found once, from that position's
    /// bucket, and no other (brute force over all points).
    #[test]
    fn finds_exactly_the_points_whose_spheres_hold_a_position() {
        let pts = points(3000);
        let mut grid = HashGrid::default();
        // A rebuild reuses the storage of a larger grid.
        grid.rebuild(&points(5000));
        grid.rebuild(&pts);
        let mut rng = Pcg32::new(5, 9);
        let mut found_some = 0;
        for k in 0..4000 {
            let q = if k % 5 == 0 {
                // On and near the points themselves.
                pts[k % pts.len()].0 + Vec3::splat(0.01 * rng.next_f32())
            } else {
                Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 4.4 - 2.2
            };
            let mut expected: Vec<u32> = (0..pts.len() as u32)
                .filter(|&i| {
                    let (p, r) = pts[i as usize];
                    r > 0.0 && (p - q).length_squared() <= r * r
                })
                .collect();
            // The occupancy bits say exactly which buckets have entries.
            let h = hash(grid.cell_of(q), grid.size);
            let has_entries = grid.starts[h] < grid.starts[h + 1];
            assert_eq!(grid.bucket(q), has_entries.then_some(h as u32), "query {q}");
            let mut found = vec![];
            if let Some(b) = grid.bucket(q) {
                grid.for_each_within(b, q, |i| found.push(i));
            }
            found.sort();
            expected.sort();
            assert_eq!(found, expected, "query {q}");
            found_some += !found.is_empty() as usize;
        }
        assert!(found_some > 500, "{found_some}");
    }

    /// The 8-wide test finds the same points in the same order as the 4-wide one, over
    /// ranges of entries that end at every offset within a register, with the queries at
    /// entries just past a range's end (which neither may report).
    #[test]
    fn both_entry_tests_find_the_same_points_in_the_same_order() {
        let pts = points(3000);
        let mut grid = HashGrid::default();
        grid.rebuild(&pts);
        if !grid.avx2 {
            eprintln!("no AVX2 on this CPU: the 4-wide test is the only one");
            return;
        }
        let n = grid.index.len() - super::PAD;
        let mut rng = Pcg32::new(7, 1);
        let mut compared = 0;
        for k in 0..4000 {
            let start = (rng.next_f32() * n as f32) as usize % n;
            let end = (start + k % 41).min(n);
            // On an entry past the end, on one in the range, or anywhere.
            let on = match k % 3 {
                0 => end + k % 9,
                1 => start + k % (end - start).max(1),
                _ => n,
            };
            let q = match grid.points.get(on) {
                Some(e) if on < n => e.truncate(),
                _ => Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 4.4 - 2.2,
            };
            let (mut wide, mut narrow) = (vec![], vec![]);
            // SAFETY: the CPU has AVX2 (`grid.avx2`).
            unsafe { grid.within_avx2(start, end, q, &mut |i| wide.push(i)) };
            grid.within_sse(start, end, q, &mut |i| narrow.push(i));
            assert_eq!(wide, narrow, "entries {start}..{end}, query {q}");
            let inside: Vec<u32> = (start..end)
                .filter(|&e| {
                    let p = grid.points[e];
                    (p.truncate() - q).length_squared() <= p.w
                })
                .map(|e| grid.index[e])
                .collect();
            assert_eq!(narrow, inside, "entries {start}..{end}, query {q}");
            compared += !wide.is_empty() as usize;
        }
        assert!(compared > 500, "{compared}");
    }

    /// The grid is the same whatever the thread count that builds it.
    #[test]
    fn the_grid_does_not_depend_on_the_thread_count() {
        let pts = points(20_000);
        let build = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut g = HashGrid::default();
                g.rebuild(&pts);
                g
            })
        };
        let one = build(1);
        for threads in [2, 3, 7] {
            let g = build(threads);
            assert_eq!(g.starts, one.starts, "{threads} threads");
            assert_eq!(g.index, one.index, "{threads} threads");
            let bits = |g: &HashGrid| {
                g.points
                    .iter()
                    .map(|e| e.to_array().map(f32::to_bits))
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&g), bits(&one), "{threads} threads");
        }
    }

    #[test]
    fn floor_agrees_with_the_library_floor() {
        for x in [
            0.0f32,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.999_999_8,
            -2.999_999_8,
            1e9,
            -1e9,
            3e9,
            -3e9,
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            8_388_609.0,
            -8_388_609.0,
            1e-30,
            -1e-30,
        ] {
            assert_eq!(floor(x), x.floor() as i32, "{x}");
        }
    }
}
