//! The bunny and Buddha ray sets shared by the BVH benchmark and the `bvh_rays` example: the
//! meshes as one-shape scenes, coherent primary rays and incoherent diffuse bounce rays (needs
//! `shared.rs` as the crate's module `shared`).

use pathspace_accel::Accel;
use pathspace_math::sampling::square_to_cosine_hemisphere;
use pathspace_math::{Frame, Pcg32, Ray, Vec2};
use pathspace_scene::io::obj::load_obj;
use pathspace_scene::{Scene, TriangleMesh};
use std::path::Path;

/// A one-mesh scene of `file` from `scenes/meshes` or the shared assets, if present.
pub fn mesh_scene(file: &str) -> Option<Scene> {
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
    Some(crate::shared::one_mesh_scene(file, load_obj(&path).ok()?))
}

/// Primary rays per set.
pub const RAYS: usize = 100_000;

/// A grid of rays from in front of the mesh onto it.
pub fn primary_rays(accel: &Accel) -> Vec<Ray> {
    let (c, r) = accel.bounds().bounding_sphere();
    crate::shared::sphere_grid(c, r, (RAYS as f32).sqrt() as usize)
}

/// Cosine-distributed bounce rays from the primary hits, about the hit triangle's geometric
/// normal turned towards the incoming ray.
pub fn diffuse_rays(accel: &Accel, mesh: &TriangleMesh, primary: &[Ray]) -> Vec<Ray> {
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
