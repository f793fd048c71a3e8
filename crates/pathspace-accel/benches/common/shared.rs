//! What the BVH measurements on a bare mesh share between the BVH benchmark, the `bvh_rays`
//! example and `tools/embree-bench`: the mesh as a one-shape scene, and the primary rays.

use pathspace_math::{Ray, Vec3};
use pathspace_scene::{MaterialId, ObjectKind, Scene, Shape, ShapeInstance, TriangleMesh};
use std::sync::Arc;

/// A scene of one mesh, named after its file.
pub fn one_mesh_scene(file: &str, mesh: TriangleMesh) -> Scene {
    let mut s = Scene::default();
    let object = s.push_object(Some(file.into()), ObjectKind::Shape(0));
    s.shapes.push(ShapeInstance {
        object,
        type_name: "obj".into(),
        shape: Shape::Mesh(Arc::new(mesh)),
        material: MaterialId(0),
        emission: None,
    });
    s
}

/// A `side` × `side` grid of rays from c + (0, 0, 3r) onto the plane through the centre `c`
/// of a bounding sphere of radius `r`, covering its disk.
pub fn sphere_grid(c: Vec3, r: f32, side: usize) -> Vec<Ray> {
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
