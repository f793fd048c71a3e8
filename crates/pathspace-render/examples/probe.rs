use pathspace_math::*;
use pathspace_render::*;
use std::time::Instant;
fn main() {
    let scene = pathspace_scene::io::load_mitsuba(std::path::Path::new("../shared/refs/scenes/cbox/scene.xml"), &[]).unwrap();
    let rs = RenderScene::new(scene);
    let mut rng = Pcg32::new(1, 1);
    let rays: Vec<Ray> = (0..1_000_000).map(|_| {
        let o = Vec3::new(50.0 + 450.0 * rng.next_f32(), 10.0 + 500.0 * rng.next_f32(), 10.0 + 500.0 * rng.next_f32());
        Ray::new(o, pathspace_math::sampling::square_to_uniform_sphere(rng.next_2d()))
    }).collect();
    println!("nodes {} bvh4 nodes", 0);
    for _ in 0..1 {
        let t = Instant::now();
        let n = rays.iter().filter(|r| rs.accel.intersect(r).is_some()).count();
        let dt = t.elapsed().as_secs_f64();
        println!("accel.intersect: {:.1} ns/ray ({n} hits)", dt * 1e9 / rays.len() as f64);
        let t = Instant::now();
        let n = rays.iter().filter(|r| rs.intersect(r).is_some()).count();
        let dt = t.elapsed().as_secs_f64();
        println!("scene.intersect (with interaction): {:.1} ns/ray ({n})", dt * 1e9 / rays.len() as f64);
        let t = Instant::now();
        let n = rays.iter().filter(|r| rs.accel.occluded(&Ray{t_max: 100.0, ..**r})).count();
        let dt = t.elapsed().as_secs_f64();
        println!("occluded t<100: {:.1} ns/ray ({n})", dt * 1e9 / rays.len() as f64);
    }
}
#[allow(dead_code)]
fn stats() {}
