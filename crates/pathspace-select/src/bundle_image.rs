//! Bundled curves drawn over a rendered image: illuminated lines in their objects' colours,
//! depth-tested against the scene's first hits so that what lies behind a surface is dimmed,
//! not drawn through it.

use crate::bundle::{Bundles, illuminated_line, object_color};
use pathspace_math::color::srgb_to_linear;
use pathspace_math::{Rgb, Vec2, Vec3};
use pathspace_render::{PerspectiveCamera, RenderScene, RgbImage};
use rayon::prelude::*;

/// Opacity of a visible line, and of one behind a surface.
const SHOWN: f32 = 0.85;
const HIDDEN: f32 = 0.2;
/// A point counts as in front of the surface seen at its pixel within this relative depth.
const DEPTH_SLACK: f32 = 0.02;

/// Distance from the camera to the first surface through each pixel's centre (infinite where
/// the ray leaves the scene), row-major from the top.
pub fn depth_map(scene: &RenderScene, camera: &PerspectiveCamera) -> Vec<f32> {
    let (w, h) = (camera.width() as usize, camera.height() as usize);
    (0..w * h)
        .into_par_iter()
        .map(|i| {
            let p = Vec2::new((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
            let ray = camera.generate_ray(p);
            scene
                .intersect(&ray)
                .map_or(f32::INFINITY, |si| (si.p - ray.o).length())
        })
        .collect()
}

/// `beauty` dimmed, with every curve of `bundles` drawn over it.
pub fn draw_bundles(
    scene: &RenderScene,
    camera: &PerspectiveCamera,
    beauty: &RgbImage,
    bundles: &Bundles,
) -> RgbImage {
    let (w, h) = (camera.width() as usize, camera.height() as usize);
    let depth = depth_map(scene, camera);
    let mut out = beauty.clone();
    for p in &mut out.pixels {
        *p *= 0.35;
    }
    let eye = camera.position();
    // A head light from above the camera: lines across it shine.
    let light = |p: Vec3| ((eye + Vec3::Y * scene.radius * 0.5) - p).normalize_or_zero();
    for c in &bundles.curves {
        let base = Rgb::from(object_color(c.object).map(srgb_to_linear));
        for piece in c.points.windows(2) {
            let (p0, p1) = (piece[0], piece[1]);
            let t = (p1 - p0).normalize_or_zero();
            let (Some(r0), Some(r1)) = (camera.connect(p0), camera.connect(p1)) else {
                continue;
            };
            let steps = ((r1.raster - r0.raster).abs().max_element() * 2.0)
                .ceil()
                .max(1.0) as usize;
            for k in 0..=steps {
                let f = k as f32 / steps as f32;
                let r = r0.raster.lerp(r1.raster, f);
                let (x, y) = (r.x.floor(), r.y.floor());
                if x < 0.0 || y < 0.0 || x >= w as f32 || y >= h as f32 {
                    continue;
                }
                let i = y as usize * w + x as usize;
                let p = p0.lerp(p1, f);
                let dist = (p - eye).length();
                let alpha = if dist <= depth[i] * (1.0 + DEPTH_SLACK) {
                    SHOWN
                } else {
                    HIDDEN
                };
                let (diffuse, spec) =
                    illuminated_line(t, light(p), (eye - p).normalize_or_zero(), 24.0);
                let colour = base * (0.3 + 0.7 * diffuse) + Rgb::splat(0.5 * spec);
                out.pixels[i] = out.pixels[i] * (1.0 - alpha) + colour * alpha;
            }
        }
    }
    out
}
