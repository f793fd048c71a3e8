//! BVH build time and ray throughput (rays/s) on real meshes: coherent primary rays and
//! incoherent diffuse bounce rays, with the widest tree this CPU traverses (8 with AVX2) and
//! with the 4-wide one.

#[path = "common/rays.rs"]
mod rays;
#[path = "common/shared.rs"]
mod shared;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pathspace_accel::{Accel, Width};
use pathspace_math::Ray;
use pathspace_scene::{Scene, Shape};
use rays::{diffuse_rays, mesh_scene, primary_rays};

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
