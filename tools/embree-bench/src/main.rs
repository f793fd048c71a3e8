//! Embree 3 against pathspace-accel's BVH on the same ray sets, in one run, on one thread.
//!
//! For each scene (Stanford bunny, Happy Buddha, the project's Cornell box, and Mitsuba's
//! Cornell box when the shared references are present) it builds our BVH twice (8-wide where
//! the CPU has AVX2, `Width::Best`, and 4-wide, `Width::Four`) and Embree's over the same
//! world-space triangles, generates three ray sets once with fixed seeds, checks ray by ray that
//! Embree and our 4-wide tree agree with our 8-wide one, and prints build times and throughput
//! (best of N) as markdown.
//!
//! Ray sets:
//! - primary: the bench's bounding-sphere camera grid for meshes (benches/bvh.rs); the scene's
//!   own camera through pixel centres for the Cornell boxes.
//! - diffuse: one ray per primary hit, cosine-distributed about the hit triangle's geometric
//!   normal turned towards the incoming ray, from the barycentric hit point offset like the
//!   renderer does (`pathspace_math::ray::spawn_ray`); closest-hit queries, t_max = ∞.
//! - shadow: one occlusion ray per primary hit to a uniform point on the scene's emissive
//!   triangles (Cornell boxes), or on a notional square light of side r above and in front of
//!   a bare mesh (centre c + r·(0.8, 2, 1.2), r = bounding-sphere radius); `spawn_ray_to`, so
//!   t_max stops just short of the light. Hit points that see the light from behind their
//!   surface get no shadow ray (as in next-event estimation).

mod embree;
#[path = "../../../crates/pathspace-accel/benches/common/shared.rs"]
mod shared;

use embree::{Device, Quality, RTCRay, RTCRayHit, ray_occluded, rayhit_result};
use pathspace_accel::{Accel, Hit, Width};
use pathspace_math::ray::{spawn_ray, spawn_ray_to};
use pathspace_math::sampling::{square_to_cosine_hemisphere, square_to_uniform_triangle};
use pathspace_math::{Frame, Pcg32, Ray, Vec2, Vec3};
use pathspace_scene::io::mitsuba::load_mitsuba;
use pathspace_scene::io::obj::load_obj;
use pathspace_scene::{Scene, Shape, TriangleMesh};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

const SEED: u64 = 0x5eed_2024;
/// Relative tolerance on t between backends (plus an absolute floor of this times the scene's
/// bounding radius, for very short diffuse hits).
const T_REL_TOL: f32 = 1e-4;

struct Options {
    reps: usize,
    side: usize,
    only: Option<String>,
    embree_config: String,
    max_print: usize,
}

fn parse_args() -> Options {
    let mut o = Options {
        reps: 7,
        side: 1024,
        only: None,
        embree_config: "threads=1,set_affinity=0".into(),
        max_print: 10,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = |name: &str| {
            args.next()
                .unwrap_or_else(|| panic!("{name} needs a value"))
        };
        match a.as_str() {
            "--reps" => o.reps = val("--reps").parse().expect("--reps N"),
            "--side" => o.side = val("--side").parse().expect("--side N"),
            "--only" => o.only = Some(val("--only")),
            "--embree-config" => o.embree_config = val("--embree-config"),
            "--max-print" => o.max_print = val("--max-print").parse().expect("--max-print N"),
            "-h" | "--help" => {
                println!(
                    "embree-bench [--reps N (7)] [--side N (1024: N×N primary rays)] \
                     [--only SUBSTRING] [--embree-config STR (threads=1,set_affinity=0)] \
                     [--max-print N (10)]"
                );
                std::process::exit(0);
            }
            other => panic!("unknown argument {other} (try --help)"),
        }
    }
    o.reps = o.reps.max(1);
    o
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// How primary rays are made.
enum CameraKind {
    /// The bench's grid from c + (0, 0, 3r) onto the plane through c.
    BoundingSphere,
    /// The scene file's camera.
    SceneCamera,
}

struct Case {
    name: String,
    /// Only the mesh shapes of the loaded scene, in world space.
    scene: Scene,
    camera: CameraKind,
    skipped_analytic: usize,
    /// A name per shape of `scene` for reports (the object's name, the OBJ file where the scene
    /// file names one, and the material).
    labels: Vec<String>,
}

fn mesh_file(file: &str) -> Option<PathBuf> {
    [
        root().join("scenes/meshes").join(file),
        root().join("../shared/assets/meshes").join(file),
    ]
    .into_iter()
    .find(|p| p.exists())
}

fn obj_case(name: &str, file: &str) -> Result<Case, String> {
    let path = mesh_file(file).ok_or_else(|| format!("{file} not found"))?;
    let mesh = load_obj(&path).map_err(|e| e.to_string())?;
    let s = shared::one_mesh_scene(file, mesh);
    Ok(Case {
        name: name.into(),
        labels: vec![file.into()],
        scene: s,
        camera: CameraKind::BoundingSphere,
        skipped_analytic: 0,
    })
}

fn xml_case(name: &str, path: &Path) -> Result<Case, String> {
    if !path.exists() {
        return Err(format!("{} not found", path.display()));
    }
    let mut scene = load_mitsuba(path, &[]).map_err(|e| e.to_string())?;
    let before = scene.shapes.len();
    let files = shape_filenames(path);
    let mut labels: Vec<String> = scene
        .shapes
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let mut l = scene.objects[s.object.0 as usize].name.clone();
            // The loader numbers shapes in document order; only trust the file's list when it
            // has as many <shape> elements as the scene has shapes.
            if files.len() == before
                && let Some(f) = &files[i]
            {
                l = format!("{l} {f}");
            }
            if let Some(m) = scene.material_names.get(s.material.0 as usize) {
                l = format!("{l} [{m}]");
            }
            if s.emission.is_some() {
                l.push_str(" (emitter)");
            }
            l
        })
        .collect();
    // Analytic shapes (spheres, disks) are left out of BOTH backends.
    let keep: Vec<bool> = scene
        .shapes
        .iter()
        .map(|s| matches!(s.shape, Shape::Mesh(_)))
        .collect();
    let mut k = keep.iter();
    labels.retain(|_| *k.next().unwrap());
    scene.shapes.retain(|s| matches!(s.shape, Shape::Mesh(_)));
    Ok(Case {
        name: name.into(),
        labels,
        skipped_analytic: before - scene.shapes.len(),
        scene,
        camera: CameraKind::SceneCamera,
    })
}

