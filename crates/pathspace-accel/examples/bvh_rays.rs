//! Traces the BVH benchmark's ray sets a fixed number of times (profiling aid): instruction
//! counts under cachegrind, which a shared machine's load does not blur, for `N=3` minus `N=1`
//! passes, halved, are one pass's. `cargo run --release -p pathspace-accel --example bvh_rays
//! [MESH.obj] [primary|diffuse|shadow]` (default: the bunny's diffuse rays).

#[path = "../benches/common/rays.rs"]
mod rays;
#[path = "../benches/common/shared.rs"]
mod shared;

use pathspace_accel::Accel;
use pathspace_scene::Shape;
use rays::{diffuse_rays, mesh_scene, primary_rays};

fn main() {
    let mut args = std::env::args().skip(1);
    let file = args.next().unwrap_or_else(|| "stanford-bunny.obj".into());
    let kind = args.next().unwrap_or_else(|| "diffuse".into());
    let passes: usize = std::env::var("N")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(1);
    let Some(scene) = mesh_scene(&file) else {
        eprintln!("{file}: mesh not found");
        std::process::exit(1);
    };
    let Shape::Mesh(mesh) = &scene.shapes[0].shape else {
        unreachable!("mesh_scene makes one mesh")
    };
    let accel = Accel::build(&scene);
    let primary = primary_rays(&accel);
    let rays = match kind.as_str() {
        "primary" => primary,
        "diffuse" | "shadow" => diffuse_rays(&accel, mesh, &primary),
        other => {
            eprintln!("unknown ray set {other}: expected primary, diffuse or shadow");
            std::process::exit(1);
        }
    };
    let mut hits = 0;
    for _ in 0..passes {
        hits += if kind == "shadow" {
            rays.iter().filter(|r| accel.occluded(r)).count()
        } else {
            rays.iter().filter(|r| accel.intersect(r).is_some()).count()
        };
    }
    println!(
        "{file} {kind}: {} rays, {hits} hits in {passes} passes",
        rays.len()
    );
}
