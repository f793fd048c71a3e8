//! A measurement, not part of the renderer: the path tracer's shading on eight paths at once
//! (SIMD lanes), to measure what vectorising the shading across paths buys before the shared
//! walk is rebuilt that way. With the feature `one-lane` the same code runs on one lane of
//! plain `f32`s, which separates what SIMD buys from what the specialisation buys. Scope: scenes of diffuse triangle meshes lit by area lights, no
//! edits, layers or records. Rays are still traced one at a time (our AVX2 traversal); hit
//! geometry, emission with MIS, light sampling, BSDF evaluation and sampling, Russian roulette
//! and ray spawning run on `f32x8`. A lane whose path ends takes the next camera sample at once
//! (lanes stay full); each sample keeps its own random stream (`Pcg32::for_sample`), so the image
//! does not depend on the thread count.

use pathspace_math::{Pcg32, Ray, Rgb, Vec2, Vec3};
use pathspace_render::bsdf::MaterialParams;
use pathspace_render::camera::PerspectiveCamera;
use pathspace_render::light::RenderLight;
use pathspace_render::light::area::ShapeSampler;
use pathspace_render::scene::RenderScene;
use pathspace_scene::{Material, Shape};
#[cfg(not(feature = "one-lane"))]
const W: usize = 8;
#[cfg(not(feature = "one-lane"))]
type F = wide::f32x8;
#[cfg(feature = "one-lane")]
const W: usize = 1;
#[cfg(feature = "one-lane")]
type F = one_lane::S;

/// One lane with the operations of `f32x8`, to measure the same code without SIMD.
#[cfg(feature = "one-lane")]
mod one_lane {
    use std::ops::*;
    #[derive(Clone, Copy, Debug)]
    pub struct S(pub f32);
    impl S {
        #[inline]
        pub fn splat(v: f32) -> Self {
            S(v)
        }
        #[inline]
        pub fn to_array(self) -> [f32; 1] {
            [self.0]
        }
        #[inline]
        fn m(b: bool) -> Self {
            S(if b { f32::from_bits(!0) } else { 0.0 })
        }
        #[inline]
        fn on(self) -> bool {
            self.0.to_bits() >> 31 != 0
        }
        #[inline]
        pub fn simd_gt(self, o: Self) -> Self {
            Self::m(self.0 > o.0)
        }
        #[inline]
        pub fn simd_ge(self, o: Self) -> Self {
            Self::m(self.0 >= o.0)
        }
        #[inline]
        pub fn simd_lt(self, o: Self) -> Self {
            Self::m(self.0 < o.0)
        }
        #[inline]
        pub fn simd_eq(self, o: Self) -> Self {
            Self::m(self.0 == o.0)
        }
        #[inline]
        pub fn select(self, a: Self, b: Self) -> Self {
            if self.on() { a } else { b }
        }
        #[inline]
        pub fn any(self) -> bool {
            self.on()
        }
        #[inline]
        pub fn to_bitmask(self) -> u32 {
            self.on() as u32
        }
        #[inline]
        pub fn sqrt(self) -> Self {
            S(self.0.sqrt())
        }
        #[inline]
        pub fn abs(self) -> Self {
            S(self.0.abs())
        }
        #[inline]
        pub fn max(self, o: Self) -> Self {
            S(self.0.max(o.0))
        }
        #[inline]
        pub fn min(self, o: Self) -> Self {
            S(self.0.min(o.0))
        }
        #[inline]
        pub fn copysign(self, o: Self) -> Self {
            S(self.0.copysign(o.0))
        }
        #[inline]
        pub fn sin_cos(self) -> (Self, Self) {
            let (s, c) = self.0.sin_cos();
            (S(s), S(c))
        }
    }
    impl From<[f32; 1]> for S {
        #[inline]
        fn from(a: [f32; 1]) -> Self {
            S(a[0])
        }
    }
    impl Add for S {
        type Output = S;
        #[inline]
        fn add(self, o: S) -> S {
            S(self.0 + o.0)
        }
    }
    impl Sub for S {
        type Output = S;
        #[inline]
        fn sub(self, o: S) -> S {
            S(self.0 - o.0)
        }
    }
    impl Mul for S {
        type Output = S;
        #[inline]
        fn mul(self, o: S) -> S {
            S(self.0 * o.0)
        }
    }
    impl Div for S {
        type Output = S;
        #[inline]
        fn div(self, o: S) -> S {
            S(self.0 / o.0)
        }
    }
    impl Neg for S {
        type Output = S;
        #[inline]
        fn neg(self) -> S {
            S(-self.0)
        }
    }
    impl BitAnd for S {
        type Output = S;
        #[inline]
        fn bitand(self, o: S) -> S {
            S(f32::from_bits(self.0.to_bits() & o.0.to_bits()))
        }
    }
}