/// The `filename` string of each `<shape>` element of a Mitsuba file, in document order (a
/// plain text scan, for labels in the report only).
fn shape_filenames(path: &Path) -> Vec<Option<String>> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Vec::new();
    };
    // Drop comments first.
    let mut src = String::new();
    let mut rest = text.as_str();
    while let Some(a) = rest.find("<!--") {
        src.push_str(&rest[..a]);
        rest = rest[a..].find("-->").map_or("", |b| &rest[a + b + 3..]);
    }
    src.push_str(rest);
    let starts: Vec<usize> = src.match_indices("<shape").map(|(i, _)| i).collect();
    starts
        .iter()
        .enumerate()
        .map(|(k, &a)| {
            let end = starts.get(k + 1).copied().unwrap_or(src.len());
            let body = &src[a..end];
            let body = &body[..body.find("</shape>").unwrap_or(body.len())];
            let i = body.find("name=\"filename\"")?;
            let v = body[i..].find("value=\"")? + i + 7;
            let e = body[v..].find('"')? + v;
            Some(body[v..e].rsplit('/').next().unwrap_or("").to_string())
        })
        .collect()
}

fn meshes(scene: &Scene) -> Vec<&TriangleMesh> {
    scene
        .shapes
        .iter()
        .map(|s| match &s.shape {
            Shape::Mesh(m) => &**m,
            _ => unreachable!("analytic shapes were filtered out"),
        })
        .collect()
}

fn primary_rays(case: &Case, side: usize) -> Vec<Ray> {
    match case.camera {
        CameraKind::BoundingSphere => {
            let (c, r) = case.scene.bounds().bounding_sphere();
            shared::sphere_grid(c, r, side)
        }
        CameraKind::SceneCamera => {
            // As pathspace-render's PerspectiveCamera::generate_ray, through pixel centres of a
            // side-wide image with the film's aspect ratio.
            let cam = &case.scene.camera;
            let film = &case.scene.settings.film;
            let (w, h) = (
                side as u32,
                ((side as u64 * film.height as u64) / film.width.max(1) as u64).max(1) as u32,
            );
            let (tx, ty) = cam.tan_half_fov(w, h);
            let to_world = cam.to_world.at(0.0);
            let pos = to_world.point(Vec3::ZERO);
            (0..(w * h) as usize)
                .map(|i| {
                    let sx = ((i as u32 % w) as f32 + 0.5) / w as f32;
                    let sy = ((i as u32 / w) as f32 + 0.5) / h as f32;
                    let d =
                        Vec3::new((1.0 - 2.0 * sx) * tx, (1.0 - 2.0 * sy) * ty, 1.0).normalize();
                    let (near_t, far_t) = (cam.near_clip / d.z, cam.far_clip / d.z);
                    let dw = to_world.vector(d).normalize();
                    Ray::with_t_max(pos + dw * near_t, dw, far_t - near_t)
                })
                .collect()
        }
    }
}

/// Something to aim shadow rays at.
enum Light {
    /// Emissive triangles (world space) with their cumulative areas and their (shape,
    /// triangle) ids.
    Triangles(Vec<[Vec3; 3]>, Vec<f32>, Vec<(u32, u32)>),
    /// A square in the xz plane: centre, side.
    Square(Vec3, f32),
}

impl Light {
    fn for_scene(scene: &Scene) -> Self {
        let (tris, ids): (Vec<[Vec3; 3]>, Vec<(u32, u32)>) = scene
            .shapes
            .iter()
            .enumerate()
            .filter(|(_, s)| s.emission.is_some())
            .filter_map(|(g, s)| match &s.shape {
                Shape::Mesh(m) => Some((g, m)),
                _ => None,
            })
            .flat_map(|(g, m)| {
                (0..m.triangle_count()).map(move |i| (m.triangle(i), (g as u32, i as u32)))
            })
            .filter(|(t, _)| (t[1] - t[0]).cross(t[2] - t[0]).length() > 0.0)
            .unzip();
        if tris.is_empty() {
            let (c, r) = scene.bounds().bounding_sphere();
            return Light::Square(c + r * Vec3::new(0.8, 2.0, 1.2), r);
        }
        let mut acc = 0.0;
        let cdf = tris
            .iter()
            .map(|t| {
                acc += 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length();
                acc
            })
            .collect();
        Light::Triangles(tris, cdf, ids)
    }

    fn describe(&self) -> String {
        match self {
            Light::Triangles(t, ..) => format!("{} emissive triangles", t.len()),
            Light::Square(..) => "notional square (side r)".into(),
        }
    }

    /// A point on the light, with the (shape, triangle) it lies on where the light is geometry.
    fn sample(&self, rng: &mut Pcg32) -> ShadowTarget {
        match self {
            Light::Square(c, side) => {
                let u = rng.next_2d();
                ShadowTarget {
                    p: *c + Vec3::new((u.x - 0.5) * side, 0.0, (u.y - 0.5) * side),
                    tri: None,
                }
            }
            Light::Triangles(tris, cdf, ids) => {
                let x = rng.next_f32() * cdf[cdf.len() - 1];
                let i = cdf.partition_point(|&a| a <= x).min(tris.len() - 1);
                let b = square_to_uniform_triangle(rng.next_2d());
                let [p0, p1, p2] = tris[i];
                ShadowTarget {
                    p: p0 * (1.0 - b.x - b.y) + p1 * b.x + p2 * b.y,
                    tri: Some(ids[i]),
                }
            }
        }
    }
}

