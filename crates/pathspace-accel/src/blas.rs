//! Bottom-level structures: a binned-SAH BVH over a mesh's triangles, a list of four-triangle
//! SIMD packets for tiny meshes, or an analytic sphere / disk.

use crate::bvh2::Bvh2;
use crate::bvh4::Bvh4;
use crate::triangle::{ShearedRay, TriAccel, TriPacket};
use pathspace_math::{Bounds3, Ray, Transform, Vec3};
use pathspace_scene::Shape;

/// Meshes with at most this many triangles are tested without a hierarchy.
const LINEAR_LIMIT: usize = 8;

/// The geometry of one shape, ready for ray queries in its object space.
pub enum Blas {
    /// Triangles in a BVH.
    Bvh {
        /// The hierarchy (its leaves' packets hold the triangles).
        bvh: TriangleBvh,
        /// Number of triangles.
        triangles: usize,
        /// Object-space bounds.
        bounds: Bounds3,
    },
    /// A handful of triangles tested without a hierarchy, four at a time.
    List {
        /// Number of triangles.
        triangles: usize,
        /// The triangles, in SIMD packets of four.
        packets: Vec<TriPacket>,
        /// Object-space bounds.
        bounds: Bounds3,
    },
    /// An analytic sphere.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
    },
    /// The unit disk at z = 0 under a transform.
    Disk {
        /// World → disk space.
        to_local: Transform,
        /// Bounds.
        bounds: Bounds3,
    },
}

/// The shapes' bottom levels, each built the first time it is needed. A mesh that stays in
/// the merged static level is never traced on its own, so its own tree (as large as its part
/// of the merged one) waits until the mesh gets proxies or moves.
pub(crate) struct Bottoms {
    shapes: Vec<Shape>,
    /// Each shape's object-space bounds, found once (a mesh's takes a pass over its
    /// vertices, and the top level asks for them at every change of a group).
    bounds: Vec<Bounds3>,
    width: Width,
    built: Vec<std::sync::OnceLock<Blas>>,
}

impl Bottoms {
    /// Bottom levels for `shapes` (in scene order), none built yet.
    pub(crate) fn new(shapes: Vec<Shape>, width: Width) -> Self {
        let built = shapes.iter().map(|_| std::sync::OnceLock::new()).collect();
        let bounds = shapes.iter().map(Shape::bounds).collect();
        Self {
            shapes,
            bounds,
            width,
            built,
        }
    }

    /// Shape `i`'s bottom level, built now if it was not yet.
    #[inline]
    pub(crate) fn get(&self, i: u32) -> &Blas {
        self.built[i as usize]
            .get_or_init(|| Blas::build_with(&self.shapes[i as usize], self.width))
    }

    /// Shape `i`'s object-space bounds, which are its bottom level's, without building it.
    pub(crate) fn bounds(&self, i: u32) -> Bounds3 {
        self.bounds[i as usize]
    }
}

/// Hit within one bottom level: (t, prim, b1, b2).
pub type LocalHit = (f32, u32, f32, f32);

impl Blas {
    /// Build for a shape.
    pub fn build(shape: &Shape) -> Self {
        Self::build_with(shape, Width::Best)
    }

    /// Build for a shape with a chosen tree width.
    pub fn build_with(shape: &Shape, width: Width) -> Self {
        match shape {
            Shape::Mesh(m) => {
                let tris: Vec<TriAccel> = (0..m.triangle_count())
                    .map(|i| TriAccel::new(m.triangle(i), i as u32, 0))
                    .collect();
                let bounds = m.bounds();
                if tris.len() <= LINEAR_LIMIT {
                    let packets = tris
                        .chunks(MAX_LEAF_TRIANGLES)
                        .map(TriPacket::new)
                        .collect();
                    return Blas::List {
                        triangles: tris.len(),
                        packets,
                        bounds,
                    };
                }
                Blas::Bvh {
                    triangles: tris.len(),
                    bvh: build_triangle_bvh_with(tris, width),
                    bounds,
                }
            }
            Shape::Sphere { center, radius, .. } => Blas::Sphere {
                center: *center,
                radius: *radius,
            },
            Shape::Disk { to_world } => Blas::Disk {
                to_local: to_world.inverse(),
                bounds: shape.bounds(),
            },
        }
    }

