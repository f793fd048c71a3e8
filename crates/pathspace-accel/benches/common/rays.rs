//! The bunny and Buddha ray sets shared by the BVH benchmark and the `bvh_rays` example: the
//! meshes as one-shape scenes, coherent primary rays and incoherent diffuse bounce rays.

use pathspace_accel::Accel;
use pathspace_math::sampling::square_to_cosine_hemisphere;
use pathspace_math::{Frame, Pcg32, Ray, Vec2, Vec3};
use pathspace_scene::io::obj::load_obj;
use pathspace_scene::{MaterialId, ObjectKind, Scene, Shape, ShapeInstance, TriangleMesh};
use std::path::Path;
use std::sync::Arc;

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

/// Primary rays per set.
pub const RAYS: usize = 100_000;

/// A grid of rays from in front of the mesh onto it.
pub fn primary_rays(accel: &Accel) -> Vec<Ray> {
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