/// The point a shadow ray was aimed at, and the light triangle (shape, triangle) it lies on.
#[derive(Clone, Copy)]
struct ShadowTarget {
    p: Vec3,
    tri: Option<(u32, u32)>,
}

struct RaySets {
    primary: Vec<Ray>,
    diffuse: Vec<Ray>,
    shadow: Vec<Ray>,
    /// Parallel to `shadow`.
    targets: Vec<ShadowTarget>,
}

/// Hit point (from barycentrics) and geometric normal facing the incoming ray.
fn surface(scene: &Scene, accel: &Accel, ray: &Ray, hit: &Hit) -> (Vec3, Vec3) {
    let shape = accel.representation(hit).shape as usize;
    let Shape::Mesh(m) = &scene.shapes[shape].shape else {
        unreachable!("mesh-only scene")
    };
    let [p0, p1, p2] = m.triangle(hit.prim as usize);
    let (b1, b2) = hit.uv;
    let p = p0 * (1.0 - b1 - b2) + p1 * b1 + p2 * b2;
    let ng = (p1 - p0).cross(p2 - p0).normalize_or_zero();
    let ng = if ng.dot(ray.d) > 0.0 { -ng } else { ng };
    (p, ng)
}

fn ray_sets(case: &Case, accel: &Accel, side: usize) -> RaySets {
    let primary = primary_rays(case, side);
    let light = Light::for_scene(&case.scene);
    let mut rng_d = Pcg32::new(SEED, 1);
    let mut rng_s = Pcg32::new(SEED, 2);
    let mut diffuse = Vec::new();
    let mut shadow = Vec::new();
    let mut targets = Vec::new();
    for r in &primary {
        let Some(h) = accel.intersect(r) else {
            continue;
        };
        let (p, ng) = surface(&case.scene, accel, r, &h);
        if ng == Vec3::ZERO {
            continue;
        }
        let d = Frame::from_normal(ng).to_world(square_to_cosine_hemisphere(Vec2::new(
            rng_d.next_f32(),
            rng_d.next_f32(),
        )));
        diffuse.push(spawn_ray(p, ng, d));
        let target = light.sample(&mut rng_s);
        if (target.p - p).dot(ng) > 0.0 {
            shadow.push(spawn_ray_to(p, ng, target.p));
            targets.push(target);
        }
    }
    RaySets {
        primary,
        diffuse,
        shadow,
        targets,
    }
}

/// Best (smallest) wall time of `reps` runs of `f`, in seconds; `f`'s result is kept alive.
fn best_of<T>(reps: usize, mut f: impl FnMut() -> T) -> f64 {
    (0..reps)
        .map(|_| {
            let t0 = Instant::now();
            black_box(f());
            t0.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

#[derive(Clone, Copy, PartialEq)]
enum SetKind {
    Primary,
    Diffuse,
    Shadow,
}

impl SetKind {
    fn name(self) -> &'static str {
        match self {
            SetKind::Primary => "primary",
            SetKind::Diffuse => "diffuse",
            SetKind::Shadow => "shadow",
        }
    }
}

/// Per-ray result of one backend: closest-hit t (None = miss) for intersect sets, or
/// occluded (Some(0) / None) for the shadow set; plus (geometry, triangle) for reporting.
type Answer = Option<(f32, u32, u32)>;

const VARIANTS: [(&str, Quality, bool); 4] = [
    ("E-def 1", Quality::Default, false),
    ("E-def 1M", Quality::Default, true),
    ("E-high 1", Quality::High, false),
    ("E-high 1M", Quality::High, true),
];

struct SetResult {
    case: String,
    kind: SetKind,
    rays: usize,
    hit_frac: f64,
    /// Mrays/s: ours 8-wide, ours 4-wide, then VARIANTS in order.
    mrays: Vec<f64>,
    /// Disagreements with ours 8-wide, per VARIANTS entry.
    disagree: Vec<usize>,
    /// Rays where t agreed but another triangle was reported (shared edges), per variant.
    other_prim: Vec<usize>,
    /// Disagreements of ours 4-wide with ours 8-wide.
    disagree4: usize,
    /// Rays where ours 4-wide and 8-wide agreed on t but reported another triangle.
    other_prim4: usize,
    /// First disagreements of E-def 1 with ours 8-wide.
    details: Vec<String>,
    /// First disagreements of ours 4-wide with ours 8-wide.
    details4: Vec<String>,
}

/// Mrays/s columns of [`SetResult::mrays`].
const OURS8: usize = 0;
const OURS4: usize = 1;
const EMBREE0: usize = 2;

/// Ray parameter and barycentrics (b0, b1, b2) of the ray's line against a triangle's plane,
/// in f64 (no range checks): how close to an edge a reported hit lies.
fn exact_hit(ray: &Ray, [p0, p1, p2]: [Vec3; 3]) -> (f64, [f64; 3]) {
    let v = |a: Vec3| [a.x as f64, a.y as f64, a.z as f64];
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let (o, d, p0) = (v(ray.o), v(ray.d), v(p0));
    let (e1, e2) = (sub(v(p1), p0), sub(v(p2), p0));
    let pv = cross(d, e2);
    let inv = 1.0 / dot(e1, pv);
    let tv = sub(o, p0);
    let b1 = dot(tv, pv) * inv;
    let qv = cross(tv, e1);
    let b2 = dot(d, qv) * inv;
    (dot(e2, qv) * inv, [1.0 - b1 - b2, b1, b2])
}

/// A triangle the ray's line meets inside (or on the edge of) the triangle, in f64.
#[derive(Clone, Copy)]
struct F64Hit {
    t: f64,
    geom: usize,
    prim: usize,
    /// Smallest barycentric (≥ 0; 0 = on an edge).
    bmin: f64,
}

/// Every triangle of the scene that the ray's line meets at t > 0, in f64 (Möller–Trumbore on
/// the f32 inputs, no epsilon: a hit needs all barycentrics ≥ 0), nearest first, ignoring
/// `t_max`; a brute-force reference over the same world-space triangles both backends got.
fn f64_hits(ray: &Ray, meshes: &[&TriangleMesh]) -> Vec<F64Hit> {
    let mut v = Vec::new();
    for (g, m) in meshes.iter().enumerate() {
        for p in 0..m.triangle_count() {
            let (t, b) = exact_hit(ray, m.triangle(p));
            let bmin = b.iter().cloned().fold(f64::INFINITY, f64::min);
            if t.is_finite() && t > 0.0 && bmin >= 0.0 {
                v.push(F64Hit {
                    t,
                    geom: g,
                    prim: p,
                    bmin,
                });
            }
        }
    }
    v.sort_by(|a, b| a.t.total_cmp(&b.t));
    v
}

/// Unit normal of a triangle, in f64.
fn f64_normal([p0, p1, p2]: [Vec3; 3]) -> [f64; 3] {
    let v = |a: Vec3| [a.x as f64, a.y as f64, a.z as f64];
    let (p0, p1, p2) = (v(p0), v(p1), v(p2));
    let (e1, e2) = (
        [p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]],
        [p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]],
    );
    let n = [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ];
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    [n[0] / l, n[1] / l, n[2] / l]
}

