use super::*;
use pathspace_math::glam::Vec3A;
use pathspace_math::{Pcg32, Vec3, sampling::square_to_uniform_sphere};
use pathspace_scene::{MaterialId, ShapeInstance, TriangleMesh};
use std::sync::Arc;

fn scene_of(shapes: Vec<Shape>) -> Scene {
    let mut s = Scene::default();
    for (i, shape) in shapes.into_iter().enumerate() {
        let object = s.push_object(None, pathspace_scene::ObjectKind::Shape(i));
        s.shapes.push(ShapeInstance {
            object,
            type_name: "test".into(),
            shape,
            material: MaterialId(0),
            emission: None,
        });
    }
    s
}

/// A bumpy closed-ish mesh big enough to need a real hierarchy.
fn sphere_mesh(center: Vec3, r: f32, n: usize) -> TriangleMesh {
    let mut m = TriangleMesh::default();
    for i in 0..=n {
        for j in 0..=2 * n {
            let th = std::f32::consts::PI * i as f32 / n as f32;
            let ph = std::f32::consts::PI * j as f32 / n as f32;
            m.positions
                .push(center + r * Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()));
        }
    }
    let w = (2 * n + 1) as u32;
    for i in 0..n as u32 {
        for j in 0..2 * n as u32 {
            let a = i * w + j;
            m.indices.push([a, a + w, a + 1]);
            m.indices.push([a + 1, a + w, a + w + 1]);
        }
    }
    m.remove_degenerate();
    m
}

/// Brute force over all triangles: the reference the BVH must agree with.
fn brute(scene: &Scene, ray: &Ray) -> Option<f32> {
    let mut best: Option<f32> = None;
    for s in &scene.shapes {
        let Shape::Mesh(m) = &s.shape else { continue };
        for i in 0..m.triangle_count() {
            let t = crate::triangle::TriAccel::new(m.triangle(i), 0, 0);
            if let Some((th, ..)) = t.intersect(
                &crate::triangle::ShearedRay::of(ray),
                best.unwrap_or(ray.t_max),
            ) {
                best = Some(th);
            }
        }
    }
    best
}

fn check_against_brute(scene: &Scene, accel: &Accel, ray: &Ray) -> Option<f32> {
    let hit = accel.intersect(ray);
    // The hit names its triangle (group and index): that triangle alone is hit at its t.
    if let Some(h) = &hit {
        let Shape::Mesh(m) = &scene.shapes[h.group.0 as usize].shape else {
            panic!("hit on a non-mesh {h:?}")
        };
        let alone = crate::triangle::TriAccel::new(m.triangle(h.prim as usize), 0, 0)
            .intersect(&crate::triangle::ShearedRay::of(ray), f32::INFINITY);
        assert_eq!(alone.map(|(t, ..)| t), Some(h.t), "{h:?} for {ray:?}");
    }
    let a = hit.map(|h| h.t);
    let b = brute(scene, ray);
    match (a, b) {
        (Some(x), Some(y)) => assert!((x - y).abs() < 1e-4, "{x} vs {y} for {ray:?}"),
        (None, None) => {}
        other => panic!("mismatch {other:?} for {ray:?}"),
    }
    assert_eq!(accel.occluded(ray), b.is_some(), "{ray:?}");
    // Segments that end before or after the nearest surface (any-hit queries visit the
    // children in no particular order, so they must still respect t_max).
    if let Some(t) = b {
        for (f, blocked) in [(0.99, false), (1.01, true)] {
            let segment = Ray::with_t_max(ray.o, ray.d, t * f);
            assert_eq!(accel.occluded(&segment), blocked, "{segment:?}");
        }
    }
    b
}

