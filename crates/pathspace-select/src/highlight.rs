//! The highlight image: where a chosen class's records show, in false colour over a dimmed
//! beauty image, so the user sees what a class is.

use crate::class::{Class, ExactClass, Grouping};
use crate::histogram::Histogram;
use crate::importons::shown_at;
use pathspace_math::ray::spawn_ray;
use pathspace_math::{Ray, Rgb, Vec3, luminance};
use pathspace_render::{PerspectiveCamera, Record, RenderScene, RgbImage};

/// A perceptual ramp (black → purple → orange → yellow), `t` in [0, 1], linear RGB.
pub fn ramp(t: f32) -> Rgb {
    const STOPS: [(f32, [f32; 3]); 5] = [
        (0.0, [0.0, 0.0, 0.0]),
        (0.25, [0.23, 0.04, 0.40]),
        (0.5, [0.73, 0.21, 0.33]),
        (0.75, [0.98, 0.55, 0.04]),
        (1.0, [0.99, 1.0, 0.64]),
    ];
    let t = t.clamp(0.0, 1.0);
    let i = STOPS.iter().position(|s| s.0 >= t).unwrap_or(4).max(1);
    let (a, b) = (STOPS[i - 1], STOPS[i]);
    let f = (t - a.0) / (b.0 - a.0);
    let c = Rgb::from(a.1).lerp(Rgb::from(b.1), f);
    // The ramp is given in sRGB; images are linear.
    c.powf(2.2)
}

/// Whether `p` shows from `eye`: nothing diffuse or glossy in between (glass and mirrors are
/// seen through, as the user sees a caustic under a glass object).
fn seen(scene: &RenderScene, eye: Vec3, p: Vec3) -> bool {
    let mut o = eye;
    for _ in 0..16 {
        let d = p - o;
        let dist = d.length();
        if dist < 1e-4 * scene.radius {
            return true;
        }
        let ray = Ray::with_t_max(o, d / dist, dist * (1.0 - 1e-3));
        let Some(si) = scene.intersect(&ray) else {
            return true;
        };
        if scene.bsdf(&si).has_smooth() {
            return false;
        }
        o = spawn_ray(si.p, si.ng, d / dist).o;
    }
    false
}

/// Where the records of `class` (as `grouping` groups them) that `h` selects show: their
/// power splatted to the pixels they are seen at, normalised to [0, 1] by a high percentile
/// (0: nothing there), row-major from the top.
pub fn heat_map<'a>(
    scene: &RenderScene,
    camera: &PerspectiveCamera,
    h: &Histogram,
    records: impl Iterator<Item = Record<'a>>,
    class: &Class,
    grouping: Grouping,
) -> Vec<f32> {
    let (w, hgt) = (camera.width() as usize, camera.height() as usize);
    let mut heat = vec![0.0f32; w * hgt];
    let eye = camera.position();
    for r in records {
        if !h.selects(&r)
            || Class::group(&ExactClass::new(r.prefix, r.object.0), grouping) != *class
        {
            continue;
        }
        let p = shown_at(h.side(), r.position, r.vertices);
        let Some(c) = camera.connect(p) else { continue };
        if !seen(scene, eye, p) {
            continue;
        }
        let (x, y) = (
            (c.raster.x as usize).min(w - 1),
            (c.raster.y as usize).min(hgt - 1),
        );
        heat[y * w + x] += luminance(r.power).max(1e-12);
    }
    // Normalise by a high percentile so a few hot pixels do not wash out the rest.
    let mut nonzero: Vec<f32> = heat.iter().copied().filter(|&v| v > 0.0).collect();
    nonzero.sort_by(f32::total_cmp);
    let top = nonzero
        .get((nonzero.len() as f32 * 0.98) as usize)
        .or(nonzero.last())
        .copied()
        .unwrap_or(1.0);
    for v in &mut heat {
        *v = (*v / top).min(1.0);
    }
    heat
}

/// The [`heat_map`] of `class` in false colour over `beauty` dimmed to grey.
pub fn highlight<'a>(
    scene: &RenderScene,
    camera: &PerspectiveCamera,
    beauty: &RgbImage,
    h: &Histogram,
    records: impl Iterator<Item = Record<'a>>,
    class: &Class,
    grouping: Grouping,
) -> RgbImage {
    let heat = heat_map(scene, camera, h, records, class, grouping);
    let mut out = RgbImage::new(camera.width() as usize, camera.height() as usize);
    for (i, o) in out.pixels.iter_mut().enumerate() {
        let grey = luminance(beauty.pixels[i]).min(1.0) * 0.15;
        *o = if heat[i] > 0.0 {
            ramp(0.25 + 0.75 * heat[i].sqrt())
        } else {
            Rgb::splat(grey)
        };
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_ramp_is_monotone_in_brightness() {
        let mut last = -1.0;
        for i in 0..=20 {
            let l = pathspace_math::luminance(super::ramp(i as f32 / 20.0));
            assert!(l >= last, "{i}");
            last = l;
        }
    }
}