/// Distance between adjacent f32 values at `x`.
fn f32_ulp(x: f32) -> f32 {
    let x = x.abs();
    f32::from_bits(x.to_bits() + 1) - x
}

/// What the report knows besides the rays, to explain disagreements.
struct Context<'a> {
    meshes: &'a [&'a TriangleMesh],
    /// A name per mesh.
    labels: &'a [String],
    /// The shadow rays' targets, parallel to the rays (empty for other sets).
    targets: &'a [ShadowTarget],
    /// Closest-hit queries run on disagreeing occlusion rays (name, query): which triangle each
    /// side finds before t_max.
    probes: &'a [Probe<'a>],
}

/// A named closest-hit query.
type Probe<'a> = (&'a str, &'a dyn Fn(&Ray) -> Answer);

impl Context<'_> {
    fn label(&self, g: usize) -> &str {
        self.labels.get(g).map_or("?", |s| s.as_str())
    }

    fn is_target(&self, i: usize, g: usize, p: usize) -> bool {
        self.targets
            .get(i)
            .and_then(|t| t.tri)
            .is_some_and(|(tg, tp)| (tg as usize, tp as usize) == (g, p))
    }

    /// "t=…, geom g tri p (label), min barycentric …", with t relative to t_max.
    fn describe(&self, i: usize, ray: &Ray, h: &F64Hit) -> String {
        let tm = ray.t_max as f64;
        format!(
            "t={:.9e} (t_max{}{:.3e}·t_max), geom {} tri {} \"{}\"{}, min barycentric {:.1e}",
            h.t,
            if h.t < tm { "-" } else { "+" },
            (h.t - tm).abs() / tm,
            h.geom,
            h.prim,
            self.label(h.geom),
            if self.is_target(i, h.geom, h.prim) {
                " = the TARGET triangle"
            } else {
                ""
            },
            h.bmin
        )
    }
}

/// Tallies of the f64 check over all occlusion disagreements of one comparison.
#[derive(Default)]
struct OcclusionTally {
    /// f64 says occluded / clear.
    f64_occluded: usize,
    f64_clear: usize,
    /// Of the f64-occluded: which side said occluded (ours, theirs).
    right: [usize; 2],
    /// Of the f64-clear: which side said clear (ours, theirs).
    right_clear: [usize; 2],
    /// Nearest f64 occluder by mesh label (with "(target)" when it is the aimed-at triangle).
    by_occluder: Vec<(String, usize)>,
    /// Smallest and largest (t_max - t) / t_max of the nearest f64 occluder.
    gap_occ: (f64, f64),
    /// Of the f64-clear: the first triangle beyond t_max on the line, by label, and the
    /// smallest and largest (t - t_max) / t_max.
    by_beyond: Vec<(String, usize)>,
    gap_beyond: (f64, f64),
    /// Over rays aimed at a triangle: range of |cos| between the ray and that triangle's normal.
    cos_target: (f64, f64),
}

fn bump(v: &mut Vec<(String, usize)>, key: String) {
    match v.iter_mut().find(|(k, _)| *k == key) {
        Some((_, n)) => *n += 1,
        None => v.push((key, 1)),
    }
}

fn widen(r: &mut (f64, f64), x: f64) {
    *r = (r.0.min(x), r.1.max(x));
}