#[test]
fn bvh_agrees_with_brute_force() {
    let scene = scene_of(vec![
        // 9,000 triangles: big enough that the build makes subtrees in parallel.
        Shape::Mesh(Arc::new(sphere_mesh(Vec3::ZERO, 1.0, 48))),
        Shape::Mesh(Arc::new(sphere_mesh(Vec3::new(1.5, 0.2, 0.0), 0.7, 16))),
        Shape::Mesh(Arc::new(TriangleMesh::rectangle())),
    ]);
    for width in [Width::Best, Width::Four] {
        let accel = Accel::build_with(&scene, width);
        let mut rng = Pcg32::new(11, 3);
        let mut hits = 0;
        for _ in 0..4000 {
            let o = square_to_uniform_sphere(rng.next_2d()) * 4.0;
            let target = square_to_uniform_sphere(rng.next_2d()) * 1.2;
            let ray = Ray::new(o, (target - o).normalize());
            hits += check_against_brute(&scene, &accel, &ray).is_some() as usize;
        }
        assert!(hits > 1000, "test rays should mostly hit ({hits})");
        // Directions with zero components: the slab tests must not turn 0 · ∞ into a miss
        // or a hit (the sphere meshes' boxes are hit or missed along each axis alone).
        let mut axis_hits = 0;
        for _ in 0..2000 {
            let mut d = square_to_uniform_sphere(rng.next_2d());
            let zero = rng.next_u32() % 7;
            for a in 0..3 {
                if zero & (1 << a) != 0 {
                    // Both zeros: −0 (as in -Vec3::X) has a negative reciprocal.
                    d[a] = if rng.next_u32() & 1 == 0 { 0.0 } else { -0.0 };
                }
            }
            if d.length() < 1e-3 {
                continue;
            }
            let d = d.normalize();
            let o =
                (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5) * 3.0 - d * 4.0;
            let ray = Ray::new(o, d);
            axis_hits += check_against_brute(&scene, &accel, &ray).is_some() as usize;
        }
        assert!(
            axis_hits > 300,
            "axis-parallel rays should often hit ({axis_hits})"
        );
    }
}

#[test]
fn the_widest_tree_is_used_where_the_cpu_has_it() {
    let shape = Shape::Mesh(Arc::new(sphere_mesh(Vec3::ZERO, 1.0, 8)));
    let width = |w| match Blas::build_with(&shape, w) {
        Blas::Bvh { bvh, .. } => bvh.width(),
        _ => unreachable!("a 256-triangle mesh gets a hierarchy"),
    };
    assert_eq!(width(Width::Four), 4);
    #[cfg(target_arch = "x86_64")]
    let best = if crate::bvh8::supported() { 8 } else { 4 };
    #[cfg(not(target_arch = "x86_64"))]
    let best = 4;
    assert_eq!(width(Width::Best), best);
}

#[test]
fn both_widths_find_the_same_hits() {
    let scene = scene_of(vec![
        Shape::Mesh(Arc::new(sphere_mesh(Vec3::ZERO, 1.0, 40))),
        Shape::Mesh(Arc::new(sphere_mesh(Vec3::new(0.9, 0.2, 0.0), 0.7, 30))),
    ]);
    let (a, b) = (
        Accel::build_with(&scene, Width::Best),
        Accel::build_with(&scene, Width::Four),
    );
    let mut rng = Pcg32::new(5, 9);
    for _ in 0..20_000 {
        let o = square_to_uniform_sphere(rng.next_2d()) * 3.0;
        let target = square_to_uniform_sphere(rng.next_2d()) * 1.1;
        let ray = Ray::new(o, (target - o).normalize());
        assert_eq!(a.intersect(&ray), b.intersect(&ray), "{ray:?}");
    }
}

#[test]
fn analytic_sphere_and_disk_hits() {
    let scene = scene_of(vec![
        Shape::Sphere {
            center: Vec3::new(0.0, 0.0, 5.0),
            radius: 1.0,
            flip_normals: false,
        },
        Shape::Disk {
            to_world: Transform::translate(Vec3::new(0.0, 3.0, 0.0)),
        },
    ]);
    let accel = Accel::build(&scene);
    let h = accel.intersect(&Ray::new(Vec3::ZERO, Vec3::Z)).unwrap();
    assert!((h.t - 4.0).abs() < 1e-5);
    assert_eq!(accel.hit_object(&h), ObjectId(0));
    // From inside the sphere the far side is hit.
    let h = accel
        .intersect(&Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::Z))
        .unwrap();
    assert!((h.t - 1.0).abs() < 1e-5);
    let h = accel
        .intersect(&Ray::new(Vec3::new(0.5, 3.0, -2.0), Vec3::Z))
        .unwrap();
    assert_eq!(h.group, GroupId(1));
    assert!((h.t - 2.0).abs() < 1e-5);
    assert!(
        accel
            .intersect(&Ray::new(Vec3::new(1.5, 3.0, -2.0), Vec3::Z))
            .is_none()
    );
}

