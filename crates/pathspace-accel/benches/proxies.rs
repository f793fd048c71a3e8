//! Moving a proxy refits the static level's boxes above its group (the merged triangles are
//! not rebuilt): time per update with 1,000 objects (target under 1 ms) and beside a merged
//! mesh of 100k triangles, and ray throughput through a group with a proxy.

// Only the mesh loader of the shared ray sets is used here.
#[allow(dead_code)]
#[path = "common/rays.rs"]
mod rays;
#[allow(dead_code)]
#[path = "common/shared.rs"]
mod shared;

use criterion::{Criterion, criterion_group, criterion_main};
use pathspace_accel::{Accel, GroupId};
use pathspace_math::{Pcg32, Ray, Transform, Vec3};
use pathspace_scene::{MaterialId, ObjectKind, Scene, Shape, ShapeInstance};

/// 1,000 small spheres on a 10 × 10 × 10 grid.
fn spheres() -> Scene {
    let mut s = Scene::default();
    for i in 0..1000 {
        let c = Vec3::new((i % 10) as f32, (i / 10 % 10) as f32, (i / 100) as f32);
        let object = s.push_object(Some(format!("s{i}")), ObjectKind::Shape(i));
        s.shapes.push(ShapeInstance {
            object,
            type_name: "sphere".into(),
            shape: Shape::Sphere {
                center: c,
                radius: 0.3,
                flip_normals: false,
            },
            material: MaterialId(0),
            emission: None,
        });
    }
    s
}

fn bench(c: &mut Criterion) {
    let scene = spheres();
    let mut accel = Accel::build(&scene);
    let g = GroupId(555);
    let original = accel.top_level().group(g)[0].clone();
    let mut k = 0u32;
    let mut group = c.benchmark_group("proxies/1000-objects");
    group.bench_function("move one proxy (refit)", |b| {
        b.iter(|| {
            k += 1;
            let t = Transform::translate(Vec3::new(0.0, 0.0, (k % 7) as f32 * 0.1));
            let proxy = pathspace_accel::Representation {
                to_world: Some(t),
                ..original.clone()
            };
            accel.set_representations(g, vec![original.clone(), proxy]);
        })
    });
    group.finish();
    moves_beside_a_merged_mesh(c);
    let mut group = c.benchmark_group("proxies/1000-objects");
    let mut rng = Pcg32::new(3, 7);
    let rays: Vec<Ray> = (0..10_000)
        .map(|_| {
            let o = Vec3::new(-2.0, rng.next_f32() * 9.0, rng.next_f32() * 9.0);
            Ray::new(o, Vec3::new(1.0, 0.05, 0.02).normalize())
        })
        .collect();
    group.throughput(criterion::Throughput::Elements(rays.len() as u64));
    group.bench_function("rays choosing representations", |b| {
        b.iter(|| {
            let mut hits = 0;
            for r in &rays {
                let mut flip = false;
                hits += accel
                    .intersect_with(r, &mut |_, reps| {
                        flip = !flip;
                        Some(if reps.len() > 1 && flip { 1 } else { 0 })
                    })
                    .is_some() as u32;
            }
            hits
        })
    });
    group.finish();
}

/// A proxy of a sphere moved beside the Buddha's 100k merged triangles: a refit of the static
/// level, which must not cost a rebuild of its triangles.
fn moves_beside_a_merged_mesh(c: &mut Criterion) {
    let Some(mut scene) = rays::mesh_scene("happy-buddha-100k.obj") else {
        eprintln!("skipping the move beside a merged mesh: mesh not found");
        return;
    };
    let object = scene.push_object(Some("ball".into()), ObjectKind::Shape(1));
    scene.shapes.push(ShapeInstance {
        object,
        type_name: "sphere".into(),
        shape: Shape::Sphere {
            center: Vec3::ZERO,
            radius: 0.05,
            flip_normals: false,
        },
        material: MaterialId(0),
        emission: None,
    });
    let mut accel = Accel::build(&scene);
    let g = GroupId(1);
    let original = accel.top_level().group(g)[0].clone();
    let mut k = 0u32;
    let mut group = c.benchmark_group("proxies/beside-100k-merged-triangles");
    group.bench_function("move one proxy (refit)", |b| {
        b.iter(|| {
            k += 1;
            let t = Transform::translate(Vec3::new(0.0, (k % 7) as f32 * 0.01, 0.0));
            let proxy = pathspace_accel::Representation {
                to_world: Some(t),
                ..original.clone()
            };
            accel.set_representations(g, vec![original.clone(), proxy]);
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