    /// Object-space bounds.
    pub fn bounds(&self) -> Bounds3 {
        match self {
            Blas::Bvh { bounds, .. } | Blas::List { bounds, .. } | Blas::Disk { bounds, .. } => {
                *bounds
            }
            Blas::Sphere { center, radius } => {
                Bounds3::new(center - Vec3::splat(*radius), center + Vec3::splat(*radius))
            }
        }
    }

    /// Number of triangles (0 for analytic shapes).
    pub fn triangle_count(&self) -> usize {
        match self {
            Blas::Bvh { triangles, .. } | Blas::List { triangles, .. } => *triangles,
            _ => 0,
        }
    }

    /// Closest hit in (0, ray.t_max).
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<LocalHit> {
        match self {
            Blas::Bvh { bvh, .. } => intersect_triangle_bvh(bvh, ray).map(|h| h.local()),
            Blas::List { packets, .. } => {
                let mut visit = Closest {
                    packets,
                    ray: ShearedRay::of(ray),
                    best: None,
                };
                let mut t_max = ray.t_max;
                for k in 0..packets.len() as u32 {
                    t_max = visit.visit(k, 0, t_max).unwrap_or(t_max);
                }
                visit.best.map(|h| h.local())
            }
            Blas::Sphere { center, radius } => {
                intersect_sphere(*center, *radius, ray).map(|t| (t, 0, 0.0, 0.0))
            }
            Blas::Disk { to_local, .. } => {
                let o = to_local.point(ray.o);
                let d = to_local.vector(ray.d);
                if d.z == 0.0 {
                    return None;
                }
                let t = -o.z / d.z;
                let p = o + d * t;
                (t > 0.0 && t < ray.t_max && p.x * p.x + p.y * p.y <= 1.0)
                    .then_some((t, 0, p.x, p.y))
            }
        }
    }

    /// Whether any surface lies in (0, ray.t_max).
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        match self {
            Blas::Bvh { bvh, .. } => occluded_triangle_bvh(bvh, ray),
            Blas::List { packets, .. } => {
                let mut visit = Any {
                    packets,
                    ray: ShearedRay::of(ray),
                    hit: false,
                };
                (0..packets.len() as u32).any(|k| visit.visit(k, 0, ray.t_max).is_none())
            }
            _ => self.intersect(ray).is_some(),
        }
    }
}

/// Largest number of triangles in a BVH leaf.
const MAX_LEAF_TRIANGLES: usize = 4;

/// A wide BVH whose leaves are SIMD packets of up to four triangles: 8-wide where the CPU has
/// AVX2 (checked when it is built), else 4-wide.
#[derive(Clone, Debug)]
pub struct TriangleBvh {
    tree: Wide,
    packets: Vec<TriPacket>,
    /// Per node, the lanes under which a group leaf hangs ([`build_level`]): the paths a
    /// refit of the groups' boxes walks.
    group_lanes: Vec<u8>,
}

#[derive(Clone, Debug)]
enum Wide {
    Four(Bvh4),
    #[cfg(target_arch = "x86_64")]
    Eight(crate::bvh8::Bvh8),
}

impl TriangleBvh {
    /// Give the group leaves (of [`build_level`]) the boxes `boxes[slot]`, and refit the nodes
    /// above them: the tree stays as it was built.
    pub(crate) fn refit_groups(&mut self, boxes: &[Bounds3]) {
        let f = |reference: u32, _| {
            (reference & GROUP_LEAF != 0).then(|| boxes[(reference & !GROUP_LEAF) as usize])
        };
        let lanes = &self.group_lanes;
        match &mut self.tree {
            Wide::Four(b) => crate::refit::refit_leaves(b, lanes, &f),
            #[cfg(target_arch = "x86_64")]
            Wide::Eight(b) => crate::refit::refit_leaves(b, lanes, &f),
        }
    }