#[test]
fn representations_are_chosen_by_the_caller() {
    let scene = scene_of(vec![Shape::Mesh(Arc::new(TriangleMesh::rectangle()))]);
    let mut accel = Accel::build(&scene);
    let original = accel.top_level().group(GroupId(0))[0].clone();
    let proxy = Representation {
        to_world: Some(Transform::translate(Vec3::new(5.0, 0.0, 0.0))),
        object: ObjectId(7),
        ..original.clone()
    };
    accel.set_representations(GroupId(0), vec![original, proxy]);
    let ray = Ray::new(Vec3::new(5.0, 0.0, -1.0), Vec3::Z);
    // The joint box covers both; the original is not under this ray, the proxy is.
    assert!(accel.intersect(&ray).is_none());
    let h = accel.intersect_with(&ray, &mut |_, _| Some(1)).unwrap();
    assert_eq!((h.rep, accel.hit_object(&h)), (1, ObjectId(7)));
    assert!((h.t - 1.0).abs() < 1e-6);
    assert!(accel.occluded_with(&ray, &mut |_, _| Some(1)));
    assert!(!accel.occluded_with(&ray, &mut |_, _| None));
    // One representation alone: the same hit, and none from the other one or out of range.
    let g = GroupId(0);
    let alone = accel.intersect_representation(&ray, g, 1).unwrap();
    assert_eq!((alone.t, alone.prim, alone.rep), (h.t, h.prim, 1));
    assert!(accel.intersect_representation(&ray, g, 0).is_none());
    assert!(
        accel
            .intersect_representation(&Ray { t_max: 0.5, ..ray }, g, 1)
            .is_none()
    );
    assert!(accel.intersect_representation(&ray, g, 2).is_none());
    assert!(
        accel
            .intersect_representation(&ray, GroupId(9), 0)
            .is_none()
    );
}

#[test]
fn rays_through_a_shared_edge_hit_one_of_its_triangles() {
    // The rectangle is split along x = y; rays in the plane x = y meet it on that diagonal,
    // as the pixel centres on the diagonal of a symmetric view of the Cornell box's walls do.
    // Möller–Trumbore on per-triangle edges let hundreds of these through both triangles.
    let rect = Shape::Mesh(Arc::new(TriangleMesh::rectangle()));
    let scene = scene_of(vec![rect.clone()]);
    let list = Blas::build(&rect);
    assert!(matches!(list, Blas::List { .. }));
    let mut rng = Pcg32::new(3, 4);
    for width in [Width::Best, Width::Four] {
        let accel = Accel::build_with(&scene, width);
        let mut missed = 0;
        for _ in 0..100_000 {
            let a = 0.1 * (rng.next_f32() - 0.5);
            let b = 1.6 * (rng.next_f32() - 0.5);
            let h = 1.0 + 4.0 * rng.next_f32();
            let o = Vec3::new(a, a, h);
            let ray = Ray::new(o, (Vec3::new(b, b, 0.0) - o).normalize());
            let hit = accel.intersect(&ray).is_some();
            missed += (!hit || !accel.occluded(&ray) || list.intersect(&ray).is_none()) as u32;
        }
        assert_eq!(
            missed, 0,
            "rays through the diagonal passed between its triangles"
        );
    }
}

#[test]
fn rays_into_the_corners_of_the_cornell_box_stay_inside() {
    // The walls are rectangles rotated into place; their shared edges must leave no gap
    // (exact quarter-turn rotations) that the triangle test could not close (watertight test).
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell-box.xml");
    let scene = pathspace_scene::io::load_mitsuba(&path, &[]).expect("the Cornell box loads");
    let accel = Accel::build(&scene);
    let mut rng = Pcg32::new(8, 1);
    let (mut escaped, mut tried) = (0, 0);
    for i in 0..60_000 {
        // A point on one of the twelve edges of the room [-1, 1]³, seen from inside.
        let (fixed, free) = ((i % 3), rng.next_f32() * 2.0 - 1.0);
        let signs = [(i / 3) % 2, (i / 6) % 2].map(|b| if b == 0 { -1.0 } else { 1.0 });
        let mut target = Vec3::ZERO;
        target[fixed] = free;
        target[(fixed + 1) % 3] = signs[0];
        target[(fixed + 2) % 3] = signs[1];
        // The room is open towards the camera (+z).
        if target.z == 1.0 {
            continue;
        }
        let o = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5) * 1.6;
        let ray = Ray::new(o, (target - o).normalize());
        escaped += accel.intersect(&ray).is_none() as u32;
        tried += 1;
    }
    assert!(tried > 30_000);
    assert_eq!(escaped, 0, "rays left the closed room through its edges");
}

