//! Triangle meshes in world space.

use pathspace_math::{Bounds3, Transform, Vec2, Vec3};

/// An indexed triangle mesh.
#[derive(Clone, Debug, Default)]
pub struct TriangleMesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Per-vertex shading normals (same length as `positions`), if any.
    pub normals: Option<Vec<Vec3>>,
    /// Per-vertex texture coordinates, if any.
    pub uvs: Option<Vec<Vec2>>,
    /// Vertex indices, three per triangle.
    pub indices: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// The three corners of triangle `i`.
    #[inline]
    pub fn triangle(&self, i: usize) -> [Vec3; 3] {
        let [a, b, c] = self.indices[i];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Area of triangle `i`.
    pub fn triangle_area(&self, i: usize) -> f32 {
        let [a, b, c] = self.triangle(i);
        0.5 * (b - a).cross(c - a).length()
    }

    /// Bounds of all vertices.
    pub fn bounds(&self) -> Bounds3 {
        Bounds3::from_points(self.positions.iter().copied())
    }

    /// Apply `t` to positions and normals (orientation-reversing transforms flip winding, so
    /// that geometric normals keep pointing where the transformed shading normals do).
    pub fn transform(&mut self, t: &Transform) {
        if t.is_identity() {
            return;
        }
        for p in &mut self.positions {
            *p = t.point(*p);
        }
        if let Some(ns) = &mut self.normals {
            for n in ns {
                *n = t.normal(*n).normalize_or_zero();
            }
        }
        if t.swaps_handedness() {
            for tri in &mut self.indices {
                tri.swap(1, 2);
            }
        }
    }

    /// Replace normals by angle-weighted vertex normals (Thürmer & Wüthrich 1998), as Mitsuba
    /// does for meshes without normals.
    pub fn compute_vertex_normals(&mut self) {
        let mut acc = vec![Vec3::ZERO; self.positions.len()];
        for tri in &self.indices {
            let p = tri.map(|i| self.positions[i as usize]);
            let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
            if n == Vec3::ZERO {
                continue;
            }
            for k in 0..3 {
                let e1 = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
                let e2 = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
                let angle = e1.dot(e2).clamp(-1.0, 1.0).acos();
                acc[tri[k] as usize] += n * angle;
            }
        }
        self.normals = Some(acc.into_iter().map(|n| n.normalize_or_zero()).collect());
    }

    /// Drop the shading normals when they are every triangle's face normal (a flat mesh: walls,
    /// boxes, quad lights, whose computed vertex normals are the faces' own up to rounding);
    /// the renderer then shades with the geometric normal instead of interpolating and
    /// renormalising three equal normals at every hit and light sample. Returns whether they
    /// were dropped. A zero-area triangle constrains nothing.
    pub fn drop_flat_normals(&mut self) -> bool {
        /// cos of the largest angle between a vertex normal and its face's that counts as equal
        /// (0.08°: rounding in normalising is about 1e-7).
        const SAME: f32 = 1.0 - 1e-6;
        let Some(ns) = &self.normals else {
            return false;
        };
        let flat = self.indices.iter().all(|t| {
            let [a, b, c] = t.map(|i| self.positions[i as usize]);
            let face = (b - a).cross(c - a).normalize_or_zero();
            face == Vec3::ZERO || t.iter().all(|&i| ns[i as usize].dot(face) >= SAME)
        });
        if flat {
            self.normals = None;
        }
        flat
    }

    /// Drop degenerate (zero-area or non-finite) triangles; returns how many were removed.
    pub fn remove_degenerate(&mut self) -> usize {
        let before = self.indices.len();
        let pos = &self.positions;
        self.indices.retain(|t| {
            let [a, b, c] = t.map(|i| pos[i as usize]);
            let n = (b - a).cross(c - a);
            n.is_finite() && n.length_squared() > 0.0
        });
        before - self.indices.len()
    }

    /// The unit rectangle [-1,1]² at z = 0, normal +z (Mitsuba `rectangle`).
    pub fn rectangle() -> Self {
        Self {
            positions: vec![
                Vec3::new(-1.0, -1.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(-1.0, 1.0, 0.0),
            ],
            normals: Some(vec![Vec3::Z; 4]),
            uvs: Some(vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(0.0, 1.0),
            ]),
            indices: vec![[0, 1, 2], [2, 3, 0]],
        }
    }

    /// The cube [-1,1]³ with outward face normals (Mitsuba `cube`).
    pub fn cube() -> Self {
        let mut m = Self {
            positions: vec![],
            normals: Some(vec![]),
            uvs: Some(vec![]),
            indices: vec![],
        };
        for axis in 0..3 {
            for sign in [-1.0f32, 1.0] {
                let mut n = Vec3::ZERO;
                n[axis] = sign;
                // u × (n × u) = n, so the quad below winds counter-clockwise around n.
                let mut u = Vec3::ZERO;
                u[(axis + 1) % 3] = 1.0;
                let v = n.cross(u);
                let base = m.positions.len() as u32;
                for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    m.positions.push(n + u * a + v * b);
                    m.normals.as_mut().unwrap().push(n);
                    m.uvs
                        .as_mut()
                        .unwrap()
                        .push(Vec2::new((a + 1.0) / 2.0, (b + 1.0) / 2.0));
                }
                m.indices.push([base, base + 1, base + 2]);
                m.indices.push([base + 2, base + 3, base]);
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Flat meshes lose their normals (given or computed); bent, reversed or smooth normals
    /// stay.
    #[test]
    fn only_normals_equal_to_the_faces_are_dropped() {
        let mut r = TriangleMesh::rectangle();
        assert!(r.drop_flat_normals() && r.normals.is_none());
        // Computed normals of a tilted quad (two triangles in one plane).
        let mut q = TriangleMesh::rectangle();
        q.transform(&Transform::rotate(Vec3::X, 40.0).unwrap());
        q.compute_vertex_normals();
        assert!(
            q.drop_flat_normals(),
            "computed normals of a plane are its face normal"
        );
        for bend in [1e-2f32, -1.0] {
            let mut m = TriangleMesh::rectangle();
            let ns = m.normals.as_mut().unwrap();
            ns[2] = Vec3::new(bend.abs().min(0.5), 0.0, bend.signum()).normalize();
            assert!(!m.drop_flat_normals() && m.normals.is_some(), "bend {bend}");
        }
        // A smooth mesh: the cube's corners with normals pointing out of the centre.
        let mut c = TriangleMesh::cube();
        c.normals = Some(c.positions.iter().map(|p| p.normalize()).collect());
        assert!(!c.drop_flat_normals());
        // Nothing to drop.
        let mut none = TriangleMesh::cube();
        none.normals = None;
        assert!(!none.drop_flat_normals());
    }

    #[test]
    fn cube_faces_wind_outwards() {
        let c = TriangleMesh::cube();
        assert_eq!(c.triangle_count(), 12);
        let area: f32 = (0..12).map(|i| c.triangle_area(i)).sum();
        assert!((area - 24.0).abs() < 1e-4);
        for i in 0..12 {
            let [a, b, d] = c.triangle(i);
            let ng = (b - a).cross(d - a);
            let centroid = (a + b + d) / 3.0;
            assert!(ng.dot(centroid) > 0.0, "triangle {i} faces inwards");
        }
    }

    #[test]
    fn mirroring_keeps_normals_consistent_with_winding() {
        let mut r = TriangleMesh::rectangle();
        r.transform(&Transform::scale(Vec3::new(1.0, 1.0, -1.0)).unwrap());
        let [a, b, c] = r.triangle(0);
        let ng = (b - a).cross(c - a).normalize();
        assert!((ng - r.normals.as_ref().unwrap()[0]).length() < 1e-5);
    }

    #[test]
    fn vertex_normals_of_a_plane_are_its_normal() {
        let mut r = TriangleMesh::rectangle();
        r.normals = None;
        r.compute_vertex_normals();
        for n in r.normals.unwrap() {
            assert!((n - Vec3::Z).length() < 1e-6);
        }
    }
}