    /// Children per node: 8 or 4.
    pub fn width(&self) -> usize {
        match self.tree {
            Wide::Four(_) => 4,
            #[cfg(target_arch = "x86_64")]
            Wide::Eight(_) => 8,
        }
    }
}

impl Wide {
    fn indices(&self) -> &[u32] {
        match self {
            Wide::Four(b) => &b.indices,
            #[cfg(target_arch = "x86_64")]
            Wide::Eight(b) => &b.indices,
        }
    }

    fn remap_leaves(&mut self, f: impl FnMut(u32, u32) -> u32) {
        match self {
            Wide::Four(b) => b.remap_leaves(f),
            #[cfg(target_arch = "x86_64")]
            Wide::Eight(b) => b.remap_leaves(f),
        }
    }

    #[inline(always)]
    fn traverse_leaves<V: LeafVisitor>(&self, ray: &Ray, leaf: &mut V) {
        match self {
            Wide::Four(b) => traverse_four(b, ray, leaf),
            #[cfg(target_arch = "x86_64")]
            Wide::Eight(b) => b.traverse_leaves(ray, leaf),
        }
    }
}

/// The four-wide traversal, out of line (as the eight-wide one is), so that the queries
/// around it stay small enough to inline into their callers and hand their hits over in
/// registers.
#[inline(never)]
fn traverse_four<V: LeafVisitor>(b: &Bvh4, ray: &Ray, leaf: &mut V) {
    b.traverse_leaves(ray, leaf)
}

/// Tree widths a triangle BVH can be built with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Width {
    /// The widest this CPU traverses with SIMD (8 with AVX2, else 4).
    Best,
    /// Four children per node (SSE), on every CPU.
    Four,
}

/// Build a BVH of the given width over triangles.
pub fn build_triangle_bvh_with(tris: Vec<TriAccel>, width: Width) -> TriangleBvh {
    build_level(tris, &[], width)
}

/// A leaf reference with this bit set is a level's group (the rest of the bits its slot), not
/// a packet of triangles.
pub(crate) const GROUP_LEAF: u32 = 1 << 31;

/// Build a BVH of the given width over triangles and boxes: the triangles in packets, each
/// box a leaf of its own whose reference is its slot in `groups` with [`GROUP_LEAF`] set. The
/// two are built apart and joined under one root, so that no leaf mixes them (the
/// triangles' tree is the one they get without boxes).
pub(crate) fn build_level(tris: Vec<TriAccel>, groups: &[Bounds3], width: Width) -> TriangleBvh {
    let bounds: Vec<Bounds3> = tris.iter().map(|t| Bounds3::from_points(t.p)).collect();
    let n = tris.len() as u32;
    let binary = Bvh2::join(
        Bvh2::build(&bounds, MAX_LEAF_TRIANGLES),
        Bvh2::build(groups, 1),
        n,
    );
    let wide = |b: &Bvh2| -> Wide {
        #[cfg(target_arch = "x86_64")]
        if width == Width::Best
            && let Some(t) = crate::bvh8::Bvh8::from_bvh2(b)
        {
            return Wide::Eight(t);
        }
        let _ = width;
        Wide::Four(Bvh4::from_bvh2(b))
    };
    let mut tree = wide(&binary);
    // The joined tree's leaf order holds the triangles first, then the groups.
    let (ordered, slots): (Vec<TriAccel>, Vec<u32>) = {
        let (t, g) = tree.indices().split_at(n as usize);
        let ordered = t.iter().map(|&i| tris[i as usize]).collect();
        (ordered, g.iter().map(|&i| i - n).collect())
    };
    let mut packets = vec![];
    tree.remap_leaves(|first, count| {
        if first >= n {
            return GROUP_LEAF | slots[(first - n) as usize];
        }
        packets.push(TriPacket::new(
            &ordered[first as usize..(first + count) as usize],
        ));
        (packets.len() - 1) as u32
    });
    let is_group = |reference: u32| reference & GROUP_LEAF != 0;
    let group_lanes = match &tree {
        _ if groups.is_empty() => vec![],
        Wide::Four(b) => crate::refit::lanes_to(b, &is_group),
        #[cfg(target_arch = "x86_64")]
        Wide::Eight(b) => crate::refit::lanes_to(b, &is_group),
    };
    TriangleBvh {
        tree,
        packets,
        group_lanes,
    }
}