#[test]
fn a_deep_unbalanced_tree_reaching_far_is_traced_exactly() {
    // Squares at exponentially growing distances (up to 5e23): the SAH peels one off per
    // split, so the binary tree reaches its depth cap and the wide trees keep most of that
    // depth (the traversal stack must hold it). The rays run along −x, whose −0 components
    // and hits far beyond 1e19 the slab tests must get right.
    let mut m = TriangleMesh::default();
    for k in 0..300u32 {
        let x = 1.2f32.powi(k as i32);
        let base = m.positions.len() as u32;
        for (y, z) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            m.positions.push(Vec3::new(x, y, z));
        }
        m.indices.push([base, base + 1, base + 2]);
        m.indices.push([base + 2, base + 3, base]);
    }
    let scene = scene_of(vec![Shape::Mesh(Arc::new(m))]);
    for width in [Width::Best, Width::Four] {
        let accel = Accel::build_with(&scene, width);
        let mut rng = Pcg32::new(2, 2);
        for _ in 0..200 {
            // From far out, back towards the origin: every square is in the way, nearest last.
            let o = Vec3::new(1e24, rng.next_f32() - 0.5, rng.next_f32() - 0.5);
            let ray = Ray::new(o, -Vec3::X);
            check_against_brute(&scene, &accel, &ray);
        }
    }
}

/// A tiny mesh's list of SIMD packets (two here, one of them partly filled) gives exactly what
/// testing its triangles one by one gives: the same nearest triangle, distance and
/// barycentrics, and the same occlusion of segments.
#[test]
fn triangle_lists_answer_like_one_triangle_at_a_time() {
    let mut m = sphere_mesh(Vec3::ZERO, 1.0, 2);
    m.indices.truncate(6);
    let n = m.triangle_count();
    let list = Blas::build(&Shape::Mesh(Arc::new(m.clone())));
    assert!(matches!(list, Blas::List { .. }) && n > 4, "{n} triangles");
    let tris: Vec<_> = (0..n)
        .map(|i| crate::triangle::TriAccel::new(m.triangle(i), i as u32, 0))
        .collect();
    let mut rng = Pcg32::new(8, 1);
    let mut hits = 0;
    for k in 0..20_000 {
        let o = square_to_uniform_sphere(rng.next_2d()) * 3.0;
        let target = square_to_uniform_sphere(rng.next_2d()) * 0.9;
        let t_max = if k % 2 == 0 { f32::INFINITY } else { 3.0 };
        let ray = Ray::with_t_max(o, (target - o).normalize(), t_max);
        let sheared = crate::triangle::ShearedRay::of(&ray);
        let mut expected = None;
        let mut t_near = ray.t_max;
        for t in &tris {
            if let Some((th, u, v)) = t.intersect(&sheared, t_near) {
                t_near = th;
                expected = Some((th, t.prim, u, v));
            }
        }
        assert_eq!(list.intersect(&ray), expected, "{ray:?}");
        assert_eq!(list.occluded(&ray), expected.is_some(), "{ray:?}");
        hits += expected.is_some() as u32;
    }
    assert!(hits > 2000 && hits < 18_000, "{hits} hits: test both");
}