#[derive(Clone, Copy)]
struct V3 {
    x: F,
    y: F,
    z: F,
}

impl V3 {
    fn zero() -> Self {
        let z = F::splat(0.0);
        Self { x: z, y: z, z }
    }
    fn from_lanes(v: &[Vec3; W]) -> Self {
        Self {
            x: F::from(v.map(|v| v.x)),
            y: F::from(v.map(|v| v.y)),
            z: F::from(v.map(|v| v.z)),
        }
    }
    fn lanes(self) -> [Vec3; W] {
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        std::array::from_fn(|i| Vec3::new(x[i], y[i], z[i]))
    }
    fn add(self, o: Self) -> Self {
        Self {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
    fn sub(self, o: Self) -> Self {
        Self {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
    fn scale(self, s: F) -> Self {
        Self {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
    fn neg(self) -> Self {
        Self {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }
    fn dot(self, o: Self) -> F {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    fn cross(self, o: Self) -> Self {
        Self {
            x: self.y * o.z - self.z * o.y,
            y: self.z * o.x - self.x * o.z,
            z: self.x * o.y - self.y * o.x,
        }
    }
    fn normalize(self) -> Self {
        self.scale(F::splat(1.0) / self.dot(self).sqrt())
    }
    fn blend(m: F, a: Self, b: Self) -> Self {
        Self {
            x: m.select(a.x, b.x),
            y: m.select(a.y, b.y),
            z: m.select(a.z, b.z),
        }
    }
}

/// An emitting mesh, flattened for lane gathers.
struct Emitter {
    radiance: Rgb,
    pmf: f32,
    inv_area: f32,
    /// Triangle corners and face normal, with the triangle-selection cdf.
    corners: Vec<([Vec3; 3], Vec3)>,
    cdf: Vec<f32>,
}

/// What the lanes renderer needs of a scene; `None` when the scene is outside its scope.
pub struct LaneScene<'a> {
    scene: &'a RenderScene,
    albedo: Vec<Rgb>,
    emitters: Vec<Emitter>,
    /// Light index per shape (emitters), for MIS of emission found by BSDF sampling.
    shape_light: Vec<Option<u32>>,
    select_cdf: Vec<f32>,
}

impl<'a> LaneScene<'a> {
    /// Check the scope and flatten what shading reads.
    pub fn new(scene: &'a RenderScene) -> Option<Self> {
        let mut albedo = vec![];
        for s in &scene.scene.shapes {
            let m: &MaterialParams = &scene.materials[s.material.0 as usize];
            match m.material() {
                Material::Diffuse { reflectance } => albedo.push(reflectance.eval(Vec2::ZERO)),
                _ => return None,
            }
            if !matches!(s.shape, Shape::Mesh(_)) {
                return None;
            }
        }
        let mut emitters = vec![];
        for (i, l) in scene.lights.lights.iter().enumerate() {
            let RenderLight::Area {
                radiance, sampler, ..
            } = l
            else {
                return None;
            };
            let ShapeSampler::Mesh {
                triangles,
                corners,
                area,
                ..
            } = sampler
            else {
                return None;
            };
            let mut cdf = vec![0.0];
            let mut acc = 0.0;
            for t in 0..triangles.len() {
                acc += triangles.pmf(t);
                cdf.push(acc);
            }
            emitters.push(Emitter {
                radiance: *radiance,
                pmf: scene.lights.pmf(i),
                inv_area: 1.0 / area,
                corners: corners.clone(),
                cdf,
            });
        }
        let mut select_cdf = vec![0.0];
        let mut acc = 0.0;
        for i in 0..emitters.len() {
            acc += scene.lights.pmf(i);
            select_cdf.push(acc);
        }
        Some(Self {
            scene,
            albedo,
            emitters,
            shape_light: scene.lights.shape_light.clone(),
            select_cdf,
        })
    }
}

fn pick(cdf: &[f32], u: f32) -> usize {
    let n = cdf.len() - 1;
    (cdf[1..n].iter().filter(|&&c| c <= u).count()).min(n - 1)
}

/// The per-lane state of a packet of paths.
struct Packet {
    active: [bool; W],
    sample: [u64; W],
    rng: [Pcg32; W],
    o: [Vec3; W],
    d: [Vec3; W],
    t_max: [f32; W],
    beta: V3,
    l: V3,
    prev_p: V3,
    prev_pdf: F,
    /// 1 after the first bounce (MIS applies), 0 for camera rays.
    has_prev: F,
    depth: [u32; W],
}

/// Render `spp` samples per pixel of `pixels` (row-major indices) into `out` (sums per pixel,
/// parallel to `pixels`).
#[allow(clippy::too_many_arguments)]
pub fn render_pixels(
    ls: &LaneScene,
    camera: &PerspectiveCamera,
    width: u32,
    pixels: std::ops::Range<u32>,
    spp: u32,
    seed: u64,
    max_depth: u32,
    rr_depth: u32,
    out: &mut [Rgb],
) {
    let scene = ls.scene;
    let total = (pixels.end - pixels.start) as u64 * spp as u64;
    let mut next = 0u64;
    let mut pk = Packet {
        active: [false; W],
        sample: [0; W],
        rng: std::array::from_fn(|_| Pcg32::for_sample(0, 0, 0)),
        o: [Vec3::ZERO; W],
        d: [Vec3::ZERO; W],
        t_max: [0.0; W],
        beta: V3::zero(),
        l: V3::zero(),
        prev_p: V3::zero(),
        prev_pdf: F::splat(0.0),
        has_prev: F::splat(0.0),
        depth: [0; W],
    };
    let one = F::splat(1.0);
    let zero = F::splat(0.0);
    let inv_pi = F::splat(std::f32::consts::FRAC_1_PI);
    loop {
        // Refill: finished lanes write their sample and take the next one.
        let mut beta = [
            pk.beta.x.to_array(),
            pk.beta.y.to_array(),
            pk.beta.z.to_array(),
        ];
        let mut l = [pk.l.x.to_array(), pk.l.y.to_array(), pk.l.z.to_array()];
        let mut has_prev = pk.has_prev.to_array();
        for i in 0..W {
            if pk.active[i] {
                continue;
            }
            if pk.depth[i] != u32::MAX && pk.sample[i] != u64::MAX && pk.depth[i] > 0 {
                let px = (pk.sample[i] / spp as u64) as usize;
                out[px] += Rgb::new(l[0][i], l[1][i], l[2][i]);
            }
            pk.depth[i] = 0;
            if next == total {
                pk.sample[i] = u64::MAX;
                continue;
            }
            let (px, s) = (next / spp as u64, next % spp as u64);
            next += 1;
            let pixel = pixels.start as u64 + px;
            let mut rng = Pcg32::for_sample(seed, pixel, s);
            let (x, y) = ((pixel % width as u64) as f32, (pixel / width as u64) as f32);
            let ray = camera.generate_ray(Vec2::new(x, y) + rng.next_2d());
            pk.rng[i] = rng;
            pk.o[i] = ray.o;
            pk.d[i] = ray.d;
            pk.t_max[i] = ray.t_max;
            pk.sample[i] = next - 1;
            pk.active[i] = true;
            pk.depth[i] = 1;
            for c in 0..3 {
                beta[c][i] = 1.0;
                l[c][i] = 0.0;
            }
            has_prev[i] = 0.0;
        }
        if !pk.active.iter().any(|&a| a) {
            break;
        }
        pk.beta = V3 {
            x: F::from(beta[0]),
            y: F::from(beta[1]),
            z: F::from(beta[2]),
        };
        pk.l = V3 {
            x: F::from(l[0]),
            y: F::from(l[1]),
            z: F::from(l[2]),
        };
        pk.has_prev = F::from(has_prev);

        // 1. Closest hits, one ray at a time; gather the triangles' data.
        let mut hit = [false; W];
        let mut b = [[0.0f32; W]; 2];
        let (mut p0, mut p1, mut p2) = ([Vec3::ZERO; W], [Vec3::ZERO; W], [Vec3::ZERO; W]);
        let (mut n0, mut n1, mut n2) = ([Vec3::Z; W], [Vec3::Z; W], [Vec3::Z; W]);
        let mut alb = [Vec3::ZERO; W];
        let mut le = [Vec3::ZERO; W];
        let mut e_pmf_area = [0.0f32; W];
        for i in 0..W {
            if !pk.active[i] {
                continue;
            }
            let ray = Ray::with_t_max(pk.o[i], pk.d[i], pk.t_max[i]);
            let Some(h) = scene.accel.intersect(&ray) else {
                pk.active[i] = false;
                continue;
            };
            let rep = scene.accel.representation(&h);
            let shape = &scene.scene.shapes[rep.shape as usize];
            let Shape::Mesh(m) = &shape.shape else {
                unreachable!()
            };
            let [a, bb, c] = m.indices[h.prim as usize];
            [p0[i], p1[i], p2[i]] = m.triangle(h.prim as usize);
            if let Some(ns) = &m.normals {
                (n0[i], n1[i], n2[i]) = (ns[a as usize], ns[bb as usize], ns[c as usize]);
            } else {
                let f = (p1[i] - p0[i]).cross(p2[i] - p0[i]);
                (n0[i], n1[i], n2[i]) = (f, f, f);
            }
            b[0][i] = h.uv.0;
            b[1][i] = h.uv.1;
            alb[i] = ls.albedo[rep.shape as usize];
            if let Some(li) = ls.shape_light[rep.shape as usize]
                && let Some(e) = shape.emission
            {
                le[i] = e;
                let em = &ls.emitters[li as usize];
                e_pmf_area[i] = em.pmf * em.inv_area;
            }
            hit[i] = true;
        }
        let mask_of = |a: &[bool; W]| F::from(a.map(|v| if v { f32::from_bits(!0) } else { 0.0 }));
        let hitm = mask_of(&hit);

        // 2. Hit geometry.
        let (b1, b2) = (F::from(b[0]), F::from(b[1]));
        let b0 = one - b1 - b2;
        let (q0, q1, q2) = (
            V3::from_lanes(&p0),
            V3::from_lanes(&p1),
            V3::from_lanes(&p2),
        );
        let p = q0.scale(b0).add(q1.scale(b1)).add(q2.scale(b2));
        let ng = q1.sub(q0).cross(q2.sub(q0)).normalize();
        let n = V3::from_lanes(&n0)
            .scale(b0)
            .add(V3::from_lanes(&n1).scale(b1))
            .add(V3::from_lanes(&n2).scale(b2))
            .normalize();
        let d = V3::from_lanes(&pk.d);
        let wo = d.neg();
        let cos_o = n.dot(wo);

        // 3. Emission found by BSDF sampling, MIS-weighted against light sampling.
        let le = V3::from_lanes(&le);
        let e_pa = F::from(e_pmf_area);
        let to_prev = p.sub(pk.prev_p);
        let dist2 = to_prev.dot(to_prev);
        let cos_l = (to_prev.dot(n) / dist2.sqrt()).abs();
        let pdf_l = e_pa * dist2 / cos_l;
        let pb2 = pk.prev_pdf * pk.prev_pdf;
        let w = pk
            .has_prev
            .simd_gt(zero)
            .select(pb2 / (pb2 + pdf_l * pdf_l), one);
        let emits = hitm & cos_o.simd_gt(zero) & e_pa.simd_gt(zero);
        let add = V3 {
            x: pk.beta.x * le.x * w,
            y: pk.beta.y * le.y * w,
            z: pk.beta.z * le.z * w,
        };
        pk.l = pk.l.add(V3::blend(emits, add, V3::zero()));

        // Depth limit.
        for i in 0..W {
            if hit[i] && pk.depth[i] + 1 > max_depth {
                hit[i] = false;
                pk.active[i] = false;
            }
        }
        // The diffuse BSDF is one-sided: paths below the shading surface end.
        let cos_o_arr = cos_o.to_array();
        for i in 0..W {
            if hit[i] && cos_o_arr[i] <= 0.0 {
                hit[i] = false;
                pk.active[i] = false;
            }
        }
        let live = mask_of(&hit);
        if !live.any() {
            continue;
        }
        let alb = V3::from_lanes(&alb);

        // 4. Light sampling: pick light and triangle per lane, the rest in lanes.
        let (mut c0, mut c1, mut c2, mut cn) = (
            [Vec3::ZERO; W],
            [Vec3::ZERO; W],
            [Vec3::ZERO; W],
            [Vec3::Z; W],
        );
        let (mut u1, mut u2) = ([0.0f32; W], [0.0f32; W]);
        let (mut lrad, mut lpa) = ([Vec3::ZERO; W], [0.0f32; W]);
        for i in 0..W {
            if !hit[i] {
                continue;
            }
            let r = &mut pk.rng[i];
            let ul = r.next_f32();
            let li = pick(&ls.select_cdf, ul);
            let em = &ls.emitters[li];
            let ut = r.next_f32();
            let t = pick(&em.cdf, ut);
            ([c0[i], c1[i], c2[i]], cn[i]) = em.corners[t];
            u1[i] = r.next_f32();
            u2[i] = r.next_f32();
            lrad[i] = em.radiance;
            lpa[i] = em.pmf * em.inv_area;
        }
        let (u1, u2) = (F::from(u1), F::from(u2));
        // Uniform triangle (Heitz 2019, as `square_to_uniform_triangle`).
        let upper = u2.simd_gt(u1);
        let tb0 = upper.select(u1 * F::splat(0.5), u1 - u2 * F::splat(0.5));
        let tb1 = upper.select(u2 - u1 * F::splat(0.5), u2 * F::splat(0.5));
        let (c0, c1, c2) = (
            V3::from_lanes(&c0),
            V3::from_lanes(&c1),
            V3::from_lanes(&c2),
        );
        let lp = c0
            .scale(one - tb0 - tb1)
            .add(c1.scale(tb0))
            .add(c2.scale(tb1));
        let lnf = V3::from_lanes(&cn);
        let to_l = lp.sub(p);
        let ldist2 = to_l.dot(to_l);
        let ldist = ldist2.sqrt();
        let wi = to_l.scale(one / ldist);
        let cos_light = -lnf.dot(wi);
        let cos_i = n.dot(wi);
        let light_pdf = F::from(lpa) * ldist2 / cos_light;
        let bsdf_pdf = cos_i * inv_pi;
        let lp2 = light_pdf * light_pdf;
        let w = lp2 / (lp2 + bsdf_pdf * bsdf_pdf);
        let k = inv_pi * cos_i * w / light_pdf;
        let lrad = V3::from_lanes(&lrad);
        let contrib = V3 {
            x: pk.beta.x * alb.x * lrad.x * k,
            y: pk.beta.y * alb.y * lrad.y * k,
            z: pk.beta.z * alb.z * lrad.z * k,
        };
        let ok = live & cos_light.simd_gt(zero) & cos_i.simd_gt(zero);
        // Shadow rays, one at a time, from offset origins.
        let (scale_s, ng_dot_l) = (
            F::splat(1e-5) * (one + p.x.abs().max(p.y.abs()).max(p.z.abs())),
            ng.dot(to_l),
        );
        let off = ng.scale(ng_dot_l.simd_lt(zero).select(-scale_s, scale_s));
        let so = p.add(off);
        let sd = lp.sub(so);
        let sdist = sd.dot(sd).sqrt();
        let sdir = sd.scale(one / sdist);
        let (so, sdir, sdist) = (so.lanes(), sdir.lanes(), sdist.to_array());
        let okb = ok.to_bitmask();
        let mut vis = [0.0f32; W];
        for i in 0..W {
            if okb & (1 << i) != 0 {
                let ray = Ray::with_t_max(so[i], sdir[i], sdist[i] * (1.0 - 1e-4));
                if !scene.accel.occluded(&ray) {
                    vis[i] = f32::from_bits(!0);
                }
            }
        }
        let vis = F::from(vis);
        pk.l = pk.l.add(V3::blend(vis, contrib, V3::zero()));

        // 5. BSDF sampling: cosine-weighted hemisphere (Malley, concentric disk).
        let (mut ua, mut ub) = ([0.0f32; W], [0.0f32; W]);
        let mut rr = [1.0f32; W];
        for i in 0..W {
            if hit[i] {
                let r = &mut pk.rng[i];
                let _lobe = r.next_f32();
                ua[i] = r.next_f32();
                ub[i] = r.next_f32();
                if pk.depth[i] >= rr_depth {
                    rr[i] = r.next_f32();
                }
            }
        }
        let ox = F::from(ua) * F::splat(2.0) - one;
        let oy = F::from(ub) * F::splat(2.0) - one;
        let xbig = ox.abs().simd_gt(oy.abs());
        let q = F::splat(std::f32::consts::FRAC_PI_4);
        let safe = |v: F| v.simd_eq(zero).select(one, v);
        let r = xbig.select(ox, oy);
        let theta = xbig.select(
            q * (oy / safe(ox)),
            F::splat(std::f32::consts::FRAC_PI_2) - q * (ox / safe(oy)),
        );
        let (s, c) = theta.sin_cos();
        let (dx, dy) = (r * c, r * s);
        let dz = (one - dx * dx - dy * dy).max(zero).sqrt();
        // Frame around n (Duff et al. 2017, as `Frame::from_normal`).
        let sign = one.copysign(n.z);
        let a = -one / (sign + n.z);
        let bxy = n.x * n.y * a;
        let fs = V3 {
            x: one + sign * n.x * n.x * a,
            y: sign * bxy,
            z: -sign * n.x,
        };
        let ft = V3 {
            x: bxy,
            y: sign + n.y * n.y * a,
            z: -n.y,
        };
        let wi = fs.scale(dx).add(ft.scale(dy)).add(n.scale(dz));
        let pdf = dz * inv_pi;
        pk.beta = V3 {
            x: pk.beta.x * alb.x,
            y: pk.beta.y * alb.y,
            z: pk.beta.z * alb.z,
        };
        // Russian roulette (Mitsuba 3: q = min(max(β), 0.95)).
        let depth = F::from(pk.depth.map(|d| d as f32));
        let rrm = depth.simd_ge(F::splat(rr_depth as f32));
        let qv = pk.beta.x.max(pk.beta.y).max(pk.beta.z).min(F::splat(0.95));
        let survive = rrm.select(F::from(rr).simd_lt(qv), F::splat(f32::from_bits(!0)));
        let inv_q = rrm.select(one / qv, one);
        pk.beta = pk.beta.scale(inv_q);
        let alive = live & survive & pdf.simd_gt(zero) & qv.simd_gt(zero);
        // Spawn rays.
        let off = ng.scale(ng.dot(wi).simd_lt(zero).select(-scale_s, scale_s));
        let no = p.add(off).lanes();
        let wl = wi.lanes();
        let am = alive.to_bitmask();
        for i in 0..W {
            if hit[i] {
                if am & (1 << i) != 0 {
                    pk.o[i] = no[i];
                    pk.d[i] = wl[i];
                    pk.t_max[i] = f32::INFINITY;
                    pk.depth[i] += 1;
                } else {
                    pk.active[i] = false;
                }
            }
        }
        pk.prev_p = p;
        pk.prev_pdf = pdf;
        pk.has_prev = one;
    }
}