/// The closest triangle hit of a ray.
///
/// Its fields are packed in pairs, each written with one store: written as four 4-byte
/// fields, the hit's copy out of the traversal read adjacent pairs with 8-byte loads, which
/// miss store-to-load forwarding when the hit was found late in the traversal (perf put a
/// quarter of the static level's own time on such a load).
#[derive(Clone, Copy, Debug)]
pub struct TriangleHit {
    /// Ray parameter.
    pub t: f32,
    /// Triangle index in its mesh (low half) and group (high half).
    ids: u64,
    /// The barycentrics' bits, b1 in the low half.
    uv: u64,
}

/// Two 32-bit values in one word, `lo` in the low half.
#[inline(always)]
fn pack(lo: u32, hi: u32) -> u64 {
    u64::from(lo) | (u64::from(hi) << 32)
}

impl TriangleHit {
    #[inline(always)]
    fn new(t: f32, prim: u32, group: u32, (u, v): (f32, f32)) -> Self {
        Self {
            t,
            ids: pack(prim, group),
            uv: pack(u.to_bits(), v.to_bits()),
        }
    }

    /// Triangle index in its mesh.
    #[inline(always)]
    pub fn prim(&self) -> u32 {
        self.ids as u32
    }

    /// The triangle's group (shape).
    #[inline(always)]
    pub fn group(&self) -> u32 {
        (self.ids >> 32) as u32
    }

    /// Barycentric coordinates (b1, b2).
    #[inline(always)]
    pub fn uv(&self) -> (f32, f32) {
        (
            f32::from_bits(self.uv as u32),
            f32::from_bits((self.uv >> 32) as u32),
        )
    }

    /// As a bottom level's hit.
    #[inline(always)]
    fn local(&self) -> LocalHit {
        let (u, v) = self.uv();
        (self.t, self.prim(), u, v)
    }
}

/// Closest triangle hit.
#[inline(always)]
pub fn intersect_triangle_bvh(bvh: &TriangleBvh, ray: &Ray) -> Option<TriangleHit> {
    let mut visit = Closest {
        packets: &bvh.packets,
        ray: ShearedRay::of(ray),
        best: None,
    };
    bvh.tree.traverse_leaves(ray, &mut visit);
    visit.best
}

/// Whether any triangle lies in (0, ray.t_max).
#[inline(always)]
pub fn occluded_triangle_bvh(bvh: &TriangleBvh, ray: &Ray) -> bool {
    let mut visit = Any {
        packets: &bvh.packets,
        ray: ShearedRay::of(ray),
        hit: false,
    };
    bvh.tree.traverse_leaves(ray, &mut visit);
    visit.hit
}

/// Closest hit in a level: among its triangles, and among its groups' own hits, which
/// `group(slot, t_max)` finds (returning the new t_max) when the ray reaches a group's box.
/// Returns the closest triangle hit; a group hit closer than it is the group's to keep.
#[inline(always)]
pub(crate) fn intersect_level(
    bvh: &TriangleBvh,
    ray: &Ray,
    group: impl FnMut(u32, f32) -> Option<f32>,
) -> Option<TriangleHit> {
    let mut visit = WithGroups {
        inner: Closest {
            packets: &bvh.packets,
            ray: ShearedRay::of(ray),
            best: None,
        },
        group,
        stopped: false,
    };
    bvh.tree.traverse_leaves(ray, &mut visit);
    visit.inner.best
}

/// Whether a level's triangles, or its groups (`group(slot, t_max)` returns `None` where
/// the group blocks the ray), block the ray.
#[inline(always)]
pub(crate) fn occluded_level(
    bvh: &TriangleBvh,
    ray: &Ray,
    group: impl FnMut(u32, f32) -> Option<f32>,
) -> bool {
    let mut visit = WithGroups {
        inner: Any {
            packets: &bvh.packets,
            ray: ShearedRay::of(ray),
            hit: false,
        },
        group,
        stopped: false,
    };
    bvh.tree.traverse_leaves(ray, &mut visit);
    visit.inner.hit || visit.stopped
}