/// A ray asks the caller for a representation in exactly the groups whose joint box it
/// reaches (the pick of appendix A happens there): with one traced group (a bare leaf, which
/// the wide tree visits untested) and with several.
#[test]
fn the_caller_is_asked_in_the_groups_whose_box_the_ray_reaches() {
    let center = |i: usize| Vec3::new(3.0 * i as f32, (i % 2) as f32, 0.5 * i as f32);
    for n in [1usize, 2, 6] {
        let shapes = (0..n)
            .map(|i| Shape::Mesh(Arc::new(sphere_mesh(center(i), 1.0, 6))))
            .collect();
        let scene = scene_of(shapes);
        let mut accel = Accel::build(&scene);
        for g in 0..n as u32 {
            accel.make_dynamic(GroupId(g));
        }
        let mut rng = Pcg32::new(n as u64, 3);
        let (mut reached, mut missed) = (0, 0);
        for _ in 0..2000 {
            let o = Vec3::new(
                rng.next_f32() * 24.0 - 6.0,
                rng.next_f32() * 8.0 - 4.0,
                rng.next_f32() * 8.0 - 4.0,
            );
            // Towards somewhere around a group, so that rays reach, miss and stop short.
            let g = ((rng.next_f32() * n as f32) as usize).min(n - 1);
            let around = square_to_uniform_sphere(rng.next_2d()) * 2.0 * rng.next_f32();
            let target = center(g) + around;
            let ray = Ray::with_t_max(o, (target - o).normalize(), rng.next_f32() * 20.0);
            let mut asked = vec![];
            // Choosing nothing leaves t_max as it is: every group reached is asked.
            accel.intersect_with(&ray, &mut |g, _| {
                asked.push(g.0);
                None
            });
            asked.sort_unstable();
            let (o, inv_d) = (Vec3A::from(ray.o), Vec3A::from(ray.d).recip());
            let expected: Vec<u32> = (0..n as u32)
                .filter(|&g| {
                    let b = crate::bvh2::BoxA::new(&accel.top_level().group_bounds(GroupId(g)));
                    b.hit(o, inv_d, ray.t_max).is_some()
                })
                .collect();
            assert_eq!(asked, expected, "{n} groups, {ray:?}");
            reached += usize::from(!expected.is_empty());
            missed += usize::from(expected.len() < n);
        }
        assert!(reached > 100 && missed > 100, "{n}: {reached} {missed}");
    }
}

/// A proxy moved again and again (the static level's group leaf refitted, not rebuilt) is
/// traced where it now lies, among merged meshes, in trees of both widths: the same hits as
/// brute force over the scene with that mesh moved.
#[test]
fn a_proxy_moved_again_and_again_is_traced_where_it_lies() {
    let ball = |c: Vec3| Shape::Mesh(Arc::new(sphere_mesh(c, 1.0, 8)));
    let centers = [
        Vec3::ZERO,
        Vec3::new(3.0, 0.0, 0.0),
        Vec3::new(0.0, 3.0, 0.0),
    ];
    let scene = scene_of(centers.map(ball).to_vec());
    for width in [Width::Best, Width::Four] {
        let mut accel = Accel::build_with(&scene, width);
        let g = GroupId(2);
        let original = accel.top_level().group(g)[0].clone();
        let mut rng = Pcg32::new(5, 9);
        let mut proxy_hits = 0;
        for step in 0..6 {
            let offset = Vec3::new(step as f32, -0.5 * step as f32, 0.3 * step as f32);
            let proxy = Representation {
                to_world: Some(Transform::translate(offset)),
                ..original.clone()
            };
            accel.set_representations(g, vec![original.clone(), proxy]);
            let mut moved = centers;
            moved[2] += offset;
            let reference = scene_of(moved.map(ball).to_vec());
            for k in 0..300 {
                // Towards a ball's middle (well inside its outline), the moved one's old place
                // among them, from anywhere around.
                let aim = [moved[0], moved[1], moved[2], centers[2]][k % 4];
                let target = aim + square_to_uniform_sphere(rng.next_2d()) * 0.4;
                let o = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 16.0
                    - Vec3::splat(8.0);
                let ray = Ray::new(o, (target - o).normalize());
                let got = accel.intersect_with(&ray, &mut |_, _| Some(1));
                let want = brute(&reference, &ray);
                match (got.map(|h| h.t), want) {
                    (Some(a), Some(b)) => assert!((a - b).abs() < 1e-3, "{a} vs {b}, {ray:?}"),
                    (None, None) => {}
                    other => panic!("step {step}: {other:?} for {ray:?}"),
                }
                proxy_hits += usize::from(got.is_some_and(|h| h.rep == 1));
                let blocked = accel.occluded_with(&ray, &mut |_, _| Some(1));
                assert_eq!(blocked, want.is_some(), "step {step}: {ray:?}");
            }
        }
        assert!(proxy_hits > 300, "{proxy_hits}");
    }
}
