use pathspace_accel::bvh2::Bvh2;
use pathspace_accel::bvh4::Bvh4;
use pathspace_math::*;
use std::time::Instant;
fn main() {
    let scene = pathspace_scene::io::load_mitsuba(std::path::Path::new("../shared/refs/scenes/cbox/scene.xml"), &[]).unwrap();
    let mut boxes = vec![];
    for s in &scene.shapes { if let pathspace_scene::Shape::Mesh(m) = &s.shape { for i in 0..m.triangle_count() { boxes.push(Bounds3::from_points(m.triangle(i))); } } }
    let b2 = Bvh2::build(&boxes, 4);
    let b4 = Bvh4::from_bvh2(&b2);
    let mut rng = Pcg32::new(1, 1);
    let rays: Vec<Ray> = (0..1_000_000).map(|_| {
        let o = Vec3::new(50.0 + 450.0 * rng.next_f32(), 10.0 + 500.0 * rng.next_f32(), 10.0 + 500.0 * rng.next_f32());
        Ray::new(o, pathspace_math::sampling::square_to_uniform_sphere(rng.next_2d()))
    }).collect();
    for _ in 0..2 {
        let t = Instant::now();
        let mut n = 0u64;
        for r in &rays { b2.traverse(r, |p, tm| { n += p as u64; Some(tm) }); }
        println!("bvh2 {:.1} ns/ray {n}", t.elapsed().as_secs_f64() * 1e9 / 1e6);
        let t = Instant::now();
        let mut n = 0u64;
        for r in &rays { b4.traverse(r, |p, tm| { n += p as u64; Some(tm) }); }
        println!("bvh4 {:.1} ns/ray {n}", t.elapsed().as_secs_f64() * 1e9 / 1e6);
    }
    println!("{} tris, {} bvh2 nodes", boxes.len(), b2.node_count());
}
