//! Regions written as text, as `pathspace inspect --region` and the Python bindings take them:
//! `sphere:X,Y,Z,R`, `box:CX,CY,CZ,HX,HY,HZ[,RXdeg,RYdeg,RZdeg]` or
//! `stroke:U1,V1,U2,V2,...;RADIUS[;WxH]` (pixel coordinates of a W × H picture, the render's
//! size by default; RADIUS in pixels, or world units with a `w` suffix).

use crate::region::{Region, StrokeRadius, stroke_region};
use pathspace_math::{Vec2, Vec3};
use pathspace_render::{PerspectiveCamera, RenderScene};

fn numbers(s: &str, what: &str) -> Result<Vec<f32>, String> {
    s.split(',')
        .map(|v| {
            v.trim()
                .parse::<f32>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{what}: expected a number, found '{}'", v.trim()))
        })
        .collect()
}

/// Parse a region spec; strokes are traced into `scene` through `camera`.
pub fn parse_region(
    spec: &str,
    scene: &RenderScene,
    camera: &PerspectiveCamera,
) -> Result<Region, String> {
    let (kind, rest) = spec
        .split_once(':')
        .ok_or_else(|| format!("'{spec}': expected sphere:…, box:… or stroke:…"))?;
    match kind {
        "sphere" => {
            let v = numbers(rest, "sphere")?;
            let [x, y, z, r] = v[..] else {
                return Err(format!("sphere:X,Y,Z,R takes 4 numbers, found {}", v.len()));
            };
            if r <= 0.0 {
                return Err("sphere: the radius must be positive".into());
            }
            Ok(Region::Sphere {
                center: Vec3::new(x, y, z),
                radius: r,
            })
        }
        "box" => {
            let v = numbers(rest, "box")?;
            if v.len() != 6 && v.len() != 9 {
                return Err(format!(
                    "box:CX,CY,CZ,HX,HY,HZ[,RX,RY,RZ] takes 6 or 9 numbers, found {}",
                    v.len()
                ));
            }
            let rot = if v.len() == 9 {
                Vec3::new(v[6], v[7], v[8])
            } else {
                Vec3::ZERO
            };
            if v[3] <= 0.0 || v[4] <= 0.0 || v[5] <= 0.0 {
                return Err("box: half extents must be positive".into());
            }
            Ok(Region::oriented_box(
                Vec3::new(v[0], v[1], v[2]),
                Vec3::new(v[3], v[4], v[5]),
                rot,
            ))
        }
        "stroke" => {
            let (pts, radius) = rest.split_once(';').ok_or_else(|| {
                "stroke:U1,V1,U2,V2,...;RADIUS[;WxH] needs ';' and a radius".to_string()
            })?;
            // The picture the stroke was drawn on: its pixel coordinates are scaled to the
            // render's size, so the stroke selects the same geometry at any size.
            let (radius, scale) = match radius.split_once(';') {
                None => (radius, Vec2::ONE),
                Some((r, size)) => {
                    let (w, h) = size
                        .trim()
                        .split_once('x')
                        .and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)))
                        .filter(|&(w, h)| w > 0 && h > 0)
                        .ok_or_else(|| {
                            format!("stroke: expected the picture's size as WxH (e.g. 640x480), found '{size}'")
                        })?;
                    let sx = camera.width() as f32 / w as f32;
                    let sy = camera.height() as f32 / h as f32;
                    if (sx - sy).abs() > 1e-3 * sx.max(sy) {
                        return Err(format!(
                            "stroke: the picture ({w}x{h}) and the render ({}x{}) have different aspect ratios",
                            camera.width(),
                            camera.height()
                        ));
                    }
                    (r, Vec2::new(sx, sy))
                }
            };
            let v = numbers(pts, "stroke")?;
            if v.is_empty() || v.len() % 2 != 0 {
                return Err(format!(
                    "stroke: expected pixel coordinate pairs U,V, found {} numbers",
                    v.len()
                ));
            }
            let radius = match radius.trim().strip_suffix('w') {
                Some(w) => StrokeRadius::World(numbers(w, "stroke radius")?[0]),
                None => StrokeRadius::Pixels(numbers(radius, "stroke radius")?[0] * scale.x),
            };
            if matches!(radius, StrokeRadius::World(r) | StrokeRadius::Pixels(r) if r <= 0.0) {
                return Err("stroke: the radius must be positive".into());
            }
            let points: Vec<Vec2> = v.chunks(2).map(|c| Vec2::new(c[0], c[1]) * scale).collect();
            stroke_region(scene, camera, &points, radius).ok_or_else(|| {
                format!(
                    "stroke: no eye ray along the stroke hits the scene (image is {}x{} pixels)",
                    camera.width(),
                    camera.height()
                )
            })
        }
        other => Err(format!("'{other}:…': expected sphere, box or stroke")),
    }
}
