//! A uniform hash grid over visible points (pbrt-v4 §Stochastic Progressive Photon Mapping):
//! each point is entered in every cell its search sphere overlaps; entries are sorted by cell,
//! so the grid is a deterministic function of the points whatever the thread count. Entries
//! carry the point's position and squared radius, so that the range test of a photon touches
//! only the cell's own contiguous memory; a photon tests four of them with one set of SIMD
//! operations.

use arrayvec::ArrayVec;
use pathspace_math::glam::{Mat4, Vec4};
use pathspace_math::{Bounds3, Vec3};
use rayon::prelude::*;

/// Cells → visible points, in compressed rows.
pub struct HashGrid {
    origin: Vec3,
    inv_cell: f32,
    size: usize,
    starts: Vec<u32>,
    /// Entry positions and squared radii (x, y, z, r²), in bucket order, followed by `PAD`
    /// entries, so that the four entries from any one are in bounds (lanes past a bucket's
    /// end are masked out; the padding also lies beyond every search radius). (By
    /// axis, in four arrays, the test needs no transpose, but the build's scattered writes
    /// touch four times the cache lines; it cost more than the test saved.)
    points: Vec<Vec4>,
    /// The entries' pixel indices.
    index: Vec<u32>,
}

/// Entries past the last one: a 4-wide load from the last entry reads three more.
const PAD: usize = 3;

/// ⌊x⌋ as an integer, saturating like `x.floor() as i32`, without a call to libm's `floorf`
/// (which x86-64 without SSE 4.1 cannot inline).
#[inline]
fn floor(x: f32) -> i32 {
    let t = x as i32;
    t.saturating_sub((x < t as f32) as i32)
}

fn hash(c: [i32; 3], size: usize) -> usize {
    let h = (c[0] as u32).wrapping_mul(73_856_093)
        ^ (c[1] as u32).wrapping_mul(19_349_663)
        ^ (c[2] as u32).wrapping_mul(83_492_791);
    h as usize % size
}

impl HashGrid {
    /// Build over points `p` with radii `r` (points with radius 0 are left out).
    pub fn build(points: &[(Vec3, f32)]) -> Self {
        let live: Vec<u32> = (0..points.len() as u32)
            .filter(|&i| points[i as usize].1 > 0.0)
            .collect();
        let bounds = live.iter().fold(Bounds3::EMPTY, |b, &i| {
            let (p, r) = points[i as usize];
            b.union(Bounds3::new(p - Vec3::splat(r), p + Vec3::splat(r)))
        });
        let max_r = live
            .iter()
            .map(|&i| points[i as usize].1)
            .fold(0.0f32, f32::max);
        let size = (2 * live.len()).max(1);
        let cell = (2.0 * max_r).max(1e-6);
        let origin = if bounds.is_empty() {
            Vec3::ZERO
        } else {
            bounds.min
        };
        let mut g = HashGrid {
            origin,
            inv_cell: 1.0 / cell,
            size,
            starts: vec![0; size + 1],
            points: vec![],
            index: vec![],
        };
        // (cell, point) pairs in point order, then a counting sort by cell: the grid is a
        // function of the points alone, whatever the thread count. A point's cells that hash
        // alike are entered once (else a photon there would count twice for it).
        let pairs: Vec<(u32, u32)> = live
            .par_iter()
            .flat_map_iter(|&i| {
                let (p, r) = points[i as usize];
                let (lo, hi) = (g.cell_of(p - Vec3::splat(r)), g.cell_of(p + Vec3::splat(r)));
                let all = (lo[2]..=hi[2]).flat_map(move |z| {
                    (lo[1]..=hi[1]).flat_map(move |y| {
                        (lo[0]..=hi[0]).map(move |x| hash([x, y, z], size) as u32)
                    })
                });
                // A ball no wider than a cell overlaps at most 3 cells per axis.
                let mut cells: ArrayVec<u32, 27> = ArrayVec::new();
                for h in all {
                    if !cells.contains(&h) && cells.try_push(h).is_err() {
                        break;
                    }
                }
                cells.into_iter().map(move |h| (h, i))
            })
            .collect();
        for &(h, _) in &pairs {
            g.starts[h as usize + 1] += 1;
        }
        for i in 0..size {
            g.starts[i + 1] += g.starts[i];
        }
        let mut cursor = g.starts.clone();
        // Padding, read only by masked lanes: far away, with a negative squared radius.
        let n = pairs.len() + PAD;
        g.points = vec![Vec4::new(f32::MAX, f32::MAX, f32::MAX, -1.0); n];
        g.index = vec![0; n];
        for &(h, i) in &pairs {
            let (p, r) = points[i as usize];
            let slot = &mut cursor[h as usize];
            let e = *slot as usize;
            (g.points[e], g.index[e]) = (p.extend(r * r), i);
            *slot += 1;
        }
        g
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
        (self.starts[h] < self.starts[h + 1]).then_some(h as u32)
    }

    /// Call `f` with the pixel index of every visible point entered in bucket `b` whose
    /// search sphere holds `p` (|point − p|² ≤ r²), in entry order.
    #[inline]
    pub fn for_each_within(&self, b: u32, p: Vec3, mut f: impl FnMut(u32)) {
        let (start, end) = (
            self.starts[b as usize] as usize,
            self.starts[b as usize + 1] as usize,
        );
        let (px, py, pz) = (Vec4::splat(p.x), Vec4::splat(p.y), Vec4::splat(p.z));
        for i in (start..end).step_by(4) {
            // Four entries as columns; transposed, the rows are x, y, z and r² by lane.
            let [e0, e1, e2, e3] = [0, 1, 2, 3].map(|k| self.points[i + k]);
            let m = Mat4::from_cols(e0, e1, e2, e3).transpose();
            let (dx, dy, dz) = (m.x_axis - px, m.y_axis - py, m.z_axis - pz);
            // The same sum, in the same order, as `Vec3::length_squared`.
            let d2 = dx * dx + dy * dy + dz * dz;
            let mut hit = d2.cmple(m.w_axis).bitmask();
            if end - i < 4 {
                hit &= (1 << (end - i)) - 1;
            }
            while hit != 0 {
                let lane = hit.trailing_zeros() as usize;
                hit &= hit - 1;
                f(self.index[i + lane]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::floor;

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