/// Count rays where `theirs` differs from `ours` (hit/miss, or t beyond the tolerance), and rays
/// with the same t but another triangle; record the first `max_print` differences, naming the
/// two sides `ours_name` and `theirs_name`. For occlusion rays each disagreement is checked
/// against an f64 brute force over all triangles (printed for the recorded ones; a summary
/// over all of them closes the record).
#[allow(clippy::too_many_arguments)]
fn compare(
    (ours_name, theirs_name): (&str, &str),
    ours: &[Answer],
    theirs: &[Answer],
    rays: &[Ray],
    ctx: &Context,
    occlusion: bool,
    tol_abs: f32,
    record: &mut Option<&mut Vec<String>>,
    max_print: usize,
) -> (usize, usize) {
    let meshes = ctx.meshes;
    let (mut bad, mut other) = (0, 0);
    let mut tally = OcclusionTally {
        gap_occ: (f64::INFINITY, f64::NEG_INFINITY),
        gap_beyond: (f64::INFINITY, f64::NEG_INFINITY),
        cos_target: (f64::INFINITY, f64::NEG_INFINITY),
        ..Default::default()
    };
    let mut printed = 0;
    for (i, (a, b)) in ours.iter().zip(theirs).enumerate() {
        let ok = match (a, b) {
            (None, None) => true,
            (Some((ta, ga, pa)), Some((tb, gb, pb))) => {
                let same = (ta - tb).abs() <= T_REL_TOL * ta.abs().max(tb.abs()) + tol_abs;
                if same && (ga, pa) != (gb, pb) {
                    other += 1;
                }
                same
            }
            _ => false,
        };
        if ok {
            continue;
        }
        bad += 1;
        let r = &rays[i];
        // The f64 reference for occlusion disagreements (all of them, for the tally).
        let f64_lines = if occlusion && record.is_some() {
            let hits = f64_hits(r, meshes);
            let tm = r.t_max as f64;
            let occ = hits.iter().find(|h| h.t < tm).copied();
            let beyond = hits.iter().find(|h| h.t >= tm).copied();
            let key = |h: &F64Hit| {
                format!(
                    "{}{}",
                    ctx.label(h.geom),
                    if ctx.is_target(i, h.geom, h.prim) {
                        " (target triangle)"
                    } else {
                        ""
                    }
                )
            };
            match occ {
                Some(h) => {
                    tally.f64_occluded += 1;
                    tally.right[if a.is_some() { 0 } else { 1 }] += 1;
                    bump(&mut tally.by_occluder, key(&h));
                    widen(&mut tally.gap_occ, (tm - h.t) / tm);
                }
                None => {
                    tally.f64_clear += 1;
                    tally.right_clear[if a.is_none() { 0 } else { 1 }] += 1;
                    if let Some(h) = &beyond {
                        bump(&mut tally.by_beyond, key(h));
                        widen(&mut tally.gap_beyond, (h.t - tm) / tm);
                    } else {
                        bump(&mut tally.by_beyond, "nothing".into());
                    }
                }
            }
            if let Some((g, p)) = ctx.targets.get(i).and_then(|t| t.tri) {
                let n = f64_normal(meshes[g as usize].triangle(p as usize));
                let cos = n[0] * r.d.x as f64 + n[1] * r.d.y as f64 + n[2] * r.d.z as f64;
                widen(&mut tally.cos_target, cos.abs());
            }
            let mut l = Vec::new();
            match &occ {
                Some(h) => {
                    let n = hits.iter().filter(|h| h.t < tm).count();
                    l.push(format!(
                        "f64: OCCLUDED ({n} triangle(s) in (0, t_max)); nearest {}",
                        ctx.describe(i, r, h)
                    ));
                }
                None => l.push("f64: clear".into()),
            }
            if let Some(h) = &beyond {
                l.push(format!("f64 first beyond t_max: {}", ctx.describe(i, r, h)));
            }
            // Where the ray was aimed: t_max against the distance to the target, and how far the
            // ray's end lies from the target triangle's plane (against f32 spacing there).
            if let Some(tg) = ctx.targets.get(i) {
                let v = |a: Vec3| [a.x as f64, a.y as f64, a.z as f64];
                let (o, d, p) = (v(r.o), v(r.d), v(tg.p));
                let dist =
                    ((p[0] - o[0]).powi(2) + (p[1] - o[1]).powi(2) + (p[2] - o[2]).powi(2)).sqrt();
                let mut s = format!(
                    "target ({:.5}, {:.5}, {:.5}): distance {dist:.9e}, t_max {:.9e} = distance·(1-{:.3e}), short by {:.3e}",
                    tg.p.x,
                    tg.p.y,
                    tg.p.z,
                    r.t_max,
                    1.0 - tm / dist,
                    dist - tm
                );
                if let Some((g, pr)) = tg.tri {
                    let tri = meshes[g as usize].triangle(pr as usize);
                    let n = f64_normal(tri);
                    let e = [o[0] + d[0] * tm, o[1] + d[1] * tm, o[2] + d[2] * tm];
                    let q = v(tri[0]);
                    let gap =
                        ((e[0] - q[0]) * n[0] + (e[1] - q[1]) * n[1] + (e[2] - q[2]) * n[2]).abs();
                    let cos = (d[0] * n[0] + d[1] * n[1] + d[2] * n[2]).abs();
                    let big = (e[0].abs()).max(e[1].abs()).max(e[2].abs()) as f32;
                    s.push_str(&format!(
                        "; aimed at geom {g} tri {pr} \"{}\"; |cos| to its normal {cos:.2e}, ray end {gap:.2e} from its plane (f32 spacing there {:.2e})",
                        ctx.label(g as usize),
                        f32_ulp(big)
                    ));
                }
                if printed > 0 {
                    // Short form after the first.
                    s = format!(
                        "target: t_max = distance·(1-{:.3e}), short by {:.3e}",
                        1.0 - tm / dist,
                        dist - tm
                    );
                }
                l.push(s);
            }
            for (name, probe) in ctx.probes {
                l.push(match probe(r) {
                    None => format!("{name} closest hit within t_max: none"),
                    Some((t, g, p)) => {
                        let (te, bb) = exact_hit(r, meshes[g as usize].triangle(p as usize));
                        let bmin = bb.iter().cloned().fold(f64::INFINITY, f64::min);
                        format!(
                            "{name} closest hit within t_max: t={t:.9e} (t_max-{:.3e}·t_max), geom {g} tri {p} \"{}\"{} (f64: t={te:.9e}, min barycentric {bmin:.1e})",
                            (r.t_max - t) / r.t_max,
                            ctx.label(g as usize),
                            if ctx.is_target(i, g as usize, p as usize) {
                                " = the TARGET triangle"
                            } else {
                                ""
                            }
                        )
                    }
                });
            }
            l
        } else {
            Vec::new()
        };
        if let Some(rec) = record.as_deref_mut()
            && printed < max_print
        {
            printed += 1;
            let f = |x: &Answer| match x {
                None if occlusion => "clear".to_string(),
                Some(_) if occlusion => "occluded".to_string(),
                None => "miss".to_string(),
                Some((t, g, p)) => {
                    let tri = meshes[*g as usize].triangle(*p as usize);
                    let (te, b) = exact_hit(r, tri);
                    let bmin = b.iter().cloned().fold(f64::INFINITY, f64::min);
                    format!(
                        "t={t:.6e} (geom {g}, tri {p}; f64: t={te:.6e}, min barycentric {bmin:.1e})"
                    )
                }
            };
            rec.push(format!(
                "ray {i}: {ours_name} {} vs {theirs_name} {}; o=({:.5}, {:.5}, {:.5}) d=({:.5}, {:.5}, {:.5}) t_max={:.4e}",
                f(a),
                f(b),
                r.o.x,
                r.o.y,
                r.o.z,
                r.d.x,
                r.d.y,
                r.d.z,
                r.t_max
            ));
            rec.extend(f64_lines.into_iter().map(|l| format!("    {l}")));
        }
    }
    if let Some(rec) = record.as_deref_mut()
        && occlusion
        && bad > 0
    {
        let list = |v: &[(String, usize)]| {
            v.iter()
                .map(|(k, n)| format!("{n}× {k}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        rec.push(format!(
            "f64 over all {bad} disagreements: {} occluded ({} as {ours_name} said, {} as {theirs_name} said), {} clear ({} as {theirs_name} said, {} as {ours_name} said)",
            tally.f64_occluded,
            tally.right[0],
            tally.right[1],
            tally.f64_clear,
            tally.right_clear[1],
            tally.right_clear[0],
        ));
        if tally.cos_target.0 <= tally.cos_target.1 {
            rec.push(format!(
                "  |cos| between ray and the aimed-at triangle's normal in [{:.2e}, {:.2e}]",
                tally.cos_target.0, tally.cos_target.1
            ));
        }
        if tally.f64_occluded > 0 {
            rec.push(format!(
                "  nearest f64 occluder: {}; (t_max - t)/t_max in [{:.3e}, {:.3e}]",
                list(&tally.by_occluder),
                tally.gap_occ.0,
                tally.gap_occ.1
            ));
        }
        if tally.f64_clear > 0 {
            rec.push(format!(
                "  f64-clear rays, first triangle beyond t_max: {}; (t - t_max)/t_max in [{:.3e}, {:.3e}]",
                list(&tally.by_beyond),
                tally.gap_beyond.0,
                tally.gap_beyond.1
            ));
        }
    }
    (bad, other)
}

fn run_case(case: &Case, opts: &Options, device: &Device, out: &mut Report) -> Result<(), String> {
    let meshes = meshes(&case.scene);
    let tris: usize = meshes.iter().map(|m| m.triangle_count()).sum();
    eprintln!(
        "[{}] {} meshes, {} triangles: building",
        case.name,
        meshes.len(),
        tris
    );

    // Builds (best of 3 each).
    let build_reps = 3;
    let t_ours8 = best_of(build_reps, || Accel::build_with(&case.scene, Width::Best));
    let t_ours4 = best_of(build_reps, || Accel::build_with(&case.scene, Width::Four));
    let accel = Accel::build_with(&case.scene, Width::Best);
    let accel4 = Accel::build_with(&case.scene, Width::Four);
    let mut t_embree = Vec::new();
    let mut scenes = Vec::new();
    for q in [Quality::Default, Quality::High] {
        let mut best = f64::INFINITY;
        for _ in 0..build_reps {
            let t0 = Instant::now();
            let s = embree::Scene::new(device, &meshes, q)?;
            best = best.min(t0.elapsed().as_secs_f64());
            drop(s);
        }
        t_embree.push(best);
        scenes.push(embree::Scene::new(device, &meshes, q)?);
    }
    let escene = |q: Quality| &scenes[if q == Quality::Default { 0 } else { 1 }];
    let (_, radius) = case.scene.bounds().bounding_sphere();
    let tol_abs = 1e-6 * radius;

    let sets = ray_sets(case, &accel, opts.side);
    let light = Light::for_scene(&case.scene);
    out.scenes.push(format!(
        "| {} | {} | {} | {} | {} | {} | {} | {} / {} |",
        case.name,
        meshes.len(),
        tris,
        case.skipped_analytic,
        match case.camera {
            CameraKind::BoundingSphere => "bounding sphere",
            CameraKind::SceneCamera => "scene camera",
        },
        light.describe(),
        sets.primary.len(),
        sets.diffuse.len(),
        sets.shadow.len(),
    ));
    out.builds.push(format!(
        "| {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2}× |",
        case.name,
        tris,
        t_ours8 * 1e3,
        t_ours4 * 1e3,
        t_embree[0] * 1e3,
        t_embree[1] * 1e3,
        t_ours8 / t_ours4,
    ));

    let mut rh_buf: Vec<RTCRayHit> = Vec::new();
    let mut r_buf: Vec<RTCRay> = Vec::new();
    for (kind, rays) in [
        (SetKind::Primary, &sets.primary),
        (SetKind::Diffuse, &sets.diffuse),
        (SetKind::Shadow, &sets.shadow),
    ] {
        eprintln!("[{}] {} rays: {}", case.name, kind.name(), rays.len());
        let n = rays.len();
        let coherent = kind == SetKind::Primary;
        let occlusion = kind == SetKind::Shadow;
        let fill_rh = |buf: &mut Vec<RTCRayHit>| {
            buf.clear();
            buf.extend(
                rays.iter()
                    .enumerate()
                    .map(|(i, r)| embree::to_rtc_rayhit(r, i as u32)),
            );
        };
        let fill_r = |buf: &mut Vec<RTCRay>| {
            buf.clear();
            buf.extend(
                rays.iter()
                    .enumerate()
                    .map(|(i, r)| embree::to_rtc_ray(r, i as u32)),
            );
        };

        // Answers, for the agreement check (against ours 8-wide).
        let answers = |accel: &Accel| -> Vec<Answer> {
            if occlusion {
                rays.iter()
                    .map(|r| accel.occluded(r).then_some((0.0, 0, 0)))
                    .collect()
            } else {
                rays.iter()
                    .map(|r| {
                        accel
                            .intersect(r)
                            .map(|h| (h.t, accel.representation(&h).shape, h.prim))
                    })
                    .collect()
            }
        };
        let ours = answers(&accel);
        let closest = |a: &'_ Accel, r: &Ray| -> Answer {
            a.intersect(r)
                .map(|h| (h.t, a.representation(&h).shape, h.prim))
        };
        let probe8 = |r: &Ray| closest(&accel, r);
        let probe4 = |r: &Ray| closest(&accel4, r);
        let probe_e = |r: &Ray| {
            escene(Quality::Default)
                .intersect(r)
                .map(|h| (h.t, h.geom, h.prim))
        };
        let targets: &[ShadowTarget] = if occlusion { &sets.targets } else { &[] };
        let ctx = |probes| Context {
            meshes: &meshes,
            labels: &case.labels,
            targets,
            probes,
        };
        let probes4: [Probe; 2] = [("ours 8-wide", &probe8), ("ours 4-wide", &probe4)];
        let probes_e: [Probe; 2] = [("ours 8-wide", &probe8), ("Embree E-def", &probe_e)];
        let (ctx4, ctx_e) = (ctx(&probes4[..]), ctx(&probes_e[..]));
        let mut details4 = Vec::new();
        let (disagree4, other_prim4) = compare(
            ("ours 8-wide", "ours 4-wide"),
            &ours,
            &answers(&accel4),
            rays,
            &ctx4,
            occlusion,
            tol_abs,
            &mut Some(&mut details4),
            opts.max_print,
        );
        let mut disagree = Vec::new();
        let mut other_prim = Vec::new();
        let mut details = Vec::new();
        for (vi, &(_, q, stream)) in VARIANTS.iter().enumerate() {
            let s = escene(q);
            let theirs: Vec<Answer> = match (occlusion, stream) {
                (false, false) => rays
                    .iter()
                    .map(|r| s.intersect(r).map(|h| (h.t, h.geom, h.prim)))
                    .collect(),
                (true, false) => rays
                    .iter()
                    .map(|r| s.occluded(r).then_some((0.0, 0, 0)))
                    .collect(),
                (false, true) => {
                    fill_rh(&mut rh_buf);
                    s.intersect_stream(&mut rh_buf, coherent);
                    rh_buf
                        .iter()
                        .map(|rh| rayhit_result(rh).map(|h| (h.t, h.geom, h.prim)))
                        .collect()
                }
                (true, true) => {
                    fill_r(&mut r_buf);
                    s.occluded_stream(&mut r_buf, coherent);
                    r_buf
                        .iter()
                        .map(|r| ray_occluded(r).then_some((0.0, 0, 0)))
                        .collect()
                }
            };
            let mut rec = (vi == 0).then_some(&mut details);
            let (bad, other) = compare(
                ("ours 8-wide", "Embree"),
                &ours,
                &theirs,
                rays,
                &ctx_e,
                occlusion,
                tol_abs,
                &mut rec,
                opts.max_print,
            );
            disagree.push(bad);
            other_prim.push(other);
        }
        let hits = ours.iter().filter(|a| a.is_some()).count();

        // Timing: best of N, each backend in turn on the same rays (ours 8-wide, ours 4-wide,
        // then the Embree variants: the order of SetResult::mrays).
        let mut secs = Vec::new();
        for a in [&accel, &accel4] {
            secs.push(if occlusion {
                best_of(opts.reps, || rays.iter().filter(|r| a.occluded(r)).count())
            } else {
                best_of(opts.reps, || {
                    rays.iter()
                        .filter_map(|r| a.intersect(r))
                        .map(|h| h.t)
                        .sum::<f32>()
                })
            });
        }
        for &(_, q, stream) in &VARIANTS {
            let s = escene(q);
            secs.push(match (occlusion, stream) {
                (false, false) => best_of(opts.reps, || {
                    rays.iter()
                        .filter_map(|r| s.intersect(r))
                        .map(|h| h.t)
                        .sum::<f32>()
                }),
                (true, false) => {
                    best_of(opts.reps, || rays.iter().filter(|r| s.occluded(r)).count())
                }
                (false, true) => best_of(opts.reps, || {
                    fill_rh(&mut rh_buf);
                    s.intersect_stream(&mut rh_buf, coherent);
                    rh_buf
                        .iter()
                        .filter_map(rayhit_result)
                        .map(|h| h.t)
                        .sum::<f32>()
                }),
                (true, true) => best_of(opts.reps, || {
                    fill_r(&mut r_buf);
                    s.occluded_stream(&mut r_buf, coherent);
                    r_buf.iter().filter(|r| ray_occluded(r)).count()
                }),
            });
        }
        out.sets.push(SetResult {
            case: case.name.clone(),
            kind,
            rays: n,
            hit_frac: hits as f64 / n.max(1) as f64,
            mrays: secs.iter().map(|s| n as f64 / s / 1e6).collect(),
            disagree,
            other_prim,
            disagree4,
            other_prim4,
            details,
            details4,
        });
    }
    Ok(())
}

