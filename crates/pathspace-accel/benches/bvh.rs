//! BVH build time and ray throughput (rays/s) on real meshes: coherent primary rays and
//! incoherent diffuse bounce rays, with the widest tree this CPU traverses (8 with AVX2) and
//! with the 4-wide one.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pathspace_accel::{Accel, Width};
use pathspace_math::sampling::square_to_cosine_hemisphere;
use pathspace_math::{Frame, Pcg32, Ray, Vec2, Vec3};
use pathspace_scene::io::obj::load_obj;
use pathspace_scene::{MaterialId, ObjectKind, Scene, Shape, ShapeInstance, TriangleMesh};
use std::path::Path;
use std::sync::Arc;

fn mesh_scene(file: &str) -> Option<Scene> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes/meshes")
        .join(file);
    let path = if path.exists() {
        path
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../shared/assets/meshes")
            .join(file)
    };
    let mesh = load_obj(&path).ok()?;
    let mut s = Scene::default();
    let object = s.push_object(Some(file.into()), ObjectKind::Shape(0));
    s.shapes.push(ShapeInstance {
        object,
        type_name: "obj".into(),
        shape: Shape::Mesh(Arc::new(mesh)),
        material: MaterialId(0),
        emission: None,
    });
    Some(s)
}

const RAYS: usize = 100_000;

fn primary_rays(accel: &Accel) -> Vec<Ray> {
    let b = accel.bounds();
    let (c, r) = b.bounding_sphere();
    let side = (RAYS as f32).sqrt() as usize;
    (0..side * side)
        .map(|i| {
            let (x, y) = (
                (i % side) as f32 / side as f32 - 0.5,
                (i / side) as f32 / side as f32 - 0.5,
            );
            let o = c + Vec3::new(0.0, 0.0, 3.0 * r);
            let target = c + Vec3::new(2.0 * r * x, 2.0 * r * y, 0.0);
            Ray::new(o, (target - o).normalize())
        })
        .collect()
}

/// Cosine-distributed bounce rays from the primary hits, about the hit triangle's geometric
/// normal turned towards the incoming ray.
fn diffuse_rays(accel: &Accel, mesh: &TriangleMesh, primary: &[Ray]) -> Vec<Ray> {
    let mut rng = Pcg32::new(1, 1);
    primary
        .iter()
        .filter_map(|r| {
            let h = accel.intersect(r)?;
            let p = r.at(h.t);
            let [a, b, c] = mesh.triangle(h.prim as usize);
            let ng = (b - a).cross(c - a).normalize();
            let n = if ng.dot(r.d) < 0.0 { ng } else { -ng };
            let d = Frame::from_normal(n).to_world(square_to_cosine_hemisphere(Vec2::new(
                rng.next_f32(),
                rng.next_f32(),
            )));
            Some(Ray::new(p + n * 1e-4 * (1.0 + p.abs().max_element()), d))
        })
        .collect()
}

fn bench_mesh(c: &mut Criterion, file: &str) {
    let Some(scene) = mesh_scene(file) else {
        eprintln!("skipping {file}: mesh not found");
        return;
    };
    let Shape::Mesh(mesh) = &scene.shapes[0].shape else {
        unreachable!("mesh_scene makes one mesh")
    };
    let reference = Accel::build(&scene);
    let primary = primary_rays(&reference);
    let diffuse = diffuse_rays(&reference, mesh, &primary);
    for (name, width) in [("best", Width::Best), ("4-wide", Width::Four)] {
        bench_width(c, &scene, file, name, width, &primary, &diffuse);
    }
}

fn bench_width(
    c: &mut Criterion,
    scene: &Scene,
    file: &str,
    name: &str,
    width: Width,
    primary: &[Ray],
    diffuse: &[Ray],
) {
    let mut g = c.benchmark_group(format!("bvh/{file}/{name}"));
    g.sample_size(10);
    g.bench_function("build", |b| b.iter(|| Accel::build_with(scene, width)));
    let accel = Accel::build_with(scene, width);
    g.throughput(Throughput::Elements(primary.len() as u64));
    g.bench_function("primary_rays", |b| {
        b.iter(|| {
            primary
                .iter()
                .filter(|r| accel.intersect(r).is_some())
                .count()
        })
    });
    g.throughput(Throughput::Elements(diffuse.len() as u64));
    g.bench_function("diffuse_rays", |b| {
        b.iter(|| {
            diffuse
                .iter()
                .filter(|r| accel.intersect(r).is_some())
                .count()
        })
    });
    g.bench_function("diffuse_shadow_rays", |b| {
        b.iter(|| diffuse.iter().filter(|r| accel.occluded(r)).count())
    });
    g.finish();
}

fn bvh(c: &mut Criterion) {
    bench_mesh(c, "stanford-bunny.obj");
    bench_mesh(c, "happy-buddha-100k.obj");
}

criterion_group!(benches, bvh);
criterion_main!(benches);
