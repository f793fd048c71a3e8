//! Regions for selection: the geometric regions of `pathspace-math`, and strokes — an
//! image-space polyline turned into surface points by eye rays; the region is the union of
//! balls around those points.

pub use pathspace_math::region::Region;
use pathspace_math::{Vec2, Vec3};
use pathspace_render::{PerspectiveCamera, RenderScene};

/// Radius of a stroke: in pixels of the view it was drawn in, or in world units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StrokeRadius {
    /// Pixels (converted at each surface point by its distance to the camera).
    Pixels(f32),
    /// World units.
    World(f32),
}

/// A stroke through raster points `points` (pixels of `camera`'s image): eye rays every half
/// radius along the polyline give surface points. `None` when no ray hits anything.
pub fn stroke_region(
    scene: &RenderScene,
    camera: &PerspectiveCamera,
    points: &[Vec2],
    radius: StrokeRadius,
) -> Option<Region> {
    // Eye rays every half radius along the stroke, but at most MAX_SAMPLES in all (a long
    // stroke with a tiny radius would otherwise trace and keep millions of balls).
    const MAX_SAMPLES: f32 = 4096.0;
    let length: f32 = points.windows(2).map(|w| (w[1] - w[0]).length()).sum();
    let step_px = match radius {
        StrokeRadius::Pixels(r) => (r / 2.0).max(0.25),
        StrokeRadius::World(_) => 1.0,
    }
    .max(length / MAX_SAMPLES);
    let mut samples = vec![];
    if let [p] = points {
        samples.push(*p);
    }
    for w in points.windows(2) {
        let n = ((w[1] - w[0]).length() / step_px).ceil().max(1.0) as usize;
        samples.extend((0..=n).map(|i| w[0].lerp(w[1], i as f32 / n as f32)));
    }
    let balls: Vec<(Vec3, f32)> = samples
        .iter()
        .filter_map(|&raster| {
            let si = scene.intersect(&camera.generate_ray(raster))?;
            let r = match radius {
                StrokeRadius::Pixels(px) => {
                    px * camera.pixel_angle() * (si.p - camera.position()).length()
                }
                StrokeRadius::World(r) => r,
            };
            Some((si.p, r))
        })
        .collect();
    (!balls.is_empty()).then_some(Region::Stroke { balls })
}
