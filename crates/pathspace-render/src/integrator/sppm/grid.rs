//! A uniform hash grid over visible points (pbrt-v4 §Stochastic Progressive Photon Mapping):
//! each point is entered in every cell its search sphere overlaps; entries are sorted by cell,
//! so the grid is a deterministic function of the points whatever the thread count.

use pathspace_math::{Bounds3, Vec3};
use rayon::prelude::*;

/// Cells → visible point indices, in compressed rows.
pub struct HashGrid {
    origin: Vec3,
    inv_cell: f32,
    size: usize,
    starts: Vec<u32>,
    entries: Vec<u32>,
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
        let live: Vec<usize> = (0..points.len()).filter(|&i| points[i].1 > 0.0).collect();
        let bounds = live.iter().fold(Bounds3::EMPTY, |b, &i| {
            b.union(Bounds3::new(
                points[i].0 - Vec3::splat(points[i].1),
                points[i].0 + Vec3::splat(points[i].1),
            ))
        });
        let max_r = live.iter().map(|&i| points[i].1).fold(0.0f32, f32::max);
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
            entries: vec![],
        };
        // Cell entries built and sorted in parallel; (cell, point) pairs are unique, so the
        // sorted order, and the grid, do not depend on the thread count.
        let mut pairs: Vec<(u32, u32)> = live
            .par_iter()
            .flat_map_iter(|&i| {
                let (p, r) = points[i];
                let (lo, hi) = (g.cell_of(p - Vec3::splat(r)), g.cell_of(p + Vec3::splat(r)));
                (lo[2]..=hi[2]).flat_map(move |z| {
                    (lo[1]..=hi[1]).flat_map(move |y| {
                        (lo[0]..=hi[0]).map(move |x| (hash([x, y, z], size) as u32, i as u32))
                    })
                })
            })
            .collect();
        pairs.par_sort_unstable();
        for &(h, _) in &pairs {
            g.starts[h as usize + 1] += 1;
        }
        for i in 0..size {
            g.starts[i + 1] += g.starts[i];
        }
        g.entries = pairs.into_iter().map(|(_, i)| i).collect();
        g
    }

    fn cell_of(&self, p: Vec3) -> [i32; 3] {
        let c = (p - self.origin) * self.inv_cell;
        [c.x.floor() as i32, c.y.floor() as i32, c.z.floor() as i32]
    }

    /// Visible points whose cell list includes the cell of `p` (candidates; test the radius).
    #[inline]
    pub fn candidates(&self, p: Vec3) -> &[u32] {
        let h = hash(self.cell_of(p), self.size);
        &self.entries[self.starts[h] as usize..self.starts[h + 1] as usize]
    }
}