/// Whether `Width::Best` gives the 8-wide AVX2 tree on this CPU.
fn avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    return pathspace_accel::bvh8::supported();
    #[cfg(not(target_arch = "x86_64"))]
    return false;
}

#[derive(Default)]
struct Report {
    scenes: Vec<String>,
    builds: Vec<String>,
    sets: Vec<SetResult>,
}

fn main() {
    let opts = parse_args();
    let device = Device::new(&opts.embree_config).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    type Loader = Box<dyn Fn() -> Result<Case, String>>;
    let cases: Vec<(&str, Loader)> = vec![
        (
            "bunny",
            Box::new(|| obj_case("bunny", "stanford-bunny.obj")),
        ),
        (
            "buddha",
            Box::new(|| obj_case("buddha", "happy-buddha-100k.obj")),
        ),
        (
            "cornell-box",
            Box::new(|| xml_case("cornell-box", &root().join("scenes/cornell-box.xml"))),
        ),
        (
            "cbox-mitsuba",
            Box::new(|| {
                xml_case(
                    "cbox-mitsuba",
                    &root().join("../shared/refs/scenes/cbox/scene.xml"),
                )
            }),
        ),
    ];
    let mut report = Report::default();
    let mut skipped = Vec::new();
    for (name, make) in &cases {
        if opts.only.as_deref().is_some_and(|o| !name.contains(o)) {
            continue;
        }
        match make().and_then(|c| run_case(&c, &opts, &device, &mut report)) {
            Ok(()) => {}
            Err(e) => {
                eprintln!("skipping {name}: {e}");
                skipped.push(format!("{name} ({e})"));
            }
        }
    }

    let v = device.version();
    println!(
        "# Embree {}.{}.{} vs pathspace-accel BVH — single thread, best of {} runs\n",
        v / 10000,
        (v / 100) % 100,
        v % 100,
        opts.reps
    );
    println!(
        "Ours, both measured: **ours8** = `pathspace_accel::Accel::build_with(.., Width::Best)` \
         ({}) and **ours4** = `Accel::build_with(.., Width::Four)` (4-wide SSE tree), from \
         commit {}. Agreement is checked against ours8.\n",
        if avx2_fma() {
            "8-wide AVX2 tree: this CPU has AVX2"
        } else {
            "this CPU lacks AVX2, so this is the 4-wide tree too"
        },
        env!("ACCEL_SOURCE")
    );
    println!(
        "Embree device config `{}`; ray streams supported: {}. Seed {SEED:#x}; t tolerance \
         {T_REL_TOL:e} relative + 1e-6·r absolute.\n",
        opts.embree_config,
        device.streams_supported()
    );
    if !skipped.is_empty() {
        println!("Skipped: {}\n", skipped.join(", "));
    }
    println!("## Scenes\n");
    println!(
        "| scene | meshes | triangles | analytic shapes skipped | primary camera | shadow target | primary rays | diffuse / shadow rays |"
    );
    println!("|---|---:|---:|---:|---|---|---:|---:|");
    report.scenes.iter().for_each(|l| println!("{l}"));
    println!("\n## Build time (ms, best of 3, one thread)\n");
    println!(
        "| scene | triangles | ours 8-wide (Width::Best) | ours 4-wide (Width::Four) | Embree default (medium) | Embree high | ours8 / ours4 (time) |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|");
    report.builds.iter().for_each(|l| println!("{l}"));
    println!(
        "\n## Throughput (million rays/s, best of {}, one thread)\n",
        opts.reps
    );
    println!(
        "E-def / E-high: Embree build quality default (medium) / high. `1` = rtcIntersect1 / \
         rtcOccluded1 per ray (conversion from our Ray included); `1M` = rtcIntersect1M / \
         rtcOccluded1M over the whole set (filling the RTCRayHit array included; COHERENT \
         context flag for primary rays). Shadow rows are occlusion queries; the others closest hit. \
         Ratios are of throughputs (> 1× = the numerator is faster); hit % is ours8's.\n"
    );
    println!(
        "| scene | rays | count | hit % | ours8 | ours4 | E-def 1 | E-def 1M | E-high 1 | E-high 1M | ours8 / ours4 | E-def 1 / ours8 | best Embree / ours8 | E-def 1 / ours4 | best Embree / ours4 |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for s in &report.sets {
        let m = &s.mrays;
        let best = m[EMBREE0..].iter().cloned().fold(0.0, f64::max);
        println!(
            "| {} | {} | {} | {:.1} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2}× | {:.2}× | {:.2}× | {:.2}× | {:.2}× |",
            s.case,
            s.kind.name(),
            s.rays,
            100.0 * s.hit_frac,
            m[OURS8],
            m[OURS4],
            m[EMBREE0],
            m[EMBREE0 + 1],
            m[EMBREE0 + 2],
            m[EMBREE0 + 3],
            m[OURS8] / m[OURS4],
            m[EMBREE0] / m[OURS8],
            best / m[OURS8],
            m[EMBREE0] / m[OURS4],
            best / m[OURS4],
        );
    }
    println!("\n## Agreement with ours 8-wide (rays that differ in hit/miss or in t)\n");
    println!(
        "| scene | rays | count | ours4 | E-def 1 | E-def 1M | E-high 1 | E-high 1M | same t, other triangle (ours4) | same t, other triangle (E-def 1) |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for s in &report.sets {
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            s.case,
            s.kind.name(),
            s.rays,
            s.disagree4,
            s.disagree[0],
            s.disagree[1],
            s.disagree[2],
            s.disagree[3],
            s.other_prim4,
            s.other_prim[0]
        );
    }
    let any4: Vec<_> = report
        .sets
        .iter()
        .filter(|s| !s.details4.is_empty())
        .collect();
    if !any4.is_empty() {
        println!(
            "\nDisagreements of ours 4-wide with ours 8-wide (first {} per set):\n",
            opts.max_print
        );
        println!("```");
        for s in any4 {
            println!("{} / {}:", s.case, s.kind.name());
            s.details4.iter().for_each(|d| println!("  {d}"));
        }
        println!("```");
    }
    let any: Vec<_> = report
        .sets
        .iter()
        .filter(|s| !s.details.is_empty())
        .collect();
    if !any.is_empty() {
        println!(
            "\nDisagreements of E-def 1 with ours 8-wide (first {} per set):\n",
            opts.max_print
        );
        println!("```");
        for s in any {
            println!("{} / {}:", s.case, s.kind.name());
            s.details.iter().for_each(|d| println!("  {d}"));
        }
        println!("```");
    }
}
