//! BVH build time and ray throughput (rays/s) on real meshes: coherent primary rays and
//! incoherent diffuse bounce rays.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pathspace_accel::Accel;
use pathspace_math::sampling::square_to_cosine_hemisphere;
use pathspace_math::{Frame, Pcg32, Ray, Vec2, Vec3};
use pathspace_scene::io::obj::load_obj;
use pathspace_scene::{MaterialId, ObjectKind, Scene, Shape, ShapeInstance};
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

fn diffuse_rays(accel: &Accel, primary: &[Ray]) -> Vec<Ray> {
    let mut rng = Pcg32::new(1, 1);
    primary
        .iter()
        .filter_map(|r| {
            let h = accel.intersect(r)?;
            let p = r.at(h.t);
            let n = -r.d;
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
    let mut g = c.benchmark_group(format!("bvh/{file}"));
    g.sample_size(10);
    g.bench_function("build", |b| b.iter(|| Accel::build(&scene)));
    let accel = Accel::build(&scene);
    let primary = primary_rays(&accel);
    let diffuse = diffuse_rays(&accel, &primary);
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