/// A leaf visitor over triangles that hands the group leaves to `group`.
struct WithGroups<V, F> {
    inner: V,
    group: F,
    /// A group ended the query (any hit).
    stopped: bool,
}

/// A group leaf's query, out of line: its representation's traversal would otherwise be
/// inlined into the level's traversal loop, whose registers it would spill on every node.
#[inline(never)]
fn visit_group<F: FnMut(u32, f32) -> Option<f32>>(f: &mut F, slot: u32, t_max: f32) -> Option<f32> {
    f(slot, t_max)
}

impl<V: LeafVisitor, F: FnMut(u32, f32) -> Option<f32>> LeafVisitor for WithGroups<V, F> {
    const ORDERED: bool = V::ORDERED;
    #[inline(always)]
    fn visit(&mut self, reference: u32, count: u32, t_max: f32) -> Option<f32> {
        if reference & GROUP_LEAF != 0 {
            let t = visit_group(&mut self.group, reference & !GROUP_LEAF, t_max);
            self.stopped |= t.is_none();
            return t;
        }
        self.inner.visit(reference, count, t_max)
    }
}

/// What a traversal does at a leaf: gets the leaf's reference, primitive count and the current
/// t_max, returns the new t_max or `None` to stop. A trait rather than a closure so that its
/// body is forced inline into the SIMD traversal loop (a closure cannot be marked
/// `#[inline(always)]`; called out of line, every leaf cost a call and the reload of the
/// traversal's vector registers).
pub trait LeafVisitor {
    /// Whether leaves must be visited front to back (closest hit); any-hit queries skip the
    /// sorting of a node's children.
    const ORDERED: bool = true;
    /// Test one leaf.
    fn visit(&mut self, reference: u32, count: u32, t_max: f32) -> Option<f32>;
}

/// Closest hit among packets.
struct Closest<'a> {
    packets: &'a [TriPacket],
    ray: ShearedRay,
    best: Option<TriangleHit>,
}

impl LeafVisitor for Closest<'_> {
    #[inline(always)]
    fn visit(&mut self, packet: u32, _: u32, t_max: f32) -> Option<f32> {
        let p = &self.packets[packet as usize];
        if let Some((lane, t, u, v)) = p.intersect(&self.ray, t_max) {
            self.best = Some(TriangleHit::new(t, p.prim[lane], p.group[lane], (u, v)));
            return Some(t);
        }
        Some(t_max)
    }
}

/// Any hit among packets.
struct Any<'a> {
    packets: &'a [TriPacket],
    ray: ShearedRay,
    hit: bool,
}

impl LeafVisitor for Any<'_> {
    const ORDERED: bool = false;
    #[inline(always)]
    fn visit(&mut self, packet: u32, _: u32, t_max: f32) -> Option<f32> {
        let p = &self.packets[packet as usize];
        if p.intersect(&self.ray, t_max).is_some() {
            self.hit = true;
            return None;
        }
        Some(t_max)
    }
}

/// Ray–sphere distance, with the discriminant computed from the closest-approach vector for
/// precision (Haines et al., Ray Tracing Gems ch. 7).
#[inline]
fn intersect_sphere(center: Vec3, radius: f32, ray: &Ray) -> Option<f32> {
    let f = ray.o - center;
    let a = ray.d.length_squared();
    let b = -f.dot(ray.d);
    let l = f + (b / a) * ray.d;
    let disc = radius * radius - l.length_squared();
    if disc < 0.0 {
        return None;
    }
    let c = f.length_squared() - radius * radius;
    let q = b + b.signum() * (a * disc).sqrt();
    let (mut t0, mut t1) = (c / q, q / a);
    if q == 0.0 {
        t0 = b / a;
        t1 = t0;
    }
    if t0 > t1 {
        std::mem::swap(&mut t0, &mut t1);
    }
    if t0 > 0.0 && t0 < ray.t_max {
        Some(t0)
    } else if t1 > 0.0 && t1 < ray.t_max {
        Some(t1)
    } else {
        None
    }
}
